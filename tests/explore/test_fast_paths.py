"""The step's shortcuts give exactly what the general code they stand in for gives."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from gutlab.explore.behaviour import clip, row_norms
from gutlab.explore.decide import subgroups
from gutlab.explore.methods import AlienOrders, _components
from gutlab.explore.scenario import load_scenario
from gutlab.explore.world import ExploreWorld, normalise_alien_actions


def test_alien_orders_read_from_their_arrays_equal_their_pairs_read_one_by_one():
    rng = np.random.default_rng(0)
    for _ in range(300):
        k, m = int(rng.integers(0, 12)), int(rng.integers(0, 12))
        orders = AlienOrders(rng.choice(np.array(["patrol", "attack", "defend", "flee"]), k),
                             rng.integers(-1, 10, k))
        fast = normalise_alien_actions(orders, m)
        pairs = normalise_alien_actions(list(orders), m)  # the sequence form, item by item
        for got, want in zip(fast, pairs, strict=True):
            assert np.array_equal(got, want) and got.dtype == want.dtype


@pytest.mark.parametrize("seed", range(3))
def test_components_of_the_links_equal_the_sensing_graph_groups(seed):
    rng = np.random.default_rng(seed)
    for _ in range(200):
        n = int(rng.integers(0, 30))
        positions = rng.integers(0, 40, (n, 2)) * 1.0 if seed % 2 else rng.random((n, 2)) * 60
        alive = rng.random(n) < 0.8
        radius = float(rng.choice([0.0, 5.0, 10.0, 15.0]))
        ids = np.flatnonzero(alive)
        links = (cKDTree(positions[ids]).query_pairs(radius, output_type="ndarray")
                 if len(ids) > 1 else np.zeros((0, 2), dtype=int))
        assert _components(ids, links) == subgroups(positions, alive, radius)


def test_clip_and_row_norms_are_numpys_own_numbers():
    rng = np.random.default_rng(4)
    x = np.concatenate([rng.normal(0, 1e3, (500, 2)), rng.random((500, 2)) * 1e-8])
    high = np.array([700.0, 300.0])
    assert np.array_equal(clip(x, 2.0, high), np.clip(x, 2.0, high))
    assert np.array_equal(row_norms(x), np.linalg.norm(x, axis=1))


@pytest.mark.parametrize("moving_side", ["explorers", "aliens"])
def test_a_world_is_still_only_when_neither_side_moves(moving_side):
    """Either side moving alone keeps the world from being still (one side's mask must not
    stand for both); the other side stands, out of energy, far from any fight."""
    sc = load_scenario("explore_25v25", {
        "explorers": {"count": 3}, "aliens": {"count": 2, "perception": 1,
                                              "spawn": {"center": [900, 900],
                                                        "half_size": [0, 0]}}})
    world = ExploreWorld(sc, np.random.default_rng(0))
    standing = world.aliens if moving_side == "explorers" else world.explorers
    standing.energy[:] = 0.0
    for _ in range(5):
        world.step()
    mover = world.explorers if moving_side == "explorers" else world.aliens
    assert mover.moves.sum() == 5 * sc.events_per_step * len(mover.hp)  # all moved each step
    assert standing.moves.sum() == 0
    assert world.still_steps == 0
