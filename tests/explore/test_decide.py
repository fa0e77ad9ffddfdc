"""The Explore decision layer on hand-built views: groups, game state, orders, caching."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from gutlab.domain import Episode
from gutlab.errors import ConfigError
from gutlab.explore import methods
from gutlab.explore.decide import (
    AlienEstimates,
    DecisionContext,
    check_tree,
    communication_groups,
    decide,
    load_method_config,
    observe,
    resolve_predictor,
    subgroups,
    swap_sides,
)
from gutlab.explore.domain import ExploreDomain, Sides
from gutlab.explore.types import POSTURES, WorldView
from gutlab.registry import registry
from gutlab.schedule import Schedule
from gutlab.tree import load_game

ROOT = Path(__file__).resolve().parents[2]
GAME = ROOT / "conf" / "game" / "explore.yaml"
METHODS = sorted(  # the Explore profile's method files (Robotarium's say profile: robotarium)
    path for path in (ROOT / "conf" / "method").glob("*.yaml")
    if yaml.safe_load(path.read_text()).get("profile", "explore") == "explore"
)

BUILTINS = {
    "method": {
        "gut_nc": methods.GUT_NC,
        "gut_pc": methods.GUT_PC,
        "gut_fc": methods.GUT_FC,
        "qmix_pc": methods.QMIX_PC,
    },
    "predictor": {
        "complete": methods.COMPLETE,
        "linear": methods.LINEAR,
        "polynomial": methods.POLYNOMIAL,
    },
}


@pytest.fixture(scope="module", autouse=True)
def plugins():
    """The built-ins by name, whether or not the installed package declares entry points yet."""
    for kind, items in BUILTINS.items():
        for name, obj in items.items():
            if name not in registry(kind).names():
                registry(kind).register(name, obj, source="tests")


@pytest.fixture(scope="module")
def tree():
    return load_game(yaml.safe_load(GAME.read_text()), source=str(GAME))


def make_view(
    explorers,
    aliens,
    *,
    explorer_energy=None,
    alien_energy=None,
    alien_hp=None,
    explorer_alive=None,
    alien_alive=None,
    perception=15.0,
    communication=1000.0,
    step=0,
) -> WorldView:
    e = np.asarray(explorers, dtype=float).reshape(-1, 2)
    a = np.asarray(aliens, dtype=float).reshape(-1, 2)
    n, m = len(e), len(a)

    def arr(value, size, default, dtype=float):
        return np.full(size, default, dtype=dtype) if value is None else np.asarray(value, dtype)

    return WorldView(
        step=step,
        explorer_pos=e,
        explorer_energy=arr(explorer_energy, n, 100.0),
        explorer_hp=np.full(n, 100.0),
        explorer_alive=arr(explorer_alive, n, True, bool),
        alien_pos=a,
        alien_energy=arr(alien_energy, m, 100.0),
        alien_hp=arr(alien_hp, m, 100.0),
        alien_alive=arr(alien_alive, m, True, bool),
        alien_unit_attack_cost=np.full(m, 0.03),
        alien_unit_hp_cost=np.full(m, 0.05),
        alien_avg_hp_cost=np.zeros(m),
        explorer_radius=3.0,
        alien_radius=5.0,
        explorer_speed=10.0,
        explorer_unit_attack_cost=0.01,
        perception=perception,
        communication=communication,
        treasure=np.array([0.0, 200.0]),
    )


# Explorers 0-1-2 form a chain (10 apart; 0 and 2 are 20 apart, linked through 1), 3 is alone,
# 4-5 are a pair, 6 is dead right next to 3 and must not join it. Sensing radius 15.
CHAIN = [[0, 0], [10, 0], [20, 0], [100, 100], [300, 0], [300, 12], [101, 101]]
CHAIN_ALIVE = [True, True, True, True, True, True, False]


def test_subgroups_are_connected_components():
    groups = subgroups(np.array(CHAIN, float), np.array(CHAIN_ALIVE), 15.0)
    assert groups == [(0, 1, 2), (3,), (4, 5)]


def test_subgroups_radius_is_inclusive_and_same_spot_links():
    assert subgroups(np.array([[0, 0], [15, 0]], float), np.array([True, True]), 15.0) == [(0, 1)]
    assert subgroups(np.array([[5, 5], [5, 5]], float), np.array([True, True]), 1.0) == [(0, 1)]
    assert subgroups(np.zeros((3, 2)), np.zeros(3, bool), 15.0) == []


def test_communication_modes_group_structure():
    view = make_view(CHAIN, [[1000, 1000]], explorer_alive=CHAIN_ALIVE)
    assert communication_groups("none", view) == [(0,), (1,), (2,), (3,), (4,), (5,)]
    assert communication_groups("partial", view) == [(0, 1, 2), (3,), (4, 5)]
    assert communication_groups("full", view) == [(0, 1, 2, 3, 4, 5)]
    # a communication radius below the sensing radius limits the partial links
    short = make_view(CHAIN, [[1000, 1000]], explorer_alive=CHAIN_ALIVE, communication=11.0)
    assert communication_groups("partial", short) == [(0, 1, 2), (3,), (4,), (5,)]
    with pytest.raises(ConfigError, match="partial"):
        communication_groups("parital", view)


def test_methods_decide_per_group_with_patrol_for_blind_groups():
    # one alien next to explorer 0 only: in NC and PC only its group engages
    view = make_view(CHAIN, [[-5, 0]], explorer_alive=CHAIN_ALIVE)
    rng = np.random.default_rng(0)
    orders = decide("qmix_pc", view, rng=rng)
    assert [o.members for o in orders] == [(0, 1, 2), (3,), (4, 5)]
    assert [o.target for o in orders] == [0, -1, -1]
    assert orders[0].posture == "attack"  # 3 explorers vs 1 alien: win rate 3/4


# Five explorers around the origin (centroid exactly (0, 0)), three aliens each sensed by one
# explorer, a fourth alien far away with the lowest energy of all (unseen, so never a target).
EXPLORERS = [[0, 0], [6, 0], [0, 6], [-6, 0], [0, -6]]
EXPLORER_ENERGY = [100, 90, 80, 70, 60]
ALIENS = [[12, 0], [0, 14], [-13, 3], [300, 300]]
ALIEN_ENERGY = [80, 60, 100, 10]

# Written out by hand from the layout above (not from the code):
# aliens' distances to the centroid 12, 14, sqrt(178) = 13.3 -> nearest = alien 0;
# lowest energy among the seen = alien 1 (60), highest = alien 2 (100).
# explorers' distances to the closest alien: e1 6 (to a0), e2 8 (a1), e3 sqrt(58) = 7.6 (a2),
# e0 12, e4 sqrt(193) -> the aliens' nearest = explorer 1; lowest energy = explorer 4 (60),
# highest = explorer 0 (100).
HAND_STATE = {
    "n": 5.0,
    "m": 3.0,
    "e_e": 80.0,
    "e_a": 80.0,
    "phi_e": math.pi * 9,
    "phi_a": math.pi * 25,
    "f": 0.01,
    "q": 0.03,
    "v": 10.0,
    # explore.yaml's observed bindings: the picked alien's (ax, ay), the picked explorer's
    # (bx, by), relative to the centroid
    "who.nearest.ax": 12.0,
    "who.nearest.ay": 0.0,
    "who.lowest.ax": 0.0,
    "who.lowest.ay": 14.0,
    "who.highest.ax": -13.0,
    "who.highest.ay": 3.0,
    "who.nearest.bx": 6.0,
    "who.nearest.by": 0.0,
    "who.lowest.bx": 0.0,
    "who.lowest.by": -6.0,
    "who.highest.bx": 0.0,
    "who.highest.by": 0.0,
}
HAND_TARGETS = {"nearest": 0, "lowest": 1, "highest": 2}
HAND_THREATS = {"nearest": 1, "lowest": 4, "highest": 0}


def hand_view(**kwargs) -> WorldView:
    return make_view(
        EXPLORERS, ALIENS, explorer_energy=EXPLORER_ENERGY, alien_energy=ALIEN_ENERGY, **kwargs
    )


def game_state(tree, members, view, seen, estimates=None):
    """The tree's state for a group, and the alien id each ally target strategy picks."""
    observation = observe(tree, check_tree(tree), members, view, seen, estimates)
    picked = {s: int(observation.opponents.ids[i]) for s, i in observation.picked.items()}
    return observation.state, picked


def test_game_state_matches_hand_computation(tree):
    state, targets = game_state(tree, (0, 1, 2, 3, 4), hand_view(), (0, 1, 2))
    assert set(state) == set(HAND_STATE)
    for key, value in HAND_STATE.items():
        assert state[key] == pytest.approx(value, abs=1e-12), key
    assert targets == HAND_TARGETS


def test_target_rules_pick_distinct_aliens(tree):
    # the nearest alien is also the weakest: 'lowest' must take the next weakest, not alias it
    view = make_view([[0, 0]], [[5, 0], [20, 0], [0, 25], [0, -28]], alien_energy=[40, 70, 55, 90])
    state, targets = game_state(tree, (0,), view, (0, 1, 2, 3))
    assert targets == {"nearest": 0, "lowest": 2, "highest": 3}
    assert (state["who.lowest.ax"], state["who.highest.ay"]) == (0.0, -28.0)
    # two aliens for three rules: distinct where possible, then the rule's own best
    _, two = game_state(tree, (0,), view, (0, 1))
    assert two == {"nearest": 0, "lowest": 1, "highest": 1}
    _, one = game_state(tree, (0,), view, (2,))
    assert set(one.values()) == {2}


def test_game_state_reads_the_estimates_not_the_truth(tree):
    estimates = AlienEstimates(
        np.array([0, 1, 2]), np.array([0.5, 1.0, 1.5]), np.array([90.0, 95.0, 10.0])
    )
    state, targets = game_state(tree, (0, 1, 2, 3, 4), hand_view(), (0, 1, 2), estimates)
    assert state["q"] == pytest.approx(1.0)
    assert state["e_a"] == pytest.approx(65.0)
    assert targets["lowest"] == 2 and targets["highest"] == 1
    with pytest.raises(ValueError, match="aligned"):
        game_state(tree, (0,), hand_view(), (0, 1), estimates)
    with pytest.raises(ValueError, match="patrols"):
        game_state(tree, (0,), hand_view(), ())


def test_gut_fc_order_matches_solving_the_tree_directly(tree):
    (order,) = decide("gut_fc", hand_view(), rng=np.random.default_rng(1), tree=tree)
    direct = tree.solve(HAND_STATE, rule="map")
    posture, rule, groups = direct.path
    assert order.members == (0, 1, 2, 3, 4)
    assert order.posture == posture and posture in POSTURES
    assert order.target == HAND_TARGETS[rule]
    assert order.groups == {"one": 1, "two": 2, "three": 3}[groups]
    assert order.decision.path == direct.path


def test_gut_fc_leaves_out_dead_explorers_and_patrols_when_blind(tree):
    alive = [True, True, False, True, True]
    (order,) = decide(
        "gut_fc", hand_view(explorer_alive=alive), rng=np.random.default_rng(1), tree=tree
    )
    assert order.members == (0, 1, 3, 4)
    assert order.target in (0, 1, 2)  # explorer 0 still senses all three
    blind = make_view(EXPLORERS, [[500, 500]])
    (order,) = decide("gut_fc", blind, rng=np.random.default_rng(1), tree=tree)
    assert order.target == -1 and order.decision is None


def test_gut_nc_and_pc_decide_on_their_own_perception(tree):
    view = hand_view()
    nc = decide("gut_nc", view, rng=np.random.default_rng(0), tree=tree)
    assert [o.members for o in nc] == [(0,), (1,), (2,), (3,), (4,)]
    # e1 and e4 sense only alien 0, e3 only alien 2 (any target rule gives that alien);
    # e0 and e2 sense all three
    targets = [o.target for o in nc]
    assert (targets[1], targets[3], targets[4]) == (0, 2, 0)
    assert {targets[0], targets[2]} <= {0, 1, 2}
    pc = decide("gut_pc", view, rng=np.random.default_rng(0), tree=tree)
    assert [o.members for o in pc] == [(0, 1, 2, 3, 4)]  # all within 15 of the centre one


def test_qmix_pc_win_rate_and_lowest_hp_target():
    view = make_view(
        [[0, 0], [5, 0], [200, 0]],
        [[10, 0], [0, 10], [205, 5], [195, 5]],
        alien_hp=[80, 30, 90, 60],
    )
    orders = decide("qmix_pc", view, rng=np.random.default_rng(0))
    assert [(o.members, o.posture, o.target) for o in orders] == [
        ((0, 1), "attack", 1),  # 2 vs 2: win rate 1/2, weakest alien 1
        ((2,), "defend", 3),  # 1 vs 2: win rate 1/3, weakest alien 3
    ]


class Feed:
    """A stand-in Explore world for the decision loop: hands out the given views and records
    what the domain applies."""

    def __init__(self, sides) -> None:
        self.sides, self.decision_mix, self.orders, self.alien_actions = sides, {}, [], []
        self.deciding_groups = self.engaged_decisions = self.attack_decisions = 0
        self.groups_decided = 0
        self.current = None

    def view(self):
        return self.current

    def set_orders(self, orders):
        self.orders = list(orders)

    def set_alien_actions(self, actions):
        self.alien_actions.append(actions)


class Counting(ExploreDomain):
    """The Explore domain, counting fresh decisions (tree solves or alien consults)."""

    def __init__(self) -> None:
        self.count = 0

    def decide(self, world, decider, rng):
        self.count += 1
        return super().decide(world, decider, rng)


def explorer_loop(tree, method="gut_pc", *, replan_every=10, redecide_every=0):
    config = load_method_config({"name": method, "replan_every": replan_every})
    sides = Sides(method=registry("method").get(method),
                  context=DecisionContext(config, tree, resolve_predictor("complete")),
                  explorer_schedule=Schedule(every=redecide_every, throttle=replan_every))
    domain = Counting()
    loop = Episode(domain, Feed(sides), rng=np.random.default_rng(0))

    def consult(view):
        loop.world.current, loop.steps = view, view.step
        loop.decide()
        return loop.world.orders

    return domain, consult


def test_groups_redecide_on_a_changed_set_at_most_every_k_steps(tree):
    domain, consult = explorer_loop(tree, replan_every=5)
    first = consult(hand_view(step=0))
    assert domain.count == 1
    assert consult(hand_view(step=9)) == first  # nothing changed: kept, any age
    one_dead = [True, False, True, True]
    consult(hand_view(step=10, alien_alive=one_dead))
    assert domain.count == 2  # alien 1 died: the perceived set changed
    consult(hand_view(step=12, alien_alive=[True, False, False, True]))
    assert domain.count == 2  # changed again, but only 2 steps later: throttled
    consult(hand_view(step=15, alien_alive=[True, False, False, True]))
    assert domain.count == 3  # 5 steps on, the change is acted on
    blind = consult(hand_view(step=16, alien_alive=[False] * 4))
    assert [o.target for o in blind] == [-1] and domain.count == 3  # patrol at once, free
    consult(hand_view(step=17))
    assert domain.count == 4  # first contact after patrol: at once
    consult(hand_view(step=18, explorer_alive=[True, True, True, True, False]))
    assert domain.count == 5  # a new group (members changed) decides at once


def test_every_method_file_loads_and_bad_files_fail_at_load():
    assert [p.stem for p in METHODS] == ["gut_fc", "gut_fc_brief", "gut_nc", "gut_pc",
                                         "qmix_pc"]
    for path in METHODS:
        mapping = yaml.safe_load(path.read_text())
        mapping.pop("defaults", None)  # Hydra's (the ablation's game pick), not the method's
        config = load_method_config(mapping, source=str(path))
        # the GUT methods play the fitted tree; the ablation the brief's; QMIX none
        plays = {"gut_fc_brief": "explore", "qmix_pc": "explore"}.get(path.stem,
                                                                       "explore_fitted")
        assert config.name == path.stem.removesuffix("_brief") and config.rule == "map"
        assert config.game == plays
        plugin = registry("method").get(config.name)
        assert (plugin.communication, plugin.decision) == (config.communication, config.decision)
    good = {"name": "gut_pc", "communication": "partial", "decision": "gut"}
    with pytest.raises(ConfigError, match="communication 'partial'") as error:
        load_method_config({**good, "communication": "full"}, source="m.yaml")
    assert error.value.file == "m.yaml" and error.value.key == "communication"
    with pytest.raises(ConfigError, match="replan_every"):
        load_method_config({**good, "replan_evry": 3})
    with pytest.raises(ConfigError, match="replan_every"):
        load_method_config({**good, "replan_every": -1})
    with pytest.raises(ConfigError, match="gut_pc"):
        load_method_config({**good, "name": "gut_cp"})
    with pytest.raises(ConfigError, match="rule"):
        load_method_config({**good, "rule": "mapp"})
    assert load_method_config({"name": "qmix_pc"}).communication == "partial"
    with pytest.raises(ConfigError, match="explore"):
        decide("gut_pc", hand_view(), rng=np.random.default_rng(0),
               config={k: v for k, v in {**good, "game": "explor"}.items() if k != "name"})


def test_a_tree_the_decision_cannot_execute_is_refused(tree):
    def refused(edit, match):
        mapping = yaml.safe_load(GAME.read_text())
        edit(mapping["levels"])
        other = load_game(mapping, source="odd.yaml")
        with pytest.raises(ConfigError, match=match) as error:
            check_tree(other)
        assert error.value.file == "odd.yaml"
        return error.value

    def action(level, side, strategy, **values):
        return lambda levels: levels[level][side][strategy]["action"].update(values)

    assert refused(action("what", "ally", "attack", mode="charge"), "mode").key == \
        "levels.what.ally.attack.action.mode"
    refused(action("what", "ally", "attack", formaton="circle"), "formation")
    refused(action("what", "ally", "attack", formation="square"), "formation")
    refused(action("what", "ally", "attack", advance=0.5), "defend")
    refused(action("how", "ally", "two", groups=2.5), "whole number")
    refused(action("how", "ally", "two", groups=0), "whole number")
    refused(action("who", "ally", "lowest", target="energie"), "energie")
    refused(action("who", "adversary", "lowest", mode="attack"), "adversary action")
    refused(lambda levels: levels["who"]["ally"]["lowest"].pop("action"), "picks no target")
    refused(lambda levels: levels["who"]["observe"].update(ax="speed"), "feature")
    refused(lambda levels: levels["what"]["ally"]["attack"]["action"].update(target="hp")
            or levels["what"]["ally"]["defend"]["action"].update(target="hp"),
            "two levels pick ally targets")
    check_tree(tree)


def test_a_tree_naming_a_state_the_domain_does_not_observe_is_refused():
    mapping = yaml.safe_load(GAME.read_text())
    mapping["state"]["xa_nearest"] = 3.0
    with pytest.raises(ConfigError, match="xa_nearest.*not observed") as error:
        check_tree(load_game(mapping, source="odd.yaml"))
    assert error.value.key == "state.xa_nearest"


# -- alien policies -------------------------------------------------------------------------


def alien_view(**kwargs) -> WorldView:
    # alien 0 senses explorers 0 and 1 (alien perception 30); alien 1 is alone; alien 2 is
    # low on HP and flees; alien 3 is dead
    view = make_view(
        [[0, 0], [22, 0], [500, 500]],
        [[10, 10], [-300, 0], [0, 5], [5, 5]],
        alien_hp=[100, 100, 8, 100],
        alien_alive=[True, True, True, False],
        **kwargs,
    )
    return replace(view, explorer_hp=np.array([90.0, 40.0, 10.0]))


def test_greedy_aliens_attack_by_head_count_the_weakest_explorer():
    orders = methods.GreedyAlienPolicy()(alien_view())
    # alien 0 counts itself and alien 2 (alive, 5 away) against 2 explorers: 1/2 -> attack
    assert orders.mode.tolist() == ["attack", "patrol", "flee", "patrol"]
    assert orders.target.tolist() == [1, -1, -1, -1]


def test_random_aliens_are_seeded_and_hold_their_draw():
    def run(seed):
        policy, rng = methods.RandomAlienPolicy(redecide_every=50), np.random.default_rng(seed)
        return [policy(alien_view(step=s), rng=rng) for s in range(3)]

    a, b = run(3), run(3)
    assert all(x.mode.tolist() == y.mode.tolist() for x, y in zip(a, b, strict=True))
    assert a[0].mode.tolist() == a[2].mode.tolist()  # held: nothing it senses changed
    assert a[0].mode[0] in ("attack", "defend") and a[0].target[0] == 0  # nearest explorer
    assert a[0].mode[1:].tolist() == ["patrol", "flee", "patrol"]


def test_gut_aliens_run_the_swapped_tree(tree):
    mapping = swap_sides(yaml.safe_load(GAME.read_text()))
    assert mapping["params"]["gamma_e"] == 0.0107 and mapping["params"]["gamma_a"] == 0.0111
    swapped = load_game(mapping, source="swapped")
    orders = methods.GutAlienPolicy(swapped)(alien_view())
    assert orders.mode[0] in POSTURES and orders.target[0] in (0, 1)
    assert orders.mode[1:].tolist() == ["patrol", "flee", "patrol"]
    assert list(orders)[:2] == [(str(orders.mode[0]), int(orders.target[0])), ("patrol", -1)]
    with pytest.raises(ValueError, match="modes"):
        methods.AlienOrders(np.array(["charge"]), np.array([0]))


def test_an_unchanged_order_is_redecided_every_redecide_every_steps(tree):
    periodic, consult_periodic = explorer_loop(tree, "gut_fc", replan_every=0,
                                               redecide_every=4)
    on_change, consult_on_change = explorer_loop(tree, "gut_fc", replan_every=0)
    for step in range(9):  # the same aliens in view throughout
        consult_periodic(hand_view(step=step))
        consult_on_change(hand_view(step=step))
    assert on_change.count == 1  # brief §5: only when the perceived set changes
    assert periodic.count == 3  # steps 0, 4 and 8
    _, consult_blind = explorer_loop(tree, "gut_fc", replan_every=0, redecide_every=4)
    orders = [consult_blind(hand_view(step=s, alien_alive=[False] * 4))[0] for s in range(9)]
    assert all(o is orders[0] for o in orders)  # a patrol order has nothing to refresh


def alien_loop(config):
    """The alien side of an Explore episode as the domain binds it, on fed views."""
    raw = {"aliens": config["aliens"], "decisions": config["decisions"]}
    sides = Sides(alien_policy=methods.alien_policy("random", raw)(),
                  alien_schedule=Schedule(every=config["decisions"]["alien_redecide_every"]),
                  alien_perception=float(config["aliens"]["perception"]),
                  team=lambda view, rng: [])
    loop = Episode(ExploreDomain(), Feed(sides), rng=np.random.default_rng(0))

    def consult(view, rng):
        loop.rng = rng
        loop.world.current, loop.steps = view, view.step
        before = len(loop.world.alien_actions)
        loop.decide()
        fresh = loop.world.alien_actions[before:]
        return fresh[0] if fresh else None

    return consult


def test_an_episode_builds_one_random_alien_policy_that_keeps_its_draws():
    config = {"aliens": {"perception": 30, "retreat_hp": 10},
              "decisions": {"alien_redecide_every": 0}}
    base = alien_view()
    # explorer 2 comes near alien 1: alien 1's senses change, so the aliens are consulted;
    # alien 0 senses what it sensed before and must keep its draw
    moved = replace(base, step=1, explorer_pos=base.explorer_pos + [[0, 0], [0, 0], [-790, -500]])
    kept, third = [], []
    for seed in range(20):
        decider, rng = alien_loop(config), np.random.default_rng(seed)
        first, second = decider(base, rng), decider(moved, rng)
        assert second.mode[1] in ("attack", "defend")
        kept.append(first.mode[0] == second.mode[0])
        third.append(decider(replace(moved, step=2), rng))
    assert all(kept)
    assert third == [None] * 20  # nothing changed: the aliens are not consulted


def test_alien_redecide_every_reaches_the_random_aliens():
    def draws(every: int, seed: int) -> list[str]:
        config = {"aliens": {"perception": 30, "retreat_hp": 10},
                  "decisions": {"alien_redecide_every": every}}
        decider, rng = alien_loop(config), np.random.default_rng(seed)
        picks = [decider(alien_view(step=s), rng) for s in range(0, 40, 10)]
        return [str(p.mode[0]) for p in picks if p is not None]

    assert all(len(draws(0, seed)) == 1 for seed in range(10))  # only the first consult
    redrawn = [draws(10, seed) for seed in range(10)]
    assert all(len(d) == 4 for d in redrawn)  # consulted every 10 steps
    assert any(len(set(d)) > 1 for d in redrawn)  # and each consult redraws alien 0
