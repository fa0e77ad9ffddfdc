"""``gutlab fit``: the game's free coefficients fitted to the world (empirical game analysis).

The paper gives each level's payoff *form* but not its coefficients. This module estimates
every measured level's payoff matrix by simulating the world (the domain's engagements,
:meth:`gutlab.domain.Domain.engage`) on a designed set of states, and fits the params the
game's ``fit:`` section names to those estimates (Wellman 2006, "Methods for empirical
game-theoretic analysis").

The plan, per design state and per level with a ``measure:``:

- *parent path*: the levels above are played as the source game decides at that state (the
  ally's executed path, the adversary's most probable equilibrium strategy of each of those
  sub-games; above a ``branch: cell`` level, the column the decision's leaf names);
- *cells*: every (ally strategy, adversary strategy) pair of the level; the levels below are
  played as the source game's sub-games under the cell's ally strategy (and its adversary
  strategy, where the level below is ``branch: cell``) say (both sides' most probable
  equilibrium strategy);
- ``samples`` engagements per cell, engagement ``s`` of cell ``(level, g, k)`` at state
  ``i`` seeded by ``SeedSequence(seed, spawn_key=(i, level, g, k, s))``; the cell's mean and
  standard error (SE) of the level's measure.

The fit minimises the SE-weighted residuals (prediction - mean) / SE over the training states
with ``scipy.optimize.least_squares`` within the declared bounds. A SE is floored at the
pooled SE of its level's cells, their root mean square (a cell whose few samples agree by
chance, SE 0, would otherwise weigh infinitely, and with few samples many do: a fight both
sides avoid costs nothing every time; see :func:`floored_se` when every SE is 0). Held-out states
(``holdout``) are not fitted: there the report's ``agreement`` is, of the sub-games whose
empirical matrix tells the ally's strategies apart by more than the level's SE floor
(``informative_subgames``), the share where the fitted game's equilibrium ally strategy is
an equilibrium strategy of the empirical matrix up to that floor (:func:`agreement`).
Observed bindings (a level's ``observe:``) take the mean of the values the
engagements measured at their start. A game's draws are solved and fitted at their means,
never at a seed's draw (an engagement plays fixed strategies and solves nothing), so a fit
cannot meet the NaN a normal draw can give a payoff mid-run.

Files under ``fit.out`` (DIR): ``fit.json`` (the run's identity: a rerun with other inputs
is refused), ``samples/<cell>/result.json`` (one per finished cell, written by atomic
rename: a rerun reuses them), ``empirical.json``, ``game/<game>_fitted.yaml`` (never over an
existing file; DIR works as a ``--config-dir``), ``report.json``, ``report.md``, ``fit.png``.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from gutlab.errors import ConfigError, GutlabError, did_you_mean

FIT_KEYS = ("params", "ranges", "integer", "design", "states", "samples", "seed", "steps",
            "holdout")
"""The keys of a game's ``fit:`` section."""
DESIGNS = ("lhs", "grid")
"""How design states are drawn: a seeded Latin hypercube (scipy.stats.qmc), or a grid of the
same number of points (at least 2) per range, so ``states`` must be a d-th power over d
ranges (see :func:`grid_points`)."""
OVERRIDE_KEYS = ("states", "samples", "seed", "steps", "holdout", "design", "out")
"""What ``gutlab fit fit.KEY=VALUE`` may set (``out``: the output folder)."""
MAX_FIT_STATES = 10_000
"""Most design states (the issue's default design: 40); ten thousand states of the paper's
19 cells are hours of simulation, not a failure."""
MAX_FIT_SAMPLES = 10_000
"""Most engagements per cell (the issue: 8)."""
MAX_FIT_STEPS = 100_000
"""Longest engagement in world steps (an Explore episode is at most 3000)."""
MAX_ENGAGEMENTS = 10_000_000
"""Most engagements one fit may ask for (states x cells x samples; the default about 2000)."""
MAX_FIT_SEED = 2**63 - 1
"""Largest fit seed, as for ``seed=`` of a run."""
NONFINITE_RESIDUAL = 1e6
"""The weighted residual of a cell whose prediction is not a finite number at some trial
params: far beyond any real residual (they are in standard errors), so the optimiser leaves
that region instead of failing."""
MIN_SE = 1e-12
"""A standard error at or below this counts as 0 (see :func:`floored_se`)."""
CELL_SEPARATOR = ".vs."
"""How the tree names a parent cell in a path (:data:`gutlab.tree.CELL_SEPARATOR`, which
this module cannot import: the tree imports it to check a ``fit:`` section; a test keeps
the two equal)."""
SAMPLES_DIR = "samples"
"""The folder of finished cells under ``fit.out``."""


@dataclass(frozen=True)
class FitSpec:
    """A checked ``fit:`` section (with any command-line overrides applied)."""

    params: Mapping[str, tuple[float, float]]
    ranges: Mapping[str, tuple[float, float]]
    integer: tuple[str, ...]
    design: str = "lhs"
    states: int = 24
    samples: int = 4
    seed: int = 0
    steps: int = 300
    holdout: float = 0.25
    file: str | None = None


COMMAND_LINE = " on the command line"
"""Said after the value of a ``gutlab fit fit.KEY=VALUE`` override in its error, which names
no file: the game file did not hold the value."""


def _origin(file: str | None, command_line: bool) -> tuple[str | None, str]:
    """Where a setting came from: (the file to name, the words after its value)."""
    return (None, COMMAND_LINE) if command_line else (file, "")


def _example(key: str, value: Any, command_line: bool) -> str:
    """How to write ``key`` right where it was written: ``fit.states=4`` or ``states: 4``."""
    return f"for example {key}={value}" if command_line else \
        f"for example {key.split('.')[-1]}: {value}"


def _count(value: Any, *, file: str | None, key: str, limit: int, minimum: int = 1,
           command_line: bool = False) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not minimum <= value <= limit:
        file, said = _origin(file, command_line)
        raise ConfigError(f"expected a whole number in [{minimum}, {limit}], got "
                          f"{value!r:.40}{said}", file=file, key=key,
                          suggestion=_example(key, max(minimum, 4), command_line))
    return value


def _bounds(value: Any, *, file: str | None, key: str) -> tuple[float, float]:
    ok = (isinstance(value, Sequence) and not isinstance(value, str) and len(value) == 2
          and all(not isinstance(v, bool) and isinstance(v, int | float) and math.isfinite(v)
                  for v in value) and value[0] <= value[1])
    if not ok:
        raise ConfigError(f"expected [low, high] with low <= high, got {value!r:.60}",
                          file=file, key=key, suggestion="for example [0.0, 10.0]")
    return float(value[0]), float(value[1])


def check_fit_section(raw: Any, tree: Any) -> FitSpec:
    """The game's ``fit:`` section, checked against the tree's params and state variables."""
    file = tree.source
    if not isinstance(raw, Mapping):
        raise ConfigError(f"expected a mapping, got {type(raw).__name__}", file=file,
                          key="fit", suggestion="fit: {params: {a1: [0, 10]}, ranges: ...}")
    for name in raw:
        if name not in FIT_KEYS:
            raise ConfigError(f"unknown key {str(name)[:40]!r}", file=file, key=f"fit.{name}",
                              suggestion=did_you_mean(str(name), FIT_KEYS)
                              or f"allowed keys: {', '.join(FIT_KEYS)}")
    for section in ("params", "ranges"):
        if not isinstance(raw.get(section) or {}, Mapping):
            raise ConfigError(f"expected a mapping of names to [low, high], got "
                              f"{type(raw[section]).__name__}", file=file, key=f"fit.{section}",
                              suggestion="for example {a1: [0.0, 10.0]}")
    params = {}
    for name, value in (raw.get("params") or {}).items():
        if name not in tree.params:
            raise ConfigError(f"{str(name)[:40]!r} is not a param of the game", file=file,
                              key=f"fit.params.{name}",
                              suggestion=did_you_mean(str(name), tree.params)
                              or "fit the game's params only")
        lo, hi = _bounds(value, file=file, key=f"fit.params.{name}")
        if not lo <= tree.params[name] <= hi:
            raise ConfigError(f"the game's value {tree.params[name]:g} is outside the bounds "
                              f"[{lo:g}, {hi:g}]", file=file, key=f"fit.params.{name}",
                              suggestion="the fit starts from the game's value")
        params[name] = (lo, hi)
    ranges = {}
    for name, value in (raw.get("ranges") or {}).items():
        if name not in tree.state:
            raise ConfigError(f"{str(name)[:40]!r} is not a state variable of the game",
                              file=file, key=f"fit.ranges.{name}",
                              suggestion=did_you_mean(str(name), tree.state)
                              or f"declared: {', '.join(tree.state)}")
        ranges[name] = _bounds(value, file=file, key=f"fit.ranges.{name}")
    integer = raw.get("integer") or []
    if not isinstance(integer, Sequence) or isinstance(integer, str):
        raise ConfigError("expected a list of state variables", file=file, key="fit.integer",
                          suggestion="integer: [n, m]")
    for name in integer:
        if name not in ranges:
            raise ConfigError(f"{str(name)[:40]!r} has no range", file=file,
                              key="fit.integer", suggestion="list ranged variables only")
        if any(bound != round(bound) for bound in ranges[name]):
            raise ConfigError(f"a whole-number variable needs whole bounds, got "
                              f"[{ranges[name][0]:g}, {ranges[name][1]:g}]", file=file,
                              key=f"fit.ranges.{name}", suggestion="for example [1, 8]")
    spec = FitSpec(params, ranges, tuple(integer), file=file)
    return apply_overrides(spec, {k: v for k, v in raw.items()
                                  if k not in ("params", "ranges", "integer")})


def apply_overrides(spec: FitSpec, values: Mapping[str, Any], *, command_line: bool = False
                    ) -> FitSpec:
    """``spec`` with the scalar settings in ``values`` (design, states, ... holdout): the
    game's ``fit:`` section, or with ``command_line`` the ``fit.KEY=VALUE`` overrides, whose
    errors say so and name no file."""
    file, said = _origin(spec.file, command_line)
    changes: dict[str, Any] = {}
    for name, value in values.items():
        key = f"fit.{name}"
        if name == "design":
            if value not in DESIGNS:
                raise ConfigError(f"unknown design {str(value)[:40]!r}{said}", file=file,
                                  key=key, suggestion=f"one of {', '.join(DESIGNS)}")
            changes[name] = value
        elif name in ("states", "samples", "steps"):
            limit = {"states": MAX_FIT_STATES, "samples": MAX_FIT_SAMPLES,
                     "steps": MAX_FIT_STEPS}[name]
            changes[name] = _count(value, file=spec.file, key=key, limit=limit,
                                   command_line=command_line)
        elif name == "seed":
            changes[name] = _count(value, file=spec.file, key=key, limit=MAX_FIT_SEED,
                                   minimum=0, command_line=command_line)
        elif name == "holdout":
            if (isinstance(value, bool) or not isinstance(value, int | float)
                    or not 0 <= value < 1):
                raise ConfigError(f"expected a share in [0, 1), got {value!r:.40}{said}",
                                  file=file, key=key, suggestion=_example(key, 0.25,
                                                                          command_line)
                                  + " keeps a quarter of the states for the agreement")
            changes[name] = float(value)
        else:
            raise ConfigError(f"unknown key {str(name)[:40]!r}{said}", file=file, key=key,
                              suggestion=did_you_mean(str(name), OVERRIDE_KEYS)
                              or f"one of {', '.join(OVERRIDE_KEYS)}")
    checked = replace(spec, **changes)
    if checked.design == "grid":
        # blame the setting that made the grid: an override of states or design, else the file
        grid_points(checked, command_line=command_line and bool({"states", "design"}
                                                                 & set(changes)))
    return checked


# -- the design -------------------------------------------------------------------------------


def grid_points(spec: FitSpec, *, command_line: bool = False) -> int:
    """The points per range of a grid design: ``states`` must be their d-th power over d
    ranges, at least 2 points each, and a whole-number range must hold that many whole
    values. Anything else is refused with the nearest counts a grid can give, never
    silently turned into another number of states."""
    d = len(spec.ranges)
    file, said = _origin(spec.file, command_line)
    if d == 0:
        return spec.states
    per = 2
    while per ** d < spec.states:
        per += 1
    if per ** d != spec.states:
        if per == 2 and 2 ** d > MAX_FIT_STATES:
            raise ConfigError(f"the smallest grid over {d} ranged variables has 2^{d} states, "
                              f"the limit is {MAX_FIT_STATES}", file=spec.file,
                              key="fit.design", suggestion="design: lhs, or range fewer "
                              "state variables")
        near = f"{(per - 1) ** d} or {per ** d}" if per > 2 else f"{per ** d}"
        raise ConfigError(f"a grid over {d} ranged variables gives k^{d} states ({near} near "
                          f"the ask), not the {spec.states} asked{said}", file=file,
                          key="fit.states", suggestion=_grid_hint(near, command_line))
    for name in spec.integer:
        lo, hi = spec.ranges[name]
        values = int(hi - lo) + 1
        if values < per:
            raise ConfigError(f"a grid of {per} points per range needs {per} whole values of "
                              f"{name!r}, its range [{lo:g}, {hi:g}] has {values} whole "
                              f"values{said}", file=file, key="fit.states",
                              suggestion=_grid_hint(str(values ** d), command_line))
    return per


def _grid_hint(counts: str, command_line: bool) -> str:
    if command_line:
        return f"fit.states={counts}, or fit.design=lhs for any number of states"
    return f"states: {counts}, or design: lhs for any number of states"


def design_states(spec: FitSpec) -> list[dict[str, float]]:
    """The design states over the declared ranges (whole numbers for ``integer``), seeded."""
    names = list(spec.ranges)
    if not names:
        return [{} for _ in range(spec.states)]
    lows = np.array([spec.ranges[n][0] for n in names])
    highs = np.array([spec.ranges[n][1] for n in names])
    whole = np.array([n in spec.integer for n in names])
    if spec.design == "grid":
        per = grid_points(spec)  # checked before anything is allocated
        axes = [np.linspace(0.0, 1.0, per)] * len(names)
        unit = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(names))
        values = lows + unit * (highs - lows)
        values[:, whole] = np.round(values[:, whole])
    else:
        from scipy.stats import qmc

        unit = qmc.LatinHypercube(d=len(names), seed=np.random.default_rng(spec.seed)
                                  ).random(spec.states)
        values = lows + unit * (highs - lows)
        # whole numbers: lo .. hi, each about equally often
        values[:, whole] = np.minimum(np.floor(lows + unit * (highs - lows + 1)),
                                      highs)[:, whole]
    return [{n: float(v) for n, v in zip(names, row, strict=True)} for row in values]


def held_out(count: int, spec: FitSpec) -> frozenset[int]:
    """The design states kept out of the fit (seeded), at least one when ``holdout`` > 0."""
    if spec.holdout <= 0 or count < 2:
        return frozenset()
    k = min(count - 1, max(1, round(spec.holdout * count)))
    order = np.random.default_rng([spec.seed, 1]).permutation(count)
    return frozenset(int(i) for i in order[:k])


def _by_cell(tree: Any, depth: int) -> bool:
    """Whether the level below ``depth`` is ``branch: cell`` (indexed by the whole cell)."""
    return depth + 1 < len(tree.levels) and tree.levels[depth + 1].branch == "cell"


def _child(tree: Any, depth: int, scope: Mapping[str, Any], g: int, k: int | None
           ) -> dict[str, Any]:
    """The scope below level ``depth`` when its ally plays ``g`` (and its adversary ``k``):
    the ally's bindings added, and the adversary's too when the level below is ``branch:
    cell``, each the domain's measured value where one was handed over, as the tree binds
    them (:meth:`gutlab.tree.Level.binding_values`)."""
    level = tree.levels[depth]
    sides = [(level.ally, g)]
    if _by_cell(tree, depth):
        if k is None:
            raise ValueError(f"the sub-game below {level.name!r} needs its parent's column")
        sides.append((level.adversary, k))
    child = dict(scope)
    with np.errstate(all="ignore"):
        for side, index in sides:
            for binding in side.bindings:
                child[binding] = level.binding_values(side, binding, scope)[index]
    return child


def _label(tree: Any, depth: int, g: int, k: int) -> str:
    """The path part of level ``depth``'s cell as the tree names it (``ally.vs.adversary``
    above a cell level, else the ally's strategy)."""
    level = tree.levels[depth]
    if _by_cell(tree, depth):
        return f"{level.ally.strategies[g]}{CELL_SEPARATOR}{level.adversary.strategies[k]}"
    return level.ally.strategies[g]


def _environment(tree: Any, params: Mapping[str, float], state: Mapping[str, float]
                 ) -> dict[str, Any]:
    """The tree's environment at ``state`` with ``params`` in place of its own."""
    draws = {d.name: d.mean for d in getattr(tree, "draws", ())}  # a fit sees draws at their means
    env = {**tree.params, **params, **draws, **tree.state, **state}
    with np.errstate(all="ignore"):
        for name, formula in tree.derived.items():
            env[name] = float(formula(env))
    return env


@dataclass(frozen=True)
class Cell:
    """One engagement setting: state ``index``, level ``depth``, ally row ``g``, column ``k``,
    and the strategies both sides play at every level."""

    index: int
    depth: int
    g: int
    k: int
    ally_path: tuple[str, ...]
    adversary_path: tuple[str, ...]

    @property
    def name(self) -> str:
        return f"s{self.index:04d}_l{self.depth}_{self.g}_{self.k}"


@dataclass(frozen=True)
class Plan:
    """The sub-game one state measures at one level: its parent path (ally indices, and the
    adversary's, which bind a ``branch: cell`` level below)."""

    index: int
    depth: int
    parent: tuple[int, ...]
    cells: tuple[Cell, ...]
    against: tuple[int, ...] = ()


def _most_likely(sub: Any) -> tuple[int, int]:
    return int(np.argmax(sub.solution.ally)), int(np.argmax(sub.solution.adversary))


def plan_state(tree: Any, index: int, state: Mapping[str, float]) -> list[Plan]:
    """Every measured level's cells at one design state (see the module docstring)."""
    decision = tree.solve(state)
    levels = tree.levels
    scope, path, ally, adversary = tree.environment(state), (), [], []
    plans = []
    for depth, level in enumerate(levels):
        sub = tree.solve_level(level, scope, path)
        if level.measure is not None:
            above_ally = [levels[d].ally.strategies[i] for d, i in enumerate(ally)]
            above_adv = [levels[d].adversary.strategies[i] for d, i in enumerate(adversary)]
            cells, below = [], {}
            for g in range(len(level.ally.strategies)):
                for k in range(len(level.adversary.strategies)):
                    column = k if _by_cell(tree, depth) else None  # the rows alone bind
                    if (g, column) not in below:
                        below[g, column] = _below(tree, depth + 1,
                                                  _child(tree, depth, scope, g, k),
                                                  (*path, _label(tree, depth, g, k)))
                    below_ally, below_adv = below[g, column]
                    cells.append(Cell(index, depth, g, k,
                                      (*above_ally, level.ally.strategies[g], *below_ally),
                                      (*above_adv, level.adversary.strategies[k], *below_adv)))
            plans.append(Plan(index, depth, tuple(ally), tuple(cells), tuple(adversary)))
        # the decided path: the ally's strategy, and the column the decision's leaf names
        # above a cell level (else the adversary's most probable strategy)
        played, _, against = decision.leaf[depth].partition(CELL_SEPARATOR)
        g = level.ally.strategies.index(played)
        k = level.adversary.strategies.index(against) if against else _most_likely(sub)[1]
        ally.append(g)
        adversary.append(k)
        scope, path = _child(tree, depth, scope, g, k), (*path, decision.leaf[depth])
    return plans


def _below(tree: Any, depth: int, scope: Mapping[str, Any], path: tuple[str, ...]
           ) -> tuple[list[str], list[str]]:
    ally, adversary = [], []
    for below in range(depth, len(tree.levels)):
        level = tree.levels[below]
        sub = tree.solve_level(level, scope, path)
        g, k = _most_likely(sub)
        ally.append(level.ally.strategies[g])
        adversary.append(level.adversary.strategies[k])
        scope, path = _child(tree, below, scope, g, k), (*path, _label(tree, below, g, k))
    return ally, adversary


def level_matrix(tree: Any, params: Mapping[str, float], state: Mapping[str, float],
                 depth: int, parent: Sequence[int], against: Sequence[int] = ()
                 ) -> np.ndarray:
    """The payoff matrix of level ``depth`` on the parent path (ally indices, and the
    adversary's ``against`` where a cell level reads them), with ``params``."""
    scope = _environment(tree, params, state)
    for above, g in enumerate(parent):
        scope = _child(tree, above, scope, g, against[above] if against else None)
    return tree.matrix(tree.levels[depth], scope)


def ally_support(matrix: np.ndarray, objective: str, cache: Any) -> frozenset[int]:
    """The ally strategies an equilibrium of the zero-sum game plays (``objective`` max:
    the ally maximises the matrix, min: minimises it)."""
    from gutlab.solve import PROBABILITY_FLOOR

    matrix = np.asarray(matrix, dtype=float)
    solution = cache.solve(matrix if objective == "max" else -matrix)
    return frozenset(int(i) for i in np.flatnonzero(solution.ally > PROBABILITY_FLOOR))


# -- engagements ------------------------------------------------------------------------------


def cell_seed(seed: int, cell: Cell, sample: int) -> np.random.Generator:
    """The generator of one engagement: (seed, state, cell, sample) via SeedSequence."""
    ss = np.random.SeedSequence(seed, spawn_key=(cell.index, cell.depth, cell.g, cell.k,
                                                 sample))
    return np.random.default_rng(ss)


@dataclass
class Context:
    """What every cell's engagements read (inherited by forked workers)."""

    domain: Any
    tree: Any
    scenario: Mapping[str, Any]
    spec: FitSpec
    states: list[dict[str, float]]
    out: Path


_CONTEXT: Context | None = None  # set in the parent before the worker processes fork


def _cell_file(out: Path, cell: Cell) -> Path:
    return out / SAMPLES_DIR / cell.name / "result.json"


def _stored(path: Path, cell: Cell, samples: int, played: Mapping[str, Any]
            ) -> list[dict[str, float]] | None:
    """The cell's stored samples, if the file is this cell's (same state, level, paths, seed
    and steps: ``played``) and complete."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if (not isinstance(data, dict)
            or any(data.get(key) != value for key, value in played.items())
            or data.get("ally_path") != list(cell.ally_path)
            or data.get("adversary_path") != list(cell.adversary_path)
            or not isinstance(data.get("samples"), list) or len(data["samples"]) != samples):
        return None
    return data["samples"]


def run_cell(cell: Cell, context: Context | None = None
             ) -> tuple[list[dict[str, float]], bool]:
    """The cell's engagements, written to its file by atomic rename, and whether they are the
    stored ones (reused: none was run)."""
    ctx = context or _CONTEXT
    path = _cell_file(ctx.out, cell)
    state = {**ctx.tree.state, **ctx.states[cell.index]}
    played = {"state": state, "level": cell.depth, "seed": ctx.spec.seed,
              "steps": ctx.spec.steps}
    found = _stored(path, cell, ctx.spec.samples, json.loads(json.dumps(played)))
    if found is not None:
        (path.parent / ".reused").touch()
        return found, True
    samples = []
    for s in range(ctx.spec.samples):
        measured = ctx.domain.engage(ctx.scenario, state, cell.ally_path, cell.adversary_path,
                                     cell_seed(ctx.spec.seed, cell, s), ctx.spec.steps,
                                     game=ctx.tree)
        samples.append({str(k): float(v) for k, v in measured.items()})
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_suffix(f".tmp{os.getpid()}")
    temporary.write_text(json.dumps({**played,
                                     "ally_path": list(cell.ally_path),
                                     "adversary_path": list(cell.adversary_path),
                                     "samples": samples}), encoding="utf-8")
    os.replace(temporary, path)
    return samples, False


def _run_cell_in_worker(cell: Cell) -> tuple[list[dict[str, float]], bool]:
    return run_cell(cell)


# -- the fit ---------------------------------------------------------------------------------


@dataclass
class Estimate:
    """One measured sub-game: the empirical matrix and what the model needs to predict it."""

    index: int
    depth: int
    parent: tuple[int, ...]
    state: dict[str, float]  # the design state plus the observed bindings' mean values
    mean: np.ndarray
    se: np.ndarray
    count: int
    against: tuple[int, ...] = ()  # the parent path's adversary indices (see Plan)


def estimates(tree: Any, plans: Sequence[Plan], results: Mapping[Cell, list],
              states: Sequence[Mapping[str, float]]) -> list[Estimate]:
    """Mean and standard error per cell of every planned sub-game."""
    out = []
    for plan in plans:
        level = tree.levels[plan.depth]
        shape = (len(level.ally.strategies), len(level.adversary.strategies))
        mean, se = np.zeros(shape), np.zeros(shape)
        observed: dict[str, list[float]] = {}
        count = 0
        for cell in plan.cells:
            rows = results[cell]
            try:
                values = np.array([row[level.measure] for row in rows], dtype=float)
            except KeyError:
                names = sorted(rows[0]) if rows else []
                raise ConfigError(f"the domain's engagements measure no {level.measure!r}",
                                  file=tree.source, key=f"levels.{level.name}.measure",
                                  suggestion=did_you_mean(level.measure, names)
                                  or f"measured: {', '.join(names)}") from None
            mean[cell.g, cell.k] = values.mean()
            se[cell.g, cell.k] = (values.std(ddof=1) / math.sqrt(len(values))
                                  if len(values) > 1 else 0.0)
            count = len(values)
            for row in rows:
                for key, value in row.items():
                    if key in tree.observed_keys:
                        observed.setdefault(key, []).append(value)
        state = {**states[plan.index], **{k: float(np.mean(v)) for k, v in observed.items()}}
        out.append(Estimate(plan.index, plan.depth, plan.parent, state, mean, se, count,
                            plan.against))
    return out


def floored_se(found: Sequence[Estimate], depth: int) -> float:
    """The SE floor of a level (see the module docstring): the root mean square SE of its
    cells (the pooled SE); if every SE is 0, the spread of the cell means (or 1), which
    weighs the level's cells evenly at the scale of its measure."""
    values = np.concatenate([e.se.ravel() for e in found if e.depth == depth] or [np.zeros(1)])
    means = np.concatenate([e.mean.ravel() for e in found if e.depth == depth] or [np.ones(1)])
    for floor in (float(np.sqrt(np.mean(values ** 2))), float(np.std(means))):
        if floor > MIN_SE:
            return floor
    return 1.0


@dataclass
class FitResult:
    """The fitted params, their standard errors and the optimiser's summary."""

    params: dict[str, float]
    se: dict[str, float | None]  # None: no measured cell depends on the param
    chi2: float
    cells: int
    status: str


def fit_params(tree: Any, spec: FitSpec, training: Sequence[Estimate]) -> FitResult:
    """Least squares of the SE-weighted residuals over the training sub-games."""
    from scipy.optimize import least_squares

    names = list(spec.params)
    floors = {d: floored_se(training, d) for d in {e.depth for e in training}}
    weights = [1.0 / np.maximum(e.se, floors[e.depth]) for e in training]

    def residuals(theta: np.ndarray) -> np.ndarray:
        params = dict(zip(names, theta, strict=True))
        parts = []
        for estimate, weight in zip(training, weights, strict=True):
            try:
                predicted = level_matrix(tree, params, estimate.state, estimate.depth,
                                         estimate.parent, estimate.against)
                part = ((predicted - estimate.mean) * weight).ravel()
            except (GutlabError, FloatingPointError, OverflowError, ZeroDivisionError):
                part = np.full(estimate.mean.size, NONFINITE_RESIDUAL)
            parts.append(np.where(np.isfinite(part), part, NONFINITE_RESIDUAL))
        return np.concatenate(parts) if parts else np.zeros(0)

    start = np.array([tree.params[n] for n in names], dtype=float)
    if not names or not training:
        r = residuals(start)
        return FitResult({}, {}, float(r @ r), int(r.size), "nothing to fit")
    lows = np.array([spec.params[n][0] for n in names])
    highs = np.array([spec.params[n][1] for n in names])
    fixed = lows == highs
    if fixed.all():
        r = residuals(start)
        return FitResult(dict(zip(names, start.tolist(), strict=True)),
                         dict.fromkeys(names, 0.0), float(r @ r), int(r.size), "all fixed")
    free = ~fixed

    def free_residuals(x: np.ndarray) -> np.ndarray:
        theta = start.copy()
        theta[free] = x
        return residuals(theta)

    result = least_squares(free_residuals, start[free], bounds=(lows[free], highs[free]),
                           x_scale="jac", method="trf")
    theta = start.copy()
    theta[free] = result.x
    r = result.fun
    dof = max(1, r.size - int(free.sum()))
    jac = np.asarray(result.jac)
    covariance = np.linalg.pinv(jac.T @ jac) * max(1.0, float(r @ r) / dof)
    errors = np.zeros(len(names))
    errors[free] = np.sqrt(np.clip(np.diag(covariance), 0.0, None))
    # a param no measured cell depends on is not determined by the data: no SE
    unseen = np.zeros(len(names), dtype=bool)
    unseen[free] = ~np.any(jac != 0, axis=0)
    shown = [None if u or not math.isfinite(e) else float(e)
             for u, e in zip(unseen, errors, strict=True)]
    return FitResult(dict(zip(names, theta.tolist(), strict=True)),
                     dict(zip(names, shown, strict=True)),
                     float(r @ r), int(r.size), str(result.message))


def r_squared(tree: Any, params: Mapping[str, float], found: Sequence[Estimate]) -> float | None:
    """1 - SS_res / SS_tot of the cell means predicted with ``params`` (None: no spread)."""
    if not found:
        return None
    predicted, observed = [], []
    for e in found:
        try:
            matrix = level_matrix(tree, params, e.state, e.depth, e.parent, e.against)
        except GutlabError:
            matrix = np.full(e.mean.shape, np.nan)
        predicted.append(matrix.ravel())
        observed.append(e.mean.ravel())
    p, o = np.concatenate(predicted), np.concatenate(observed)
    total = float(np.sum((o - o.mean()) ** 2))
    if total == 0 or not np.all(np.isfinite(p)):
        return None
    return 1.0 - float(np.sum((p - o) ** 2)) / total


def ally_regret(matrix: np.ndarray, objective: str, strategy: np.ndarray, cache: Any) -> float:
    """How much less than the game's value the ally strategy ``strategy`` guarantees in the
    zero-sum game ``matrix`` (``objective`` as in :func:`ally_support`): 0 for an equilibrium
    strategy, whichever of several it is."""
    signed = np.asarray(matrix, dtype=float) if objective == "max" else -np.asarray(matrix,
                                                                                   dtype=float)
    value = cache.solve(signed).value
    return max(0.0, float(value - (np.asarray(strategy, dtype=float) @ signed).min()))


def informative(matrix: np.ndarray, objective: str, tolerance: float, cache: Any) -> bool:
    """Whether the ally's choice matters in ``matrix`` beyond ``tolerance``: some pure ally
    strategy guarantees more than ``tolerance`` below the value. A matrix whose strategies
    the measurement cannot tell apart (constant, or equal up to noise) is not: any answer
    agrees with it, so it says nothing about a model."""
    rows = np.eye(np.asarray(matrix).shape[0])
    return any(ally_regret(matrix, objective, row, cache) > tolerance for row in rows)


def agreement(tree: Any, params: Mapping[str, float], found: Sequence[Estimate],
              tolerance: float) -> tuple[float | None, int]:
    """``(share, informative)``: of the :func:`informative` sub-games in ``found`` (the
    empirical matrix tells the ally's strategies apart by more than ``tolerance``, a level's
    SE floor), the share where the equilibrium ally strategy of the game under ``params``
    is one of the empirical matrix's, up to ``tolerance`` (:func:`ally_regret`). The share
    is None when no sub-game is informative. Ties are why it is not "the same support":
    a solver picks one of several equal strategies, so equal supports at a constant matrix
    are its tie-break, not the model's."""
    share, count = 0, 0
    for e in found:
        objective = tree.levels[e.depth].objective
        if not informative(e.mean, objective, tolerance, tree.cache):
            continue
        try:
            model = level_matrix(tree, params, e.state, e.depth, e.parent, e.against)
        except GutlabError:
            count += 1  # a model that cannot be played at the state does not agree
            continue
        signed = model if objective == "max" else -model
        strategy = tree.cache.solve(signed).ally
        count += 1
        share += ally_regret(e.mean, objective, strategy, tree.cache) <= tolerance
    return (share / count if count else None), count


# -- running ---------------------------------------------------------------------------------


def identity(tree: Any, game: Mapping[str, Any], scenario: Mapping[str, Any], spec: FitSpec,
             names: Mapping[str, str]) -> dict[str, Any]:
    """What a fit's samples depend on: a rerun into the same folder must match it."""
    digest = hashlib.sha256(json.dumps([game, scenario], sort_keys=True, default=str)
                            .encode()).hexdigest()[:16]
    return {"game": names.get("game"), "scenario": names.get("scenario"), "inputs": digest,
            "design": spec.design, "states": spec.states, "samples": spec.samples,
            "seed": spec.seed, "steps": spec.steps,
            "ranges": {k: list(v) for k, v in spec.ranges.items()},
            "integer": list(spec.integer)}


def _claim(out: Path, ident: dict[str, Any], *, write: bool) -> None:
    """Refuse a folder holding another fit's samples; with ``write``, record this fit's."""
    path = out / "fit.json"
    try:
        if path.exists():
            stored = json.loads(path.read_text(encoding="utf-8"))
            if stored != ident:
                changed = sorted(k for k in ident if stored.get(k) != ident[k])
                raise GutlabError(f"{out} holds the samples of another fit (differs in "
                                  f"{', '.join(changed) or 'its format'})", key="fit.out",
                                  suggestion="choose another fit.out, or repeat that fit's "
                                  "settings to resume it")
        elif not write and out.is_dir() and any(out.iterdir()):
            raise GutlabError(f"{out} holds files but no fit (no fit.json): a fit writes "
                              "report.md, report.json, fit.png and empirical.json there",
                              key="fit.out", suggestion="choose a new or empty folder")
        elif write:
            out.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(ident, indent=1) + "\n", encoding="utf-8")
    except OSError as error:
        raise GutlabError(f"cannot write {error.filename or path}: {error.strerror}",
                          key="fit.out", suggestion="choose a folder you can write") from None
    except ValueError:
        raise GutlabError(f"{path} is not readable JSON", key="fit.out",
                          suggestion="choose another fit.out") from None


def run(tree: Any, game: Mapping[str, Any], scenario: Mapping[str, Any], domain: Any, *,
        out: Path, spec: FitSpec | None = None, jobs: int = 1,
        names: Mapping[str, str] | None = None,
        progress: Callable[[Sequence[Path]], Any] | None = None) -> dict[str, Any]:
    """Estimate, fit and write everything under ``out``; the report as a mapping.

    ``game`` is the game's mapping (what the fitted file is written from), ``names`` the
    game's and scenario's names for the files; ``progress(folders)`` is a context manager
    watching the cells' folders (the CLI's :class:`gutlab.jobs.SweepProgress`).
    """
    global _CONTEXT
    from gutlab.domain import Domain

    names = dict(names or {})
    game_name = str(names.get("game") or tree.name)
    spec = spec or tree.fit
    if spec is None:
        raise ConfigError("the game has no fit: section", file=tree.source, key="fit",
                          suggestion="declare fit: {params: ..., ranges: ...}; see "
                          "conf/game/explore.yaml")
    measured = [level for level in tree.levels if level.measure is not None]
    if not measured:
        raise ConfigError("no level declares a measure", file=tree.source, key="levels",
                          suggestion="add measure: won (or another engagement measure) to a "
                          "level")
    if type(domain).engage is Domain.engage:
        Domain.engage(domain, scenario, {}, (), (), np.random.default_rng(0), 1, game=tree)
    known = getattr(domain, "measures", {}) or {}
    for level in measured:
        if known and level.measure not in known:
            raise ConfigError(f"the {domain.name!r} domain measures no {level.measure!r}",
                              file=tree.source, key=f"levels.{level.name}.measure",
                              suggestion=did_you_mean(level.measure, known)
                              or f"measures: {', '.join(known)}")
    playable = domain.engagement_state(scenario)
    for name, (lo, hi) in spec.ranges.items() if playable is not None else ():
        if name not in playable:
            raise ConfigError(f"an engagement of the {domain.name!r} domain does not play "
                              f"{name!r}: the fit would measure the world at the scenario's "
                              f"own value", file=spec.file, key=f"fit.ranges.{name}",
                              suggestion=f"range only {', '.join(playable) or 'nothing'}")
        low, high = playable[name]
        if lo < low or hi > high:
            raise ConfigError(f"[{lo:g}, {hi:g}] is outside what the world can play, "
                              f"[{low:g}, {high:g}]", file=spec.file,
                              key=f"fit.ranges.{name}", suggestion=f"a range inside "
                              f"[{low:g}, {high:g}]")
    fitted_file = out / "game" / f"{game_name}_fitted.yaml"
    if fitted_file.exists():
        raise GutlabError(f"{fitted_file} exists; a fit never overwrites a game",
                          key="fit.out", suggestion="choose another fit.out")
    states = design_states(spec)
    cells_per_state = sum(len(lv.ally.strategies) * len(lv.adversary.strategies)
                          for lv in measured)
    total = len(states) * cells_per_state * spec.samples
    if total > MAX_ENGAGEMENTS:
        raise ConfigError(f"the fit asks for {total} engagements, the limit is "
                          f"{MAX_ENGAGEMENTS}", key="fit.states",
                          suggestion="fewer states or samples")
    ident = identity(tree, game, scenario, spec, names)
    _claim(out, ident, write=False)
    plans = [p for i, s in enumerate(states) for p in plan_state(tree, i, s)]
    cells = [c for p in plans for c in p.cells]
    context = Context(domain, tree, scenario, spec, states, out)
    start = time.perf_counter()
    folders = [_cell_file(out, c).parent for c in cells]
    watcher = progress(folders) if progress is not None else None  # counts from here
    ran: dict[Cell, tuple[list, bool]] = {cells[0]: run_cell(cells[0], context)}  # errors:
    # one line
    _claim(out, ident, write=True)
    for folder in folders:
        folder.mkdir(parents=True, exist_ok=True)
    if watcher is not None:
        watcher.__enter__()
    try:
        rest = cells[1:]
        if jobs > 1 and len(rest) > 1:
            import multiprocessing
            from concurrent.futures import ProcessPoolExecutor

            _CONTEXT = context
            try:
                with ProcessPoolExecutor(max_workers=jobs,
                                         mp_context=multiprocessing.get_context("fork")
                                         ) as pool:
                    for cell, found in zip(rest, pool.map(_run_cell_in_worker, rest,
                                                          chunksize=1), strict=True):
                        ran[cell] = found
            finally:
                _CONTEXT = None
        else:
            for cell in rest:
                ran[cell] = run_cell(cell, context)
    finally:
        if watcher is not None:
            watcher.__exit__(None, None, None)
    seconds = time.perf_counter() - start
    results = {cell: samples for cell, (samples, _) in ran.items()}
    stored = sum(reused for _, reused in ran.values()) * spec.samples
    found = estimates(tree, plans, results, states)
    hold = held_out(len(states), spec)
    training = [e for e in found if e.index not in hold]
    testing = [e for e in found if e.index in hold]
    result = fit_params(tree, spec, training)
    fitted = {**tree.params, **result.params}
    report = _report(tree, spec, names, found, training, testing, result, fitted,
                     len(states), total, seconds, hold)
    report["engagements_stored"] = stored
    _write_outputs(out, tree, game, game_name, spec, names, states, plans, found, hold,
                   result, fitted, report)
    return report


def _report(tree, spec, names, found, training, testing, result, fitted, states, total,
            seconds, hold) -> dict[str, Any]:
    levels = {}
    for depth, level in enumerate(tree.levels):
        if level.measure is None:
            continue
        train = [e for e in training if e.depth == depth]
        test = [e for e in testing if e.depth == depth]
        tolerance = floored_se(train, depth) if train else 0.0
        agree = agreement(tree, fitted, test, tolerance)
        levels[level.name] = {
            "measure": level.measure,
            "cells": int(sum(e.mean.size for e in train)),
            "se_floor": floored_se(train, depth) if train else None,
            "r2": r_squared(tree, fitted, train),
            "r2_held_out": r_squared(tree, fitted, test),
            "r2_source": r_squared(tree, tree.params, train),
            "agreement": agree[0],
            "agreement_source": agreement(tree, tree.params, test, tolerance)[0],
            "held_out_subgames": len(test),
            "informative_subgames": agree[1],
        }
    return {
        "game": names.get("game") or tree.name, "scenario": names.get("scenario"),
        "design": spec.design, "states": states, "held_out_states": sorted(hold),
        "samples": spec.samples, "seed": spec.seed, "steps": spec.steps,
        "engagements": total, "simulation_seconds": round(seconds, 2),
        "seeds": f"SeedSequence({spec.seed}, spawn_key=(state, level, row, column, sample))",
        "chi2": result.chi2, "residual_cells": result.cells, "optimizer": result.status,
        "params": {n: {"source": tree.params[n], "fitted": result.params.get(n),
                       "se": result.se.get(n), "bounds": list(spec.params[n])}
                   for n in spec.params},
        "levels": levels,
    }


def _rounded(value: Any) -> Any:
    if isinstance(value, float):
        return float(f"{value:.6g}")
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_rounded(v) for v in value]
    return value


def fitted_mapping(game: Mapping[str, Any], game_name: str, fitted: Mapping[str, float],
                   fitted_names: Sequence[str]) -> dict[str, Any]:
    """The source game's mapping with the fitted params (8 significant digits) and name."""
    mapping = dict(game)
    mapping["name"] = f"{game_name}_fitted"
    mapping["params"] = {k: (float(f"{fitted[k]:.8g}") if k in fitted_names else v)
                         for k, v in dict(game.get("params") or {}).items()}
    return mapping


def fitted_text(mapping: Mapping[str, Any], game_name: str, report: Mapping[str, Any]) -> str:
    """The fitted game as YAML text with a provenance header."""
    import yaml

    header = [
        f"# Fitted by `gutlab fit` from game {game_name!r} against scenario "
        f"{report['scenario']!r}.",
        f"# Design: {report['design']}, {report['states']} states (held out: "
        f"{len(report['held_out_states'])}), {report['samples']} samples per cell, "
        f"{report['steps']} steps per engagement, {report['engagements']} engagements.",
        f"# Seeds: {report['seeds']}.",
        f"# Residuals: chi2 {report['chi2']:.4g} over {report['residual_cells']} cells "
        f"(in standard errors); per level:",
    ]
    for name, level in report["levels"].items():
        r2 = "n/a" if level["r2"] is None else f"{level['r2']:.3f}"
        agree = "n/a" if level["agreement"] is None else f"{level['agreement']:.2f}"
        header.append(f"#   {name} ({level['measure']}): r2 {r2}, agreement {agree} "
                      f"({level['informative_subgames']} informative held-out sub-games)")
    header.append("# Fitted params: " + ", ".join(
        f"{n} {p['source']:g} -> {p['fitted']:.4g} (se "
        f"{'n/a' if p['se'] is None else format(p['se'], '.2g')})"
        for n, p in report["params"].items() if p["fitted"] is not None))
    body = yaml.safe_dump(dict(mapping), sort_keys=False, width=100, allow_unicode=False)
    return "\n".join(line[:200] for line in header) + "\n" + body


def check_fitted(text: str, mapping: Mapping[str, Any], tree: Any, file: Path) -> None:
    """What ``gutlab solve --config-dir DIR game=<game>_fitted`` will check, before the file
    is written: the config guard, the YAML reading back to the fitted mapping (so the source
    game's checks hold for it), and the fitted params' tree finite and solvable at its
    default state (:func:`gutlab.tree.load_game`'s last check)."""
    import yaml

    from gutlab.config_guard import check_config_text

    check_config_text(text, file=str(file), group="game")
    if yaml.safe_load(text) != mapping:
        raise GutlabError(f"{file} would not read back as the fitted game",
                          suggestion="report this: the game's values do not survive YAML")
    try:
        replace(tree, params={**tree.params, **mapping["params"]}).expand()
    except GutlabError as error:
        raise GutlabError(f"the fitted params leave the game unsolvable at its default state "
                          f"({error.message})", key="fit.params",
                          suggestion="narrow the bounds of fit.params") from None


def _write_outputs(out, tree, game, game_name, spec, names, states, plans, found, hold,
                   result, fitted, report) -> None:
    by_state: dict[int, list] = {}
    for e in found:
        level = tree.levels[e.depth]
        by_state.setdefault(e.index, []).append({
            "level": level.name, "measure": level.measure,
            "path": [_label(tree, d, g, e.against[d] if e.against else 0)
                     for d, g in enumerate(e.parent)],
            "ally": list(level.ally.strategies), "adversary": list(level.adversary.strategies),
            "objective": level.objective, "samples": e.count,
            "mean": e.mean.tolist(), "se": e.se.tolist()})
    empirical = {"game": report["game"], "scenario": report["scenario"],
                 "ranges": {k: list(v) for k, v in spec.ranges.items()},
                 "states": [{"index": i, "state": states[i], "held_out": i in hold,
                             "subgames": by_state.get(i, [])} for i in range(len(states))]}
    mapping = fitted_mapping(game, game_name, fitted, list(report["params"]))
    text = fitted_text(mapping, game_name, report)
    fitted_file = out / "game" / f"{game_name}_fitted.yaml"
    check_fitted(text, mapping, tree, fitted_file)
    fitted_file.parent.mkdir(parents=True, exist_ok=True)
    with open(fitted_file, "x", encoding="utf-8") as stream:
        stream.write(text)
    for name, content in (("empirical.json", empirical), ("report.json", _rounded(report))):
        temporary = out / f".{name}.tmp"
        temporary.write_text(json.dumps(content, indent=1) + "\n", encoding="utf-8")
        os.replace(temporary, out / name)
    (out / "report.md").write_text(report_markdown(report), encoding="utf-8")
    plot(tree, fitted, found, out / "fit.png")


def report_markdown(report: Mapping[str, Any]) -> str:
    """The report as a short Markdown page."""
    stored = report.get("engagements_stored") or 0
    reused = f" ({stored} of them read from {SAMPLES_DIR}/, run before)" if stored else ""
    lines = [f"# Fit of {report['game']} against {report['scenario']}", "",
             f"{report['states']} design states ({report['design']}), "
             f"{len(report['held_out_states'])} held out; {report['samples']} samples per cell "
             f"of {report['steps']} steps; {report['engagements']} engagements"
             f"{reused} in {report['simulation_seconds']} s. Seeds: {report['seeds']}.", "",
             "| level | measure | cells | R² | R² held out | R² source | agreement | "
             "agreement source | informative held out |",
             "|---|---|---|---|---|---|---|---|---|"]

    def shown(value: Any) -> str:
        return "n/a" if value is None else f"{value:.3f}"

    for name, lv in report["levels"].items():
        lines.append(f"| {name} | {lv['measure']} | {lv['cells']} | {shown(lv['r2'])} | "
                     f"{shown(lv['r2_held_out'])} | {shown(lv['r2_source'])} | "
                     f"{shown(lv['agreement'])} | {shown(lv['agreement_source'])} | "
                     f"{lv.get('informative_subgames', 'n/a')} of {lv['held_out_subgames']} |")
    lines += ["", "Agreement: of the held-out sub-games whose empirical matrix tells the ally's "
              "strategies apart by more than the level's SE floor (informative), the share "
              "where the game's equilibrium ally strategy is one of the empirical matrix's "
              "(regret within that floor); n/a: none is informative."]
    lines += ["", "| param | source | fitted | se | bounds |", "|---|---|---|---|---|"]
    for name, p in report["params"].items():
        lines.append(f"| {name} | {p['source']:g} | {shown(p['fitted'])} | {shown(p['se'])} | "
                     f"[{p['bounds'][0]:g}, {p['bounds'][1]:g}] |")
    lines += ["", f"chi² {report['chi2']:.4g} over {report['residual_cells']} cells; "
              f"optimiser: {report['optimizer']}", ""]
    return "\n".join(lines)


def plot(tree: Any, fitted: Mapping[str, float], found: Sequence[Estimate], png: Path) -> None:
    """Predicted against empirical cell means per level, with the standard errors."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    depths = sorted({e.depth for e in found})
    fig, axes = plt.subplots(1, max(1, len(depths)), figsize=(4 * max(1, len(depths)), 4),
                             squeeze=False)
    for ax, depth in zip(axes[0], depths, strict=False):
        level = tree.levels[depth]
        xs, ys, errs = [], [], []
        for e in (e for e in found if e.depth == depth):
            try:
                model = level_matrix(tree, fitted, e.state, e.depth, e.parent, e.against)
            except GutlabError:
                continue
            xs += e.mean.ravel().tolist()
            errs += e.se.ravel().tolist()
            ys += model.ravel().tolist()
        ax.errorbar(xs, ys, xerr=errs, fmt="o", ms=3, alpha=0.6, elinewidth=0.5)
        if xs:
            lo, hi = min(xs + ys), max(xs + ys)
            ax.plot([lo, hi], [lo, hi], "k--", lw=0.8)
        ax.set_xlabel(f"empirical {level.measure}")
        ax.set_ylabel("fitted game's payoff")
        ax.set_title(level.name)
    fig.tight_layout()
    fig.savefig(png, dpi=100)
    plt.close(fig)
