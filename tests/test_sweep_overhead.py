"""What a sweep job costs besides its episodes (issue 12), tested by behaviour, never by time:
a configuration's seeds share one job, a rerun with every row present launches none, no
``.hydra/`` folder per job; and partial communication's groups, kept between graph searches,
are the groups a search every step gives."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from gutlab.errors import GutlabError
from gutlab.explore.decide import communication_groups
from gutlab.explore.methods import SensingGroups
from gutlab.jobs import planned_rows

SMALL = ["scenario=explore_25v25", "scenario.explorers.count=4", "scenario.aliens.count=4",
         "scenario.max_steps=40"]


def gutlab(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gutlab", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=300, env=dict(os.environ))


def sweep(folder: Path, *extra: str) -> subprocess.CompletedProcess:
    result = gutlab("run", "-m", "experiment=interaction", "trials=3", *SMALL,
                    "method=gut_fc,gut_nc", f"hydra.sweep.dir={folder}", "-v", *extra,
                    cwd=folder.parent)
    assert result.returncode == 0, result.stderr
    return result


def launched(result: subprocess.CompletedProcess) -> list[str]:
    """Hydra's local launcher's "Launching N jobs" lines (printed with -v)."""
    return [line for line in (result.stdout + result.stderr).splitlines()
            if "Launching" in line]


def test_a_configurations_seeds_run_in_one_job_and_a_rerun_launches_none(tmp_path):
    folder = tmp_path / "sweep"
    first = sweep(folder)
    assert [line.split("Launching ")[1] for line in launched(first)] == ["2 jobs locally"]
    assert first.stdout.count("outcome=") == 6
    assert len(list(folder.rglob("result.json"))) == 6
    again = sweep(folder)
    assert launched(again) == []
    assert again.stdout.count("row exists, skipped") == 6
    assert "6/6 jobs (6 already done)" in again.stderr


def test_a_sweep_writes_no_hydra_folder_per_job_unless_asked(tmp_path):
    folder = tmp_path / "sweep"
    sweep(folder, "method=gut_fc")
    assert not list(folder.rglob(".hydra"))
    asked = tmp_path / "asked"
    sweep(asked, "method=gut_fc", "hydra.output_subdir=.hydra")
    assert len(list(asked.rglob(".hydra/config.yaml"))) == 1  # one job: the three seeds


def test_a_rerun_after_a_config_file_changed_composes_and_runs_again(tmp_path):
    conf = tmp_path / "conf" / "method"
    conf.mkdir(parents=True)
    method = conf / "my_fc.yaml"
    method.write_text("name: gut_fc\nreplan_every: 10\n")
    folder = tmp_path / "sweep"
    extra = ("--config-dir", str(tmp_path / "conf"), "method=my_fc")
    sweep(folder, *extra)
    rows = {p: json.loads(p.read_text())["config_hash"] for p in folder.rglob("result.json")}
    method.write_text("name: gut_fc\nreplan_every: 5\n")
    again = sweep(folder, *extra)
    assert again.stdout.count("made with another config") == 3
    assert again.stdout.count("outcome=") == 3
    assert all(json.loads(p.read_text())["config_hash"] != digest
               for p, digest in rows.items())


def test_a_sweep_jobs_plan_names_folders_below_the_sweep_only(tmp_path):
    assert planned_rows("0@a/seed0:1@a/seed1", tmp_path) == [(0, tmp_path / "a/seed0"),
                                                              (1, tmp_path / "a/seed1")]
    assert planned_rows(None, tmp_path) is None
    for bad in ("0@../elsewhere", "x@a", "0@/etc", "0@"):
        with pytest.raises(GutlabError):
            planned_rows(bad, tmp_path)


def _view(positions: np.ndarray, alive: np.ndarray, radius: float) -> SimpleNamespace:
    return SimpleNamespace(explorer_pos=positions, explorer_alive=alive, perception=radius,
                           communication=radius + 5.0)


@pytest.mark.parametrize("seed", range(4))
def test_kept_sensing_groups_are_the_groups_a_search_every_step_gives(seed):
    """Explorers drift as a team, jostle, close ranks and scatter, some die: on every step
    the kept groups equal a fresh search, while most steps need no search at all."""
    rng = np.random.default_rng(seed)
    n, radius = 24, 15.0
    positions = rng.uniform(0, 60, (n, 2))
    alive = np.ones(n, dtype=bool)
    groups = SensingGroups()
    steps = 600
    for step in range(steps):
        phase = (step // 150) % 4
        drift = np.array([2.0, 1.0])  # the whole team moves: no search needed for that
        jostle = rng.normal(0, 0.05 if phase < 2 else 0.6, (n, 2))
        pull = (positions.mean(axis=0) - positions) * (0.02 if phase == 1 else -0.004)
        positions = positions + drift + jostle + pull
        if step % 97 == 96:
            alive[rng.integers(n)] = False
        view = _view(positions.copy(), alive.copy(), radius)
        assert groups(view) == communication_groups("partial", view), step
    assert groups.searches < steps / 2


def test_kept_sensing_groups_follow_a_link_made_and_broken_exactly_at_the_radius():
    radius = 10.0
    alive = np.ones(3, dtype=bool)
    groups = SensingGroups()
    for gap in (12.0, 10.5, 10.0, 9.5, 10.0, 10.000001, 11.0):
        positions = np.array([[0.0, 0.0], [gap, 0.0], [40.0, 0.0]])
        view = _view(positions, alive, radius)
        assert groups(view) == communication_groups("partial", view), gap


def test_kept_sensing_groups_see_explorers_that_were_far_apart_come_together():
    """A pair more than twice the radius apart at the last search is not watched: the groups
    must still change when the two close in and link."""
    radius = 10.0
    alive = np.ones(2, dtype=bool)
    groups = SensingGroups()
    for step in range(30):
        positions = np.array([[0.0, 0.0], [35.0 - step, 0.0]])
        view = _view(positions, alive, radius)
        assert groups(view) == communication_groups("partial", view), step
    assert groups(view) == [(0, 1)]


PARALLEL_SPY = '''
import os
import joblib

_call = joblib.Parallel.__call__


def _spied(self, iterable):
    with open(os.environ["GUTLAB_TEST_PARALLEL_LOG"], "a") as log:
        log.write("parallel\\n")
    return _call(self, iterable)


joblib.Parallel.__call__ = _spied
'''


def test_joblib_workers_start_only_when_a_row_is_missing(tmp_path):
    """A rerun whose rows all exist starts no worker, even when a config file's text changed
    (its jobs are composed and checked again, and every row is kept)."""
    spy = tmp_path / "spy"
    spy.mkdir()
    (spy / "sitecustomize.py").write_text(PARALLEL_SPY)
    log = tmp_path / "parallel.log"
    conf = tmp_path / "conf" / "method"
    conf.mkdir(parents=True)
    method = conf / "my_fc.yaml"
    method.write_text("name: gut_fc\nreplan_every: 10\n")
    env = dict(os.environ, GUTLAB_TEST_PARALLEL_LOG=str(log),
               PYTHONPATH=os.pathsep.join([str(spy), os.environ.get("PYTHONPATH", "")]))

    def joblib_sweep() -> subprocess.CompletedProcess:
        result = subprocess.run(
            [sys.executable, "-m", "gutlab", "run", "-m", "experiment=interaction", "trials=2",
             *SMALL, "--config-dir", str(tmp_path / "conf"), "method=my_fc",
             "hydra/launcher=joblib", "hydra.launcher.n_jobs=2",
             f"hydra.sweep.dir={tmp_path / 'sweep'}"],
            capture_output=True, text=True, cwd=tmp_path, timeout=300, env=env)
        assert result.returncode == 0, result.stderr
        return result

    joblib_sweep()
    assert log.is_file()  # the spy sees joblib at work when rows are missing
    log.unlink()
    method.write_text("# the same method, a comment added\nname: gut_fc\nreplan_every: 10\n")
    again = joblib_sweep()
    assert "2/2 jobs (2 already done)" in again.stderr
    assert not log.exists()
