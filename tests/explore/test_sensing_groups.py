"""Partial communication's kept groups when links come and go without a graph search: a
broken link splits a group unless its two ends still share a neighbour, and a link between
two groups merges them (each checked against a fresh search of the sensing graph)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from gutlab.explore import nearby
from gutlab.explore.decide import communication_groups
from gutlab.explore.methods import SensingGroups

RADIUS = 10.0


def _view(points):
    positions = np.array(points, dtype=float)
    return SimpleNamespace(explorer_pos=positions, explorer_alive=np.ones(len(positions), bool),
                           perception=RADIUS, communication=RADIUS + 5.0)


def _follow(layouts):
    """Groups along the layouts (small moves: no new search after the first) and a fresh
    search's for each."""
    groups = SensingGroups()
    got = [groups(_view(points)) for points in layouts]
    assert groups.searches == 1  # the links were followed, not searched
    return got, [communication_groups("partial", _view(points)) for points in layouts]


def test_a_broken_link_with_no_shared_neighbour_splits_the_group():
    got, want = _follow([[(0, 0), (9, 0), (18, 0)], [(0, 0), (9, 0), (19.5, 0)]])
    assert got == want == [[(0, 1, 2)], [(0, 1), (2,)]]


def test_a_broken_link_whose_ends_share_a_neighbour_keeps_the_group():
    got, want = _follow([[(0, 0), (9, 0), (4.5, 4)], [(0, 0), (10.5, 0), (4.5, 4)]])
    assert got == want == [[(0, 1, 2)], [(0, 1, 2)]]


def test_a_link_between_two_groups_merges_them():
    got, want = _follow([[(0, 0), (9, 0), (19.5, 0)], [(0, 0), (9, 0), (18, 0)]])
    assert got == want == [[(0, 1), (2,)], [(0, 1, 2)]]


def test_links_coming_and_going_inside_groups_keep_them():
    layouts = [[(0, 0), (9, 0), (4.5, 4), (40, 0), (49, 0)],
               [(0, 0), (10.5, 0), (4.5, 4), (40, 0), (49, 0)],   # 0-1 broken, via 2
               [(0, 0), (9.5, 0), (4.5, 4), (40, 0), (49.5, 0)],  # 0-1 back
               [(0, 0), (9.5, 0), (4.5, 4), (40, 0), (50.5, 0)]]  # 3-4 broken: split
    got, want = _follow(layouts)
    assert got == want
    assert got[-1] == [(0, 1, 2), (3,), (4,)]


@pytest.mark.parametrize("dense", [True, False])
def test_kept_groups_of_a_jostling_team_equal_a_search_every_step(dense, monkeypatch):
    """Links measured in the team's dense matrix or pair by pair (a team too large for the
    matrix) keep the groups a search every step gives."""
    if not dense:
        monkeypatch.setattr(nearby, "DENSE_PAIRS", 0)
    rng = np.random.default_rng(7)
    positions = rng.uniform(0, 50, (20, 2))
    groups = SensingGroups()
    for step in range(300):
        positions = positions + np.array([1.0, 0.5]) + rng.normal(0, 0.3, positions.shape)
        view = _view(positions.copy())
        assert groups(view) == communication_groups("partial", view), step
    assert groups.searches < 100
