"""Explore scenarios: the typed, validated form of ``conf/scenario/explore_*.yaml``.

Every number the world uses comes from here, and every one must be written in the YAML (the
shared ``explore_base.yaml`` holds the brief's defaults, each with its source), so nothing in
the simulator is a hidden constant. Validation happens once at load time and reports the
file, the dotted key and a did-you-mean, because a typo discovered mid-sweep wastes hours.

A scenario file may start with a Hydra-style ``defaults`` list naming sibling files
(``defaults: [explore_base, _self_]``); :func:`load_scenario` merges them the way Hydra does
(later entries override earlier ones, ``_self_`` is the file's own body), so the same files
work with ``hydra.compose`` and standalone.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from gutlab import schema
from gutlab.errors import ConfigError
from gutlab.paths import config_dir, config_file
from gutlab.schema import integer, number, point, section, text

SCENARIO_DIR = config_dir() / "scenario"
"""Where named scenarios live (``conf/scenario`` of the source tree)."""

DEFEND_LAYOUTS = ("polygon", "rows")
"""How a defending group stands: the paper's regular polygon or the authors' code's rows."""
MAX_AGENTS = 10_000
"""Most explorers or aliens a scenario may ask for: the paper's worlds have 20-30 a side, the
crowd benchmarks reach a few thousand; more would run for hours, not fail."""
MISSING_HINT = "start the file with 'defaults: [explore_base, _self_]'"
"""Every key is written in the YAML: a missing one means the shared base was not included."""


@dataclass(frozen=True, kw_only=True)
class Costs:
    """Per-event costs in percent of the full level (brief §5)."""

    move: float = number(ge=0, doc="energy per step moved")
    attack: float = number(ge=0, doc="energy per attack made")
    attacked: float = number(ge=0, doc="HP per attack received")


@dataclass(frozen=True, kw_only=True)
class ExplorerCosts(Costs):
    """Explorers also pay for talking; aliens do not communicate (brief §5)."""

    communicate: float = number(ge=0, doc="energy per communication round")


@dataclass(frozen=True, kw_only=True)
class Side:
    """The shared physical description of every agent of one side."""

    count: int = integer(hi=MAX_AGENTS, doc="agents on this side")
    radius: float = number(gt=0, doc="body radius")
    speed: float = number(gt=0, doc="units per second, constant")
    perception: float = number(gt=0, doc="sensing radius")
    attack_range: float = number(gt=0, doc="how far an attack reaches")
    energy: float = number(gt=0, doc="full energy level")
    hp: float = number(gt=0, doc="full HP level")
    retreat_hp: float = number(ge=0, doc="an agent with HP at or below this retreats")
    flee_factor: float = number(gt=0, doc="speed multiplier while fleeing")
    costs: Costs = section(doc="per-event costs")


@dataclass(frozen=True, kw_only=True)
class Explorers(Side):
    """The explorers: a side that communicates and starts in formation."""

    communication: float = number(ge=0, doc="communication radius")
    costs: ExplorerCosts = section(doc="per-event costs, communication included")
    start: np.ndarray = point(doc="centre of the starting patrol formation")


@dataclass(frozen=True, kw_only=True)
class Spawn:
    """The box aliens start in, uniformly."""

    center: np.ndarray = point(doc="the box's centre")
    half_size: np.ndarray = point(expected="a pair [half width, half height]",
                                  doc="half the box's width and height")


@dataclass(frozen=True, kw_only=True)
class Patrol:
    """Aliens patrol by oscillating (brief §5 [code])."""

    amplitude: float = number(ge=0, doc="how far an alien swings")
    period: float = number(gt=0, doc="seconds per oscillation")


@dataclass(frozen=True, kw_only=True)
class Aliens(Side):
    """The aliens, and how they execute the actions their policy picks (brief §5 [code])."""

    spawn: Spawn = section(doc="where aliens start")
    patrol: Patrol = section(doc="how aliens patrol")
    attack_distance: float = number(gt=0, doc="attack = close in to within this")
    defend_distance: np.ndarray = point(expected="a pair [min, max]",
                                        doc="defend = keep between min and max away")
    follow_distance: float = number(gt=0, doc="how far behind a dependent alien follows")

    spawn_center = schema.alias("spawn.center")
    spawn_half_size = schema.alias("spawn.half_size")
    patrol_amplitude = schema.alias("patrol.amplitude")
    patrol_period = schema.alias("patrol.period")
    defend_min = property(lambda self: float(self.defend_distance[0]), doc="defend_distance[0]")
    defend_max = property(lambda self: float(self.defend_distance[1]), doc="defend_distance[1]")


@dataclass(frozen=True, kw_only=True)
class Formations:
    """Formation geometry and group behaviour parameters."""

    patrol_spacing: float = number(gt=0, doc="rings of 3 at this radius step")
    attack_spacing: float = number(gt=0, doc="attack triangle row spacing")
    defend: str = text(choices=DEFEND_LAYOUTS, doc="the defend layout")
    defend_spacing: float = number(gt=0, doc="polygon side / rows spacing")
    attack_standoff: float = number(gt=0, doc="triangle apex distance from the target")
    group_offset: float = number(ge=0, doc="sideways offset between sub-groups")
    group_angle: float = number(ge=0, doc="degrees between sub-groups' approach directions")
    lead: float = number(gt=0, doc="a formation's anchor runs this far ahead of its centroid")
    defend_advance: float = number(ge=0, doc="defending groups advance at this fraction of speed")


@dataclass(frozen=True, kw_only=True)
class Arena:
    """The rectangular ground, corner at the origin."""

    width: float = number(gt=0, doc="x extent")
    height: float = number(gt=0, doc="y extent")


@dataclass(frozen=True, kw_only=True)
class Treasure:
    """What the explorers must reach."""

    position: np.ndarray = point(doc="the treasure's centre")
    radius: float = number(gt=0, doc="reached when an explorer's centre is this close")
    guard_radius: float = number(ge=0, doc="a win needs no active alien this close to it")


@dataclass(frozen=True, kw_only=True)
class Navigation:
    """Routing around obstacles."""

    clearance: float = number(ge=0, doc="extra margin kept from obstacle edges")
    replan_every: int = integer(lo=1, doc="steps between re-planning a blocked route")


@dataclass(frozen=True, kw_only=True)
class Physics:
    """pymunk's stepping."""

    substeps: int = integer(lo=1, doc="pymunk steps per world step")
    iterations: int = integer(lo=1, doc="pymunk solver iterations")
    collision_slop: float = number(ge=0, doc="allowed contact overlap")


@dataclass(frozen=True, kw_only=True)
class Decisions:
    """When the sides decide again (0 = only when the perceived set changes)."""

    redecide_every: int = integer(doc="explorers' steps between decisions")
    alien_redecide_every: int = integer(doc="aliens' steps between decisions")


def _polygons(value: Any, at: schema.At) -> tuple[np.ndarray, ...]:
    """Convex polygons (corner lists, or ``{points: corners}``), each made counter-clockwise."""
    if value is None:
        return ()
    if not isinstance(value, list | tuple):
        raise at.error("expected a list of polygons")
    polygons = []
    for i, corners in enumerate(value):
        where = at.child(i)
        if isinstance(corners, Mapping) and set(corners) == {"points"}:
            corners = corners["points"]
        pts = schema.read_points(corners, where, least=3)
        x, y = pts[:, 0], pts[:, 1]
        area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
        if abs(area) < 1e-9:
            raise where.error("polygon has zero area")
        if area < 0:
            pts = pts[::-1].copy()
        edges = np.roll(pts, -1, axis=0) - pts
        cross = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
        if np.any(cross < -1e-9):
            raise where.error("polygon is not convex",
                              "split a concave mountain into several convex polygons")
        polygons.append(pts)
    return tuple(polygons)


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """One Explore world, fully specified: the schema of ``conf/scenario/explore_*.yaml``."""

    profile: str = text(choices=("explore",), doc="the simulator profile")
    name: str = text(doc="the scenario's name in result rows")
    description: str | None = text(default=None, doc="one line for people")
    alien_policy: str = text(doc="the alien policy plugin (brief §7 E1)")
    information: str = text(doc="what explorers know of aliens: the E2 predictor plugin")
    dt: float = number(gt=0, doc="seconds per step")
    max_steps: int = integer(lo=1, doc="the time limit, outcome timeout")
    events_per_step: int = integer(lo=1, doc="cost events (Unity frames) one step stands for")
    stalemate_steps: int = integer(lo=1, doc="steps without a move or an attack that end the "
                                   "episode as a stalemate")
    arena_size: Arena = section(key="arena", doc="the ground")
    goal: Treasure = section(key="treasure", doc="the treasure")
    explorers: Explorers = section(doc="the explorers")
    aliens: Aliens = section(doc="the aliens")
    formations: Formations = section(doc="formation geometry")
    navigation: Navigation = section(doc="routing around obstacles")
    physics: Physics = section(doc="pymunk's stepping")
    decisions: Decisions = section(doc="the decision schedule")
    obstacles: tuple[np.ndarray, ...] = schema.custom(
        _polygons, default=(), doc="convex polygons, counter-clockwise (k, 2)")
    raw: Mapping[str, Any] = field(default_factory=dict)
    """The validated mapping, handed to decision plugins as config."""
    file: str | None = None

    # the flat names the world, behaviour and episode modules read
    arena = property(lambda self: np.array([self.arena_size.width, self.arena_size.height]),
                     doc="(width, height)")
    treasure = schema.alias("goal.position")
    treasure_radius = schema.alias("goal.radius")
    start = schema.alias("explorers.start")
    alien_behaviour = schema.alias("aliens")
    clearance = schema.alias("navigation.clearance")
    replan_every = schema.alias("navigation.replan_every")
    substeps = schema.alias("physics.substeps")
    physics_iterations = schema.alias("physics.iterations")
    collision_slop = schema.alias("physics.collision_slop")
    redecide_every = schema.alias("decisions.redecide_every")
    alien_redecide_every = schema.alias("decisions.alien_redecide_every")

    def with_counts(self, explorers: int, aliens: int) -> Scenario:
        """The same world with other team sizes (benchmarks, scaling studies)."""
        return replace(self, explorers=replace(self.explorers, count=int(explorers)),
                       aliens=replace(self.aliens, count=int(aliens)))

    def check(self) -> Scenario:
        """The rules that tie fields together; returns the scenario itself."""
        at = schema.At(self.file)
        if self.explorers.count < 1:
            raise at.child("explorers.count").error(
                f"expected a positive integer, got {self.explorers.count}",
                "an episode needs at least one explorer")
        lo, hi = self.aliens.defend_distance
        if not 0 <= lo <= hi:
            raise at.child("aliens.defend_distance").error(
                "expected [min, max] with 0 <= min <= max")
        half_size = self.aliens.spawn.half_size
        if np.any(half_size < 0):
            raise at.child("aliens.spawn.half_size").error(
                f"expected a pair of non-negative numbers, got {half_size.tolist()}")
        arena = self.arena
        for key, p in (("treasure.position", self.treasure), ("explorers.start", self.start),
                       ("aliens.spawn.center", self.aliens.spawn.center)):
            if not (0 <= p[0] <= arena[0] and 0 <= p[1] <= arena[1]):
                raise at.child(key).error(f"point {p.tolist()} is outside the arena")
        for i, poly in enumerate(self.obstacles):
            if np.any(poly < 0) or np.any(poly > arena):
                raise at.child("obstacles").child(i).error("obstacle reaches outside the arena")
        return self


def scenario_from_mapping(mapping: Mapping[str, Any], *, file: str | None = None) -> Scenario:
    """Validate a (composed) scenario mapping and build the typed :class:`Scenario`.

    Accepts a plain dict or an OmegaConf config (what Hydra composes). Raises
    :class:`~gutlab.errors.ConfigError` naming ``file`` and the dotted key on any problem.
    """
    data = schema.plain(mapping)
    body = {k: v for k, v in data.items() if k != "defaults"} if isinstance(data, dict) else data
    scenario = schema.read(Scenario, body, file=file, missing=MISSING_HINT)
    return replace(scenario, raw=data, file=file).check()


def _read_yaml(path: Path) -> dict[str, Any]:
    from gutlab.config_guard import check_config_file, read_yaml

    # data, never instructions
    data = read_yaml(check_config_file(path, group="scenario"), file=str(path))
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError("expected a mapping at the top level", file=str(path))
    return data


def _merge(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _merge(dict(out[key]), value)
        else:
            out[key] = value
    return out


def compose_file(path: Path, _seen: tuple[Path, ...] = ()) -> dict[str, Any]:
    """Read a scenario file and merge its ``defaults`` list the way Hydra would."""
    path = path.resolve()
    if path in _seen:
        raise ConfigError("defaults list includes itself", file=str(path), key="defaults")
    data = _read_yaml(path)
    defaults = data.pop("defaults", None) or []
    if not isinstance(defaults, list):
        raise ConfigError("expected a list", file=str(path), key="defaults")
    if "_self_" not in defaults:
        defaults = [*defaults, "_self_"]
    merged: dict[str, Any] = {}
    for entry in defaults:
        if entry == "_self_":
            merged = _merge(merged, data)
            continue
        if not isinstance(entry, str):
            raise ConfigError(
                f"only sibling file names are supported here, got {entry!r}",
                file=str(path),
                key="defaults",
            )
        sibling = path.parent / (entry if entry.endswith(".yaml") else entry + ".yaml")
        if not sibling.exists():
            raise ConfigError(f"no scenario file {sibling.name}", file=str(path), key="defaults")
        merged = _merge(merged, compose_file(sibling, (*_seen, path)))
    return merged


def load_scenario(name_or_path: str | Path, overrides: Mapping[str, Any] | None = None) -> Scenario:
    """Load ``conf/scenario/<name>.yaml`` (or a path), merge defaults and overrides, validate.

    ``overrides`` is a nested mapping merged last (e.g. ``{"aliens": {"count": 40}}``).
    """
    path = config_file("scenario", str(name_or_path), prefix="explore_")
    data = compose_file(path)
    if overrides:
        data = _merge(data, schema.plain(overrides))
    return scenario_from_mapping(data, file=str(path))
