"""The energy-balanced linear partition is optimal (checked against brute force)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from gutlab.explore.partition import largest_sum, linear_partition, split_by_energy


def _brute(w, k):
    n = len(w)
    best = np.inf
    for cuts in itertools.combinations(range(1, n), min(k, n) - 1):
        bounds = (0, *cuts, n)
        best = min(best, max(sum(w[a:b]) for a, b in itertools.pairwise(bounds)))
    return best


@pytest.mark.parametrize("seed", range(30))
def test_optimal_against_brute_force(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 10))
    k = int(rng.integers(1, 5))
    w = np.sort(rng.uniform(0, 100, n)).tolist()
    runs = linear_partition(w, k)
    assert runs[0][0] == 0 and runs[-1][1] == n
    assert all(a < b for a, b in runs) and all(r[1] == s[0] for r, s in itertools.pairwise(runs))
    assert len(runs) == min(k, n)
    assert largest_sum(w, runs) == pytest.approx(_brute(w, k))


def test_split_by_energy_sorts_and_covers():
    members = [7, 3, 9, 1, 4]
    energy = [50.0, 90.0, 10.0, 90.0, 60.0]
    groups = split_by_energy(members, energy, 2)
    flat = [i for g in groups for i in g]
    assert sorted(flat) == sorted(members)
    assert flat == [9, 7, 4, 1, 3]  # ascending energy, ties by id
    assert split_by_energy(members, energy, 1) == [flat]
    with pytest.raises(ValueError):
        linear_partition([1.0], 0)


def _cuts_by_full_table(w, k):
    """The dynamic programme with every row of every run count filled in (plain loops), the
    first minimum taken at each step: the runs :func:`linear_partition` must return."""
    n = len(w)
    k = min(k, n)
    prefix = np.concatenate([[0.0], np.cumsum(np.asarray(w, dtype=float))]).tolist()
    cost = [[np.inf] * (n + 1) for _ in range(k + 1)]
    cut = [[0] * (n + 1) for _ in range(k + 1)]
    cost[1][1:] = prefix[1:]
    for j in range(2, k + 1):
        for i in range(n + 1):
            for c in range(j - 1, i):
                cand = max(cost[j - 1][c], prefix[i] - prefix[c])
                if cand < cost[j][i]:
                    cost[j][i], cut[j][i] = cand, c
    runs, stop = [], n
    for j in range(k, 1, -1):
        runs.append((cut[j][stop], stop))
        stop = cut[j][stop]
    runs.append((0, stop))
    return runs[::-1]


@pytest.mark.parametrize("seed", range(40))
def test_cuts_equal_the_full_table_ties_included(seed):
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(1, 40))
    k = int(rng.integers(1, 5))
    # equal weights and small whole numbers with zeros: many equal run sums (three ones in
    # two runs: cut after the first or the second), so the earliest cut must win
    if seed % 3 == 0:
        w = np.full(n, float(rng.integers(0, 3)))
    elif seed % 3 == 1:
        w = np.sort(rng.integers(0, 4, n)).astype(float)
    else:
        w = np.sort(rng.random(n))
    assert linear_partition(w.tolist(), k) == _cuts_by_full_table(w.tolist(), k)
