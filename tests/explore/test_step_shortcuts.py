"""The per-step shortcuts of issue 12 (qmix_pc 25v25) give exactly what the code they stand
in for gives, on random inputs with ties."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from test_decide import make_view

from gutlab.explore import nearby
from gutlab.explore.methods import RandomAlienPolicy


def _drifting_views(seed, n, m, steps=8):
    """A crowd on a coarse grid drifting a cell a step (exact ties, pairs exactly at the
    radius), some out of action, the alive masks changing now and then; each view with
    the world's pair matrix as the world hands it."""
    rng = np.random.default_rng(seed)
    e = rng.integers(0, 12, (n, 2)) * 1.0
    a = rng.integers(0, 12, (m, 2)) * 1.0
    e_alive, a_alive = rng.random(n) < 0.9, rng.random(m) < 0.9
    for step in range(steps):
        e += rng.integers(-1, 2, (n, 2))
        a += rng.integers(-1, 2, (m, 2))
        if step % 3 == 2:
            e_alive &= rng.random(n) < 0.9
        view = make_view(e.copy(), a.copy(), perception=5.0, explorer_alive=e_alive.copy(),
                         alien_alive=a_alive.copy(), alien_hp=rng.choice([5.0, 50.0, 100.0], m),
                         step=step)
        squares = nearby.dense_squares(view.explorer_pos, view.alien_pos)
        yield replace(view, pair_squares=squares, pair_distances=np.sqrt(squares))


@pytest.mark.parametrize(("n", "m"), [(25, 25), (7, 3), (0, 4), (4, 0), (30, 30)])
@pytest.mark.parametrize("every", [0, 1, 3])
def test_random_aliens_on_the_pair_matrix_equal_random_aliens_on_the_sensed_pairs(n, m,
                                                                                  every):
    """The same draws (the generator's state after each call too), modes and targets,
    whether the view carries the world's matrix or not, and when the two kinds of view
    alternate (the policy's memory read across them)."""
    for mix in (False, True):
        matrix, pairs = RandomAlienPolicy(5.0, 10.0, every), RandomAlienPolicy(5.0, 10.0, every)
        rng_matrix, rng_pairs = np.random.default_rng(3), np.random.default_rng(3)
        for k, view in enumerate(_drifting_views(n * 31 + m + every, n, m)):
            bare = replace(view, pair_squares=None, pair_distances=None)
            got = matrix(bare if mix and k % 2 else view, rng=rng_matrix)
            want = pairs(bare, rng=rng_pairs)
            assert got.mode.tolist() == want.mode.tolist()
            assert got.target.tolist() == want.target.tolist()
            assert rng_matrix.bit_generator.state == rng_pairs.bit_generator.state


def test_a_random_aliens_draw_is_the_generators_choice():
    """``_ATTACK_OR_DEFEND[rng.integers(0, 2, size=k)]`` is ``rng.choice`` of the pair: the
    same strings and the same stream after it, for every size the policy asks."""
    from gutlab.explore.methods import _ATTACK_OR_DEFEND

    for seed in range(50):
        a, b = np.random.default_rng(seed), np.random.default_rng(seed)
        for k in (0, 1, 2, 5, 0, 25, 3):
            got = _ATTACK_OR_DEFEND[a.integers(0, 2, size=k)]
            assert got.tolist() == b.choice(np.array(["attack", "defend"]), size=k).tolist()
        assert a.bit_generator.state == b.bit_generator.state
        before = a.bit_generator.state
        a.integers(0, 2, size=0)  # no draw takes nothing (the policy skips the call)
        assert a.bit_generator.state == before


def _pairs_of(view, perception):
    from gutlab.explore.domain import _aliens_sense

    alien, explorer = _aliens_sense(replace(view, pair_squares=None, pair_distances=None),
                                    perception)
    return alien.tolist(), explorer.tolist()


@pytest.mark.parametrize(("n", "m"), [(25, 25), (6, 9), (0, 3)])
@pytest.mark.parametrize("perception", [-1.0, 0.0, 3.0, 5.0])
def test_the_aliens_sensed_key_is_equal_exactly_when_the_sensed_pairs_are(n, m, perception):
    """The aliens' decider key (the sensed mask's bytes from the matrix) tells two views
    apart exactly when the sensed pairs differ; without the matrix it is the pairs' ids."""
    from gutlab.explore.domain import _aliens_sensed

    views = list(_drifting_views(n + 5 * m, n, m, steps=10))
    views += [replace(v, alien_alive=np.ones(m, dtype=bool)) for v in views[:3]]
    views += views[:2]  # the very same positions again
    for v in views:
        for w in views:
            same_pairs = _pairs_of(v, perception) == _pairs_of(w, perception)
            assert (_aliens_sensed(v, perception) == _aliens_sensed(w, perception)) \
                == same_pairs
            bare_v = replace(v, pair_squares=None, pair_distances=None)
            bare_w = replace(w, pair_squares=None, pair_distances=None)
            assert (_aliens_sensed(bare_v, perception) == _aliens_sensed(bare_w, perception)) \
                == same_pairs


def _sensed_by_member(groups, pairs):
    """The aliens each group perceives, member by member (the rule itself)."""
    out = []
    for members in groups:
        aliens = {int(a) for e, a in zip(*pairs, strict=True) if int(e) in
                  {int(x) for x in members}}
        out.append(tuple(sorted(aliens)))
    return out


def test_the_aliens_a_group_perceives_equal_the_rule_member_by_member():
    from gutlab.explore.decide import sensed_by

    rng = np.random.default_rng(4)
    for _ in range(400):
        n, m = int(rng.integers(0, 30)), int(rng.integers(0, 12))
        k = int(rng.integers(0, 3 * n + 1)) if n and m else 0
        explorer = np.sort(rng.integers(0, max(n, 1), k))
        pairs = (explorer, rng.integers(0, max(m, 1), k))
        groups = [tuple(sorted(set(rng.integers(0, max(n, 1), int(rng.integers(1, n + 2))
                                                ).tolist())))
                  for _ in range(int(rng.integers(0, 5)))]  # overlapping, of any size
        groups += [tuple(np.int64(i) for i in g) for g in groups[:1]]  # numpy ids too
        assert sensed_by(groups, pairs) == _sensed_by_member(groups, pairs)


def _world(seed=0):
    from gutlab.explore.scenario import load_scenario
    from gutlab.explore.world import ExploreWorld

    return ExploreWorld(load_scenario("explore_25v25"), np.random.default_rng(seed))


@pytest.mark.parametrize("retreat_hp", [0.0, 10.0, 30.0])
def test_the_state_pass_kills_and_retreats_as_the_rule_says(retreat_hp):
    """Random HP (at 0, at the retreat HP, between, above), random dead and retreated
    agents: the pass's early exits leave the states the rule gives (a dead agent stays dead,
    an alive one at 0 HP dies, an alive one at or below the retreat HP retreats)."""
    from dataclasses import replace as replaced

    rng = np.random.default_rng(int(retreat_hp))
    for _ in range(60):
        world = _world()
        for team in (world.explorers, world.aliens):  # some dead first, as a world kills
            team.side = replaced(team.side, retreat_hp=retreat_hp)
            team.hp = np.where(rng.random(len(team.hp)) < 0.3, 0.0, 100.0)
        world._update_states()
        for team in (world.explorers, world.aliens):
            count = len(team.hp)
            assert np.count_nonzero(team.dead)
            team.hp = rng.choice([0.0, retreat_hp / 2, retreat_hp, retreat_hp + 1, 100.0],
                                 count)
            team.retreated[:] = rng.random(count) < 0.3
            if rng.random() < 0.5:  # most steps: nobody can change (the exits: every one
                # at or below the threshold dead, or retreated with HP left)
                team.hp = np.where(team.retreated | team.dead, team.hp, 100.0)
        dead_before = {id(t): (t.dead.copy(), t.retreated.copy(), t.hp.copy())
                       for t in (world.explorers, world.aliens)}
        world._update_states()
        for team in (world.explorers, world.aliens):
            dead, retreated, hp = dead_before[id(team)]
            want_dead = dead | (~dead & (hp <= 0))
            want_retreated = retreated | (~want_dead & (hp <= retreat_hp))
            assert np.array_equal(team.dead, want_dead)
            assert np.array_equal(team.retreated, want_retreated)
            assert len(world.space.bodies) == int(np.count_nonzero(~world.explorers.dead)) \
                + int(np.count_nonzero(~world.aliens.dead))


def test_the_very_same_orders_again_make_no_round_as_a_full_count_says():
    """Orders handed back (the same objects), new ones, repeated member sets, rounds without
    communication in between: decisions, communication counts and energies equal those of
    a world that counts every round in full."""
    from gutlab.explore.types import GroupOrder

    rng = np.random.default_rng(2)
    fast, full = _world(), _world()
    kept: list = []
    twice: list = []
    for step in range(400):
        pick = rng.random()
        if pick < 0.4 and kept:
            orders = kept  # the very same objects
        elif pick < 0.7 and kept:
            orders = twice  # one member set in two orders: a round every time
        else:
            cut = int(rng.integers(1, 25))
            orders = [GroupOrder(tuple(range(cut)), "attack", int(rng.integers(-1, 25))),
                      GroupOrder(tuple(range(cut, 25)), "defend", -1)][:int(rng.integers(1, 3))]
            kept = orders
            twice = [*kept, GroupOrder(kept[0].members, "defend", -1)]
        communicate = rng.random() < 0.85
        fast.set_orders(orders, communicate=communicate)
        assert hasattr(full, "_round_kept")  # (a renamed flag would test nothing)
        full._round_kept = False  # the full count: every round looked at
        full.set_orders(orders, communicate=communicate)
        if step % 50 == 49:  # an explorer retreats: the same orders on other explorers
            for world in (fast, full):
                world.explorers.retreated[int(step // 50)] = True
        assert fast.decisions == full.decisions
        assert np.array_equal(fast.explorers.comms, full.explorers.comms)
        assert np.array_equal(fast.explorers.energy, full.explorers.energy)
    assert fast.decisions > 10


@pytest.mark.parametrize(("n", "m"), [(25, 25), (6, 9), (0, 3), (3, 0)])
@pytest.mark.parametrize("perception", [-1.0, 0.0, 3.0, 5.0])
def test_the_aliens_few_groups_perceive_equal_those_of_the_perceived_pairs(n, m, perception):
    """Groups' aliens from the perception mask (a few groups, the view's matrix) equal
    sensed_by of the perceived pairs: overlapping groups, dead members, ids outside the
    team, empty groups, one group to many."""
    from gutlab.explore.decide import FEW_GROUPS, perceived_by, perceived_pairs, sensed_by

    rng = np.random.default_rng(n * 7 + m)
    for view in _drifting_views(n + m + 11, n, m, steps=10):
        view = replace(view, perception=perception)
        for count in (1, 2, FEW_GROUPS, FEW_GROUPS + 1):
            groups = [tuple(sorted(set(rng.integers(0, max(n, 1), int(rng.integers(1, 9)))
                                       .tolist()))) if n else () for _ in range(count)]
            if rng.random() < 0.2:
                groups[0] = (*groups[0], n + 3)  # an id outside the team
            want = sensed_by(groups, perceived_pairs(view))
            assert perceived_by(view, groups) == want
            bare = replace(view, pair_squares=None, pair_distances=None)
            assert perceived_by(bare, groups) == want


def test_a_team_given_a_new_position_array_moves_as_the_shared_one():
    """The teams' positions are views of one array the step reads and writes at once; a
    team handed an array of its own (any caller may) moves exactly the same."""
    shared, own = _world(5), _world(5)
    own.explorers.pos = own.explorers.pos.copy()
    own.aliens.pos = own.aliens.pos.copy()
    assert shared._shared_positions() and not own._shared_positions()
    for _ in range(150):
        shared.step()
        own.step()
        for a, b in ((shared.explorers, own.explorers), (shared.aliens, own.aliens)):
            assert np.array_equal(a.pos, b.pos)
            assert np.array_equal(a.hp, b.hp) and np.array_equal(a.energy, b.energy)
    assert shared.explorers.pos.base is shared._positions  # still views after the steps


def _alien_goals_every_mode(world):
    """The aliens' goals by the rule, every mode's goals computed for every alien and
    copied in by mode, in the rule's order (patrol, attack, defend, flee or stand, retreat,
    follow), the nearest explorer by the range query on positions."""
    from gutlab.explore.behaviour import ATTACK, DEFEND, FLEE, FOLLOW, clip, row_norms

    sc, beh = world.scenario, world.scenario.alien_behaviour
    a, e = world.aliens, world.explorers
    pos, m, mode = a.pos, len(a.hp), world.alien_mode
    t = world.step_count * sc.dt
    goals = world.alien_home + world.alien_axis * (
        beh.patrol_amplitude
        * np.sin(2.0 * np.pi * t / beh.patrol_period + world.alien_phase)[:, None])
    fast = np.zeros(m, dtype=bool)
    active = e.active
    if active.any():
        nearest, d_near = nearby.nearest(pos, e.pos, active)
        sees = d_near <= sc.aliens.perception
        explicit = (a.target >= 0) & (a.target < len(e.hp))
        safe = np.where(explicit, a.target, 0)
        explicit &= active[safe]
        tgt = np.where(explicit, safe, nearest)
        goal_of = e.pos[tgt]
        vec = goal_of - pos
        dist = np.maximum(row_norms(vec), 1e-9)
        u = vec / dist[:, None]
        close = max(sc.explorers.radius + sc.aliens.radius + 0.5, 0.85 * beh.attack_distance)
        attack = np.where((dist > close)[:, None], goal_of - u * close, pos)
        defend = np.where((dist < beh.defend_min)[:, None],
                          pos - u * (beh.defend_min - dist)[:, None],
                          np.where((dist > beh.defend_max)[:, None],
                                   goal_of - u * beh.defend_max, pos))
        away = pos - (e.pos[nearest] - pos) / np.maximum(d_near, 1e-9)[:, None] * (
            sc.aliens.speed * sc.aliens.flee_factor * sc.dt * 5.0)
        engaged = explicit | sees
        for use, where in (((mode == ATTACK) & engaged, attack),
                           ((mode == DEFEND) & engaged, defend),
                           ((mode == FLEE) & sees, away), ((mode == FLEE) & ~sees, pos),
                           (a.retreated & a.alive & np.isfinite(d_near), away)):
            goals[use] = where[use]
        fast |= ((mode == FLEE) & sees) | a.retreated
    follow = (mode == FOLLOW) & a.active
    if follow.any():
        leader, d_lead = nearby.nearest(pos, pos, a.active, skip_self=True)
        u = (pos[leader] - pos) / np.maximum(d_lead, 1e-9)[:, None]
        trail = np.where((d_lead > beh.follow_distance)[:, None],
                         pos[leader] - u * beh.follow_distance, pos)
        use = follow & np.isfinite(d_lead)
        goals[use] = trail[use]
    return clip(goals, sc.aliens.radius, sc.arena - sc.aliens.radius), fast


@pytest.mark.parametrize("seed", range(4))
def test_the_aliens_goals_equal_every_modes_goals_copied_in_by_mode(seed):
    """Mixed modes, targets in and out of range, retreated, dead and fleeing aliens, some
    explorers out of action: the goals (each mode's only where an alien is in it, copies
    only where they apply, the world's matrix for the distances) equal the rule's."""
    from gutlab.explore.behaviour import alien_goals

    rng = np.random.default_rng(seed)
    for _ in range(40):
        world = _world(seed)
        e, a = world.explorers, world.aliens
        n, m = len(e.hp), len(a.hp)
        e.pos[:] = rng.uniform(400, 480, (n, 2))
        a.pos[:] = rng.uniform(400, 480, (m, 2))
        world.step_count = int(rng.integers(0, 500))
        world.alien_mode = rng.choice(5, m, p=rng.dirichlet(np.ones(5)))
        a.target = rng.integers(-2, n + 2, m)
        a.retreated[:] = rng.random(m) < rng.choice([0.0, 0.3])
        a.dead[:] = rng.random(m) < 0.1
        e.retreated[:] = rng.random(n) < rng.choice([0.0, 0.5, 1.0])
        got, want = alien_goals(world), _alien_goals_every_mode(world)
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
        assert np.array_equal(alien_goals(world, e.active)[0], want[0])


def test_row_norms_are_numpys_norms_over_every_scale():
    """The two squares' one addition is numpy's norm over rows of two: huge, tiny,
    subnormal, zero, negative zero, infinite and empty inputs too."""
    from gutlab.explore.behaviour import row_norms

    rng = np.random.default_rng(11)
    x = np.concatenate([rng.normal(0, 1, (300, 2)) * 10.0 ** rng.integers(-320, 300, (300, 1)),
                        [[0.0, -0.0], [-0.0, 0.0], [np.inf, 1.0], [-np.inf, np.nan]]])
    with np.errstate(over="ignore", under="ignore", invalid="ignore"):
        got, want = row_norms(x), np.linalg.norm(x, axis=1)
    assert np.array_equal(got, want, equal_nan=True)
    assert row_norms(np.zeros((0, 2))).shape == (0,)


def test_a_retuned_random_alien_policy_redraws_as_a_new_one_would():
    """``redecide_every`` changed after the policy is built takes effect, as it did when
    the schedule was read at every call: the same modes and generator state as a policy
    built with the new value."""
    retuned = RandomAlienPolicy(perception=5.0, flee_hp=10.0, redecide_every=1000)
    retuned.redecide_every = 1
    fresh = RandomAlienPolicy(perception=5.0, flee_hp=10.0, redecide_every=1)
    rngs = np.random.default_rng(0), np.random.default_rng(0)
    view = make_view(np.array([[0.0, 0.0]]), np.array([[1.0, 0.0]]), perception=5.0)
    for step in range(0, 40, 2):
        got, want = (policy(replace(view, step=step), rng=rng)
                     for policy, rng in zip((retuned, fresh), rngs, strict=True))
        assert got.mode.tolist() == want.mode.tolist()
    assert rngs[0].bit_generator.state == rngs[1].bit_generator.state


@pytest.mark.parametrize("out", ["dead", "retreated", None])
def test_explorers_take_a_target_out_of_action_as_no_target(out):
    """An attack order's alien that is dead or retreated (not active) leaves the explorers
    patrolling, exactly as an order without a target; an active one they attack. The goals
    with the team's active mask handed in equal those without it."""
    from gutlab.explore.behaviour import explorer_goals
    from gutlab.explore.types import GroupOrder

    target = 3

    def world_aiming_at(aim):
        world = _world(7)
        world.set_orders([GroupOrder(tuple(range(25)), "attack", aim)], communicate=False)
        if out == "dead":
            world.aliens.hp[target] = 0.0
            world._update_states()
        elif out == "retreated":
            world.aliens.retreated[target] = True
        assert bool(world.aliens.active[target]) == (out is None)
        return world

    goals = []
    for aim in (target, -1):  # (goals move formations' anchors: a fresh world each call)
        got = explorer_goals(world_aiming_at(aim))
        handed = world_aiming_at(aim)
        with_mask = explorer_goals(handed, handed.explorers.active.copy())
        assert all(np.array_equal(a, b) for a, b in zip(got, with_mask, strict=True))
        goals.append(got[0])
    assert np.array_equal(goals[0], goals[1]) == (out is not None)
