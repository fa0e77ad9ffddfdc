"""Writing an experiment's outputs: its rows read once, its declared tables and its figures.

:func:`write_outputs` is what ``gutlab tables``, ``gutlab figures`` and ``gutlab paper`` call.
It sits above :mod:`gutlab.tables` and :mod:`gutlab.figures` (figures draw from the tables'
cells), so neither of those imports the other's caller.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gutlab.errors import ConfigError, GutlabError, did_you_mean
from gutlab.figures import draw_figures
from gutlab.results import PATH_COLUMN, experiment_of, scan_rows
from gutlab.tables import (
    NOT_RERUN,
    OWN_FOLDERS,
    Preset,
    _presets,
    build_tables,
    missing_report,
    table_problem,
    write_tables,
)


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


def _undeclared(runs: Path, presets: Mapping[str, Preset]) -> list[str]:
    """One line per folder of ``runs`` holding rows that no preset declares tables for."""
    if not runs.is_dir():
        return []
    lines = []
    for folder in sorted(p for p in runs.iterdir() if p.is_dir()):
        preset = presets.get(folder.name)
        if folder.name in OWN_FOLDERS or (preset is not None and preset.tables):
            continue
        count = sum(1 for p in folder.rglob("result*.json") if p.is_file())
        if not count:
            continue
        where = (f"add tables: to {preset.source}" if preset is not None else
                 f"no preset is named {folder.name!r}; pass the config dir holding it")
        lines.append(f"warning: {folder.name}: {count} row file(s) under {folder} are in no "
                     f"table ({where})")
    return lines


def write_outputs(runs: Path, out: Path, *, trials: int,
                  experiments: Sequence[str] | None = None, tables: bool = True,
                  figures: bool = True, expected_hashes: Mapping[str, str] | None = None,
                  presets: Mapping[str, Preset] | None = None,
                  echo: Callable[[str], None] = print,
                  warn: Callable[[str], None] = _stderr) -> OutputReport:
    """Read the rows once and write the declared tables and/or figures of their experiments.

    ``presets`` (default: gutlab's own; the CLI passes :func:`load_presets` of its
    ``--config-dir`` dirs) declare the tables and figures. Rows of experiment ``e`` are read from
    ``runs/e/`` for each of ``experiments`` (None: every preset declaring tables, and a
    folder of rows no preset declares tables for is reported; one without rows is reported
    missing). For each experiment with at least one trusted row it writes, into ``out``, its
    tables as ``.csv``, ``.md`` and ``.tex`` (when ``tables``) and its declared figures with
    rows to show as ``.png`` (when ``figures``), atomically, with the permissions the umask
    gives. ``warn`` gets one line per row file left out (unreadable,
    :func:`gutlab.results.row_problem`, a ``config_hash`` other than ``expected_hashes`` has
    for its path relative to ``runs``, a row under another experiment's folder), one per gap
    in the cells (missing, duplicate or out-of-range seeds; only with ``tables``), one
    per experiment with no trusted row and, with ``figures``, one per experiment declaring no
    figures and per figure left undrawn for want of rows; ``echo`` gets the files written.

    It never writes a table or figure without rows, so an experiment missing from ``runs``
    leaves its committed files as they were, and it never touches the files of an
    experiment outside ``experiments``. Nothing written is said in the report
    (:attr:`OutputReport.nothing_written`) and in a last ``warn`` line.
    """
    if trials < 1:
        raise GutlabError(f"trials must be at least 1, got {trials}", key="--trials")
    presets = _presets(presets)
    declared = tuple(name for name, preset in presets.items() if preset.tables)
    for name in experiments or ():
        if name not in presets:
            raise GutlabError(f"unknown experiment {name!r}", key="experiments",
                              suggestion=did_you_mean(name, declared)
                              or f"one of {', '.join(declared)}")
        if not presets[name].tables:
            raise ConfigError(f"experiment {name!r} declares no tables", file=presets[name].source,
                              key="tables", suggestion="add a tables: list (see gutlab/tables.py)")
    runs, out = Path(runs), Path(out)
    wanted = tuple(experiments) if experiments is not None else declared
    rows: list[dict[str, Any]] = []
    problems: list[str] = []
    for name in wanted:
        scan = scan_rows(runs, only=name, expected_hashes=expected_hashes)
        problems += scan.problems
        for row in scan.rows:
            why = table_problem(row, presets)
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
    if experiments is None:
        lines += _undeclared(runs, presets)
    if tables and present:
        lines += [f"missing: {line}" for line in missing_report(rows, trials, present, presets)]
    for line in lines:
        warn(line)
    written: list[Path] = []
    if tables and present:
        built = build_tables(rows, trials=trials, presets=presets, experiments=present)
        paths = write_tables(built, out)
        echo(f"{len(rows)} rows -> " + ", ".join(str(p) for p in paths))
        written += paths
    if figures and present:
        paths = draw_figures(rows, out, trials=trials, experiments=present, presets=presets)
        for name in present:
            files = [f"{spec.file}.png" for spec in presets[name].figures]
            said = ([f"warning: {name}: declares no figures (add figures: to "
                     f"{presets[name].source})"] if not files else
                    [f"warning: {name}: no rows its figure shows; {file} is left as it was"
                     for file in files if out / file not in paths])
            for line in said:
                warn(line)
                lines.append(line)
        if paths:
            echo("figures -> " + ", ".join(str(p) for p in paths))
        written += paths
    if not written:
        last = (f"nothing written: no figure of {', '.join(present)} has rows to show" if present
                else f"nothing written: no trusted rows of {', '.join(wanted)} under {runs}")
        warn(last)
        lines.append(last)
    return OutputReport(tuple(written), len(rows), len(problems), missing, tuple(lines))
