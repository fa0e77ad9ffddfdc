"""``gutlab atlas``: which path a game tree executes over a grid of two state variables.

The decision atlas is a heatmap, one colour per executed path (``attack>nearest>one``), of a
game solved at every point of a grid over two of its state variables, the others at their
defaults (or overridden), and the game's draws at their means: no seed's draw is solved, so
no unlucky draw can make a cell NaN. With a fit's folder (``--empirical DIR``) a second
panel beside it shows, at the fit's design states, the path the empirical matrices give:
each measured sub-game's most probable equilibrium strategy for the ally, level by level, as
long as the sub-game of the chosen strategy was measured (the fit measures the sub-games on
the source game's path; a path that leaves it ends in ``?``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gutlab.errors import ConfigError, GutlabError, did_you_mean

DEFAULT_GRID = 25
"""Grid points per axis unless ``grid=`` says otherwise (625 tree solves, about a second)."""
MAX_GRID = 200
"""Most grid points per axis: 40 000 solves of the paper's tree take about a minute; a finer
grid than a 200-pixel-wide heatmap shows nothing more."""
MAX_ATLAS_CELLS = 20_000_000
"""Most payoff cells one atlas may evaluate: grid points x the cells of every sub-game the
tree can hold (:func:`solve_cost`, an upper bound: the tree's worst case). The paper's
Explore tree holds 58 cells (2x2, then 2 of 3x3, then 6 of 3x2), so its finest atlas
(200 x 200) is 2.3 million, under a minute; the limit, some ten times that, refuses only a
tree far wider than the paper's at a fine grid, which would solve for hours."""
DEFAULT_SPAN = (0.5, 2.0)
"""Without a declared range (``x.range=`` or the game's ``fit.ranges``) an axis spans these
multiples of the variable's default; a variable whose default is 0 or negative needs one."""
LEGEND_COLUMNS = 3
"""Path names per legend row, below the panels."""
UNKNOWN = "?"
"""The end of an empirical path whose sub-game was not measured."""
JITTER = 0.15
"""Empirical points of a whole-numbered variable are spread by up to this share of a unit, so
design states sharing (x, y) but differing elsewhere stay visible."""


def axis_range(tree: Any, name: str, given: Sequence[float] | None) -> tuple[float, float]:
    """The range of one axis: as given, else the game's fit range, else around the default."""
    if given is not None:
        return float(given[0]), float(given[1])
    if tree.fit is not None and name in tree.fit.ranges:
        return tree.fit.ranges[name]
    default = tree.state[name]
    if default <= 0:
        raise ConfigError(f"state variable {name!r} has no range to draw", key=f"{name}.range",
                          suggestion=f"give one: x.range=[0,10] (the axis of {name})")
    return DEFAULT_SPAN[0] * default, DEFAULT_SPAN[1] * default


def check_axis(tree: Any, name: Any, key: str) -> str:
    """A state variable of the tree to draw along."""
    if not isinstance(name, str) or name not in tree.state:
        raise ConfigError(f"{str(name)[:40]!r} is not a state variable of the game", key=key,
                          suggestion=did_you_mean(str(name), tree.state)
                          or f"declared: {', '.join(tree.state)}")
    return name


def solve_cost(tree: Any) -> int:
    """The payoff cells of one tree solve if every strategy is played (every sub-game the
    tree can hold, a ``branch: cell`` level once per parent cell)."""
    cost, subgames = 0, 1
    for depth, level in enumerate(tree.levels):
        rows, cols = len(level.ally.strategies), len(level.adversary.strategies)
        cost += subgames * rows * cols
        below = tree.levels[depth + 1] if depth + 1 < len(tree.levels) else None
        subgames *= rows * (cols if below is not None and below.branch == "cell" else 1)
    return cost


def axis_values(lo: float, hi: float, grid: int, whole: bool, *, name: str, key: str
                ) -> np.ndarray:
    """The grid points of one axis: ``grid`` evenly spaced values, or for a whole-number
    variable (the game's ``fit.integer``) whole values only: every one in the range if
    there are at most ``grid``, else ``grid`` of them evenly spread, ends included."""
    if not whole:
        return np.linspace(lo, hi, grid)
    first, last = math.ceil(lo), math.floor(hi)
    if first > last:
        raise ConfigError(f"[{lo:g}, {hi:g}] holds no whole value of {name!r}, a whole-number "
                          f"variable (the game's fit.integer)", key=key,
                          suggestion=f"a range holding whole numbers, for example "
                          f"{key}=[{math.floor(lo)},{math.floor(lo) + 4}]")
    if last - first + 1 <= grid:
        return np.arange(first, last + 1, dtype=float)
    return np.unique(np.round(np.linspace(first, last, grid)))  # spacing > 1: grid values


def grid_paths(tree: Any, x: str, y: str, xs: np.ndarray, ys: np.ndarray,
               state: Mapping[str, float]) -> tuple[list[str], np.ndarray]:
    """The executed path at every grid point: the path names, and (len(ys), len(xs)) indices
    into them."""
    names: list[str] = []
    index = np.zeros((len(ys), len(xs)), dtype=int)
    for row, yv in enumerate(ys):
        for col, xv in enumerate(xs):
            path = ">".join(tree.solve({**state, x: float(xv), y: float(yv)}).path)
            if path not in names:
                names.append(path)
            index[row, col] = names.index(path)
    return names, index


def empirical_paths(data: Mapping[str, Any]) -> list[tuple[dict[str, float], str]]:
    """(state, path) per design state of a fit's ``empirical.json`` (see the docstring).

    A sub-game's ``path`` names its parents as the tree does: a parent of a ``branch: cell``
    level by its cell (``ally.vs.adversary``), so there the adversary's most probable
    strategy of the empirical matrix must match too."""
    from gutlab.solve import SolutionCache
    from gutlab.tree import CELL_SEPARATOR

    cache = SolutionCache("gambit")
    out = []
    for entry in data.get("states", []):
        subgames = sorted(entry.get("subgames", []), key=lambda s: len(s["path"]))
        path: list[str] = []
        labels: list[str] = []  # the path as the sub-games name it
        for depth, sub in enumerate(subgames):
            if sub["path"] != labels:
                path.append(UNKNOWN)
                break
            matrix = np.asarray(sub["mean"], dtype=float)
            solution = cache.solve(matrix if sub["objective"] == "max" else -matrix)
            chosen = sub["ally"][int(np.argmax(solution.ally))]
            path.append(chosen)
            following = subgames[depth + 1]["path"] if depth + 1 < len(subgames) else []
            by_cell = len(following) > len(labels) and CELL_SEPARATOR in following[len(labels)]
            labels.append(f"{chosen}{CELL_SEPARATOR}"
                          f"{sub['adversary'][int(np.argmax(solution.adversary))]}"
                          if by_cell else chosen)
        out.append((dict(entry.get("state", {})), ">".join(path) or UNKNOWN))
    return out


def read_empirical(folder: Path) -> dict[str, Any]:
    """A fit's ``empirical.json``, as one clear error when it is missing or unreadable."""
    path = Path(folder) / "empirical.json"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as error:
        raise GutlabError(f"cannot read {path}: {error.strerror}", key="--empirical",
                          suggestion="give the fit.out folder of a finished gutlab fit") from None
    except ValueError:
        raise GutlabError(f"{path} is not JSON", key="--empirical",
                          suggestion="give the fit.out folder of a finished gutlab fit") from None
    if not isinstance(data, dict) or not isinstance(data.get("states"), list):
        raise GutlabError(f"{path} holds no design states", key="--empirical",
                          suggestion="give the fit.out folder of a finished gutlab fit")
    return data


def draw(tree: Any, x: str, y: str, *, out: Path, state: Mapping[str, float] | None = None,
         x_range: Sequence[float] | None = None, y_range: Sequence[float] | None = None,
         grid: int = DEFAULT_GRID, empirical: Mapping[str, Any] | None = None) -> list[str]:
    """Draw the atlas into ``out`` (never over an existing file); the path names drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    out = Path(out)
    if out.suffix.lower() != ".png":
        raise GutlabError(f"the atlas is a PNG, got {out.name!r}", key="out",
                          suggestion="out=atlas.png")
    if out.exists():
        raise GutlabError(f"{out} exists; the atlas never overwrites a file", key="out",
                          suggestion="choose another out=FILE.png")
    state = dict(state or {})
    (x0, x1), (y0, y1) = axis_range(tree, x, x_range), axis_range(tree, y, y_range)
    whole = set(tree.fit.integer) if tree.fit is not None else set()
    xs = axis_values(x0, x1, grid, x in whole, name=x, key="x.range")
    ys = axis_values(y0, y1, grid, y in whole, name=y, key="y.range")
    per_solve = solve_cost(tree)
    if len(xs) * len(ys) * per_solve > MAX_ATLAS_CELLS:
        fits = max(2, math.isqrt(MAX_ATLAS_CELLS // per_solve))
        raise ConfigError(f"{len(xs)}x{len(ys)} grid points of a tree holding {per_solve} "
                          f"payoff cells evaluate {len(xs) * len(ys) * per_solve} cells, the "
                          f"limit is {MAX_ATLAS_CELLS}", key="grid",
                          suggestion=f"grid={fits} or fewer")
    names, index = grid_paths(tree, x, y, xs, ys, state)
    points = [] if empirical is None else empirical_paths(empirical)
    for _, path in points:
        if path not in names:
            names.append(path)
    colours = plt.get_cmap("tab20" if len(names) > 10 else "tab10")
    palette = [colours(i % colours.N) for i in range(len(names))]
    panels = 2 if empirical is not None else 1
    rows = -(-len(names) // LEGEND_COLUMNS)
    legend_height = 0.3 * rows + 0.4
    fig, axes = plt.subplots(1, panels, figsize=(5.5 * panels, 4.6 + legend_height),
                             squeeze=False)
    ax = axes[0][0]
    ax.pcolormesh(_edges(xs), _edges(ys), index, cmap=ListedColormap(palette),
                  vmin=-0.5, vmax=len(names) - 0.5, shading="flat")
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title(f"{tree.name}: executed path"
                 + (" (draws at their means)" if getattr(tree, "draws", ()) else ""))
    if empirical is not None:
        ax2 = axes[0][1]
        rng = np.random.default_rng(0)
        for point, path in points:
            if x not in point or y not in point:
                continue
            px = point[x] + (rng.uniform(-JITTER, JITTER) if x in whole else 0.0)
            py = point[y] + (rng.uniform(-JITTER, JITTER) if y in whole else 0.0)
            ax2.scatter(px, py, color=palette[names.index(path)], s=40, edgecolors="k",
                        linewidths=0.4)
        ax2.set_xlim(_edges(xs)[0], _edges(xs)[-1])
        ax2.set_ylim(_edges(ys)[0], _edges(ys)[-1])
        ax2.set_xlabel(x)
        ax2.set_ylabel(y)
        ax2.set_title(f"empirical ({empirical.get('scenario')}), design states")
    handles = [Patch(color=palette[i], label=name) for i, name in enumerate(names)]
    fig.legend(handles=handles, loc="lower center", ncol=min(LEGEND_COLUMNS, len(names)),
               fontsize=8, title="executed path (level by level)")
    fig.tight_layout(rect=(0, legend_height / (4.6 + legend_height), 1, 1))
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        fig.savefig(out, dpi=100)
    except OSError as error:
        raise GutlabError(f"cannot write {out}: {error.strerror}", key="out",
                          suggestion="choose a file you can write") from None
    finally:
        plt.close(fig)
    return names


def _edges(centres: np.ndarray) -> np.ndarray:
    """Cell edges around grid centres (a single centre gets a unit-wide cell)."""
    if len(centres) == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    mids = (centres[1:] + centres[:-1]) / 2
    return np.concatenate([[2 * centres[0] - mids[0]], mids, [2 * centres[-1] - mids[-1]]])
