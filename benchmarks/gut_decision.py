"""Benchmark: one three-level explore decision, with and without the caches, vs raw pygambit.

Prints median times over a set of varied states and the framework's overhead as a ratio to
solving the same sub-games directly with pygambit (``Game.from_arrays`` + ``lp_solve``), for
the paper's explore tree and for explore_fitted, the game GUT methods play by default. A
state met before costs a decision lookup; with the decision memo cleared, its sub-games are
found by their inputs (nothing built); with that store cleared too, the matrices are rebuilt
and every solution comes from the matrix cache. Timing starts once the tree has decided
every state often enough for a long run's steady state: its levels' cell code compiled
(``gutlab.tree.CELLWISE_AFTER_BUILDS``; older code has none, and warms up the same way).
Run: ``python benchmarks/gut_decision.py [--states 40] [--repeats 5] [--game explore]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from pathlib import Path

import numpy as np
import pygambit
import yaml

import gutlab.tree
from gutlab.solve import solve_zero_sum
from gutlab.tree import load_game

ROOT = Path(__file__).resolve().parent.parent


def states(count: int, rng: np.random.Generator) -> list[dict]:
    out = []
    for _ in range(count):
        state = {"n": float(rng.integers(1, 30)), "m": float(rng.integers(1, 30)),
                 "e_e": float(rng.uniform(20, 100)), "e_a": float(rng.uniform(20, 150))}
        # where each target strategy's alien and explorer are: the level's observed bindings
        for binding in ("ax", "ay", "bx", "by"):
            for rule in ("nearest", "lowest", "highest"):
                state[f"who.{rule}.{binding}"] = float(rng.uniform(-30, 30))
        out.append(state)
    return out


def median_us(samples: list[float]) -> float:
    return statistics.median(samples) * 1e6


def raw_gambit(matrix: np.ndarray) -> None:
    game = pygambit.Game.from_arrays(matrix, -matrix)
    pygambit.nash.lp_solve(game, rational=False)


GAMES = ("explore", "explore_fitted")
"""The trees timed: the paper's forms, and the fitted game GUT methods play by default."""


def measure(n_states: int = 40, repeats: int = 5, *, show: bool = True,
            game: str = "explore") -> dict[str, float]:
    """The figures of ``game`` (medians, µs): ``miss``, ``raw_gambit``, ``matrix_cache_hit``
    (a decision on a state whose sub-games were all solved before, with the matrices rebuilt:
    the decision memo and the tree's store of sub-games by inputs cleared), ``input_hit``
    (the same state with only the decision memo cleared: every sub-game found by its
    inputs, nothing built) and ``decision_lookup`` (the very same state again)."""
    config = yaml.safe_load((ROOT / "conf" / "game" / f"{game}.yaml").read_text())
    tree = load_game(config, source=f"{game}.yaml")
    cases = states(n_states, np.random.default_rng(0))
    builds = getattr(gutlab.tree, "CELLWISE_AFTER_BUILDS", 0) + 1  # a level's, to compile
    for _ in range(math.ceil(builds / len(cases))):  # the root level is built once a state
        for state in cases:
            tree._memo.clear()
            tree._built.clear()
            tree.solve(state)

    miss, memo_hit, cache_hit, input_hit, raw = [], [], [], [], []
    mixed_ours, mixed_raw = [], []
    mixed = total = 0
    for state in cases:
        for _ in range(repeats):
            tree.cache.clear()
            tree._memo.clear()
            tree._built.clear()
            start = time.perf_counter()
            decision = tree.solve(state)
            miss.append(time.perf_counter() - start)

            tree._memo.clear()  # matrices rebuilt, every sub-game found in the matrix cache
            tree._built.clear()
            start = time.perf_counter()
            tree.solve(state)
            cache_hit.append(time.perf_counter() - start)

            tree._memo.clear()  # every sub-game found by its inputs
            start = time.perf_counter()
            tree.solve(state)
            input_hit.append(time.perf_counter() - start)

            start = time.perf_counter()  # the same state again: one lookup
            tree.solve(state)
            memo_hit.append(time.perf_counter() - start)

            signed = [(1 if sub.objective == "max" else -1) * sub.matrix
                      for sub in decision.subgames]
            start = time.perf_counter()
            for matrix in signed:
                raw_gambit(matrix)
            raw.append(time.perf_counter() - start)

            for sub, matrix in zip(decision.subgames, signed, strict=True):
                if sub.solution.pure:
                    continue  # the adapter's own cost: games that do reach Gambit
                start = time.perf_counter()
                solve_zero_sum(matrix)
                mixed_ours.append(time.perf_counter() - start)
                start = time.perf_counter()
                raw_gambit(matrix)
                mixed_raw.append(time.perf_counter() - start)

        total += len(decision.subgames)
        mixed += sum(not sub.solution.pure for sub in decision.subgames)

    figures = {"miss": median_us(miss), "raw_gambit": median_us(raw),
               "matrix_cache_hit": median_us(cache_hit), "input_hit": median_us(input_hit),
               "decision_lookup": median_us(memo_hit)}
    if not show:
        return figures
    print(f"{game} tree, {len(cases)} states x {repeats} repeats; "
          f"{total / len(cases):.1f} sub-games per decision, {mixed / total:.0%} mixed")
    print(f"  cache miss (build + saddle check + gambit):   {median_us(miss):9.1f} us")
    print(f"  raw pygambit on the same sub-games:            {median_us(raw):9.1f} us")
    print(f"  overhead ratio, miss / raw gambit:             {median(miss) / median(raw):9.2f} x")
    if mixed_ours:
        print(f"  one mixed sub-game, solve_zero_sum / raw:      {median_us(mixed_ours):7.1f} /"
              f" {median_us(mixed_raw):.1f} us = {median(mixed_ours) / median(mixed_raw):.2f} x")
    print(f"  matrix cache hit (matrices rebuilt):           {median_us(cache_hit):9.1f} us")
    print(f"  same inputs (sub-games by inputs, no build):   {median_us(input_hit):9.1f} us")
    print(f"  repeated state (decision lookup):              {median_us(memo_hit):9.2f} us")
    return figures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--states", type=int, default=40)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--game", choices=GAMES, action="append",
                        help="a tree to time (repeatable; default: every one of GAMES)")
    args = parser.parse_args()
    for game in args.game or GAMES:
        measure(args.states, args.repeats, game=game)


def median(samples: list[float]) -> float:
    return statistics.median(samples)


if __name__ == "__main__":
    main()
