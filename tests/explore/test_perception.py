"""Perception through range queries gives exactly the dense n x m masks it replaced, on
crowds small (every pair computed) and large (k-d trees), with agents exactly at the radius."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from gutlab.explore import nearby
from gutlab.explore.decide import perceived, perceived_pairs, sensed_by
from gutlab.explore.domain import _aliens_sense
from tests.explore.test_decide import make_view


def _crowd(rng, n, m, *, grid):
    """Integer grid positions (many pairs exactly at an integer radius) or continuous ones."""
    if grid:
        return rng.integers(0, 3 * grid, (n, 2)) * 1.0, rng.integers(0, 3 * grid, (m, 2)) * 1.0
    return rng.random((n, 2)) * 6 * grid, rng.random((m, 2)) * 6 * grid


def _views(seed):
    rng = np.random.default_rng(seed)
    for k, (n, m) in enumerate([(25, 25), (3, 40), (0, 5), (5, 0), (90, 80), (300, 200)]):
        e, a = _crowd(rng, n, m, grid=int(np.sqrt(n + m)) + 1 if k % 2 == 0 else 0)
        if k % 2:
            e, a = _crowd(rng, n, m, grid=8)
        yield make_view(e, a, perception=5.0, explorer_alive=rng.random(n) < 0.8,
                        alien_alive=rng.random(m) < 0.8)


def _dense_perceived(view):
    """The dense mask as it was computed: squared distances against the squared radius."""
    delta = view.explorer_pos[:, None, :] - view.alien_pos[None, :, :]
    close = np.einsum("ijk,ijk->ij", delta, delta) <= view.perception ** 2
    return close & view.explorer_alive[:, None] & view.alien_alive[None, :]


def _dense_aliens_sense(view, perception):
    diff = view.explorer_pos[:, None, :] - view.alien_pos[None, :, :]
    d = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))
    both = view.explorer_alive[:, None] & view.alien_alive[None, :]
    return ((d <= perception) & both).T


def test_the_crowds_reach_both_the_dense_and_the_tree_queries():
    """Some views are small enough for every pair to be computed, others take the trees."""
    sizes = [len(v.explorer_pos) * len(v.alien_pos) for v in _views(0)]
    assert min(sizes) <= nearby.DENSE_PAIRS < max(sizes)


@pytest.mark.parametrize("seed", range(4))
def test_perceived_pairs_are_the_dense_mask(seed):
    for view in _views(seed):
        dense = _dense_perceived(view)
        i, j = perceived_pairs(view)
        assert [i.tolist(), j.tolist()] == [a.tolist() for a in np.nonzero(dense)]
        assert np.array_equal(perceived(view), dense)
        # the radius is met exactly by some pair on the grids, so `<=` is tested at its edge
        assert len(i) == int(dense.sum())


@pytest.mark.parametrize("seed", range(4))
def test_each_group_perceives_what_the_dense_mask_says(seed):
    rng = np.random.default_rng(50 + seed)
    for view in _views(seed):
        n = len(view.explorer_pos)
        dense = _dense_perceived(view)
        ids = rng.permutation(n)
        cuts = np.sort(rng.choice(np.arange(1, n), size=min(4, max(n - 1, 0)), replace=False)) \
            if n > 1 else []
        groups = [tuple(sorted(int(x) for x in part)) for part in np.split(ids, cuts) if len(part)]
        groups.append(tuple(range(0, n, 2)))  # overlapping another group
        if not n:
            groups = []
        want = [tuple(int(j) for j in np.flatnonzero(dense[list(g)].any(axis=0)))
                for g in groups]
        assert sensed_by(groups, perceived_pairs(view)) == want


@pytest.mark.parametrize("seed", range(4))
def test_what_the_aliens_sense_is_the_dense_mask(seed):
    for view in _views(seed):
        dense = _dense_aliens_sense(view, 5.0)
        alien, explorer = _aliens_sense(view, 5.0)
        assert [alien.tolist(), explorer.tolist()] == [a.tolist() for a in np.nonzero(dense)]


def test_a_pair_exactly_at_the_radius_is_sensed():
    view = make_view([[0.0, 0.0], [100.0, 0.0]], [[3.0, 4.0], [100.0, 5.0000001]],
                     perception=5.0)
    assert [a.tolist() for a in perceived_pairs(view)] == [[0], [0]]


# -- the alien policies' senses ---------------------------------------------------------------

def _dense_alien_senses(view, perception):
    delta = view.alien_pos[:, None, :] - view.explorer_pos[None, :, :]
    close = np.einsum("jik,jik->ji", delta, delta) <= perception ** 2
    return close & view.alien_alive[:, None] & view.explorer_alive[None, :]


def _dense_random_step(state, view, rng, perception=5.0, flee_hp=10.0, every=3):
    """The E1 random aliens' rule on dense masks (as it was written): (mode, target)."""
    from gutlab.explore.methods import _base_orders
    from gutlab.schedule import NEVER, Schedule

    mode, target, free = _base_orders(view, flee_hp)
    senses = _dense_alien_senses(view, perception)
    m = len(mode)
    if "last" not in state:
        state.update(last=np.zeros_like(senses), mode=np.full(m, "attack", dtype="<U6"),
                     drawn=np.full(m, -NEVER, dtype=int))
    due = Schedule(every=every).due(view.step - state["drawn"],
                                    (senses != state["last"]).any(axis=1))
    redraw = due & free & senses.any(axis=1)
    state["mode"][redraw] = rng.choice(np.array(["attack", "defend"]), size=int(redraw.sum()))
    state["drawn"][redraw] = view.step
    state["last"] = senses
    engaged = free & senses.any(axis=1)
    d2 = ((view.alien_pos[:, None, :] - view.explorer_pos[None, :, :]) ** 2).sum(axis=2)
    nearest = np.where(senses, d2, np.inf).argmin(axis=1)
    mode[engaged] = state["mode"][engaged]
    target[engaged] = nearest[engaged]
    return mode.tolist(), target.tolist()


def _dense_greedy(view, perception=5.0, flee_hp=10.0):
    from gutlab.explore.methods import WIN_THRESHOLD, _base_orders, win_rate

    mode, target, free = _base_orders(view, flee_hp)
    senses = _dense_alien_senses(view, perception)
    delta = view.alien_pos[:, None, :] - view.alien_pos[None, :, :]
    allies = ((np.einsum("abk,abk->ab", delta, delta) <= perception ** 2)
              & view.alien_alive[None, :]).sum(axis=1)
    rate = win_rate(allies, senses.sum(axis=1))
    engaged = free & senses.any(axis=1)
    weakest = np.where(senses, view.explorer_hp[None, :], np.inf).argmin(axis=1)
    mode[engaged] = np.where(rate >= WIN_THRESHOLD, "attack", "defend")[engaged]
    target[engaged] = weakest[engaged]
    return mode.tolist(), target.tolist()


def _moving_views(seed, n, m, steps=6):
    """A crowd on a grid drifting a cell a step, HP in few levels (ties), some out of action."""
    rng = np.random.default_rng(seed)
    e = rng.integers(0, 12, (n, 2)) * 1.0
    a = rng.integers(0, 12, (m, 2)) * 1.0
    e_alive, a_alive = rng.random(n) < 0.9, rng.random(m) < 0.9
    for step in range(steps):
        e += rng.integers(-1, 2, (n, 2))
        a += rng.integers(-1, 2, (m, 2))
        view = make_view(e.copy(), a.copy(), perception=5.0, explorer_alive=e_alive,
                         alien_alive=a_alive, alien_hp=rng.choice([5.0, 50.0, 100.0], m),
                         step=step)
        yield replace(view, explorer_hp=rng.choice([50.0, 100.0], n))


@pytest.mark.parametrize(("n", "m"), [(25, 25), (120, 90)])
def test_random_aliens_draw_and_target_as_on_dense_masks(n, m):
    from gutlab.explore.methods import RandomAlienPolicy

    policy = RandomAlienPolicy(perception=5.0, flee_hp=10.0, redecide_every=3)
    state: dict = {}
    rng_new, rng_old = np.random.default_rng(9), np.random.default_rng(9)
    for view in _moving_views(7, n, m):
        got = policy(view, rng=rng_new)
        assert (got.mode.tolist(), got.target.tolist()) == _dense_random_step(state, view,
                                                                              rng_old)


@pytest.mark.parametrize(("n", "m"), [(25, 25), (120, 90)])
def test_greedy_aliens_count_and_target_as_on_dense_masks(n, m):
    from gutlab.explore.methods import GreedyAlienPolicy

    policy = GreedyAlienPolicy(perception=5.0, flee_hp=10.0)
    for view in _moving_views(8, n, m):
        got = policy(view)
        assert (got.mode.tolist(), got.target.tolist()) == _dense_greedy(view)
