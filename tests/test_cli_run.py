"""`gutlab run` as a user runs it: rows, determinism, sweeps that resume, launchers agree."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

SMALL = ["scenario=explore_25v25", "method=gut_fc", "scenario.explorers.count=4",
         "scenario.aliens.count=4", "scenario.max_steps=60"]


def gutlab(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    result = subprocess.run([sys.executable, "-m", "gutlab", *args], capture_output=True,
                            text=True, cwd=cwd, timeout=300)
    return result


def rows(folder: Path) -> dict[str, dict]:
    found = {}
    for path in sorted(folder.rglob("result*.json")):
        row = json.loads(path.read_text())
        row.pop("timing")
        found[str(path.relative_to(folder))] = row
    return found


def test_run_writes_a_row_and_is_deterministic(tmp_path):
    for name, seed in (("a", 0), ("b", 0), ("c", 1)):
        result = gutlab("run", *SMALL, f"seed={seed}", f"hydra.run.dir={tmp_path / name}",
                        cwd=tmp_path)
        assert result.returncode == 0, result.stderr
        assert "outcome=" in result.stdout
    a, b, c = (rows(tmp_path / n)["result.json"] for n in "abc")
    assert a == b
    assert a != c and c["seed"] == 1
    for key in ("outcome", "steps", "system_energy_cost", "system_hp_cost", "explorers_lost",
                "aliens_killed", "config_hash", "gutlab_version", "scenario", "method"):
        assert key in a
    raw = json.loads((tmp_path / "a" / "result.json").read_text())
    assert set(raw["timing"]) == {"wall_seconds"}


def test_rows_name_the_method_and_game_files_and_the_ablation_plays_the_brief(tmp_path):
    found = {}
    for method in ("gut_fc", "gut_fc_brief"):
        result = gutlab("run", "scenario=explore_25v25", f"method={method}",
                        "scenario.max_steps=300", f"hydra.run.dir={tmp_path / method}",
                        cwd=tmp_path)
        assert result.returncode == 0, result.stderr
        found[method] = rows(tmp_path / method)["result.json"]
    assert {m: (r["method"], r["game"]) for m, r in found.items()} == {
        "gut_fc": ("gut_fc", "explore_fitted"), "gut_fc_brief": ("gut_fc_brief", "explore")}
    # the fitted tree attacks this encounter, the brief's defends (results/fit/explore/)
    postures = {m: {path.split(">")[0] for path in r["decision_mix"]} for m, r in found.items()}
    assert postures == {"gut_fc": {"attack"}, "gut_fc_brief": {"defend"}}


def test_trials_run_consecutive_seeds(tmp_path):
    result = gutlab("run", *SMALL, "seed=3", "trials=2", f"hydra.run.dir={tmp_path}",
                    cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    found = rows(tmp_path)
    assert sorted(found) == ["result_seed3.json", "result_seed4.json"]
    assert [r["seed"] for r in found.values()] == [3, 4]


def sweep(folder: Path, *extra: str) -> subprocess.CompletedProcess:
    return gutlab("run", "-m", "experiment=interaction", "trials=2", *SMALL,
                  f"hydra.sweep.dir={folder}", *extra, cwd=folder.parent)


def test_sweep_resumes_without_recomputing_and_reruns_changed_configs(tmp_path):
    folder = tmp_path / "sweep"
    first = sweep(folder)
    assert first.returncode == 0, first.stderr
    before = rows(folder)
    assert sorted(before) == ["explore_25v25/gut_fc/seed0/result.json",
                              "explore_25v25/gut_fc/seed1/result.json"]
    assert all(r["experiment"] == "interaction" for r in before.values())
    (folder / "explore_25v25/gut_fc/seed1/result.json").unlink()  # as if killed mid-way
    again = sweep(folder, "-v")
    assert "2/2 jobs (1 already done)" in again.stderr
    assert again.stdout.count("row exists, skipped") == 1
    assert again.stdout.count("outcome=") == 1
    assert rows(folder) == before
    changed = sweep(folder, "scenario.max_steps=40", "-v")
    assert changed.stdout.count("made with another config") == 2
    # the stale rows are replaced, so the progress never counts them as done
    assert "already done" not in changed.stderr and "2/2 jobs" in changed.stderr


@pytest.mark.parametrize("launcher", ["joblib", "submitit_local"])
def test_launchers_give_the_same_rows(tmp_path, launcher):
    # joblib is a dependency and submitit is in the test extra: neither may be skipped
    basic = sweep(tmp_path / "basic")
    other = sweep(tmp_path / launcher, f"hydra/launcher={launcher}")
    assert basic.returncode == 0 and other.returncode == 0, other.stderr
    assert rows(tmp_path / "basic") == rows(tmp_path / launcher)
    assert len(rows(tmp_path / "basic")) == 2


def test_bad_scenario_override_is_a_user_error(tmp_path):
    result = gutlab("run", "scenario=explore_25v25", "scenario.explorers.cont=3",
                    f"hydra.run.dir={tmp_path}", cwd=tmp_path)
    assert result.returncode == 2
    assert "cont" in result.stderr and "Traceback" not in result.stderr
    assert not list(tmp_path.rglob("result*.json"))


def test_unknown_experiment_is_a_user_error(tmp_path):
    result = gutlab("run", "-m", "experiment=interactoin", cwd=tmp_path)
    assert result.returncode == 2 and "interactoin" in result.stderr


def test_a_robotarium_scenario_brings_its_own_game(tmp_path):
    for scenario, game in (("robotarium_1v1", "robotarium_single_fitted"),
                           ("robotarium_4v3", "robotarium_multi_fitted")):
        result = gutlab("validate", f"scenario={scenario}", "method=gut", cwd=tmp_path)
        assert result.returncode == 0, result.stderr
        assert f"ok: game {game!r}" in result.stdout


@pytest.mark.parametrize("method", ["gut_fc", "gut_fc_brief"])  # brief picks its game too
def test_a_method_of_another_domain_is_refused(tmp_path, method):
    result = gutlab("run", "scenario=robotarium_1v1", f"method={method}",
                    f"hydra.run.dir={tmp_path}", cwd=tmp_path)
    assert result.returncode == 2
    assert "is for the 'explore' domain but scenario 'robotarium_1v1' is 'robotarium'" in (
        result.stderr)


def test_a_game_pick_is_read_as_hydra_reads_the_file(tmp_path):
    """A tab before a comment (YAML allows it; PyYAML's pure-Python scanner does not): the
    guard's reading of the scenario's game pick must see the pick Hydra composes."""
    conf = tmp_path / "conf" / "scenario"
    conf.mkdir(parents=True)
    (conf / "s_tab.yaml").write_text(
        "defaults:\n  - explore_25v25\n  - override /game@_global_.game: explore_code\n"
        "  - _self_\nname: s_tab\t# a tab before this comment\n")
    refused = gutlab("validate", "--config-dir", str(tmp_path / "conf"), "scenario=s_tab",
                     "method=gut_fc_brief", cwd=tmp_path)
    assert refused.returncode == 2, refused.stdout
    assert "the scenario picks game 'explore_code'" in refused.stderr


def test_a_scenario_and_a_method_picking_different_games_leave_it_to_the_command_line(
        tmp_path):
    conf = tmp_path / "conf" / "scenario"
    conf.mkdir(parents=True)
    (conf / "s_code.yaml").write_text(
        "defaults:\n  - explore_25v25\n  - override /game@_global_.game: explore_code\n"
        "  - _self_\nname: s_code\n")
    base = ("validate", "--config-dir", str(tmp_path / "conf"), "scenario=s_code")
    refused = gutlab(*base, "method=gut_fc_brief", cwd=tmp_path)
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    assert refused.stderr.count("\n") == 1
    assert ("gut_fc_brief.yaml: defaults: the scenario picks game 'explore_code'"
            in refused.stderr and "game=explore or game=explore_code" in refused.stderr)
    for extra, game in ((["method=gut_fc_brief", "game=explore_code"], "explore_code"),
                        (["method=gut_fc_brief", "game=explore"], "explore"),
                        (["method=gut_fc"], "explore_code")):  # gut_fc picks none
        result = gutlab(*base, *extra, cwd=tmp_path)
        assert result.returncode == 0, result.stderr
        assert f"ok: game {game!r}" in result.stdout
