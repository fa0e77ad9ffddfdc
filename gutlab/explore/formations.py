"""Formation slot layouts and the greedy slot assignment (brief §4 formations, §5 [code]).

Layouts are returned in a *local frame*: the anchor at the origin, the group heading along +x
(so "ahead" is +x and "beside" is ±y). :func:`place` rotates and translates them into the
world. Keeping layouts local makes their geometry testable on its own and lets the behaviour
layer choose anchors and headings (toward the treasure, toward a target) independently.

Layouts (spacings come from the scenario; defaults are the Unity scene's):

- ``patrol``: one slot at the anchor, then rings of 3 at angles 2πj/3 with radius ``spacing·i``.
- ``triangle`` (attack): row i holds i+1 slots ``spacing`` apart; rows are
  ``spacing·sin(2π/3)`` apart. Row 0 (the apex) is at the anchor and rows grow *behind* it
  (−x), so the apex points at the target.
- ``polygon`` (defend, the paper's "regular polygon"): n slots on a regular n-gon with side
  ``spacing`` centred on the anchor (1 slot: the anchor; 2: a segment).
- ``rows`` (defend, the Unity code's layout): rows of 2 slots ``spacing`` apart, odd rows
  shifted by half a spacing, rows ``spacing`` apart behind the anchor.
- ``circle``: n slots evenly on a circle of ``radius`` (the team circling the treasure).
"""

from __future__ import annotations

import functools
import heapq
import math

import numpy as np

LAYOUTS = ("patrol", "triangle", "polygon", "rows", "circle")


def patrol_slots(n: int, spacing: float) -> np.ndarray:
    """Centre slot, then rings of three; the compact shape a group travels in."""
    slots = np.zeros((max(n, 0), 2))
    for s in range(1, n):
        ring = (s - 1) // 3 + 1
        j = (s - 1) % 3
        angle = 2.0 * math.pi * j / 3.0
        slots[s] = (spacing * ring * math.cos(angle), spacing * ring * math.sin(angle))
    return slots


def triangle_slots(n: int, spacing: float) -> np.ndarray:
    """A wedge with its apex at the origin pointing along +x (toward the target)."""
    slots = np.zeros((max(n, 0), 2))
    row_gap = spacing * math.sin(2.0 * math.pi / 3.0)
    row, filled = 0, 0
    while filled < n:
        count = row + 1
        for j in range(min(count, n - filled)):
            lateral = (j - row / 2.0) * spacing
            slots[filled] = (-row * row_gap, lateral)
            filled += 1
        row += 1
    return slots


def polygon_slots(n: int, spacing: float) -> np.ndarray:
    """Vertices of a regular n-gon of side ``spacing`` around the origin."""
    if n <= 0:
        return np.zeros((0, 2))
    if n == 1:
        return np.zeros((1, 2))
    radius = spacing / (2.0 * math.sin(math.pi / n))
    angles = 2.0 * math.pi * np.arange(n) / n
    return radius * np.column_stack([np.cos(angles), np.sin(angles)])


def rows_slots(n: int, spacing: float) -> np.ndarray:
    """Rows of two behind the anchor, odd rows offset by half a spacing (Unity's defend)."""
    slots = np.zeros((max(n, 0), 2))
    for s in range(n):
        row, j = divmod(s, 2)
        shift = 0.5 * spacing if row % 2 else 0.0
        slots[s] = (-row * spacing, (j - 0.5) * spacing + shift)
    return slots


def circle_slots(n: int, radius: float) -> np.ndarray:
    """n slots evenly spaced on a circle around the origin."""
    if n <= 0:
        return np.zeros((0, 2))
    angles = 2.0 * math.pi * np.arange(n) / n
    return radius * np.column_stack([np.cos(angles), np.sin(angles)])


@functools.lru_cache(maxsize=1024)
def _cached_layout(name: str, n: int, spacing: float) -> np.ndarray:
    slots = _build_layout(name, n, spacing)
    slots.setflags(write=False)
    return slots


def layout(name: str, n: int, spacing: float) -> np.ndarray:
    """The named layout's local slots (``spacing`` is the radius for ``circle``); read-only.

    Cached: formations are re-placed every step but their shapes rarely change.
    """
    return _cached_layout(name, int(n), float(spacing))


def _build_layout(name: str, n: int, spacing: float) -> np.ndarray:
    if name == "patrol":
        return patrol_slots(n, spacing)
    if name == "triangle":
        return triangle_slots(n, spacing)
    if name == "polygon":
        return polygon_slots(n, spacing)
    if name == "rows":
        return rows_slots(n, spacing)
    if name == "circle":
        return circle_slots(n, spacing)
    raise ValueError(f"unknown formation layout {name!r}; expected one of {LAYOUTS}")


def place(slots: np.ndarray, anchor: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """Rotate local slots so +x points along ``heading`` and move them to ``anchor``."""
    hx, hy = np.asarray(heading, dtype=float).tolist()  # plain floats: the same numbers
    norm = float(np.hypot(hx, hy))  # as numpy's scalars, without their overhead
    c, s = (1.0, 0.0) if norm < 1e-12 else (hx / norm, hy / norm)
    rot = np.array([[c, -s], [s, c]])
    placed = slots @ rot.T
    placed += np.asarray(anchor, dtype=float)  # the same sum, into the product's array
    return placed


def assign_greedy(positions: np.ndarray, slots: np.ndarray) -> np.ndarray:
    """Slot index for each agent: repeatedly give the closest (agent, slot) pair its match.

    This is the Unity code's "nearest free slot" rule made order-independent: taking the
    globally closest remaining pair first does not depend on agent numbering, so the same
    situation always yields the same assignment. Needs len(slots) >= len(positions).
    """
    n = len(positions)
    if n == 0:
        return np.zeros(0, dtype=int)
    if len(slots) < n:
        raise ValueError("fewer slots than agents")
    # np.linalg.norm(positions[:, None] - slots[None], axis=2) computed per axis (a
    # reduction over a length-2 axis is slow in numpy): the same sqrt(dx*dx + dy*dy)
    dx = positions[:, 0, None] - slots[None, :, 0]
    dy = positions[:, 1, None] - slots[None, :, 1]
    d = np.sqrt(dx * dx + dy * dy)
    # A heap holds every unmatched agent's closest slot as (distance, agent, slot): the order
    # of the globally closest pair, ties to the first flat index (the lowest agent, then its
    # lowest slot). A popped entry whose slot was taken meanwhile is refreshed (one row's
    # argmin, taken slots set to inf) and pushed back; a fresh one is the next match. Only
    # agents that reach the top with a stale slot are refreshed, so a crowd converging on one
    # formation costs a few row scans per agent, not one per agent per match.
    best = np.argmin(d, axis=1)
    heap = list(zip(d[np.arange(n), best].tolist(), range(n), best.tolist(), strict=True))
    heapq.heapify(heap)
    taken = [False] * len(slots)
    result = np.empty(n, dtype=int)
    for _ in range(n):
        _, a, s = heapq.heappop(heap)
        while taken[s]:
            s = int(np.argmin(d[a]))
            heapq.heappush(heap, (float(d[a, s]), a, s))
            _, a, s = heapq.heappop(heap)
        result[a] = s
        taken[s] = True
        d[:, s] = np.inf
    return result
