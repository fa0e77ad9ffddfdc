"""Independent reference solvers for two-player zero-sum matrix games.

Used only by the tests; nothing here imports gutlab or pygambit.  Convention: the row player
(ally) maximises ``x @ A @ y`` and the column player (adversary) minimises it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

_HIGHS_OPTIONS = {
    "primal_feasibility_tolerance": 1e-10,
    "dual_feasibility_tolerance": 1e-10,
}


@dataclass(frozen=True)
class Reference:
    value: float  # game value from the primal (row-player) LP
    dual_value: float  # game value from the dual (column-player) LP
    ally: np.ndarray  # maximin strategy of the row player
    adversary: np.ndarray  # minimax strategy of the column player
    lower: float  # certified lower bound on the value: min_k (x^T A)_k
    upper: float  # certified upper bound on the value: max_g (A y)_g


def _normalise(a: np.ndarray) -> tuple[np.ndarray, float, float]:
    """Affine map of the entries onto [1, 2]; returns (B, lo, span) with A = lo + span*(B - 1).

    Equilibrium strategies are invariant under a positive affine map of the payoffs, so the
    LP is solved on well-scaled entries whatever the magnitude of A.
    """
    lo, hi = float(a.min()), float(a.max())
    span = hi - lo
    return (a - lo) / span + 1.0, lo, span


def _maximin_lp(b: np.ndarray) -> tuple[float, np.ndarray]:
    """max v s.t. B^T x >= v (each column), sum x = 1, x >= 0.  Variables [x_1..x_l, v]."""
    n_rows, n_cols = b.shape
    c = np.zeros(n_rows + 1)
    c[-1] = -1.0  # minimise -v
    # v - sum_g x_g B[g, k] <= 0 for each column k
    a_ub = np.hstack([-b.T, np.ones((n_cols, 1))])
    b_ub = np.zeros(n_cols)
    a_eq = np.hstack([np.ones((1, n_rows)), np.zeros((1, 1))])
    bounds = [(0.0, None)] * n_rows + [(None, None)]
    res = linprog(
        c,
        A_ub=a_ub,
        b_ub=b_ub,
        A_eq=a_eq,
        b_eq=[1.0],
        bounds=bounds,
        method="highs-ds",
        options=_HIGHS_OPTIONS,
    )
    if res.status != 0:
        raise RuntimeError(f"reference maximin LP failed: {res.message}")
    return float(res.x[-1]), _clean(res.x[:-1])


def _minimax_lp(b: np.ndarray) -> tuple[float, np.ndarray]:
    """Dual: min w s.t. B y <= w (each row), sum y = 1, y >= 0.  Variables [y_1..y_m, w]."""
    n_rows, n_cols = b.shape
    c = np.zeros(n_cols + 1)
    c[-1] = 1.0
    # sum_k B[g, k] y_k - w <= 0 for each row g
    a_ub = np.hstack([b, -np.ones((n_rows, 1))])
    b_ub = np.zeros(n_rows)
    a_eq = np.hstack([np.ones((1, n_cols)), np.zeros((1, 1))])
    bounds = [(0.0, None)] * n_cols + [(None, None)]
    res = linprog(
        c,
        A_ub=a_ub,
        b_ub=b_ub,
        A_eq=a_eq,
        b_eq=[1.0],
        bounds=bounds,
        method="highs-ds",
        options=_HIGHS_OPTIONS,
    )
    if res.status != 0:
        raise RuntimeError(f"reference minimax LP failed: {res.message}")
    return float(res.x[-1]), _clean(res.x[:-1])


def _clean(p: np.ndarray) -> np.ndarray:
    """Clip LP round-off below zero and renormalise to a probability vector."""
    p = np.clip(np.asarray(p, dtype=float), 0.0, None)
    return p / p.sum()


def lp_reference(matrix) -> Reference:
    """Solve the zero-sum game with scipy/HiGHS: the row player's primal LP and its dual."""
    a = np.asarray(matrix, dtype=float)
    if a.ndim != 2 or a.size == 0:
        raise ValueError("matrix must be a non-empty 2-D array")
    n_rows, n_cols = a.shape
    if a.max() == a.min():  # constant game: every profile is an equilibrium
        v = float(a[0, 0])
        x = np.full(n_rows, 1.0 / n_rows)
        y = np.full(n_cols, 1.0 / n_cols)
        return Reference(v, v, x, y, v, v)
    b, lo, span = _normalise(a)
    vb, x = _maximin_lp(b)
    wb, y = _minimax_lp(b)
    return Reference(
        value=lo + span * (vb - 1.0),
        dual_value=lo + span * (wb - 1.0),
        ally=x,
        adversary=y,
        lower=float(np.min(x @ a)),
        upper=float(np.max(a @ y)),
    )


def closed_form_2x2(matrix) -> tuple[np.ndarray, np.ndarray, float]:
    """Unique mixed equilibrium of [[a, b], [c, d]] when it has no pure saddle point.

    x1 = (d - c) / D, y1 = (d - b) / D, value = (a d - b c) / D with D = a - b - c + d.
    """
    (a, b), (c, d) = np.asarray(matrix, dtype=float)
    den = a - b - c + d
    if den == 0.0:
        raise ValueError("2x2 game without saddle point cannot have a - b - c + d == 0")
    x1 = (d - c) / den
    y1 = (d - b) / den
    return np.array([x1, 1.0 - x1]), np.array([y1, 1.0 - y1]), (a * d - b * c) / den


def brute_force_saddles(matrix) -> list[tuple[int, int]]:
    """Every (g, k) whose entry is the minimum of its row and the maximum of its column."""
    a = np.asarray(matrix, dtype=float)
    out = []
    for g in range(a.shape[0]):
        for k in range(a.shape[1]):
            entry = a[g, k]
            if all(entry <= a[g, j] for j in range(a.shape[1])) and all(
                entry >= a[i, k] for i in range(a.shape[0])
            ):
                out.append((g, k))
    return out
