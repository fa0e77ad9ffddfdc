"""The Explore rules of issue 11: a win secures the treasure, a still world is a stalemate,
a split engages several aliens, the reference policies run, and the information models draw
from their own stream."""

from __future__ import annotations

import numpy as np
import pytest

from gutlab.explore.domain import ExploreDomain
from gutlab.explore.episode import run_episode
from gutlab.explore.methods import CompletePredictor
from gutlab.explore.scenario import load_scenario
from gutlab.explore.types import GroupOrder
from gutlab.explore.world import ExploreWorld
from gutlab.registry import REGISTRIES

TREASURE = np.array([500.0, 600.0])  # explore_base.yaml


def small_world(explorers: int = 1, aliens: int = 1, **overrides) -> ExploreWorld:
    sc = load_scenario("explore_25v25", {"explorers": {"count": explorers},
                                         "aliens": {"count": aliens}, **overrides})
    return ExploreWorld(sc, np.random.default_rng(0))


def test_a_win_needs_the_treasure_free_of_active_aliens_within_the_guard_radius():
    world = small_world()
    guard = world.scenario.goal.guard_radius
    world.explorers.pos[0] = TREASURE + [3.0, 0.0]
    world.aliens.pos[0] = TREASURE + [guard - 1.0, 0.0]  # within the guard radius: contested
    assert not world.secured
    world.aliens.pos[0] = TREASURE + [guard + 1.0, 0.0]
    assert world.secured
    world.aliens.pos[0] = TREASURE + [5.0, 0.0]
    world.aliens.retreated[0] = True  # out of action: it no longer guards
    assert world.secured
    world.explorers.pos[0] = TREASURE + [11.0, 0.0]  # outside the treasure radius (10)
    assert not world.secured


def test_a_world_where_nothing_moves_or_fights_ends_as_a_stalemate():
    sc = load_scenario("explore_25v25", {
        "explorers": {"count": 3}, "max_steps": 1000,
        "aliens": {"count": 1, "perception": 1, "spawn": {"center": [900, 900],
                                                          "half_size": [0, 0]},
                   "patrol": {"amplitude": 0}}})
    hold = GroupOrder((0, 1, 2), "defend", 0, 1)  # defend holds (advance 0): no marching
    row = run_episode(sc, lambda view, rng: [hold], lambda view, rng: None,
                      rng=np.random.default_rng(0))
    assert row["outcome"] == "stalemate"
    assert sc.stalemate_steps < row["steps"] < 300  # the formation settles, then 100 still steps


def test_a_split_engages_several_aliens():
    world = small_world(explorers=6, aliens=3)
    members = tuple(range(6))
    world.set_orders([GroupOrder(members, "attack", 2, 3, also=(0, 1))])
    targets = {int(world.explorers.target[list(sub.members)][0])
               for sub in world.plan.orders[0].subgroups}
    assert targets == {0, 1, 2}
    world.set_orders([GroupOrder(members, "attack", 2, 2)])  # no other alien ranked: one target
    assert set(world.explorers.target.tolist()) == {2}


def episode(method: str, seed: int, **scenario) -> dict:
    sc = load_scenario("explore_25v25", {"max_steps": 400, **scenario})
    return ExploreDomain().run(sc.raw, {"name": method}, game=None,
                               rng=np.random.default_rng(seed))


def test_the_patrol_reference_never_engages():
    row = episode("patrol", 0)
    assert row["attack_share"] == 0 and row["decision_mix"] == {}
    assert row["mean_groups"] == 1


def test_the_random_posture_reference_plays_every_level_at_random():
    paths = set()
    for seed in range(3):
        paths |= set(episode("random_posture", seed)["decision_mix"])
    assert len(paths) >= 4  # 2 x 3 x 3 paths: random play shows many of them
    assert all(len(path.split(">")) == 3 for path in paths)


class TruthWithDraws(CompletePredictor):
    """The true values, after drawing from the predictor's generator like a noisy model."""

    def __call__(self, view, aliens, *, rng=None):
        rng.standard_normal((2, len(aliens)))
        return super().__call__(view, aliens, rng=rng)


@pytest.fixture(scope="module")
def truth_with_draws():
    name = "truth_with_draws"
    if name not in REGISTRIES["predictor"]:
        REGISTRIES["predictor"].register(name, TruthWithDraws())
    return name


def test_a_predictor_that_returns_the_truth_gives_the_complete_information_rows(
        truth_with_draws):
    for seed in (0, 1):
        complete = episode("gut_pc", seed, information="complete")
        drawn = episode("gut_pc", seed, information=truth_with_draws)
        assert drawn["information"] == truth_with_draws
        drawn["information"] = "complete"
        assert drawn == complete  # its draws shift nothing else: common random numbers
