"""The range-limited queries give exactly what the dense n x m computations gave (ties too)."""

from __future__ import annotations

import numpy as np
import pytest

from gutlab.explore import nearby
from gutlab.explore.formations import assign_greedy
from gutlab.explore.nearby import close_pairs, first_per, nearest


@pytest.fixture(params=["every pair", "k-d tree"])
def query(request, monkeypatch):
    """Each query both ways: every pair computed (the size of a 25v25 world) and through
    k-d trees (a crowd's), forced by the size limit."""
    if request.param == "k-d tree":
        monkeypatch.setattr(nearby, "DENSE_PAIRS", 0)
    return request.param


def _dense(p, q):
    diff = p[:, None, :] - q[None, :, :]
    return np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))


def _layouts(seed, count=60):
    """Random layouts on a coarse integer grid (many exact ties), and continuous ones."""
    rng = np.random.default_rng(seed)
    for k in range(count):
        n, m = int(rng.integers(0, 30)), int(rng.integers(0, 30))
        if k % 2:
            yield rng.integers(0, 12, (n, 2)).astype(float), rng.integers(0, 12, (m, 2)) * 1.0
        else:
            yield rng.random((n, 2)) * 40, rng.random((m, 2)) * 40


@pytest.mark.parametrize("radius", [0.0, 3.0, 10.0, 12.0])
def test_close_pairs_equal_the_dense_mask_with_the_same_distances(radius, query):
    for p, q in _layouts(1):
        i, j, d = close_pairs(p, q, radius)
        dense = _dense(p, q) if len(p) and len(q) else np.zeros((len(p), len(q)))
        want_i, want_j = np.nonzero(dense <= radius)
        got = sorted(zip(i.tolist(), j.tolist(), strict=True))
        assert got == sorted(zip(want_i.tolist(), want_j.tolist(), strict=True))
        assert np.array_equal(d, dense[i, j])  # bit-identical, not approximately
        assert np.all(np.diff(i) >= 0)


def test_nearest_is_argmin_over_the_allowed_lowest_index_on_ties(query):
    rng = np.random.default_rng(2)
    for p, q in _layouts(3):
        if len(q) == 0:
            continue
        allowed = rng.random(len(q)) < 0.7
        index, dist = nearest(p, q, allowed)
        masked = np.where(allowed[None, :], _dense(p, q), np.inf)
        want = np.argmin(masked, axis=1) if len(p) else np.zeros(0, dtype=int)
        assert np.array_equal(dist, masked[np.arange(len(p)), want])
        assert np.array_equal(index[np.isfinite(dist)], want[np.isfinite(dist)])


def test_nearest_other_skips_itself(query):
    for p, _ in _layouts(4):
        if len(p) == 0:
            continue
        allowed = np.ones(len(p), dtype=bool)
        index, dist = nearest(p, p, allowed, skip_self=True)
        dense = _dense(p, p)
        np.fill_diagonal(dense, np.inf)
        want = np.argmin(dense, axis=1)
        assert np.array_equal(dist, dense[np.arange(len(p)), want])
        finite = np.isfinite(dist)
        assert np.array_equal(index[finite], want[finite])


def test_first_per_takes_the_first_pair_of_each_attacker():
    i = np.array([0, 0, 2, 2, 2])
    j = np.array([5, 1, 3, 0, 4])
    assert first_per(i, j, 4).tolist() == [5, -1, 3, -1]


def _greedy_by_full_scans(positions, slots):
    """The rule as first written: take the globally closest free pair, one full scan each."""
    d = _dense(positions, slots)
    result = np.empty(len(positions), dtype=int)
    for _ in range(len(positions)):
        a, s = divmod(int(np.argmin(d)), d.shape[1])
        result[a] = s
        d[a, :] = np.inf
        d[:, s] = np.inf
    return result


def test_assign_greedy_equals_repeated_global_argmin_ties_included():
    rng = np.random.default_rng(5)
    for k in range(400):
        n = int(rng.integers(1, 35))
        slots = n + int(rng.integers(0, 4))
        if k % 2:
            pos, sl = rng.integers(0, 6, (n, 2)) * 1.0, rng.integers(0, 6, (slots, 2)) * 1.0
        else:
            pos, sl = rng.random((n, 2)), rng.random((slots, 2))
        assert np.array_equal(assign_greedy(pos, sl), _greedy_by_full_scans(pos, sl))


def test_assign_greedy_equals_repeated_global_argmin_in_crowds():
    """Large groups converging on one formation (every agent wants the same few slots) and
    groups near their slots, on grids with exact ties: the heap's refreshes never change a
    match."""
    rng = np.random.default_rng(6)
    for k in range(12):
        n = int(rng.integers(60, 200))
        sl = rng.integers(0, 15, (n + int(rng.integers(0, 3)), 2)) * 1.0
        if k % 3 == 0:
            pos = rng.integers(40, 60, (n, 2)) * 1.0  # far away: heavy contention
        elif k % 3 == 1:
            pos = sl[:n] + rng.integers(-1, 2, (n, 2))  # near their slots
        else:
            pos = rng.random((n, 2)) * 30
        assert np.array_equal(assign_greedy(pos, sl), _greedy_by_full_scans(pos, sl))
