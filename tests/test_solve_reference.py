"""gutlab.solve checked against independent references on several hundred zero-sum games.

References (in tests/reference_solvers.py, no gutlab or pygambit): the scipy/HiGHS maximin LP
and its dual, the 2x2 closed form and a brute-force pure saddle-point search.
"""

from __future__ import annotations

import operator
from itertools import product

import numpy as np
import pytest

import gutlab.solve

try:
    from reference_solvers import brute_force_saddles, closed_form_2x2, lp_reference
except ImportError:  # tests/ collected as a package
    from tests.reference_solvers import brute_force_saddles, closed_form_2x2, lp_reference

ATOL = 1e-9
SIZES = list(product(range(1, 6), repeat=2))  # every (l, m) from 1x1 to 5x5


def tolerance(a: np.ndarray) -> float:
    """1e-9 absolute for O(1) payoffs; relative to the payoff scale for large or tiny ones."""
    scale = float(np.max(np.abs(a)))
    if scale == 0.0:
        return ATOL
    if scale < 1e-3:  # tiny-magnitude games: an absolute 1e-9 would be vacuous
        return ATOL * scale
    return ATOL * max(scale, 1.0)


# --------------------------------------------------------------------------- case generators


def _no_saddle(a: np.ndarray) -> bool:
    return not brute_force_saddles(a)


def _remove_saddles(a: np.ndarray, rng: np.random.Generator) -> np.ndarray | None:
    """Break pure saddles by swapping the saddle entry with one outside its row and column."""
    a = a.copy()
    n_rows, n_cols = a.shape
    for _ in range(20):
        saddles = brute_force_saddles(a)
        if not saddles:
            return a
        g, k = saddles[0]
        i = rng.choice([r for r in range(n_rows) if r != g])
        j = rng.choice([c for c in range(n_cols) if c != k])
        a[g, k], a[i, j] = a[i, j], a[g, k]
    return None


def _with_saddle(rng, n_rows, n_cols):
    """Random game with a strict saddle at a random (g, k): row g above s, column k below s."""
    a = rng.uniform(-1, 1, (n_rows, n_cols))
    g, k = rng.integers(n_rows), rng.integers(n_cols)
    s = rng.uniform(-1, 1)
    a[g, :] = s + rng.uniform(0.05, 1.0, n_cols)
    a[:, k] = s - rng.uniform(0.05, 1.0, n_rows)
    a[g, k] = s
    return a


def _duplicates(rng, n_rows, n_cols):
    a = rng.uniform(-1, 1, (n_rows, n_cols))
    if n_rows > 1:
        a[rng.integers(1, n_rows)] = a[0]
    if n_cols > 1:
        a[:, rng.integers(1, n_cols)] = a[:, 0]
    return a


def _dominated(rng, n_rows, n_cols):
    """Last row strictly dominated by row 0, last column dominated (for the minimiser) by col 0."""
    a = rng.uniform(-1, 1, (n_rows, n_cols))
    if n_rows > 1:
        a[-1] = a[0] - rng.uniform(0.01, 1.0, n_cols)
    if n_cols > 1:
        a[:, -1] = a[:, 0] + rng.uniform(0.01, 1.0, n_rows)
    return a


def _rank_one(rng, n_rows, n_cols):
    return np.outer(rng.normal(size=n_rows), rng.normal(size=n_cols))


def _constant(rng, n_rows, n_cols):
    c = 0.0 if rng.random() < 0.3 else float(rng.integers(-5, 6)) or 1.5
    return np.full((n_rows, n_cols), c)


def _no_saddle_random(rng, n_rows, n_cols):
    """Random game with its pure saddles removed (only meaningful when l, m >= 2)."""
    while True:
        a = _remove_saddles(rng.uniform(-1, 1, (n_rows, n_cols)), rng)
        if a is not None:
            return a


GENERATORS = {
    # name: (generator(rng, l, m), number of games per size)
    "uniform": (lambda r, n, m: r.uniform(-1, 1, (n, m)), 4),
    "negative": (lambda r, n, m: -r.uniform(0.5, 3.0, (n, m)), 1),
    "integer-ties": (lambda r, n, m: r.integers(-2, 3, (n, m)).astype(float), 3),
    "binary-ties": (lambda r, n, m: r.integers(0, 2, (n, m)).astype(float), 1),
    "tiny-1e-6": (lambda r, n, m: 1e-6 * r.uniform(-1, 1, (n, m)), 2),
    "huge-1e6": (lambda r, n, m: 1e6 * r.uniform(-1, 1, (n, m)), 2),
    "huge-offset-1e6": (lambda r, n, m: 1e6 + r.uniform(-1, 1, (n, m)), 1),
    "constant": (_constant, 1),
    "duplicates": (_duplicates, 2),
    "rank-one": (_rank_one, 2),
    "dominated": (_dominated, 2),
    "saddle": (_with_saddle, 2),
    "no-saddle": (_no_saddle_random, 2),
}


def _build_cases():
    cases = []
    for seed_base, (name, (gen, count)) in enumerate(GENERATORS.items()):
        for n_rows, n_cols in SIZES:
            if name == "no-saddle" and min(n_rows, n_cols) < 2:
                continue  # a 1 x m or l x 1 game always has a pure saddle point
            for i in range(count):
                seed = 10_000 * seed_base + 100 * (10 * n_rows + n_cols) + i
                a = np.asarray(gen(np.random.default_rng(seed), n_rows, n_cols), dtype=float)
                cases.append(pytest.param(a, id=f"{name}-{n_rows}x{n_cols}-s{seed}"))
    # 2x2 matching-pennies-like games: [[p, -q], [-r, s]] with p, q, r, s > 0 never has a saddle
    rng = np.random.default_rng(424242)
    for i in range(20):
        p, q, r, s = rng.uniform(0.1, 3.0, 4)
        scale = [1.0, 1e-6, 1e6, 1.0][i % 4]
        cases.append(pytest.param(scale * np.array([[p, -q], [-r, s]]), id=f"pennies-2x2-{i}"))
    # rock-paper-scissors-like cyclic games, and known hand-solved ones
    hand = {
        "matching-pennies": [[1.0, -1.0], [-1.0, 1.0]],
        "rps": [[0.0, -1.0, 1.0], [1.0, 0.0, -1.0], [-1.0, 1.0, 0.0]],
        "rps-weighted": [[0.0, -2.0, 1.0], [2.0, 0.0, -3.0], [-1.0, 3.0, 0.0]],
        "textbook-3-7ths": [[3.0, -1.0], [-2.0, 1.0]],
        "all-equal-3x4": [[2.5] * 4] * 3,
        "zeros-1x1": [[0.0]],
        "single-row": [[3.0, -1.0, 2.0, -1.0]],
        "single-col": [[3.0], [-1.0], [2.0], [3.0]],
        "many-saddles": [[1.0, 1.0, 2.0], [1.0, 1.0, 3.0], [0.0, -1.0, 5.0]],
    }
    cases += [pytest.param(np.array(m, dtype=float), id=k) for k, m in hand.items()]
    return cases


CASES = _build_cases()
TWO_BY_TWO_MIXED = [c for c in CASES if c.values[0].shape == (2, 2) and _no_saddle(c.values[0])]


# --------------------------------------------------------------------------- reference sanity


def test_case_count_and_coverage():
    assert len(CASES) >= 500
    shapes = {c.values[0].shape for c in CASES}
    assert shapes == set(SIZES)
    with_saddle = sum(bool(brute_force_saddles(c.values[0])) for c in CASES)
    assert with_saddle >= 100 and len(CASES) - with_saddle >= 100
    assert len(TWO_BY_TWO_MIXED) >= 20


def test_brute_force_saddles_known():
    assert brute_force_saddles([[3.0, 1.0], [4.0, 2.0]]) == [(1, 1)]
    assert brute_force_saddles([[1.0, -1.0], [-1.0, 1.0]]) == []
    assert brute_force_saddles([[2.0, 2.0], [2.0, 2.0]]) == [(0, 0), (0, 1), (1, 0), (1, 1)]
    many = [[1.0, 1.0, 2.0], [1.0, 1.0, 3.0], [0.0, -1.0, 5.0]]
    assert brute_force_saddles(many) == [(0, 0), (0, 1), (1, 0), (1, 1)]
    assert brute_force_saddles([[5.0, -2.0, 7.0]]) == [(0, 1)]
    assert brute_force_saddles([[5.0], [-2.0], [7.0]]) == [(2, 0)]


def test_closed_form_known():
    x, y, v = closed_form_2x2([[1.0, -1.0], [-1.0, 1.0]])
    np.testing.assert_allclose(x, [0.5, 0.5], atol=1e-15)
    np.testing.assert_allclose(y, [0.5, 0.5], atol=1e-15)
    assert v == 0.0
    x, y, v = closed_form_2x2([[3.0, -1.0], [-2.0, 1.0]])
    np.testing.assert_allclose(x, [3 / 7, 4 / 7], atol=1e-15)
    np.testing.assert_allclose(y, [2 / 7, 5 / 7], atol=1e-15)
    assert v == pytest.approx(1 / 7, abs=1e-15)


@pytest.mark.parametrize("matrix", TWO_BY_TWO_MIXED[:40])
def test_reference_closed_form_matches_lp(matrix):
    x, y, v = closed_form_2x2(matrix)
    ref = lp_reference(matrix)
    tol = tolerance(matrix)
    assert abs(ref.value - v) <= tol
    np.testing.assert_allclose(ref.ally, x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ref.adversary, y, rtol=0, atol=1e-9)
    # the closed form is an equilibrium: no player gains by deviating
    a = np.asarray(matrix)
    np.testing.assert_allclose(x @ a, v, rtol=0, atol=tol)
    np.testing.assert_allclose(a @ y, v, rtol=0, atol=tol)


def test_reference_lp_on_known_games():
    ref = lp_reference([[0.0, -1.0, 1.0], [1.0, 0.0, -1.0], [-1.0, 1.0, 0.0]])
    assert abs(ref.value) <= 1e-12
    np.testing.assert_allclose(ref.ally, [1 / 3] * 3, atol=1e-9)
    np.testing.assert_allclose(ref.adversary, [1 / 3] * 3, atol=1e-9)
    ref = lp_reference([[3.0, 1.0], [4.0, 2.0]])  # saddle at (1, 1), value 2
    assert ref.value == pytest.approx(2.0, abs=1e-12)
    np.testing.assert_allclose(ref.ally, [0.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(ref.adversary, [0.0, 1.0], atol=1e-12)


@pytest.mark.parametrize("matrix", CASES)
def test_reference_lp_is_certified(matrix):
    """Primal and dual LP agree and their strategies bracket the value (weak duality)."""
    ref = lp_reference(matrix)
    tol = tolerance(matrix)
    assert abs(ref.value - ref.dual_value) <= tol
    assert ref.upper - ref.lower <= tol  # the pair (x, y) is an equilibrium to within tol
    assert ref.lower - tol <= ref.value <= ref.upper + tol
    saddles = brute_force_saddles(matrix)
    if saddles:
        g, k = saddles[0]
        assert abs(ref.value - matrix[g, k]) <= tol


# --------------------------------------------------------------------------- gutlab under test


def _assert_probability_vector(p, n, who):
    p = np.asarray(p)
    assert p.shape == (n,), f"{who} strategy has shape {p.shape}, expected ({n},)"
    assert np.all(np.isfinite(p)), f"{who} strategy not finite: {p}"
    assert np.all(p >= 0.0), f"{who} strategy has negative entries: {p!r}"
    assert abs(p.sum() - 1.0) <= 1e-9, f"{who} strategy sums to {p.sum()!r}"


@pytest.mark.parametrize("matrix", CASES)
def test_solve_zero_sum_against_references(matrix):
    solve = gutlab.solve
    n_rows, n_cols = matrix.shape
    original = matrix.copy()
    sol = solve.solve_zero_sum(matrix)
    np.testing.assert_array_equal(matrix, original)  # input not mutated
    tol = tolerance(matrix)

    x = np.asarray(sol.ally, dtype=float)
    y = np.asarray(sol.adversary, dtype=float)
    _assert_probability_vector(x, n_rows, "ally")
    _assert_probability_vector(y, n_cols, "adversary")
    value = sol.value
    assert isinstance(value, float), type(value)

    # value: agrees with the independent LP and with the returned strategies
    ref = lp_reference(matrix)
    assert abs(value - ref.value) <= tol, f"value {value!r} vs LP {ref.value!r}"
    assert abs(value - float(x @ matrix @ y)) <= tol

    # max regret: neither player can gain more than tol by a pure deviation
    ally_gain = float(np.max(matrix @ y)) - value  # row player's best reply to y
    adversary_gain = value - float(np.min(x @ matrix))  # column player's best reply to x
    assert ally_gain <= tol, f"ally can gain {ally_gain!r} against {y!r}"
    assert adversary_gain <= tol, f"adversary can gain {adversary_gain!r} against {x!r}"

    # pure exactly when a pure saddle point exists
    saddles = brute_force_saddles(matrix)
    assert bool(sol.pure) is bool(saddles), f"pure={sol.pure!r}, saddles={saddles}"
    if saddles:
        g, k = saddles[0]
        assert abs(value - matrix[g, k]) <= tol
        assert set(np.unique(x)) <= {0.0, 1.0} and set(np.unique(y)) <= {0.0, 1.0}
        assert (int(np.argmax(x)), int(np.argmax(y))) in saddles


@pytest.mark.parametrize("matrix", CASES)
def test_saddle_point_against_brute_force(matrix):
    solve = gutlab.solve
    saddles = brute_force_saddles(matrix)
    got = solve.saddle_point(matrix)
    if not saddles:
        assert got is None
    else:
        assert got is not None, f"missed saddles {saddles}"
        g, k = got
        assert (operator.index(g), operator.index(k)) in saddles


@pytest.mark.parametrize("matrix", TWO_BY_TWO_MIXED)
def test_two_by_two_mixed_matches_closed_form(matrix):
    solve = gutlab.solve
    x, y, v = closed_form_2x2(matrix)
    sol = solve.solve_zero_sum(matrix)
    assert not sol.pure
    np.testing.assert_allclose(np.asarray(sol.ally, dtype=float), x, rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.asarray(sol.adversary, dtype=float), y, rtol=0, atol=1e-9)
    assert abs(sol.value - v) <= tolerance(matrix)


def test_accepts_nested_lists():
    solve = gutlab.solve
    sol = solve.solve_zero_sum([[3, -1], [-2, 1]])
    assert not sol.pure
    assert sol.value == pytest.approx(1 / 7, abs=ATOL)
    np.testing.assert_allclose(sol.ally, [3 / 7, 4 / 7], atol=ATOL)
    np.testing.assert_allclose(sol.adversary, [2 / 7, 5 / 7], atol=ATOL)
    assert solve.saddle_point([[3, 1], [4, 2]]) == (1, 1)
    assert solve.saddle_point([[1, -1], [-1, 1]]) is None
