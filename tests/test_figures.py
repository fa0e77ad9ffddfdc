"""The figure panels (brief §7–8): written, non-empty, deterministic, robust to gaps."""

from __future__ import annotations

import random

from gutlab import figures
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


def test_no_rows_write_no_figure_and_leave_existing_files_alone(tmp_path):
    committed = tmp_path / "robotarium_costs.png"
    committed.write_bytes(b"committed figure")
    assert draw_figures([], tmp_path, bootstrap=10) == []
    rows = [r for r in make_rows(trials=2) if r["experiment"] == "interaction"]
    assert [p.name for p in draw_figures(rows, tmp_path, bootstrap=10)] == NAMES[:1]
    assert committed.read_bytes() == b"committed figure"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([NAMES[0], NAMES[2]])


def test_figures_use_the_tables_cells(monkeypatch, tmp_path):
    # Cell robotarium_1v1 random holds seeds 0 and 1; the tables ignore a seed beyond the
    # trials asked for and a row with an impossible value, so the figure must ignore them too.
    base = {"experiment": "robotarium", "scenario": "robotarium_1v1", "method": "random",
            "outcome": "win", "explorers_lost": 0, "hp_cost": 0.0}
    rows = [{**base, "seed": 0, "time": 10.0, "energy_cost": 4.0},
            {**base, "seed": 1, "time": 20.0, "energy_cost": 6.0},
            {**base, "seed": 5, "time": 1000.0, "energy_cost": 900.0},       # out of range
            {**base, "seed": 2, "time": 3000.0, "energy_cost": 800.0,
             "explorers_lost": -5}]                                          # impossible
    drawn = {}
    monkeypatch.setattr(figures, "_save", lambda fig, path: drawn.setdefault(path.name, fig))
    draw_figures(rows, tmp_path, trials=3, bootstrap=20)
    energy, hp, time = drawn["robotarium_costs.png"].axes[:3]
    assert [bar.get_height() for bar in time.patches] == [15.0]    # (10 + 20) / 2
    assert [bar.get_height() for bar in energy.patches] == [5.0]   # (4 + 6) / 2, 1 explorer
    assert [bar.get_height() for bar in hp.patches] == [0.0]
