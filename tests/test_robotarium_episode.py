"""The minimal Robotarium episode: rows are well formed and every script would be accepted.

The safety claims are judged by the kinematics profile (itself checked against recorded
official trajectories); the bookkeeping claims by the brief's definitions (time = steps x
0.033 s, costs = initial minus remaining, a loss is exactly the end condition of §8).
"""

from __future__ import annotations

import numpy as np
import pytest

from gutlab.errors import GutlabError
from gutlab.robotarium.episode import (
    SCENARIOS,
    STRATEGIES,
    _greedy_scores,
    _State,
    run_episode,
    scenario_config,
)

KEYS = {
    "scenario",
    "method",
    "outcome",
    "steps",
    "time",
    "lost_explorers",
    "energy_cost",
    "hp_cost",
    "errors",
    "verdict",
}


@pytest.mark.parametrize("name", sorted(SCENARIOS))
@pytest.mark.parametrize("method", ["random", "greedy"])
def test_episode_row_is_consistent_and_accepted(name: str, method: str) -> None:
    row = run_episode({"name": name}, method, np.random.default_rng(11))
    n_e = SCENARIOS[name]["n_explorers"]
    assert set(row) == KEYS
    assert row["errors"] == {"boundary": 0, "collision": 0, "actuator": 0}
    assert row["verdict"] == "accepted"
    assert row["outcome"] in {"win", "loss", "timeout"}
    assert 0 < row["steps"] <= 5000
    assert row["time"] == pytest.approx(row["steps"] * 0.033)
    assert 0 <= row["lost_explorers"] <= n_e
    # energy: 0.1 % of 100 per moving step and explorer, so at most 0.1 x steps x n_e
    assert 0 < row["energy_cost"] <= 0.1 * row["steps"] * n_e + 1e-9
    assert 0 <= row["hp_cost"] <= 100.0 * n_e
    if row["outcome"] == "loss":
        assert row["lost_explorers"] == (1 if n_e == 1 else n_e)
        assert row["hp_cost"] >= 100.0 * row["lost_explorers"] - 1e-9
    if row["outcome"] == "win":
        assert row["lost_explorers"] < n_e


def test_episode_is_reproducible_from_the_generator() -> None:
    first = run_episode({"name": "1v2"}, "random", np.random.default_rng(5))
    again = run_episode({"name": "1v2"}, "random", np.random.default_rng(5))
    assert first == again


def test_iteration_limit_gives_a_timeout() -> None:
    row = run_episode({"name": "4v3", "max_steps": 40}, "greedy", np.random.default_rng(0))
    assert row["outcome"] == "timeout"
    assert row["steps"] == 40


def test_greedy_prefers_defend_and_speed_for_equal_teams() -> None:
    """By hand: defend's ability ratio 0.0222/0.0143 beats attack's 0.0111/0.0107, and
    running at the boosted speed shortens the exposure, so defend+speed has the top W·HP."""
    config = scenario_config({"name": "1v1"})
    state = _State(
        poses=np.zeros((3, 2)),
        energy=np.array([100.0, 100.0]),
        hp=np.array([100.0, 150.0]),
        alive=np.ones(2, dtype=bool),
        alien_mode=np.ones(1, dtype=bool),
        perceived=frozenset({1}),
    )
    scores = _greedy_scores(config, state, 1)
    assert STRATEGIES[int(np.argmax(scores))] == ("defend", "speed")
    # W ratios: with m/n = 1 the level-1 row sums are 200 · (own/other ability ratio)
    attack_w = 200.0 * 0.0111 / 0.0107
    defend_w = 200.0 * 0.0222 / 0.0143
    by_name = dict(zip(STRATEGIES, scores, strict=True))
    ratio = by_name["defend", "speed"] / by_name["attack", "speed"]
    assert ratio == pytest.approx(defend_w / attack_w)


@pytest.mark.parametrize(
    ("scenario", "method", "fragment"),
    [
        ({"name": "1v3"}, "random", "1v1"),
        ({"name": "1v1", "sensign": 0.3}, "random", "sensing"),
        ({}, "random", "name"),
        ({"name": "1v1"}, "gready", "greedy"),
    ],
)
def test_bad_requests_raise_gutlab_error(scenario: dict, method: str, fragment: str) -> None:
    with pytest.raises(GutlabError) as excinfo:
        run_episode(scenario, method, np.random.default_rng(0))
    assert fragment in str(excinfo.value)
