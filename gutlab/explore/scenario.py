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

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from gutlab.errors import ConfigError, did_you_mean
from gutlab.paths import config_dir, config_file

SCENARIO_DIR = config_dir() / "scenario"
"""Where named scenarios live (``conf/scenario`` of the source tree)."""

DEFEND_LAYOUTS = ("polygon", "rows")


@dataclass(frozen=True)
class Costs:
    """Per-event costs in percent of the full level (brief §5)."""

    move: float  # energy per step moved
    communicate: float  # energy per communication round (explorers only; aliens: 0)
    attack: float  # energy per attack made
    attacked: float  # HP per attack received


@dataclass(frozen=True)
class Side:
    """The shared physical description of every agent of one side."""

    count: int
    radius: float
    speed: float
    perception: float
    attack_range: float
    communication: float  # explorers only: aliens do not communicate (0)
    energy: float
    hp: float
    retreat_hp: float
    flee_factor: float
    costs: Costs


@dataclass(frozen=True)
class AlienBehaviour:
    """How aliens execute the actions their policy picks (brief §5 [code])."""

    spawn_center: np.ndarray
    spawn_half_size: np.ndarray
    patrol_amplitude: float
    patrol_period: float
    attack_distance: float
    defend_min: float
    defend_max: float
    follow_distance: float


@dataclass(frozen=True)
class Formations:
    """Formation geometry and group behaviour parameters."""

    patrol_spacing: float
    attack_spacing: float
    defend: str
    defend_spacing: float
    attack_standoff: float
    group_offset: float
    group_angle: float
    lead: float
    defend_advance: float


@dataclass(frozen=True)
class Scenario:
    """One Explore world, fully specified."""

    name: str
    profile: str
    alien_policy: str
    information: str  # what explorers know of aliens (E2 predictor): complete | linear | ...
    dt: float
    max_steps: int
    events_per_step: int  # cost events (Unity frames) one world step stands for
    arena: np.ndarray  # (width, height)
    treasure: np.ndarray  # (2,)
    treasure_radius: float
    start: np.ndarray  # (2,) centre of the explorers' starting formation
    explorers: Side
    aliens: Side
    alien_behaviour: AlienBehaviour
    formations: Formations
    obstacles: tuple[np.ndarray, ...]  # convex polygons, counter-clockwise (k, 2)
    clearance: float
    replan_every: int
    substeps: int
    physics_iterations: int
    collision_slop: float
    redecide_every: int
    alien_redecide_every: int
    raw: Mapping[str, Any]  # the validated mapping, handed to decision plugins as config
    file: str | None = None

    def with_counts(self, explorers: int, aliens: int) -> Scenario:
        """The same world with other team sizes (benchmarks, scaling studies)."""
        from dataclasses import replace

        return replace(
            self,
            explorers=replace(self.explorers, count=int(explorers)),
            aliens=replace(self.aliens, count=int(aliens)),
        )


# --- schema -------------------------------------------------------------------------------

_NUM = "number"
_POS = "positive"
_NONNEG = "non-negative"
MAX_AGENTS = 10_000
"""Most explorers or aliens a scenario may ask for: the paper's worlds have 20-30 a side, the
crowd benchmarks reach a few thousand; more would run for hours, not fail."""
MAX_INTEGER = 10_000_000
"""Largest value of any other integer knob (steps, substeps, schedules): the paper's largest
is 3000 steps."""
_INT = "positive integer"
_NONNEG_INT = "non-negative integer"
_VEC2 = "pair of numbers"
_STR = "string"

_ALIEN_COSTS = {"move": _NONNEG, "attack": _NONNEG, "attacked": _NONNEG}
_SIDE = {
    "count": _NONNEG_INT,
    "radius": _POS,
    "speed": _POS,
    "perception": _POS,
    "attack_range": _POS,
    "energy": _POS,
    "hp": _POS,
    "retreat_hp": _NONNEG,
    "flee_factor": _POS,
    "costs": _ALIEN_COSTS,
}
"""What both sides have; aliens do not communicate (brief §5), so only explorers have a
communication radius and cost."""
SCHEMA: dict[str, Any] = {
    "profile": _STR,
    "name": _STR,
    "description": _STR,
    "alien_policy": _STR,
    "information": _STR,
    "dt": _POS,
    "max_steps": _INT,
    "events_per_step": _INT,
    "arena": {"width": _POS, "height": _POS},
    "treasure": {"position": _VEC2, "radius": _POS},
    "explorers": {**_SIDE, "communication": _NONNEG,
                  "costs": {**_ALIEN_COSTS, "communicate": _NONNEG}, "start": _VEC2},
    "aliens": {
        **_SIDE,
        "spawn": {"center": _VEC2, "half_size": _VEC2},
        "patrol": {"amplitude": _NONNEG, "period": _POS},
        "attack_distance": _POS,
        "defend_distance": _VEC2,
        "follow_distance": _POS,
    },
    "formations": {
        "patrol_spacing": _POS,
        "attack_spacing": _POS,
        "defend": _STR,
        "defend_spacing": _POS,
        "attack_standoff": _POS,
        "group_offset": _NONNEG,
        "group_angle": _NONNEG,
        "lead": _POS,
        "defend_advance": _NONNEG,
    },
    "navigation": {"clearance": _NONNEG, "replan_every": _INT},
    "physics": {"substeps": _INT, "iterations": _INT, "collision_slop": _NONNEG},
    "decisions": {"redecide_every": _NONNEG_INT, "alien_redecide_every": _NONNEG_INT},
    "obstacles": "list of polygons",
}
_OPTIONAL = {"description", "obstacles"}


def _plain(value: Any) -> Any:
    """Plain dicts/lists from OmegaConf containers or any Mapping."""
    if type(value).__module__.startswith("omegaconf"):
        from omegaconf import OmegaConf  # only reached for Hydra-composed configs

        return OmegaConf.to_container(value, resolve=True)
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _check_value(kind: str, value: Any, key: str, file: str | None) -> Any:
    def fail(expected: str) -> ConfigError:
        return ConfigError(f"expected {expected}, got {value!r}", file=file, key=key)

    if kind == _STR:
        if not isinstance(value, str) or not value:
            raise fail("a non-empty string")
        return value
    if kind == _VEC2:
        if (
            not isinstance(value, (list, tuple))
            or len(value) != 2
            or not all(_is_number(v) for v in value)
        ):
            raise fail("a pair of numbers like [500, 400]")
        return np.asarray(value, dtype=float)
    if kind in (_INT, _NONNEG_INT):
        if isinstance(value, bool) or not isinstance(value, int):
            raise fail(f"a {kind}")
        if value < (1 if kind == _INT else 0):
            raise fail(f"a {kind}")
        limit = MAX_AGENTS if key.endswith(".count") else MAX_INTEGER
        if value > limit:
            raise fail(f"a {kind} of at most {limit}")
        return int(value)
    if not _is_number(value):
        raise fail(f"a {kind} number")
    value = float(value)
    if kind == _POS and not value > 0:
        raise fail("a positive number")
    if kind == _NONNEG and not value >= 0:
        raise fail("a non-negative number")
    return value


def _is_number(value: Any) -> bool:
    return (
        isinstance(value, (int, float))
        and not isinstance(value, bool)
        and math.isfinite(float(value))
    )


def _validate(spec: dict[str, Any], data: Any, prefix: str, file: str | None) -> dict[str, Any]:
    if not isinstance(data, Mapping):
        raise ConfigError(
            f"expected a mapping, got {data!r}", file=file, key=prefix.rstrip(".") or None
        )
    out: dict[str, Any] = {}
    for key in data:
        if key == "defaults":
            continue
        if key not in spec:
            raise ConfigError(
                f"unknown key {key!r}",
                file=file,
                key=prefix + str(key),
                suggestion=did_you_mean(str(key), spec) or "known keys: " + ", ".join(spec),
            )
    for key, kind in spec.items():
        full = prefix + key
        if key not in data:
            if not prefix and key in _OPTIONAL:
                continue
            raise ConfigError(
                "missing key",
                file=file,
                key=full,
                suggestion="start the file with 'defaults: [explore_base, _self_]'",
            )
        if isinstance(kind, dict):
            out[key] = _validate(kind, data[key], full + ".", file)
        elif key == "obstacles":
            out[key] = _obstacles(data[key], full, file)
        else:
            out[key] = _check_value(kind, data[key], full, file)
    return out


def _obstacles(value: Any, key: str, file: str | None) -> tuple[np.ndarray, ...]:
    if value is None:
        return ()
    if not isinstance(value, (list, tuple)):
        raise ConfigError("expected a list of polygons", file=file, key=key)
    polygons = []
    for i, poly in enumerate(value):
        where = f"{key}[{i}]"
        points = poly.get("points") if isinstance(poly, Mapping) else poly
        if (
            not isinstance(points, (list, tuple))
            or len(points) < 3
            or not all(
                isinstance(p, (list, tuple)) and len(p) == 2 and all(_is_number(c) for c in p)
                for p in points
            )
        ):
            raise ConfigError(
                "expected a polygon: a list of at least three [x, y] corners",
                file=file,
                key=where,
            )
        pts = np.asarray(points, dtype=float)
        area = 0.5 * float(
            np.sum(pts[:, 0] * np.roll(pts[:, 1], -1) - np.roll(pts[:, 0], -1) * pts[:, 1])
        )
        if abs(area) < 1e-9:
            raise ConfigError("polygon has zero area", file=file, key=where)
        if area < 0:
            pts = pts[::-1].copy()
        edges = np.roll(pts, -1, axis=0) - pts
        cross = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
        if np.any(cross < -1e-9):
            raise ConfigError(
                "polygon is not convex",
                file=file,
                key=where,
                suggestion="split a concave mountain into several convex polygons",
            )
        polygons.append(pts)
    return tuple(polygons)


def _side(d: dict[str, Any]) -> Side:
    return Side(
        count=d["count"],
        radius=d["radius"],
        speed=d["speed"],
        perception=d["perception"],
        attack_range=d["attack_range"],
        communication=d.get("communication", 0.0),
        energy=d["energy"],
        hp=d["hp"],
        retreat_hp=d["retreat_hp"],
        flee_factor=d["flee_factor"],
        costs=Costs(**{"communicate": 0.0, **d["costs"]}),
    )


def scenario_from_mapping(mapping: Mapping[str, Any], *, file: str | None = None) -> Scenario:
    """Validate a (composed) scenario mapping and build the typed :class:`Scenario`.

    Accepts a plain dict or an OmegaConf config (what Hydra composes). Raises
    :class:`~gutlab.errors.ConfigError` naming ``file`` and the dotted key on any problem.
    """
    data = _plain(mapping)
    v = _validate(SCHEMA, data, "", file)
    if v["profile"] != "explore":
        raise ConfigError(
            f"profile {v['profile']!r} is not an Explore scenario",
            file=file,
            key="profile",
            suggestion="use profile: explore",
        )
    forms = v["formations"]
    if forms["defend"] not in DEFEND_LAYOUTS:
        raise ConfigError(
            f"unknown defend layout {forms['defend']!r}",
            file=file,
            key="formations.defend",
            suggestion=did_you_mean(forms["defend"], DEFEND_LAYOUTS)
            or "expected one of " + ", ".join(DEFEND_LAYOUTS),
        )
    al = v["aliens"]
    lo, hi = (float(x) for x in al["defend_distance"])
    if not 0 <= lo <= hi:
        raise ConfigError(
            "expected [min, max] with 0 <= min <= max", file=file, key="aliens.defend_distance"
        )
    arena = np.array([v["arena"]["width"], v["arena"]["height"]])
    for key, point in (
        ("treasure.position", v["treasure"]["position"]),
        ("explorers.start", v["explorers"]["start"]),
        ("aliens.spawn.center", al["spawn"]["center"]),
    ):
        if not (0 <= point[0] <= arena[0] and 0 <= point[1] <= arena[1]):
            raise ConfigError(f"point {point.tolist()} is outside the arena", file=file, key=key)
    for i, poly in enumerate(v.get("obstacles", ())):
        if np.any(poly < 0) or np.any(poly > arena):
            raise ConfigError(
                "obstacle reaches outside the arena", file=file, key=f"obstacles[{i}]"
            )
    if v["explorers"]["count"] < 1:
        raise ConfigError(f"expected a positive integer, got {v['explorers']['count']}",
                          file=file, key="explorers.count",
                          suggestion="an episode needs at least one explorer")
    return Scenario(
        name=v["name"],
        profile=v["profile"],
        alien_policy=v["alien_policy"],
        information=v["information"],
        dt=v["dt"],
        max_steps=v["max_steps"],
        events_per_step=v["events_per_step"],
        arena=arena,
        treasure=v["treasure"]["position"],
        treasure_radius=v["treasure"]["radius"],
        start=v["explorers"]["start"],
        explorers=_side(v["explorers"]),
        aliens=_side(al),
        alien_behaviour=AlienBehaviour(
            spawn_center=al["spawn"]["center"],
            spawn_half_size=np.abs(al["spawn"]["half_size"]),
            patrol_amplitude=al["patrol"]["amplitude"],
            patrol_period=al["patrol"]["period"],
            attack_distance=al["attack_distance"],
            defend_min=lo,
            defend_max=hi,
            follow_distance=al["follow_distance"],
        ),
        formations=Formations(**forms),
        obstacles=tuple(v.get("obstacles", ())),
        clearance=v["navigation"]["clearance"],
        replan_every=v["navigation"]["replan_every"],
        substeps=v["physics"]["substeps"],
        physics_iterations=v["physics"]["iterations"],
        collision_slop=v["physics"]["collision_slop"],
        redecide_every=v["decisions"]["redecide_every"],
        alien_redecide_every=v["decisions"]["alien_redecide_every"],
        raw=data,
        file=file,
    )


def _read_yaml(path: Path) -> dict[str, Any]:
    import yaml

    from gutlab.config_guard import check_config_file

    text = check_config_file(path, group="scenario")  # data, never instructions
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"not valid YAML: {exc}", file=str(path)) from None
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
        data = _merge(data, _plain(overrides))
    return scenario_from_mapping(data, file=str(path))
