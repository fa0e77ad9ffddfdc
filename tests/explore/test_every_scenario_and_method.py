"""Every E1 and E2 scenario runs with every Explore method and information model (short)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from gutlab.explore.domain import ExploreDomain
from gutlab.explore.scenario import load_scenario
from gutlab.tree import load_game

CONF = Path(__file__).resolve().parents[2] / "conf"
SCENARIOS = ["explore_20v30", "explore_20v25", "explore_25v25", "explore_25v20",
             "explore_30v20", "explore_obstacles"]
METHODS = ["gut_nc", "qmix_pc", "gut_pc", "gut_fc"]


@pytest.fixture(scope="module")
def tree():
    return load_game(yaml.safe_load((CONF / "game" / "explore.yaml").read_text()),
                     source="explore.yaml")


def test_the_brief_scenarios_exist():
    found = {p.stem for p in (CONF / "scenario").glob("explore_*.yaml")}
    assert set(SCENARIOS) <= found


# E1 runs every method with complete information; E2 pairs the information models with GUT (FC)
CASES = [(method, "complete") for method in METHODS] + [
    ("gut_fc", information) for information in ("linear", "polynomial")]


@pytest.mark.parametrize(("method", "information"), CASES)
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_runs(tree, scenario, method, information):
    mapping = dict(load_scenario(scenario).raw)
    mapping["max_steps"] = 40
    mapping["information"] = information
    method_config = yaml.safe_load((CONF / "method" / f"{method}.yaml").read_text())
    row = ExploreDomain().run(mapping, method_config, game=tree, rng=np.random.default_rng(0))
    assert row["outcome"] in ("win", "loss", "timeout")
    assert 1 <= row["steps"] <= 40
    assert row["information"] == information and row["method"] == method
    assert row["system_energy_cost"] > 0  # they moved: every move is charged
