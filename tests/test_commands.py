"""Commands a researcher can trust: real help, one-line errors, a validate that validates,
run folders of their own, and sweeps that never run a job twice."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from gutlab.cli import COMMANDS, HELP, _JobLock
from gutlab.paths import config_dir

CONF = str(config_dir())
SMALL = ["scenario=explore_25v25", "method=gut_fc", "scenario.explorers.count=4",
         "scenario.aliens.count=4", "scenario.max_steps=40"]


def gutlab(*args: str, cwd: Path, env: dict | None = None,
           timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gutlab", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=timeout,
                          env={**os.environ, **(env or {})})


def files_under(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


@pytest.mark.parametrize("command", COMMANDS)
@pytest.mark.parametrize("flag", ["--help", "-h"])
def test_every_command_answers_help_and_writes_nothing(tmp_path, command, flag):
    result = gutlab(command, flag, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(f"usage: gutlab {command}")
    assert "example" in result.stdout
    assert result.stderr == ""
    assert files_under(tmp_path) == []


def test_help_after_overrides_is_still_help(tmp_path):
    result = gutlab("paper", "trials=2", "--help", cwd=tmp_path)
    assert result.returncode == 0 and result.stdout == HELP["paper"] + "\n"
    assert files_under(tmp_path) == []


def test_hydra_help_is_still_reachable(tmp_path):
    result = gutlab("solve", "--hydra-help", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "Hydra" in result.stdout


def test_a_closed_pipe_ends_quietly(tmp_path):
    command = f"{sys.executable} -m gutlab solve | head -n 1"
    result = subprocess.run(["bash", "-c", command], capture_output=True, text=True,
                            cwd=tmp_path, timeout=120)
    assert result.returncode == 0
    assert len(result.stdout.splitlines()) == 1
    assert result.stderr == ""


# Each case: the arguments of `gutlab validate`, and the exact error line (the built-in conf
# folder shown as <conf>).
BAD = [
    (["game=explor"],
     "game: unknown game 'explor' (did you mean 'explore' or 'explore_code' or "
     "'explore_fitted'?)"),
    (["method=gut_fcc"],
     "method: unknown method 'gut_fcc' (did you mean 'gut_fc' or 'gut_pc' or 'gut_nc'?)"),
    (["scenario=explore_25v52"],
     "scenario: unknown scenario 'explore_25v52' (did you mean 'explore_25v25' or "
     "'explore_25v20' or 'explore_20v25'?)"),
    (["experiment=interactoin"],
     "experiment: unknown experiment 'interactoin' (did you mean 'interaction'?)"),
    (["scenario.explorers.cont=3"],
     "scenario.explorers.cont: unknown key 'cont' (did you mean 'count' or 'costs'?)"),
    (["game.state.nn=1"],
     "game.state.nn: unknown state variable 'nn' (did you mean 'n'?)"),
    (["game.params.a9=1"],
     "game.params.a9: unknown parameter 'a9' (game.params has a1, a2, a3, a4, a5, b0, b1, "
     "b11, b12_a, b12_e, b13, b2, ...)"),
    (["game.params.a11=1"],
     "game.params.a11: unknown parameter 'a11' (did you mean 'a1' or 'b11'?)"),
    (["+no_such_key=1"],
     "no_such_key: unknown key (the root keys are game, scenario, method, experiment, seed, "
     "trials, rule, solver, frames, experiment_name)"),
    (["+sede=1"], "sede: unknown key (did you mean 'seed'?)"),
    (["seed=abc"], "seed: expected an integer, got 'abc' (for example seed=0)"),
    (["seed=1.5"], "seed: expected an integer, got 1.5 (for example seed=0)"),
    (["seed=-1"], "seed: must be between 0 and 2**63 - 1, got -1 (for example seed=0)"),
    (["scenario.explorer.count=4"],
     "scenario.explorer: unknown key 'explorer' in scenario.explorer.count (did you mean "
     "'explorers'?)"),
    (["scenario=[explore_25v25,explore_20v30]"],
     "scenario: pick one scenario by name (scenario=NAME; sweep several with -m "
     "scenario=a,b)"),
    (["trials=-3"], "trials: must be between 1 and 100000, got -3 (for example trials=1)"),
    (["trials=1e9"], "trials: expected an integer, got 1000000000.0 (for example trials=1)"),
    (["rule=mapp"],
     "rule: unknown rule 'mapp'; available: first_nonzero, map, sample (did you mean 'map'?)"),
    (["scenario=robotarium_1v1", "method=gut_fc"],
     "<conf>/method/gut_fc.yaml: profile: method 'gut_fc' is for the 'explore' domain but "
     "scenario 'robotarium_1v1' is 'robotarium' (pick a method of that domain "
     "(gutlab list method))"),
    (["scenario.explorers.count=abc"],
     "<conf>/scenario/explore_25v25.yaml: explorers.count: expected a non-negative integer, "
     "got 'abc'"),
    (["scenario.explorers.count=0"],
     "<conf>/scenario/explore_25v25.yaml: explorers.count: expected a positive integer, got 0 "
     "(an episode needs at least one explorer)"),
    (["game.levels=[]"],
     "game.levels: a list cannot replace a mapping (override the mapping's keys one by one "
     "(key.name=value))"),
]


@pytest.mark.parametrize("args,line", BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_configs_are_one_exact_line(tmp_path, args, line):
    result = gutlab("validate", *args, cwd=tmp_path)
    assert result.returncode == 2, result.stdout
    assert result.stderr.replace(CONF, "<conf>") == f"gutlab: error: {line}\n"
    assert files_under(tmp_path) == []


@pytest.mark.parametrize("args", [["seed=abc"], ["trials=0"], ["+bogus=1"],
                                  ["method=gut_fcc"]])
def test_run_refuses_what_validate_refuses(tmp_path, args):
    checked = gutlab("validate", *args, cwd=tmp_path)
    ran = gutlab("run", *args, cwd=tmp_path)
    assert ran.returncode == 2 and ran.stderr == checked.stderr
    assert "Traceback" not in ran.stderr
    assert not (tmp_path / "results").exists() or not list((tmp_path / "results").rglob("*.json"))


def test_option_errors_exit_2(tmp_path):
    for args in (["paper", "--jobs", "abc"], ["paper", "trials=abc"], ["tables", "--trials", "0"],
                 ["tables", "--only", "interactoin"], ["paper", "--bogus"]):
        result = gutlab(*args, cwd=tmp_path)
        assert result.returncode == 2, (args, result.stderr)
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert files_under(tmp_path) == []


def test_validate_checks_a_whole_sweep_and_runs_nothing(tmp_path):
    good = gutlab("validate", "-m", "experiment=robotarium", "trials=2",
                  f"hydra.sweep.dir={tmp_path / 'sweep'}", cwd=tmp_path)
    assert good.returncode == 0, good.stderr
    assert not list(tmp_path.rglob("result.json"))
    bad = gutlab("validate", "-m", "experiment=robotarium", "method=random,gut_fc",
                 f"hydra.sweep.dir={tmp_path / 'sweep'}", cwd=tmp_path)
    assert bad.returncode == 2
    assert "is for the 'explore' domain" in bad.stderr


def test_a_sweep_checks_every_configuration_before_the_first_job(tmp_path):
    result = gutlab("run", "-m", "experiment=interaction", "trials=1", *SMALL,
                    "method=gut_fc,gut_fcc", f"hydra.sweep.dir={tmp_path / 'sweep'}",
                    cwd=tmp_path)
    assert result.returncode == 2
    assert "unknown method 'gut_fcc'" in result.stderr
    assert not list(tmp_path.rglob("result.json"))


def test_two_runs_in_the_same_second_get_their_own_folders(tmp_path):
    procs = [subprocess.Popen([sys.executable, "-m", "gutlab", "run", *SMALL, f"+tag={i}"
                               if False else f"scenario.max_steps={30 + i}"], cwd=tmp_path,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE)
             for i in range(2)]
    for proc in procs:
        assert proc.wait(timeout=120) == 0, proc.stderr.read()
    found = sorted(tmp_path.glob("results/runs/run/*/result.json"))
    assert len(found) == 2
    assert {json.loads(p.read_text())["steps"] for p in found} == {30, 31}


def test_a_job_another_live_process_holds_is_skipped_and_a_stale_lock_taken_over(tmp_path):
    import fcntl
    import socket

    folder = tmp_path / "sweep"
    held = folder / "explore_25v25/gut_fc/seed0"
    stale = folder / "explore_25v25/gut_fc/seed1"
    for job in (held, stale):
        job.mkdir(parents=True)
    (stale / _JobLock.NAME).write_text(f"{socket.gethostname()} {2**22 + 12345}")  # dead
    (held / _JobLock.NAME).write_text(f"{socket.gethostname()} {os.getpid()}")
    with open(held / _JobLock.NAME) as holding:
        fcntl.flock(holding, fcntl.LOCK_EX)  # this test process is the live holder
        result = gutlab("run", "-m", "experiment=interaction", "trials=2", *SMALL,
                        f"hydra.sweep.dir={folder}", "-v", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert f"running in another process (pid {os.getpid()}" in result.stdout
    assert not (held / "result.json").exists()
    assert (stale / "result.json").exists()


def test_two_sweeps_on_one_folder_run_each_job_once(tmp_path):
    folder = tmp_path / "sweep"
    command = [sys.executable, "-m", "gutlab", "run", "-m", "experiment=interaction",
               "trials=4", *SMALL, f"hydra.sweep.dir={folder}", "-v"]
    procs = [subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(2)]
    outputs = []
    for proc in procs:
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
        outputs.append(out)
    ran = sum(out.count("outcome=") for out in outputs)
    assert ran == 4
    assert len(list(folder.rglob("result.json"))) == 4


def test_list_groups_methods_by_domain(tmp_path):
    result = gutlab("list", "method", cwd=tmp_path)
    assert result.returncode == 0
    text = result.stdout
    explore, robotarium = text.index("[explore]"), text.index("[robotarium]")
    assert explore < text.index("gut_fc") < robotarium < text.index("greedy")


def test_a_sweep_shows_progress_not_a_job_listing(tmp_path):
    start = time.perf_counter()
    result = gutlab("run", "-m", "experiment=interaction", "trials=2", *SMALL,
                    f"hydra.sweep.dir={tmp_path / 'sweep'}", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stdout == ""
    assert "interaction: 2/2 jobs" in result.stderr
    assert "Launching" not in result.stderr and "#0" not in result.stderr
    assert time.perf_counter() - start < 120


def test_a_new_row_is_readable_by_group_and_others_under_umask_022(tmp_path):
    result = subprocess.run(["bash", "-c", f"umask 022 && {sys.executable} -m gutlab run "
                             + " ".join(SMALL) + f" hydra.run.dir={tmp_path / 'job'}"],
                            capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "job" / "result.json").stat().st_mode & 0o777 == 0o644


def test_a_run_never_writes_over_a_row(tmp_path):
    first = gutlab("run", *SMALL, f"hydra.run.dir={tmp_path / 'job'}", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    before = (tmp_path / "job" / "result.json").read_text()
    again = gutlab("run", *SMALL, "seed=1", f"hydra.run.dir={tmp_path / 'job'}", cwd=tmp_path)
    assert again.returncode == 2 and "never writes over a row" in again.stderr
    assert (tmp_path / "job" / "result.json").read_text() == before


def test_nfg_writes_inside_its_folder_and_never_over_a_file(tmp_path):
    out = tmp_path / "nfg"
    first = gutlab("solve", "--nfg", str(out), cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    written = sorted(p.name for p in out.iterdir())
    assert written and all(p.endswith(".nfg") for p in written)
    again = gutlab("solve", "--nfg", str(out), cwd=tmp_path)
    assert again.returncode == 2 and "exists" in again.stderr
    assert sorted(p.name for p in out.iterdir()) == written


def test_a_planted_lock_link_is_never_written_through(tmp_path):
    folder = tmp_path / "sweep"
    job = folder / "explore_25v25/gut_fc/seed0"
    job.mkdir(parents=True)
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    (job / _JobLock.NAME).symlink_to(victim)
    result = gutlab("run", "-m", "experiment=interaction", "trials=1", *SMALL,
                    f"hydra.sweep.dir={folder}", "-v", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert victim.read_text() == "precious"
    assert "unusable .lock" in result.stdout


def test_paper_never_imports_code_from_the_current_folder(tmp_path):
    (tmp_path / "hydra.py").write_text(
        f"open({str(tmp_path / 'MARKER')!r}, 'w').write('ran')\nraise SystemExit(3)\n")
    # the console script, as a user runs it (python -m would itself import ./hydra.py)
    script = str(Path(sys.executable).parent / "gutlab")
    result = subprocess.run([script, "paper", "trials=1", "--jobs", "1", "--only", "interaction",
                             *SMALL, "--results", str(tmp_path / "res")], capture_output=True,
                            text=True, cwd=tmp_path, timeout=300)
    assert not (tmp_path / "MARKER").exists()
    assert result.returncode == 0, result.stderr


@pytest.mark.parametrize("preset", ["interaction", "prediction", "robotarium"])
def test_every_built_in_preset_validates_as_a_sweep(tmp_path, preset):
    result = gutlab("validate", "-m", f"experiment={preset}", "trials=2",
                    f"hydra.sweep.dir={tmp_path / 'sweep'}", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert files_under(tmp_path) == []


def test_a_command_line_sweep_that_would_share_row_folders_is_refused(tmp_path):
    result = gutlab("validate", "-m", "experiment=prediction", "trials=1",
                    "method=gut_fc,gut_pc", f"hydra.sweep.dir={tmp_path / 'sweep'}",
                    cwd=tmp_path)
    assert result.returncode == 2
    assert "would share the row folder" in result.stderr
