"""The pursuit scenario file (``conf/scenario/pursuit_*.yaml``), checked into a dataclass.

Every bad value is one :class:`gutlab.errors.ConfigError` naming the file, the key, what was
wrong and what to write instead; each limit is a named constant far above the brief's use.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from gutlab.errors import ConfigError, did_you_mean
from gutlab.robotarium.kinematics import BOUNDARY, MAX_LINEAR_VELOCITY, MAX_ROBOTS

MAX_STEPS = 100_000
"""Longest episode in steps (the brief: 5000, about 165 s)."""
MAX_PURSUERS = 7
"""Most pursuers: a 0.2 m circle fits 7 robots kept 0.17 m apart (the brief: 3)."""
MAX_PERIOD = 100_000
"""Longest waypoint or decision period in steps (the brief: 20 and 1)."""
MAX_RADIUS = 1.0
"""Largest formation radius (m); the arena is 2 m high (the brief: 0.2 and 0.3)."""
MAX_THRESHOLD = 3.8
"""Largest capture threshold (m): the arena's diagonal (the brief: 0.33)."""
MAX_ENERGY = 1e6
"""Largest initial energy or energy per metre (the brief: 100 and 10)."""
SPEED_RATIO_MODES = ("si_limit", "unicycle_multiplier")
"""``si_limit``: the pursuers' single-integrator speed limit is ρ times the evader's (the
paper's v_p = ρ·v_e, brief §7 default); ``unicycle_multiplier``: every robot is limited to the
evader's speed and the pursuers' unicycle (v, ω) are multiplied by ρ after the map, turning
included (the authors' code, D14)."""
SEMICIRCLES = ("half_ring", "code_line")
"""``half_ring``: a real half ring facing away from the nearest wall (brief §3 [ours]);
``code_line``: the authors' collinear points north-west of the evader (D11)."""
CAPTURE_RULES = ("all", "mean")
"""``all``: every pursuer within the threshold (the paper); ``mean``: their mean distance
(the authors' 3v1 baselines and 5v1 scripts, brief §8)."""

KEYS = ("profile", "name", "description", "game", "max_steps", "speed_ratio", "speed_ratio_mode",
        "evader_speed", "decide_every", "capture", "formations", "evader", "pursuers", "energy")


@dataclass(frozen=True)
class Scenario:
    """A checked pursuit scenario (see conf/scenario/pursuit_3v1.yaml for each key)."""

    name: str
    game: str
    max_steps: int
    speed_ratio: float
    speed_ratio_mode: str
    evader_speed: float
    decide_every: int
    capture_rule: str
    capture_threshold: float
    circle_radius: float
    semicircle_radius: float
    semicircle_geometry: str
    evader_start: tuple[float, float, float]
    waypoint_period: int
    waypoint_box: tuple[float, float, float, float]
    pursuer_starts: tuple[tuple[float, float, float], ...]
    energy: float
    energy_per_metre: float

    @property
    def pursuer_speed(self) -> float:
        """The pursuers' single-integrator speed limit: ρ times the evader's (brief §7), the
        evader's own with ``unicycle_multiplier`` (ρ then scales their unicycle commands)."""
        if self.speed_ratio_mode == "unicycle_multiplier":
            return self.evader_speed
        return self.speed_ratio * self.evader_speed


class _Reader:
    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, key: str, message: str, suggestion: str | None = None) -> ConfigError:
        return ConfigError(message, file=self.source, key=key, suggestion=suggestion)

    def mapping(self, value: Any, key: str, allowed: Sequence[str]) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            raise self.fail(key, f"expected a mapping, got {_shown(value)}")
        for name in value:
            if name not in allowed:
                raise self.fail(f"{key}.{name}" if key else str(name), f"unknown key "
                                f"{_shown(name)}", did_you_mean(str(name), allowed)
                                or f"allowed keys: {', '.join(allowed)}")
        return value

    def number(self, value: Any, key: str, low: float, high: float, *,
               open_low: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(
                value):
            raise self.fail(key, f"expected a number, got {_shown(value)}")
        if value > high or value < low or (open_low and value == low):
            side = "above" if open_low else "from"
            raise self.fail(key, f"{value} is not {side} {low} up to {high}")
        return float(value)

    def count(self, value: Any, key: str, high: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= high:
            raise self.fail(key, f"expected a whole number from 1 to {high}, got "
                            f"{_shown(value)}")
        return value

    def numbers(self, value: Any, key: str, length: int, example: str) -> tuple[float, ...]:
        if (not isinstance(value, Sequence) or isinstance(value, str)
                or len(value) != length):
            raise self.fail(key, f"expected {length} numbers, got {_shown(value)}", example)
        return tuple(self.number(v, f"{key}[{i}]", -1e3, 1e3) for i, v in enumerate(value))

    def pose(self, value: Any, key: str) -> tuple[float, float, float]:
        x, y, theta = self.numbers(value, key, 3, "[x, y, theta]")
        x_min, x_max, y_min, y_max = BOUNDARY
        if not (x_min < x < x_max and y_min < y < y_max):
            raise self.fail(key, f"({x}, {y}) is outside the arena {BOUNDARY}")
        return x, y, theta


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def scenario_config(mapping: Mapping[str, Any], *, source: str) -> Scenario:
    """Check a composed scenario mapping (see the module docstring)."""
    r = _Reader(source)
    m = r.mapping(mapping, "", KEYS)
    for key in ("name", "max_steps", "speed_ratio", "evader", "pursuers"):
        if key not in m:
            raise r.fail(key, f"missing key {key!r}")
    capture = r.mapping(m.get("capture", {}), "capture", ("rule", "threshold"))
    rule = capture.get("rule", "all")
    if rule not in CAPTURE_RULES:
        raise r.fail("capture.rule", f"unknown capture rule {_shown(rule)}",
                     f"one of {', '.join(CAPTURE_RULES)}")
    mode = m.get("speed_ratio_mode", "si_limit")
    if mode not in SPEED_RATIO_MODES:
        raise r.fail("speed_ratio_mode", f"unknown mode {_shown(mode)}",
                     f"one of {', '.join(SPEED_RATIO_MODES)}")
    formations = r.mapping(m.get("formations", {}), "formations",
                           ("circle", "semicircle", "semicircle_geometry"))
    geometry = formations.get("semicircle_geometry", "half_ring")
    if geometry not in SEMICIRCLES:
        raise r.fail("formations.semicircle_geometry", f"unknown geometry {_shown(geometry)}",
                     f"one of {', '.join(SEMICIRCLES)}")
    evader = r.mapping(m["evader"], "evader", ("start", "waypoint_period", "waypoint_box"))
    pursuers = r.mapping(m["pursuers"], "pursuers", ("start",))
    starts = pursuers.get("start")
    if (not isinstance(starts, Sequence) or isinstance(starts, str) or not starts
            or len(starts) > min(MAX_PURSUERS, MAX_ROBOTS - 1)):
        raise r.fail("pursuers.start", f"expected a list of 1 to {MAX_PURSUERS} poses, got "
                     f"{_shown(starts)}", "start: [[0, 0.8, 0], [-1.4, -0.8, 0]]")
    energy = r.mapping(m.get("energy", {}), "energy", ("initial", "per_metre"))
    box = r.numbers(evader.get("waypoint_box", [-1.4, 1.4, -1.4, 1.4]), "evader.waypoint_box",
                    4, "[x_min, x_max, y_min, y_max]")
    if box[0] > box[1] or box[2] > box[3]:
        raise r.fail("evader.waypoint_box", "a minimum is above its maximum",
                     "[x_min, x_max, y_min, y_max]")
    evader_speed = r.number(m.get("evader_speed", 0.1), "evader_speed", 0.0,
                            MAX_LINEAR_VELOCITY, open_low=True)
    speed_ratio = r.number(m["speed_ratio"], "speed_ratio", 0.0,
                           MAX_LINEAR_VELOCITY / evader_speed, open_low=True)
    name = m["name"]
    if not isinstance(name, str) or not name:
        raise r.fail("name", f"expected a name, got {_shown(name)}")
    poses = tuple(r.pose(p, f"pursuers.start[{i}]") for i, p in enumerate(starts))
    return Scenario(
        name=name, game=str(m.get("game", "pursuit")),
        max_steps=r.count(m["max_steps"], "max_steps", MAX_STEPS),
        speed_ratio=speed_ratio, speed_ratio_mode=mode, evader_speed=evader_speed,
        decide_every=r.count(m.get("decide_every", 1), "decide_every", MAX_PERIOD),
        capture_rule=rule,
        capture_threshold=r.number(capture.get("threshold", 0.33), "capture.threshold", 0.0,
                                   MAX_THRESHOLD, open_low=True),
        circle_radius=r.number(formations.get("circle", 0.2), "formations.circle", 0.0,
                               MAX_RADIUS, open_low=True),
        semicircle_radius=r.number(formations.get("semicircle", 0.3), "formations.semicircle",
                                   0.0, MAX_RADIUS, open_low=True),
        semicircle_geometry=geometry,
        evader_start=r.pose(evader.get("start"), "evader.start"),
        waypoint_period=r.count(evader.get("waypoint_period", 20), "evader.waypoint_period",
                                MAX_PERIOD),
        waypoint_box=box, pursuer_starts=poses,
        energy=r.number(energy.get("initial", 100), "energy.initial", 0.0, MAX_ENERGY),
        energy_per_metre=r.number(energy.get("per_metre", 10), "energy.per_metre", 0.0,
                                  MAX_ENERGY),
    )
