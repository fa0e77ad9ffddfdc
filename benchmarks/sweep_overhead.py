"""Benchmark a sweep's fixed cost per job: `gutlab paper` wall time minus its episodes' time.

Run: ``python benchmarks/sweep_overhead.py [--trials 2] [--jobs 1] [--only NAMES]``.
Runs ``gutlab paper`` (as a user does, one process) into a fresh temporary results folder,
then once more with every row present, and prints

* the sweeps' wall time (the command's own ``sweeps done in`` figure, tables excluded), the
  rows' episode time (the sum of their ``timing.wall_seconds``) and the difference per job:
  the fixed cost of a job (composition, checks, launcher, files), the issue-12 figure;
* the rerun: the sweeps' time and the whole command's wall time when no job has to run.

``--pythonpath DIR`` measures another checkout (e.g. the code before a change) with the same
interpreter; ``--rows-like DIR`` compares the rows (outside ``timing``) with the rows of an
earlier run's results folder and fails if any differs. ``--breakdown`` times the stages of
one sweep in this process (composition, checks, job start-up) instead.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

SWEEP_TIMEOUT_SECONDS = 3600
"""Longest wait for one `gutlab paper` run; the paper's trials=2 sweep takes about a minute."""


def rows_under(results: Path) -> dict[str, dict[str, Any]]:
    """Every row below ``results/runs``, by relative path, without its wall-clock ``timing``."""
    found = {}
    for path in sorted((results / "runs").rglob("result*.json")):
        row = json.loads(path.read_text())
        row.pop("timing", None)
        found[str(path.relative_to(results))] = row
    return found


def _episode_seconds(results: Path) -> tuple[int, float]:
    walls = [json.loads(p.read_text())["timing"]["wall_seconds"]
             for p in (results / "runs").rglob("result*.json")]
    return len(walls), float(sum(walls))


def _paper(results: Path, *, trials: int, jobs: int, only: str | None,
           pythonpath: str | None) -> tuple[float, float]:
    """Run `gutlab paper`; (the sweeps' seconds it reports, the command's wall seconds)."""
    results = results.resolve()
    results.parent.mkdir(parents=True, exist_ok=True)
    env = os.environ.copy()
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    command = [sys.executable, "-m", "gutlab", "paper", "--jobs", str(jobs), f"trials={trials}",
               "--results", str(results), *(["--only", only] if only else [])]
    start = time.perf_counter()
    # run from the results' parent: `python -m` puts the current folder first on sys.path,
    # which would shadow --pythonpath with a checkout the benchmark happens to run in
    done = subprocess.run(command, capture_output=True, text=True, env=env,
                          cwd=results.parent, timeout=SWEEP_TIMEOUT_SECONDS)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"gutlab paper failed ({done.returncode}): {done.stderr[-2000:]}")
    found = re.search(r"sweeps done in ([0-9.]+) s", done.stdout)
    if found is None:
        raise SystemExit(f"gutlab paper printed no sweep time: {done.stdout[-500:]}")
    return float(found.group(1)), wall


def measure(*, trials: int = 2, jobs: int = 1, only: str | None = None,
            pythonpath: str | None = None, keep: Path | None = None) -> dict[str, float]:
    """A fresh `gutlab paper` sweep and its rerun; the figures of the module docstring."""
    with tempfile.TemporaryDirectory(prefix="gutlab-sweep-") as scratch:
        results = keep if keep is not None else Path(scratch) / "results"
        sweep, _ = _paper(results, trials=trials, jobs=jobs, only=only, pythonpath=pythonpath)
        rows, episodes = _episode_seconds(results)
        rerun, rerun_wall = _paper(results, trials=trials, jobs=jobs, only=only,
                                   pythonpath=pythonpath)
    return {"rows": rows, "sweep_s": sweep, "episodes_s": episodes,
            "per_job_ms": 1e3 * (sweep - episodes) / max(rows, 1),
            "rerun_sweeps_s": rerun, "rerun_wall_s": rerun_wall}


def breakdown(args: list[str]) -> None:
    """Run ``gutlab ARGS`` in this process with timers around the stages of a sweep job."""
    import collections
    import functools

    import hydra.core.utils as hydra_utils
    from hydra._internal.config_loader_impl import ConfigLoaderImpl
    from hydra._internal.hydra import Hydra
    from hydra.core.hydra_config import HydraConfig

    import gutlab.cli as cli
    import gutlab.jobs as jobs

    totals: dict[str, float] = collections.defaultdict(float)
    cpu: dict[str, float] = collections.defaultdict(float)
    counts: collections.Counter = collections.Counter()

    def timed(owner: Any, name: str, label: str) -> None:
        inner = getattr(owner, name)

        @functools.wraps(inner)
        def wrapper(*a: Any, **k: Any) -> Any:
            start, start_cpu = time.perf_counter(), time.process_time()
            try:
                return inner(*a, **k)
            finally:
                totals[label] += time.perf_counter() - start
                cpu[label] += time.process_time() - start_cpu
                counts[label] += 1

        setattr(owner, name, wrapper)

    timed(cli, "run_hydra", "one sweep, start-up included")
    timed(Hydra, "multirun", "one sweep (Hydra's multirun)")
    timed(ConfigLoaderImpl, "load_configuration", "Hydra's composition (all)")
    timed(ConfigLoaderImpl, "load_sweep_config", "compose a job's config")
    timed(jobs, "prepare_job", "check a job (prepare_job)")
    # (Hydra's plugin scan executes its launcher modules again, which then import run_job
    # anew from hydra.core.utils: patched there, not in the launcher's module)
    timed(hydra_utils, "run_job", "Hydra's run_job (with the episodes)")  # (the sweeper
    # runs its composed jobs without it, gutlab_sweeper._run_composed, unless they ask for
    # Hydra's callbacks, chdir or output files)
    timed(cli, "_run_sweep_job", "a sweep job's task (with the episodes)")
    timed(HydraConfig, "set_config", "HydraConfig.set_config")
    timed(hydra_utils, "_save_config", "write .hydra/ files")
    timed(jobs, "row_hashes" if hasattr(jobs, "row_hashes") else "row_hash",
          "row config hashes")  # (an older checkout hashes seed by seed)
    timed(cli, "_episode", "episodes")
    start, start_cpu = time.perf_counter(), time.process_time()
    try:
        cli.main(args)
    except SystemExit:
        pass
    print(f"in-process total {time.perf_counter() - start:.2f} s "
          f"(this process's CPU {time.process_time() - start_cpu:.2f} s)")
    print(f"  {'stage':38s} {'wall':>9s} {'calls':>10s} {'wall each':>11s} {'CPU each':>11s}")
    for label, seconds in totals.items():
        print(f"  {label:38s} {seconds:7.2f} s  {counts[label]:4d} calls "
              f"{1e3 * seconds / counts[label]:8.1f} ms {1e3 * cpu[label] / counts[label]:8.1f} ms")


def compare(rows: dict[str, dict], other: Path) -> int:
    """Differences between ``rows`` and the rows under ``other`` (printed); their count."""
    theirs = rows_under(other)
    differ = sorted(k for k in set(rows) | set(theirs) if rows.get(k) != theirs.get(k))
    for key in differ[:5]:
        print(f"  differs: {key}")
    print(f"rows compared with {other}: {len(rows)} here, {len(theirs)} there, "
          f"{len(differ)} differ")
    return len(differ)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=2)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--only", help="experiments, comma-separated (default: all three)")
    parser.add_argument("--pythonpath", help="measure the gutlab found on this path")
    parser.add_argument("--keep", type=Path, help="results folder to keep (must not exist)")
    parser.add_argument("--rows-like", type=Path, help="compare rows with this results folder")
    parser.add_argument("--breakdown", nargs=argparse.REMAINDER,
                        help="gutlab arguments of one sweep to time stage by stage")
    args = parser.parse_args()
    if args.breakdown is not None:
        breakdown(args.breakdown)
        return 0
    if args.keep is not None and args.keep.exists():
        parser.error(f"{args.keep} exists")
    figures = measure(trials=args.trials, jobs=args.jobs, only=args.only,
                      pythonpath=args.pythonpath, keep=args.keep)
    print(f"gutlab paper trials={args.trials} --jobs {args.jobs}: {figures['rows']:.0f} rows, "
          f"sweeps {figures['sweep_s']:.1f} s, episodes {figures['episodes_s']:.1f} s, "
          f"fixed cost {figures['per_job_ms']:.0f} ms a job")
    print(f"rerun with every row present: sweeps {figures['rerun_sweeps_s']:.2f} s, "
          f"whole command {figures['rerun_wall_s']:.2f} s")
    if args.rows_like is not None:
        if args.keep is None:
            parser.error("--rows-like needs --keep (the rows to compare)")
        return 1 if compare(rows_under(args.keep), args.rows_like) else 0
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
