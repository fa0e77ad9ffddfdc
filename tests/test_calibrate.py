"""gutlab calibrate's choice rule and outputs, on made-up counts (no episodes run here)."""

from __future__ import annotations

import csv

from gutlab import calibrate


def test_the_value_closest_to_half_inside_the_target_is_chosen():
    counts = {10.0: {"win": 18, "stalemate": 2}, 30.0: {"win": 11, "loss": 9},
              40.0: {"win": 9, "stalemate": 11}, 60.0: {"win": 4, "stalemate": 16}}
    # 30 -> 0.55 and 40 -> 0.45 are equally close to one half: the smaller value (the easier
    # world) is chosen
    assert calibrate.choose(counts) == 30.0
    counts[40.0] = {"win": 10, "loss": 10}
    assert calibrate.choose(counts) == 40.0  # exactly one half
    counts[30.0] = {"win": 10, "loss": 10}
    assert calibrate.choose(counts) == 30.0  # exactly one half
    assert calibrate.choose({10.0: {"win": 20}, 80.0: {"win": 1, "loss": 19}}) is None


def test_calibration_files_are_written(tmp_path):
    counts = {20.0: {"win": 16, "stalemate": 4}, 40.0: {"win": 9, "stalemate": 11}}
    written = calibrate.write(counts, 40.0, tmp_path)
    assert sorted(p.name for p in written) == ["calibration.csv", "calibration.md",
                                               "calibration.png"]
    rows = list(csv.DictReader((tmp_path / "calibration.csv").open()))
    assert [(r["treasure.guard_radius"], r["win_rate"], r["chosen"]) for r in rows] == [
        ("20", "0.800", ""), ("40", "0.450", "yes")]
    assert "**(chosen)**" in (tmp_path / "calibration.md").read_text()
    assert (tmp_path / "calibration.png").read_bytes()[:4] == b"\x89PNG"
