"""Drawing one Explore episode: a PNG grid of frames and an animated GIF (``gutlab render``).

Why it looks like this:

- The episode is played by :meth:`gutlab.explore.domain.ExploreDomain.run`, exactly as
  ``gutlab run`` plays it, with an ``on_step``
  hook that copies the world into plain :class:`Snapshot` s. There is one place that builds
  the deciders, so a picture always shows the episode ``gutlab run`` scores with that seed,
  and recording cannot change the row (the hook only reads).
- Drawing works from snapshots only, never from the live world, so the PNG grid and the GIF
  share :func:`draw_scene` and :func:`draw_agents` and a test can compare snapshots with a
  parallel run.
- Agents are data-coordinate circles of their true radius (a patch collection, not marker
  sizes), so contact, ranges and formation spacing read at the scale the physics uses.
- The view follows the action (alive agents plus the treasure, see :func:`view_box`) because
  the arena is 1000 units wide and the agents a few units: a whole-arena view shows dots.
- Figures are built without pyplot on an Agg canvas: no screen, no global backend switch.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection, PatchCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Polygon, Rectangle

from gutlab.explore.world import ExploreWorld

EXPLORER_SHADES = ("#1f77b4", "#08306b", "#74b9ff", "#17becf", "#6a51a3", "#4a6fa5")
"""Blues, one per formation group (cycled): members of one group share a shade."""
EXPLORER_EDGE = "#08245c"
ALIEN_FACE, ALIEN_EDGE = "#d62728", "#7a0f10"
DEAD = "#9a9a9a"
OBSTACLE = "#8c8c8c"
TREASURE = "#e6b800"
ATTACK_LINE = "#ff7f0e"
GIF_MAX_FRAMES = 120
"""Enough for smooth motion; more only makes the GIF bigger."""


@dataclass(frozen=True)
class Snapshot:
    """The world after one step, as plain arrays (copies: later steps cannot change it).

    ``group`` numbers the formation sub-groups of the current orders (-1: in no order, e.g.
    retreated or dead); ``posture`` and ``target`` are each explorer's order's (``""`` and -1
    when it has none).
    """

    step: int
    time: float
    outcome: str | None
    explorer_pos: np.ndarray
    explorer_hp: np.ndarray
    explorer_energy: np.ndarray
    explorer_dead: np.ndarray
    explorer_retreated: np.ndarray
    alien_pos: np.ndarray
    alien_hp: np.ndarray
    alien_dead: np.ndarray
    alien_retreated: np.ndarray
    posture: tuple[str, ...]
    target: np.ndarray
    group: np.ndarray


@dataclass
class Recording:
    """One episode's static scene, its snapshots (one per step) and its metrics row."""

    name: str
    method: str
    arena: np.ndarray
    obstacles: tuple[np.ndarray, ...]
    treasure: np.ndarray
    treasure_radius: float
    explorer_radius: float
    alien_radius: float
    explorer_hp: float
    alien_hp: float
    perception: float  # the larger side's sensing radius: how far "near the action" reaches
    snapshots: list[Snapshot] = field(default_factory=list)
    row: dict[str, Any] = field(default_factory=dict)


def snapshot(world: ExploreWorld) -> Snapshot:
    """Copy what the pictures need out of the world (orders read from the executed plan)."""
    e, a = world.explorers, world.aliens
    n = len(e.hp)
    posture = [""] * n
    target = np.full(n, -1, dtype=int)
    group = np.full(n, -1, dtype=int)
    index = 0
    for state in world.plan.orders:
        order = state.order
        for sub in state.subgroups:
            for i in sub.members:
                i = int(i)
                if e.active[i]:
                    posture[i], target[i], group[i] = order.posture, int(order.target), index
            index += 1
    return Snapshot(
        step=world.step_count,
        time=world.step_count * world.scenario.dt,
        outcome=world.outcome,
        explorer_pos=e.pos.copy(),
        explorer_hp=e.hp.copy(),
        explorer_energy=e.energy.copy(),
        explorer_dead=e.dead.copy(),
        explorer_retreated=e.retreated.copy(),
        alien_pos=a.pos.copy(),
        alien_hp=a.hp.copy(),
        alien_dead=a.dead.copy(),
        alien_retreated=a.retreated.copy(),
        posture=tuple(posture),
        target=target,
        group=group,
    )


def record(
    scenario: Mapping[str, Any],
    method: Mapping[str, Any],
    *,
    game: Any = None,
    rng: np.random.Generator,
) -> Recording:
    """Play one episode exactly as ``gutlab run`` does, keeping snapshots."""
    from gutlab.domain import domain

    scene: dict[str, Any] = {}
    shots: list[Snapshot] = []

    def keep(world: ExploreWorld) -> None:
        if not scene:
            scene["scenario"] = world.scenario
        shots.append(snapshot(world))

    row = domain("explore").run(scenario, method, game=game, rng=rng, on_step=keep)
    sc = scene["scenario"]
    return Recording(
        name=str(sc.name),
        method=str(method.get("name", "")),
        arena=np.asarray(sc.arena, dtype=float),
        obstacles=tuple(np.asarray(p, dtype=float) for p in sc.obstacles),
        treasure=np.asarray(sc.treasure, dtype=float),
        treasure_radius=float(sc.treasure_radius),
        explorer_radius=float(sc.explorers.radius),
        alien_radius=float(sc.aliens.radius),
        explorer_hp=float(sc.explorers.hp),
        alien_hp=float(sc.aliens.hp),
        perception=float(max(sc.explorers.perception, sc.aliens.perception)),
        snapshots=shots,
        row=row,
    )


def select_frames(count: int, frames: int) -> list[int]:
    """Indices of ``frames`` evenly spaced snapshots out of ``count``, first and last included.

    Fewer when the episode has fewer snapshots than asked (no frame is shown twice).
    """
    if count <= 0 or frames <= 0:
        return []
    if frames == 1:
        return [count - 1]
    picks = np.round(np.linspace(0, count - 1, min(frames, count))).astype(int)
    return sorted({int(i) for i in picks})


def view_box(
    rec: Recording, shot: Snapshot, aspect: float = 1.0
) -> tuple[float, float, float, float]:
    """``(x0, x1, y0, y1)`` around alive agents and the treasure, with margin, of ``aspect``.

    Width over height is fixed so agents keep their shape and panels line up. A retreated
    agent counts only while some active agent could still perceive it: a fleeing alien runs
    on for hundreds of units and would otherwise shrink everyone else to dots.
    """
    e_up = ~shot.explorer_dead & ~shot.explorer_retreated
    a_up = ~shot.alien_dead & ~shot.alien_retreated
    core = np.concatenate([rec.treasure[None, :], shot.explorer_pos[e_up], shot.alien_pos[a_up]])
    away = np.concatenate(
        [
            shot.explorer_pos[~shot.explorer_dead & shot.explorer_retreated],
            shot.alien_pos[~shot.alien_dead & shot.alien_retreated],
        ]
    )
    active = core[1:]
    if len(away) and len(active):
        gap = np.linalg.norm(away[:, None, :] - active[None, :, :], axis=2).min(axis=1)
        near = gap <= rec.perception
    else:
        near = np.zeros(len(away), dtype=bool)
    pts = np.concatenate([core, away[near]])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2.0
    size = hi - lo
    margin = max(0.08 * float(size.max()), 4.0 * rec.alien_radius)
    width, height = size[0] + 2.0 * margin, size[1] + 2.0 * margin
    width, height = max(width, height * aspect, 40.0), max(height, width / aspect, 40.0 / aspect)
    return (
        centre[0] - width / 2.0,
        centre[0] + width / 2.0,
        centre[1] - height / 2.0,
        centre[1] + height / 2.0,
    )


def _circles(
    ax: Axes,
    pos: np.ndarray,
    radius: float,
    face: Sequence[Any],
    edge: Sequence[Any],
    z: float,
) -> list[Artist]:
    if len(pos) == 0:
        return []
    patches = [Circle((float(x), float(y)), radius) for x, y in pos]
    coll = PatchCollection(patches, facecolors=face, edgecolors=edge, linewidths=0.7, zorder=z)
    ax.add_collection(coll, autolim=False)
    return [coll]


def _dead_marks(ax: Axes, pos: np.ndarray, radius: float) -> list[Artist]:
    """Grey discs crossed out: the body has left the space, but where it fell tells a story."""
    if len(pos) == 0:
        return []
    out = _circles(ax, pos, radius, [DEAD] * len(pos), [DEAD] * len(pos), 2)
    r = radius * 0.8
    strokes = [((x - r, y - r), (x + r, y + r)) for x, y in pos]
    strokes += [((x - r, y + r), (x + r, y - r)) for x, y in pos]
    cross = LineCollection(strokes, colors="#4d4d4d", linewidths=0.8, zorder=2.1)
    ax.add_collection(cross, autolim=False)
    return [*out, cross]


def draw_scene(ax: Axes, rec: Recording) -> None:
    """What never moves: arena bounds, obstacles, the treasure and its reach."""
    w, h = (float(v) for v in rec.arena)
    ax.add_patch(Rectangle((0, 0), w, h, fill=False, ec="black", lw=1.2, zorder=0.5))
    for poly in rec.obstacles:
        ax.add_patch(Polygon(poly, closed=True, fc=OBSTACLE, ec="#555555", lw=0.8, zorder=1))
    tx, ty = rec.treasure
    ax.add_patch(
        Circle((tx, ty), rec.treasure_radius, fc=TREASURE, alpha=0.25, ec=TREASURE, zorder=1.5)
    )
    ax.plot([tx], [ty], marker="*", ms=13, color=TREASURE, mec="#8a6d00", mew=0.8, zorder=4)
    ax.set_aspect("equal", adjustable="box")


def draw_agents(ax: Axes, rec: Recording, shot: Snapshot) -> list[Artist]:
    """Agents to scale and attack lines of one snapshot; returns the artists to remove later.

    Explorers are shaded by formation group, retreated agents hollow, dead ones grey and
    crossed out; each attacking group gets a line from its centroid to its target alien.
    """
    out: list[Artist] = []
    shade = [
        EXPLORER_SHADES[g % len(EXPLORER_SHADES)] if g >= 0 else EXPLORER_SHADES[0]
        for g in shot.group
    ]
    live = np.flatnonzero(~shot.explorer_dead)
    face = ["none" if shot.explorer_retreated[i] else shade[i] for i in live]
    edge = [shade[i] if shot.explorer_retreated[i] else EXPLORER_EDGE for i in live]
    out += _circles(ax, shot.explorer_pos[live], rec.explorer_radius, face, edge, 3)
    out += _dead_marks(ax, shot.explorer_pos[shot.explorer_dead], rec.explorer_radius)

    live_a = np.flatnonzero(~shot.alien_dead)
    face = ["none" if shot.alien_retreated[j] else ALIEN_FACE for j in live_a]
    edge = [ALIEN_FACE if shot.alien_retreated[j] else ALIEN_EDGE for j in live_a]
    out += _circles(ax, shot.alien_pos[live_a], rec.alien_radius, face, edge, 3)
    out += _dead_marks(ax, shot.alien_pos[shot.alien_dead], rec.alien_radius)

    alien_active = ~shot.alien_dead & ~shot.alien_retreated
    lines, ends, rings = [], [], []
    for g in np.unique(shot.group[shot.group >= 0]):
        ids = np.flatnonzero(shot.group == g)
        t = int(shot.target[ids[0]])
        if shot.posture[ids[0]] != "attack" or not 0 <= t < len(alien_active):
            continue
        if not alien_active[t]:  # the world then executes patrol, not attack
            continue
        centre = shot.explorer_pos[ids].mean(axis=0)
        lines.append((tuple(centre), tuple(shot.alien_pos[t])))
        ends.append(centre)
        rings.append(Circle(tuple(shot.alien_pos[t]), 1.7 * rec.alien_radius))
    if lines:
        coll = LineCollection(
            lines, colors=ATTACK_LINE, linewidths=1.2, linestyles="--", zorder=3.5
        )
        ax.add_collection(coll, autolim=False)
        ring = PatchCollection(
            rings, facecolors="none", edgecolors=ATTACK_LINE, linewidths=1.2, zorder=3.5
        )
        ax.add_collection(ring, autolim=False)
        (dots,) = ax.plot(*np.array(ends).T, ls="", marker="o", ms=3, color=ATTACK_LINE, zorder=3.5)
        out += [coll, ring, dots]
    return out


def frame_title(rec: Recording, shot: Snapshot) -> str:
    """Step, time and what is left of each side (active count, share of full HP)."""
    e_up = int(np.sum(~shot.explorer_dead & ~shot.explorer_retreated))
    a_up = int(np.sum(~shot.alien_dead & ~shot.alien_retreated))
    n, m = len(shot.explorer_hp), len(shot.alien_hp)
    e_hp = 100.0 * shot.explorer_hp.sum() / max(rec.explorer_hp * n, 1e-9)
    a_hp = 100.0 * shot.alien_hp.sum() / max(rec.alien_hp * m, 1e-9)
    head = f"step {shot.step}, t = {shot.time:.1f} s"
    if shot.outcome is not None:
        head += f" ({shot.outcome})"
    return f"{head}\nexplorers {e_up}/{n} HP {e_hp:.0f}%  aliens {a_up}/{m} HP {a_hp:.0f}%"


def draw_snapshot(
    ax: Axes, rec: Recording, shot: Snapshot, box: tuple[float, float, float, float] | None = None
) -> None:
    """One complete panel: scene, agents, zoom (``box``, default :func:`view_box`), title."""
    draw_scene(ax, rec)
    draw_agents(ax, rec, shot)
    x0, x1, y0, y1 = box if box is not None else view_box(rec, shot)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.tick_params(labelsize=6, length=2)
    ax.set_title(frame_title(rec, shot), fontsize=8)


def _legend_handles() -> list[Any]:
    def disc(face: str, edge: str, label: str) -> Line2D:
        return Line2D([], [], ls="", marker="o", ms=7, mfc=face, mec=edge, label=label)

    return [
        disc(EXPLORER_SHADES[0], EXPLORER_EDGE, "explorer (shade = group)"),
        disc(ALIEN_FACE, ALIEN_EDGE, "alien"),
        disc("none", "#555555", "retreated"),
        Line2D([], [], ls="", marker="X", ms=7, mfc=DEAD, mec="#4d4d4d", label="dead"),
        Line2D([], [], color=ATTACK_LINE, ls="--", label="group attack -> target"),
        Line2D([], [], ls="", marker="*", ms=10, mfc=TREASURE, mec="#8a6d00", label="treasure"),
        Line2D([], [], ls="", marker="s", ms=8, mfc=OBSTACLE, mec="#555555", label="obstacle"),
    ]


def _suptitle(rec: Recording) -> str:
    row = rec.row
    return (
        f"{rec.name} | {rec.method} | outcome {row.get('outcome')} after {row.get('steps')} "
        f"steps | aliens out {row.get('aliens_killed')} | explorers lost "
        f"{row.get('explorers_lost')}"
    )


def grid_figure(rec: Recording, frames: int = 6) -> tuple[Figure, list[Axes]]:
    """The PNG figure: one panel per selected snapshot, plus a shared legend.

    Returns the panels too so a test can count them without parsing the image.
    """
    picks = select_frames(len(rec.snapshots), frames)
    k = max(len(picks), 1)
    cols = min(3, k)
    rows = -(-k // cols)
    fig = Figure(figsize=(3.6 * cols, 3.9 * rows + 0.7), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    panels: list[Axes] = []
    for slot, index in enumerate(picks):
        ax = fig.add_subplot(rows, cols, slot + 1)
        draw_snapshot(ax, rec, rec.snapshots[index])
        panels.append(ax)
    fig.suptitle(_suptitle(rec), fontsize=9)
    fig.legend(
        handles=_legend_handles(), loc="outside lower center", ncol=4, fontsize=7, frameon=False
    )
    return fig, panels


def _smoothed_boxes(
    rec: Recording, picks: Sequence[int], keep: float = 0.8
) -> list[tuple[float, float, float, float]]:
    """Per-frame view boxes with the centre and size eased, so the GIF's camera does not jump."""
    boxes = np.array([view_box(rec, rec.snapshots[i]) for i in picks])
    out = boxes.copy()
    for k in range(1, len(boxes)):
        out[k] = keep * out[k - 1] + (1.0 - keep) * boxes[k]
        # never lose sight of anyone: grow to cover this frame's own box
        out[k, 0], out[k, 2] = min(out[k, 0], boxes[k, 0]), min(out[k, 2], boxes[k, 2])
        out[k, 1], out[k, 3] = max(out[k, 1], boxes[k, 1]), max(out[k, 3], boxes[k, 3])
        half = max(out[k, 1] - out[k, 0], out[k, 3] - out[k, 2]) / 2.0
        cx, cy = (out[k, 0] + out[k, 1]) / 2.0, (out[k, 2] + out[k, 3]) / 2.0
        out[k] = (cx - half, cx + half, cy - half, cy + half)
    return [tuple(float(v) for v in b) for b in out]  # type: ignore[misc]


def write_gif(rec: Recording, path: str, max_frames: int = GIF_MAX_FRAMES, fps: int = 10) -> int:
    """Write the animated GIF (evenly subsampled, small figure); returns the frame count.

    The static scene is drawn once and only the agents are replaced per frame, and the axes
    carry no tick labels (the title gives the view's width instead): re-laying out ticks and
    clearing axes were most of the time per frame.
    """
    picks = select_frames(len(rec.snapshots), max_frames)
    if not picks:
        return 0
    boxes = _smoothed_boxes(rec, picks)
    fig = Figure(figsize=(4.8, 5.2), dpi=90)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    fig.suptitle(f"{rec.name} | {rec.method} | {rec.row.get('outcome')}", fontsize=9)
    fig.subplots_adjust(left=0.03, right=0.97, bottom=0.03, top=0.86)
    draw_scene(ax, rec)
    ax.set_xticks([])
    ax.set_yticks([])
    moving: list[Artist] = []

    def update(k: int) -> list[Artist]:
        for artist in moving:
            artist.remove()
        shot = rec.snapshots[picks[k]]
        moving[:] = draw_agents(ax, rec, shot)
        x0, x1, y0, y1 = boxes[k]
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_title(f"{frame_title(rec, shot)}\nview {x1 - x0:.0f} units wide", fontsize=8)
        return moving

    anim = FuncAnimation(fig, update, frames=len(picks), blit=False, repeat=False)
    anim.save(path, writer=PillowWriter(fps=fps))
    return len(picks)


def render(
    scenario: Mapping[str, Any],
    method: Mapping[str, Any],
    *,
    game: Any = None,
    rng: np.random.Generator,
    png: str,
    gif: str | None = None,
    frames: int = 6,
) -> None:
    """Play one episode as ``gutlab run`` would and draw it: PNG grid, and a GIF if asked."""
    rec = record(scenario, method, game=game, rng=rng)
    fig, _ = grid_figure(rec, frames)
    fig.savefig(png)
    if gif is not None:
        write_gif(rec, gif)
