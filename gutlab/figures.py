"""The paper's figure panels (brief §7–8) as PNG, from the same episode rows as the tables.

Three figures, one PNG each, every panel a grouped bar chart of a mean with its 95 % interval;
a figure with no row to show is not drawn, so an existing file of it is left as it was:

- ``interaction_costs.png`` (E1): per ratio and method, explorer average HP cost, explorers
  lost per alien killed, HP cost per alien killed;
- ``prediction_obstacles.png`` (E2, obstacle scenario): per information model, explorer
  average energy cost, explorer average HP cost, explorers lost per winning round;
- ``robotarium_costs.png``: per scenario and method, explorer average energy cost, explorer
  average HP cost and time to finish.

Every interval is the tables' seeded percentile bootstrap over trials (so whiskers of
non-negative costs never dip below zero); "per winning round" is the tables' ratio (mean over
trials / win rate). A value a row cannot define
(no alien killed, no win) is skipped, never plotted as zero, and the panel says how many were
skipped where. Rows are grouped exactly as :mod:`gutlab.tables` groups them (by
``experiment``, deduplicated, seeds ``0 .. trials-1``), so figures and tables agree.

Output is byte-identical across runs: the object-oriented Agg API (no pyplot state), fixed
rcParams (``svg.hashsalt`` included), and PNG metadata without the software version.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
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

    def mean(self, rows: Sequence[Mapping[str, Any]],
             value: Callable[[Mapping[str, Any]], float | None], *name: object) -> Bar:
        """Mean of the rows' defined values with a bootstrap interval; the rest are skipped."""
        kept = [v for v in (value(r) for r in rows) if v is not None and not math.isnan(v)]
        m, lo, hi = tb.bootstrap_mean(kept, resamples=self.resamples,
                                      seed=tb.cell_seed(self.seed, "figure", *name))
        return Bar(m, lo, hi, len(kept), len(rows) - len(kept))

    def per_win(self, rows: Sequence[Mapping[str, Any]], keys: tuple[str, ...],
                *name: object) -> Bar:
        """The tables' per-won-round ratio; every row is skipped when there is no win."""
        pairs = [(tb.metric(r, *keys), tb.is_win(r)) for r in rows]
        kept = [(c, w) for c, w in pairs if c is not None]
        costs, wins = [c for c, _ in kept], [w for _, w in kept]
        value = tb.per_win(costs, wins)
        if value is None:
            return Bar(math.nan, math.nan, math.nan, 0, len(rows))
        lo, hi = tb.bootstrap_per_win(costs, wins, resamples=self.resamples,
                                      seed=tb.cell_seed(self.seed, "figure", *name))
        return Bar(value, lo, hi, len(kept), len(rows) - len(kept))


def _key(*keys: str) -> Callable[[Mapping[str, Any]], float | None]:
    return lambda row: tb.metric(row, *keys)


def _explorers(row: Mapping[str, Any]) -> int | None:
    """Explorer count: the row's ``n_explorers``, else the ``<n>v<m>`` of its scenario name."""
    n = tb.metric(row, "n_explorers")
    if n:
        return int(n)
    found = re.search(r"(\d+)v(\d+)$", str(row.get("scenario", "")))
    return int(found.group(1)) if found else None


def _average(avg_key: str, total: tuple[str, ...]) -> Callable[[Mapping[str, Any]], float | None]:
    """A per-explorer average: the row's own, else its system total over the explorers."""
    def value(row: Mapping[str, Any]) -> float | None:
        own = tb.metric(row, avg_key)
        if own is not None:
            return own
        cost, n = tb.metric(row, *total), _explorers(row)
        return cost / n if cost is not None and n else None
    return value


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


def _figure(panels: int) -> tuple[Figure, list[Any]]:
    fig = Figure(figsize=(4.0 * panels, 3.6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, panels, squeeze=False)[0]
    return fig, list(axes)


def _legend(fig: Figure, ax: Any, count: int) -> None:
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncols=count, frameon=False)


def _layout(preset: tb.Preset) -> tuple[tb.TableSpec, list[tuple[str, str]],
                                         list[tuple[str, str]]] | None:
    """The preset's first table with its (value, label) rows and columns, or None without
    columns: a figure's groups and series are its table's rows and columns."""
    if not preset.tables or preset.tables[0].columns is None:
        return None
    spec = preset.tables[0]
    return (spec, [(v, label) for v, label, _ in spec.rows.values],
            [(v, label) for v, label in spec.column_values()])


def _bars_figure(preset: tb.Preset, cells: Mapping[tb.Cell, Sequence[Mapping[str, Any]]],
                 st: Stats, specs: Sequence[tuple[str, Callable, str]], title: str) -> Figure:
    """One panel per spec: groups = the table's rows, series = its columns."""
    spec, groups, series = _layout(preset)
    fig, axes = _figure(len(specs))
    for ax, (panel, value, why) in zip(axes, specs, strict=True):
        bars = [[st.mean(cells[preset.cell(spec.fixed(s, m))], value, s, m, panel)
                 for m, _ in series] for s, _ in groups]
        _panel(ax, panel, [label for _, label in groups], [label for _, label in series],
               bars, why)
    _legend(fig, axes[0], len(series))
    fig.suptitle(title)
    return fig


def _interaction(preset: tb.Preset, cells: Mapping[tb.Cell, Sequence[Mapping[str, Any]]],
                 st: Stats) -> Figure:
    specs = (
        ("explorer average HP cost", _average("explorer_avg_hp_cost", tb.HP), "no explorers"),
        ("explorers lost per alien killed", _key("explorers_lost_per_alien_killed"),
         "no alien killed"),
        ("HP cost per alien killed", _key("hp_cost_per_alien_killed"), "no alien killed"),
    )
    return _bars_figure(preset, cells, st, specs,
                        "E1 interaction (mean over trials, 95 % bootstrap CI)")


OBSTACLE_SCENARIO = "explore_obstacles"
"""The scenario E2's figure shows (the paper's obstacle panel), one bar per information model."""


def _prediction(preset: tb.Preset, cells: Mapping[tb.Cell, Sequence[Mapping[str, Any]]],
                st: Stats) -> Figure:
    spec, groups, series = _layout(preset)
    ratio = dict(groups).get(OBSTACLE_SCENARIO, OBSTACLE_SCENARIO)
    group = {info: cells[preset.cell(spec.fixed(OBSTACLE_SCENARIO, info))]
             for info, _ in series}
    models = [info for info, _ in series]
    panels = (
        ("explorer average energy cost", "no explorers",
         [[st.mean(group[i], _average("explorer_avg_energy_cost", tb.ENERGY), i, "energy")]
          for i in models]),
        ("explorer average HP cost", "no explorers",
         [[st.mean(group[i], _average("explorer_avg_hp_cost", tb.HP), i, "hp")]
          for i in models]),
        ("explorers lost per winning round", "no win",
         [[st.per_win(group[i], tb.LOST, i, "lost")] for i in models]),
    )
    fig, axes = _figure(len(panels))
    for ax, (title, why, bars) in zip(axes, panels, strict=True):
        _panel(ax, title, [label for _, label in series], [""], bars, why)
    fig.suptitle(f"E2 with obstacles ({ratio}, GUT (FC)) per information model "
                 "(mean over trials, 95 % bootstrap CI)")
    return fig


def _robotarium(preset: tb.Preset, cells: Mapping[tb.Cell, Sequence[Mapping[str, Any]]],
                st: Stats) -> Figure:
    specs = (
        ("explorer average energy cost", _average("explorer_avg_energy_cost", tb.ENERGY),
         "explorer count unknown"),
        ("explorer average HP cost", _average("explorer_avg_hp_cost", tb.HP),
         "explorer count unknown"),
        ("time to finish (s)", _key("time", "seconds"), "no time"),
    )
    return _bars_figure(preset, cells, st, specs,
                        "Robotarium (mean over trials, 95 % bootstrap CI)")


def _save(fig: Figure, path: Path) -> None:
    buffer = BytesIO()
    fig.savefig(buffer, format="png", metadata={"Software": None})
    tb.write_atomic(path, buffer.getvalue())


def _obstacle_cell(cell: tb.Cell) -> bool:
    return cell.scenario == OBSTACLE_SCENARIO


FIGURES = {"interaction": ("interaction_costs.png", _interaction, lambda cell: True),
           "prediction": ("prediction_obstacles.png", _prediction, _obstacle_cell),
           "robotarium": ("robotarium_costs.png", _robotarium, lambda cell: True)}
"""Each paper experiment's figure: its file name, how it is drawn from the cells of its
preset's first table (whose rows and columns give the bars' groups and series, with their
labels) and which of the experiment's cells it shows (E2's figure only the obstacle
scenario). Figures are not declared in presets: their panels' quantities (per-explorer
averages derived from system totals) are the paper's own."""


def build_figures(rows: Iterable[Mapping[str, Any]], *, trials: int | None = None,
                  bootstrap: int = tb.BOOTSTRAP, seed: int = tb.BOOTSTRAP_SEED,
                  experiments: Collection[str] = tb.EXPERIMENTS,
                  presets: Mapping[str, tb.Preset] | None = None) -> dict[str, Figure]:
    """The figures of ``experiments`` with rows to show, by file name, drawn from the cells
    :func:`gutlab.tables.group_cells` makes of ``rows``: figures and tables agree.

    ``trials`` bounds the seeds used as in :func:`gutlab.tables.build_tables`; None takes
    every seed present (figures do not need to know the sweep size). ``presets`` default to
    gutlab's own; an experiment without a figure in :data:`FIGURES`, or whose preset's first
    table has no columns, gets none.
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
        for experiment, (name, draw, shows) in FIGURES.items():
            preset = presets.get(experiment)
            if experiment in experiments and preset is not None and _layout(preset) and any(
                    cells[c] for c in cells if c.experiment == experiment and shows(c)):
                figures[name] = draw(preset, cells, st)
    return figures


def draw_figures(rows: Iterable[Mapping[str, Any]], out_dir: Path, *, trials: int | None = None,
                 bootstrap: int = tb.BOOTSTRAP, seed: int = tb.BOOTSTRAP_SEED,
                 experiments: Collection[str] = tb.EXPERIMENTS,
                 presets: Mapping[str, tb.Preset] | None = None) -> list[Path]:
    """Write the figures of :func:`build_figures` into ``out_dir``; the paths, in order.

    An experiment without rows gets no figure, so its existing file is left as it was.
    """
    out_dir = Path(out_dir)
    written = []
    with matplotlib.rc_context(RC):
        for name, figure in build_figures(rows, trials=trials, bootstrap=bootstrap, seed=seed,
                                          experiments=experiments, presets=presets).items():
            _save(figure, out_dir / name)
            written.append(out_dir / name)
    return written


__all__ = ["build_figures", "draw_figures"]
