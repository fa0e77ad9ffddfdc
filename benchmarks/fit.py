"""Benchmark ``gutlab fit``: one Explore engagement, and the default Explore fit on the cores.

Run: ``python benchmarks/fit.py [--engagements 20] [--jobs N] [--states S --samples K]``.
Prints the wall time of one engagement (the mean over ``--engagements`` of the default
design's cells) and of the whole default fit of ``conf/game/explore.yaml`` against
explore_25v25 (its ``fit:`` section, or ``--states``/``--samples``) on ``--jobs`` worker
processes (default: all cores), in a fresh temporary folder. Design target: the default
fit under 10 minutes.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from gutlab import fit
from gutlab.explore.decide import load_named_game
from gutlab.explore.domain import ExploreDomain
from gutlab.explore.scenario import compose_file
from gutlab.paths import config_file


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--engagements", type=int, default=20)
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--states", type=int, default=None)
    parser.add_argument("--samples", type=int, default=None)
    args = parser.parse_args()
    from omegaconf import OmegaConf

    game_file = config_file("game", "explore")
    game = OmegaConf.to_container(OmegaConf.load(game_file), resolve=True)
    tree = load_named_game("explore")
    scenario = compose_file(config_file("scenario", "explore_25v25"))
    domain = ExploreDomain()
    spec = fit.apply_overrides(tree.fit, {k: v for k, v in (("states", args.states),
                                                             ("samples", args.samples))
                                          if v is not None})
    states = fit.design_states(spec)
    cells = [c for i, s in enumerate(states) for p in fit.plan_state(tree, i, s)
             for c in p.cells]
    picked = cells[:: max(1, len(cells) // args.engagements)][: args.engagements]
    start = time.perf_counter()
    for cell in picked:
        domain.engage(scenario, {**tree.state, **states[cell.index]}, cell.ally_path,
                      cell.adversary_path, fit.cell_seed(spec.seed, cell, 0), spec.steps,
                      game=tree)
    one = (time.perf_counter() - start) / len(picked)
    print(f"one engagement ({spec.steps} steps at most): {one * 1000:.0f} ms "
          f"(mean of {len(picked)})")
    print(f"default fit: {spec.states} states x {len(cells) // spec.states} cells x "
          f"{spec.samples} samples = {len(cells) * spec.samples} engagements on {args.jobs} "
          f"worker(s)")
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        report = fit.run(tree, game, scenario, domain, out=Path(folder) / "fit", spec=spec,
                         jobs=args.jobs, names={"game": "explore",
                                                "scenario": "explore_25v25"})
        wall = time.perf_counter() - start
    print(f"default fit: {wall:.1f} s wall ({report['simulation_seconds']:.1f} s of "
          f"engagements), target under 600 s")
    for name, level in report["levels"].items():
        print(f"  {name} ({level['measure']}): r2 {level['r2']}, agreement "
              f"{level['agreement']}")


if __name__ == "__main__":
    main()
