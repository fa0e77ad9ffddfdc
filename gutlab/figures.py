"""The figures the experiment presets declare (``figures:``, schema in :mod:`gutlab.tables`)
as PNG, from the same episode rows as the tables.

Each figure is one PNG, every panel a grouped bar chart of a mean with its 95 % interval, or
(``kind: box``) grouped box plots of the trials' values (matplotlib's defaults: median line,
quartile box, 1.5 IQR whiskers, outliers as circles); a figure with no row to show is not
drawn, so an existing file of it is left as it was. The paper's three (``interaction_costs``,
``prediction_obstacles``, ``robotarium_costs``) are declarations in ``conf/experiment/`` like
any other.

Every interval is the tables' seeded percentile bootstrap over trials (so whiskers of
non-negative costs never dip below zero); "per winning round" is the tables' ratio (mean over
trials / win rate). A value a row cannot define (no alien killed, no win) is skipped, never
plotted as zero, and the panel says how many were skipped where. Rows are grouped exactly as
:mod:`gutlab.tables` groups them (by ``experiment``, deduplicated, seeds ``0 .. trials-1``),
and a figure shows only cells its preset's tables show, so figures and tables agree.

Output is byte-identical across runs: the object-oriented Agg API (no pyplot state), fixed
rcParams (``svg.hashsalt`` included), and PNG metadata without the software version.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass
from io import BytesIO
from pathlib import Path
from typing import Any

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from gutlab import tables as tb

COLOURS = ("#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3")
RC = {"svg.hashsalt": "gutlab", "font.family": "DejaVu Sans", "font.size": 9,
      "axes.titlesize": 9, "axes.labelsize": 9, "legend.fontsize": 8, "figure.dpi": 100,
      "savefig.dpi": 150, "path.simplify": True}


@dataclass(frozen=True)
class Bar:
    """One bar: a mean, its interval (nan when undefined) and how many rows were skipped."""

    value: float
    lo: float
    hi: float
    n: int
    skipped: int


@dataclass(frozen=True)
class Stats:
    """How bars get their intervals: the tables' bootstrap settings plus a name per bar."""

    resamples: int
    seed: int

    def bar(self, panel: tb.Panel, rows: Sequence[Mapping[str, Any]],
            divisor: int | float | None, *name: object) -> Bar:
        """The panel's mean (or per-won-round ratio) over ``rows`` with a bootstrap interval;
        rows without a value are skipped (every row when a per-win panel has no win)."""
        seed = tb.cell_seed(self.seed, "figure", *name)
        pairs = [(tb.metric(r, *panel.keys), tb.is_win(r)) for r in rows]
        kept = [(v if divisor is None else v / divisor, w) for v, w in pairs if v is not None]
        values, wins = [v for v, _ in kept], [w for _, w in kept]
        if not panel.per_win:
            m, lo, hi = tb.bootstrap_mean(values, resamples=self.resamples, seed=seed)
            return Bar(m, lo, hi, len(kept), len(rows) - len(kept))
        value = tb.per_win(values, wins)
        if value is None:
            return Bar(math.nan, math.nan, math.nan, 0, len(rows))
        lo, hi = tb.bootstrap_per_win(values, wins, resamples=self.resamples, seed=seed)
        return Bar(value, lo, hi, len(kept), len(rows) - len(kept))


def _panel(ax: Any, title: str, groups: Sequence[str], series: Sequence[str],
           bars: Sequence[Sequence[Bar]], why: str) -> None:
    """Grouped bars (groups on x, one colour per series) with interval whiskers.

    A bar that skipped rows is labelled with the n it rests on and the axis says why rows
    were skipped; a bar with nothing to show reads "n/a" (an unbounded upper bound, from
    resamples without a win, is drawn as an arrow-less open whisker to the top).
    """
    width = 0.8 / max(len(series), 1)
    skipped = total = 0
    top = max((b.hi if math.isfinite(b.hi) else b.value for row in bars for b in row
               if not math.isnan(b.value)), default=1.0)
    for k, name in enumerate(series):
        colour = COLOURS[k % len(COLOURS)]
        xs, heights, low, high = [], [], [], []
        for g in range(len(groups)):
            bar = bars[g][k]
            x = g - 0.4 + width * (k + 0.5)
            skipped += bar.skipped
            total += bar.skipped + bar.n
            if math.isnan(bar.value):
                ax.text(x, 0, "n/a", ha="center", va="bottom", fontsize=7, rotation=90)
                continue
            if bar.skipped:
                tip = max(bar.hi if math.isfinite(bar.hi) else top * 1.1, bar.value)
                ax.annotate(f"n={bar.n}", (x, tip), xytext=(0, 2), textcoords="offset points",
                            ha="center", va="bottom", fontsize=6, rotation=90)
            xs.append(x)
            heights.append(bar.value)
            low.append(0.0 if math.isnan(bar.lo) else bar.value - bar.lo)
            high.append(0.0 if math.isnan(bar.hi) else
                        (top * 1.1 if math.isinf(bar.hi) else bar.hi) - bar.value)
        ax.bar(xs, heights, width=width, color=colour, label=name or None,
               yerr=[low, high] if xs else None, capsize=2, error_kw={"linewidth": 0.8})
    ax.set_xticks(range(len(groups)), groups)
    ax.set_xlim(-0.5, len(groups) - 0.5)
    ax.set_title(title)
    ax.set_ylim(0, top * 1.3 if top > 0 else 1.0)
    if skipped:
        ax.set_xlabel(f"{skipped} of {total} rows skipped: undefined ({why})", fontsize=7)
    if total == 0:
        ax.text(0.5, 0.5, "no rows", transform=ax.transAxes, ha="center", va="center")


def _box_panel(ax: Any, title: str, groups: Sequence[str], series: Sequence[str],
               values: Sequence[Sequence[Sequence[float]]], why: str, skipped: int) -> None:
    """Grouped box plots (groups on x, one colour per series) of each bar's row values."""
    width = 0.8 / max(len(series), 1)
    total = skipped
    for k, name in enumerate(series):
        colour = COLOURS[k % len(COLOURS)]
        xs = [g - 0.4 + width * (k + 0.5) for g in range(len(groups))]
        data = [list(values[g][k]) for g in range(len(groups))]
        total += sum(len(d) for d in data)
        shown = [(x, d) for x, d in zip(xs, data, strict=True) if d]
        if shown:
            drawn = ax.boxplot([d for _, d in shown], positions=[x for x, _ in shown],
                               widths=width * 0.8, patch_artist=True, manage_ticks=False,
                               boxprops={"facecolor": colour, "alpha": 0.8},
                               medianprops={"color": "black"},
                               flierprops={"marker": "o", "markersize": 4})
            drawn["boxes"][0].set_label(name or None)  # the legend's swatch
        for x, d in zip(xs, data, strict=True):
            if not d:
                ax.text(x, 0.5, "n/a", ha="center", va="bottom", fontsize=7, rotation=90,
                        transform=ax.get_xaxis_transform())
    ax.set_xticks(range(len(groups)), groups)
    ax.set_xlim(-0.5, len(groups) - 0.5)
    ax.set_title(title)
    if skipped:
        ax.set_xlabel(f"{skipped} of {total} rows skipped: undefined ({why})", fontsize=7)
    if total == 0:
        ax.text(0.5, 0.5, "no rows", transform=ax.transAxes, ha="center", va="center")


def _figure(panels: int) -> tuple[Figure, list[Any]]:
    fig = Figure(figsize=(4.0 * panels, 3.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, panels, squeeze=False)[0]
    return fig, list(axes)


def _legend(fig: Figure, ax: Any, count: int) -> None:
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncols=count, frameon=False)


def draw_figure(spec: tb.FigureSpec, preset: tb.Preset,
                cells: Mapping[tb.Cell, Sequence[Mapping[str, Any]]], st: Stats) -> Figure:
    """One panel per declared panel: the groups along x, a bar (colour) per value of bars."""
    groups, bars = spec.groups[1], spec.bar_values()
    fig, axes = _figure(len(spec.panels))
    for ax, panel in zip(axes, spec.panels, strict=True):
        if panel.kind == "box":
            values, skipped = [], 0
            for group, _ in groups:
                values.append([])
                for bar, _ in bars:
                    fixed = spec.fixed(group, bar)
                    rows = cells[preset.cell(fixed)]
                    found = [tb.metric(r, *panel.keys) for r in rows]
                    divisor = panel.divisor(fixed)
                    values[-1].append([v if divisor is None else v / divisor
                                       for v in found if v is not None])
                    skipped += sum(v is None for v in found)
            _box_panel(ax, panel.label, [label for _, label in groups],
                       [label for _, label in bars], values, panel.undefined, skipped)
            continue
        drawn = []
        for group, _ in groups:
            drawn.append([])
            for bar, _ in bars:
                fixed = spec.fixed(group, bar)
                name = (group, panel.name) if bar is None else (group, bar, panel.name)
                drawn[-1].append(st.bar(panel, cells[preset.cell(fixed)], panel.divisor(fixed),
                                        *name))
        _panel(ax, panel.label, [label for _, label in groups], [label for _, label in bars],
               drawn, panel.undefined)
    _legend(fig, axes[0], len(bars))
    fig.suptitle(spec.title)
    return fig


def _save(fig: Figure, path: Path) -> None:
    buffer = BytesIO()
    fig.savefig(buffer, format="png", metadata={"Software": None})
    tb.write_atomic(path, buffer.getvalue())


def build_figures(rows: Iterable[Mapping[str, Any]], *, trials: int | None = None,
                  bootstrap: int = tb.BOOTSTRAP, seed: int = tb.BOOTSTRAP_SEED,
                  experiments: Collection[str] | None = None,
                  presets: Mapping[str, tb.Preset] | None = None) -> dict[str, Figure]:
    """The figures the presets of ``experiments`` (None: all) declare, by PNG file name,
    drawn from the cells :func:`gutlab.tables.group_cells` makes of ``rows``: figures and
    tables agree. A figure none of whose bars has a row is left out.

    ``trials`` bounds the seeds used as in :func:`gutlab.tables.build_tables`; None takes
    every seed present (figures do not need to know the sweep size). ``presets`` default to
    gutlab's own.
    """
    rows = list(rows)
    presets = tb.builtin_presets() if presets is None else presets
    if trials is None:
        seeds = [int(r["seed"]) for r in rows if tb.table_problem(r, presets) is None]
        trials = max(seeds, default=0) + 1
    cells = tb.group_cells(rows, trials, presets)
    st = Stats(bootstrap, seed)
    figures = {}
    with matplotlib.rc_context(RC):
        for experiment, preset in presets.items():
            if experiments is not None and experiment not in experiments:
                continue
            for spec in preset.figures:
                if any(cells[preset.cell(spec.fixed(group, bar))] for group, _ in spec.groups[1]
                       for bar, _ in spec.bar_values()):
                    figures[f"{spec.file}.png"] = draw_figure(spec, preset, cells, st)
    return figures


def draw_figures(rows: Iterable[Mapping[str, Any]], out_dir: Path, *, trials: int | None = None,
                 bootstrap: int = tb.BOOTSTRAP, seed: int = tb.BOOTSTRAP_SEED,
                 experiments: Collection[str] | None = None,
                 presets: Mapping[str, tb.Preset] | None = None) -> list[Path]:
    """Write the figures of :func:`build_figures` into ``out_dir``; the paths, in order.

    A figure without rows is not drawn, so its existing file is left as it was.
    """
    out_dir = Path(out_dir)
    written = []
    with matplotlib.rc_context(RC):
        for name, figure in build_figures(rows, trials=trials, bootstrap=bootstrap, seed=seed,
                                          experiments=experiments, presets=presets).items():
            _save(figure, out_dir / name)
            written.append(out_dir / name)
    return written


__all__ = ["build_figures", "draw_figure", "draw_figures"]
