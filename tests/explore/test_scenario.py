"""Scenario files load, carry the brief's numbers, and bad input fails with a clear ConfigError."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from gutlab.errors import ConfigError
from gutlab.explore.scenario import SCENARIO_DIR, load_scenario, scenario_from_mapping

RATIOS = {
    "20v30": (20, 30),
    "25v25": (25, 25),
    "30v20": (30, 20),
    "20v25": (20, 25),
    "25v20": (25, 20),
}


@pytest.mark.parametrize("ratio", sorted(RATIOS))
def test_ratio_files_only_change_counts(ratio):
    sc = load_scenario(f"explore_{ratio}")
    base = load_scenario("explore_base")
    assert (sc.explorers.count, sc.aliens.count) == RATIOS[ratio]
    assert sc.profile == "explore" and sc.alien_policy == "random"
    assert sc.explorers.costs == base.explorers.costs and sc.aliens.costs == base.aliens.costs
    assert sc.obstacles == ()


def test_brief_numbers():
    sc = load_scenario("explore_25v25")
    e, a = sc.explorers, sc.aliens
    assert (e.costs.move, e.costs.communicate, e.costs.attack, e.costs.attacked) == (
        0.015,
        0.006,
        0.01,
        0.15,
    )
    assert (a.costs.move, a.costs.attack, a.costs.attacked) == (0.015, 0.03, 0.05)
    assert (e.radius, e.speed, e.perception, e.attack_range, e.communication) == (
        3,
        10,
        15,
        12,
        1000,
    )
    assert (a.radius, a.speed, a.flee_factor, a.perception, a.attack_range) == (5, 5, 3, 30, 10)
    assert e.retreat_hp == a.retreat_hp == 10
    assert sc.arena.tolist() == [1000, 1000]
    assert np.linalg.norm(sc.treasure - sc.start) == pytest.approx(200)


def test_obstacle_scenario():
    sc = load_scenario("explore_obstacles")
    assert (sc.explorers.count, sc.aliens.count) == (25, 25)
    assert len(sc.obstacles) == 2 and sc.alien_policy == "greedy"


def test_hydra_compose_matches_loader():
    from hydra import compose, initialize_config_dir

    conf = str(Path(SCENARIO_DIR).parent)
    with initialize_config_dir(config_dir=conf, version_base=None):
        cfg = compose(overrides=["+scenario=explore_20v30"])
    composed = scenario_from_mapping(cfg.scenario, file="hydra")
    assert composed.raw == load_scenario("explore_20v30").raw


def _base() -> dict:
    return dict(load_scenario("explore_base").raw)


def test_unknown_key_suggests():
    data = _base()
    data["explorers"] = {**data["explorers"], "sped": 3}
    with pytest.raises(ConfigError) as err:
        scenario_from_mapping(data, file="x.yaml")
    text = str(err.value)
    assert "x.yaml" in text and "explorers.sped" in text and "speed" in text


def test_bad_value_names_key():
    data = _base()
    data["aliens"] = {**data["aliens"], "speed": -1}
    with pytest.raises(ConfigError, match="aliens.speed"):
        scenario_from_mapping(data, file="x.yaml")


def test_missing_key():
    data = _base()
    del data["dt"]
    with pytest.raises(ConfigError, match="dt: missing key"):
        scenario_from_mapping(data)


def test_concave_obstacle_rejected():
    data = _base()
    data["obstacles"] = [[[0, 0], [100, 0], [50, 10], [100, 100], [0, 100]]]
    with pytest.raises(ConfigError, match="not convex"):
        scenario_from_mapping(data)


def test_unknown_scenario_name():
    with pytest.raises(ConfigError, match="explore_25v25"):
        load_scenario("explore_25v52")


@pytest.mark.parametrize("key", ["communication", "costs.communicate"])
def test_aliens_have_no_communication_keys(key):
    data = _base()
    data["aliens"] = copy.deepcopy(data["aliens"])
    *parents, last = key.split(".")
    target = data["aliens"]
    for part in parents:
        target = target[part]
    target[last] = 0  # aliens do not communicate (brief §5): a knob here would do nothing
    with pytest.raises(ConfigError, match="unknown key") as err:
        scenario_from_mapping(data, file="s.yaml")
    assert err.value.key == f"aliens.{key}"
