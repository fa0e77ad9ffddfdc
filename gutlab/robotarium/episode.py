"""The Robotarium profile's episode (brief §8): explorers vs aliens on the official step.

Every robot, explorer or alien, is driven by a single-integrator target, mapped to unicycle
commands, passed through the scenario's barrier certificate (``barrier``: the official V2 one
by default; robot pairs, arena walls, speeds and the scenario's obstacle regions in one QP),
scaled to legal wheel speeds and stepped by the official V2 kinematics, which counts the
errors that would make the Robotarium refuse the script. So the row's ``verdict`` says
whether this exact script would run on the real robots.

Model (brief §8 and its [code] values; every number is in ``conf/scenario/robotarium_*.yaml``
with its source; choices of ours are marked *):

- the decision is a composite strategy (posture, manoeuvre) from the scenario's two-level
  game; the method (``random``, ``greedy``, ``gut``) picks it when the set of sensed aliens
  changes and * at least every ``replan_every`` steps while aliens are sensed; with no alien
  sensed the explorers patrol to the treasure (a line formation for a team);
- posture: attack heads the leader for the lowest-HP sensed alien, defend for the treasure,
  * pushed away from the sensed aliens (``avoid_gain``);
- one explorer, level 2: change_speed heads for the posture's target at ``speed_boost`` x
  the speed ([code]), * capped at the robots' 0.2 m/s, not at velocity_limit;
  change_direction for a random point redrawn every ``waypoint_period`` steps ([code]),
  * drawn 0.4 m away in the half-plane toward the target;
- a team, level 2: the followers hold slots around the leader ([code] spacing 0.3; * slot
  tracking instead of the [code] Laplacian gain-10 controller): triangle = three vertices
  and the centroid at the leader's speed, diamond = the leader ahead of a triangle of
  followers, the leader at ``diamond_pace`` x its speed;
- obstacle regions (4v3): barrier rows keep every robot out, explorers route around them on a
  visibility graph (:mod:`gutlab.robotarium.obstacles`);
- fighting is proximity, as in the [code]: every explorer-alien pair within the sensing
  distance is one attack each way per step, costing the victim ``attacked_cost`` % of its full
  HP; a robot with HP <= 0 is lost and stops (it stays as an obstacle: a real robot cannot
  vanish); moving costs ``move_cost`` % of the full energy per step moved; as in the [code],
  energy is a cost and a decision input, not a limit: an exhausted robot keeps moving (its
  energy is counted as 0, so the cost of one explorer is at most its full level);
- aliens patrol by oscillating at their post; every ``mode_period`` steps each draws follow
  (chase the nearest explorer within ``follow_factor`` x sensing) or retreat (back away
  from an explorer within sensing) with equal odds;
- end: ``first_lost`` (1v1, 1v2) an explorer lost is a loss; ``all_lost`` (4v3) only the whole
  team; an explorer within ``goal_radius`` of the treasure, or every alien lost, is a win;
  the iteration limit is a timeout.

Not modelled: real robot noise and delays; the [code] Laplacian formation controller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gutlab.errors import ConfigError, did_you_mean
from gutlab.robotarium.control import (
    BARRIER_GAIN,
    V2_BARRIER_GAIN,
    limit_norms,
    limit_wheel_speeds,
    si_barrier_certificate,
    si_to_uni,
    uni_to_si_states,
    unicycle_barrier_certificate_v2,
)
from gutlab.robotarium.kinematics import DT, MAX_LINEAR_VELOCITY, _advance
from gutlab.robotarium.methods import MethodSpec, Strategy, composite_strategies
from gutlab.robotarium.obstacles import Router, barrier_rows, min_distance
from gutlab.robotarium.render import Recording
from gutlab.robotarium.scenario import (
    Scenario,
    formation_offsets,
    start_positions,
)
from gutlab.schedule import Schedule
from gutlab.tree import GameTree

OBSERVABLES = {
    "n": "alive explorers", "m": "sensed aliens", "e_e": "mean explorer energy",
    "e_a": "mean sensed alien energy", "hp_e": "mean explorer HP",
    "hp_a": "mean sensed alien HP", "v": "explorer speed (m/s, capped)",
    "v_fast": "one explorer: change_speed's speed", "v_diamond": "a team: the diamond's pace",
    "v_a": "alien speed", "s": "sensing (and fighting) distance",
    "u_e": "HP an explorer loses per hit", "u_a": "HP an alien loses per hit",
    "d_goal": "the leader's distance to the treasure",
}
"""What the episode observes at a decision, with what each means: the state variables a game
may declare (see :func:`observables` for the ones a scenario defines)."""
DIRECTION_REACH = 0.4  # * change_direction's random point: this far from the leader
ROUTE_EVERY = 10  # steps between route refreshes of a robot whose straight path is blocked
ROUTE_BOUNDS = (-1.45, 1.45, -0.85, 0.85)  # routing points stay inside the walls' margin
AVOID_LOOKAHEAD = 0.3  # * defend: the leader steers to a point this far along its heading


@dataclass
class _State:
    """Everything that changes during an episode (explorers first, then aliens)."""

    poses: np.ndarray
    energy: np.ndarray
    hp: np.ndarray
    alive: np.ndarray
    follow: np.ndarray  # per alien: True = follow, False = retreat
    strategy: Strategy | None = None
    sensed: frozenset[int] = frozenset()
    waypoint: np.ndarray = field(default_factory=lambda: np.zeros(2))
    leader_target: np.ndarray = field(default_factory=lambda: np.zeros(2))
    routes: dict[int, tuple[int, np.ndarray, np.ndarray]] = field(default_factory=dict)


def observables(sc: Scenario) -> tuple[str, ...]:
    """The :data:`OBSERVABLES` this scenario defines: v_fast needs one explorer's speed_boost,
    v_diamond a team's diamond_pace."""
    absent = ("v_diamond",) if sc.diamond_pace is None else ("v_fast",)
    return tuple(name for name in OBSERVABLES if name not in absent)


def _load_default_game(name: str) -> GameTree:
    """``conf/game/<name>.yaml``, for callers that give no tree (random and greedy only)."""
    from gutlab.paths import config_file
    from gutlab.tree import load_game_file

    return load_game_file(config_file("game", name))


ACTIONS = {
    "heading": "where the leader goes: weakest (the lowest-HP sensed alien) or treasure",
    "avoid": "true: bend the way away from the sensed aliens (scenario avoid_gain)",
    "speed": "normal; boost (one explorer: x explorers.speed_boost); pace (a team: the "
             "leader at explorers.diamond_pace)",
    "wander": "true: head for a random point toward the heading, redrawn every "
              "waypoint_period steps (one explorer)",
    "formation": "a team's follower slots: line, triangle or diamond",
}
"""The Robotarium action vocabulary: what a strategy's ``action:`` may set (either level; a
deeper level's value wins). Unset: heading treasure, no avoiding, normal speed, no wandering,
a line."""
CHOICES = {"heading": ("weakest", "treasure"), "speed": ("normal", "boost", "pace"),
           "formation": ("line", "triangle", "diamond"), "avoid": (True, False),
           "wander": (True, False)}


@dataclass(frozen=True)
class Move:
    """A composite strategy's actions, checked against the scenario."""

    heading: str = "treasure"
    avoid: bool = False
    speed: str = "normal"
    wander: bool = False
    formation: str = "line"


PATROL = Move()
"""What the explorers do with no alien sensed: head for the treasure in a line."""


def _check_game(game: GameTree, sc: Scenario) -> dict[Strategy, Move]:
    """Every composite strategy's :class:`Move`, refused unless the episode can execute it."""
    strategies = composite_strategies(game)
    first, second = game.levels
    moves = {}
    for strategy in strategies:
        merged: dict[str, Any] = {}
        for level, name in zip((first, second), strategy, strict=True):
            actions = level.ally.actions[level.ally.strategies.index(name)] if \
                level.ally.actions else {}
            key = f"levels.{level.name}.ally.{name}.action"
            for action, value in actions.items():
                if action not in ACTIONS:
                    raise ConfigError(f"unknown action {action!r}", file=game.source,
                                      key=f"{key}.{action}",
                                      suggestion=did_you_mean(action, ACTIONS)
                                      or f"actions: {', '.join(ACTIONS)}")
                if value not in CHOICES[action] or isinstance(value, bool) != isinstance(
                        CHOICES[action][0], bool):
                    raise ConfigError(f"{action} {value!r} is not one of "
                                      f"{', '.join(map(str, CHOICES[action]))}",
                                      file=game.source, key=f"{key}.{action}")
                unusable = ((action == "speed" and value == "boost" and sc.multi)
                            or (action == "speed" and value == "pace" and not sc.multi)
                            or (action == "wander" and value and sc.multi))
                if unusable:
                    raise ConfigError(f"the episode cannot execute {action}: {value} with "
                                      f"{sc.n_explorers} explorer(s)", file=game.source,
                                      key=f"{key}.{action}",
                                      suggestion=f"see {ACTIONS[action]!r} "
                                      f"(scenario game: {sc.game})")
                merged[action] = value
        moves[strategy] = Move(**merged)
    observed = observables(sc)
    unknown_state = sorted(set(game.state) - set(observed))
    if unknown_state:
        raise ConfigError(f"state variable {unknown_state[0]!r} is not observed by the "
                          f"Robotarium episode with {sc.n_explorers} explorer(s)",
                          file=game.source, key="state",
                          suggestion=f"observed: {', '.join(observed)}")
    return moves


class _Episode:
    """One episode's world: robots, the adopted decision and the bookkeeping of its row
    (stepped by :class:`gutlab.robotarium.domain.RobotariumDomain`)."""

    def __init__(self, sc: Scenario, spec: MethodSpec, game: GameTree | None,
                 rng: np.random.Generator, record: bool = False) -> None:
        if game is None:
            if spec.plugin.needs_game:
                raise ConfigError("the gut method needs the scenario's game tree, got none",
                                  key="game",
                                  suggestion=f"load conf/game/{sc.game}.yaml and pass game=")
            game = _load_default_game(sc.game)
        self.sc, self.spec, self.game, self.rng = sc, spec, game, rng
        self.moves = _check_game(game, sc)
        self.strategies = tuple(self.moves)
        self.n_e, self.n_a = sc.n_explorers, sc.n_aliens
        n = self.n_e + self.n_a
        self.full_energy = np.concatenate((np.full(self.n_e, sc.explorers.energy),
                                           np.full(self.n_a, sc.aliens.energy)))
        self.full_hp = np.concatenate((np.full(self.n_e, sc.explorers.hp),
                                       np.full(self.n_a, sc.aliens.hp)))
        self.move_cost = np.concatenate((np.full(self.n_e, sc.explorers.move_cost),
                                         np.full(self.n_a, sc.aliens.move_cost))) / 100.0
        headings = np.concatenate((np.full(self.n_e, sc.heading), np.full(self.n_a, math.pi)))
        headings = headings + rng.normal(0.0, 0.05, n)  # break exact symmetries
        self.state = _State(
            poses=np.vstack((start_positions(sc), headings)),
            energy=self.full_energy.copy(),
            hp=self.full_hp.copy(),
            alive=np.ones(n, dtype=bool),
            follow=rng.random(self.n_a) < 0.5,
        )
        self.state.leader_target = sc.treasure.copy()
        self.router = Router(sc.obstacles, clearance=sc.obstacle_clearance,
                             bounds=ROUTE_BOUNDS) if sc.obstacles else None
        self.v = min(sc.explorers.speed, sc.velocity_limit)
        # change_speed: speed_boost x the normal speed, capped by the robots' own limit, not
        # by velocity_limit (which would make the boost the normal speed) [gutlab]
        self.v_boost = min(self.v * (sc.speed_boost or 1.0), MAX_LINEAR_VELOCITY)
        self.v_alien = min(sc.aliens.speed, sc.velocity_limit)
        self.errors = {"boundary": 0, "collision": 0, "actuator": 0}
        self.decision_mix: dict[str, int] = {}  # executed paths of fresh decisions
        self.attacking = 0  # fresh decisions heading for an alien
        self.min_clearance = math.inf
        self.outcome = "timeout"
        self.steps = 0
        self.ended = False
        self.schedule = Schedule(every=sc.replan_every)  # the team's, for the engine's loop
        self.record = Recording() if record else None

    # -- perception and decision -------------------------------------------------------
    def leader(self) -> int:
        alive = np.flatnonzero(self.state.alive[: self.n_e])
        return int(alive[0]) if alive.size else 0

    def sense(self) -> frozenset[int]:
        """Alive aliens within the sensing distance of an alive explorer (robot centres)."""
        p = self.state.poses[:2]
        gaps = p[:, : self.n_e, None] - p[:, None, self.n_e :]
        seen = np.hypot(gaps[0], gaps[1]) <= self.sc.sensing
        seen &= self.state.alive[: self.n_e, None] & self.state.alive[None, self.n_e :]
        return frozenset(int(a) + self.n_e for a in np.flatnonzero(seen.any(axis=0)))

    def observe(self, sensed: frozenset[int]) -> dict[str, float]:
        """The decision's inputs (:data:`OBSERVABLES`) when the team senses ``sensed``."""
        st, sc = self.state, self.sc
        team = np.flatnonzero(st.alive[: self.n_e])
        aliens = sorted(sensed)
        leader = self.leader()
        speeds = ({"v_fast": self.v_boost}
                  if sc.diamond_pace is None else {"v_diamond": self.v * sc.diamond_pace})
        return {
            "n": float(team.size),
            "m": float(len(aliens)),
            "e_e": float(np.mean(np.maximum(st.energy[team], 0.0))),
            "e_a": float(np.mean(np.maximum(st.energy[aliens], 0.0))),
            "hp_e": float(np.mean(st.hp[team])),
            "hp_a": float(np.mean(st.hp[aliens])),
            "v": self.v,
            **speeds,
            "v_a": self.v_alien,
            "s": sc.sensing,
            "u_e": sc.explorers.unit_damage,
            "u_a": sc.aliens.unit_damage,
            "d_goal": float(np.hypot(*(st.poses[:2, leader] - sc.treasure))),
        }

    def adopt(self, strategy: Strategy | None, sensed: frozenset[int], fresh: bool) -> None:
        """Take the loop's decision (None: patrol, nothing sensed) made on ``sensed``."""
        if not fresh:
            return
        st = self.state
        st.sensed = sensed
        old = st.strategy
        st.strategy = strategy
        if strategy is not None:
            key = ">".join(strategy)
            self.decision_mix[key] = self.decision_mix.get(key, 0) + 1
            self.attacking += self.moves[strategy].heading == "weakest"
        if st.strategy != old:
            self.new_waypoint()

    def choose(self, sensed: frozenset[int]) -> Strategy:
        """A fresh decision by the method on what the team observes, sensing ``sensed``."""
        return self.spec.plugin.choose(self.observe(sensed), self.strategies, game=self.game,
                                       params=self.spec.params, rng=self.rng)

    # -- explorers' targets ----------------------------------------------------------------
    @property
    def move(self) -> Move:
        """The adopted strategy's actions (patrol when nothing is sensed)."""
        strategy = self.state.strategy
        return PATROL if strategy is None else self.moves[strategy]

    def anchor(self) -> np.ndarray:
        """Where the heading points the leader: the weakest sensed alien, or the treasure."""
        st = self.state
        if self.move.heading == "treasure" or not st.sensed:
            return self.sc.treasure
        weakest = min(st.sensed, key=lambda a: (st.hp[a], a))
        return st.poses[:2, weakest].copy()

    def new_waypoint(self) -> None:
        """wander's random point: in the half-plane toward the anchor."""
        leader = self.state.poses[:2, self.leader()]
        toward = self.anchor() - leader
        angle = math.atan2(toward[1], toward[0]) + self.rng.uniform(-math.pi / 2, math.pi / 2)
        point = leader + DIRECTION_REACH * np.array([math.cos(angle), math.sin(angle)])
        self.state.waypoint = np.clip(point, [-1.35, -0.75], [1.35, 0.75])

    def avoid(self, position: np.ndarray, target: np.ndarray) -> np.ndarray:
        """avoid: bend the way to ``target`` away from the sensed aliens."""
        st = self.state
        heading = target - position
        norm = float(np.hypot(*heading))
        if norm < 1e-9 or not st.sensed:
            return target
        push = np.zeros(2)
        for a in st.sensed:
            gap = position - st.poses[:2, a]
            d = float(np.hypot(*gap))
            push += max(0.0, 1.0 - d / self.sc.sensing) * gap / max(d, 1e-9)
        direction = heading / norm + self.sc.avoid_gain * push
        size = float(np.hypot(*direction))
        if size < 1e-9:
            return target
        return position + min(AVOID_LOOKAHEAD, norm) * direction / size

    def explorer_targets(self, points: np.ndarray, t: int) -> tuple[np.ndarray, np.ndarray]:
        """Target point and speed of every explorer (2, n_e), (n_e,)."""
        st, sc = self.state, self.sc
        leader = self.leader()
        speed = self.v
        target = self.anchor()
        move = self.move
        shape = move.formation
        if move.speed == "boost":
            speed = self.v_boost
        elif move.speed == "pace":
            speed = self.v * sc.diamond_pace
        if move.wander:
            if t % sc.waypoint_period == 0:
                self.new_waypoint()
            target = st.waypoint
        if move.avoid:
            target = self.avoid(points[:, leader], target)
        st.leader_target = np.asarray(target, dtype=float).copy()
        targets = np.tile(points[:, [leader]], (1, self.n_e))
        speeds = np.zeros(self.n_e)
        targets[:, leader] = target
        speeds[leader] = speed
        followers = [k for k in range(self.n_e) if k != leader and st.alive[k]]
        if followers:
            theta = st.poses[2, leader]
            rotation = np.array([[math.cos(theta), -math.sin(theta)],
                                 [math.sin(theta), math.cos(theta)]])
            slots = rotation @ formation_offsets(shape, self.n_e, sc.formation_spacing).T
            for slot, k in enumerate(followers, start=1):
                targets[:, k] = points[:, leader] + slots[:, slot]
                speeds[k] = sc.velocity_limit
        if self.router is not None:
            for k in range(self.n_e):
                if st.alive[k]:
                    targets[:, k] = self.route(k, points[:, k], targets[:, k], t)
        return targets, speeds

    def route(self, k: int, position: np.ndarray, goal: np.ndarray, t: int) -> np.ndarray:
        """The next routing point toward ``goal`` (refreshed every ROUTE_EVERY steps)."""
        assert self.router is not None
        cached = self.state.routes.get(k)
        if cached is not None:
            when, for_goal, point = cached
            fresh = t - when < ROUTE_EVERY and float(np.hypot(*(for_goal - goal))) < 0.1
            if fresh and float(np.hypot(*(point - position))) > 0.05:
                return point
        point = self.router.waypoint(position, goal)
        self.state.routes[k] = (t, goal.copy(), point)
        return point

    # -- aliens ------------------------------------------------------------------------------
    def alien_targets(self, points: np.ndarray, t: int) -> np.ndarray:
        st, sc = self.state, self.sc
        targets = sc.posts.T.copy()
        targets[1] += sc.patrol_amplitude * math.sin(2 * math.pi * t / sc.patrol_period)
        team = np.flatnonzero(st.alive[: self.n_e])
        if team.size == 0:
            return targets
        for a in range(self.n_a):
            me = points[:, self.n_e + a]
            gaps = points[:, team] - me[:, None]
            dist = np.hypot(gaps[0], gaps[1])
            nearest = int(np.argmin(dist))
            if st.follow[a] and dist[nearest] <= sc.follow_factor * sc.sensing:
                targets[:, a] = points[:, team[nearest]]
            elif not st.follow[a] and dist[nearest] <= sc.sensing:
                targets[:, a] = me - gaps[:, nearest] / max(float(dist[nearest]), 1e-9)
        return targets

    # -- one step --------------------------------------------------------------------------
    def step(self, t: int) -> bool:
        """Advance one iteration (the decision is already adopted); True when it has ended."""
        st, sc = self.state, self.sc
        n_e = self.n_e
        points = uni_to_si_states(st.poses)
        targets = np.empty((2, n_e + self.n_a))
        speeds = np.empty(n_e + self.n_a)
        targets[:, :n_e], speeds[:n_e] = self.explorer_targets(points, t)
        targets[:, n_e:] = self.alien_targets(points, t)
        speeds[n_e:] = self.v_alien
        gap = targets - points
        norm = np.hypot(gap[0], gap[1])
        # every speed is already within its cap: velocity_limit, or the robots' own limit for
        # change_speed's boost
        scale = np.minimum(speeds, norm) / np.maximum(norm, 1e-12)
        dxi = gap * scale
        # lost robots get a zero nominal input but still obey the certificate (they may be
        # nudged aside): zeroing them after the QP could undo the separation it guarantees
        dxi[:, ~st.alive] = 0.0
        dxu = self.certify(dxi, points, np.maximum(speeds, sc.velocity_limit))
        dxu = limit_wheel_speeds(dxu)
        new_poses, errors = _advance(st.poses, dxu)
        self.errors["boundary"] += errors.boundary
        self.errors["collision"] += errors.collision
        self.errors["actuator"] += errors.actuator
        moved = (np.hypot(*(new_poses[:2] - st.poses[:2])) > 1e-6) & st.alive
        st.energy -= self.move_cost * self.full_energy * moved
        st.poses = new_poses
        if sc.obstacles:
            clear = min_distance(sc.obstacles, st.poses[:2, :n_e])
            self.min_clearance = min(self.min_clearance, float(clear.min()))
        self.fight()
        self.steps = t + 1
        if self.record is not None:
            self.record.poses.append(st.poses.copy())
            self.record.alive.append(st.alive.copy())
            self.record.targets.append(st.leader_target.copy())
            self.record.strategies.append(st.strategy)
        if self.steps % sc.mode_period == 0:  # the aliens' next mode, before the next decision
            st.follow = self.rng.random(self.n_a) < 0.5
        self.ended = self.finished()
        return self.ended

    def certify(self, dxi: np.ndarray, points: np.ndarray, caps: np.ndarray) -> np.ndarray:
        """The scenario's barrier certificate on the nominal point velocities ``dxi``: the
        unicycle commands [v; ω] that keep robots apart, inside the walls and out of regions.

        v2 (the official V2 simulator's order): the commands of the planned points are
        certified by ``create_uni_barrier_certificate_with_boundary``, whose QP bounds every
        speed by the robots' 0.2 m/s, so nothing is capped after it. legacy: the older si
        certificate on the planned points, each answer then capped at ``caps`` (m/s).
        """
        sc, poses = self.sc, self.state.poses
        if sc.barrier == "legacy":
            extra = None
            if sc.obstacles:
                extra = barrier_rows(sc.obstacles, points, clearance=sc.obstacle_clearance,
                                     gain=BARRIER_GAIN)
            return si_to_uni(limit_norms(si_barrier_certificate(dxi, points, extra=extra),
                                         caps), poses)

        def regions(certified: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return barrier_rows(sc.obstacles, certified, clearance=sc.obstacle_clearance,
                                gain=V2_BARRIER_GAIN)

        return unicycle_barrier_certificate_v2(si_to_uni(dxi, poses), poses,
                                               extra=regions if sc.obstacles else None)

    def fight(self) -> None:
        """One step of attacks: every pair within the sensing distance hits each other once."""
        st, sc, n_e = self.state, self.sc, self.n_e
        p = st.poses[:2]
        gaps = p[:, :n_e, None] - p[:, None, n_e:]
        hit = np.hypot(gaps[0], gaps[1]) <= sc.sensing
        hit &= st.alive[:n_e, None] & st.alive[None, n_e:]
        st.hp[:n_e] -= sc.explorers.unit_damage * hit.sum(axis=1)
        st.hp[n_e:] -= sc.aliens.unit_damage * hit.sum(axis=0)
        st.alive &= st.hp > 0

    def finished(self) -> bool:
        """Whether the step just taken ended the episode; sets ``outcome``.

        One rule for simultaneous falls, shared with Explore (brief §5 [code]: "A trial is
        lost exactly when all explorers are lost"): the loss is checked first, so a step on
        which the explorers' side is lost (all of them, or with ``first_lost`` any one) is a
        loss even if the last alien, or the treasure, was reached on the same step. Attacks
        are simultaneous (:meth:`fight`), so such ties happen: in 1v1 both robots lose 0.3 % of
        their full HP per hit and fall on the same (334th) step in range.
        """
        st, sc, n_e = self.state, self.sc, self.n_e
        team = st.alive[:n_e]
        lost = n_e - int(team.sum())
        if lost == n_e or (sc.end == "first_lost" and lost):
            self.outcome = "loss"
            return True
        near = np.hypot(*(st.poses[:2, :n_e] - sc.treasure[:, None])) <= sc.goal_radius
        if (near & team).any() or not st.alive[n_e:].any():
            self.outcome = "win"
            return True
        return False

    def row(self) -> dict[str, Any]:
        st, sc, n_e = self.state, self.sc, self.n_e
        errors = dict(self.errors)
        if any(errors.values()):
            verdict = (f"refused: {errors['boundary']} boundary, {errors['collision']} "
                       f"collision, {errors['actuator']} actuator errors")
        else:
            verdict = "would run on the Robotarium"
        return {
            "outcome": self.outcome,
            "steps": self.steps,
            "time": round(self.steps * DT, 6),
            "explorers_lost": n_e - int(st.alive[:n_e].sum()),
            "energy_cost": float(sc.explorers.energy * n_e
                                 - np.maximum(st.energy[:n_e], 0.0).sum()),
            "hp_cost": float(sc.explorers.hp * n_e - np.maximum(st.hp[:n_e], 0.0).sum()),
            "aliens_killed": self.n_a - int(st.alive[n_e:].sum()),
            "errors": errors,
            "verdict": verdict,
            "decision_mix": dict(sorted(self.decision_mix.items())),
            "attack_share": (self.attacking / sum(self.decision_mix.values())
                             if self.decision_mix else None),
            "min_obstacle_distance": (None if not sc.obstacles
                                      else round(self.min_clearance, 6)),
        }
