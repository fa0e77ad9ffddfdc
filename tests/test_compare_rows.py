"""benchmarks/compare_rows.py compare: equal recordings pass, any difference fails with the
key and both values shown. Small hand-written recordings; no episode is run."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "compare_rows.py"


@pytest.fixture(scope="module")
def compare_rows():
    spec = importlib.util.spec_from_file_location("compare_rows", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


ROW_A = {"outcome": "win", "steps": 192, "system_hp_cost": 190.5, "won": True,
         "config_hash": "bba08c0ded774670", "nested": {"x": 1}}
ROW_B = {"outcome": "loss", "steps": 507, "energy_cost": 50.7, "won": False}


def _write(folder: Path, name: str, configurations: dict) -> Path:
    path = folder / name
    path.write_text(json.dumps({"format": 1, "gutlab": "/somewhere/gutlab/__init__.py",
                                "configurations": configurations}), encoding="utf-8")
    return path


def _recording(row_a: dict, row_b: dict) -> dict:
    return {"scenario=explore_25v25 method=gut_fc seed=0": {"overrides": [], "row": row_a},
            "scenario=robotarium_1v2 method=gut seed=0": {"overrides": [], "row": row_b}}


def test_identical_recordings_pass(compare_rows, tmp_path, capsys):
    before = _write(tmp_path, "before.json", _recording(ROW_A, ROW_B))
    after = _write(tmp_path, "after.json", _recording(dict(ROW_A), dict(ROW_B)))
    assert compare_rows.main(["compare", str(before), str(after)]) == 0
    out = capsys.readouterr().out
    assert "DIFFERENT" not in out
    assert "equal     scenario=robotarium_1v2 method=gut seed=0" in out
    assert "2 of 2 configurations identical" in out


def test_a_differing_value_fails_with_key_and_values(compare_rows, tmp_path, capsys):
    changed = {**ROW_A, "steps": 193, "nested": {"x": 2}}
    before = _write(tmp_path, "before.json", _recording(ROW_A, ROW_B))
    after = _write(tmp_path, "after.json", _recording(changed, ROW_B))
    assert compare_rows.main(["compare", str(before), str(after)]) == 1
    out = capsys.readouterr().out
    assert ("DIFFERENT scenario=explore_25v25 method=gut_fc seed=0: nested.x: 1 -> 2; "
            "steps: 192 -> 193") in out
    assert "equal     scenario=robotarium_1v2 method=gut seed=0" in out
    assert "1 of 2 configurations identical" in out


@pytest.mark.parametrize("after_row, shown", [
    ({**ROW_B, "energy_cost": 50.70000000000001}, "energy_cost: 50.7 -> 50.70000000000001"),
    ({**ROW_B, "steps": 507.0}, "steps: 507 -> 507.0"),
    ({k: v for k, v in ROW_B.items() if k != "won"}, "won: False -> <missing>"),
    ({**ROW_B, "extra": 0}, "extra: <missing> -> 0"),
])
def test_exact_comparison(compare_rows, tmp_path, capsys, after_row, shown):
    """One bit of a float, an int turned float, a key lost or gained: all differ."""
    before = _write(tmp_path, "before.json", _recording(ROW_A, ROW_B))
    after = _write(tmp_path, "after.json", _recording(ROW_A, after_row))
    assert compare_rows.main(["compare", str(before), str(after)]) == 1
    assert f"DIFFERENT scenario=robotarium_1v2 method=gut seed=0: {shown}" \
        in capsys.readouterr().out


def test_missing_or_failed_configuration_differs(compare_rows, tmp_path, capsys):
    full = _recording(ROW_A, ROW_B)
    before = _write(tmp_path, "before.json", full)
    fewer = _write(tmp_path, "fewer.json", {k: v for k, v in full.items() if "robotarium" not in k})
    assert compare_rows.main(["compare", str(before), str(fewer)]) == 1
    assert f"scenario=robotarium_1v2 method=gut seed=0: not in {fewer}" in capsys.readouterr().out
    broken = dict(full)
    broken["scenario=robotarium_1v2 method=gut seed=0"] = {"overrides": [], "error": "exit 2: x"}
    failed = _write(tmp_path, "failed.json", broken)
    assert compare_rows.main(["compare", str(failed), str(failed)]) == 1
    assert "no row (before: exit 2: x; after: exit 2: x)" in capsys.readouterr().out


def test_ignored_key(compare_rows, tmp_path, capsys):
    before = _write(tmp_path, "before.json", _recording(ROW_A, ROW_B))
    after = _write(tmp_path, "after.json", _recording({**ROW_A, "config_hash": "0"}, ROW_B))
    assert compare_rows.main(["compare", str(before), str(after),
                              "--ignore", "config_hash"]) == 0
    assert compare_rows.main(["compare", str(before), str(after)]) == 1
    capsys.readouterr()


def test_not_a_recording(compare_rows, tmp_path):
    path = tmp_path / "row.json"
    path.write_text(json.dumps(ROW_A), encoding="utf-8")
    with pytest.raises(SystemExit, match="is not a recording of format 1"):
        compare_rows.main(["compare", str(path), str(path)])
