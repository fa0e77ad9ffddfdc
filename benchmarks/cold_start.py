"""Benchmark start-up: `gutlab solve` cold vs importing pygambit, and which runs import Gambit.

Run: ``python benchmarks/cold_start.py [--repeats 3]``. Prints the median wall time of a
fresh ``python -m gutlab solve`` (the explore game at its default state) and of
``python -c "import pygambit"`` (the anchor: Gambit's own import, scipy.stats and pandas
included), and whether ``gutlab run scenario=robotarium_1v1 method=greedy`` (an episode with
no game to solve) imports pygambit (issue 12: it should not).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

COMMAND_TIMEOUT_SECONDS = 300
"""Longest wait for one command; each takes a few seconds."""


def _wall(command: list[str], cwd: Path) -> float:
    start = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, cwd=cwd,
                          timeout=COMMAND_TIMEOUT_SECONDS)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed: {done.stderr[-1000:]}")
    return time.perf_counter() - start


def imports_pygambit(*gutlab_args: str) -> bool:
    """Whether ``gutlab ARGS`` imports pygambit (Python's own -X importtime listing)."""
    with tempfile.TemporaryDirectory(prefix="gutlab-cold-") as scratch:
        done = subprocess.run([sys.executable, "-X", "importtime", "-m", "gutlab", *gutlab_args,
                               f"hydra.run.dir={scratch}/run"], capture_output=True, text=True,
                              cwd=scratch, timeout=COMMAND_TIMEOUT_SECONDS)
    if done.returncode != 0:
        raise SystemExit(f"gutlab {' '.join(gutlab_args)} failed: {done.stderr[-1000:]}")
    return any(line.rstrip().endswith("| pygambit") for line in done.stderr.splitlines())


def measure(repeats: int = 3) -> dict[str, float]:
    """``solve_s`` and ``import_pygambit_s`` (medians) and ``greedy_imports_pygambit``
    (1.0 when a Robotarium greedy episode imports it, else 0.0)."""
    with tempfile.TemporaryDirectory(prefix="gutlab-cold-") as scratch:
        folder = Path(scratch)
        solve = [_wall([sys.executable, "-m", "gutlab", "solve"], folder)
                 for _ in range(repeats)]
        gambit = [_wall([sys.executable, "-c", "import pygambit"], folder)
                  for _ in range(repeats)]
    greedy = imports_pygambit("run", "scenario=robotarium_1v1", "method=greedy")
    return {"solve_s": statistics.median(solve), "import_pygambit_s": statistics.median(gambit),
            "greedy_imports_pygambit": float(greedy)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    figures = measure(args.repeats)
    print(f"gutlab solve, cold: {figures['solve_s']:.2f} s; python -c 'import pygambit': "
          f"{figures['import_pygambit_s']:.2f} s; ratio "
          f"{figures['solve_s'] / figures['import_pygambit_s']:.2f}")
    print("gutlab run scenario=robotarium_1v1 method=greedy imports pygambit: "
          f"{'yes' if figures['greedy_imports_pygambit'] else 'no'}")


if __name__ == "__main__":
    main()
