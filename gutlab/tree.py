"""Game-theoretic utility trees: levels of zero-sum games declared in YAML, solved top-down.

A tree is a chain of levels. Level 1 is one game; level i+1 holds one sub-game for every
ally strategy of level i that the equilibrium plays with non-zero probability, and reads that
strategy's bindings. The joint probability of a root-to-leaf path is the product of the ally's
equilibrium probabilities along it (chain rule), and a selection rule (``map``, ``sample``,
``first_nonzero``) picks the executed path. Nothing here knows any particular domain.

A level declaring ``branch: cell`` is indexed by its parent's whole *cell* instead: one
sub-game per (ally, adversary) pair the parent's equilibrium plays, reading both strategies'
bindings, and the path probability multiplies x_f · y_k · x_a|(f,k) (the pursuit tree of
PURSUIT-BRIEF §2.2). Such a path names the parent's cell ``ally.vs.adversary``
(:data:`CELL_SEPARATOR`); the executed strategies are still the ally's.

A game may declare ``draws``: random coefficients (``beta: {normal: [1.2, 0.1]}``) drawn once
per :meth:`GameTree.solve` from the generator the caller passes, in declared order, so a
seed gives the same decisions; without a generator (the load-time check) each takes its mean.
"""

from __future__ import annotations

import hashlib
import math
import operator
import re
import struct
import types
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from gutlab.errors import ConfigError, did_you_mean
from gutlab.formula import (
    ASCII_NAME,
    BUILTIN_FUNCTIONS,
    NOT_COMPILED,
    Formula,
    check_finite,
    compile_formula,
    describe_non_ascii,
    excerpt,
    short_repr,
)
from gutlab.needs import NEED_LEVELS
from gutlab.registry import registry
from gutlab.solve import PROBABILITY_FLOOR, Solution, SolutionCache

GAME_KEYS = ("name", "description", "params", "draws", "state", "derived", "levels", "fit")
LEVEL_KEYS = ("question", "needs", "objective", "branch", "ally", "adversary", "observe",
              "payoff", "measure")
"""A level's ``measure`` (what its payoff claims to predict, a domain's engagement measure)
and the game's ``fit`` section are read by ``gutlab fit`` (:mod:`gutlab.fit`) only; solving
ignores them."""
BRANCHES = ("ally", "cell")
"""How a level's sub-games are indexed by its parent: one per played ally strategy (the
paper's trees), or one per played (ally, adversary) cell."""
CELL_SEPARATOR = ".vs."
"""Joins the parent's ally and adversary strategy in the path of a cell-indexed sub-game;
strategy names (:data:`LABEL`) cannot hold a dot, so the label reads back unambiguously."""
DISTRIBUTIONS = {"normal": ("mean", "sd"), "uniform": ("low", "high")}
"""What a draw may follow, with its two parameters in order."""
MAX_DRAWS = 100
"""Random coefficients of one game (the pursuit game: 2); each costs one generator call per
solve."""
ACTION_KEY = "action"
"""The key of a strategy's mapping that holds its actions: what the domain does when the
strategy is chosen, in the domain's action vocabulary (see the domain's ``actions``). The
engine stores actions and never reads them; every other key of the mapping is a binding."""
MAX_ACTION_TEXT = 200
"""Longest text value of an action (a target score formula; the paper's: one word)."""
OBJECTIVES = ("max", "min")
RESERVED = frozenset(BUILTIN_FUNCTIONS) | {"pi", "e"}

# Limits, checked at load before anything is solved. The paper's trees have 3 levels of at
# most 3x3 strategies: 9 sub-games, 58 matrix cells in all. Each limit is far above that and
# keeps the worst accepted tree to seconds and megabytes (a 50x50 mixed game takes Gambit about
# 0.06 s; a tree of 10 strategies x 7 levels, 1.1 million sub-games, took 86 s and 3.4 GB).
MAX_LEVELS = 16
"""Levels per tree (the paper: 3)."""
MAX_STRATEGIES = 100
"""Strategies per side of one level (the paper: at most 3)."""
MAX_CELLS = 2500
"""Payoff cells of one sub-game, ally x adversary strategies (the paper: at most 9); 50x50
or 100x25, a twentieth of a second for Gambit."""
MAX_SUBGAMES = 1000
"""Sub-games of one tree if every ally strategy were played: the sum over levels of the
product of the ally strategy counts above, times the adversary's at a ``branch: cell`` level
(the paper: 1 + 2 + 6 = 9; the pursuit tree: 1 + 4 = 5)."""
MAX_TREE_CELLS = 100_000
"""Payoff cells over all those sub-games, what solving a whole tree costs (the paper: 58);
forty 50x50 mixed sub-games, about 3 s of solving."""
MAX_TREE_FORMULAS = 200_000
"""Formula evaluations to expand a tree once if every ally strategy is played: bindings per
strategy, payoff cells, in every sub-game (the paper: about 100); a fraction of a second."""
MAX_GAME_FORMULA_TEXT = 100_000
"""Characters of formula text in one game file, every occurrence counted (a YAML alias
repeats its text): the paper's games hold about 1000. Compiling costs up to about 30 µs a
character, so this bounds a hostile file's load at a few seconds (2500 table cells aliasing
one 4000-character formula would otherwise compile 10 million characters)."""
MAX_LABEL_LENGTH = 40
"""Longest level or strategy name (the paper's longest: 11 characters)."""
MAX_BUILT = 4096
"""Sub-games a tree keeps by their inputs (see :meth:`GameTree.solve_level`) before it forgets
them all: an episode's decisions meet a few hundred distinct encounters."""
MAX_BUILT_CELLS = 250_000
"""Payoff cells the kept sub-games may hold together before the tree forgets them all (2 MB of
matrices, with their solutions a few MB): the paper's tree is 58 cells, so 4096 of its
sub-games fit; at the largest accepted levels (25 x 100) about a hundred do, where 4096 would
hold 90 MB per loaded tree."""
CELLWISE_AFTER_BUILDS = 100
"""Builds of a level on arrays before its payoff's cell code is compiled, unless the process
holds it already (:data:`gutlab.formula.MAX_CELLWISE_KEPT`): compiling costs a millisecond or
two a level, and a level built cell by cell is about 10 µs faster, so a hundred builds repay
it. An episode of the paper builds each level about 70 times, so a single `gutlab run`
episode stays on arrays, while a sweep job of 5 seeds (about 350 builds) and every later job
of its worker use cell code."""
MAX_FILE_STEM = 200
"""Longest file stem :meth:`SubGame.file_stem` gives (file systems allow 255 bytes)."""
LABEL = re.compile(r"[A-Za-z][A-Za-z0-9_-]*\Z")
"""What a level or strategy name must look like: printable, safe in a file name (``gutlab
solve --nfg`` names one file per sub-game from the level and the path) and in a key path."""
_YAML_BOOLEANS = "YAML reads yes/no/on/off/true/false unquoted as booleans: quote it"


@dataclass(frozen=True)
class Side:
    """One player's strategy set at a level: names, and the values each strategy binds."""

    strategies: tuple[str, ...]
    bindings: dict[str, tuple[Formula, ...]]  # binding name -> one formula per strategy
    actions: tuple[Mapping[str, Any], ...] = ()  # per strategy: the domain's actions


@dataclass(frozen=True)
class Level:
    """One level of the tree: a zero-sum game between the ally (rows) and adversary (cols)."""

    name: str
    question: str
    needs: str
    objective: str
    ally: Side
    adversary: Side
    payoff: Formula | tuple[tuple[Formula, ...], ...]  # one formula, or one per cell
    observe: Mapping[str, str] = field(default_factory=dict)  # binding -> domain feature
    branch: str = "ally"  # "cell": one sub-game per played (ally, adversary) parent cell
    measure: str | None = None  # what the payoff predicts (gutlab fit); solving ignores it

    def observed_key(self, strategy: str, binding: str) -> str:
        """The state key under which a domain hands over the measured value of an observed
        ``binding`` for ``strategy`` (see :meth:`GameTree.environment`)."""
        return f"{self.name}.{strategy}.{binding}"

    def binding_values(self, side: Side, name: str, env: Mapping[str, Any]) -> list[float]:
        """One value per strategy of ``side`` for binding ``name``: the domain's measured
        value where it handed one over (an observed binding), else the declared formula."""
        formulas = side.bindings[name]
        if name not in self.observe:
            return [float(f.evaluate(env)) for f in formulas]
        values = []
        for strategy, formula in zip(side.strategies, formulas, strict=True):
            measured = env.get(self.observed_key(strategy, name))
            values.append(float(formula.evaluate(env)) if measured is None else measured)
        return values


@dataclass(frozen=True)
class _Binding:
    """How a level's matrix gets one binding, worked out once per tree: a binding whose every
    formula is literals only is one fixed, read-only vector; a measured one reads its state
    keys first (see :meth:`Level.binding_values`)."""

    name: str
    formulas: tuple[Formula, ...]
    shape: tuple[int, int]  # (rows, 1) for the ally, (1, cols) for the adversary
    fixed: np.ndarray | None  # the vector when it never changes, else None
    observed: tuple[str, ...] | None  # per strategy, the state key of a measured binding

    @property
    def source(self) -> tuple[float | str, ...] | None:
        """Where cellwise code finds each strategy's value, in an environment holding every
        value its level reads, as Python floats: the fixed value, the state key of the
        measured one, or the name a formula that is one bare name reads (``g: m``); None
        when some value is computed by a formula."""
        if self.fixed is not None:
            return tuple(self.fixed.ravel().tolist())
        if self.observed is not None:
            return self.observed
        if all(f.constant is not None or f.text.strip() in f.names_used
               for f in self.formulas):
            return tuple(f.text.strip() if f.constant is None else float(f.constant)
                         for f in self.formulas)
        return None


def _bindings_of(level: Level) -> tuple[_Binding, ...]:
    out = []
    rows, cols = len(level.ally.strategies), len(level.adversary.strategies)
    for side, shape in ((level.ally, (rows, 1)), (level.adversary, (1, cols))):
        for name, formulas in side.bindings.items():
            observed = fixed = None
            if name in level.observe:
                observed = tuple(level.observed_key(s, name) for s in side.strategies)
            elif all(f.constant is not None for f in formulas):
                fixed = np.array([float(f.constant) for f in formulas]).reshape(shape)
                fixed.flags.writeable = False  # shared by every decision: nobody writes in it
            out.append(_Binding(name, formulas, shape, fixed, observed))
    return tuple(out)


@dataclass(frozen=True)
class SubGame:
    """A solved sub-game: where it sits in the tree, its payoff matrix and its equilibrium."""

    level: str
    path: tuple[str, ...]  # the ancestors' ally strategies (``ally.vs.adversary`` for a cell)
    ally: tuple[str, ...]
    adversary: tuple[str, ...]
    matrix: np.ndarray  # in the level's own units (maximised or minimised as declared)
    objective: str
    solution: Solution  # probabilities; ``value`` in the level's own units

    def to_nfg(self) -> str:
        """This sub-game as Gambit ``.nfg`` text, payoffs in the ally-maximises convention."""
        from gutlab.plugins.gambit import to_nfg

        sign = 1.0 if self.objective == "max" else -1.0
        title = f"{self.level} | " + (" > ".join(self.path) or "root")
        if sign < 0:
            title += " (cost negated: ally maximises -payoff)"
        return to_nfg(sign * self.matrix, title=title, strategies=(self.ally, self.adversary))

    def file_stem(self, index: int) -> str:
        """A safe file name stem for this sub-game: its index, level and path.

        Level and strategy names match :data:`LABEL`, so the stem holds no separator and no
        '..'; a stem longer than :data:`MAX_FILE_STEM` is cut and ends in a hash of the whole.
        """
        stem = "_".join((f"{index:02d}", self.level, *self.path))
        if len(stem) <= MAX_FILE_STEM:
            return stem
        digest = hashlib.sha256(stem.encode()).hexdigest()[:12]
        return f"{stem[:MAX_FILE_STEM - 13]}-{digest}"


def _subgame(level: Level, path: tuple[str, ...], matrix: np.ndarray, solution: Solution
             ) -> SubGame:
    """``SubGame(...)`` for ``level``, its fields set in one step: a frozen dataclass's own
    ``__init__`` sets each field through ``object.__setattr__``, twice the cost, and a
    decision makes several."""
    sub = _NEW(SubGame)
    sub.__dict__.update(level=level.name, path=path, ally=level.ally.strategies,
                        adversary=level.adversary.strategies, matrix=matrix,
                        objective=level.objective, solution=solution)
    return sub


_NEW = object.__new__
_CellPlan = tuple[Callable, Callable, tuple[tuple[str, tuple[Formula, ...]], ...],
                  tuple[int, int]]
"""A level's cell code, the reader of its inputs, its bindings computed by formulas and its
shape (see :meth:`GameTree._cell_matrix`)."""
_NONE: Mapping[str, Any] = types.MappingProxyType({})
"""No computed bindings: the vectors of a level whose bindings are all fixed or measured."""
_FLOAT_SCOPE = "(floats)"
"""The key :meth:`GameTree.expand` sets in the environments it builds when every value in
them is a Python float (params, state, draws, derived values and bindings all are, when the
params, defaults and draws are): :meth:`GameTree._cell_matrix` then need not check the types
of a level's inputs. No formula can read it (it is not a name), no state can set it (it is
not declared), and those environments never leave the tree."""


@dataclass(frozen=True)
class Decision:
    """The solved tree for one state and the team strategy chosen from it."""

    subgames: tuple[SubGame, ...]
    leaves: tuple[tuple[tuple[str, ...], float], ...]  # (path, joint probability), DFS order
    path: tuple[str, ...]
    levels: tuple[str, ...]
    rule: str
    leaf: tuple[str, ...] = ()  # the chosen leaf as ``leaves`` names it (cells included)
    drawn: Mapping[str, float] = field(default_factory=dict)  # this solve's draws

    @property
    def choice(self) -> dict[str, str]:
        """The chosen strategy per level name."""
        return dict(zip(self.levels, self.path, strict=True))

    @property
    def probability(self) -> float:
        """Joint probability of the chosen path."""
        return dict(self.leaves)[self.leaf or self.path]


@dataclass(frozen=True)
class Draw:
    """A random coefficient of a game: ``distribution`` with its two parameters."""

    name: str
    distribution: str
    first: float
    second: float

    def sample(self, rng: np.random.Generator) -> float:
        """One value from the job's generator."""
        if self.distribution == "normal":
            return float(rng.normal(self.first, self.second))
        return float(rng.uniform(self.first, self.second))

    @property
    def mean(self) -> float:
        """The distribution's mean: the value without a generator."""
        if self.distribution == "normal":
            return self.first
        return (self.first + self.second) / 2


@dataclass
class GameTree:
    """A loaded, validated tree; :meth:`solve` turns a state into a :class:`Decision`."""

    name: str
    description: str
    source: str
    params: dict[str, float]
    state: dict[str, float]
    derived: dict[str, Formula]
    levels: tuple[Level, ...]
    solver: str = "gambit"
    draws: tuple[Draw, ...] = ()
    fit: Any = None  # the checked ``fit:`` section (gutlab.fit.FitSpec), or None
    cache: SolutionCache = field(init=False)
    _memo: dict[tuple, tuple] = field(init=False, default_factory=dict)  # by state
    observed_keys: frozenset[str] = field(init=False, default=frozenset())
    _state_keys: frozenset[str] = field(init=False, default=frozenset())  # what a state may set
    _bindings: dict[str, tuple[_Binding, ...]] = field(init=False, default_factory=dict)
    _constants: dict[str, float] = field(init=False, default_factory=dict)
    _by_cell: tuple[bool, ...] = field(init=False, default=())  # per level: next is by cell
    _sides: tuple = field(init=False, default=(), repr=False)  # per level: _strategy_bindings
    _rules: dict[str, Callable] = field(init=False, default_factory=dict, repr=False)
    _input_names: dict[str, tuple[str, ...]] = field(init=False, default_factory=dict)
    _inputs: dict[str, tuple[Callable, Callable]] = field(init=False, default_factory=dict)
    _built: dict[tuple, tuple[np.ndarray, Solution]] = field(init=False, default_factory=dict,
                                                             repr=False)
    _built_cells: int = field(init=False, default=0)  # payoff cells the store holds
    built_hits: int = field(init=False, default=0)
    _cellwise: dict[str, _CellPlan | bool] = field(init=False, default_factory=dict,
                                                 repr=False)
    _array_builds: dict[str, int] = field(init=False, default_factory=dict, repr=False)
    _level_names: tuple[str, ...] = field(init=False, default=())
    _floats: bool = field(init=False, default=False)  # params, draws' means, state: floats

    def __post_init__(self) -> None:
        self.cache = SolutionCache(self.solver)
        self._bindings = {level.name: _bindings_of(level) for level in self.levels}
        self._constants = {**self.params, **{d.name: d.mean for d in self.draws}}
        self._sides = tuple((_strategy_bindings(level, level.ally),
                             _strategy_bindings(level, level.adversary))
                            for level in self.levels)
        self._by_cell = tuple(depth + 1 < len(self.levels)
                              and self.levels[depth + 1].branch == "cell"
                              for depth in range(len(self.levels)))
        for level in self.levels:
            names = self._input_names[level.name] = _level_inputs(level)
            self._inputs[level.name] = (_reader(names), struct.Struct(f"{len(names)}d").pack)
        self.observed_keys = frozenset(key for level in self.levels
                                       for key in _measured_keys(level))
        self._state_keys = frozenset(self.state) | self.observed_keys
        self._level_names = tuple(level.name for level in self.levels)
        self._floats = {*map(type, self._constants.values()),
                        *map(type, self.state.values())} <= _FLOAT_ONLY

    # -- evaluation -------------------------------------------------------------------------
    def environment(self, state: Mapping[str, float] | None = None,
                    drawn: Mapping[str, float] | None = None) -> dict[str, float]:
        """Params, draws (``drawn``, else their means), the state (defaults overridden by
        ``state``) and the derived values."""
        with np.errstate(all="ignore"):  # once for every derived value
            return self._environment(state, drawn)

    def _environment(self, state: Mapping[str, float] | None,
                     drawn: Mapping[str, float] | None) -> dict[str, float]:
        """:meth:`environment` for a caller already inside ``np.errstate(all="ignore")``."""
        given = {}
        if state:
            if not self._state_keys.issuperset(state):
                name = sorted(state.keys() - self._state_keys)[0]
                raise ConfigError(f"unknown state variable {name!r}", file=self.source,
                                  key="state", suggestion=did_you_mean(name, self.state)
                                  or f"declared: {', '.join(self.state)}")
            try:
                given = (state if {*map(type, state.values())} <= _FLOAT_ONLY
                         else {k: float(v) for k, v in state.items()})
            except (TypeError, ValueError, OverflowError):
                name, bad = next((k, v) for k, v in state.items() if not _is_number(v))
                raise ConfigError(f"state variable {name!r} must be a finite number, got "
                                  f"{short_repr(bad)}", file=self.source,
                                  key=f"state.{name}") from None
        env = {**self._constants, **(drawn or {}), **self.state, **given}
        for name, formula in self.derived.items():
            value = formula.evaluate(env)
            if value.__class__ is not float or not math.isfinite(value):
                check_finite(value, file=self.source, key=f"derived.{name}")
                value = float(value)
            env[name] = value
        return env

    def matrix(self, level: Level, env: Mapping[str, Any]) -> np.ndarray:
        """The level's payoff matrix in an environment holding the ancestors' bindings."""
        with np.errstate(all="ignore"):  # once per level: the formulas below evaluate bare
            return self._matrix(level, env)

    def _matrix(self, level: Level, env: Mapping[str, Any]) -> np.ndarray:
        """:meth:`matrix` inside ``np.errstate``: by the payoff's cell-by-cell code when it
        can (:meth:`_cell_matrix`), else on arrays (:meth:`_array_matrix`)."""
        plan = self._cellwise.get(level.name)
        if plan is None:
            plan = self._cellwise_plan(level)
        if plan:
            matrix = self._cell_matrix(level, env, plan)
            if matrix is not None:
                return matrix
        return self._array_matrix(level, env)

    def _cell_matrix(self, level: Level, env: Mapping[str, Any], plan: _CellPlan
                     ) -> np.ndarray | None:
        """The matrix by the payoff's cell code (:meth:`gutlab.formula.Formula.cellwise`,
        in ``plan`` with the level's input reader and bindings) when every value
        the level reads is a Python float (as in every environment :meth:`expand` builds):
        then it is bit for bit the matrix of :meth:`_array_matrix`. None where the array code
        has the last word: a value that is not a float, a binding that is not one number
        or fails, a missing measured value, a division by zero, a cell that is not finite
        (the arrays give their value or their error, in their own order)."""
        cells, read, computed, shape = plan
        try:
            if not (env.get(_FLOAT_SCOPE) or {*map(type, read(env))} <= _FLOAT_ONLY):
                return None
            listed = cells(env, {name: [float(f.evaluate(env)) for f in formulas]
                                 for name, formulas in computed} if computed else _NONE)
        except (ArithmeticError, ValueError, TypeError, KeyError, IndexError, ConfigError):
            return None  # (a binding's error too: the arrays name the first, in their order)
        total = sum(listed)
        if total - total != 0.0:  # a cell is inf or nan (or the sum overflows)
            return None
        matrix = np.array(listed, dtype=float)
        matrix.shape = shape
        return matrix

    def _array_matrix(self, level: Level, env: Mapping[str, Any]) -> np.ndarray:
        """The matrix by the payoff's array code: the reference, and the only code that
        reports a payoff's errors."""
        local = dict(env)
        rows, cols = len(level.ally.strategies), len(level.adversary.strategies)
        for binding in self._bindings[level.name]:
            if binding.fixed is not None:
                local[binding.name] = binding.fixed
                continue
            formulas = binding.formulas
            try:
                if binding.observed is None:
                    listed = [float(f.evaluate(env)) for f in formulas]
                else:
                    listed = [float(f.evaluate(env)) if measured is None else measured
                              for f, measured in zip(formulas, map(env.get, binding.observed),
                                                     strict=True)]
                values = np.array(listed).reshape(binding.shape)
            except (TypeError, ValueError):
                raise _not_one_number(formulas, env) from None
            values.flags.writeable = False  # a helper cannot write into a binding
            local[binding.name] = values
        try:
            if isinstance(level.payoff, Formula):
                values = np.asarray(level.payoff.evaluate(local), dtype=float)
                if values.shape != (rows, cols):
                    values = np.broadcast_to(values, (rows, cols))
            else:
                values = np.empty((rows, cols))
                for g, row in enumerate(level.payoff):
                    for k, cell in enumerate(row):
                        value = cell.evaluate(local)
                        if value.__class__ is not float:  # an array: its own cell of it
                            value = np.broadcast_to(value, (rows, cols))[g, k]
                        values[g, k] = value
        except (TypeError, ValueError) as error:
            raise ConfigError(f"the payoff is not a number or a {rows}x{cols} matrix here "
                              f"({str(error).splitlines()[0][:120] if str(error) else error!r})",
                              file=self.source, key=f"levels.{level.name}.payoff",
                              suggestion="combine the bindings with arithmetic; a helper must "
                              "return one value per cell") from None
        matrix = np.array(values, dtype=float)
        if not np.isfinite(matrix).all():
            check_finite(matrix, file=self.source, key=f"levels.{level.name}.payoff",
                         labels=(level.ally.strategies, level.adversary.strategies))
        return matrix

    def _cellwise_plan(self, level: Level) -> _CellPlan | bool:
        """The level's payoff compiled cell by cell, with what :meth:`_cell_matrix` reads
        (kept by the tree), or False: a table of formulas, a formula left to arrays, or a
        level built fewer than :data:`CELLWISE_AFTER_BUILDS` times whose code the process
        does not hold yet (asked again at its next build)."""
        bindings = self._bindings[level.name]
        cells = None
        if isinstance(level.payoff, Formula):
            builds = self._array_builds[level.name] = self._array_builds.get(level.name, 0) + 1
            if 1 < builds <= CELLWISE_AFTER_BUILDS:  # asked at the first build, then after
                return False
            cells = level.payoff.cellwise({b.name: b.shape for b in bindings},
                                          len(level.ally.strategies),
                                          len(level.adversary.strategies),
                                          {b.name: b.source for b in bindings if b.source},
                                          compile_new=builds > CELLWISE_AFTER_BUILDS)
            if cells is NOT_COMPILED:
                return False
        computed = tuple((b.name, b.formulas) for b in bindings if not b.source)
        shape = (len(level.ally.strategies), len(level.adversary.strategies))
        plan = False if cells is None else (cells, self._inputs[level.name][0], computed, shape)
        self._cellwise[level.name] = plan
        return plan

    def solve_level(self, level: Level, env: Mapping[str, Any], path: tuple[str, ...]) -> SubGame:
        """Build and solve one sub-game (through the store by inputs, then the matrix
        cache)."""
        with np.errstate(all="ignore"):
            return self._solve_level(level, env, path)

    def _solve_level(self, level: Level, env: Mapping[str, Any], path: tuple[str, ...]
                     ) -> SubGame:
        """:meth:`solve_level` for a caller already inside ``np.errstate(all="ignore")``.

        A sub-game is a function of the values its level reads (params, state, derived values,
        ancestors' bindings, measured values): a level met again with the very same values
        (bit for bit: -0.0 is not 0.0) is taken from the store, neither built nor solved."""
        read, pack = self._inputs[level.name]
        try:
            key = (level.name, pack(*read(env)))
        except (KeyError, struct.error, TypeError):  # an absent value, or not a float
            names = self._input_names[level.name]
            key = (level.name, *(_exactly(env.get(name)) for name in names))
        try:
            found = self._built.get(key)
        except TypeError:  # a caller's environment holding an array: built, never kept
            found = key = None
        if found is not None:
            self.built_hits += 1
            matrix, solution = found
            return _subgame(level, path, matrix.copy(), solution)
        matrix = self._matrix(level, env)
        solution = self.cache.solve_for(matrix, level.objective)
        if key is not None:
            if (len(self._built) >= MAX_BUILT
                    or self._built_cells + matrix.size > MAX_BUILT_CELLS):
                self._built.clear()
                self._built_cells = 0
            self._built_cells += matrix.size
            kept = matrix.copy()
            kept.setflags(write=False)
            self._built[key] = (kept, solution)
        return _subgame(level, path, matrix, solution)

    def expand(self, state: Mapping[str, float] | None = None,
               drawn: Mapping[str, float] | None = None):
        """Every sub-game reached with non-zero probability, and the joint over leaves."""
        try:  # the state's pairs in any order (a set: no sort), the draws' in theirs
            if (state and 0.0 in state.values()) or (drawn and 0.0 in drawn.values()):
                key = (frozenset((k, _exactly(v)) for k, v in (state or {}).items()),
                       tuple((k, _exactly(v)) for k, v in (drawn or {}).items()))
            else:  # 0.0 == -0.0 but 1 / x differs: zeros are keyed by their sign above
                key = (frozenset(state.items()) if state else None,
                       tuple(drawn.items()) if drawn else None)
            found = self._memo.get(key)
        except (TypeError, ValueError):  # an unhashable value (environment() names it)
            key, found = None, None
        if found is not None:
            return found
        subgames: list[SubGame] = []
        leaves: list[tuple[tuple[str, ...], float]] = []
        levels, by_cell = self.levels, self._by_cell

        # Sub-games of one level that read the same values (siblings whose payoff reads no
        # differing ancestor binding) are the same game: the store by inputs builds it once.
        def visit(depth: int, scope: dict[str, Any], path: tuple[str, ...], p: float) -> None:
            level = levels[depth]
            last = depth + 1 == len(levels)
            sub = self._solve_level(level, scope, path)
            subgames.append(sub)
            adversary = sub.solution.adversary.tolist() if by_cell[depth] else ()
            for g, weight in enumerate(sub.solution.ally.tolist()):
                if weight <= PROBABILITY_FLOOR:
                    continue
                name = level.ally.strategies[g]
                child = _bound(self._sides[depth][0][g], scope)  # a leaf's too: its errors
                if not by_cell[depth]:
                    if last:
                        leaves.append(((*path, name), p * weight))
                    else:
                        visit(depth + 1, child, (*path, name), p * weight)
                    continue
                for k, against in enumerate(adversary):
                    if against <= PROBABILITY_FLOOR:
                        continue
                    other = level.adversary.strategies[k]
                    cell = {**child, **_bound(self._sides[depth][1][k], scope, only=True)}
                    visit(depth + 1, cell, (*path, f"{name}{CELL_SEPARATOR}{other}"),
                          p * weight * against)

        with np.errstate(all="ignore"):  # once: every formula below evaluates bare
            env = self._environment(state, drawn)
            # the state is converted and derived values are floats: the rest decides
            env[_FLOAT_SCOPE] = self._floats and (not drawn or {*map(type, drawn.values())}
                                                  <= _FLOAT_ONLY)
            visit(0, env, (), 1.0)
        result = (tuple(subgames), tuple(leaves))
        if len(self._memo) > 4096:
            self._memo.clear()
        if key is not None:
            self._memo[key] = result
        return result

    def check_default(self) -> None:
        """Every sub-game the tree can hold is finite at the default state (the check at load).

        Every strategy is visited whatever its equilibrium weight, so nothing is solved and no
        solver is imported (a finite zero-sum game always has an equilibrium): loading a game
        for an episode whose method never solves it costs no Gambit import.
        """

        def visit(depth: int, scope: dict[str, Any]) -> None:
            if depth == len(self.levels):
                return
            level = self.levels[depth]
            self._array_matrix(level, scope)  # the reference, and nothing compiled at load
            for g in range(len(level.ally.strategies)):
                child = _bound(self._sides[depth][0][g], scope)
                if not self._by_cell[depth]:
                    visit(depth + 1, child)
                    continue
                for k in range(len(level.adversary.strategies)):
                    visit(depth + 1, {**child, **_bound(self._sides[depth][1][k], scope,
                                                        only=True)})

        with np.errstate(all="ignore"):  # the bindings evaluate bare, as in expand
            visit(0, self.environment())

    def solve(
        self,
        state: Mapping[str, float] | None = None,
        *,
        rule: str = "map",
        rng: np.random.Generator | None = None,
    ) -> Decision:
        """Solve the tree for a state and pick the team strategy by ``rule``; the game's
        draws come from ``rng`` first (their means without one)."""
        drawn = ({d.name: d.sample(rng) for d in self.draws}
                 if self.draws and rng is not None else {})
        try:
            subgames, leaves = self.expand(state, drawn)
        except ConfigError as error:
            if not drawn:
                raise
            raise self._at_draws(error, state, drawn) from None
        pick = self._rules.get(rule)
        if pick is None:  # resolved once per tree: a registry lookup costs microseconds
            pick = self._rules[rule] = registry("rule").get(rule)
        index = pick([p for _, p in leaves], rng)
        leaf = leaves[index][0]
        if any(self._by_cell):  # a cell's part names its adversary too
            path = tuple(part.split(CELL_SEPARATOR)[0] for part in leaf)
        else:
            path = leaf
        decision = _NEW(Decision)  # as _subgame: the fields in one step
        decision.__dict__.update(subgames=subgames, leaves=leaves, path=path,
                                 levels=self._level_names, rule=rule, leaf=leaf, drawn=drawn)
        return decision

    def _at_draws(self, error: ConfigError, state: Mapping[str, float] | None,
                  drawn: Mapping[str, float]) -> ConfigError:
        """``error`` of a solve at ``drawn``, naming the draw that caused it: a normal draw is
        unbounded, so a payoff checked at the draws' means (at load) can still fail at some
        seed; the state is blamed only if it fails at the means too."""
        try:
            self.expand(state)
        except ConfigError:
            return error  # the state's own fault, whatever the draws
        culprits = []
        for draw in self.draws:
            try:
                self.expand(state, {draw.name: drawn[draw.name]})
            except ConfigError:
                culprits.append(draw)
        named = culprits[:1] or list(self.draws)  # none alone: they fail together
        values = ", ".join(f"{d.name}={drawn[d.name]:.6g} (draws.{d.name}: {d.distribution} "
                           f"[{d.first:g}, {d.second:g}])" for d in named)
        which = "draw" if len(named) == 1 else "draws"
        return ConfigError(f"{error.message} at the {which} {values} of this solve, finite "
                           f"at the means", file=error.file, key=error.key,
                           suggestion=f"keep the payoff finite for every value of the {which}: "
                           "a normal draw can take any value, a uniform one stays within its "
                           "bounds")

    def strategy_sets(self) -> list[tuple[str, tuple[str, ...], tuple[str, ...]]]:
        return [(lv.name, lv.ally.strategies, lv.adversary.strategies) for lv in self.levels]


# -- loading -------------------------------------------------------------------------------


def _is_number(value: Any) -> bool:
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def _level_inputs(level: Level) -> tuple[str, ...]:
    """Every value a level's sub-game is built from: the names its payoff and bindings read
    (but its own bindings) and the state keys of its measured bindings."""
    payoff = ((level.payoff,) if isinstance(level.payoff, Formula)
              else tuple(cell for row in level.payoff for cell in row))
    formulas = (*payoff, *(f for side in (level.ally, level.adversary)
                           for fs in side.bindings.values() for f in fs))
    own = set(level.ally.bindings) | set(level.adversary.bindings)
    used = set().union(*(f.names_used for f in formulas)) - own
    return (*sorted(used), *_measured_keys(level))


def _measured_keys(level: Level) -> list[str]:
    """The state keys of a level's measured (observed) bindings, one per strategy."""
    return [level.observed_key(strategy, binding)
            for side in (level.ally, level.adversary)
            for binding in side.bindings if binding in level.observe
            for strategy in side.strategies]


def _reader(names: tuple[str, ...]) -> Callable[[Mapping[str, Any]], tuple]:
    """A function giving the values of ``names`` in a mapping, as a tuple."""
    if len(names) > 1:
        return operator.itemgetter(*names)
    if names:
        (name,) = names
        return lambda env: (env[name],)
    return lambda env: ()


_FLOAT_ONLY = frozenset({float})
"""The types of a level's inputs for its cell-by-cell code: exactly Python's float (numpy's
float64 is a subclass, float32 and ints promote differently)."""


def _exactly(value: Any) -> Any:
    """A key that tells apart what ``==`` does not: 0.0 and -0.0 (1/x differs)."""
    return (value, math.copysign(1.0, value)) if isinstance(value, float) else value


_StrategyBinding = tuple[str, Formula, float | None, str | None]
"""One binding of one strategy, worked out once per tree: its name, its formula, the formula's
value if it is literals only, and the state key of its measured value if it is observed."""


def _strategy_bindings(level: Level, side: Side) -> tuple[tuple[_StrategyBinding, ...], ...]:
    """Per strategy of ``side``, its bindings as :func:`_bound` reads them."""
    return tuple(
        tuple((binding, formulas[index],
               None if formulas[index].constant is None else float(formulas[index].constant),
               level.observed_key(name, binding) if binding in level.observe else None)
              for binding, formulas in side.bindings.items())
        for index, name in enumerate(side.strategies))


def _bound(bindings: tuple[_StrategyBinding, ...], scope: Mapping[str, Any], *,
           only: bool = False) -> dict[str, Any]:
    """``scope`` (unless ``only``) plus one strategy's ``bindings``: the domain's measured
    value of an observed binding, else the declared formula's."""
    out = {} if only else dict(scope)
    for binding, formula, constant, observed in bindings:
        measured = None if observed is None else scope.get(observed)
        if measured is not None:
            out[binding] = measured
        elif constant is not None:
            out[binding] = constant
        else:
            try:
                out[binding] = float(formula.evaluate(scope))
            except (TypeError, ValueError):
                raise _not_one_number((formula,), scope) from None
    return out


def _not_one_number(formulas: Sequence[Formula], env: Mapping[str, Any]) -> ConfigError:
    """The error for a binding whose value is not one number (a helper returned an array)."""
    for formula in formulas:
        value = formula(env)
        if np.size(value) != 1:
            return ConfigError(f"a binding must be one number, got an array of shape "
                               f"{np.shape(value)}", file=formula.file, key=formula.key,
                               suggestion="bindings are read per strategy: compute matrices "
                               "in the payoff")
    return ConfigError("a binding must be one number", file=formulas[0].file,
                       key=formulas[0].key)


def _path(key: str, name: Any) -> str:
    """``key.name`` for a key path in an error; a name that is not short printable ASCII
    text is shown escaped, so a hostile key cannot reach the terminal raw."""
    if (isinstance(name, str) and name.isascii() and name.isprintable()
            and len(name) <= MAX_LABEL_LENGTH):
        return f"{key}.{name}" if key else name
    return f"{key}[{short_repr(name)}]"


def _check_keys(mapping: Mapping, allowed: Sequence[str], *, file: str, key: str) -> None:
    for name in mapping:
        if name not in allowed:
            raise ConfigError(f"unknown key {short_repr(name)}", file=file,
                              key=_path(key, name),
                              suggestion=did_you_mean(str(name), allowed)
                              or f"allowed keys: {', '.join(allowed)}")


def _mapping(value: Any, *, file: str, key: str, what: str) -> Mapping:
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ConfigError(f"expected {what}, got {type(value).__name__} {short_repr(value)}",
                          file=file, key=key)
    return value


def _text(value: Any, *, file: str, key: str) -> str:
    if value is None:
        return ""
    if not isinstance(value, str):
        raise ConfigError(f"expected text, got {type(value).__name__} {short_repr(value)}",
                          file=file, key=key, suggestion="quote it")
    return value


def _number(value: Any, *, file: str, key: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"expected a number, got {short_repr(value)}", file=file, key=key,
                          suggestion=_YAML_BOOLEANS if isinstance(value, bool)
                          else "write expressions under 'derived'")
    if not _is_number(value):
        raise ConfigError(f"expected a finite number, got {short_repr(value)}", file=file,
                          key=key, suggestion="numbers must fit a float (about 1.8e308 at "
                          "most), and NaN and infinity are not numbers here")
    return float(value)


def _check_name(name: Any, *, file: str, key: str) -> str:
    """A variable name: a string matching :data:`ASCII_NAME` (why ASCII: see there)."""
    if isinstance(name, str) and not name.isascii():
        odd = next(char for char in name if not char.isascii())
        raise ConfigError(f"{excerpt(name)} is not a usable variable name: "
                          f"{describe_non_ascii(odd)}", file=file, key=key,
                          suggestion="names are plain ASCII letters, digits and _")
    if not isinstance(name, str) or not ASCII_NAME.match(name):
        raise ConfigError(f"{short_repr(name)} is not a usable variable name", file=file,
                          key=key, suggestion=_YAML_BOOLEANS if isinstance(name, bool) else
                          "use letters, digits and _, starting with a letter")
    return name


def _check_label(name: Any, *, file: str, key: str, what: str) -> str:
    """A level or strategy name: a string matching :data:`LABEL`, at most
    :data:`MAX_LABEL_LENGTH` characters."""
    if isinstance(name, bool) or name is None:
        raise ConfigError(f"{what} {name!r} is not a name", file=file, key=key,
                          suggestion=_YAML_BOOLEANS if name is not None else
                          "write a name (null is not one)")
    if not isinstance(name, str):
        raise ConfigError(f"{what} {short_repr(name)} is not a name", file=file, key=key,
                          suggestion="names are text: quote it, or name it (for example "
                          f"'s{name}')")
    if not name.isascii():
        odd = next(char for char in name if not char.isascii())
        raise ConfigError(f"{what} {excerpt(name)} is not usable: {describe_non_ascii(odd)}",
                          file=file, key=key, suggestion="names are plain ASCII")
    if not LABEL.match(name) or len(name) > MAX_LABEL_LENGTH:
        raise ConfigError(f"{what} {excerpt(name)} is not usable", file=file, key=key,
                          suggestion=f"use letters, digits, _ and -, starting with a letter, "
                          f"at most {MAX_LABEL_LENGTH} characters")
    return name


class _Names:
    """Every name a formula may read, with the place that declared it (to refuse clashes)."""

    def __init__(self, file: str) -> None:
        self.file = file
        self.origin: dict[str, str] = {}

    def declare(self, name: str, key: str) -> None:
        _check_name(name, file=self.file, key=key)
        if name in RESERVED:
            raise ConfigError(f"{name!r} is the name of a built-in function or constant",
                              file=self.file, key=key, suggestion="rename the variable")
        if name in self.origin:
            raise ConfigError(f"{name!r} is declared twice (first at {self.origin[name]})",
                              file=self.file, key=key, suggestion="rename one of them")
        self.origin[name] = key


def _side(value: Any, *, file: str, key: str, visible: set[str],
          formulas: _GameFormulas) -> Side:
    """Parse a strategy set: a list of names, or a mapping name -> {binding: value}."""
    if isinstance(value, Sequence) and not isinstance(value, str):
        listed = list(value)
        for index, name in enumerate(listed):
            _check_label(name, file=file, key=f"{key}[{index}]", what="strategy")
            if listed.index(name) != index:
                raise ConfigError(f"strategy {name!r} is listed twice", file=file,
                                  key=f"{key}[{index}]", suggestion="each strategy once")
        value = {name: None for name in listed}
    value = _mapping(value, file=file, key=key, what="a mapping of strategy names to bindings")
    if not value:
        raise ConfigError("the strategy set is empty", file=file, key=key,
                          suggestion="list at least one strategy")
    if len(value) > MAX_STRATEGIES:
        raise ConfigError(f"{len(value)} strategies, the limit is {MAX_STRATEGIES}", file=file,
                          key=key, suggestion="split the decision into levels")
    strategies = tuple(_check_label(s, file=file, key=_path(key, s), what="strategy")
                       for s in value)
    per_strategy = {s: dict(_mapping(value[s], file=file, key=f"{key}.{s}", what="a mapping "
                                     "of binding names to numbers or expressions"))
                    for s in strategies}
    actions = tuple(_actions(per_strategy[s].pop(ACTION_KEY, None), file=file,
                             key=f"{key}.{s}.{ACTION_KEY}") for s in strategies)
    for s in strategies:
        for binding in per_strategy[s]:
            _check_name(binding, file=file, key=_path(f"{key}.{s}", binding))
    names = list(per_strategy[strategies[0]])
    for s in strategies:
        if set(per_strategy[s]) != set(names):
            missing = sorted(set(names) ^ set(per_strategy[s]))
            raise ConfigError(f"strategy {s!r} binds {sorted(per_strategy[s])} but "
                              f"{strategies[0]!r} binds {sorted(names)}", file=file,
                              key=f"{key}.{s}", suggestion=f"bind {missing} in every strategy")
    bindings = {
        name: tuple(
            formulas(per_strategy[s][name], visible, key=f"{key}.{s}.{name}")
            for s in strategies
        )
        for name in names
    }
    return Side(strategies, bindings, actions)


def _actions(value: Any, *, file: str, key: str) -> Mapping[str, Any]:
    """A strategy's actions: names to plain values (numbers, booleans, short text). What they
    mean is the domain's to check (its action vocabulary); the engine only keeps them."""
    value = _mapping(value, file=file, key=key, what="a mapping of action names to values")
    for name, item in value.items():
        _check_name(name, file=file, key=_path(key, name))
        where = f"{key}.{name}"
        if isinstance(item, str):
            if len(item) > MAX_ACTION_TEXT or not item.isascii() or not item.isprintable():
                raise ConfigError(f"action value {excerpt(item)} is not usable", file=file,
                                  key=where, suggestion=f"printable ASCII text, at most "
                                  f"{MAX_ACTION_TEXT} characters")
        elif not (isinstance(item, bool) or _is_number(item)):
            raise ConfigError(f"an action value is a number, a boolean or text, got "
                              f"{short_repr(item)}", file=file, key=where,
                              suggestion="see the domain's actions: gutlab list domain")
    return dict(value)


def _observe(value: Any, level: Level, *, file: str, key: str) -> dict[str, str]:
    """A level's observed bindings: binding name -> the domain feature measured for it."""
    value = _mapping(value, file=file, key=key, what="a mapping of binding names to features")
    own = {**{b: "ally" for b in level.ally.bindings},
           **{b: "adversary" for b in level.adversary.bindings}}
    for binding, feature in value.items():
        if binding not in own:
            raise ConfigError(f"{short_repr(binding)} is not a binding of this level", file=file,
                              key=_path(key, binding), suggestion=did_you_mean(str(binding), own)
                              or "observe names a binding every strategy of a side declares")
        _check_label(feature, file=file, key=_path(key, binding), what="feature")
    return dict(value)


class _Size:
    """The worst-case size of the tree so far (every ally strategy played), against the
    limits, so that a tree too big to solve is refused at load, level by level."""

    def __init__(self, file: str) -> None:
        self.file = file
        self.subgames_here = 1  # sub-games of the next level
        self.subgames = 0
        self.cells = 0
        self.formulas = 0

    def add(self, key: str, rows: int, cols: int, formulas: int) -> None:
        """A level of ``rows`` x ``cols`` strategies evaluating ``formulas`` per sub-game."""
        if rows * cols > MAX_CELLS:
            raise ConfigError(f"a {rows}x{cols} game has {rows * cols} cells, the limit is "
                              f"{MAX_CELLS}", file=self.file, key=key,
                              suggestion="split the decision into levels")
        self.subgames += self.subgames_here
        self.cells += self.subgames_here * rows * cols
        if self.subgames > MAX_SUBGAMES:
            raise ConfigError(f"the tree reaches {self.subgames} sub-games if every ally "
                              f"strategy is played, the limit is {MAX_SUBGAMES}", file=self.file,
                              key=key, suggestion="fewer ally strategies or fewer levels")
        if self.cells > MAX_TREE_CELLS:
            raise ConfigError(f"the tree's sub-games hold {self.cells} payoff cells if every "
                              f"ally strategy is played, the limit is {MAX_TREE_CELLS}",
                              file=self.file, key=key,
                              suggestion="fewer strategies or fewer levels")
        self.formulas += self.subgames_here * formulas
        if self.formulas > MAX_TREE_FORMULAS:
            raise ConfigError(f"expanding the tree evaluates {self.formulas} formulas if every "
                              f"ally strategy is played, the limit is {MAX_TREE_FORMULAS}",
                              file=self.file, key=key,
                              suggestion="fewer bindings, strategies or levels")
        self.subgames_here *= rows

    def by_cell(self, parent_cols: int) -> None:
        """The next level is indexed by its parent's cells: ``parent_cols`` times as many."""
        self.subgames_here *= parent_cols


def _draws(value: Any, *, file: str, names: _Names) -> tuple[Draw, ...]:
    """A game's ``draws``: name -> {normal: [mean, sd]} or {uniform: [low, high]}."""
    value = _mapping(value, file=file, key="draws", what="a mapping of names to distributions")
    if len(value) > MAX_DRAWS:
        raise ConfigError(f"{len(value)} draws, the limit is {MAX_DRAWS}", file=file,
                          key="draws", suggestion="draw fewer coefficients")
    draws = []
    example = "beta: {normal: [1.2, 0.1]} or beta: {uniform: [0.5, 1.0]}"
    for name, spec in value.items():
        key = _path("draws", name)
        names.declare(name, key)
        spec = _mapping(spec, file=file, key=key, what="one distribution")
        if len(spec) != 1 or next(iter(spec)) not in DISTRIBUTIONS:
            raise ConfigError(f"expected one distribution ({', '.join(DISTRIBUTIONS)}), got "
                              f"{short_repr(list(spec))}", file=file, key=key,
                              suggestion=example)
        (distribution, numbers), = spec.items()
        labels = DISTRIBUTIONS[distribution]
        where = f"{key}.{distribution}"
        if (not isinstance(numbers, Sequence) or isinstance(numbers, str)
                or len(numbers) != 2):
            raise ConfigError(f"expected [{', '.join(labels)}], got {short_repr(numbers)}",
                              file=file, key=where, suggestion=example)
        first, second = (_number(n, file=file, key=f"{where}[{i}]")
                         for i, n in enumerate(numbers))
        floor, floor_name = (0.0, "0") if distribution == "normal" else (first, labels[0])
        if second < floor:
            raise ConfigError(f"{labels[1]} {second:g} is below {floor_name}", file=file,
                              key=where, suggestion=example)
        draws.append(Draw(name, distribution, first, second))
    return tuple(draws)


class _GameFormulas:
    """Compiles one game file's formulas: with the registered helpers, within
    :data:`MAX_GAME_FORMULA_TEXT`, and a text met again (a YAML alias) compiled once."""

    def __init__(self, file: str) -> None:
        self.file = file
        self.functions = {name: registry("helper").get(name)
                          for name in registry("helper").names()}
        self.characters = 0
        self.compiled: dict[tuple[str, frozenset[str]], Formula] = {}
        # (part of a kept formula's key: the helpers by identity, held alive by the entry)
        self.helpers = tuple(sorted((name, id(f)) for name, f in self.functions.items()))

    def __call__(self, text: Any, visible: set[str], *, key: str) -> Formula:
        if isinstance(text, str):
            self.characters += len(text)
            if self.characters > MAX_GAME_FORMULA_TEXT:
                raise ConfigError(f"the game's formulas hold more than {MAX_GAME_FORMULA_TEXT} "
                                  f"characters (every occurrence counted, aliases too)",
                                  file=self.file, key=key,
                                  suggestion="name a repeated expression once under 'derived'")
        seen = (text, frozenset(visible)) if isinstance(text, str) else None
        earlier = self.compiled.get(seen) if seen is not None else None
        if earlier is not None:
            return earlier.at(self.file, key)
        kept = _KEPT_FORMULAS.get((*seen, self.helpers)) if seen is not None else None
        if kept is not None:  # (every job of a sweep loads the same game)
            formula = kept[0].at(self.file, key)
        else:
            formula = compile_formula(text, visible, functions=self.functions,
                                      file=self.file, key=key)
            if seen is not None:
                if len(_KEPT_FORMULAS) >= MAX_KEPT_FORMULAS:
                    _KEPT_FORMULAS.clear()
                _KEPT_FORMULAS[(*seen, self.helpers)] = (formula, self.functions)
        if seen is not None:
            self.compiled[seen] = formula
        return formula


MAX_KEPT_FORMULAS = 4096
"""Most compiled formulas a process keeps between game loads (each at most
``formula.MAX_LENGTH`` characters; the shipped games have about 30 each)."""
_KEPT_FORMULAS: dict[tuple[Any, ...], tuple[Formula, Mapping[str, Any]]] = {}
"""(text, the names it may read, the registered helpers' ids) -> its compiled Formula and
those helpers (kept alive, so no other object takes their ids): the same inputs compile to
the same code, so a later load takes it with its own file and key."""


def load_game(config: Mapping[str, Any], *, source: str, solver: str = "gambit") -> GameTree:
    """Validate a game mapping (as composed by Hydra) and compile every formula in it."""
    file = source
    config = _mapping(config, file=file, key="", what="a game mapping")
    _check_keys(config, GAME_KEYS, file=file, key="")
    formulas = _GameFormulas(file)
    names = _Names(file)

    params = {}
    for name, value in _mapping(config.get("params"), file=file, key="params",
                                what="a mapping of parameter names to numbers").items():
        names.declare(name, _path("params", name))
        params[name] = _number(value, file=file, key=f"params.{name}")
    draws = _draws(config.get("draws"), file=file, names=names)
    state = {}
    for name, value in _mapping(config.get("state"), file=file, key="state",
                                what="a mapping of state variables to default numbers").items():
        names.declare(name, _path("state", name))
        state[name] = _number(value, file=file, key=f"state.{name}")
    derived = {}
    for name, text in _mapping(config.get("derived"), file=file, key="derived",
                               what="a mapping of names to expressions").items():
        _check_name(name, file=file, key=_path("derived", name))
        derived[name] = formulas(text, set(names.origin), key=f"derived.{name}")
        names.declare(name, f"derived.{name}")

    level_configs = _mapping(config.get("levels"), file=file, key="levels",
                             what="a mapping of level names to levels")
    if not level_configs:
        raise ConfigError("the game has no levels", file=file, key="levels",
                          suggestion="declare at least one level")
    if len(level_configs) > MAX_LEVELS:
        raise ConfigError(f"{len(level_configs)} levels, the limit is {MAX_LEVELS}", file=file,
                          key="levels", suggestion="merge levels")
    size = _Size(file)
    inherited: set[str] = set()  # ancestors' ally bindings, visible to every later level
    levels = []
    for level_name, raw in level_configs.items():
        _check_label(level_name, file=file, key=_path("levels", level_name), what="level")
        key = f"levels.{level_name}"
        raw = _mapping(raw, file=file, key=key, what="a level mapping")
        _check_keys(raw, LEVEL_KEYS, file=file, key=key)
        for required in ("objective", "ally", "adversary", "payoff"):
            if raw.get(required) is None:
                raise ConfigError(f"missing required key {required!r}", file=file,
                                  key=f"{key}.{required}")
        objective = raw["objective"]
        if not isinstance(objective, str) or objective not in OBJECTIVES:
            raise ConfigError(f"objective must be 'max' or 'min', got "
                              f"{short_repr(objective)}", file=file, key=f"{key}.objective",
                              suggestion="max for a win probability, min for a cost")
        needs = raw.get("needs", "teaming")
        if not isinstance(needs, str) or needs not in NEED_LEVELS:
            raise ConfigError(f"unknown needs level {short_repr(needs)}", file=file,
                              key=f"{key}.needs", suggestion=did_you_mean(str(needs),
                                                                          NEED_LEVELS)
                              or f"one of {', '.join(NEED_LEVELS)}")
        question = _text(raw.get("question"), file=file, key=f"{key}.question")
        branch = raw.get("branch", "ally")
        if not isinstance(branch, str) or branch not in BRANCHES:
            raise ConfigError(f"unknown branch {short_repr(branch)}", file=file,
                              key=f"{key}.branch", suggestion="ally (one sub-game per ally "
                              "strategy of the parent) or cell (one per ally x adversary cell)")
        if branch == "cell":
            if not levels:
                raise ConfigError("the first level has no parent to branch on", file=file,
                                  key=f"{key}.branch", suggestion="remove branch here")
            inherited |= set(levels[-1].adversary.bindings)  # the parent's cell is fixed
            size.by_cell(len(levels[-1].adversary.strategies))
        for side_key in ("ally", "adversary"):  # the sizes first: refuse before compiling
            count = len(raw[side_key]) if isinstance(raw[side_key], Sequence | Mapping) else 0
            if count > MAX_STRATEGIES:
                raise ConfigError(f"{count} strategies, the limit is {MAX_STRATEGIES}",
                                  file=file, key=f"{key}.{side_key}",
                                  suggestion="split the decision into levels")
        scope = set(names.origin) | inherited
        ally = _side(raw["ally"], file=file, key=f"{key}.ally", visible=scope,
                     formulas=formulas)
        adversary = _side(raw["adversary"], file=file, key=f"{key}.adversary", visible=scope,
                          formulas=formulas)
        rows, cols = len(ally.strategies), len(adversary.strategies)
        payoff_formulas = rows * cols if isinstance(raw["payoff"], Mapping) else 1
        size.add(key, rows, cols, 2 * rows * len(ally.bindings) + cols * len(adversary.bindings)
                 + payoff_formulas)
        for side_key, side in (("ally", ally), ("adversary", adversary)):
            for binding in side.bindings:
                names.declare(binding, f"{key}.{side_key}.{side.strategies[0]}.{binding}")
        own = set(ally.bindings) | set(adversary.bindings)
        payoff_scope = scope | own
        payoff = raw["payoff"]
        if isinstance(payoff, Mapping):
            _check_keys(payoff, ("table",), file=file, key=f"{key}.payoff")
            payoff = _table(payoff.get("table"), ally, adversary, file=file,
                            key=f"{key}.payoff.table", visible=payoff_scope, formulas=formulas)
        else:
            payoff = formulas(payoff, payoff_scope, key=f"{key}.payoff")
        inherited |= set(ally.bindings)
        level = Level(level_name, question, needs, objective, ally, adversary, payoff)
        observe = _observe(raw.get("observe"), level, file=file, key=f"{key}.observe")
        measure = raw.get("measure")
        if measure is not None:
            _check_label(measure, file=file, key=f"{key}.measure", what="measure")
        levels.append(Level(level_name, question, needs, objective, ally, adversary, payoff,
                            observe, branch, measure))

    tree = GameTree(_text(config.get("name"), file=file, key="name") or source,
                    _text(config.get("description"), file=file, key="description"),
                    source, params, state, derived, tuple(levels), solver, draws)
    if config.get("fit") is not None:
        from gutlab.fit import check_fit_section

        tree.fit = check_fit_section(config["fit"], tree)
    registry("solver").resolve(solver)
    tree.check_default()  # the default state must give finite sub-games: fail at load
    return tree


def _table(rows: Any, ally: Side, adversary: Side, *, file: str, key: str,
           visible: set[str], formulas: _GameFormulas):
    shape = (len(ally.strategies), len(adversary.strategies))
    if (not isinstance(rows, Sequence) or isinstance(rows, str) or len(rows) != shape[0]
            or any(isinstance(r, str) or not isinstance(r, Sequence) or len(r) != shape[1]
                   for r in rows)):
        raise ConfigError(f"the table must be {shape[0]} rows (ally strategies) of {shape[1]} "
                          f"cells (adversary strategies)", file=file, key=key,
                          suggestion="one row per ally strategy, in declared order")
    return tuple(
        tuple(formulas(cell, visible, key=f"{key}[{g}][{k}]") for k, cell in enumerate(row))
        for g, row in enumerate(rows)
    )


def load_game_file(path: Path, *, solver: str = "gambit", transform=None):
    """A game tree from a YAML file (``transform`` may rewrite the mapping first)."""
    from omegaconf import OmegaConf

    from gutlab.config_guard import check_config_file

    text = check_config_file(Path(path), group="game")  # data, never instructions
    try:
        mapping = OmegaConf.to_container(OmegaConf.create(text), resolve=True)
    except Exception as error:  # noqa: BLE001 - YAML errors of any kind become one line
        raise ConfigError(f"cannot read the game: {error}", file=str(path)) from None
    if transform is not None:
        mapping = transform(mapping)
    return load_game(mapping, source=str(path), solver=solver)
