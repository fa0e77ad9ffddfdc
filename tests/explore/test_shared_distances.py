"""One explorer-alien distance matrix per set of positions answers every query of a step
exactly as each query's own computation did (ties, masks and the radius's edge included)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from conftest import scenario

from gutlab.domain import Episode
from gutlab.explore import nearby
from gutlab.explore.decide import perceived_pairs
from gutlab.explore.domain import ExploreDomain, _aliens_sense
from gutlab.explore.methods import alien_senses


def _layouts(seed, count=80):
    """Random layouts with random alive masks: on a coarse grid (exact ties, pairs exactly
    at integer radii) and continuous."""
    rng = np.random.default_rng(seed)
    for k in range(count):
        n, m = int(rng.integers(0, 30)), int(rng.integers(0, 30))
        if k % 2:
            p, q = rng.integers(0, 12, (n, 2)) * 1.0, rng.integers(0, 12, (m, 2)) * 1.0
        else:
            p, q = rng.random((n, 2)) * 40, rng.random((m, 2)) * 40
        yield p, q, rng.random(n) < 0.8, rng.random(m) < 0.8


def _subset_pairs(p, q, rows, columns, radius, squared):
    """What the perception code computed before: a query on the alive subsets, mapped back."""
    i_ids, j_ids = np.flatnonzero(rows), np.flatnonzero(columns)
    i, j = nearby.pairs_within(p[i_ids], q[j_ids], radius, squared=squared)
    return i_ids[i], j_ids[j]


@pytest.mark.parametrize("radius", [-1.0, 0.0, 3.0, 5.0, 12.0])
@pytest.mark.parametrize("squared", [False, True])
def test_pairs_in_the_shared_matrix_equal_a_query_on_the_alive_agents(radius, squared,
                                                                      monkeypatch):
    layouts = list(_layouts(2))
    shared = [nearby.dense_squares(p, q) for p, q, _, _ in layouts]
    monkeypatch.setattr(nearby, "DENSE_PAIRS", 0)  # the reference through k-d trees
    for (p, q, rows, columns), squares in zip(layouts, shared, strict=True):
        for (a, b, ra, cb, sq) in ((p, q, rows, columns, squares),
                                   (q, p, columns, rows, squares.T)):
            got = nearby.pairs_in(sq, radius, ra, cb, squared=squared)
            want = _subset_pairs(a, b, ra, cb, radius, squared)
            assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
            if not squared:
                again = nearby.pairs_in(sq, radius, ra, cb, distances=np.sqrt(sq))
                assert all(np.array_equal(x, y) for x, y in zip(again, want, strict=True))


def test_nearest_in_the_shared_matrix_equals_its_own_query():
    for p, q, _, some in _layouts(3):
        distances = np.sqrt(nearby.dense_squares(p, q))
        for allowed in (some, np.ones(len(q), dtype=bool)):  # and every column allowed
            for d, a, b in ((distances, p, q), (distances.T, q, p)):
                mask = allowed if d is distances else np.ones(len(p), dtype=bool)
                got, want = nearby.nearest_in(d, mask), nearby.nearest(a, b, mask)
                assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])


def test_a_world_too_large_for_a_dense_matrix_shares_none():
    p = np.zeros((nearby.DENSE_PAIRS + 1, 2))
    assert nearby.dense_squares(p, np.zeros((1, 2))) is None
    assert nearby.dense_squares(p[:-1], np.zeros((1, 2))) is not None


def _world_mid_episode(method="qmix_pc", steps=400, seed=0):
    sc = scenario()
    rng = np.random.default_rng(seed)
    domain = ExploreDomain()
    world = domain.make_world(sc.raw, {"name": method}, game=None, rng=rng)
    episode = Episode(domain, world, rng=rng)
    for _ in range(steps):
        if episode.done:
            break
        episode.step()
    return world


def test_the_world_recomputes_its_matrix_when_anyone_moves_and_hands_it_read_only():
    world = _world_mid_episode(steps=50)
    first = world.pair_squares()
    assert world.pair_squares() is first and not first.flags.writeable
    assert not world.pair_distances().flags.writeable
    world.aliens.pos[3] += (7.0, -2.0)  # any change of a position, however it is made
    moved = world.pair_squares()
    diff = world.explorers.pos[:, None, :] - world.aliens.pos[None, :, :]
    assert np.array_equal(moved, np.einsum("ijk,ijk->ij", diff, diff))
    assert np.array_equal(world.pair_distances(), np.sqrt(moved))
    with pytest.raises(ValueError):
        world.view().pair_squares[0, 0] = 0.0  # a method cannot change the world's matrix


@pytest.mark.parametrize("seed", range(3))
def test_perception_through_the_view_equals_perception_without_the_matrix(seed):
    """Mid-fight views (some agents dead or retreated): explorers' and aliens' senses from
    the world's matrix equal the range queries on the positions."""
    world = _world_mid_episode(steps=300 + 200 * seed, seed=seed)
    view = world.view()
    bare = replace(view, pair_squares=None, pair_distances=None)
    assert view.pair_squares is not None
    for got, want in ((perceived_pairs(view), perceived_pairs(bare)),
                      (_aliens_sense(view, 30.0), _aliens_sense(bare, 30.0))):
        assert all(np.array_equal(x, y) for x, y in zip(got, want, strict=True))
    got, want = alien_senses(view, 30.0), alien_senses(bare, 30.0)
    assert np.array_equal(got.alien, want.alien)
    assert np.array_equal(got.explorer, want.explorer)


@pytest.mark.parametrize("reach", [-1.0, 0.0, 4.0, 12.0])
def test_victims_from_the_shared_matrix_equal_the_sorted_pairs_pick(reach, monkeypatch):
    """Combat's victims read straight from the matrix (target if within reach and allowed,
    else the nearest allowed, lowest id among equals) are the pairs' pick, for both sides."""
    from gutlab.explore.world import _pick_victims

    layouts = list(_layouts(4))
    shared = [np.sqrt(nearby.dense_squares(p, q)) for p, q, _, _ in layouts]
    monkeypatch.setattr(nearby, "DENSE_PAIRS", 0)  # the reference pairs through k-d trees
    rng = np.random.default_rng(5)
    for (p, q, rows, columns), distances in zip(layouts, shared, strict=True):
        for a, b, allowed, enemies, d in ((p, q, rows, columns, distances),
                                          (q, p, columns, rows, distances.T)):
            target = rng.integers(-2, len(b) + 2, len(a))
            got = nearby.victims_in(d, reach, allowed, enemies, target)
            i, j, dist = nearby.close_pairs(a, b, reach)
            want = _pick_victims(i, j, dist, reach, allowed, enemies, target, len(a))
            assert np.array_equal(got, want), (reach, target, got, want)
