"""Robotarium scenarios: the typed, validated form of ``conf/scenario/robotarium_*.yaml``.

Every number an episode uses is written in the YAML with its source, so nothing in the episode
is a hidden constant and a sweep can override any of them (``scenario.sensing=0.5``). The
mapping is checked once, before the first step, and every problem is one
:class:`~gutlab.errors.ConfigError` naming the file, the dotted key and a did-you-mean: a typo
found after 5000 iterations of a sweep wastes the sweep.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gutlab.errors import ConfigError, did_you_mean
from gutlab.paths import config_file
from gutlab.robotarium.kinematics import ARENA_X, ARENA_Y, MAX_LINEAR_VELOCITY, MAX_ROBOTS
from gutlab.robotarium.obstacles import Region, circle, is_convex_polygon, min_distance, polygon

"""Where the named scenarios live in a source checkout."""

TOP_KEYS = (
    "profile", "name", "description", "game", "max_steps", "velocity_limit", "sensing",
    "end", "goal_radius", "replan_every", "waypoint_period", "treasure", "explorers", "aliens",
    "obstacles", "obstacle_clearance",
)
EXPLORER_KEYS = (
    "count", "start", "heading", "speed", "speed_boost", "diamond_pace", "formation_spacing",
    "energy", "hp", "move_cost", "attacked_cost", "avoid_gain",
)
ALIEN_KEYS = (
    "posts", "speed", "energy", "hp", "move_cost", "attacked_cost", "patrol_amplitude",
    "patrol_period", "mode_period", "follow_factor",
)
ENDS = ("first_lost", "all_lost")
SINGLE_ONLY = ("waypoint_period", "explorers.speed_boost")
"""Keys only one explorer uses (its level 2 is change_speed / change_direction)."""
TEAM_ONLY = ("explorers.diamond_pace", "explorers.formation_spacing")
"""Keys only a team uses (its level 2 is a formation)."""


@dataclass(frozen=True)
class Team:
    """What every robot of one side shares."""

    speed: float  # commanded speed (m/s) before the velocity limit
    energy: float  # full energy level
    hp: float  # full HP level
    move_cost: float  # percent of the full energy per step moved
    attacked_cost: float  # percent of the full HP per attack received

    @property
    def unit_damage(self) -> float:
        """HP one attack takes from one robot of this side."""
        return self.attacked_cost / 100.0 * self.hp


@dataclass(frozen=True)
class Scenario:
    """One Robotarium episode's world and rules, fully specified."""

    name: str
    game: str
    max_steps: int
    velocity_limit: float
    sensing: float
    end: str  # "first_lost": any explorer lost ends it; "all_lost": only the whole team
    goal_radius: float
    replan_every: int
    waypoint_period: int | None  # one explorer only (None for a team)
    treasure: np.ndarray  # (2,)
    n_explorers: int
    start: np.ndarray  # (2,) leader's start
    heading: float
    speed_boost: float | None  # one explorer only
    diamond_pace: float | None  # a team only
    formation_spacing: float  # a team only (0 for one explorer: no slots to space)
    avoid_gain: float
    explorers: Team
    aliens: Team
    posts: np.ndarray  # (n_aliens, 2)
    patrol_amplitude: float
    patrol_period: int
    mode_period: int
    follow_factor: float
    obstacles: tuple[Region, ...]
    obstacle_clearance: float | None  # only with obstacle regions
    file: str | None = None

    @property
    def n_aliens(self) -> int:
        return int(self.posts.shape[0])

    @property
    def multi(self) -> bool:
        """Several explorers: level 2 is a formation, not a manoeuvre."""
        return self.n_explorers > 1


class _Reader:
    """Typed access to one mapping with errors that name the file and the dotted key."""

    def __init__(self, mapping: Any, *, file: str | None, key: str, allowed: tuple[str, ...]):
        self.file = file
        self.key = key
        if not isinstance(mapping, Mapping):
            raise ConfigError(f"expected a mapping, got {type(mapping).__name__}", file=file,
                              key=key or None)
        for name in mapping:
            if name not in allowed:
                raise ConfigError(f"unknown key {name!r}", file=file, key=self._at(str(name)),
                                  suggestion=did_you_mean(str(name), allowed)
                                  or f"allowed keys: {', '.join(allowed)}")
        self.mapping = mapping

    def _at(self, name: str) -> str:
        return f"{self.key}.{name}" if self.key else name

    def _get(self, name: str) -> Any:
        if name not in self.mapping or self.mapping[name] is None:
            raise ConfigError("missing required key", file=self.file, key=self._at(name))
        return self.mapping[name]

    def number(self, name: str, *, low: float = -math.inf, high: float = math.inf,
               strict_low: bool = False) -> float:
        value = self._get(name)
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(
                value):
            raise ConfigError(f"expected a finite number, got {value!r}", file=self.file,
                              key=self._at(name))
        if value < low or value > high or (strict_low and value <= low):
            sign = ">" if strict_low else ">="
            raise ConfigError(f"expected a number {sign} {low:g} and <= {high:g}, got {value!r}",
                              file=self.file, key=self._at(name))
        return float(value)

    def integer(self, name: str, *, low: int = 0, high: int = 10**9) -> int:
        value = self._get(name)
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise ConfigError(f"expected a whole number in [{low}, {high}], got {value!r}",
                              file=self.file, key=self._at(name))
        return int(value)

    def text(self, name: str, choices: tuple[str, ...] | None = None) -> str:
        value = self._get(name)
        if not isinstance(value, str) or (choices is not None and value not in choices):
            raise ConfigError(f"expected one of {', '.join(choices)}, got {value!r}"
                              if choices else f"expected a string, got {value!r}",
                              file=self.file, key=self._at(name),
                              suggestion=did_you_mean(str(value), choices or ()))
        return value

    def point(self, name: str, value: Any = None, key: str | None = None) -> np.ndarray:
        value = self._get(name) if value is None else value
        key = key or self._at(name)
        if (isinstance(value, str) or not hasattr(value, "__len__") or len(value) != 2
                or any(isinstance(c, bool) or not isinstance(c, int | float) for c in value)):
            raise ConfigError(f"expected a point [x, y], got {value!r}", file=self.file, key=key)
        p = np.asarray(value, dtype=float)
        if not (ARENA_X[0] < p[0] < ARENA_X[1] and ARENA_Y[0] < p[1] < ARENA_Y[1]):
            raise ConfigError(f"point {list(value)} is outside the {ARENA_X[1] * 2:g} m x "
                              f"{ARENA_Y[1] * 2:g} m arena (x in {ARENA_X}, y in {ARENA_Y})",
                              file=self.file, key=key)
        return p

    def sub(self, name: str, allowed: tuple[str, ...]) -> _Reader:
        return _Reader(self._get(name), file=self.file, key=self._at(name), allowed=allowed)


def _team(r: _Reader) -> Team:
    return Team(
        speed=r.number("speed", low=0.0, strict_low=True),
        energy=r.number("energy", low=0.0, strict_low=True),
        hp=r.number("hp", low=0.0, strict_low=True),
        move_cost=r.number("move_cost", low=0.0, high=100.0),
        attacked_cost=r.number("attacked_cost", low=0.0, high=100.0),
    )


def _regions(value: Any, r: _Reader) -> tuple[Region, ...]:
    key = r._at("obstacles")
    if value is None:
        return ()
    if isinstance(value, str | Mapping) or not hasattr(value, "__iter__"):
        raise ConfigError("expected a list of regions ({circle: {center, radius}} or "
                          "{polygon: [[x, y], ...]})", file=r.file, key=key)
    regions = []
    for index, item in enumerate(value):
        where = f"{key}[{index}]"
        if not isinstance(item, Mapping) or len(item) != 1:
            raise ConfigError("each region is a mapping with one key, circle or polygon",
                              file=r.file, key=where)
        (kind, spec), = item.items()
        if kind == "circle":
            c = _Reader(spec, file=r.file, key=f"{where}.circle", allowed=("center", "radius"))
            regions.append(circle(tuple(c.point("center")), c.number("radius", low=0.0,
                                                                       strict_low=True)))
        elif kind == "polygon":
            if isinstance(spec, str) or not hasattr(spec, "__len__"):
                raise ConfigError("expected a list of vertices [[x, y], ...]", file=r.file,
                                  key=f"{where}.polygon")
            vertices = np.array([r.point("", v, key=f"{where}.polygon[{j}]")
                                 for j, v in enumerate(spec)])
            if not is_convex_polygon(vertices):
                raise ConfigError("a polygon region must be convex with at least 3 vertices",
                                  file=r.file, key=f"{where}.polygon",
                                  suggestion="split a concave region into convex ones")
            regions.append(polygon(vertices))
        else:
            raise ConfigError(f"unknown region kind {kind!r}", file=r.file, key=where,
                              suggestion=did_you_mean(str(kind), ("circle", "polygon"))
                              or "circle or polygon")
    return tuple(regions)


def formation_offsets(name: str, n: int, spacing: float) -> np.ndarray:
    """Slot offsets (n, 2) in the leader's frame (+x toward the leader's target), leader first.

    triangle: the complete graph of 4, i.e. three vertices and the centroid, the leader at the
    front vertex; diamond: the leader ahead of a triangle of the followers; line: a column
    behind the leader (the patrol line, narrow enough to pass between regions).
    """
    s = spacing
    shapes = {
        "triangle": [(0.0, 0.0), (-0.866 * s, 0.0), (-1.299 * s, 0.75 * s),
                     (-1.299 * s, -0.75 * s)],
        "diamond": [(0.0, 0.0), (-s, 0.5 * s), (-s, -0.5 * s), (-1.866 * s, 0.0)],
        "line": [(-i * s, 0.0) for i in range(max(n, 1))],
    }
    slots = list(shapes[name])
    while len(slots) < n:  # more followers than the shape holds: extend the column
        slots.append((slots[-1][0] - s, 0.0))
    return np.asarray(slots[:n], dtype=float)


def scenario_config(mapping: Mapping[str, Any], *, source: str | None = None) -> Scenario:
    """Validate a scenario mapping (as composed by Hydra) into a :class:`Scenario`."""
    top = _Reader(mapping, file=source, key="", allowed=TOP_KEYS)
    profile = mapping.get("profile", "robotarium")
    if profile != "robotarium":
        raise ConfigError(f"this is a {profile!r} scenario, not a robotarium one", file=source,
                          key="profile")
    ex = top.sub("explorers", EXPLORER_KEYS)
    al = top.sub("aliens", ALIEN_KEYS)
    limit = top.number("velocity_limit", low=0.0, high=MAX_LINEAR_VELOCITY, strict_low=True)
    posts_raw = al._get("posts")
    if isinstance(posts_raw, str) or not hasattr(posts_raw, "__len__") or not posts_raw:
        raise ConfigError("expected a non-empty list of points [[x, y], ...]", file=source,
                          key="aliens.posts")
    posts = np.array([al.point("", p, key=f"aliens.posts[{i}]")
                      for i, p in enumerate(posts_raw)])
    n_e = ex.integer("count", low=1, high=MAX_ROBOTS)
    if n_e + len(posts) > MAX_ROBOTS:
        raise ConfigError(f"{n_e} explorers and {len(posts)} aliens: the Robotarium has "
                          f"{MAX_ROBOTS} robots", file=source, key="explorers.count")
    regions = _regions(mapping.get("obstacles"), top)
    unused = [*(TEAM_ONLY if n_e == 1 else SINGLE_ONLY),
              *(() if regions else ("obstacle_clearance",))]
    for key in unused:
        *parent, last = key.split(".")
        if last in (mapping[parent[0]] if parent else mapping):
            why = ("with no obstacle regions" if key == "obstacle_clearance"
                   else f"with {n_e} explorer(s)")
            raise ConfigError(f"nothing uses this key {why}", file=source, key=key,
                              suggestion="remove it")
    single = n_e == 1
    scenario = Scenario(
        name=str(mapping.get("name") or source or "robotarium"),
        game=top.text("game"),
        max_steps=top.integer("max_steps", low=1),
        velocity_limit=limit,
        sensing=top.number("sensing", low=0.0, strict_low=True),
        end=top.text("end", ENDS),
        goal_radius=top.number("goal_radius", low=0.0, strict_low=True),
        replan_every=top.integer("replan_every", low=1),
        waypoint_period=top.integer("waypoint_period", low=1) if single else None,
        treasure=top.point("treasure"),
        n_explorers=n_e,
        start=ex.point("start"),
        heading=ex.number("heading", low=-math.pi, high=math.pi),
        speed_boost=ex.number("speed_boost", low=0.0, strict_low=True) if single else None,
        diamond_pace=(None if single
                      else ex.number("diamond_pace", low=0.0, high=1.0, strict_low=True)),
        formation_spacing=0.0 if single else ex.number("formation_spacing", low=0.2, high=1.0),
        avoid_gain=ex.number("avoid_gain", low=0.0),
        explorers=_team(ex),
        aliens=_team(al),
        posts=posts,
        patrol_amplitude=al.number("patrol_amplitude", low=0.0, high=0.5),
        patrol_period=al.integer("patrol_period", low=1),
        mode_period=al.integer("mode_period", low=1),
        follow_factor=al.number("follow_factor", low=0.0),
        obstacles=regions,
        obstacle_clearance=(top.number("obstacle_clearance", low=0.06, high=0.5)
                            if regions else None),
        file=source,
    )
    _check_placement(scenario)
    return scenario


def start_positions(scenario: Scenario) -> np.ndarray:
    """Every robot's start (2, N): explorers in the triangle behind the leader (a line of four
    would not fit between the start and the wall), then the aliens at their posts."""
    slots = formation_offsets("triangle", scenario.n_explorers, scenario.formation_spacing)
    c, s = math.cos(scenario.heading), math.sin(scenario.heading)
    rotation = np.array([[c, -s], [s, c]])
    explorers = scenario.start[:, None] + rotation @ slots.T
    return np.hstack((explorers, scenario.posts.T))


def _check_placement(scenario: Scenario) -> None:
    """Starts and posts inside the usable arena, apart, and clear of every region."""
    points = start_positions(scenario)
    margin = 0.1  # the certificate keeps projected points 0.085 m inside the walls
    inside = ((np.abs(points[0]) < ARENA_X[1] - margin)
              & (np.abs(points[1]) < ARENA_Y[1] - margin))
    if not inside.all():
        i = int(np.flatnonzero(~inside)[0])
        key = "explorers.start" if i < scenario.n_explorers else \
            f"aliens.posts[{i - scenario.n_explorers}]"
        raise ConfigError(f"robot {i} would start at {points[:, i].round(3).tolist()}, within "
                          f"{margin} m of the arena wall", file=scenario.file, key=key,
                          suggestion="move it inward (explorers start in a triangle behind "
                          "the leader, formation_spacing apart)")
    gaps = np.hypot(*(points[:, :, None] - points[:, None, :]))
    np.fill_diagonal(gaps, np.inf)
    if gaps.min() < 0.2:
        raise ConfigError("two robots would start less than 0.2 m apart", file=scenario.file,
                          key="aliens.posts", suggestion="spread the posts and the start")
    if scenario.obstacles:
        clear = min_distance(scenario.obstacles, points)
        need = scenario.obstacle_clearance + 0.05
        if clear.min() < need:
            i = int(np.argmin(clear))
            raise ConfigError(f"robot {i} would start {clear[i]:.3f} m from an obstacle region "
                              f"(at least {need:.3f} needed)", file=scenario.file,
                              key="obstacles")
        if min_distance(scenario.obstacles, scenario.treasure[:, None])[0] < need:
            raise ConfigError("the treasure is inside or next to an obstacle region",
                              file=scenario.file, key="treasure")


def load_scenario(name: str) -> Scenario:
    """A named scenario (``robotarium_1v1`` or ``1v1``) or a YAML path, validated."""

    path = config_file("scenario", name, prefix="robotarium_")
    return scenario_config(_read(path), source=str(path))


def _read(path: Path) -> dict[str, Any]:
    """A scenario file as a mapping, without Hydra's ``defaults`` directive (it picks the
    scenario's game when Hydra composes the file; read directly, it is not scenario data)."""
    from omegaconf import OmegaConf

    from gutlab.config_guard import check_config_file

    text = check_config_file(Path(path), group="scenario")  # data, never instructions
    mapping = OmegaConf.to_container(OmegaConf.create(text), resolve=True)
    mapping.pop("defaults", None)
    return mapping


def scenario_mapping(name: str, **overrides: Any) -> dict[str, Any]:
    """The raw mapping of a named scenario with top-level or dotted overrides
    (``{"aliens.speed": 0.2}``): what a test or a notebook passes to ``run``."""

    mapping = _read(config_file("scenario", name, prefix="robotarium_"))
    for key, value in overrides.items():
        target = mapping
        *parents, last = key.split(".")
        for part in parents:
            target = target[part]
        target[last] = value
    return mapping
