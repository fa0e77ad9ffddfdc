"""Episodes end as the rules say, rows are complete, and seeds alone decide the outcome."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import random_aliens, scenario

from gutlab.explore.episode import Episode, run_episode, scripted_aliens, scripted_decider
from gutlab.explore.metrics import aggregate
from gutlab.explore.world import normalise_alien_actions


def _row(seed: int, name: str = "explore_25v25", **kw):
    sc = scenario(name, max_steps=kw.pop("max_steps", 300))
    return run_episode(
        sc, scripted_decider("attack", 2), random_aliens, rng=np.random.default_rng(seed), seed=seed
    )


@pytest.mark.parametrize("name", ["explore_25v25", "explore_obstacles"])
def test_same_seed_same_row_different_seed_differs(name):
    a, b, c = _row(7, name), _row(7, name), _row(8, name)
    assert a == b
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    assert a != c


def test_rng_must_be_a_generator():
    with pytest.raises(TypeError):
        Episode(scenario(), scripted_decider(), None, rng=np.random.RandomState(0))


def test_unopposed_team_wins_in_straight_line_time():
    sc = scenario(aliens={"count": 0})
    ep = Episode(sc, scripted_decider(), None, rng=np.random.default_rng(0))
    front = np.linalg.norm(ep.world.explorers.pos - sc.treasure, axis=1).min()
    while not ep.done:
        ep.step()
    row = ep.row()
    assert row["outcome"] == "win" and row["won"]
    straight = (front - sc.treasure_radius) / (sc.explorers.speed * sc.dt)
    assert straight <= row["steps"] <= 1.1 * straight + 5
    assert row["explorers_lost"] == 0 and row["system_hp_cost"] == 0
    assert row["system_energy_cost"] == pytest.approx(0.015 * row["steps"] * 25, rel=0.05)


def test_timeout_is_its_own_outcome():
    sc = scenario(max_steps=20)
    row = run_episode(
        sc, scripted_decider(), scripted_aliens("defend"), rng=np.random.default_rng(0)
    )
    assert row["outcome"] == "timeout" and not row["won"] and row["steps"] == 20


def test_row_is_json_and_aggregates():
    rows = [_row(s, max_steps=150) for s in range(3)]
    for r in rows:
        json.dumps(r, allow_nan=False)
        for key in (
            "outcome",
            "steps",
            "system_energy_cost",
            "system_hp_cost",
            "explorers_lost",
            "aliens_killed",
            "explorer_avg_hp_cost",
            "explorers_lost_per_alien_killed",
            "hp_cost_per_alien_killed",
            "seed",
        ):
            assert key in r
    summary = aggregate(rows + [dict(rows[0], won=True, outcome="win")])
    assert summary["trials"] == 4 and summary["win_rate"] == pytest.approx(0.25)
    assert summary["energy_cost_per_win"] == pytest.approx(
        np.mean([r["system_energy_cost"] for r in rows + rows[:1]]) / 0.25
    )


def test_alien_action_shapes():
    modes, targets = normalise_alien_actions([("attack", 2), "flee", {"mode": "defend"}], 3)
    assert modes.tolist() == [1, 4, 2] and targets.tolist() == [2, -1, -1]
    modes, _ = normalise_alien_actions({"mode": ["patrol", "dependent"], "target": [-1, -1]}, 2)
    assert modes.tolist() == [0, 3]
    with pytest.raises(ValueError):
        normalise_alien_actions(["dance"], 1)


def test_redecide_every_changes_a_gutlab_run_episode():
    """decisions.redecide_every=0 and =3 once gave identical rows (the Planner ignored it)."""
    import yaml

    from gutlab.explore.domain import ExploreDomain
    from gutlab.explore.scenario import load_scenario
    from gutlab.paths import config_file

    method = yaml.safe_load(config_file("method", "gut_fc").read_text())
    rows = {}
    for every in (0, 3):
        mapping = dict(load_scenario("explore_25v25").raw)
        mapping["decisions"] = {**mapping["decisions"], "redecide_every": every}
        rows[every] = ExploreDomain().run(mapping, method, game=None,
                                          rng=np.random.default_rng(0))
    assert rows[3]["decisions"] > rows[0]["decisions"]
    assert rows[3]["communication_rounds"] > rows[0]["communication_rounds"]
