"""Obstacle avoidance: a visibility graph over inflated obstacle corners.

Why this shape: obstacles are few static convex polygons ("mountains"), so the shortest route
around them runs through their corners. Inflating each polygon by the largest agent radius
plus a clearance turns "a disc of radius r stays out of the polygon" into "a point stays out of
the inflated polygon", so the corners of the inflated polygons are the only waypoints needed.
Corner-to-corner visibility and all-pairs shortest paths are computed once per world
(:class:`gutlab.routes.VisibilityGraph`, the planner the Robotarium profile shares); a query
then only needs the line-of-sight tests from the start and to the goal,
which pymunk answers with swept-circle segment queries against the real obstacle shapes.
Physics (pymunk collisions with static obstacles) is the second line of defence: whatever the
planner says, no body can pass through an obstacle.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pymunk

from gutlab.routes import VisibilityGraph


def outward_normals(poly: np.ndarray) -> np.ndarray:
    """Unit outward normals of a counter-clockwise polygon's edges (edge i: corner i -> i+1)."""
    edges = np.roll(poly, -1, axis=0) - poly
    normals = np.column_stack([edges[:, 1], -edges[:, 0]])
    return normals / np.linalg.norm(normals, axis=1, keepdims=True)


def inflate(poly: np.ndarray, margin: float) -> np.ndarray:
    """Offset every edge of a convex CCW polygon outward by ``margin`` (mitred corners)."""
    normals = outward_normals(poly)
    prev = np.roll(normals, 1, axis=0)  # the edge arriving at corner i
    bisector = (prev + normals) / (1.0 + np.sum(prev * normals, axis=1, keepdims=True))
    return poly + margin * bisector


def signed_distance(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Largest signed distance of each point to the polygon's edge lines (< 0 means inside)."""
    normals = outward_normals(poly)
    offsets = np.sum(normals * poly, axis=1)
    return np.max(points @ normals.T - offsets, axis=1)


def inside_any(points: np.ndarray, polys: Sequence[np.ndarray]) -> np.ndarray:
    """Boolean per point: strictly inside at least one polygon."""
    points = np.atleast_2d(points)
    hit = np.zeros(len(points), dtype=bool)
    for poly in polys:
        hit |= signed_distance(points, poly) < 0
    return hit


def planes(polys: Sequence[np.ndarray]) -> list[tuple[np.ndarray, np.ndarray]]:
    """Each polygon's edge lines as (outward normals, offsets): inside iff normals·p < offsets."""
    out = []
    for poly in polys:
        normals = outward_normals(poly)
        out.append((normals, np.sum(normals * poly, axis=1)))
    return out


def project_out(
    points: np.ndarray,
    polys: Sequence[np.ndarray],
    edge_planes: Sequence[tuple[np.ndarray, np.ndarray]] | None = None,
) -> np.ndarray:
    """Move points that lie inside a convex polygon onto its nearest edge (others unchanged).

    ``edge_planes`` (from :func:`planes`) saves recomputing the polygons' edge lines.
    """
    out = np.array(points, dtype=float, copy=True)
    edge_planes = planes(polys) if edge_planes is None else edge_planes
    for _ in range(3):  # a point pushed out of one polygon may land in a neighbour
        moved = False
        for normals, offsets in edge_planes:
            dist = out @ normals.T - offsets
            worst = np.argmax(dist, axis=1)
            depth = dist[np.arange(len(out)), worst]
            inside = depth < 0
            if np.any(inside):
                out[inside] -= (depth[inside] - 1e-6)[:, None] * normals[worst[inside]]
                moved = True
        if not moved:
            break
    return out


class Navigator:
    """Shortest obstacle-free routes for discs of radius up to ``max_radius``.

    ``space`` must hold the obstacle shapes in category ``obstacle_category`` (a pymunk
    ShapeFilter bit); the navigator only queries it, it never adds or removes shapes.
    """

    def __init__(
        self,
        polygons: Sequence[np.ndarray],
        arena: np.ndarray,
        space: pymunk.Space,
        *,
        max_radius: float,
        clearance: float,
        obstacle_category: int,
    ) -> None:
        self.polygons = tuple(np.asarray(p, dtype=float) for p in polygons)
        self.space = space
        self.margin = max_radius + clearance
        self.clearance = clearance
        self.filter = pymunk.ShapeFilter(mask=obstacle_category)
        self.inflated = tuple(inflate(p, self.margin) for p in self.polygons)
        # The planner keeps points out of slightly larger polygons than the query tests, so a
        # route running along an inflated edge is never reported blocked by rounding.
        self.keepout = tuple(inflate(p, max_radius + 0.5 * clearance) for p in self.polygons)
        self._keepout_planes = planes(self.keepout)
        self._bbox = (
            np.array([[*p.min(axis=0), *p.max(axis=0)] for p in self.inflated])
            if self.inflated
            else np.zeros((0, 4))
        )
        corners = np.concatenate(self.inflated) if self.inflated else np.zeros((0, 2))
        lo, hi = np.full(2, max_radius), np.asarray(arena, dtype=float) - max_radius
        keep = np.all((corners >= lo) & (corners <= hi), axis=1)
        keep &= ~inside_any(corners, self.keepout) if len(corners) else keep
        self.nodes = corners[keep]
        self._node_radius = max_radius + 0.25 * clearance
        v = len(self.nodes)
        weights = np.zeros((v, v))
        for i in range(v):
            for j in range(i + 1, v):
                if self.clear(self.nodes[i], self.nodes[j], self._node_radius):
                    weights[i, j] = weights[j, i] = float(
                        np.linalg.norm(self.nodes[i] - self.nodes[j])
                    )
        self.graph = VisibilityGraph(weights)

    @property
    def active(self) -> bool:
        """Whether there is anything to avoid."""
        return bool(self.polygons)

    def push_out(self, points: np.ndarray) -> np.ndarray:
        """Points moved out of the keep-out zones (the inflated obstacles) onto their edges."""
        if not self.active:
            return np.asarray(points, dtype=float)
        return project_out(points, self.keepout, self._keepout_planes)

    def clear(self, a: np.ndarray, b: np.ndarray, radius: float) -> bool:
        """Line of sight for a disc of ``radius`` moving from a to b (pymunk segment query)."""
        hit = self.space.segment_query_first(
            (float(a[0]), float(a[1])), (float(b[0]), float(b[1])), radius, self.filter
        )
        return hit is None

    def maybe_blocked(self, starts: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """Cheap conservative test per segment: does its bounding box touch an obstacle's?"""
        if not self.active or len(starts) == 0:
            return np.zeros(len(starts), dtype=bool)
        lo = np.minimum(starts, goals)
        hi = np.maximum(starts, goals)
        box = self._bbox
        overlap = (
            (lo[:, None, 0] <= box[None, :, 2])
            & (hi[:, None, 0] >= box[None, :, 0])
            & (lo[:, None, 1] <= box[None, :, 3])
            & (hi[:, None, 1] >= box[None, :, 1])
        )
        return np.any(overlap, axis=1)

    def next_waypoint(self, start: np.ndarray, goal: np.ndarray, radius: float) -> np.ndarray:
        """Where a disc at ``start`` should head next on its shortest route to ``goal``."""
        path = self.route(start, goal, radius)
        return path[0]

    def route(self, start: np.ndarray, goal: np.ndarray, radius: float) -> list[np.ndarray]:
        """The waypoints after ``start`` up to and including ``goal`` (direct if visible).

        Falls back to heading straight for the goal when no route exists (e.g. a goal
        enclosed by obstacles); pymunk collisions still keep the body outside.
        """
        start = np.asarray(start, dtype=float)
        goal = np.asarray(goal, dtype=float)
        r = radius + 0.25 * self.clearance
        if self.clear(start, goal, r) or len(self.nodes) == 0:
            return [goal]
        d_start = np.linalg.norm(self.nodes - start, axis=1)
        d_goal = np.linalg.norm(self.nodes - goal, axis=1)
        from_start = np.array(
            [d > 0.5 and self.clear(start, n, r) for n, d in zip(self.nodes, d_start, strict=True)]
        )
        to_goal = np.array([self.clear(n, goal, r) for n in self.nodes])
        chain = self.graph.route(np.where(from_start, d_start, np.inf),
                                 np.where(to_goal, d_goal, np.inf))
        if chain is None:
            return [goal]
        return [self.nodes[k] for k in chain] + [goal]
