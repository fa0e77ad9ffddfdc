"""Simulated obstacle regions for the Robotarium profile: geometry, barrier rows, routing.

The Robotarium arena is empty, so the 4v3 experiment's obstacle regions (brief §8) exist only
in the script: the robots must treat them as walls. Two mechanisms do that, because each
alone fails:

- **barrier rows** (the hard guarantee): for every robot near a region, one extra row of the
  single-integrator certificate's QP, of the same cubic form as the official robot-robot
  rows, ``-∇h·u <= γ h³`` with ``h = d|d| - r²`` and ``d`` the signed distance from the
  robot's projected point to the region. The certified velocity can then never carry a point
  into the region (up to the Euler step, which the clearance absorbs);
- **routing** (progress): a barrier only brakes, so a robot whose goal lies behind a region
  stops against it. A visibility graph over points placed just outside every region gives
  the next waypoint of the shortest route (:class:`gutlab.routes.VisibilityGraph`, the
  planner the Explore profile shares), and the robot steers to that instead.

Regions are circles and convex polygons (counter-clockwise after loading); the geometry is
numpy over all query points at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gutlab.routes import VisibilityGraph

NODE_MARGIN = 0.1
"""How far beyond the clearance routing points sit (metres): room to pass at full speed."""
SAMPLE_SPACING = 0.02
"""Spacing of the points a route segment is checked at (metres)."""
CIRCLE_NODES = 12
"""Routing points around a circular region."""


@dataclass(frozen=True)
class Region:
    """One obstacle region: a circle (``center``, ``radius``) or a convex polygon."""

    kind: str  # "circle" | "polygon"
    center: np.ndarray  # (2,) circle centre, or polygon vertex mean
    radius: float  # circle radius, or the polygon's circumradius about ``center``
    vertices: np.ndarray  # (k, 2) counter-clockwise; empty for a circle

    def edges(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Polygon edge starts (k, 2), edge vectors (k, 2) and squared lengths (k,), cached
        because the distance is asked for every robot at every step."""
        cached = _EDGES.get(id(self))
        if cached is None or cached[0] is not self:
            a = self.vertices
            edge = np.roll(a, -1, axis=0) - a
            cached = (self, a, edge, np.sum(edge * edge, axis=1))
            _EDGES[id(self)] = cached
        return cached[1], cached[2], cached[3]


_EDGES: dict[int, tuple[Region, np.ndarray, np.ndarray, np.ndarray]] = {}


def circle(center: tuple[float, float], radius: float) -> Region:
    """A circular region."""
    return Region("circle", np.asarray(center, dtype=float), float(radius), np.zeros((0, 2)))


def polygon(vertices: np.ndarray) -> Region:
    """A convex polygonal region; the vertices are reordered counter-clockwise if needed."""
    vertices = np.asarray(vertices, dtype=float)
    x, y = vertices[:, 0], vertices[:, 1]
    area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
    if area < 0:
        vertices = vertices[::-1].copy()
    center = vertices.mean(axis=0)
    radius = float(np.max(np.hypot(*(vertices - center).T)))
    return Region("polygon", center, radius, vertices)


def is_convex_polygon(vertices: np.ndarray) -> bool:
    """Whether the vertices form a strictly convex polygon (in either orientation)."""
    vertices = np.asarray(vertices, dtype=float)
    if vertices.ndim != 2 or vertices.shape[1] != 2 or vertices.shape[0] < 3:
        return False
    edges = np.roll(vertices, -1, axis=0) - vertices
    turns = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
    return bool(np.all(turns > 1e-12) or np.all(turns < -1e-12))


def signed_distance(region: Region, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Signed distance of ``points`` (2, N) to the region (negative inside) and the outward
    unit normal at the closest boundary point (2, N), the gradient of the distance."""
    points = np.asarray(points, dtype=float)
    if region.kind == "circle":
        gx = points[0] - region.center[0]
        gy = points[1] - region.center[1]
        norm = np.sqrt(gx * gx + gy * gy)
        safe = np.maximum(norm, 1e-12)
        return norm - region.radius, np.stack((gx / safe, gy / safe))
    a, edge, length2 = region.edges()
    rx = points[0][None, :] - a[:, 0, None]  # (k, N)
    ry = points[1][None, :] - a[:, 1, None]
    ex, ey = edge[:, 0, None], edge[:, 1, None]
    t = np.clip((rx * ex + ry * ey) / length2[:, None], 0.0, 1.0)
    gx = rx - t * ex
    gy = ry - t * ey
    dist = np.sqrt(gx * gx + gy * gy)  # (k, N)
    nearest = np.argmin(dist, axis=0)
    cols = np.arange(points.shape[1])
    d = dist[nearest, cols]
    safe = np.maximum(d, 1e-12)
    normal = np.stack((gx[nearest, cols] / safe, gy[nearest, cols] / safe))
    # inside: every edge has the point on its left (counter-clockwise polygon)
    inside = np.all(ex * ry - ey * rx > 0.0, axis=0)
    normal[:, inside] *= -1.0  # the gap points inward when the point is inside
    return np.where(inside, -d, d), normal


def min_distance(regions: tuple[Region, ...], points: np.ndarray) -> np.ndarray:
    """Signed distance of each point (2, N) to the nearest region (+inf without regions)."""
    points = np.asarray(points, dtype=float)
    best = np.full(points.shape[1], np.inf)
    for region in regions:
        best = np.minimum(best, signed_distance(region, points)[0])
    return best


def barrier_rows(
    regions: tuple[Region, ...],
    positions: np.ndarray,
    *,
    clearance: float,
    gain: float,
    reach: float = 1.0,
) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``A u <= b`` (u stacked [ux0, uy0, ux1, ...]) keeping every point ``clearance``
    away from every region; only regions within ``reach`` of a point get a row."""
    n = positions.shape[1]
    blocks_a = []
    blocks_b = []
    for region in regions:
        d, normal = signed_distance(region, positions)
        near = np.flatnonzero(d < reach)
        if near.size == 0:
            continue
        dn = d[near]
        h = dn * np.abs(dn) - clearance * clearance
        rows = np.zeros((near.size, 2 * n))
        rows[np.arange(near.size), 2 * near] = -2.0 * np.abs(dn) * normal[0, near]
        rows[np.arange(near.size), 2 * near + 1] = -2.0 * np.abs(dn) * normal[1, near]
        blocks_a.append(rows)
        blocks_b.append(gain * h**3)
    if not blocks_a:
        return np.zeros((0, 2 * n)), np.zeros(0)
    return np.vstack(blocks_a), np.concatenate(blocks_b)


class Router:
    """Shortest routes around the regions on a visibility graph of points just outside them.

    The graph between routing points is static, so its visibility and shortest paths are
    computed once; a query only checks the segments from the start and to the goal.
    """

    def __init__(
        self,
        regions: tuple[Region, ...],
        *,
        clearance: float,
        bounds: tuple[float, float, float, float],
    ) -> None:
        self.regions = regions
        self.check = clearance + 0.5 * NODE_MARGIN  # a segment closer than this is blocked
        self.offset = clearance + NODE_MARGIN
        nodes = [self._nodes(region) for region in regions]
        points = np.vstack(nodes) if nodes else np.zeros((0, 2))
        x_min, x_max, y_min, y_max = bounds
        keep = (
            (points[:, 0] > x_min) & (points[:, 0] < x_max)
            & (points[:, 1] > y_min) & (points[:, 1] < y_max)
        )
        points = points[keep]
        if len(points):
            points = points[min_distance(regions, points.T) > self.check]
        self.nodes = points  # (k, 2)
        k = len(points)
        lengths = np.full((k, k), np.inf)
        for i in range(k):
            free = self._visible(points[i], points)
            length = np.hypot(*(points - points[i]).T)
            lengths[i, free] = length[free]
            lengths[i, i] = np.inf
        # an edge both ways or not at all (sampling from either end could disagree by rounding)
        self.graph = VisibilityGraph(np.maximum(lengths, lengths.T))

    def _nodes(self, region: Region) -> np.ndarray:
        if region.kind == "circle":
            angles = 2.0 * np.pi * np.arange(CIRCLE_NODES) / CIRCLE_NODES
            # the chord between neighbours must clear the circle too
            r = (region.radius + self.offset) / np.cos(np.pi / CIRCLE_NODES)
            return region.center + r * np.stack((np.cos(angles), np.sin(angles)), axis=1)
        a = region.vertices
        before = a - np.roll(a, 1, axis=0)
        after = np.roll(a, -1, axis=0) - a
        n_before = np.stack((before[:, 1], -before[:, 0]), axis=1)
        n_after = np.stack((after[:, 1], -after[:, 0]), axis=1)
        n_before /= np.hypot(*n_before.T)[:, None]
        n_after /= np.hypot(*n_after.T)[:, None]
        bisector = n_before + n_after
        bisector /= np.hypot(*bisector.T)[:, None]
        cos_half = np.sum(bisector * n_after, axis=1)
        return a + bisector * (self.offset / np.maximum(cos_half, 0.2))[:, None]

    def _visible(self, start: np.ndarray, ends: np.ndarray) -> np.ndarray:
        """Which segments start -> ends[i] stay ``check`` away from every region."""
        if not self.regions or len(ends) == 0:
            return np.ones(len(ends), dtype=bool)
        lengths = np.hypot(*(ends - start).T)
        samples = max(2, int(np.ceil(float(lengths.max()) / SAMPLE_SPACING)) + 1)
        t = np.linspace(0.0, 1.0, samples)
        pts = start[None, None, :] + t[None, :, None] * (ends - start)[:, None, :]
        d = min_distance(self.regions, pts.reshape(-1, 2).T).reshape(len(ends), samples)
        return np.all(d > self.check, axis=1)

    def blocked(self, start: np.ndarray, goal: np.ndarray) -> bool:
        """Whether the straight segment from start to goal comes too close to a region."""
        return not bool(self._visible(start, goal[None, :])[0])

    def escape(self, goal: np.ndarray) -> np.ndarray:
        """The goal, moved just outside a region it lies too close to (else unchanged)."""
        for region in self.regions:
            d, normal = signed_distance(region, goal[:, None])
            if d[0] < self.offset:
                goal = goal + (self.offset - d[0]) * normal[:, 0]
        return goal

    def waypoint(self, start: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """The next point to steer to on a shortest route from start to goal."""
        goal = self.escape(np.asarray(goal, dtype=float))
        start = np.asarray(start, dtype=float)
        if not self.regions or not self.blocked(start, goal):
            return goal
        from_start = np.where(self._visible(start, self.nodes),
                              np.hypot(*(self.nodes - start).T), np.inf)
        to_goal = np.where(self._visible(goal, self.nodes),
                           np.hypot(*(self.nodes - goal).T), np.inf)
        route = self.graph.route(from_start, to_goal)
        if route is None:
            return goal  # no route: the barrier rows still keep the robot out
        return self.nodes[route[0]].copy()
