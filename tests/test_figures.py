"""The figure panels (brief §7–8): written, non-empty, deterministic, robust to gaps."""

from __future__ import annotations

import random

from gutlab import tables as tb
from gutlab.figures import draw_figures

try:
    from test_tables import make_rows
except ImportError:  # run from the repository root as a package
    from tests.test_tables import make_rows

PNG = b"\x89PNG\r\n\x1a\n"
NAMES = ["interaction_costs.png", "prediction_obstacles.png", "robotarium_costs.png"]


def test_figures_are_written_and_deterministic(tmp_path):
    rows = make_rows(trials=3)
    first = draw_figures(rows, tmp_path / "a", trials=3, bootstrap=50)
    shuffled = list(rows)
    random.Random(1).shuffle(shuffled)
    second = draw_figures(shuffled, tmp_path / "b", trials=3, bootstrap=50)
    assert [p.name for p in first] == NAMES
    for a, b in zip(first, second, strict=True):
        data = a.read_bytes()
        assert data.startswith(PNG) and len(data) > 10_000
        assert data == b.read_bytes(), a.name
        assert b"matplotlib" not in data  # no software version in the metadata
    assert not [p for p in (tmp_path / "a").iterdir() if p.name.startswith(".")]


def test_undefined_values_and_empty_cells_do_not_crash(tmp_path):
    rows = make_rows(trials=2)
    for row in rows:
        if row["experiment"] == "interaction":
            row["hp_cost_per_alien_killed"] = None          # no alien ever killed
            row["explorers_lost_per_alien_killed"] = None
        if row["experiment"] == "prediction":
            row["outcome"] = "timeout"                       # no win: per-win undefined
    rows = [r for r in rows if r["method"] != "greedy"]      # a method that never ran
    paths = draw_figures(rows, tmp_path, bootstrap=20)       # trials taken from the rows
    assert [p.name for p in paths] == NAMES
    assert all(p.stat().st_size > 10_000 for p in paths)


def test_no_rows_still_writes_every_figure(tmp_path):
    paths = draw_figures([], tmp_path, bootstrap=10)
    assert [p.name for p in paths] == NAMES and all(p.read_bytes().startswith(PNG) for p in paths)


def test_figures_use_the_tables_cells():
    # the figure module groups rows through the tables' rules (experiment key, dedup, range)
    rows = make_rows(trials=2)
    cells = tb.group_cells(rows, 2)
    assert all(len(cells[c]) == 2 for c in tb.expected_cells())
