"""Run every benchmark and print one table: figure, now, anchor, ratio, goal (issue 12).

Run: ``python benchmarks/report.py [--quick]`` from a checkout (with gutlab importable, e.g.
``PYTHONPATH=.``). Each row's anchor is measured in the same run, beside the figure, since
the machine may be shared: the sweep's fixed cost against the episodes' own time, 2 workers
against the parallel ceiling of two CPU-bound processes measured right after, crowds against
linear growth, a decision against a cache lookup, ``gutlab solve`` against importing
pygambit, the Robotarium profile (its speed, and its replay entry for entry) against the
official simulator. ``--quick`` runs smaller cases (one trial, fewer episodes and steps) for a
fast pass; its figures are rougher. The full pass also times `gutlab paper` at its own 10
trials, on 1 and on 2 workers (about 8 minutes in all).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

import cold_start  # noqa: E402 - the benchmarks beside this file
import explore_episode  # noqa: E402
import gut_decision  # noqa: E402
import parallel_ceiling  # noqa: E402
import robotarium_step  # noqa: E402
import sweep_overhead  # noqa: E402

from gutlab import tree  # noqa: E402

PAPER_TRIALS = 10
"""`gutlab paper`'s own trials per configuration (conf/experiment/*.yaml)."""

Row = tuple[str, str, str, str, str]
"""figure, now, anchor, ratio, goal."""


def _timed(label: str, run: Callable[[], Any]) -> Any:
    start = time.perf_counter()
    print(f"... {label}", file=sys.stderr, flush=True)
    result = run()
    print(f"    {time.perf_counter() - start:.0f} s", file=sys.stderr, flush=True)
    return result


def sweep_rows(quick: bool) -> list[Row]:
    trials, only = (1, "robotarium") if quick else (2, None)
    what = f"`gutlab paper trials={trials}{' --only ' + only if only else ''}`"
    one = _timed(f"{what} --jobs 1 and its rerun",
                 lambda: sweep_overhead.measure(trials=trials, jobs=1, only=only))
    two = _timed(f"{what} --jobs 2", lambda: sweep_overhead.measure(trials=trials, jobs=2,
                                                                    only=only))
    ceiling = _timed("parallel ceiling, 2 workers", lambda: parallel_ceiling.measure(2))
    episode_ms = 1e3 * one["episodes_s"] / max(one["rows"], 1)
    speedup = one["sweep_s"] / two["sweep_s"]
    rows: list[Row] = []
    if not quick:  # `gutlab paper` as the issue timed it: its own trials (10), one worker
        paper = _timed(f"`gutlab paper` (trials={PAPER_TRIALS}) --jobs 1",
                       lambda: sweep_overhead.measure(trials=PAPER_TRIALS, jobs=1))
        paper_two = _timed(f"`gutlab paper` (trials={PAPER_TRIALS}) --jobs 2",
                           lambda: sweep_overhead.measure(trials=PAPER_TRIALS, jobs=2))
        paper_ceiling = _timed("parallel ceiling, 2 workers",
                               lambda: parallel_ceiling.measure(2))
        paper_episode_ms = 1e3 * paper["episodes_s"] / max(paper["rows"], 1)
        paper_speedup = paper["sweep_s"] / paper_two["sweep_s"]
        rows.append((f"fixed cost per sweep job (`gutlab paper`, --jobs 1, "
                     f"{paper['rows']:.0f} rows)", f"{paper['per_job_ms']:.0f} ms",
                     f"{paper_episode_ms:.0f} ms (an episode)",
                     f"{paper['per_job_ms'] / paper_episode_ms:.2f}", "<= 30 ms a job"))
        rows.append(("2 workers vs 1 (`gutlab paper` sweep wall time)", f"{paper_speedup:.2f}x",
                     f"{paper_ceiling['ceiling']:.2f}x (ceiling measured beside it)",
                     f"{paper_speedup / paper_ceiling['ceiling']:.2f}",
                     ">= 0.9 of the ceiling"))
    return rows + [
        (f"fixed cost per sweep job ({what}, --jobs 1, {one['rows']:.0f} rows)",
         f"{one['per_job_ms']:.0f} ms", f"{episode_ms:.0f} ms (an episode)",
         f"{one['per_job_ms'] / episode_ms:.2f}", "<= 30 ms a job"),
        (f"rerun with every row present ({one['rows']:.0f} rows)",
         f"{one['rerun_sweeps_s']:.2f} s (whole command {one['rerun_wall_s']:.1f} s)",
         f"{one['sweep_s']:.1f} s (the first sweep)",
         f"{one['rerun_sweeps_s'] / one['sweep_s']:.3f}", "< 3 s"),
        (f"2 workers vs 1 ({what} sweep wall time)", f"{speedup:.2f}x",
         f"{ceiling['ceiling']:.2f}x (ceiling measured beside it)",
         f"{speedup / ceiling['ceiling']:.2f}", ">= 0.9 of the ceiling"),
    ]


def explore_rows(quick: bool) -> list[Row]:
    figures = _timed("Explore episodes and crowds", lambda: explore_episode.measure(
        episodes_each=2 if quick else 5, steps=60 if quick else 300))
    per_50, per_500, per_2000, per_5000 = (figures[f"step_{n}_s"]
                                           for n in (50, 500, 2000, 5000))
    return [
        ("Explore per-step cost, 500 vs 50 agents (scripted)", f"{per_500 / per_50:.1f}x",
         "10x (linear)", f"{per_500 / per_50 / 10:.2f}", "<= 10x"),
        ("Explore per-step cost, 2000 vs 500 agents", f"{per_2000 / per_500:.1f}x",
         "4x (linear)", f"{per_2000 / per_500 / 4:.2f}", "<= 6x"),
        ("Explore per-step cost, 5000 vs 2000 agents", f"{per_5000 / per_2000:.1f}x",
         "2.5x (linear)", f"{per_5000 / per_2000 / 2.5:.2f}", "reported"),
        ("qmix_pc 25v25 episode (median)", f"{figures['qmix_pc_episode_s']:.2f} s",
         f"{figures['gut_fc_episode_s']:.2f} s (gut_fc)",
         f"{figures['qmix_pc_episode_s'] / figures['gut_fc_episode_s']:.1f}", "<= 0.3 s"),
        # the 0.3 s was an 838-step episode; the fidelity rules made them 1300-2300
        ("qmix_pc 25v25, ms per step", f"{figures['qmix_pc_ms_per_step']:.3f} ms",
         f"{figures['gut_fc_ms_per_step']:.3f} ms (gut_fc)",
         f"{figures['qmix_pc_ms_per_step'] / figures['gut_fc_ms_per_step']:.2f}",
         f"<= {explore_episode.GOAL_MS_PER_STEP} ms (0.3 s over the issue's 838 steps)"),
    ]


def decision_rows(quick: bool) -> list[Row]:
    game = "explore_fitted"  # the game the GUT methods play (conf/config.yaml)
    figures = _timed(f"GUT decisions ({game})", lambda: gut_decision.measure(
        10 if quick else 40, 2 if quick else 5, show=False, game=game))
    lookup = figures["decision_lookup"]
    # the best case: in a gut_fc 25v25 episode about a fifth of the sub-games come so
    return [(f"decision, every sub-game met again by its inputs, best case ({game})",
             f"{figures['input_hit']:.0f} µs", f"{lookup:.1f} µs (cache lookup)",
             f"{figures['input_hit'] / lookup:.0f}", "<= 60 µs"),
            (f"decision on a repeated-matrix state, matrices rebuilt ({game}; levels past "
             f"their first {tree.CELLWISE_AFTER_BUILDS} builds, as in a sweep job)",
             f"{figures['matrix_cache_hit']:.0f} µs", f"{lookup:.1f} µs (cache lookup)",
             f"{figures['matrix_cache_hit'] / lookup:.0f}", "<= 60 µs")]


def start_rows(quick: bool) -> list[Row]:
    figures = _timed("cold starts", lambda: cold_start.measure(1 if quick else 3))
    return [
        ("`gutlab solve` cold start", f"{figures['solve_s']:.2f} s",
         f"{figures['import_pygambit_s']:.2f} s (python -c 'import pygambit')",
         f"{figures['solve_s'] / figures['import_pygambit_s']:.2f}",
         "Gambit only for a mixed sub-game"),
        ("Robotarium greedy `gutlab run` imports pygambit",
         "yes" if figures["greedy_imports_pygambit"] else "no", "—", "—", "no"),
    ]


def robotarium_rows(quick: bool) -> list[Row]:
    if quick:
        robotarium_step.STEPS = 300
    figures = _timed("Robotarium profile vs official",
                     lambda: robotarium_step.measure(show=False))
    rows = []
    for what, label in (("step", "Robotarium step, N = 20"),
                        ("loop", "Robotarium control loop (V2 barrier), N = 20")):
        ours, theirs = figures[f"{what}_20"], figures.get(f"official_{what}_20")
        rows.append((label, f"{ours:.3f} ms",
                     f"{theirs:.3f} ms (official V2)" if theirs else "official not importable",
                     f"{theirs / ours:.1f}x faster" if theirs else "—", "keep"))
    if "replay_entries" not in figures:
        return rows + [("replay vs official V2 on new random cases", "official not importable",
                        "—", "—", "bit-identical")]
    cases = len(robotarium_step.REPLAY_CASES)
    return rows + [(
        f"replay vs official V2 on {cases} new random cases",
        f"{figures['replay_differing']:.0f} of {figures['replay_entries']:.0f} pose entries "
        f"differ (largest {figures['replay_max_error']:.2g}); error counts differ in "
        f"{figures['replay_counts_differing']:.0f} of {cases} cases",
        "the official simulator on the same commands",
        f"{figures['replay_differing'] / figures['replay_entries']:.2g}", "bit-identical")]


def table(rows: list[Row]) -> str:
    header = ("figure", "now", "anchor", "ratio", "goal")
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller cases, a fast pass")
    args = parser.parse_args()
    start = time.perf_counter()
    rows: list[Row] = []
    for part in (sweep_rows, explore_rows, decision_rows, start_rows, robotarium_rows):
        rows += part(args.quick)
    print(table(rows))
    print(f"\n({'quick pass, ' if args.quick else ''}measured in "
          f"{time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
