"""The reference policies run in every domain from the same method file (profile: any)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

from gutlab.domain import domain
from gutlab.robotarium.scenario import scenario_mapping

ROOT = Path(__file__).resolve().parents[1]


def robotarium(method: str, seed: int) -> dict:
    return domain("robotarium").run(scenario_mapping("1v2"), {"name": method, "profile": "any"},
                                    game=None, rng=np.random.default_rng(seed))


def test_patrol_never_engages_on_the_robotarium():
    row = robotarium("patrol", 0)
    assert row["decision_mix"] == {} and row["attack_share"] is None


def test_random_posture_draws_every_composite_strategy_on_the_robotarium():
    mix: dict[str, int] = {}
    for seed in range(4):
        for path, count in robotarium("random_posture", seed)["decision_mix"].items():
            mix[path] = mix.get(path, 0) + count
    assert len(mix) == 4  # attack/defend x change_speed/change_direction


def test_one_method_file_validates_for_both_domains(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    for scenario in ("explore_25v25", "robotarium_1v1"):
        for method in ("patrol", "random_posture"):
            done = subprocess.run([sys.executable, "-m", "gutlab", "validate",
                                   f"scenario={scenario}", f"method={method}"],
                                  capture_output=True, text=True, cwd=tmp_path, timeout=120,
                                  env=env)
            assert done.returncode == 0, done.stderr


def test_patrol_fires_at_nobody_in_explore():
    """``patrol`` ignores the aliens: it never attacks, so at 20v30 it cannot clear the guard
    radius by attrition (before the hold-fire rule it won this seed, 13 explorers lost)."""
    from gutlab.explore.scenario import load_scenario

    sc = load_scenario("explore_20v30")
    row = domain("explore").run(sc.raw, {"name": "patrol", "profile": "any"}, game=None,
                                rng=np.random.default_rng(101))
    assert row["explorer_attacks"] == 0 and row["alien_attacks"] > 0
    assert row["outcome"] != "win"
