"""Drawing a recorded Robotarium episode to scale: a PNG grid of frames and an animated GIF.

The pictures are for checking a script by eye before it is submitted, so everything is drawn
in metres on equal axes: the 3.2 m x 2.0 m arena, robots as discs of the real 0.11 m
diameter, the sensing circles (which are also the attack range), the treasure with its goal
radius, the obstacle regions and the leader's current target. Agg only: no display needed.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gutlab.robotarium.kinematics import ARENA_X, ARENA_Y, DT, ROBOT_DIAMETER
from gutlab.robotarium.methods import Strategy
from gutlab.robotarium.scenario import Scenario

EXPLORER_COLOUR = "tab:blue"
ALIEN_COLOUR = "tab:red"
LOST_COLOUR = "0.6"
GIF_FRAMES = 60  # at most this many frames in the animation (one every k steps)
GIF_FPS = 10


@dataclass
class Recording:
    """Per-step snapshots an episode keeps for drawing (matplotlib is imported only when
    drawing, so the episode can import this module for every run)."""

    poses: list[np.ndarray] = field(default_factory=list)
    alive: list[np.ndarray] = field(default_factory=list)
    targets: list[np.ndarray] = field(default_factory=list)
    strategies: list[Strategy | None] = field(default_factory=list)


def _draw(ax: Any, sc: Scenario, record: Recording, index: int, row: dict[str, Any]) -> None:
    """One frame: the arena at step ``index`` of the record."""
    from matplotlib.patches import Circle, Polygon, Rectangle

    ax.set_xlim(ARENA_X[0] - 0.05, ARENA_X[1] + 0.05)
    ax.set_ylim(ARENA_Y[0] - 0.05, ARENA_Y[1] + 0.05)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.add_patch(Rectangle((ARENA_X[0], ARENA_Y[0]), ARENA_X[1] - ARENA_X[0],
                           ARENA_Y[1] - ARENA_Y[0], fill=False, lw=1.5, ec="k"))
    for region in sc.obstacles:
        if region.kind == "circle":
            patch = Circle(tuple(region.center), region.radius)
        else:
            patch = Polygon(region.vertices, closed=True)
        patch.set(fc="0.75", ec="0.4", hatch="//")
        ax.add_patch(patch)
    ax.add_patch(Circle(tuple(sc.treasure), sc.goal_radius, fill=False, ls="--", ec="goldenrod"))
    ax.plot(*sc.treasure, marker="*", ms=14, color="gold", mec="k", zorder=5)
    poses, alive = record.poses[index], record.alive[index]
    n_e = sc.n_explorers
    radius = ROBOT_DIAMETER / 2.0
    for i in range(poses.shape[1]):
        colour = EXPLORER_COLOUR if i < n_e else ALIEN_COLOUR
        x, y, theta = poses[:, i]
        if alive[i]:
            ax.add_patch(Circle((x, y), sc.sensing, fill=False, ec=colour, alpha=0.25, lw=0.8))
        ax.add_patch(Circle((x, y), radius, fc=colour if alive[i] else LOST_COLOUR, ec="k",
                            lw=0.6, zorder=4))
        ax.plot([x, x + radius * np.cos(theta)], [y, y + radius * np.sin(theta)], "k-", lw=0.8,
                zorder=5)
    leader = int(np.flatnonzero(alive[:n_e])[0]) if alive[:n_e].any() else 0
    target = record.targets[index]
    ax.plot([poses[0, leader], target[0]], [poses[1, leader], target[1]], ":", color="k",
            lw=0.8)
    ax.plot(*target, marker="x", color="k", ms=7, zorder=5)
    strategy = record.strategies[index]
    label = "patrol" if strategy is None else "+".join(strategy)
    ax.set_title(f"t = {(index + 1) * DT:.1f} s  step {index + 1}  {label}", fontsize=8)


def draw_episode(sc: Scenario, record: Recording, row: dict[str, Any], *, png: str,
                 gif: str | None, frames: int) -> None:
    """Write the PNG grid (``frames`` evenly spaced frames, the last one the final step) and
    the GIF (if ``gif``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    total = len(record.poses)
    if total == 0:
        raise ValueError("nothing to draw: the episode recorded no step")
    picks = np.unique(np.linspace(0, total - 1, frames).round().astype(int))
    cols = min(3, len(picks))
    rows = int(np.ceil(len(picks) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.1 * rows), squeeze=False)
    for ax in axes.flat[len(picks):]:
        ax.axis("off")
    for ax, index in zip(axes.flat, picks, strict=False):
        _draw(ax, sc, record, int(index), row)
    fig.suptitle(f"{sc.name}: {row['outcome']} after {row['steps']} steps; {row['verdict']}",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(png, dpi=110)
    plt.close(fig)

    if not gif:
        return
    every = max(1, int(np.ceil(total / GIF_FRAMES)))
    indices = list(range(0, total, every))
    if indices[-1] != total - 1:
        indices.append(total - 1)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))

    def update(k: int) -> list[Any]:
        ax.clear()
        _draw(ax, sc, record, indices[k], row)
        return []

    animation = FuncAnimation(fig, update, frames=len(indices), blit=False)
    animation.save(gif, writer=PillowWriter(fps=GIF_FPS), dpi=70)
    plt.close(fig)
