"""Benchmark the Explore world: wall time of 25v25 episodes and growth from 50 to 500 agents.

Run: ``python benchmarks/explore_episode.py [--episodes 5] [--steps 300]``.
Prints wall time per 25v25 episode and agent-steps per second with GUT (FC) and with
QMIX (PC) against the E1 random aliens, then with scripted deciders (always attacking: the
longest fights), and the time-per-step ratios of 200 and 500 agents against 50 (design
targets: a 25v25 episode under 2 s on one core, at most 15x growth from 50 to 500 agents).
The scaling study uses the scripted deciders so that it measures the world.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from gutlab.explore.domain import ExploreDomain
from gutlab.explore.episode import run_episode, scripted_aliens, scripted_decider
from gutlab.explore.scenario import load_scenario


def _episode(sc, method: str, seed: int) -> dict:
    """One 25v25 episode: a method against the E1 random aliens, or the scripted sides."""
    rng = np.random.default_rng(seed)
    if method == "scripted":
        return run_episode(sc, scripted_decider("attack", 2), scripted_aliens("attack"),
                           rng=rng)
    return ExploreDomain().run(sc.raw, {"name": method}, game=None, rng=rng)


def episodes(n: int, method: str) -> None:
    """Whole 25v25 episodes (to their outcome), the figure users wait for."""
    sc = load_scenario("explore_25v25")
    agents = sc.explorers.count + sc.aliens.count
    print(f"25v25 episodes, {method}" + (" + random aliens" if method != "scripted" else ""))
    walls = []
    for seed in range(n):
        t0 = time.perf_counter()
        row = _episode(sc, method, seed)
        wall = time.perf_counter() - t0
        walls.append(wall)
        print(
            f"  seed {seed}: {row['outcome']:7s} {row['steps']:5d} steps  {wall:6.3f} s  "
            f"{agents * row['steps'] / wall:9.0f} agent-steps/s  decisions {row['decisions']}"
        )
    print(f"  median {np.median(walls):.3f} s, max {max(walls):.3f} s (target < 2 s)")


def scaling(steps: int) -> None:
    """Time per step for 50, 200 and 500 agents (half explorers, half aliens), fixed steps."""
    print(f"scaling, {steps} steps each, scripted deciders, arena grown with the crowd")
    per_step = {}
    for agents in (50, 200, 500):
        half = agents // 2
        grow = math.sqrt(half / 25)
        size = 1000 * max(1.0, grow * 1.2)
        mid = size / 2
        ring = 9 * math.ceil((half - 1) / 3)  # the patrol layout's outer ring at the start
        sc = load_scenario(
            "explore_25v25",
            {
                "max_steps": steps,
                "arena": {"width": size, "height": size},
                "explorers": {"count": half, "start": [mid, mid - 100 - ring]},
                "treasure": {"position": [mid, mid + 100]},
                "aliens": {
                    "count": half,
                    "spawn": {"center": [mid, mid + 100], "half_size": [150 * grow, 100 * grow]},
                },
            },
        )
        t0 = time.perf_counter()
        row = run_episode(
            sc,
            scripted_decider("attack", 2),
            scripted_aliens("attack"),
            rng=np.random.default_rng(0),
        )
        wall = time.perf_counter() - t0
        per_step[agents] = wall / row["steps"]
        print(
            f"  {agents:4d} agents: {row['steps']} steps {wall:6.3f} s  "
            f"{1e3 * per_step[agents]:6.3f} ms/step  "
            f"{agents * row['steps'] / wall:9.0f} agent-steps/s  "
            f"attacks {row['explorer_attacks'] + row['alien_attacks']}"
        )
    print(f"  ratio 200/50: {per_step[200] / per_step[50]:5.2f}x")
    print(f"  ratio 500/50: {per_step[500] / per_step[50]:5.2f}x  (target <= 15x)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--steps", type=int, default=300)
    args = parser.parse_args()
    for method in ("gut_fc", "qmix_pc", "scripted"):
        episodes(args.episodes, method)
    scaling(args.steps)


if __name__ == "__main__":
    main()
