"""Result rows on disk: written with the umask's permissions, checked, read into pandas."""

from __future__ import annotations

import json
import math
import os
import stat
import subprocess
import sys
from pathlib import Path

import pytest

import gutlab
from gutlab import results

ROW = {"experiment": "interaction", "scenario": "explore_25v25", "method": "gut_fc", "seed": 0,
       "outcome": "win", "won": True, "steps": 120, "system_energy_cost": 310.5,
       "system_hp_cost": 42.0, "explorers_lost": 1, "aliens_killed": 3,
       "hp_cost_per_alien_killed": 14.0, "explorers_lost_per_alien_killed": None,
       "config_hash": "0123456789abcdef", "gutlab_version": gutlab.__version__,
       "timing": {"wall_seconds": 1.25}}


@pytest.mark.parametrize(("umask", "mode"), [(0o022, 0o644), (0o002, 0o664), (0o077, 0o600)])
def test_written_files_get_the_umask_permissions(tmp_path, umask, mode):
    target = tmp_path / "out" / "table.csv"
    target.parent.mkdir()
    target.write_text("old\n")
    os.chmod(target, 0o600)  # a rewrite must not keep (or make) a private file
    saved = os.umask(umask)
    try:
        results.write_atomic(target, b"new\n")
        results.write_row(tmp_path / "out" / "result.json", dict(ROW))
    finally:
        os.umask(saved)
    assert target.read_bytes() == b"new\n"
    for path in (target, tmp_path / "out" / "result.json"):
        assert stat.S_IMODE(path.stat().st_mode) == mode, path.name
    assert sorted(p.name for p in target.parent.iterdir()) == ["result.json", "table.csv"]


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    target = tmp_path / "table.md"
    target.write_text("committed\n")

    def refuse(source, destination):
        raise OSError("disk full")

    monkeypatch.setattr(results.os, "replace", refuse)
    with pytest.raises(OSError, match="disk full"):
        results.write_atomic(target, b"half")
    assert target.read_text() == "committed\n"
    assert [p.name for p in tmp_path.iterdir()] == ["table.md"]


@pytest.mark.parametrize(("change", "fragment"), [
    ({"explorers_lost": "abc"}, "explorers_lost is 'abc', not a count"),
    ({"explorers_lost": -5}, "explorers_lost is -5, not a count"),
    ({"explorers_lost": True}, "explorers_lost is True, not a count"),
    ({"explorers_lost": 1.5}, "explorers_lost is 1.5, not a count"),
    ({"system_hp_cost": math.nan}, "system_hp_cost is nan, not a finite number"),
    ({"system_energy_cost": math.inf}, "system_energy_cost is inf, not a finite number"),
    ({"system_energy_cost": -3.0}, "system_energy_cost is -3.0, not a finite number >= 0"),
    ({"hp_cost_per_alien_killed": False}, "hp_cost_per_alien_killed is False"),
    ({"seed": "0"}, "seed is '0', not a count"),
    ({"outcome": "draw"}, "unknown outcome 'draw'"),
    ({"won": False}, "won is False but outcome is 'win'"),
    ({"scenario": 25}, "scenario is 25, not a string"),
    ({"gutlab_version": "0.0.1"}, "made by gutlab '0.0.1'"),
])
def test_row_problem_names_the_key_and_says_run_again(change, fragment):
    why = results.row_problem({**ROW, **change})
    assert why is not None and fragment in why, why
    assert why.endswith(")") and results.RERUN in why


def test_a_row_without_outcome_is_an_unfinished_job():
    row = {k: v for k, v in ROW.items() if k != "outcome"}
    assert results.row_problem(row) == ("missing key 'outcome' (an unfinished job: "
                                         "run its job again)")


def test_a_sound_row_has_no_problem():
    assert results.row_problem(ROW) is None
    assert results.row_problem({**ROW, "experiment": None}) is None  # a single `gutlab run`
    without = {k: v for k, v in ROW.items() if k != "gutlab_version"}
    assert results.row_problem(without) is None  # rows made in memory


def write(root: Path, relative: str, row: object) -> None:
    path = root / relative
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(row) if not isinstance(row, str) else row)


def test_load_rows_is_a_frame_of_the_trusted_rows(tmp_path):
    write(tmp_path, "interaction/a/seed0/result.json", ROW)
    write(tmp_path, "interaction/a/seed1/result.json", {**ROW, "seed": 1, "outcome": "loss",
                                                        "won": False, "timing": {}})
    write(tmp_path, "interaction/a/seed2/result.json", {**ROW, "seed": 2,
                                                        "explorers_lost": "abc"})
    write(tmp_path, "interaction/a/seed3/result.json", '{"seed": 3, "outco')
    with pytest.warns(UserWarning, match="2 row file"):
        frame = results.load_rows(tmp_path)
    assert list(frame["path"]) == ["interaction/a/seed0/result.json",
                                   "interaction/a/seed1/result.json"]
    assert list(frame["seed"]) == [0, 1]
    assert frame["timing.wall_seconds"].iloc[0] == 1.25
    assert math.isnan(frame["timing.wall_seconds"].iloc[1])
    assert "timing" not in frame.columns
    problems = frame.attrs["problems"]
    assert problems[0].startswith("interaction/a/seed2/result.json: explorers_lost is 'abc'")
    assert problems[1].startswith("interaction/a/seed3/result.json: unreadable")
    assert frame.groupby("method")["system_hp_cost"].mean()["gut_fc"] == 42.0


def test_load_rows_of_a_missing_directory_says_so(tmp_path):
    with pytest.raises(FileNotFoundError, match="no such directory"):
        results.load_rows(tmp_path / "nowhere")


def test_scan_checks_the_config_hash_by_path(tmp_path):
    write(tmp_path, "robotarium/x/seed0/result.json", ROW)
    write(tmp_path, "robotarium/x/seed1/result.json", {**ROW, "seed": 1})
    scan = results.scan_rows(tmp_path, expected_hashes={
        "robotarium/x/seed0/result.json": "0123456789abcdef",
        "robotarium/x/seed1/result.json": "fedcba9876543210"})
    assert [r["seed"] for r in scan.rows] == [0]
    assert scan.left_out == 1
    assert scan.problems[0].startswith("robotarium/x/seed1/result.json: config_hash "
                                       "'0123456789abcdef' is not its config's "
                                       "'fedcba9876543210'")


def test_an_oversized_file_is_reported_not_parsed(tmp_path):
    write(tmp_path, "result.json", " " * (results.ROW_BYTES_LIMIT + 1) + "{}")
    scan = results.scan_rows(tmp_path)
    assert scan.rows == [] and "more than a row's limit" in scan.problems[0]


def test_importing_results_does_not_import_pandas():
    code = "import sys, gutlab.results; print('pandas' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True, env={**os.environ, "PYTHONPATH": str(
                              Path(gutlab.__file__).resolve().parent.parent)})
    assert done.stdout.strip() == "False"


def test_a_row_cannot_name_its_own_path(tmp_path):
    write(tmp_path, "a/result.json", {**ROW, "path": "b/result.json"})
    scan = results.scan_rows(tmp_path)
    assert scan.rows == []
    assert scan.problems == ["a/result.json: key 'path' is reserved for the row's file "
                             "(run its job again)"]


def test_rows_with_numbers_past_any_float_or_digit_limit_are_left_out(tmp_path):
    from gutlab.results import scan_rows

    base = {"experiment": "robotarium", "scenario": "robotarium_1v1", "method": "gut",
            "seed": 0, "outcome": "win"}
    for name, text in (("huge_float", '"system_hp_cost": 1' + "0" * 400),
                       ("huge_digits", '"steps": 9' + "9" * 5000)):
        folder = tmp_path / name
        folder.mkdir()
        body = json.dumps(base)[:-1] + ", " + text + "}"
        (folder / "result.json").write_text(body)
    scan = scan_rows(tmp_path)
    assert scan.rows == []
    assert len(scan.problems) == 2
    assert all(len(p) < 300 for p in scan.problems)
