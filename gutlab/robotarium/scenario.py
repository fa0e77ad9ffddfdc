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
from dataclasses import dataclass, replace
from operator import attrgetter
from pathlib import Path
from typing import Any

import numpy as np

from gutlab import schema
from gutlab.errors import did_you_mean
from gutlab.paths import config_file
from gutlab.robotarium.kinematics import ARENA_X, ARENA_Y, MAX_LINEAR_VELOCITY, MAX_ROBOTS
from gutlab.robotarium.obstacles import Region, circle, is_convex_polygon, min_distance, polygon
from gutlab.schema import integer, number, point, points, section, text

ARENA = (ARENA_X, ARENA_Y)
"""The open box every point of a scenario lies in (metres, the Robotarium's arena)."""
ENDS = ("first_lost", "all_lost")
BARRIERS = ("v2", "legacy")
"""The barrier certificates (gutlab.robotarium.control): v2, the official V2 simulator's
create_uni_barrier_certificate_with_boundary; legacy, the older formulation (gain 100,
projection 0.05 m, 0.17 m apart, speeds capped before the QP)."""
REGION_KINDS = ("circle", "polygon")
SINGLE_ONLY = ("waypoint_period", "explorers.speed_boost")
"""Keys only one explorer uses (its level 2 is change_speed / change_direction)."""
TEAM_ONLY = ("explorers.diamond_pace", "explorers.formation_spacing")
"""Keys only a team uses (its level 2 is a formation)."""
WALL_MARGIN = 0.1
"""Closest a robot may start to a wall (m): the certificates keep projected points 0.09 m
(v2) or 0.085 m (legacy) inside the walls."""
START_GAP = 0.2
"""Closest two robots may start (m): more than the 0.15 m safety radius of the official
simulator's barrier certificates, so no start is already a violation."""


@dataclass(frozen=True, kw_only=True)
class Team:
    """What every robot of one side shares."""

    speed: float = number(gt=0, doc="commanded speed (m/s) before the velocity limit")
    energy: float = number(gt=0, doc="full energy level")
    hp: float = number(gt=0, doc="full HP level")
    move_cost: float = number(ge=0, le=100, doc="percent of the full energy per step moved")
    attacked_cost: float = number(ge=0, le=100,
                                  doc="percent of the full HP per attack received")

    @property
    def unit_damage(self) -> float:
        """HP one attack takes from one robot of this side."""
        return self.attacked_cost / 100.0 * self.hp


@dataclass(frozen=True, kw_only=True)
class Explorers(Team):
    """The explorers: a leader and the robots following it."""

    count: int = integer(lo=1, hi=MAX_ROBOTS, doc="explorers, the leader first")
    start: np.ndarray = point(box=ARENA, doc="the leader's start")
    heading: float = number(ge=-math.pi, le=math.pi, doc="the leader's start heading (rad)")
    speed_boost: float | None = number(gt=0, default=None,
                                       doc="one explorer only: change_speed's factor on the speed")
    diamond_pace: float | None = number(gt=0, le=1, default=None,
                                        doc="a team only: the diamond leader's speed fraction")
    formation_spacing: float | None = number(ge=0.2, le=1, default=None,
                                             doc="a team only: formation slot spacing (m)")
    avoid_gain: float = number(ge=0, doc="defend posture: weight of the push away from aliens")


@dataclass(frozen=True, kw_only=True)
class Aliens(Team):
    """The aliens, one per post."""

    posts: np.ndarray = points(box=ARENA, doc="each alien's post (n_aliens, 2)")
    patrol_amplitude: float = number(ge=0, le=0.5, doc="patrol swing in y (m)")
    patrol_period: int = integer(lo=1, doc="steps per patrol oscillation")
    mode_period: int = integer(lo=1, doc="steps between redraws of follow / retreat")
    follow_factor: float = number(ge=0, doc="a follower chases explorers within this x sensing")


@dataclass(frozen=True, kw_only=True)
class Circle:
    """A round obstacle region."""

    center: np.ndarray = point(box=ARENA, doc="the centre")
    radius: float = number(gt=0, doc="the radius (m)")


def _regions(value: Any, at: schema.At) -> tuple[Region, ...]:
    """Obstacle regions: ``{circle: {center, radius}}`` or ``{polygon: [[x, y], ...]}``."""
    if value is None:
        return ()
    if not isinstance(value, list | tuple):
        raise at.error("expected a list of regions ({circle: {center, radius}} or "
                       "{polygon: [[x, y], ...]})")
    regions = []
    for index, item in enumerate(value):
        where = at.child(index)
        if not isinstance(item, Mapping) or len(item) != 1:
            raise where.error("each region is a mapping with one key, circle or polygon")
        (kind, spec), = item.items()
        if kind == "circle":
            c = schema.read(Circle, spec, file=at.file, key=where.child("circle").key)
            regions.append(circle(tuple(c.center), c.radius))
        elif kind == "polygon":
            vertices = schema.read_points(spec, where.child("polygon"), box=ARENA, least=3)
            if not is_convex_polygon(vertices):
                raise where.child("polygon").error("a polygon region must be convex",
                                                   "split a concave region into convex ones")
            regions.append(polygon(vertices))
        else:
            raise where.error(f"unknown region kind {kind!r}",
                              did_you_mean(str(kind), REGION_KINDS) or "circle or polygon")
    return tuple(regions)


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """One Robotarium episode's world and rules: the schema of ``robotarium_*.yaml``."""

    profile: str = text(choices=("robotarium",), doc="the simulator profile")
    name: str | None = text(default=None, doc="the name in result rows (else the file's)")
    description: str | None = text(default=None, doc="one line for people")
    game: str = text(doc="the GUT game this world is played with")
    max_steps: int = integer(lo=1, doc="iterations of the simulator's 0.033 s step")
    velocity_limit: float = number(gt=0, le=MAX_LINEAR_VELOCITY, doc="speed clip (m/s)")
    barrier: str = text(choices=BARRIERS, default="v2",
                        doc="the barrier certificate: v2 (official V2 simulator) or legacy")
    sensing: float = number(gt=0, doc="sensing distance, also the attack range (m)")
    end: str = text(choices=ENDS, doc="first_lost: any explorer lost ends it; all_lost: all")
    goal_radius: float = number(gt=0, doc="won within this distance of the treasure (m)")
    replan_every: int = integer(lo=1, doc="steps between re-decisions while aliens are sensed")
    waypoint_period: int | None = integer(lo=1, default=None,
                                          doc="one explorer only: steps per random waypoint")
    treasure: np.ndarray = point(box=ARENA, doc="the goal")
    explorers: Explorers = section(doc="the explorers")
    aliens: Aliens = section(doc="the aliens")
    obstacles: tuple[Region, ...] = schema.custom(_regions, default=(), doc="simulated regions")
    obstacle_clearance: float | None = number(ge=0.06, le=0.5, default=None,
                                              doc="with regions: projected point to region (m)")
    file: str | None = None

    # the flat names the episode and renderer read
    n_explorers = schema.alias("explorers.count")
    start = schema.alias("explorers.start")
    heading = schema.alias("explorers.heading")
    speed_boost = schema.alias("explorers.speed_boost")
    diamond_pace = schema.alias("explorers.diamond_pace")
    avoid_gain = schema.alias("explorers.avoid_gain")
    posts = schema.alias("aliens.posts")
    patrol_amplitude = schema.alias("aliens.patrol_amplitude")
    patrol_period = schema.alias("aliens.patrol_period")
    mode_period = schema.alias("aliens.mode_period")
    follow_factor = schema.alias("aliens.follow_factor")

    @property
    def formation_spacing(self) -> float:
        """A team's slot spacing (0 for one explorer: no slots to space)."""
        return self.explorers.formation_spacing or 0.0

    @property
    def n_aliens(self) -> int:
        return int(self.posts.shape[0])

    @property
    def multi(self) -> bool:
        """Several explorers: level 2 is a formation, not a manoeuvre."""
        return self.n_explorers > 1

    def check(self) -> Scenario:
        """The rules that tie fields together; returns the scenario itself."""
        at = schema.At(self.file)
        n_e = self.n_explorers
        if n_e + self.n_aliens > MAX_ROBOTS:
            raise at.child("explorers.count").error(
                f"{n_e} explorers and {self.n_aliens} aliens: the Robotarium has "
                f"{MAX_ROBOTS} robots")
        for key in (*SINGLE_ONLY, *TEAM_ONLY, "obstacle_clearance"):
            used = bool(self.obstacles) if key == "obstacle_clearance" else (
                (key in SINGLE_ONLY) == (n_e == 1))
            given = attrgetter(key)(self) is not None
            if used and not given:
                raise at.child(key).error("missing key")
            if given and not used:
                why = ("with no obstacle regions" if key == "obstacle_clearance"
                       else f"with {n_e} explorer(s)")
                raise at.child(key).error(f"nothing uses this key {why}", "remove it")
        self._check_placement(at)
        return self

    def _check_placement(self, at: schema.At) -> None:
        """Starts and posts inside the usable arena, apart, and clear of every region."""
        points = start_positions(self)
        inside = ((np.abs(points[0]) < ARENA_X[1] - WALL_MARGIN)
                  & (np.abs(points[1]) < ARENA_Y[1] - WALL_MARGIN))
        if not inside.all():
            i = int(np.flatnonzero(~inside)[0])
            key = "explorers.start" if i < self.n_explorers else \
                f"aliens.posts[{i - self.n_explorers}]"
            raise at.child(key).error(
                f"robot {i} would start at {points[:, i].round(3).tolist()}, within "
                f"{WALL_MARGIN} m of the arena wall", "move it inward (explorers start in a "
                "triangle behind the leader, formation_spacing apart)")
        gaps = np.hypot(*(points[:, :, None] - points[:, None, :]))
        np.fill_diagonal(gaps, np.inf)
        if gaps.min() < START_GAP:
            raise at.child("aliens.posts").error(
                f"two robots would start less than {START_GAP} m apart",
                "spread the posts and the start")
        if self.obstacles:
            clear = min_distance(self.obstacles, points)
            need = self.obstacle_clearance + 0.05
            if clear.min() < need:
                i = int(np.argmin(clear))
                raise at.child("obstacles").error(
                    f"robot {i} would start {clear[i]:.3f} m from an obstacle region "
                    f"(at least {need:.3f} needed)")
            if min_distance(self.obstacles, self.treasure[:, None])[0] < need:
                raise at.child("treasure").error(
                    "the treasure is inside or next to an obstacle region")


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
    scenario = schema.read(Scenario, schema.plain(mapping), file=source)
    return replace(scenario, name=scenario.name or source or "robotarium", file=source).check()


def start_positions(scenario: Scenario) -> np.ndarray:
    """Every robot's start (2, N): explorers in the triangle behind the leader (a line of four
    would not fit between the start and the wall), then the aliens at their posts."""
    slots = formation_offsets("triangle", scenario.n_explorers, scenario.formation_spacing)
    c, s = math.cos(scenario.heading), math.sin(scenario.heading)
    rotation = np.array([[c, -s], [s, c]])
    explorers = scenario.start[:, None] + rotation @ slots.T
    return np.hstack((explorers, scenario.posts.T))


def load_scenario(name: str) -> Scenario:
    """A named scenario (``robotarium_1v1`` or ``1v1``) or a YAML path, validated."""
    path = config_file("scenario", name, prefix="robotarium_")
    return scenario_config(_read(path), source=str(path))


def _read(path: Path) -> dict[str, Any]:
    """A scenario file as a mapping, without Hydra's ``defaults`` directive (it picks the
    scenario's game when Hydra composes the file; read directly, it is not scenario data)."""
    from omegaconf import OmegaConf

    from gutlab.config_guard import check_config_file

    content = check_config_file(Path(path), group="scenario")  # data, never instructions
    mapping = OmegaConf.to_container(OmegaConf.create(content), resolve=True)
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
