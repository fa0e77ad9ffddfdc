"""Range-limited proximity queries for the Explore world: who is near whom, without n x m arrays.

Perception, targeting and combat only ever look a bounded distance away (an attack range, a
perception radius), so a k-d tree (:class:`scipy.spatial.cKDTree`) finds the candidate pairs
in about linear time for a crowd of constant density, where dense distance arrays grow with
n x m. Every distance is then recomputed with the dense code's own expression,
``sqrt(dx*dx + dy*dy)`` (or ``dx*dx + dy*dy`` against the squared radius, where the dense
mask compared squares), and ties go to the lowest index as ``numpy.argmin``'s do, so the
answers (and an episode's rows) are bit-identical to the dense computation they replace.
A small world (up to :data:`DENSE_PAIRS` pairs) computes every pair instead: the same
expression, without the trees' fixed cost. The Explore world computes that matrix once per
set of positions (:func:`dense_squares`) and every query of a step reads it
(:func:`pairs_in`, :func:`nearest_in`, :func:`victims_in`).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

NEAREST_CANDIDATES = 8
"""Nearest neighbours a tree query returns before exact distances pick one: more than any
exact tie of distinct agents at one distance except in contrived layouts, which the tests
build (a ring of equidistant agents), so ties break as ``argmin``'s do."""
DENSE_PAIRS = 4096
"""Point pairs (len(p) x len(q)) up to which a query computes every pair's exact distance
instead of building k-d trees: a 25v25 world has 625, for which two trees cost more than
all the distances (and the answers are the same either way: the same expression)."""
_MARGIN = 1e-9
"""Relative widening of a tree query's radius, so that the tree's own rounding never drops a
pair whose exact distance is at the radius; the exact distances decide afterwards."""


def _exact(p: np.ndarray, q: np.ndarray, i: np.ndarray, j: np.ndarray) -> np.ndarray:
    diff = p[i] - q[j]
    return np.sqrt(np.einsum("ij,ij->i", diff, diff))


def _dense_squares(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Every pair's ``dx*dx + dy*dy`` in one (len(p) * len(q),) array, row-major (i, then
    j): the numbers :func:`_exact` squares for the same pairs (the same differences, then
    ``dx*dx + dy*dy``, the sum einsum forms over a pair's two columns)."""
    dx = np.subtract.outer(p[:, 0], q[:, 0])
    dy = np.subtract.outer(p[:, 1], q[:, 1])
    dx *= dx  # einsum's two products and their sum, in its order, without a (k, 2) copy
    dy *= dy
    dx += dy
    return dx.ravel()


def _candidates(p: np.ndarray, q: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i, j), sorted by i, containing every pair within ``radius`` (and maybe
    some a rounding beyond it): a k-d tree's, the radius widened."""
    found = cKDTree(p).query_ball_tree(cKDTree(q), r=radius * (1 + _MARGIN) + _MARGIN)
    counts = np.fromiter((len(f) for f in found), dtype=int, count=len(found))
    i = np.repeat(np.arange(len(p)), counts)
    j = np.fromiter((k for f in found for k in f), dtype=int, count=int(counts.sum()))
    return i, j


def close_pairs(p: np.ndarray, q: np.ndarray, radius: float,
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Index pairs (i into p, j into q) within ``radius`` of each other, and their distances,
    sorted by i, then distance, then j."""
    empty = np.zeros(0, dtype=int)
    if len(p) == 0 or len(q) == 0 or not radius >= 0:
        return empty, empty, np.zeros(0)
    if len(p) * len(q) <= DENSE_PAIRS:
        d = np.sqrt(_dense_squares(p, q))
        flat = np.flatnonzero(d <= radius)
        i, j = np.divmod(flat, len(q))
        d = d[flat]
    else:
        i, j = _candidates(p, q, radius)
        d = _exact(p, q, i, j)
        keep = d <= radius
        i, j, d = i[keep], j[keep], d[keep]
    order = np.lexsort((j, d, i))
    return i[order], j[order], d[order]


def pairs_within(p: np.ndarray, q: np.ndarray, radius: float, *, squared: bool = False,
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (i into p, j into q) within ``radius``, sorted by i, then j: the pairs a
    dense mask ``sqrt(dx*dx + dy*dy) <= radius`` holds, or with ``squared`` the mask
    ``dx*dx + dy*dy <= radius ** 2`` (the perception masks compare squares; at the radius's
    last bits the two can differ, so each caller keeps its own)."""
    empty = np.zeros(0, dtype=int)
    if len(p) == 0 or len(q) == 0 or not radius >= 0:
        return empty, empty
    if len(p) * len(q) <= DENSE_PAIRS:
        i = j = None
        sq = _dense_squares(p, q)
    else:
        i, j = _candidates(p, q, radius)
        order = np.lexsort((j, i))
        i, j = i[order], j[order]
        diff = p[i] - q[j]
        sq = np.einsum("ij,ij->i", diff, diff)
    keep = np.flatnonzero(sq <= radius ** 2 if squared else np.sqrt(sq) <= radius)
    if i is None:
        return np.divmod(keep, len(q))
    return i[keep], j[keep]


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
    if n * len(ids) <= DENSE_PAIRS and not skip_self:  # every allowed point a candidate
        d = np.sqrt(_dense_squares(p, q[ids])).reshape(n, len(ids))
        first = d.argmin(axis=1)  # the first minimum: the lowest id, ids being ascending
        return ids[first], d[np.arange(n), first]
    if n * len(ids) <= DENSE_PAIRS:
        want = len(ids)
        cand = np.broadcast_to(ids, (n, want))
        d = np.sqrt(_dense_squares(p, q[ids])).reshape(n, want)
    else:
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


def dense_squares(p: np.ndarray, q: np.ndarray) -> np.ndarray | None:
    """(len(p), len(q)) ``dx*dx + dy*dy`` of every pair, read-only, for a small world (up to
    :data:`DENSE_PAIRS` pairs); None for a larger one. Computed once, it can answer every
    query of the step on these points (:func:`pairs_in`, :func:`nearest_in`): the numbers
    are those each query's own dense path computes for its pairs."""
    if len(p) * len(q) > DENSE_PAIRS:
        return None
    squares = _dense_squares(p, q).reshape(len(p), len(q))
    squares.flags.writeable = False
    return squares


def pairs_in(squares: np.ndarray, radius: float, rows: np.ndarray, columns: np.ndarray, *,
             squared: bool = False, distances: np.ndarray | None = None,
             ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`pairs_within` on the allowed rows and columns of a :func:`dense_squares`
    matrix, as row and column ids sorted by row, then column (``distances``: its square
    roots, if already taken)."""
    if not radius >= 0:
        empty = np.zeros(0, dtype=int)
        return empty, empty
    if squared:
        within = squares <= radius ** 2
    else:
        within = (np.sqrt(squares) if distances is None else distances) <= radius
    within &= rows[:, None]
    within &= columns[None, :]
    return np.nonzero(within)


def nearest_in(distances: np.ndarray, allowed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`nearest` (without ``skip_self``) from a dense (len(p), len(q)) distance matrix:
    per row the nearest allowed column (the lowest id among equals) and its distance."""
    ids = allowed.nonzero()[0]  # np.flatnonzero of a 1-d mask, without its wrapper
    n = len(distances)
    if n == 0 or len(ids) == 0:
        return np.zeros(n, dtype=int), np.full(n, np.inf)
    rows = np.arange(n)
    if len(ids) == distances.shape[1]:  # every column allowed: no copy of the matrix
        first = distances.argmin(axis=1)
        return first, distances[rows, first]
    d = distances[:, ids]
    first = d.argmin(axis=1)  # the first minimum: the lowest id, ids being ascending
    return ids[first], d[rows, first]


def victims_in(distances: np.ndarray, reach: float, attackers: np.ndarray,
               enemies: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Per row of a dense (attackers, enemies) distance matrix, the enemy it hits (-1 for
    none): among the allowed enemies within ``reach``, its ``target`` if that one is there,
    else the nearest (the lowest id among equals, as :func:`close_pairs` then
    :func:`first_per` pick it). ``attackers`` and ``enemies`` are the allowed rows and
    columns; a target outside the columns is no target."""
    if distances.shape[1] == 0:
        return np.full(len(distances), -1)
    within = distances <= reach
    within &= attackers[:, None]
    within &= enemies[None, :]
    if not np.count_nonzero(within):  # nobody in reach (what follows gives -1 everywhere)
        return np.full(len(distances), -1)
    rows = np.arange(len(distances))
    nearest = np.where(within, distances, np.inf).argmin(axis=1)  # the first minimum
    victim = np.where(within[rows, nearest], nearest, -1)
    aimed = (target >= 0) & (target < distances.shape[1])
    aimed &= within[rows, np.where(aimed, target, 0)]
    return np.where(aimed, target, victim)


def first_per(i: np.ndarray, j: np.ndarray, count: int) -> np.ndarray:
    """For pairs sorted by i (then distance, then j), the first j of each i (-1 for none)."""
    out = np.empty(count, dtype=int)
    out.fill(-1)
    if len(i):
        starts = np.concatenate(([True], i[1:] != i[:-1])).nonzero()[0]
        out[i[starts]] = j[starts]
    return out
