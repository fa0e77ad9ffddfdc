"""`gutlab paper --jobs N`: its sweeps share one pool of workers (gutlab.jobs.SweepQueue), a
sweep's checked jobs run while the next sweep is composed; the rows, the notes and the errors
are those of sweeps that wait for their jobs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

FAULTS = textwrap.dedent('''
    """Test-only faults for `gutlab paper` and its worker processes (GUTLAB_TEST_FAULT)."""
    import os

    def _install(kind, what):
        import time

        import gutlab.cli as cli
        import gutlab.jobs as jobs
        from gutlab.errors import ConfigError, GutlabError

        if kind in ("episode", "gutlab"):
            episode = cli._episode

            def failing(cfg, job, seed, digest, **options):
                if job.choices.get("scenario") == what:
                    if kind == "gutlab":
                        raise GutlabError(f"injected error in {what}")
                    raise RuntimeError(f"injected failure in {what}")
                return episode(cfg, job, seed, digest, **options)

            cli._episode = failing
        elif kind in ("check", "slow"):
            prepare = jobs.prepare_job
            slept = []

            def refused(cfg):
                if cfg.get("experiment_name") == what:
                    if kind == "check":
                        raise ConfigError(f"injected refusal of {what}", key="scenario")
                    if not slept:
                        slept.append(time.sleep(4))
                return prepare(cfg)

            jobs.prepare_job = refused

    for _fault in filter(None, os.environ.get("GUTLAB_TEST_FAULT", "").split(",")):
        _install(*_fault.split(":", 1))
''')


def paper(tmp_path: Path, results: str, *args: str, fault: str | None = None,
          timeout: float = 300) -> subprocess.CompletedProcess:
    hooks = tmp_path / "hooks"
    hooks.mkdir(exist_ok=True)
    (hooks / "sitecustomize.py").write_text(FAULTS)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(hooks), *filter(None, [os.environ.get("PYTHONPATH")])])}
    env.pop("GUTLAB_TEST_FAULT", None)
    if fault:
        env["GUTLAB_TEST_FAULT"] = fault
    return subprocess.run([sys.executable, "-m", "gutlab", "paper", "trials=1", "--results",
                           str(tmp_path / results), *args], capture_output=True, text=True,
                          cwd=tmp_path, env=env, timeout=timeout)


def rows(results: Path) -> dict[str, dict]:
    found = {}
    for path in sorted((results / "runs").rglob("result.json")):
        row = json.loads(path.read_text())
        row.pop("timing")
        found[str(path.parent.relative_to(results))] = row
    return found


def noted(results: Path) -> set[str]:
    return {str(p.parent.relative_to(results)) for p in (results / "runs").rglob(".inputs")}


def test_two_workers_write_the_rows_and_notes_of_one_and_a_rerun_keeps_them(tmp_path):
    one = paper(tmp_path, "one", "--jobs", "1", "--only", "robotarium")
    assert one.returncode == 0, one.stderr
    two = paper(tmp_path, "two", "--jobs", "2", "--only", "robotarium")
    assert two.returncode == 0, two.stderr
    assert "robotarium: 9 jobs handed to the workers" in two.stderr
    assert "robotarium: 9/9 jobs" in two.stderr  # one progress line over the queued jobs
    assert "Traceback" not in two.stderr
    first = rows(tmp_path / "one")
    assert len(first) == 9 and rows(tmp_path / "two") == first
    assert noted(tmp_path / "two") == set(first)  # each row notes its inputs: kept unread
    stamps = {p: p.stat().st_mtime_ns for p in (tmp_path / "two" / "runs").rglob("result.json")}
    again = paper(tmp_path, "two", "--jobs", "2", "--only", "robotarium")
    assert again.returncode == 0, again.stderr
    assert "handed to the workers" not in again.stderr  # every row kept: no job launched
    assert {p: p.stat().st_mtime_ns for p in stamps} == stamps


def test_a_failing_job_is_one_line_once_every_queued_job_is_done(tmp_path):
    done = paper(tmp_path, "out", "--jobs", "2", "--only", "robotarium",
                 fault="episode:robotarium_1v2")
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    errors = [line for line in done.stderr.splitlines() if line.startswith("gutlab: error:")]
    assert errors and all("injected failure in robotarium_1v2" in e for e in errors)
    written = rows(tmp_path / "out")
    assert sorted(written) == sorted(
        f"runs/robotarium/{scenario}/{method}/seed0"
        for scenario in ("robotarium_1v1", "robotarium_4v3")
        for method in ("gut", "greedy", "random"))  # every other job ran to its row
    assert noted(tmp_path / "out") == set(written)
    assert "sweeps done" not in done.stdout and not list((tmp_path / "out").glob("*.csv"))


def test_a_gutlab_error_in_queued_jobs_is_one_line(tmp_path):
    """Each failing job's GutlabError goes back to the paper's process, which says it once."""
    done = paper(tmp_path, "out", "--jobs", "2", "--only", "robotarium",
                 fault="gutlab:robotarium_1v2")
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr and "Error executing job" not in done.stderr
    errors = [line for line in done.stderr.splitlines() if "error" in line.lower()]
    assert errors == ["gutlab: error: injected error in robotarium_1v2"], done.stderr
    assert len(rows(tmp_path / "out")) == 6  # (3 methods of robotarium_1v2 failed)


def test_no_further_sweep_starts_once_a_handed_over_job_failed(tmp_path):
    """The second sweep's check takes long enough for the first sweep's failure to show:
    the third sweep is not started, the second's jobs (handed over) all run."""
    done = paper(tmp_path, "out", "--jobs", "2", "--only", "robotarium,prediction,interaction",
                 fault="episode:robotarium_1v1,slow:prediction")
    assert done.returncode == 2, done.stderr
    assert "injected failure in robotarium_1v1" in done.stderr
    assert "experiment interaction" not in done.stdout
    assert not (tmp_path / "out" / "runs" / "interaction").exists()
    written = rows(tmp_path / "out")
    assert sum(k.startswith("runs/prediction/") for k in written) == 18


def test_a_later_sweep_refused_at_its_check_waits_for_the_jobs_handed_over(tmp_path):
    done = paper(tmp_path, "out", "--jobs", "2", "--only", "robotarium,prediction",
                 fault="check:prediction")
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    assert "injected refusal of prediction" in done.stderr
    written = rows(tmp_path / "out")
    assert len(written) == 9 and all(k.startswith("runs/robotarium/") for k in written)
    assert noted(tmp_path / "out") == set(written)  # the queued sweep was finished
    assert not (tmp_path / "out" / "runs" / "prediction").exists() or not rows(
        tmp_path / "out" / "runs" / "prediction")


def joblib_launcher(n_jobs: int, **changed):
    from hydra_plugins.hydra_joblib_launcher.joblib_launcher import JoblibLauncher

    settings = {"n_jobs": n_jobs, "backend": None, "prefer": "processes", "require": None,
                "verbose": 0, "timeout": None, "pre_dispatch": "2*n_jobs",
                "batch_size": "auto", "temp_folder": None, "max_nbytes": None,
                "mmap_mode": "r"}  # the launcher's defaults (hydra/launcher=joblib)
    return JoblibLauncher(**{**settings, **changed})


@pytest.mark.parametrize(("changed", "queued"), [
    ({}, True),
    ({"n_jobs": 3}, False),  # not the queue's pool
    ({"timeout": 5.0}, False),  # a setting the pool does not know
    ({"batch_size": 4}, False),
])
def test_only_a_default_joblib_launcher_of_the_queues_size_hands_its_jobs_over(changed,
                                                                               queued):
    from hydra._internal.core_plugins.basic_launcher import BasicLauncher

    from gutlab.jobs import queued_sweeps, sweep_queue
    from hydra_plugins.gutlab_sweeper.gutlab_sweeper import _queue_for

    launcher = joblib_launcher(**{"n_jobs": 2, **changed})
    assert _queue_for(launcher, None) is None  # no gutlab paper running
    with queued_sweeps(2) as queue:
        assert sweep_queue() is queue
        assert (_queue_for(launcher, None) is queue) == queued
        assert _queue_for(BasicLauncher(), None) is None
    assert sweep_queue() is None


def test_leaving_the_queue_raises_the_first_failure_after_every_sweep_finished():
    from gutlab.jobs import queued_sweeps

    finished = []

    def finish(name, error=None):
        def run():
            finished.append(name)
            if error is not None:
                raise error
        return run

    with pytest.raises(RuntimeError, match="first"):
        with queued_sweeps(2) as queue:
            queue.hand_over("a", [], [], finish("a", RuntimeError("first")))
            queue.hand_over("b", [], [], finish("b", RuntimeError("second")))
            queue.hand_over("c", [], [], finish("c"))
    assert finished == ["a", "b", "c"]
    with pytest.raises(KeyError):  # the block's own error wins; the sweeps still finish
        with queued_sweeps(2) as queue:
            queue.hand_over("d", [], [], finish("d", RuntimeError("hidden")))
            raise KeyError("own")
    assert finished[-1] == "d"


def test_ctrl_c_stops_the_workers_at_once_in_one_line(tmp_path):
    """Ctrl-C (SIGINT to the process group, as a terminal sends it) while queued jobs run:
    one line, the process ended by SIGINT (status 130 in a shell), no row half-written, and a
    rerun goes on where it stopped."""
    import signal
    import time

    results = tmp_path / "out"
    command = [sys.executable, "-m", "gutlab", "paper", "trials=1", "--jobs", "2", "--only",
               "robotarium,prediction", "--results", str(results)]
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True, cwd=tmp_path, start_new_session=True)
    deadline = time.monotonic() + 120
    while not list(results.rglob("result.json")) and time.monotonic() < deadline:
        time.sleep(0.1)  # (a job is running in a worker)
    os.killpg(process.pid, signal.SIGINT)
    _, stderr = process.communicate(timeout=60)  # (an orphaned worker would hold the pipe)
    assert process.returncode == -signal.SIGINT, stderr
    assert "gutlab: interrupted" in stderr and "Traceback" not in stderr
    assert not list(results.rglob("*.tmp"))
    kept = rows(results)
    assert 0 < len(kept) < 27
    again = paper(tmp_path, "out", "--jobs", "2", "--only", "robotarium,prediction")
    assert again.returncode == 0, again.stderr
    finished = rows(results)
    assert len(finished) == 27 and all(finished[k] == row for k, row in kept.items())


def test_the_queues_workers_ignore_ctrl_c_and_this_process_keeps_its_own():
    """A terminal's Ctrl-C reaches every process of the group: a worker still importing would
    print a traceback; the workers ignore it (the queue kills them itself) and this
    process's handler is back once they are started."""
    import signal

    from gutlab.jobs import queued_sweeps

    mine = signal.getsignal(signal.SIGINT)
    with queued_sweeps(2) as queue:
        workers = queue.executor()
        assert signal.getsignal(signal.SIGINT) is mine
        handlers = {workers.submit(signal.getsignal, signal.SIGINT).result(timeout=120)
                    for _ in range(4)}
        pids = {workers.submit(os.getpid).result(timeout=120) for _ in range(4)}
    assert handlers == {signal.SIG_IGN} and os.getpid() not in pids
