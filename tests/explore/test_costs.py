"""Per-event costs are charged exactly as configured (brief §5), checked on scripted duels."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import scenario

from gutlab.explore.episode import Episode, run_episode, scripted_decider
from gutlab.explore.types import GroupOrder
from gutlab.explore.world import ExploreWorld


def _duel(**explorer):
    """One explorer and one alien 9 apart (inside both attack ranges), both standing still."""
    return scenario(
        explorers={"count": 1, "start": [500, 400], **explorer},
        aliens={
            "count": 1,
            "spawn": {"center": [500, 409], "half_size": [0, 0]},
            "patrol": {"amplitude": 0, "period": 20},
        },
        formations={"defend_advance": 0},
    )


def _hold(view, rng):
    return [GroupOrder((0,), "defend", 0, 1)]


def test_duel_costs_per_attack():
    sc = _duel()
    ep = Episode(sc, _hold, lambda view, rng: ["patrol"], rng=np.random.default_rng(0))
    for _ in range(100):
        ep.step()
    e, a = ep.world.explorers, ep.world.aliens
    assert e.attacks[0] == a.attacks[0] == 100
    assert e.moves[0] == a.moves[0] == 0 and e.comms[0] == 0  # nobody moved, lone decider
    assert e.energy[0] == pytest.approx(100 - 100 * 0.01)
    assert e.hp[0] == pytest.approx(100 - 100 * 0.15)
    assert a.energy[0] == pytest.approx(100 - 100 * 0.03)
    assert a.hp[0] == pytest.approx(100 - 100 * 0.05)


def test_each_step_charges_events_per_step_events():
    """A step stands for ``events_per_step`` Unity frames: every count and cost scales by it."""
    rows = {}
    for k in (1, 5):
        sc = scenario(
            events_per_step=k,
            explorers={"count": 1, "start": [500, 400]},
            aliens={"count": 1, "spawn": {"center": [500, 409], "half_size": [0, 0]},
                    "patrol": {"amplitude": 0, "period": 20}},
            formations={"defend_advance": 0},
        )
        ep = Episode(sc, _hold, lambda view, rng: ["patrol"], rng=np.random.default_rng(0))
        for _ in range(10):
            ep.step()
        rows[k] = ep.world.explorers, ep.world.aliens
    (e1, _), (e5, a5) = rows[1], rows[5]
    assert e5.attacks[0] == 5 * e1.attacks[0] == 50
    assert 100 - e5.hp[0] == pytest.approx(50 * 0.15)
    assert 100 - a5.hp[0] == pytest.approx(50 * 0.05)
    assert 100 - e5.energy[0] == pytest.approx(50 * 0.01)
    assert 100 - a5.energy[0] == pytest.approx(50 * 0.03)


def test_duel_ends_when_explorer_retreats():
    sc = _duel()
    hp, steps = 100.0, 0
    while hp > 10:  # the same arithmetic the world does, so float rounding cannot differ
        hp = max(hp - 0.15, 0.0)
        steps += 1
    row = run_episode(sc, _hold, lambda view, rng: ["patrol"], rng=np.random.default_rng(0))
    assert row["outcome"] == "loss" and row["steps"] == steps
    assert row["explorers_lost"] == 1 and row["explorers_retreated"] == 1
    assert row["system_hp_cost"] == pytest.approx(100 - hp)
    assert row["system_energy_cost"] == pytest.approx(steps * 0.01)
    assert row["alien_system_hp_cost"] == pytest.approx(steps * 0.05)
    assert row["aliens_killed"] == 0 and row["explorers_lost_per_alien_killed"] is None


def test_death_at_zero_hp_without_retreat():
    sc = _duel(retreat_hp=0, costs={"attacked": 25})
    row = run_episode(sc, _hold, lambda view, rng: ["patrol"], rng=np.random.default_rng(0))
    assert row["outcome"] == "loss" and row["steps"] == 4 and row["explorers_dead"] == 1
    assert row["system_hp_cost"] == pytest.approx(100)


def test_moving_and_communication_costs():
    sc = scenario(explorers={"count": 3}, aliens={"count": 0})
    world = ExploreWorld(sc, np.random.default_rng(1))
    world.set_orders([GroupOrder((0, 1, 2), "attack", -1, 1)])  # one round, three members
    world.set_orders([GroupOrder((0,), "attack", -1, 1), GroupOrder((1, 2), "attack", -1, 1)])
    for _ in range(20):
        world.step()
    e = world.explorers
    assert e.comms.tolist() == [1, 2, 2]
    expected = 100 - e.moves * 0.015 - e.comms * 0.006
    assert np.allclose(e.energy, expected)
    assert np.all(e.moves == 20)  # patrolling toward the treasure every step


def test_attack_cost_needs_energy_and_empty_stops():
    sc = _duel(energy=0.025)
    ep = Episode(sc, _hold, lambda view, rng: ["patrol"], rng=np.random.default_rng(0))
    for _ in range(5):
        ep.step()
    e = ep.world.explorers
    assert e.attacks[0] == 2  # 0.025 affords two attacks of 0.01, not a third
    assert ep.world.outcome is None  # energy 0.005 left: not yet empty
    sc = _duel(energy=0.02)
    row = run_episode(sc, _hold, lambda view, rng: ["patrol"], rng=np.random.default_rng(0))
    assert row["outcome"] == "loss" and row["explorers_depleted"] == 1


def test_invariants_over_a_fight():
    sc = scenario("explore_20v30", max_steps=400)
    ep = Episode(
        sc,
        scripted_decider("attack", 2),
        lambda v, r: ["attack"] * 30,
        rng=np.random.default_rng(3),
    )
    while not ep.done:
        ep.step()
    e, a = ep.world.explorers, ep.world.aliens
    assert e.attacks.sum() > 0 and a.attacks.sum() > 0
    c = sc.explorers.costs
    spent = e.moves * c.move + e.comms * c.communicate + e.attacks * c.attack
    assert np.allclose(e.energy, np.maximum(100 - spent, 0))
    assert np.allclose(e.hp, np.maximum(100 - e.hits * c.attacked, 0))
    ca = sc.aliens.costs
    assert np.allclose(a.energy, 100 - a.moves * ca.move - a.attacks * ca.attack)
    assert np.allclose(a.hp, np.maximum(100 - a.hits * ca.attacked, 0))
    assert e.hits.sum() == a.attacks.sum() and a.hits.sum() == e.attacks.sum()


def test_kept_order_is_not_a_new_communication_round():
    sc = scenario(explorers={"count": 3}, aliens={"count": 0})
    world = ExploreWorld(sc, np.random.default_rng(1))
    order = GroupOrder((0, 1, 2), "defend", -1, 1)
    world.set_orders([order])
    world.set_orders([order])  # the decision layer kept its order: no new round
    assert world.explorers.comms.tolist() == [1, 1, 1]
    world.set_orders([GroupOrder((0, 1, 2), "defend", -1, 1)])  # decided afresh (same content)
    assert world.explorers.comms.tolist() == [2, 2, 2]
    assert np.allclose(world.explorers.energy, 100 - 2 * 0.006)


def test_an_order_engaging_no_alien_holds_fire():
    """A patrol order (target -1) fires at nobody, even at an alien in range; it is still hit.

    The same duel under an order engaging the alien (``_hold``) attacks on every step."""
    sc = _duel()
    patrol = Episode(sc, lambda view, rng: [GroupOrder((0,), "defend", -1, 1)],
                     lambda view, rng: ["attack"], rng=np.random.default_rng(0))
    for _ in range(20):
        patrol.step()
    e, a = patrol.world.explorers, patrol.world.aliens
    assert e.attacks[0] == 0 and a.hits[0] == 0 and a.hp[0] == 100
    assert a.attacks[0] > 0 and e.hp[0] < 100
