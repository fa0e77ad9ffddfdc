"""The paper's tables (brief §7–8) from the episode rows a sweep leaves on disk.

A sweep writes one JSON object per episode (``result*.json``, see :mod:`gutlab.results`);
:func:`write_outputs` (what ``gutlab tables``, ``figures`` and ``paper`` run) reads the rows
there are, says which are missing, duplicated, unreadable or untrustworthy, and turns the
rest, grouped per cell with pandas, into three tables, each written as CSV (numbers for
scripts), Markdown (for a quick look) and LaTeX (booktabs, for the paper):

- ``interaction_win_rate`` (E1): win rate per ratio and method, with a Wilson 95 % interval
  and the number of trials behind it;
- ``system_utility`` (E2): per ratio and information model the win rate WR and the system
  energy and HP costs per won round, C_se/w and C_shp/w;
- ``robotarium``: win rate and explorers lost per round per scenario and method.

Statistics, chosen so that a re-run on the same rows gives byte-identical files:

- win rates carry the Wilson score interval (scipy's ``binomtest(k, n).proportion_ci``),
  which stays inside [0, 1] and is sensible at 0/n and n/n, where the normal approximation
  collapses;
- a per-won-round cost is the mean cost over *all* trials divided by the win rate (the
  authors' result sheets), i.e. total cost / wins; it is undefined without a win and printed
  as "—". Its interval is a percentile bootstrap over trials (``bootstrap`` resamples, a
  generator seeded from ``seed`` and the cell's name, so every cell is reproducible on its
  own); a resample without a win has an unbounded cost per win and counts as +inf, so a
  fragile win rate shows as an upper bound of ∞ rather than being hidden;
- means per round (explorers lost) carry the same seeded percentile bootstrap, which keeps
  the bounds of a non-negative count inside its observed range (a t interval dips below 0).

Rows belong to a table by their ``experiment`` key, never by scenario: E1 and E2 share
scenarios. A cell is (experiment, scenario, method, information) and should hold the seeds
``0 .. trials-1``; :func:`missing_report` lists the gaps, duplicates (the first row in a
canonical order is kept) and seeds outside that range (ignored), and the tables show n
wherever a cell holds fewer trials than asked for.
"""

from __future__ import annotations

import csv
import io
import json
import math
import sys
import zlib
from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from gutlab.errors import GutlabError, did_you_mean
from gutlab.results import (
    PATH_COLUMN,
    experiment_of,
    row_problem,
    rows_frame,
    scan_rows,
    write_atomic,
)

CONFIDENCE = 0.95
"""Coverage of every interval in the tables and figures."""
BOOTSTRAP = 2000
BOOTSTRAP_SEED = 0
DASH = "—"
NOT_RERUN = "rerunning will not replace it: move it out of the runs directory"
"""The remedy of a row no sweep of the paper writes (see :func:`table_problem`)."""


class Cell(NamedTuple):
    """One table cell's worth of episodes: every seed of it should be present."""

    experiment: str
    scenario: str
    method: str
    information: str | None

    def label(self) -> str:
        """How reports name the cell."""
        parts = [self.experiment, self.scenario, self.method]
        if self.information is not None:
            parts.append(self.information)
        return " ".join(parts)


# --- the paper's layouts (brief §7–8) -----------------------------------------------------

INTERACTION_RATIOS = (("explore_20v30", "20e vs 30a"), ("explore_25v25", "25e vs 25a"),
                      ("explore_30v20", "30e vs 20a"))
INTERACTION_METHODS = (("gut_nc", "GUT (NC)"), ("qmix_pc", "QMIX (PC)"), ("gut_pc", "GUT (PC)"),
                       ("gut_fc", "GUT (FC)"))
PREDICTION_RATIOS = (("explore_20v30", "20:30"), ("explore_20v25", "20:25"),
                     ("explore_25v25", "25:25"), ("explore_25v20", "25:20"),
                     ("explore_30v20", "30:20"))
PREDICTION_OBSTACLES = (("explore_obstacles", "25:25"),)
PREDICTION_METHOD = "gut_fc"
INFORMATION = ("complete", "linear", "polynomial")
ROBOTARIUM_SCENARIOS = (("robotarium_1v1", "1e vs 1a"), ("robotarium_1v2", "1e vs 2a"),
                        ("robotarium_4v3", "4e vs 3a"))
ROBOTARIUM_METHODS = (("random", "Random"), ("greedy", "Greedy"), ("gut", "GUT"))
EXPERIMENTS = ("interaction", "prediction", "robotarium")


def expected_cells() -> list[Cell]:
    """Every cell the three tables need, in table order (also what a full sweep must run)."""
    cells = [Cell("interaction", s, m, "complete")
             for s, _ in INTERACTION_RATIOS for m, _ in INTERACTION_METHODS]
    cells += [Cell("prediction", s, PREDICTION_METHOD, info)
              for s, _ in PREDICTION_RATIOS + PREDICTION_OBSTACLES for info in INFORMATION]
    cells += [Cell("robotarium", s, m, None)
              for s, _ in ROBOTARIUM_SCENARIOS for m, _ in ROBOTARIUM_METHODS]
    return cells


# --- reading rows -------------------------------------------------------------------------

@dataclass(frozen=True)
class RowSet:
    """The rows found under a directory and the files that could not be used, with why.

    ``rows`` are in path order; each carries ``path``, its file relative to the root, so
    reports can name the file behind a duplicate. ``problems`` are one line per bad file.
    """

    rows: list[dict[str, Any]]
    problems: list[str] = field(default_factory=list)


def load_rows(root: Path) -> RowSet:
    """Every trusted ``result*.json`` under ``root`` that a table can use, and the rest.

    Kept for the CLI until it calls :func:`write_outputs`; for one's own analysis use
    :func:`gutlab.results.load_rows`, which gives a DataFrame.
    """
    root = Path(root)
    if not root.is_dir():
        return RowSet([], [f"{root}: no such directory"])
    scan = scan_rows(root)
    rows, problems = [], list(scan.problems)
    for row in scan.rows:
        why = table_problem(row)
        if why:
            problems.append(f"{row[PATH_COLUMN]}: {why}")
        else:
            rows.append(row)
    return RowSet(rows, sorted(problems))


def table_problem(row: Mapping[str, Any]) -> str | None:
    """Why a row cannot enter the paper's tables, or None when it can.

    :func:`gutlab.results.row_problem` first (a rerun fixes those); then what no rerun of
    the paper's sweeps changes: a row of no experiment or of an experiment with no table.
    """
    why = row_problem(row)
    if why:
        return why
    experiment = experiment_of(row)
    if experiment is None:
        return ("missing key 'experiment' (a single `gutlab run`, in no table; "
                f"{NOT_RERUN})")
    if experiment not in EXPERIMENTS:
        return f"unknown experiment {experiment!r} (expected one of {EXPERIMENTS}; {NOT_RERUN})"
    if experiment == "prediction" and not isinstance(row.get("information"), str):
        return ("a prediction row needs 'information' (complete, linear or polynomial; "
                f"{NOT_RERUN})")
    return None


def cell_of(row: Mapping[str, Any]) -> Cell:
    """The cell of a valid row; E1 rows default to complete information, Robotarium has none."""
    experiment = experiment_of(row) or ""
    information = row.get("information")
    if experiment == "interaction" and information is None:
        information = "complete"
    if experiment == "robotarium":
        information = None
    return Cell(experiment, str(row["scenario"]), str(row["method"]), information)


@dataclass
class _Grouped:
    cells: dict[Cell, list[dict[str, Any]]]
    lines: list[str]


CELL_COLUMNS = ("_experiment", "_scenario", "_method", "_information")
"""Columns :func:`_group` adds to the rows' frame to group them by cell."""


def _group(rows: Iterable[Mapping[str, Any]], trials: int,
           experiments: Collection[str] = EXPERIMENTS) -> _Grouped:
    """Rows per expected cell (seed-sorted, deduplicated, in range) and a report of the rest.

    Only the cells of ``experiments`` are expected. The rows' frame
    (:func:`gutlab.results.rows_frame`, as :func:`gutlab.results.load_rows` gives it) is
    sorted in a canonical order (seed, path, content), so duplicates resolve the same way
    whatever order the rows came in, and grouped by cell with pandas; each cell then holds
    the rows themselves, not their frame records, so no value changes type on the way.
    """
    if trials < 1:
        raise ValueError(f"trials must be at least 1, got {trials}")
    lines: list[str] = []
    valid = []
    for row in rows:
        why = table_problem(row)
        if why:
            lines.append(f"invalid row {_where(row)}: {why}")
        else:
            valid.append(dict(row))
    frame = rows_frame(valid)
    cells_of = [cell_of(row) for row in valid]
    for index, column in enumerate(CELL_COLUMNS):
        frame[column] = [cell[index] or "" for cell in cells_of]  # groupby drops None
    frame["_row"] = range(len(valid))
    frame["_where"] = [_where(row) for row in valid]
    frame["_order"] = [json.dumps(row, sort_keys=True, default=str) for row in valid]
    if not valid:
        frame["seed"] = []
    frame = frame.sort_values(["seed", "_where", "_order"], kind="stable")
    groups = {Cell(experiment, scenario, method, information or None): group
              for (experiment, scenario, method, information), group
              in frame.groupby(list(CELL_COLUMNS), sort=False)}
    cells: dict[Cell, list[dict[str, Any]]] = {}
    for cell in expected_cells():
        if cell.experiment not in experiments:
            continue
        group = groups.pop(cell, frame.iloc[:0])
        in_range = group["seed"].between(0, trials - 1)
        outside = sorted({int(s) for s in group.loc[~in_range, "seed"]})
        repeated = group["seed"].duplicated(keep="first") & in_range
        kept = [valid[i] for i in group.loc[in_range & ~repeated, "_row"]]
        first = {int(row["seed"]): row for row in kept}
        for i in group.loc[repeated, "_row"]:
            seed = int(valid[i]["seed"])
            lines.append(f"{cell.label()}: duplicate seed {seed} "
                         f"({_where(valid[i])}; kept {_where(first[seed])})")
        if outside:
            lines.append(f"{cell.label()}: seeds {_ranges(outside)} outside "
                         f"0..{trials - 1}, ignored")
        missing = [s for s in range(trials) if s not in first]
        if missing:
            lines.append(f"{cell.label()}: {len(kept)}/{trials} trials, missing seeds "
                         f"{_ranges(missing)}")
        for seed, row in first.items():
            verdict = row.get("verdict")
            if verdict is not None and str(verdict).startswith("refused"):
                lines.append(f"{cell.label()}: seed {seed} verdict {verdict!r} "
                             f"(the simulator checks failed; counted anyway)")
        cells[cell] = kept
    for cell in sorted(groups, key=lambda c: tuple("" if v is None else v for v in c)):
        if cell.experiment in experiments:
            lines.append(f"{cell.label()}: {len(groups[cell])} rows in no table "
                         "(unexpected cell)")
    return _Grouped(cells, lines)


def _where(row: Mapping[str, Any]) -> str:
    """The file behind a row, for reports."""
    path = row.get(PATH_COLUMN)
    return path if isinstance(path, str) and path else "(in memory)"


def _ranges(values: Sequence[int]) -> str:
    """0, 1, 2, 5 -> '0-2, 5': short enough to read a large gap at a glance."""
    parts: list[str] = []
    start = prev = None
    for v in values:
        if start is None:
            start = prev = v
        elif v == prev + 1:
            prev = v
        else:
            parts.append(f"{start}" if start == prev else f"{start}-{prev}")
            start = prev = v
    if start is not None:
        parts.append(f"{start}" if start == prev else f"{start}-{prev}")
    return ", ".join(parts)


def missing_report(rows: Iterable[Mapping[str, Any]], trials: int,
                   experiments: Collection[str] = EXPERIMENTS) -> list[str]:
    """One line per gap: missing seeds, duplicates, out-of-range seeds, invalid or stray rows.

    Empty when every expected cell of ``experiments`` holds exactly the seeds
    ``0 .. trials-1``. Unreadable files never become rows; they are in
    :attr:`RowSet.problems`.
    """
    return _group(rows, trials, experiments).lines


# --- statistics ---------------------------------------------------------------------------

def wilson(wins: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion (scipy's); (nan, nan) at n=0."""
    if n <= 0:
        return (math.nan, math.nan)
    from scipy.stats import binomtest

    interval = binomtest(wins, n).proportion_ci(confidence_level=confidence, method="wilson")
    return (float(interval.low), float(interval.high))


def per_win(costs: Sequence[float], wins: Sequence[bool]) -> float | None:
    """Mean cost over all trials divided by the win rate (= total cost / wins); None if no win.

    A cost over the lost rounds still counts: the team paid it on the way to its wins.
    """
    if not len(costs):
        return None
    won = int(np.sum(np.asarray(wins, dtype=bool)))
    if won == 0:
        return None
    return float(np.mean(np.asarray(costs, dtype=float))) / (won / len(costs))


def _percentiles(values: np.ndarray) -> tuple[float, float]:
    """2.5 % and 97.5 % order statistics (no interpolation, so defined with inf values)."""
    values = np.sort(values)
    b = values.size
    return (float(values[int(math.floor(0.025 * b))]),
            float(values[max(int(math.ceil(0.975 * b)) - 1, 0)]))


def bootstrap_per_win(costs: Sequence[float], wins: Sequence[bool], *, resamples: int,
                      seed: int) -> tuple[float, float]:
    """Percentile bootstrap 95 % interval of :func:`per_win`, resampling whole trials.

    A resample without a win counts as +inf (no win: unbounded cost per win), so the upper
    bound may be inf; (nan, nan) when there is no win at all.
    """
    c = np.asarray(costs, dtype=float)
    w = np.asarray(wins, dtype=bool)
    if c.size == 0 or not w.any():
        return (math.nan, math.nan)
    idx = np.random.default_rng(seed).integers(0, c.size, size=(resamples, c.size))
    won = w[idx].sum(axis=1)
    values = np.full(resamples, np.inf)
    np.divide(c[idx].sum(axis=1), won, out=values, where=won > 0)
    return _percentiles(values)


def bootstrap_mean(values: Sequence[float], *, resamples: int,
                   seed: int) -> tuple[float, float, float]:
    """Mean and its percentile bootstrap 95 % interval over trials; nan where undefined.

    Chosen over a t interval because the quantities (costs, counts) are non-negative and
    skewed at n = 10: percentile bounds stay inside the observed range.
    """
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        return (math.nan, math.nan, math.nan)
    idx = np.random.default_rng(seed).integers(0, x.size, size=(resamples, x.size))
    lo, hi = _percentiles(x[idx].mean(axis=1))
    return (float(x.mean()), lo, hi)


def cell_seed(seed: int, *names: object) -> int:
    """A bootstrap seed per cell: the base seed mixed with the cell's name (stable, not hash())."""
    text = "|".join(str(n) for n in names)
    return (int(seed) * 1_000_003 + zlib.crc32(text.encode())) % (2**32)


def metric(row: Mapping[str, Any], *keys: str) -> float | None:
    """The first of ``keys`` present and not null, as a float (naming schemes differ by profile)."""
    for key in keys:
        value = row.get(key)
        if value is not None and not isinstance(value, bool):
            try:
                number = float(value)
            except (TypeError, ValueError):
                return None
            return None if math.isnan(number) else number
    return None


ENERGY = ("system_energy_cost", "energy_cost")
HP = ("system_hp_cost", "hp_cost")
LOST = ("explorers_lost", "lost_explorers")


def is_win(row: Mapping[str, Any]) -> bool:
    """A win is outcome 'win'; a loss and a timeout are both not wins."""
    return row.get("outcome") == "win"


# --- the table model and its renderers ----------------------------------------------------

@dataclass(frozen=True)
class TableRow:
    """A displayed row: its label, one text per column, and the block it sits in."""

    label: str
    cells: tuple[str, ...]
    block: str = ""


@dataclass(frozen=True)
class Table:
    """A table both as display text (Markdown, LaTeX) and as numeric records (CSV).

    ``groups`` are (label, span) over ``columns``; one unlabelled group means no group row.
    """

    name: str
    title: str
    stub: str
    groups: tuple[tuple[str, int], ...]
    columns: tuple[str, ...]
    rows: tuple[TableRow, ...]
    fields: tuple[str, ...]
    records: tuple[dict[str, Any], ...]
    notes: tuple[str, ...] = ()

    def to_csv(self) -> str:
        """One record per line; floats fixed at 6 decimals, a blank field is undefined."""
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(self.fields)
        for record in self.records:
            writer.writerow([_csv_value(record.get(f)) for f in self.fields])
        return buffer.getvalue()

    def to_markdown(self) -> str:
        """A GitHub-flavoured table; the column group prefixes each column's header."""
        heads = [self.stub]
        spans = [g for g, span in self.groups for _ in range(span)]
        for group, column in zip(spans, self.columns, strict=True):
            heads.append(f"{group} {column}".strip())
        lines = [f"**{self.title}**", "", _md_row(heads),
                 "|" + "|".join([":---"] + ["---:"] * len(self.columns)) + "|"]
        block = None
        for row in self.rows:
            if row.block and row.block != block:
                lines.append(_md_row([f"*{row.block}*"] + [""] * len(self.columns)))
            block = row.block
            lines.append(_md_row([row.label, *row.cells]))
        if self.notes:
            lines.append("")
            lines += [f"- {note}" for note in self.notes]
        return "\n".join(lines) + "\n"

    def to_latex(self) -> str:
        """A booktabs ``tabular`` to ``\\input`` in a table float (needs only booktabs)."""
        width = 1 + len(self.columns)
        lines = [f"% {self.name}: {_tex_comment(self.title)}",
                 "% generated by gutlab tables; needs \\usepackage{booktabs}"]
        lines += [f"% {_tex_comment(note)}" for note in self.notes]
        lines += [f"\\begin{{tabular}}{{l{'c' * len(self.columns)}}}", "\\toprule"]
        if any(g for g, _ in self.groups):
            heads, rules, start = [""], [], 2
            for group, span in self.groups:
                heads.append(f"\\multicolumn{{{span}}}{{c}}{{{_tex(group)}}}" if span > 1
                             else _tex(group))
                if group:
                    rules.append(f"\\cmidrule(lr){{{start}-{start + span - 1}}}")
                start += span
            lines.append(" & ".join(heads) + " \\\\")
            lines.append(" ".join(rules))
        lines.append(" & ".join([_tex(self.stub)] + [_tex_head(c) for c in self.columns])
                     + " \\\\")
        lines.append("\\midrule")
        block = None
        for i, row in enumerate(self.rows):
            if row.block and row.block != block:
                if i:
                    lines.append("\\midrule")
                lines.append(f"\\multicolumn{{{width}}}{{l}}{{\\emph{{{_tex(row.block)}}}}} \\\\")
            block = row.block
            lines.append(" & ".join([_tex(row.label)] + [_tex(c) for c in row.cells]) + " \\\\")
        lines += ["\\bottomrule", "\\end{tabular}"]
        return "\n".join(lines) + "\n"


def _csv_value(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isnan(value):
            return ""
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return f"{value:.6f}"
    return str(value)


def _md_row(cells: Sequence[str]) -> str:
    return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"


_TEX = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
        "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}", "^": r"\^{}",
        "—": "---", "–": "--", "∞": r"$\infty$", "±": r"$\pm$"}
_TEX_HEADS = {"C_se/w": r"$C_{se}/w$", "C_shp/w": r"$C_{shp}/w$"}


def _tex(text: str) -> str:
    return "".join(_TEX.get(ch, ch) for ch in text)


def _tex_head(text: str) -> str:
    return _TEX_HEADS.get(text, _tex(text))


def _tex_comment(text: str) -> str:
    return text.replace("\n", " ")


def _num(value: float | None, digits: int) -> str:
    if value is None or math.isnan(value):
        return DASH
    if math.isinf(value):
        return "∞" if value > 0 else "-∞"
    return f"{value:.{digits}f}"


def _with_ci(value: float | None, lo: float, hi: float, digits: int) -> str:
    """'0.70 [0.40, 0.89]'; the interval is left out when undefined."""
    text = _num(value, digits)
    if value is None or math.isnan(value) or math.isnan(lo) or math.isnan(hi):
        return text
    return f"{text} [{_num(lo, digits)}, {_num(hi, digits)}]"


def _short(n: int, trials: int) -> str:
    return f" (n={n})" if n != trials else ""


# --- building the three tables ------------------------------------------------------------

def _win_stats(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    n = len(rows)
    wins = sum(is_win(r) for r in rows)
    lo, hi = wilson(wins, n)
    return {"n": n, "wins": wins, "timeouts": sum(r.get("outcome") == "timeout" for r in rows),
            "wr": wins / n if n else None, "wr_lo": lo, "wr_hi": hi}


def _per_win_stats(rows: Sequence[Mapping[str, Any]], keys: tuple[str, ...], prefix: str,
                   cell: Cell, resamples: int, seed: int) -> tuple[dict[str, Any], list[str]]:
    """Cost per won round and its bootstrap interval; trials without the metric are skipped."""
    used = [(metric(r, *keys), is_win(r)) for r in rows]
    kept = [(c, w) for c, w in used if c is not None]
    notes = []
    if len(kept) < len(used):
        notes.append(f"{cell.label()}: {len(used) - len(kept)} trials lack {keys[0]}")
    costs = [c for c, _ in kept]
    wins = [w for _, w in kept]
    value = per_win(costs, wins)
    lo, hi = bootstrap_per_win(costs, wins, resamples=resamples,
                               seed=cell_seed(seed, *cell, prefix))
    return {prefix: value, f"{prefix}_lo": lo, f"{prefix}_hi": hi}, notes


def _incomplete(cells: Mapping[Cell, Sequence[Any]], wanted: Iterable[Cell],
                trials: int) -> list[str]:
    short = [f"{c.label()} ({len(cells[c])}/{trials})" for c in wanted
             if len(cells[c]) != trials]
    if not short:
        return []
    return [f"fewer trials than the {trials} asked for: " + "; ".join(short)]


def _interaction(cells: Mapping[Cell, Sequence[Mapping[str, Any]]], trials: int) -> Table:
    rows, records, used = [], [], []
    for scenario, ratio in INTERACTION_RATIOS:
        texts = []
        for method, label in INTERACTION_METHODS:
            cell = Cell("interaction", scenario, method, "complete")
            used.append(cell)
            s = _win_stats(cells[cell])
            texts.append(f"{_with_ci(s['wr'], s['wr_lo'], s['wr_hi'], 2)} (n={s['n']})")
            records.append({"ratio": ratio, "scenario": scenario, "method": method,
                            "column": label, "trials": trials, **s})
        rows.append(TableRow(ratio, tuple(texts)))
    notes = ["win rate over trials (a timeout is not a win) [Wilson 95 % interval] (n trials)",
             *_incomplete(cells, used, trials)]
    return Table(
        name="interaction_win_rate", title="E1 interaction: winning rate", stub="ratio",
        groups=(("", len(INTERACTION_METHODS)),),
        columns=tuple(label for _, label in INTERACTION_METHODS), rows=tuple(rows),
        fields=("ratio", "scenario", "method", "column", "trials", "n", "wins", "timeouts",
                "wr", "wr_lo", "wr_hi"),
        records=tuple(records), notes=tuple(notes))


def _prediction(cells: Mapping[Cell, Sequence[Mapping[str, Any]]], trials: int, resamples: int,
                seed: int) -> Table:
    rows, records, used, notes = [], [], [], []
    blocks = (("without obstacles", PREDICTION_RATIOS), ("with obstacles", PREDICTION_OBSTACLES))
    for block, ratios in blocks:
        for scenario, ratio in ratios:
            texts = []
            for info in INFORMATION:
                cell = Cell("prediction", scenario, PREDICTION_METHOD, info)
                used.append(cell)
                group = cells[cell]
                s = _win_stats(group)
                energy, lack_e = _per_win_stats(group, ENERGY, "c_se_w", cell, resamples, seed)
                hp, lack_h = _per_win_stats(group, HP, "c_shp_w", cell, resamples, seed)
                notes += lack_e + lack_h
                texts += [_with_ci(s["wr"], s["wr_lo"], s["wr_hi"], 2) + _short(s["n"], trials),
                          _with_ci(energy["c_se_w"], energy["c_se_w_lo"], energy["c_se_w_hi"], 1),
                          _with_ci(hp["c_shp_w"], hp["c_shp_w_lo"], hp["c_shp_w_hi"], 1)]
                records.append({"block": block, "ratio": ratio, "scenario": scenario,
                                "method": PREDICTION_METHOD, "information": info,
                                "trials": trials, **s, **energy, **hp})
            rows.append(TableRow(ratio, tuple(texts), block))
    notes = [("WR: win rate [Wilson 95 %]; C_se/w, C_shp/w: system energy / HP cost (summed over "
              "explorers) averaged over all trials, divided by WR "
              f"[percentile bootstrap 95 % over trials, {resamples} resamples, seed {seed}; "
              "∞ = some resamples have no win]; — = no win"),
             "(n=k) marks a cell with fewer trials than asked for",
             *_incomplete(cells, used, trials), *notes]
    return Table(
        name="system_utility", title="E2 information prediction: system utility",
        stub="ratio", groups=tuple((info, 3) for info in INFORMATION),
        columns=("WR", "C_se/w", "C_shp/w") * len(INFORMATION), rows=tuple(rows),
        fields=("block", "ratio", "scenario", "method", "information", "trials", "n", "wins",
                "timeouts", "wr", "wr_lo", "wr_hi", "c_se_w", "c_se_w_lo", "c_se_w_hi",
                "c_shp_w", "c_shp_w_lo", "c_shp_w_hi"),
        records=tuple(records), notes=tuple(notes))


def _robotarium(cells: Mapping[Cell, Sequence[Mapping[str, Any]]], trials: int, resamples: int,
                seed: int) -> Table:
    rows, records, used, notes = [], [], [], []
    for scenario, label in ROBOTARIUM_SCENARIOS:
        wr_texts, lost_texts = [], []
        for method, _ in ROBOTARIUM_METHODS:
            cell = Cell("robotarium", scenario, method, None)
            used.append(cell)
            group = cells[cell]
            s = _win_stats(group)
            lost = [v for v in (metric(r, *LOST) for r in group) if v is not None]
            if len(lost) < len(group):
                notes.append(f"{cell.label()}: {len(group) - len(lost)} trials lack "
                             "explorers_lost")
            m, lo, hi = bootstrap_mean(lost, resamples=resamples,
                                       seed=cell_seed(seed, *cell, "lost"))
            wr_texts.append(_with_ci(s["wr"], s["wr_lo"], s["wr_hi"], 2) + _short(s["n"], trials))
            lost_texts.append(_with_ci(None if math.isnan(m) else m, lo, hi, 2))
            records.append({"ratio": label, "scenario": scenario, "method": method,
                            "trials": trials, **s, "lost_mean": m, "lost_lo": lo, "lost_hi": hi,
                            "lost_per_win": per_win(lost, [is_win(r) for r in group
                                                           if metric(r, *LOST) is not None])})
        rows.append(TableRow(label, tuple(wr_texts + lost_texts)))
    methods = tuple(label for _, label in ROBOTARIUM_METHODS)
    notes = ["win rate [Wilson 95 %]; lost explorers: mean per round (trial) [percentile "
             f"bootstrap 95 % over trials, {resamples} resamples, seed {seed}]",
             "(n=k) marks a cell with fewer trials than asked for",
             *_incomplete(cells, used, trials), *notes]
    return Table(
        name="robotarium", title="Robotarium", stub="scenario",
        groups=(("win rate", len(methods)), ("lost explorers per round", len(methods))),
        columns=methods + methods, rows=tuple(rows),
        fields=("ratio", "scenario", "method", "trials", "n", "wins", "timeouts", "wr", "wr_lo",
                "wr_hi", "lost_mean", "lost_lo", "lost_hi", "lost_per_win"),
        records=tuple(records), notes=tuple(notes))


def group_cells(rows: Iterable[Mapping[str, Any]], trials: int) -> dict[Cell, list[dict]]:
    """Rows per expected cell, as the tables use them (seed-sorted, deduplicated, in range)."""
    return _group(rows, trials).cells


def build_tables(rows: Iterable[Mapping[str, Any]], *, trials: int,
                 bootstrap: int = BOOTSTRAP, seed: int = BOOTSTRAP_SEED) -> dict[str, Table]:
    """The three tables of brief §7–8 from episode rows; empty cells print as "—".

    ``trials`` is what the sweep asked for: cells holding fewer show their n, and seeds at or
    beyond it are ignored (see :func:`missing_report`). ``bootstrap`` and ``seed`` fix the
    cost intervals, so equal rows always give equal tables.
    """
    cells = group_cells(rows, trials)
    tables = [_interaction(cells, trials), _prediction(cells, trials, bootstrap, seed),
              _robotarium(cells, trials, bootstrap, seed)]
    return {t.name: t for t in tables}


def write_tables(tables: Mapping[str, Table], out_dir: Path) -> list[Path]:
    """Each table as ``<name>.csv``, ``.md`` and ``.tex`` in ``out_dir``; the paths written."""
    out_dir = Path(out_dir)
    written = []
    for name in sorted(tables):
        table = tables[name]
        for suffix, text in ((".csv", table.to_csv()), (".md", table.to_markdown()),
                             (".tex", table.to_latex())):
            path = out_dir / f"{name}{suffix}"
            write_atomic(path, text.encode("utf-8"))
            written.append(path)
    return written


TABLE_OF = {"interaction": "interaction_win_rate", "prediction": "system_utility",
            "robotarium": "robotarium"}
"""The table each experiment's rows fill."""


@dataclass(frozen=True)
class OutputReport:
    """What :func:`write_outputs` did: the files written and what it left alone, and why."""

    written: tuple[Path, ...]
    rows: int
    left_out: int
    missing: tuple[str, ...]
    lines: tuple[str, ...]

    @property
    def nothing_written(self) -> bool:
        """True when no table or figure was written (the CLI exits 2 then)."""
        return not self.written


def _stderr(line: str) -> None:
    print(line, file=sys.stderr)


def write_outputs(runs: Path, out: Path, *, trials: int,
                  experiments: Sequence[str] | None = None, tables: bool = True,
                  figures: bool = True, expected_hashes: Mapping[str, str] | None = None,
                  echo: Callable[[str], None] = print,
                  warn: Callable[[str], None] = _stderr) -> OutputReport:
    """Read the paper's rows once and write the tables and/or figures of their experiments.

    Rows of experiment ``e`` are read from ``runs/e/`` for each of ``experiments`` (None: the
    paper's three; one without rows is reported missing). For each experiment with at least one
    trusted row it writes, into ``out``, its table as ``.csv``, ``.md`` and ``.tex`` (when
    ``tables``) and its figure as ``.png`` (when ``figures``), atomically, with the
    permissions the umask gives. ``warn`` gets one line per row file left out (unreadable,
    :func:`gutlab.results.row_problem`, a ``config_hash`` other than ``expected_hashes`` has
    for its path relative to ``runs``, a row under another experiment's folder), one per gap
    in the cells (missing, duplicate or out-of-range seeds; only with ``tables``) and one
    per experiment with no trusted row; ``echo`` gets the files written.

    It never writes a table or figure without rows, so an experiment missing from ``runs``
    leaves its committed files as they were, and it never touches the files of an
    experiment outside ``experiments``. Nothing written is said in the report
    (:attr:`OutputReport.nothing_written`) and in a last ``warn`` line.
    """
    if trials < 1:
        raise GutlabError(f"trials must be at least 1, got {trials}", key="--trials")
    for name in experiments or ():
        if name not in EXPERIMENTS:
            raise GutlabError(f"unknown experiment {name!r}", key="experiments",
                              suggestion=did_you_mean(name, EXPERIMENTS)
                              or f"one of {', '.join(EXPERIMENTS)}")
    runs, out = Path(runs), Path(out)
    wanted = tuple(experiments) if experiments is not None else EXPERIMENTS
    rows: list[dict[str, Any]] = []
    problems: list[str] = []
    for name in wanted:
        scan = scan_rows(runs, only=name, expected_hashes=expected_hashes)
        problems += scan.problems
        for row in scan.rows:
            why = table_problem(row)
            if why is None and experiment_of(row) != name:
                why = (f"a row of experiment {experiment_of(row)!r} under {name}/ "
                       f"({NOT_RERUN})")
            if why:
                problems.append(f"{row[PATH_COLUMN]}: {why}")
            else:
                rows.append(row)
    present = tuple(name for name in wanted if any(experiment_of(r) == name for r in rows))
    missing = tuple(name for name in wanted if name not in present)
    lines = [f"warning: {problem}" for problem in problems]
    if problems:
        lines.append(f"warning: {len(problems)} row file(s) left out of the cells (above)")
    lines += [f"warning: {name}: no trusted rows under {runs / name}; its table and figure "
              "are left as they were" for name in missing]
    if tables and present:
        lines += [f"missing: {line}" for line in missing_report(rows, trials, present)]
    for line in lines:
        warn(line)
    written: list[Path] = []
    if tables and present:
        built = build_tables(rows, trials=trials)
        paths = write_tables({TABLE_OF[name]: built[TABLE_OF[name]] for name in present}, out)
        echo(f"{len(rows)} rows -> " + ", ".join(str(p) for p in paths))
        written += paths
    if figures and present:
        from gutlab.figures import FIGURES, draw_figures

        paths = draw_figures(rows, out, trials=trials, experiments=present)
        for name in present:
            figure = FIGURES[name][0]
            if out / figure not in paths:
                line = f"warning: {name}: no rows its figure shows; {figure} is left as it was"
                warn(line)
                lines.append(line)
        if paths:
            echo("figures -> " + ", ".join(str(p) for p in paths))
        written += paths
    if not written:
        last = f"nothing written: no trusted rows of {', '.join(wanted)} under {runs}"
        warn(last)
        lines.append(last)
    return OutputReport(tuple(written), len(rows), len(problems), missing, tuple(lines))


__all__ = ["Cell", "OutputReport", "RowSet", "Table", "TableRow", "bootstrap_mean",
           "bootstrap_per_win", "build_tables", "expected_cells", "group_cells", "load_rows",
           "metric", "missing_report", "per_win", "table_problem", "wilson", "write_atomic",
           "write_outputs", "write_tables"]
