'''Tables declared in the experiment presets, built from the episode rows a sweep leaves.

A sweep writes one JSON object per episode (``result*.json``, see :mod:`gutlab.results`)
under ``runs/<experiment>/``. :func:`write_outputs` (what ``gutlab tables``, ``figures`` and
``paper`` run) reads the rows there are, says which are missing, duplicated, unreadable or
untrustworthy, and turns the rest, grouped per cell with pandas, into the tables the
experiment's preset declares, each written as CSV (numbers for scripts), Markdown (for a quick
look) and LaTeX (booktabs, for the paper). The paper's three tables (``interaction_win_rate``,
``system_utility``, ``robotarium``) are declarations in ``conf/experiment/`` like any other.

A preset (``experiment/<name>.yaml``, read by :func:`load_presets`) may hold a ``tables:``
list; each table is a mapping:

- ``file``: the file stem (``interaction_win_rate`` -> ``.csv``, ``.md``, ``.tex``);
  ``title``: the caption;
- ``rows``: ``key`` (a key of the result rows, e.g. ``scenario``), ``values`` (a mapping of
  each value to its label, in display order) or ``blocks`` (a list of ``label`` + ``values``,
  shown as row groups; a block's ``where`` fixes more keys for its rows, e.g. ``{speed_ratio:
  1.05}``, so rows can run over two keys: every block then fixes the same keys, and a value
  may repeat in another block), ``header`` (the label column's header, default the key) and
  ``field`` (the CSV column of the label, default the header, or ``<header>_label`` when
  that is a key's column);
- ``columns`` (optional): ``key`` and ``values`` as for rows, and ``field`` (a CSV column
  for the column label, default none);
- ``where`` (optional): keys every cell of the table holds fixed (``{method: gut_fc}``);
- ``assume`` (optional): the value a row without one of the table's keys is taken to hold
  (E1: ``{information: complete}``: an E1 row without ``information`` is a complete one);
- ``metrics``: a list, each with ``name`` (its CSV columns are ``<name>``, ``<name>_lo``,
  ``<name>_hi``; ``field`` renames the first), ``label`` (the header), ``latex`` (the header
  in LaTeX, default the escaped label), ``aggregate`` (``rate``: the share of trials whose
  ``keys`` value equals ``equals``, default ``outcome`` = ``win``; ``mean``: the mean of the
  first of ``keys`` a row has; ``count``, ``std`` (sample, ddof 1), ``minimum``, ``maximum`` and
  ``quantile`` with ``q`` (0.5: the median): that statistic of the same values, numpy's
  linear quantiles, which matplotlib's box plots draw), ``per_win`` (a mean divided by the
  win rate, i.e. total / wins), ``interval`` (``wilson`` for a rate, ``bootstrap`` for a
  mean, or ``none``), ``digits``, ``show_n`` (``always``, ``when_short``: when the cell
  holds fewer trials than asked for, or ``never``, the default) and ``hidden`` (in the CSV
  only);
- ``outer``: which header row is on top, ``metrics`` (default) or ``columns``; a top row
  with a single entry is left out;
- ``notes``: lines under the table (``{resamples}`` and ``{seed}`` are filled in);
- ``csv``: the CSV's columns, default: ``block`` (with blocks), the row label, the column
  label (with ``columns.field``), the table's keys, ``trials``, ``n``, ``wins``,
  ``timeouts`` and each metric's columns.

A preset may also hold a ``figures:`` list, drawn by :mod:`gutlab.figures` from the same
cells (so a figure shows only cells its preset's tables show, and fixes every key they group
by); each figure is a mapping:

- ``file``: the PNG stem; ``title``: the figure's title;
- ``groups``: ``key`` and ``values`` (value -> label, in order): the groups along the x axis;
- ``bars`` (optional): ``key`` and ``values`` as for groups: the bars of a group, one colour
  each, named in the legend; without it a group is one bar;
- ``where`` (optional): keys every bar holds fixed, as in a table;
- ``panels``: a list, each a bar chart of a mean with its percentile bootstrap interval (the
  tables' ``aggregate: mean`` with ``interval: bootstrap``), or with ``kind: box`` a box plot
  per bar of the same values (median, quartile box, 1.5 IQR whiskers, outliers as circles):
  ``label`` (the panel's title), ``keys`` (the row keys, first present wins), ``per_win``
  (divided by the win rate, as in a table), ``name`` (what seeds the bootstrap with the
  bar's values; default the label), ``divide_by`` (``key`` of the figure and a positive
  number per value it shows: each row's value is divided by its cell's number, e.g. the
  explorers of a scenario whose rows hold team totals) and ``undefined`` (why a row may have
  no value, shown under a panel that skipped rows; default ``no <first key>``).

A cell is the rows of one experiment sharing ``scenario``, ``method`` and every other key
its tables group by (rows, columns, where; a row's value of such a key is a name or a
number, compared as Python writes it: 1.05, 2 (so 2.0 is not 2); dotted keys read nested
values); every table of a preset must fix each of these
keys, so no table silently pools rows another table tells apart. Rows belong to a table by
their ``experiment`` key, never by scenario: E1 and E2 share scenarios.
A cell should hold the seeds ``0 .. trials-1``; :func:`missing_report` lists the gaps,
duplicates (the first row in a canonical order is kept) and seeds outside that range
(ignored), and the tables show n wherever a metric asks for it.

Statistics, chosen so that a re-run on the same rows gives byte-identical files:

- rates carry the Wilson score interval (scipy's ``binomtest(k, n).proportion_ci``), which
  stays inside [0, 1] and is sensible at 0/n and n/n, where the normal approximation
  collapses;
- a per-won-round cost is the mean cost over *all* trials divided by the win rate (the
  authors' result sheets), i.e. total cost / wins; it is undefined without a win and printed
  as "—". Its interval is a percentile bootstrap over trials (``bootstrap`` resamples, a
  generator seeded from ``seed``, the cell and the metric's name, so every cell is
  reproducible on its own); a resample without a win has an unbounded cost per win and
  counts as +inf, so a fragile win rate shows as an upper bound of ∞ rather than being hidden;
- means per round carry the same seeded percentile bootstrap, which keeps the bounds of a
  non-negative count inside its observed range (a t interval dips below 0).
'''

from __future__ import annotations

import csv
import functools
import io
import json
import math
import zlib
from collections.abc import Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from gutlab.errors import ConfigError, did_you_mean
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
"""The remedy of a row no declared table takes (see :func:`table_problem`)."""
EXPERIMENTS = ("interaction", "prediction", "robotarium")
"""The paper's experiments, in the order `gutlab paper` runs them and reports list them."""
CELL_KEYS = ("scenario", "method")
"""Keys every cell fixes: every finished row has them, and rows of two methods never pool."""
OWN_FOLDERS = ("run", "multirun")
"""Folders of ``runs/`` holding rows of no preset (single runs, ad-hoc sweeps): not reported."""

MAX_TABLES = 20
"""Most tables one preset declares; the paper's presets declare one each."""
MAX_TABLE_VALUES = 200
"""Most row (or column) values of a table; the paper's largest table has 6 rows."""
MAX_METRICS = 20
"""Most metrics of a table; the paper's largest has 3."""
MAX_DIGITS = 12
"""Most decimals a metric prints; the paper prints 1 or 2 (a float holds about 16)."""
MAX_TEXT = 1000
"""Longest title, label or note in characters; the paper's longest note has about 240."""
MAX_NOTES = 20
"""Most notes under a table; the paper's tables have 1 or 2."""
MAX_KEYS = 10
"""Most alternative row keys one metric reads (naming schemes differ by profile); the paper's
metrics read 2."""
MAX_CSV_COLUMNS = 200
"""Most CSV columns a table declares; the paper's widest CSV has 18."""
MAX_FIGURES = 20
"""Most figures one preset declares; the paper's presets declare one each."""
MAX_PANELS = 12
"""Most panels of a figure (each 4 inches wide, so 12 make a 7200-pixel-wide PNG); the
paper's figures have 3."""
MAX_FIGURE_BARS = 120
"""Most bars of one panel (groups times bars per group, each a bootstrap of its own); the
paper's largest panel has 12."""
METRIC_DEFAULTS = {"rate": (("outcome",), "win")}
"""What a rate counts unless told: trials whose ``outcome`` is ``win``."""


class Cell(NamedTuple):
    """One table cell's worth of episodes: every seed of it should be present.

    ``extra`` holds the (key, value) pairs of any key beyond scenario, method and
    information that the experiment's tables group by.
    """

    experiment: str
    scenario: str
    method: str
    information: str | None
    extra: tuple[tuple[str, str], ...] = ()

    def label(self) -> str:
        """How reports name the cell."""
        parts = [self.experiment, self.scenario, self.method]
        if self.information is not None:
            parts.append(self.information)
        return " ".join(parts + [f"{k}={v}" for k, v in self.extra])

    def names(self) -> tuple[object, ...]:
        """What seeds the cell's bootstrap (with the metric's name)."""
        return (self.experiment, self.scenario, self.method, self.information,
                *(f"{k}={v}" for k, v in self.extra))


# --- declarations -------------------------------------------------------------------------

@dataclass(frozen=True)
class Axis:
    """The rows or the columns of a table: a row key and its (value, label, block)s."""

    key: str
    header: str
    field: str | None
    values: tuple[tuple[str, str, str], ...]
    block_where: tuple[tuple[str, tuple[tuple[str, str], ...]], ...] = ()  # block -> keys

    @property
    def has_blocks(self) -> bool:
        """Whether the values sit in labelled groups."""
        return any(block for _, _, block in self.values)

    @property
    def block_keys(self) -> tuple[str, ...]:
        """The keys the blocks fix (each block the same ones)."""
        return tuple(k for k, _ in self.block_where[0][1]) if self.block_where else ()

    def fixed_by(self, block: str) -> dict[str, str]:
        """The keys a block fixes for its rows."""
        return dict(dict(self.block_where).get(block, ()))


@dataclass(frozen=True)
class Metric:
    """One quantity per cell: how it is aggregated, its interval and how it prints."""

    name: str
    label: str
    latex: str | None
    aggregate: str
    keys: tuple[str, ...]
    equals: str | int | bool | None
    per_win: bool
    interval: str
    digits: int
    show_n: str
    field: str
    hidden: bool
    q: float | None = None  # the quantile of ``aggregate: quantile``

    def fields(self) -> tuple[str, ...]:
        """Its CSV columns."""
        if self.interval == "none":
            return (self.field,)
        return (self.field, f"{self.name}_lo", f"{self.name}_hi")


@dataclass(frozen=True)
class TableSpec:
    """A table as a preset declares it (see the module docstring)."""

    file: str
    title: str
    rows: Axis
    columns: Axis | None
    where: tuple[tuple[str, str], ...]
    metrics: tuple[Metric, ...]
    outer: str
    notes: tuple[str, ...]
    csv: tuple[str, ...]
    assume: tuple[tuple[str, str], ...] = ()

    def keys(self) -> tuple[str, ...]:
        """The row keys the table fixes per cell."""
        keys = [self.rows.key, *self.rows.block_keys] + ([self.columns.key] if self.columns
                                                         else [])
        return tuple(keys + [k for k, _ in self.where])

    def column_values(self) -> tuple[tuple[str | None, str], ...]:
        """(value, label) per column value; one unnamed entry without columns."""
        if self.columns is None:
            return ((None, ""),)
        return tuple((value, label) for value, label, _ in self.columns.values)

    def fixed(self, row_value: str, column_value: str | None, block: str = "") -> dict[str, str]:
        """The key values of the cell at a row (of ``block``) and column value."""
        values = {self.rows.key: row_value, **self.rows.fixed_by(block), **dict(self.where)}
        if self.columns is not None and column_value is not None:
            values[self.columns.key] = column_value
        return values


@dataclass(frozen=True)
class Panel:
    """One panel of a figure: per bar, the mean of a row value with its bootstrap interval."""

    name: str
    """Seeds each bar's bootstrap with the bar's values, so a figure's whiskers stay put when
    only its label is reworded (E2's panels keep the short names they were drawn with)."""
    label: str
    keys: tuple[str, ...]
    per_win: bool
    divide_by: tuple[str, tuple[tuple[str, int | float], ...]] | None
    undefined: str
    kind: str = "bars"

    def divisor(self, fixed: Mapping[str, str]) -> int | float | None:
        """The number a cell's row values are divided by (None: no division)."""
        if self.divide_by is None:
            return None
        key, numbers = self.divide_by
        return dict(numbers)[fixed[key]]


@dataclass(frozen=True)
class FigureSpec:
    """A figure as a preset declares it (see the module docstring)."""

    file: str
    title: str
    groups: tuple[str, tuple[tuple[str, str], ...]]
    bars: tuple[str, tuple[tuple[str, str], ...]] | None
    where: tuple[tuple[str, str], ...]
    panels: tuple[Panel, ...]

    def keys(self) -> tuple[str, ...]:
        """The row keys the figure fixes per bar."""
        keys = [self.groups[0]] + ([self.bars[0]] if self.bars else [])
        return tuple(keys + [k for k, _ in self.where])

    def bar_values(self) -> tuple[tuple[str | None, str], ...]:
        """(value, label) per bar of a group; one unnamed entry without bars."""
        return ((None, ""),) if self.bars is None else self.bars[1]

    def fixed(self, group: str, bar: str | None) -> dict[str, str]:
        """The key values of the cell behind a bar."""
        values = {self.groups[0]: group, **dict(self.where)}
        if self.bars is not None and bar is not None:
            values[self.bars[0]] = bar
        return values


@dataclass(frozen=True)
class Preset:
    """An experiment preset as tables and figures read it: its name, file, declared tables
    and figures."""

    name: str
    source: str
    tables: tuple[TableSpec, ...]
    cell_keys: tuple[str, ...]
    assume: tuple[tuple[str, str], ...] = ()
    figures: tuple[FigureSpec, ...] = ()

    def cell(self, values: Mapping[str, str | None]) -> Cell:
        """The cell holding the given value of each of :attr:`cell_keys`."""
        information = values.get("information") if "information" in self.cell_keys else None
        extra = tuple((k, str(values[k])) for k in self.cell_keys
                      if k not in (*CELL_KEYS, "information"))
        return Cell(self.name, str(values["scenario"]), str(values["method"]), information,
                    extra)

    def cells(self) -> list[Cell]:
        """Every cell its tables show, in table order (also what a full sweep must run)."""
        cells: dict[Cell, None] = {}
        for spec in self.tables:
            for value, _, block in spec.rows.values:
                for column, _ in spec.column_values():
                    cells[self.cell(spec.fixed(value, column, block))] = None
        return list(cells)


class _At:
    """A place in a preset file, for one-line errors naming the file and key."""

    def __init__(self, file: str, key: str = "") -> None:
        self.file, self.key = file, key

    def __getitem__(self, sub: str | int) -> _At:
        if isinstance(sub, int):
            return _At(self.file, f"{self.key}[{sub}]")
        return _At(self.file, f"{self.key}.{sub}" if self.key else sub)

    def error(self, message: str, suggestion: str | None = None) -> ConfigError:
        return ConfigError(message, file=self.file, key=self.key or None, suggestion=suggestion)


def _mapping(value: Any, at: _At, allowed: Sequence[str], required: Sequence[str] = (),
             example: str = "") -> dict[str, Any]:
    if not isinstance(value, dict):
        raise at.error(f"expected a mapping, got {_shown(value)}", example or None)
    for key in value:
        if not isinstance(key, str) or key not in allowed:
            raise at[str(key)].error(f"unknown key {str(key)!r}",
                                     did_you_mean(str(key), allowed)
                                     or f"expected {', '.join(allowed)}")
    for key in required:
        if key not in value:
            raise at.error(f"missing key {key!r}", example or None)
    return value


def _text(value: Any, at: _At) -> str:
    if not isinstance(value, str):
        hint = ("quote it: YAML reads 20:30 as a number" if isinstance(value, int | float)
                and not isinstance(value, bool) else None)
        raise at.error(f"expected a text, got {_shown(value)}", hint)
    if len(value) > MAX_TEXT:
        raise at.error(f"longer than {MAX_TEXT} characters", "shorten it")
    return value


def _name(value: Any, at: _At) -> str:
    from gutlab.config_guard import NAME

    if not isinstance(value, str) or not NAME.match(value):
        raise at.error(f"{_shown(value)} is not a plain name",
                       "letters, digits, _ . - (e.g. interaction_win_rate)")
    return value


def _key_value(value: Any, at: _At) -> str:
    """A value a row key can hold in a cell: a name or a number, as text (Python's repr)."""
    if isinstance(value, str) and value:
        return value
    if _is_key_number(value):
        return str(value)
    raise at.error(f"{_shown(value)} is not a value a cell can hold",
                   "a name or a finite number")


def _is_key_number(value: Any) -> bool:
    """A whole or finite decimal number (not a boolean): a cell key value written as text."""
    return (isinstance(value, int | float) and not isinstance(value, bool)
            and math.isfinite(value))


def _choice(value: Any, at: _At, choices: Sequence[str], what: str) -> str:
    if value not in choices:
        raise at.error(f"unknown {what} {_shown(value)}", did_you_mean(str(value), choices)
                       or f"one of {', '.join(choices)}")
    return value


def _count(value: Any, at: _At, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise at.error(f"{_shown(value)} is not a whole number from {low} to {high}")
    return value


def _list(value: Any, at: _At, limit: int, example: str) -> list[Any]:
    if not isinstance(value, list) or not value:
        raise at.error(f"expected a non-empty list, got {_shown(value)}", example)
    if len(value) > limit:
        raise at.error(f"{len(value)} entries, more than the limit of {limit}")
    return value


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _values(value: Any, at: _At, block: str, seen: set[str]) -> list[tuple[str, str, str]]:
    if not isinstance(value, dict) or not value:
        raise at.error(f"expected a mapping of values to labels, got {_shown(value)}",
                       "values: {explore_25v25: 25e vs 25a}")
    out = []
    for raw, label in value.items():
        name = _key_value(raw, at)
        if name in seen:
            raise at[name].error(f"value {name!r} appears twice", "list each value once")
        seen.add(name)
        out.append((name, _text(label, at[name]), block))
    return out


def _axis(value: Any, at: _At, *, is_rows: bool) -> Axis:
    allowed = ["key", "header", "field", "values"] + (["blocks"] if is_rows else [])
    example = "{key: scenario, values: {explore_25v25: 25e vs 25a}}"
    spec = _mapping(value, at, allowed, ("key",), example)
    key = _text(spec["key"], at["key"])
    if not key:
        raise at["key"].error("the key is empty", example)
    seen: set[str] = set()
    if ("values" in spec) == ("blocks" in spec):
        raise at.error("give either values or blocks" if is_rows else "missing key 'values'",
                       example)
    block_where: list[tuple[str, tuple[tuple[str, str], ...]]] = []
    if "values" in spec:
        values = _values(spec["values"], at["values"], "", seen)
    else:
        values = []
        labels: set[str] = set()
        for i, item in enumerate(_list(spec["blocks"], at["blocks"], MAX_TABLE_VALUES,
                                       "blocks: [{label: with obstacles, values: {...}}]")):
            here = at["blocks"][i]
            block = _mapping(item, here, ("label", "values", "where"), ("label", "values"))
            label = _text(block["label"], here["label"])
            if not label:
                raise here["label"].error("a block needs a label")
            if label in labels:
                raise here["label"].error(f"block {label!r} appears twice",
                                          "give each block its own label")
            labels.add(label)
            fixed = _block_where(block.get("where"), here["where"], key)
            if i and fixed and [k for k, _ in fixed] != [k for k, _ in block_where[0][1]]:
                raise here["where"].error("every block must fix the same keys, in order",
                                          f"where: {{{', '.join(k for k, _ in block_where[0][1])}"
                                          ": ...}")
            if i and bool(fixed) != bool(block_where):
                raise here["where"].error("either every block has a where or none",
                                          "add where to each block")
            if fixed:
                block_where.append((label, fixed))
                seen = set()  # a value may repeat in a block that fixes other keys
            values += _values(block["values"], here["values"], label, seen)
    if len(values) > MAX_TABLE_VALUES:
        raise at.error(f"{len(values)} values, more than the limit of {MAX_TABLE_VALUES}")
    header = _text(spec.get("header", key), at["header"])
    label_field = spec.get("field", header if is_rows else None)
    return Axis(key, header, None if label_field is None else _text(label_field, at["field"]),
                tuple(values), tuple(block_where))


def _block_where(value: Any, at: _At, axis_key: str) -> tuple[tuple[str, str], ...]:
    """The keys one block of rows fixes (none when absent)."""
    if value is None:
        return ()
    if not isinstance(value, dict) or not value:
        raise at.error(f"expected a mapping of keys to values, got {_shown(value)}",
                       "where: {speed_ratio: 1.05}")
    fixed = []
    for k, v in value.items():
        name = _text(k, at)
        if name == axis_key or not name:
            raise at[str(k)].error(f"{name!r} is the rows' own key", "fix another key")
        fixed.append((name, _key_value(v, at[name])))
    return tuple(fixed)


SUMMARIES = ("count", "std", "minimum", "maximum", "quantile")
"""Descriptive statistics a metric may show of a cell's values (a box plot's numbers)."""
INTERVAL_OF = {"rate": ("wilson", "none"), "mean": ("bootstrap", "none"),
               **{name: ("none",) for name in SUMMARIES}}
"""Intervals each aggregate may carry: Wilson for rates, bootstrap for means."""
SHOW_N = ("never", "when_short", "always")
"""When a metric's text ends in (n=k): never, when the cell holds fewer trials than asked
for, or always."""
METRIC_KEYS = ("name", "label", "latex", "aggregate", "keys", "equals", "per_win", "interval",
               "digits", "show_n", "field", "hidden", "q")


def _metric(value: Any, at: _At) -> Metric:
    spec = _mapping(value, at, METRIC_KEYS, ("name", "aggregate"),
                    "{name: wr, label: win rate, aggregate: rate, interval: wilson}")
    name = _name(spec["name"], at["name"])
    aggregate = _choice(spec["aggregate"], at["aggregate"], tuple(INTERVAL_OF), "aggregate")
    default_keys, default_equals = METRIC_DEFAULTS.get(aggregate, ((), None))
    if "keys" not in spec and not default_keys:
        raise at.error("missing key 'keys' (the row keys to average, first present wins)",
                       "keys: [system_energy_cost, energy_cost]")
    raw_keys = spec.get("keys", list(default_keys))
    raw_keys = [raw_keys] if isinstance(raw_keys, str) else raw_keys
    keys = tuple(_text(k, at["keys"][i]) for i, k in
                 enumerate(_list(raw_keys, at["keys"], MAX_KEYS, "keys: [hp_cost]")))
    if "equals" in spec and aggregate != "rate":
        raise at["equals"].error("only a rate counts rows equal to a value",
                                 "remove equals, or use aggregate: rate")
    equals = spec.get("equals", default_equals) if aggregate == "rate" else None
    if aggregate == "rate" and not isinstance(equals, str | int):
        raise at["equals"].error(f"{_shown(equals)} is not a text, number or boolean",
                                 'equals: win')
    per_win = spec.get("per_win", False)
    if not isinstance(per_win, bool):
        raise at["per_win"].error(f"{_shown(per_win)} is not true or false")
    if per_win and aggregate != "mean":
        raise at["per_win"].error("only a mean can be divided by the win rate",
                                  "use aggregate: mean")
    interval = _choice(spec.get("interval", "none"), at["interval"],
                       ("wilson", "bootstrap", "none"), "interval")
    if interval not in INTERVAL_OF[aggregate]:
        raise at["interval"].error(f"a {aggregate} has no {interval} interval",
                                   f"use interval: {INTERVAL_OF[aggregate][0]}")
    hidden = spec.get("hidden", False)
    if not isinstance(hidden, bool):
        raise at["hidden"].error(f"{_shown(hidden)} is not true or false")
    q = spec.get("q")
    if (aggregate == "quantile") != ("q" in spec):
        raise at["q"].error("q goes with aggregate: quantile, and only there",
                            "{aggregate: quantile, q: 0.5}")
    if q is not None and (isinstance(q, bool) or not isinstance(q, int | float)
                          or not 0 <= q <= 1):
        raise at["q"].error(f"{_shown(q)} is not a number from 0 to 1", "q: 0.25")
    label = _text(spec.get("label", name), at["label"])
    latex = None if "latex" not in spec else _text(spec["latex"], at["latex"])
    return Metric(q=None if q is None else float(q), name=name, label=label, latex=latex,
                  aggregate=aggregate, keys=keys,
                  equals=equals, per_win=per_win, interval=interval,
                  digits=_count(spec.get("digits", 2), at["digits"], 0, MAX_DIGITS),
                  show_n=_choice(spec.get("show_n", "never"), at["show_n"], SHOW_N, "show_n"),
                  field=_name(spec.get("field", name), at["field"]), hidden=hidden)


ORDER = (*CELL_KEYS, "information")
"""How a table's keys are ordered in its CSV: scenario, method, information, then the rest."""
TABLE_KEYS = ("file", "title", "rows", "columns", "where", "assume", "metrics", "outer", "notes",
              "csv")
CELL_FIELDS = ("trials", "n", "wins", "timeouts")
"""CSV columns every record has: the trials asked for, those found, wins and timeouts."""


def _table(value: Any, at: _At) -> TableSpec:
    spec = _mapping(value, at, TABLE_KEYS, ("file", "rows", "metrics"),
                    "{file: my_table, rows: {...}, metrics: [...]}")
    rows = _axis(spec["rows"], at["rows"], is_rows=True)
    columns = None if spec.get("columns") is None else _axis(spec["columns"], at["columns"],
                                                              is_rows=False)
    where = []
    if spec.get("where") is not None:
        if not isinstance(spec["where"], dict):
            raise at["where"].error(f"expected a mapping of keys to values, got "
                                    f"{_shown(spec['where'])}", "where: {method: gut_fc}")
        where = [(_text(k, at["where"]), _key_value(v, at["where"][str(k)]))
                 for k, v in spec["where"].items()]
    keys = ([rows.key, *rows.block_keys] + ([columns.key] if columns else [])
            + [k for k, _ in where])
    assume = []
    if spec.get("assume") is not None:
        if not isinstance(spec["assume"], dict):
            raise at["assume"].error(f"expected a mapping of keys to values, got "
                                     f"{_shown(spec['assume'])}", "assume: {information: complete}")
        for k, v in spec["assume"].items():
            if k not in keys:
                raise at["assume"][str(k)].error(f"{str(k)!r} is not a key of the table",
                                                 did_you_mean(str(k), keys)
                                                 or f"one of {', '.join(keys)}")
            assume.append((k, _key_value(v, at["assume"][k])))
    canonical = sorted(keys, key=lambda k: (ORDER.index(k) if k in ORDER else len(ORDER),
                                            keys.index(k)))
    for i, key in enumerate(keys):
        if key in keys[:i]:
            raise at.error(f"key {key!r} is used twice (rows, columns, where)",
                           "each key has one role in a table")
    metrics = tuple(_metric(m, at["metrics"][i]) for i, m in
                    enumerate(_list(spec["metrics"], at["metrics"], MAX_METRICS,
                                    "metrics: [{name: wr, aggregate: rate}]")))
    shown = [m for m in metrics if not m.hidden]
    if not shown:
        raise at["metrics"].error("every metric is hidden", "show at least one")
    names = [f for m in metrics for f in m.fields()]
    for i, name in enumerate(names):
        if name in names[:i] or name in CELL_FIELDS:
            raise at["metrics"].error(f"CSV column {name!r} appears twice",
                                      "give each metric its own name")
    notes = () if spec.get("notes") is None else tuple(
        _text(n, at["notes"][i]) for i, n in enumerate(_list(spec["notes"], at["notes"],
                                                             MAX_NOTES, "notes: [...]")))
    if rows.field in keys and "field" not in spec["rows"]:
        rows = replace(rows, field=f"{rows.field}_label")  # the key's column keeps its name
    labels = [("rows.field", rows.field)] + ([("columns.field", columns.field)]
                                             if columns and columns.field else [])
    for place, name in labels:
        if name in (*keys, *CELL_FIELDS, *names, "block"):
            raise at[place].error(f"CSV column {name!r} is taken by a key or metric",
                                  f"field: {name}_label")
    if len(labels) == 2 and labels[0][1] == labels[1][1]:
        raise at["columns.field"].error(f"CSV column {labels[1][1]!r} is the rows' too",
                                        "give each its own field")
    available = ((["block"] if rows.has_blocks else []) + [rows.field]
                 + ([columns.field] if columns and columns.field else []) + canonical
                 + list(CELL_FIELDS) + names)
    if spec.get("csv") is None:
        chosen: tuple[str, ...] = tuple(available)
    else:
        chosen = tuple(_choice(c, at["csv"][i], available, "CSV column")
                       for i, c in enumerate(_list(spec["csv"], at["csv"], MAX_CSV_COLUMNS,
                                                   "csv: [ratio, n, wr]")))
    return TableSpec(file=_name(spec["file"], at["file"]),
                     title=_text(spec.get("title", spec["file"]), at["title"]), rows=rows,
                     columns=columns, where=tuple(where), metrics=metrics,
                     outer=_choice(spec.get("outer", "metrics"), at["outer"],
                                   ("metrics", "columns"), "outer"),
                     notes=notes, csv=chosen, assume=tuple(assume))


PANEL_KEYS = ("name", "label", "kind", "keys", "aggregate", "interval", "per_win",
              "divide_by", "undefined")
PANEL_KINDS = ("bars", "box")
"""How a panel draws its values: bars of the mean with a bootstrap interval, or box plots."""
FIGURE_KEYS = ("file", "title", "groups", "bars", "where", "panels")


def _figure_axis(value: Any, at: _At) -> tuple[str, tuple[tuple[str, str], ...]]:
    """The groups or bars of a figure: a row key and its (value, label)s, in order."""
    example = "{key: scenario, values: {explore_25v25: 25e vs 25a}}"
    spec = _mapping(value, at, ("key", "values"), ("key", "values"), example)
    key = _text(spec["key"], at["key"])
    if not key:
        raise at["key"].error("the key is empty", example)
    values = _values(spec["values"], at["values"], "", set())
    return key, tuple((name, label) for name, label, _ in values)


def _divide_by(value: Any, at: _At, shown: Mapping[str, Sequence[str]]
               ) -> tuple[str, tuple[tuple[str, int | float], ...]]:
    """A key the figure fixes and a positive number for each value of it the figure shows."""
    example = "{key: scenario, values: {robotarium_4v3: 4}}"
    spec = _mapping(value, at, ("key", "values"), ("key", "values"), example)
    key = _text(spec["key"], at["key"])
    if key not in shown:
        raise at["key"].error(f"{key!r} is not a key the figure fixes",
                              did_you_mean(key, shown) or f"one of {', '.join(shown)}")
    numbers = spec["values"]
    if not isinstance(numbers, dict):
        raise at["values"].error(f"expected a mapping of values to numbers, got "
                                 f"{_shown(numbers)}", example)
    out = {}
    for raw, number in numbers.items():
        name = _key_value(raw, at["values"])
        if name not in shown[key]:
            raise at["values"][name].error(f"the figure shows no {key} {name!r}",
                                           did_you_mean(name, shown[key])
                                           or f"one of {', '.join(shown[key])}")
        if (isinstance(number, bool) or not isinstance(number, int | float)
                or not math.isfinite(number) or number <= 0):
            raise at["values"][name].error(f"{_shown(number)} is not a positive number")
        out[name] = number
    for name in shown[key]:
        if name not in out:
            raise at["values"].error(f"no number for {key} {name!r}", f"add {name}: <number>")
    return key, tuple((name, out[name]) for name in shown[key])


def _panel(value: Any, at: _At, shown: Mapping[str, Sequence[str]]) -> Panel:
    spec = _mapping(value, at, PANEL_KEYS, ("keys",),
                    "{label: HP cost, keys: [system_hp_cost, hp_cost]}")
    raw_keys = [spec["keys"]] if isinstance(spec["keys"], str) else spec["keys"]
    keys = tuple(_text(k, at["keys"][i]) for i, k in
                 enumerate(_list(raw_keys, at["keys"], MAX_KEYS, "keys: [hp_cost]")))
    _choice(spec.get("aggregate", "mean"), at["aggregate"], ("mean",), "aggregate of a figure")
    _choice(spec.get("interval", "bootstrap"), at["interval"], ("bootstrap",),
            "interval of a figure")
    if "name" not in spec and "label" not in spec:
        raise at.error("missing key 'label' (the panel's title)", "label: HP cost")
    name = _name(spec["name"], at["name"]) if "name" in spec else None
    label = _text(spec.get("label", name), at["label"])
    per_win = spec.get("per_win", False)
    if not isinstance(per_win, bool):
        raise at["per_win"].error(f"{_shown(per_win)} is not true or false")
    kind = _choice(spec.get("kind", "bars"), at["kind"], PANEL_KINDS, "panel kind")
    if kind == "box" and per_win:
        raise at["per_win"].error("a box plot shows the trials' values, not a ratio per win",
                                  "remove per_win, or use kind: bars")
    divide_by = (None if spec.get("divide_by") is None
                 else _divide_by(spec["divide_by"], at["divide_by"], shown))
    return Panel(name=label if name is None else name, label=label, keys=keys,
                 per_win=per_win, divide_by=divide_by,
                 undefined=_text(spec.get("undefined", f"no {keys[0]}"), at["undefined"]),
                 kind=kind)


def _figure(value: Any, at: _At) -> FigureSpec:
    spec = _mapping(value, at, FIGURE_KEYS, ("file", "groups", "panels"),
                    "{file: my_figure, groups: {...}, panels: [...]}")
    groups = _figure_axis(spec["groups"], at["groups"])
    bars = None if spec.get("bars") is None else _figure_axis(spec["bars"], at["bars"])
    count = len(groups[1]) * (1 if bars is None else len(bars[1]))
    if count > MAX_FIGURE_BARS:
        raise at.error(f"{count} bars per panel (groups x bars), more than the limit of "
                       f"{MAX_FIGURE_BARS}", "split it into several figures")
    where = []
    if spec.get("where") is not None:
        if not isinstance(spec["where"], dict):
            raise at["where"].error(f"expected a mapping of keys to values, got "
                                    f"{_shown(spec['where'])}", "where: {method: gut_fc}")
        where = [(_text(k, at["where"]), _key_value(v, at["where"][str(k)]))
                 for k, v in spec["where"].items()]
    shown = {groups[0]: [v for v, _ in groups[1]]}
    if bars is not None:
        if bars[0] in shown:
            raise at.error(f"key {bars[0]!r} is used twice (groups, bars, where)",
                           "each key has one role in a figure")
        shown[bars[0]] = [v for v, _ in bars[1]]
    for key, fixed in where:
        if key in shown:
            raise at.error(f"key {key!r} is used twice (groups, bars, where)",
                           "each key has one role in a figure")
        shown[key] = [fixed]
    panels = tuple(_panel(p, at["panels"][i], shown) for i, p in
                   enumerate(_list(spec["panels"], at["panels"], MAX_PANELS,
                                   "panels: [{label: HP cost, keys: [hp_cost]}]")))
    return FigureSpec(file=_name(spec["file"], at["file"]),
                      title=_text(spec.get("title", spec["file"]), at["title"]),
                      groups=groups, bars=bars, where=tuple(where), panels=panels)


def _check_figures(preset: Preset, at: _At) -> None:
    """Each figure shows cells of the tables only (it draws from their cells): it fixes
    exactly the keys they group by, and each of its bars is a cell some table shows."""
    if preset.figures and not preset.tables:
        raise at["figures"].error("a figure draws from its preset's table cells, and this "
                                  "preset declares no tables", "add a tables: list")
    files = [f.file for f in preset.figures]
    cells = set(preset.cells())
    for i, figure in enumerate(preset.figures):
        here = at["figures"][i]
        if figure.file in files[:i]:
            raise here["file"].error(f"file {figure.file!r} is used twice",
                                     "give each figure its own file")
        for key in figure.keys():
            if key not in preset.cell_keys:
                raise here.error(f"the tables do not group by {key!r}, so its values are "
                                 "not told apart in their cells",
                                 did_you_mean(key, preset.cell_keys)
                                 or f"one of {', '.join(preset.cell_keys)}")
        for key in preset.cell_keys:
            if key not in figure.keys():
                raise here.error(f"the figure does not fix {key!r} (the tables group by it)",
                                 f"add it to groups, bars or where: {{{key}: ...}}")
        for group, _ in figure.groups[1]:
            for bar, _ in figure.bar_values():
                cell = preset.cell(figure.fixed(group, bar))
                if cell not in cells:
                    raise here.error(f"no table shows the cell {cell.label()}",
                                     "a figure shows cells its preset's tables show")


PRESET_KEYS = ("name", "trials", "axes", "path", "tables", "figures")
"""A preset's keys (the sweeper reads name, trials, axes, path; the tables, tables and
figures)."""


def parse_preset(data: Any, source: str) -> Preset:
    """A preset's mapping, checked; every problem is one ConfigError naming ``source``."""
    at = _At(source)
    if isinstance(data, dict) and "defaults" in data:
        raise at["defaults"].error("a preset read for its tables cannot use defaults",
                                   "write its keys out in the file")
    spec = _mapping(data, at, PRESET_KEYS, ("name",), "name: mine")
    name = _name(spec["name"], at["name"])
    raw = spec.get("tables")
    tables = () if raw is None else tuple(
        _table(t, at["tables"][i]) for i, t in enumerate(_list(raw, at["tables"], MAX_TABLES,
                                                               "tables: [{file: ...}]")))
    files = [t.file for t in tables]
    for i, file in enumerate(files):
        if file in files[:i]:
            raise at["tables"][i]["file"].error(f"file {file!r} is used twice",
                                                "give each table its own file")
    used = [k for t in tables for k in t.keys()]
    cell_keys = tuple(dict.fromkeys([*CELL_KEYS, *(["information"] if "information" in used
                                                    else []), *used]))
    for i, table in enumerate(tables):
        for key in cell_keys:
            if key not in table.keys():
                other = next((j for j, t in enumerate(tables) if key in t.keys()), None)
                why = (f"tables[{other}] groups by it" if other is not None
                       else "every cell is one scenario and one method")
                raise at["tables"][i].error(f"the table does not fix {key!r} ({why})",
                                            f"add it to rows, columns or where: {{{key}: ...}}")
    assumed: dict[str, str] = {}
    for i, table in enumerate(tables):
        for key, value in table.assume:
            if assumed.setdefault(key, value) != value:
                raise at["tables"][i]["assume"][key].error(
                    f"another table assumes {assumed[key]!r}", "assume one value per key")
    raw = spec.get("figures")
    figures = () if raw is None else tuple(
        _figure(f, at["figures"][i]) for i, f in enumerate(_list(raw, at["figures"], MAX_FIGURES,
                                                                 "figures: [{file: ...}]")))
    preset = Preset(name, source, tables, cell_keys if tables else CELL_KEYS,
                    tuple(assumed.items()), figures)
    _check_figures(preset, at)
    return preset


def load_presets(config_dirs: Sequence[Path] = ()) -> dict[str, Preset]:
    """Every preset of gutlab's ``conf/experiment/`` and of ``config_dirs``, by name.

    Each file is checked as data (:func:`gutlab.config_guard.check_config_file`), then read
    with :func:`gutlab.config_guard.read_yaml` and :func:`parse_preset`. Two presets of one
    name, or two tables of one file stem, are a ConfigError: which one wins would be a
    guess. The paper's
    experiments come first, in :data:`EXPERIMENTS` order, then the others by name.
    """
    from gutlab.config_guard import check_config_file, read_yaml
    from gutlab.paths import config_dir

    builtin = config_dir()
    files: dict[Path, str] = {}
    for root in (builtin, *(Path(d) for d in config_dirs)):
        for path in sorted((root / "experiment").glob("*.yaml")):
            shown = (f"experiment/{path.name}" if root == builtin else str(path))
            files.setdefault(path.resolve(), shown)
    presets: dict[str, Preset] = {}
    owner: dict[str, str] = {}
    for path, shown in files.items():
        data = read_yaml(check_config_file(path, group="experiment"), file=shown)
        preset = parse_preset(data, shown)
        if preset.name in presets:
            raise ConfigError(f"experiment {preset.name!r} is declared in "
                              f"{presets[preset.name].source} too", file=shown, key="name",
                              suggestion="give each preset its own name")
        for i, table in enumerate(preset.tables):
            if table.file in owner:
                raise ConfigError(f"table file {table.file!r} is declared in "
                                  f"{owner[table.file]} too", file=shown,
                                  key=f"tables[{i}].file",
                                  suggestion="give each table its own file")
            owner[table.file] = shown
        for i, figure in enumerate(preset.figures):
            if f"{figure.file}.png" in owner:
                raise ConfigError(f"figure file {figure.file!r} is declared in "
                                  f"{owner[f'{figure.file}.png']} too", file=shown,
                                  key=f"figures[{i}].file",
                                  suggestion="give each figure its own file")
            owner[f"{figure.file}.png"] = shown
        presets[preset.name] = preset
    order = [n for n in EXPERIMENTS if n in presets] + sorted(set(presets) - set(EXPERIMENTS))
    return {name: presets[name] for name in order}


def known_experiments(config_dirs: Sequence[Path] = ()) -> tuple[str, ...]:
    """Names of the presets that declare tables: the paper's first, then the others by name."""
    return tuple(n for n, p in load_presets(config_dirs).items() if p.tables)


@functools.lru_cache(maxsize=1)
def builtin_presets() -> Mapping[str, Preset]:
    """gutlab's own presets (read once per process): what tables and figures default to."""
    from types import MappingProxyType

    return MappingProxyType(load_presets(()))


def _presets(presets: Mapping[str, Preset] | None) -> Mapping[str, Preset]:
    return builtin_presets() if presets is None else presets


def expected_cells(presets: Mapping[str, Preset] | None = None) -> list[Cell]:
    """Every cell the presets' tables need, in table order (also what a full sweep must run)."""
    return [cell for preset in _presets(presets).values() for cell in preset.cells()]


# --- reading rows -------------------------------------------------------------------------

@dataclass(frozen=True)
class RowSet:
    """The rows found under a directory and the files that could not be used, with why.

    ``rows`` are in path order; each carries ``path``, its file relative to the root, so
    reports can name the file behind a duplicate. ``problems`` are one line per bad file.
    """

    rows: list[dict[str, Any]]
    problems: list[str] = field(default_factory=list)


def load_rows(root: Path, presets: Mapping[str, Preset] | None = None) -> RowSet:
    """Every trusted ``result*.json`` under ``root`` that a table can use, and the rest.

    The rows as plain dicts, after the tables' own checks (:func:`table_problem`); the CLI
    goes through :func:`gutlab.outputs.write_outputs`, and one's own analysis through
    :func:`gutlab.results.load_rows`, which gives a DataFrame.
    """
    root = Path(root)
    if not root.is_dir():
        return RowSet([], [f"{root}: no such directory"])
    scan = scan_rows(root)
    rows, problems = [], list(scan.problems)
    for row in scan.rows:
        why = table_problem(row, presets)
        if why:
            problems.append(f"{row[PATH_COLUMN]}: {why}")
        else:
            rows.append(row)
    return RowSet(rows, sorted(problems))


def _lookup(row: Mapping[str, Any], key: str) -> Any:
    """``row[key]``, or for a dotted key the value nested under it (``timing.wall_seconds``)."""
    if key in row or "." not in key:
        return row.get(key)
    value: Any = row
    for part in key.split("."):
        if not isinstance(value, Mapping) or part not in value:
            return None
        value = value[part]
    return value


def _row_value(row: Mapping[str, Any], key: str, preset: Preset) -> str | None:
    """A row's value of a cell key as text (absent: what the preset assumes, else None);
    ValueError when it is no name."""
    value = _lookup(row, key)
    if value is None:
        return dict(preset.assume).get(key)
    if isinstance(value, str) and value:
        return value
    if _is_key_number(value):
        return str(value)
    raise ValueError(f"{key} is {_shown(value)}, not a name or finite number")


def table_problem(row: Mapping[str, Any],
                  presets: Mapping[str, Preset] | None = None) -> str | None:
    """Why a row cannot enter a declared table, or None when it can.

    :func:`gutlab.results.row_problem` first (a rerun fixes those); then what no rerun of
    the sweeps changes: a row of no experiment, of an experiment no preset declares tables
    for, or without a key its experiment's tables group rows by.
    """
    why = row_problem(row)
    if why:
        return why
    presets = _presets(presets)
    experiment = experiment_of(row)
    if experiment is None:
        return ("missing key 'experiment' (a single `gutlab run`, in no table; "
                f"{NOT_RERUN})")
    preset = presets.get(experiment)
    if preset is None:
        known = tuple(n for n, p in presets.items() if p.tables)
        return f"unknown experiment {experiment!r} (expected one of {known}; {NOT_RERUN})"
    if not preset.tables:
        return (f"experiment {experiment!r} declares no tables (add tables: to "
                f"{preset.source}; {NOT_RERUN})")
    for key in preset.cell_keys:
        try:
            value = _row_value(row, key, preset)
        except ValueError as error:
            return f"{error} ({NOT_RERUN})"
        if value is None:
            return (f"a {experiment} row needs {key!r} (its tables group rows by it; "
                    f"{NOT_RERUN})")
    return None


def cell_of(row: Mapping[str, Any], presets: Mapping[str, Preset] | None = None) -> Cell:
    """The cell of a valid row (see :func:`table_problem`)."""
    preset = _presets(presets)[experiment_of(row) or ""]
    return preset.cell({key: _row_value(row, key, preset) for key in preset.cell_keys})


@dataclass
class _Grouped:
    cells: dict[Cell, list[dict[str, Any]]]
    lines: list[str]


def _group(rows: Iterable[Mapping[str, Any]], trials: int,
           experiments: Collection[str] | None = None,
           presets: Mapping[str, Preset] | None = None) -> _Grouped:
    """Rows per expected cell (seed-sorted, deduplicated, in range) and a report of the rest.

    Only the cells of ``experiments`` (None: every preset's) are expected. The rows' frame
    (:func:`gutlab.results.rows_frame`, as :func:`gutlab.results.load_rows` gives it) is
    sorted in a canonical order (seed, path, content), so duplicates resolve the same way
    whatever order the rows came in, and grouped by cell with pandas; each cell then holds
    the rows themselves, not their frame records, so no value changes type on the way.
    """
    if trials < 1:
        raise ValueError(f"trials must be at least 1, got {trials}")
    presets = _presets(presets)
    if experiments is None:
        experiments = tuple(presets)
    lines: list[str] = []
    valid = []
    for row in rows:
        why = table_problem(row, presets)
        if why:
            lines.append(f"invalid row {_where(row)}: {why}")
        else:
            valid.append(dict(row))
    frame = rows_frame(valid)
    cells_of = [cell_of(row, presets) for row in valid]
    ids = {cell: i for i, cell in enumerate(dict.fromkeys(cells_of))}
    frame["_cell"] = [ids[cell] for cell in cells_of]
    frame["_row"] = range(len(valid))
    frame["_where"] = [_where(row) for row in valid]
    frame["_order"] = [json.dumps(row, sort_keys=True, default=str) for row in valid]
    if not valid:
        frame["seed"] = []
    frame = frame.sort_values(["seed", "_where", "_order"], kind="stable")
    by_id = {i: cell for cell, i in ids.items()}
    groups = {by_id[i]: group for i, group in frame.groupby("_cell", sort=False)}
    cells: dict[Cell, list[dict[str, Any]]] = {}
    for cell in expected_cells({n: presets[n] for n in presets if n in experiments}):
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
                   experiments: Collection[str] | None = None,
                   presets: Mapping[str, Preset] | None = None) -> list[str]:
    """One line per gap: missing seeds, duplicates, out-of-range seeds, invalid or stray rows.

    Empty when every expected cell of ``experiments`` (None: every preset's) holds exactly
    the seeds ``0 .. trials-1``. Unreadable files never become rows; they are in
    :attr:`RowSet.problems`.
    """
    return _group(rows, trials, experiments, presets).lines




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
    """The first of ``keys`` present and not null, as a float (naming schemes differ by profile).

    A dotted key reads a nested value (``timing.wall_seconds``)."""
    for key in keys:
        value = _lookup(row, key)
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
    tex_heads: tuple[tuple[str, str], ...] = ()
    """LaTeX for column headers that need more than escaping (label, LaTeX)."""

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
        heads = dict(self.tex_heads)
        lines.append(" & ".join([_tex(self.stub)] + [heads.get(c, _tex(c)) for c in self.columns])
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


def _tex(text: str) -> str:
    return "".join(_TEX.get(ch, ch) for ch in text)


def _tex_comment(text: str) -> str:
    """One comment line: every character that ends a line (TeX ends one at \\r too) is a
    space, so a preset's title cannot leave the comment."""
    return " ".join(text.splitlines())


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



# --- building the declared tables ---------------------------------------------------------

def _cell_stats(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The trials found in a cell, its wins and timeouts (a timeout is not a win)."""
    return {"n": len(rows), "wins": sum(is_win(r) for r in rows),
            "timeouts": sum(r.get("outcome") == "timeout" for r in rows)}


def _measure(m: Metric, cell: Cell, rows: Sequence[Mapping[str, Any]], resamples: int,
             seed: int) -> tuple[dict[str, Any], str, list[str]]:
    """A metric of one cell: its CSV fields, its text, and a note on trials lacking it."""
    if m.aggregate == "rate":
        values = [next((v for v in (_lookup(r, k) for k in m.keys) if v is not None), None)
                  for r in rows]
        kept = [v for v in values if v is not None]
        hits = sum(_matches(v, m.equals) for v in kept)
        value = hits / len(kept) if kept else None
        lo, hi = wilson(hits, len(kept)) if m.interval == "wilson" else (math.nan, math.nan)
    elif m.aggregate in SUMMARIES:
        kept = [v for v in (metric(r, *m.keys) for r in rows) if v is not None]
        value = _summary(m, np.asarray(kept, dtype=float))
        lo = hi = math.nan
        fields = {m.field: value}
        if m.aggregate == "count":
            return fields, str(int(value)), []
    elif m.per_win:
        pairs = [(metric(r, *m.keys), is_win(r)) for r in rows]
        kept = [(c, w) for c, w in pairs if c is not None]
        costs, wins = [c for c, _ in kept], [w for _, w in kept]
        value = per_win(costs, wins)
        lo, hi = (bootstrap_per_win(costs, wins, resamples=resamples,
                                    seed=cell_seed(seed, *cell.names(), m.name))
                  if m.interval == "bootstrap" else (math.nan, math.nan))
    else:
        kept = [v for v in (metric(r, *m.keys) for r in rows) if v is not None]
        if m.interval == "bootstrap":
            mean, lo, hi = bootstrap_mean(kept, resamples=resamples,
                                          seed=cell_seed(seed, *cell.names(), m.name))
        else:
            mean = float(np.mean(kept)) if kept else math.nan
            lo = hi = math.nan
        value = None if math.isnan(mean) else mean
        fields = {m.field: mean}
    if m.aggregate == "rate" or m.per_win:
        fields = {m.field: value}
    if m.interval != "none":
        fields.update({f"{m.name}_lo": lo, f"{m.name}_hi": hi})
    notes = ([f"{cell.label()}: {len(rows) - len(kept)} trials lack {m.keys[0]}"]
             if len(kept) < len(rows) else [])
    return fields, _with_ci(value, lo, hi, m.digits), notes


def _summary(m: Metric, values: np.ndarray) -> float | int | None:
    """A descriptive statistic of a cell's values (None where undefined)."""
    if m.aggregate == "count":
        return int(values.size)
    if values.size < (2 if m.aggregate == "std" else 1):
        return None
    if m.aggregate == "std":
        return float(np.std(values, ddof=1))
    if m.aggregate == "quantile":
        return float(np.quantile(values, m.q))
    return float(values.min() if m.aggregate == "minimum" else values.max())


def _matches(value: Any, wanted: Any) -> bool:
    """A row's value is the one a rate counts: booleans only equal booleans, else as text."""
    if isinstance(value, bool) or isinstance(wanted, bool):
        return value is wanted
    return str(value) == str(wanted)


def _n_suffix(m: Metric, n: int, trials: int) -> str:
    if m.show_n == "always":
        return f" (n={n})"
    return _short(n, trials) if m.show_n == "when_short" else ""


def _incomplete(cells: Mapping[Cell, Sequence[Any]], wanted: Iterable[Cell],
                trials: int) -> list[str]:
    short = [f"{c.label()} ({len(cells[c])}/{trials})" for c in wanted
             if len(cells[c]) != trials]
    if not short:
        return []
    return [f"fewer trials than the {trials} asked for: " + "; ".join(short)]


def build_table(spec: TableSpec, preset: Preset,
                cells: Mapping[Cell, Sequence[Mapping[str, Any]]], trials: int,
                resamples: int, seed: int) -> Table:
    """One declared table from the cells :func:`group_cells` makes (see the module docstring)."""
    shown = [m for m in spec.metrics if not m.hidden]
    columns = spec.column_values()
    rows, records, used, lacking = [], [], [], []
    for value, label, block in spec.rows.values:
        texts: list[list[str]] = []
        for column, column_label in columns:
            fixed = spec.fixed(value, column, block)
            cell = preset.cell(fixed)
            used.append(cell)
            group = cells[cell]
            stats = _cell_stats(group)
            record: dict[str, Any] = {"block": block, spec.rows.field: label}
            if spec.columns is not None and spec.columns.field:
                record[spec.columns.field] = column_label
            record.update({**fixed, "trials": trials, **stats})
            per_metric = []
            for m in spec.metrics:
                fields, text, notes = _measure(m, cell, group, resamples, seed)
                record.update(fields)
                lacking += notes
                if not m.hidden:
                    per_metric.append(text + _n_suffix(m, stats["n"], trials))
            texts.append(per_metric)
            records.append(record)
        if spec.outer == "columns":
            ordered = [t for per_metric in texts for t in per_metric]
        else:
            ordered = [texts[c][k] for k in range(len(shown)) for c in range(len(columns))]
        rows.append(TableRow(label, tuple(ordered), block))
    metric_labels = tuple(m.label for m in shown)
    if spec.columns is None:
        groups, heads = (("", len(shown)),), metric_labels
    elif spec.outer == "columns":
        groups = (tuple((c, len(shown)) for _, c in columns) if len(columns) > 1
                  else (("", len(shown)),))
        heads = metric_labels * len(columns)
    else:
        groups = (tuple((m, len(columns)) for m in metric_labels) if len(shown) > 1
                  else (("", len(columns)),))
        heads = tuple(c for _, c in columns) * len(shown)
    notes = [note.replace("{resamples}", str(resamples)).replace("{seed}", str(seed))
             for note in spec.notes]
    notes += _incomplete(cells, used, trials) + list(dict.fromkeys(lacking))
    return Table(name=spec.file, title=spec.title, stub=spec.rows.header, groups=groups,
                 columns=heads, rows=tuple(rows), fields=spec.csv, records=tuple(records),
                 notes=tuple(notes),
                 tex_heads=tuple((m.label, m.latex) for m in shown if m.latex is not None))


def group_cells(rows: Iterable[Mapping[str, Any]], trials: int,
                presets: Mapping[str, Preset] | None = None) -> dict[Cell, list[dict]]:
    """Rows per expected cell, as the tables use them (seed-sorted, deduplicated, in range)."""
    return _group(rows, trials, presets=presets).cells


def build_tables(rows: Iterable[Mapping[str, Any]], *, trials: int,
                 bootstrap: int = BOOTSTRAP, seed: int = BOOTSTRAP_SEED,
                 presets: Mapping[str, Preset] | None = None,
                 experiments: Collection[str] | None = None) -> dict[str, Table]:
    """Every table the presets of ``experiments`` (None: all) declare, by file stem.

    ``presets`` defaults to gutlab's own (:func:`load_presets`). ``trials`` is what the
    sweep asked for: cells holding fewer show their n, and seeds at or beyond it are ignored
    (see :func:`missing_report`). ``bootstrap`` and ``seed`` fix the intervals, so equal rows
    always give equal tables; empty cells print as "—".
    """
    presets = _presets(presets)
    cells = group_cells(rows, trials, presets)
    return {spec.file: build_table(spec, preset, cells, trials, bootstrap, seed)
            for name, preset in presets.items()
            if experiments is None or name in experiments for spec in preset.tables}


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


__all__ = ["EXPERIMENTS", "Cell", "FigureSpec", "Panel", "Preset", "RowSet", "Table", "TableRow",
           "TableSpec", "bootstrap_mean", "bootstrap_per_win", "build_table", "build_tables",
           "builtin_presets", "expected_cells", "group_cells", "known_experiments",
           "load_presets", "load_rows", "metric", "missing_report", "parse_preset", "per_win",
           "table_problem", "wilson", "write_atomic", "write_tables"]
