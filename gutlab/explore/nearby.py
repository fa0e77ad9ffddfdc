"""Range-limited proximity queries for the Explore world: who is near whom, without n x m arrays.

Perception, targeting and combat only ever look a bounded distance away (an attack range, a
perception radius), so a k-d tree (:class:`scipy.spatial.cKDTree`) finds the candidate pairs
in about linear time for a crowd of constant density, where dense distance arrays grow with
n x m. Every distance is then recomputed with the dense code's own expression,
``sqrt(dx*dx + dy*dy)``, and ties go to the lowest index as ``numpy.argmin``'s do, so the
answers (and an episode's rows) are bit-identical to the dense computation they replace.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

NEAREST_CANDIDATES = 8
"""Nearest neighbours a tree query returns before exact distances pick one: more than any
exact tie of distinct agents at one distance except in contrived layouts, which the tests
build (a ring of equidistant agents), so ties break as ``argmin``'s do."""
_MARGIN = 1e-9
"""Relative widening of a tree query's radius, so that the tree's own rounding never drops a
pair whose exact distance is at the radius; the exact distances decide afterwards."""


def _exact(p: np.ndarray, q: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    diff = p[i] - q[j]
    return np.sqrt(np.einsum("ij,ij->i", diff, diff))


def close_pairs(p: np.ndarray, q: np.ndarray, radius: float,
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Index pairs (i into p, j into q) within ``radius`` of each other, and their distances,
    sorted by i, then distance, then j."""
    empty = np.zeros(0, dtype=int)
    if len(p) == 0 or len(q) == 0 or not radius >= 0:
        return empty, empty, np.zeros(0)
    found = cKDTree(p).query_ball_tree(cKDTree(q), r=radius * (1 + _MARGIN) + _MARGIN)
    counts = np.fromiter((len(f) for f in found), dtype=int, count=len(found))
    i = np.repeat(np.arange(len(p)), counts)
    j = np.fromiter((k for f in found for k in f), dtype=int, count=int(counts.sum()))
    d = _exact(p, q, i, j)
    keep = d <= radius
    i, j, d = i[keep], j[keep], d[keep]
    order = np.lexsort((j, d, i))
    return i[order], j[order], d[order]


def nearest(p: np.ndarray, q: np.ndarray, allowed: np.ndarray, *, skip_self: bool = False,
            ) -> tuple[np.ndarray, np.ndarray]:
    """Per point of p, the nearest allowed point of q (its index, and the distance; index 0
    and ``inf`` when none is allowed). ``skip_self``: p is q and a point is not its own
    neighbour."""
    n = len(p)
    index = np.zeros(n, dtype=int)
    dist = np.full(n, np.inf)
    ids = np.flatnonzero(allowed)
    want = min(len(ids), NEAREST_CANDIDATES + int(skip_self))
    if n == 0 or want == 0:
        return index, dist
    _, found = cKDTree(q[ids]).query(p, k=want)
    cand = ids[np.asarray(found).reshape(n, want)]
    rows = np.repeat(np.arange(n), want)
    d = _exact(p, q, rows, cand.ravel()).reshape(n, want)
    if skip_self:
        d[cand == np.arange(n)[:, None]] = np.inf
    # the exact minimum, lowest index among equals (as argmin over all of q)
    d_min = d.min(axis=1)
    tied = np.where(d == d_min[:, None], cand, np.iinfo(int).max)
    index = tied.min(axis=1)
    has = np.isfinite(d_min)
    return np.where(has, index, 0), d_min


def first_per(i: np.ndarray, j: np.ndarray, count: int) -> np.ndarray:
    """For pairs sorted by i (then distance, then j), the first j of each i (-1 for none)."""
    out = np.full(count, -1, dtype=int)
    if len(i):
        starts = np.flatnonzero(np.r_[True, i[1:] != i[:-1]])
        out[i[starts]] = j[starts]
    return out
