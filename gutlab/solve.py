"""Solving one two-player zero-sum sub-game: pure saddle point first, else a registered solver.

Rows are the ally (the maximiser), columns the adversary. A level whose ally minimises a cost
is negated by the caller before it gets here, so every solver sees one convention.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from gutlab.errors import GutlabError
from gutlab.registry import registry

PROBABILITY_FLOOR = 1e-12
"""Mixed-strategy weights below this are treated as exactly zero (solver round-off)."""


@dataclass(frozen=True)
class Solution:
    """An equilibrium of one zero-sum game: both mixed strategies and the row player's value."""

    ally: np.ndarray
    adversary: np.ndarray
    value: float
    pure: bool
    solver: str

    def max_regret(self, matrix: ArrayLike) -> float:
        """Largest gain either player could get by deviating (0 at an exact equilibrium)."""
        a = np.asarray(matrix, dtype=float)
        return float(max((a @ self.adversary).max() - self.value,
                         self.value - (self.ally @ a).min()))


def saddle_point(matrix: ArrayLike) -> tuple[int, int] | None:
    """A pure equilibrium (row, col) if max_g min_k u = min_k max_g u, else None (brief §3)."""
    a = np.asarray(matrix, dtype=float)
    row_mins = a.min(axis=1)
    col_maxs = a.max(axis=0)
    g = int(row_mins.argmax())
    k = int(col_maxs.argmin())
    if row_mins[g] != col_maxs[k]:
        return None
    # u[g, k] is then both the minimum of row g and the maximum of column k.
    return g, k


def _one_hot(size: int, index: int) -> np.ndarray:
    vector = np.zeros(size)
    vector[index] = 1.0
    return vector


def _clean(probabilities: np.ndarray) -> np.ndarray:
    """Clip solver round-off (tiny negatives, sums a hair off 1) back to a distribution."""
    p = np.where(probabilities < PROBABILITY_FLOOR, 0.0, probabilities)
    return p / p.sum()


def _frozen(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


def solve_zero_sum(matrix: ArrayLike, solver: str = "gambit") -> Solution:
    """Solve a zero-sum game for the row player (maximiser)."""
    a = np.asarray(matrix, dtype=float)
    if a.ndim != 2 or 0 in a.shape:
        raise GutlabError(f"a payoff matrix must be 2-D and non-empty, got shape {a.shape}")
    if not np.isfinite(a).all():
        raise GutlabError("a payoff matrix holds NaN or infinity")
    pure = saddle_point(a)
    if pure is not None:
        g, k = pure
        return Solution(_frozen(_one_hot(a.shape[0], g)), _frozen(_one_hot(a.shape[1], k)),
                        float(a[g, k]), True, "saddle")
    # Equilibria are invariant under a positive affine map of the payoffs; solvers' absolute
    # tolerances are not, so hand them the game rescaled to [0, 1].
    low, high = float(a.min()), float(a.max())  # high > low: a constant game is a saddle
    if not math.isfinite(high - low):  # payoffs near the float limit: scale before shifting
        scale = max(abs(low), abs(high))
        a_scaled, low, high = a / scale, low / scale, high / scale
    else:
        a_scaled = a
    function = registry("solver").get(solver)
    try:
        x, y = function((a_scaled - low) / (high - low))
        x, y = _clean(np.asarray(x, dtype=float)), _clean(np.asarray(y, dtype=float))
    except (RuntimeError, ValueError, ArithmeticError) as error:
        raise GutlabError(f"the solver {solver!r} failed on a {a.shape[0]}x{a.shape[1]} game: "
                          f"{str(error).splitlines()[0][:120] if str(error) else error!r}",
                          suggestion="check the payoffs' magnitudes at this state") from None
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise GutlabError(f"the solver {solver!r} returned no distribution for a "
                          f"{a.shape[0]}x{a.shape[1]} game",
                          suggestion="check the payoffs' magnitudes at this state")
    return Solution(_frozen(x), _frozen(y), float(x @ a @ y), False, solver)


class SolutionCache:
    """Solved sub-games keyed by their payoff matrix, so a repeated state costs a lookup."""

    def __init__(self, solver: str = "gambit", capacity: int = 65536) -> None:
        self.solver = solver
        self.capacity = capacity
        self._store: OrderedDict[tuple, Solution] = OrderedDict()  # (shape, bytes); a cost
        # game's ("min", shape, bytes)
        self.hits = 0
        self.misses = 0

    def solve(self, matrix: np.ndarray) -> Solution:
        """Like :func:`solve_zero_sum`, from the cache when this exact matrix was seen."""
        a = np.ascontiguousarray(matrix, dtype=float)
        return self._kept((a.shape, a.tobytes()), lambda: solve_zero_sum(a, self.solver))

    def solve_for(self, matrix: np.ndarray, objective: str) -> Solution:
        """The equilibrium of a level's ``matrix`` (float64) whose ally maximises or
        minimises it (``objective``), its value in the level's units: a cost is solved
        negated, and kept by the matrix as given, so a repeated cost game costs one lookup,
        not a negation and a new :class:`Solution` (one entry per game either way)."""
        if objective == "max":
            return self.solve(matrix)
        a = np.ascontiguousarray(matrix, dtype=float)

        def in_its_units() -> Solution:
            negated = solve_zero_sum(-a, self.solver)
            return Solution(negated.ally, negated.adversary, -negated.value, negated.pure,
                            negated.solver)

        return self._kept(("min", a.shape, a.tobytes()), in_its_units)

    def _kept(self, key: tuple, solve: Callable[[], Solution]) -> Solution:
        """The solution kept under ``key``, else ``solve()``'s, kept (the oldest dropped
        beyond the capacity)."""
        found = self._store.get(key)
        if found is not None:
            self.hits += 1
            return found
        self.misses += 1
        solution = solve()
        self._store[key] = solution
        if len(self._store) > self.capacity:
            self._store.popitem(last=False)
        return solution

    def clear(self) -> None:
        self._store.clear()
        self.hits = self.misses = 0
