"""Energy-balanced split of a group into k sub-groups (the level-3 "how many groups").

The Unity code sorts explorers by energy and cuts the sorted list into k contiguous runs so
that the largest run's energy sum is as small as possible (the classic linear partition
problem). We solve it exactly with the O(k·n²) dynamic programme rather than a heuristic, so
the split is reproducible and provably balanced; the last of the k runs needs one row of it
only, so the usual split in two is O(n) (a crowd's group has hundreds of members).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def linear_partition(weights: Sequence[float], k: int) -> list[tuple[int, int]]:
    """Cut ``weights`` (in the given order) into at most k contiguous runs, minimising the max sum.

    Returns ``(start, stop)`` index pairs. With fewer items than k, each item is its own run.
    Ties go to the earliest cut, so the result is deterministic.
    """
    w = np.asarray(weights, dtype=float)
    n = len(w)
    if k < 1:
        raise ValueError("k must be at least 1")
    if n == 0:
        return []
    k = min(k, n)
    if k == 1:
        return [(0, n)]
    prefix = np.concatenate([[0.0], np.cumsum(w)])
    # cost[j, i]: the best largest sum cutting the first i items into j runs; cut[j, i]: where
    # its last run starts. Each j is one vectorised min over (i, last cut c) with c < i.
    cost = np.full((k + 1, n + 1), np.inf)
    cut = np.zeros((k + 1, n + 1), dtype=int)
    cost[1, 1:] = prefix[1:]
    i_idx = np.arange(n + 1)[:, None]
    c_idx = np.arange(n + 1)[None, :]
    tail = prefix[:, None] - prefix[None, :] if k > 2 else None  # tail[i, c]: items c..i-1
    for j in range(2, k):
        cand = np.maximum(cost[j - 1][None, :], tail)
        cand = np.where((c_idx >= j - 1) & (c_idx < i_idx), cand, np.inf)
        best = np.argmin(cand, axis=1)  # first minimum: ties go to the earliest cut
        cost[j] = cand[np.arange(n + 1), best]
        cut[j] = best
    # the last run count is only read at i = n (where the backtrack starts): one row, the
    # same numbers as the full row's entry, so a split in two costs O(n) instead of O(n²)
    cand = np.maximum(cost[k - 1], prefix[n] - prefix)
    cand = np.where((c_idx[0] >= k - 1) & (c_idx[0] < n), cand, np.inf)
    cut[k, n] = np.argmin(cand)
    runs: list[tuple[int, int]] = []
    stop = n
    for j in range(k, 1, -1):
        start = int(cut[j, stop])
        runs.append((start, stop))
        stop = start
    runs.append((0, stop))
    return runs[::-1]


def largest_sum(weights: Sequence[float], runs: Sequence[tuple[int, int]]) -> float:
    """The largest run sum of a partition (the quantity :func:`linear_partition` minimises)."""
    w = np.asarray(weights, dtype=float)
    return max((float(w[a:b].sum()) for a, b in runs), default=0.0)


def split_by_energy(members: Sequence[int], energy: Sequence[float], k: int) -> list[list[int]]:
    """Sort ``members`` by energy (ascending, ties by id) and split them into k balanced groups.

    ``energy`` is indexed like ``members`` (energy[i] belongs to members[i]).
    """
    ids = np.asarray(members, dtype=int)
    e = np.asarray(energy, dtype=float)
    order = np.lexsort((ids, e))
    runs = linear_partition(e[order], k)
    return [[int(x) for x in ids[order][a:b]] for a, b in runs]
