"""Benchmark the Explore world: wall time of 25v25 episodes and growth from 50 to 5000 agents.

Run: ``python benchmarks/explore_episode.py [--episodes 5] [--steps 300] [--agents 50,500]``.
Prints wall time per 25v25 episode and agent-steps per second with GUT (FC) and with QMIX
(PC) against the E1 random aliens (for QMIX (PC) also how many steps searched the sensing
graph for its groups), and each method's ms per step over its episodes, then with scripted
deciders (always attacking: the longest fights), and the time per step of growing crowds
against 50 agents, the arena grown with the crowd (issue 12 goals: a qmix_pc 25v25 episode
<= 0.3 s, which at the 838 steps it had then is <= 0.36 ms per step; 500 vs 50 agents <=
10x, 2000 vs 500 <= 6x; 5000 agents reported). The scaling study uses the scripted
deciders so that it measures the world.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from gutlab.domain import Episode
from gutlab.explore.domain import ExploreDomain
from gutlab.explore.episode import run_episode, scripted_aliens, scripted_decider
from gutlab.explore.scenario import load_scenario

SCALING_AGENTS = (50, 200, 500, 2000, 5000)
"""Crowd sizes of the scaling study (half explorers, half aliens)."""
GOAL_MS_PER_STEP = 0.36
"""Issue 12's goal for a qmix_pc 25v25 episode (0.3 s at the 838 steps it had when the
issue was filed), per step, so that it holds as episodes lengthen."""


def _episode(sc, method: str, seed: int) -> tuple[dict, int | None]:
    """One 25v25 episode: a method against the E1 random aliens, or the scripted sides; its
    row and the sensing-graph searches its groups needed (None: not partial communication)."""
    rng = np.random.default_rng(seed)
    if method == "scripted":
        return run_episode(sc, scripted_decider("attack", 2), scripted_aliens("attack"),
                           rng=rng), None
    domain = ExploreDomain()
    world = domain.make_world(sc.raw, {"name": method}, game=None, rng=rng)
    row = Episode(domain, world, rng=rng).run()
    return row, getattr(getattr(world.sides, "grouper", None), "searches", None)


def episodes(n: int, method: str, *, show: bool = True) -> tuple[float, float]:
    """Whole 25v25 episodes (to their outcome), the figure users wait for: the median
    seconds an episode, and the milliseconds a step (all episodes' wall over all their
    steps: the episodes' lengths vary with the world's rules, the cost of a step less)."""
    sc = load_scenario("explore_25v25")
    agents = sc.explorers.count + sc.aliens.count
    if show:
        print(f"25v25 episodes, {method}" + (" + random aliens" if method != "scripted" else ""))
    walls, steps = [], 0
    for seed in range(n):
        t0 = time.perf_counter()
        row, searches = _episode(sc, method, seed)
        wall = time.perf_counter() - t0
        walls.append(wall)
        steps += row["steps"]
        searched = f"  graph searches {searches}" if searches is not None else ""
        if show:
            print(f"  seed {seed}: {row['outcome']:7s} {row['steps']:5d} steps  {wall:6.3f} s  "
                  f"{agents * row['steps'] / wall:9.0f} agent-steps/s  "
                  f"decisions {row['decisions']}{searched}")
    median = float(np.median(walls))
    per_step_ms = 1e3 * sum(walls) / max(steps, 1)
    if show:
        print(f"  median {median:.3f} s, max {max(walls):.3f} s, {per_step_ms:.3f} ms/step "
              f"over {steps} steps" + (f" (goal <= {GOAL_MS_PER_STEP} ms/step)"
                                       if method == "qmix_pc" else ""))
    return median, per_step_ms


def crowd(agents: int, steps: int) -> float:
    """Seconds per step of ``agents`` (half explorers, half aliens) in an arena grown with the
    crowd, scripted deciders, a fixed number of steps."""
    half = agents // 2
    grow = math.sqrt(half / 25)
    ring = 9 * math.ceil((half - 1) / 3)  # the patrol layout's outer ring at the start
    # the arena holds the starting layout too (its rings of three outgrow the arena at 5000)
    size = max(1000 * max(1.0, grow * 1.2), 2 * (ring + 150))
    mid = size / 2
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
    row = run_episode(sc, scripted_decider("attack", 2), scripted_aliens("attack"),
                      rng=np.random.default_rng(0))
    return (time.perf_counter() - t0) / row["steps"]


def scaling(steps: int, agents: tuple[int, ...] = SCALING_AGENTS, *,
            show: bool = True) -> dict[int, float]:
    """Seconds per step for each crowd size (see :func:`crowd`)."""
    if show:
        print(f"scaling, {steps} steps each, scripted deciders, arena grown with the crowd")
    per_step = {}
    for count in agents:
        per_step[count] = crowd(count, steps)
        if show:
            print(f"  {count:5d} agents: {1e3 * per_step[count]:8.3f} ms/step  "
                  f"{count / per_step[count]:9.0f} agent-steps/s")
    if show:
        for small, large in zip(agents, agents[1:], strict=False):
            print(f"  ratio {large}/{small}: {per_step[large] / per_step[small]:6.2f}x "
                  f"(linear {large / small:.0f}x)")
    return per_step


def measure(*, episodes_each: int = 5, steps: int = 300,
            agents: tuple[int, ...] = (50, 500, 2000, 5000)) -> dict[str, float]:
    """The figures the benchmark report shows: medians of episodes (s), the 25v25 episodes'
    ms per step (``{method}_ms_per_step``) and the crowds' per-step times (s)."""
    figures = {}
    for method in ("gut_fc", "qmix_pc"):
        median, per_step_ms = episodes(episodes_each, method, show=False)
        figures[f"{method}_episode_s"] = median
        figures[f"{method}_ms_per_step"] = per_step_ms
    for count, seconds in scaling(steps, agents, show=False).items():
        figures[f"step_{count}_s"] = seconds
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--agents", default=",".join(str(a) for a in SCALING_AGENTS),
                        help="crowd sizes, comma-separated")
    args = parser.parse_args()
    for method in ("gut_fc", "qmix_pc", "scripted"):
        episodes(args.episodes, method)
    scaling(args.steps, tuple(int(a) for a in args.agents.split(",")))


if __name__ == "__main__":
    main()
