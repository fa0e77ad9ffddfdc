"""Shortest routes through a visibility graph: the one route planner of every profile.

Each profile steers around static convex obstacles the same way: a few points just outside the
obstacles are the nodes, an edge joins two nodes that see each other, and a query adds a start
and a goal that see some of the nodes. What "see" means (pymunk segment queries, sampled
distances to circles and polygons) stays with the profile; this module knows only lengths.
Node-to-node distances are computed once per graph (scipy's Dijkstra), so a query is one
minimum over (first node, last node) pairs.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import shortest_path


class VisibilityGraph:
    """All shortest paths between the nodes of an undirected graph of edge lengths.

    ``lengths`` is (k, k) and symmetric, 0 or inf where two nodes do not see each other.
    """

    def __init__(self, lengths: np.ndarray) -> None:
        lengths = np.asarray(lengths, dtype=float)
        k = len(lengths)
        if k:
            weights = np.where(np.isfinite(lengths), lengths, 0.0)
            self.dist, self.pred = shortest_path(
                csr_matrix(weights), method="D", directed=False, return_predecessors=True
            )
        else:
            self.dist = np.zeros((0, 0))
            self.pred = np.zeros((0, 0), dtype=int)

    def route(self, from_start: np.ndarray, to_goal: np.ndarray) -> list[int] | None:
        """Node indices of the shortest start -> nodes -> goal route, or None if there is none.

        ``from_start[i]`` / ``to_goal[i]`` are the lengths of the legs from the start to node i
        and from node i to the goal, inf where they do not see each other. Ties go to the
        lowest first node, then the lowest last node.
        """
        if len(self.dist) == 0:
            return None
        total = from_start[:, None] + self.dist + to_goal[None, :]
        flat = int(np.argmin(total))
        if not np.isfinite(total.flat[flat]):
            return None
        first, last = divmod(flat, len(self.dist))
        chain = [last]
        while chain[-1] != first:
            chain.append(int(self.pred[first, chain[-1]]))
        return chain[::-1]
