"""One pursuit episode on the Robotarium (PURSUIT-BRIEF §5, §7, §8).

Robot 0 is the evader, robots 1..n the pursuers. Each step follows the brief's pipeline with
gutlab's Robotarium profile: single-integrator commands (the evader's held random-waypoint
velocity, each pursuer's approach law toward the evader or its formation slot), each capped
at its speed limit (the evader's, ρ times it for the pursuers), the legacy barrier
certificate over every robot (:func:`gutlab.robotarium.control.si_barrier_certificate`:
gain 100, 0.17 m apart, the arena walls), the SI -> unicycle map, wheel limits, and the
official V2 step, whose boundary, collision and actuator errors the row counts.

Geometry uses each robot's single-integrator point (0.05 m ahead of its centre: the point
the commands move); capture and distances use the centres, as the Robotarium reports poses.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from typing import Any

import numpy as np

from gutlab.robotarium import control
from gutlab.robotarium.kinematics import BOUNDARY, DT
from gutlab.robotarium.kinematics import step as robotarium_step
from gutlab_pursuit import geometry
from gutlab_pursuit.scenario import Scenario

FALLBACK = ("circle", "cb")
"""The strategy before the first decision (brief §2.2 [code])."""


class World:
    """The state of one episode and its step (see the module docstring)."""

    def __init__(self, sc: Scenario, plugin: Any, params: Mapping[str, Any], game: Any,
                 rng: np.random.Generator, *, record: bool = False) -> None:
        self.sc, self.plugin, self.params, self.game, self.rng = sc, plugin, params, game, rng
        self.n = len(sc.pursuer_starts)
        self.poses = np.array([sc.evader_start, *sc.pursuer_starts], dtype=float).T
        self.steps = 0
        self.held = np.zeros(2)  # the evader's velocity between waypoint draws
        self.previous = None  # the evader's SI point one step ago (its velocity estimate)
        self.travelled = np.zeros(self.n + 1)
        self.errors = {"boundary": 0, "collision": 0, "actuator": 0}
        self.captured_at: int | None = None
        gut = getattr(plugin, "needs_game", False)
        self.strategy = FALLBACK if gut else ("none", plugin.approach)
        self.share: Counter[str] = Counter()
        self.switches = 0
        self.record: list[np.ndarray] | None = [] if record else None

    # -- what the pursuers perceive ---------------------------------------------------------
    def points(self) -> np.ndarray:
        """Every robot's single-integrator point (2, n + 1)."""
        return control.uni_to_si_states(self.poses)

    def evader_velocity(self, points: np.ndarray) -> np.ndarray:
        """The evader's velocity from its last two points (brief §4 [ours]); zero at first."""
        if self.previous is None:
            return np.zeros(2)
        return (points[:, 0] - self.previous) / DT

    def slots(self, formation: str, evader: np.ndarray) -> np.ndarray:
        """Each pursuer's slot of ``formation`` around the evader's point (fixed order)."""
        if formation == "circle":
            return geometry.circle_slots(evader, self.n, self.sc.circle_radius)
        if self.sc.semicircle_geometry == "code_line":
            return geometry.code_line_slots(evader, self.n, self.sc.semicircle_radius)
        facing = geometry.away_from_nearest_wall(evader, BOUNDARY)
        return geometry.semicircle_slots(evader, self.n, self.sc.semicircle_radius, facing)

    def features(self, formation: str, points: np.ndarray) -> dict[str, float]:
        """d_f, d_pp and d_cb of a formation (brief §2.1 [ours]): summed over pursuers, the
        distance to each slot, and to each slot's CB intercept point."""
        pursuers, slots = points[:, 1:], self.slots(formation, points[:, 0])
        intercepts = geometry.intercept_points(pursuers, slots, self.evader_velocity(points),
                                               self.sc.pursuer_speed)
        to_slots = float(np.hypot(*(slots - pursuers)).sum())
        return {"formation_distance": to_slots, "pp_distance": to_slots,
                "cb_distance": float(np.hypot(*(intercepts - pursuers)).sum())}

    # -- one step ---------------------------------------------------------------------------
    def adopt(self, strategy: tuple[str, str]) -> None:
        """The (formation, approach) the pursuers execute from this step on."""
        if strategy != self.strategy:
            self.switches += 1
        self.strategy = strategy

    def commands(self, points: np.ndarray) -> np.ndarray:
        """Every robot's single-integrator command before the barrier (2, n + 1)."""
        sc = self.sc
        if self.steps % sc.waypoint_period == 0:
            x0, x1, y0, y1 = sc.waypoint_box
            waypoint = np.array([self.rng.uniform(x0, x1), self.rng.uniform(y0, y1)])
            self.held = waypoint - points[:, 0]
        u = np.zeros((2, self.n + 1))
        u[:, 0] = control.limit_norms(self.held[:, None], sc.evader_speed)[:, 0]
        formation, approach = self.strategy
        evader, velocity = points[:, 0], self.evader_velocity(points)
        targets = (np.repeat(evader[:, None], self.n, axis=1) if formation == "none"
                   else self.slots(formation, evader))
        law = geometry.pure_pursuit if approach == "pp" else None
        if law is not None:
            u[:, 1:] = law(points[:, 1:], targets, sc.pursuer_speed)
        else:
            u[:, 1:] = geometry.constant_bearing(points[:, 1:], targets, velocity,
                                                 sc.pursuer_speed)
        limits = np.array([sc.evader_speed] + [sc.pursuer_speed] * self.n)
        return control.limit_norms(u, limits)

    def step(self) -> None:
        """The brief's per-step pipeline (§7), then energies, distances and capture (§8)."""
        points = self.points()
        safe = control.si_barrier_certificate(self.commands(points), points)
        self.held = safe[:, 0].copy()  # the evader keeps sliding as the barrier deflected it
        dxu = control.si_to_uni(safe, self.poses)
        if self.sc.speed_ratio_mode == "unicycle_multiplier":
            dxu[:, 1:] *= self.sc.speed_ratio
        dxu = control.limit_wheel_speeds(dxu)
        new, errors = robotarium_step(self.poses, dxu)
        for key in self.errors:
            self.errors[key] += int(getattr(errors, key))
        self.travelled += np.hypot(*(new[:2] - self.poses[:2]))
        self.previous = points[:, 0]
        self.poses = new
        self.steps += 1
        self.share["/".join(self.strategy)] += 1
        if self.record is not None:
            self.record.append(new.copy())
        if self.captured_at is None and self.capture(new):
            self.captured_at = self.steps

    def capture(self, poses: np.ndarray) -> bool:
        """Every pursuer (``all``) or their mean (``mean``) within the threshold of the
        evader, centre to centre, after the step (brief §8)."""
        distances = np.hypot(*(poses[:2, 1:] - poses[:2, :1]))
        measured = distances.max() if self.sc.capture_rule == "all" else distances.mean()
        return bool(measured <= self.sc.capture_threshold)

    @property
    def ended(self) -> bool:
        return self.captured_at is not None or self.steps >= self.sc.max_steps

    # -- the row ----------------------------------------------------------------------------
    def row(self) -> dict[str, Any]:
        """The episode's row (brief §8); no wall-clock value, so a seed gives the same row."""
        sc, captured = self.sc, self.captured_at is not None
        pursued = self.travelled[1:]
        cost = sc.energy_per_metre * pursued
        errors = dict(self.errors)
        final = np.hypot(*(self.poses[:2, 1:] - self.poses[:2, :1]))
        total = sum(self.share.values())
        return {
            "outcome": "win" if captured else "timeout",
            "captured": captured,
            "steps": self.steps,
            "capture_time_s": round(self.captured_at * DT, 6) if captured else None,
            "speed_ratio": sc.speed_ratio,
            "pursuer_energy_cost_mean": float(cost.mean()),
            "pursuer_energy_cost_sum": float(cost.sum()),
            "pursuer_distance_m": [round(float(d), 6) for d in pursued],
            "pursuer_distance_mean_m": float(pursued.mean()),
            "evader_distance_m": float(self.travelled[0]),
            "final_distances_m": [round(float(d), 6) for d in final],
            "strategy_share": {k: v / total for k, v in sorted(self.share.items())},
            "switches": self.switches,
            "errors": errors,
            "verdict": ("would run on the Robotarium" if not any(errors.values()) else
                        "refused: " + ", ".join(f"{v} {k}" for k, v in errors.items()) +
                        " errors"),
        }
