"""Game trees: the explore tree against the brief's formulas by hand, the chain rule, rules."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from gutlab.tree import load_game

CONF = Path(__file__).resolve().parent.parent / "conf" / "game"


def explore_config(name: str = "explore") -> dict:
    return yaml.safe_load((CONF / f"{name}.yaml").read_text())


@pytest.fixture(scope="module")
def explore():
    return load_game(explore_config(), source="explore.yaml")


# The brief's constants (§4 [code]) and general forms, written out independently of the YAML.
GAMMA_E, DELTA_E, GAMMA_A, DELTA_A = 0.0111, 0.0222, 0.0107, 0.0143
POSTURE = {"attack": (4 / 3, 2 / 3), "defend": (2 / 3, 4 / 3)}  # (attack x, defence x)
F_SCALE = {"attack": 5 / 6, "defend": 7 / 6}
RULES = ("nearest", "lowest", "highest")

# Where each target rule's alien (xa, ya) and each alien rule's explorer (xe, ye) are: the
# defaults explore.yaml gives its observed bindings, written out again here.
POSITIONS = {"xa_nearest": -8.0, "ya_nearest": -4.0, "xa_lowest": 20.0, "ya_lowest": 4.0,
             "xa_highest": 15.0, "ya_highest": 5.0, "xe_nearest": 7.0, "ye_nearest": 3.0,
             "xe_lowest": -8.0, "ye_lowest": -1.0, "xe_highest": 0.0, "ye_highest": 7.0}
STATES = [
    {},  # the YAML's default encounter
    {"n": 3, "m": 7, "e_e": 55.0, "e_a": 130.0, "phi_e": 12.5, "phi_a": 50.0, "f": 0.02,
     "q": 0.05, "v": 4.0, "xa_nearest": -3.0, "ya_nearest": 2.0, "xa_lowest": 9.0,
     "ya_lowest": -1.0, "xa_highest": 0.5, "ya_highest": 14.0, "xe_nearest": 1.0,
     "ye_nearest": 1.0, "xe_lowest": 6.0, "ye_lowest": -7.0, "xe_highest": -2.0,
     "ye_highest": 3.0},
]
BINDING = {"xa": "ax", "ya": "ay", "xe": "bx", "ye": "by"}


def tree_state(overrides: dict) -> dict:
    """The overrides as the tree takes them: positions as measured observed bindings."""
    state = {}
    for name, value in overrides.items():
        prefix, _, rule = name.partition("_")
        state[f"who.{rule}.{BINDING[prefix]}" if prefix in BINDING else name] = value
    return state


def hand_state(overrides: dict) -> dict:
    state = dict(explore_config()["state"])
    state.update(POSITIONS)
    state.update(overrides)
    return state


def hand_w(s: dict) -> np.ndarray:
    """W = a1 ((a2 t_e + a3 r_e) / (a4 t_a + a5 r_a))^(m/n), a1 = 0.3, a2..a5 = 1."""
    t_e, r_e = GAMMA_E * s["e_e"], DELTA_E * s["e_e"]
    t_a, r_a = GAMMA_A * s["e_a"], DELTA_A * s["e_a"]
    return np.array([[0.3 * ((t_e * xa + r_e * xd) / (t_a * ya + r_a * yd)) ** (s["m"] / s["n"])
                      for ya, yd in POSTURE.values()] for xa, xd in POSTURE.values()])


def hand_e(s: dict, posture: str) -> np.ndarray:
    """E = b1 b11 (n-m) d + b2 n m (b12_e f phi_a - b12_a q phi_e) + b3 b13 n d / v."""
    n, m = s["n"], s["m"]
    out = np.empty((3, 3))
    for g, mine in enumerate(RULES):
        for k, theirs in enumerate(RULES):
            d = math.hypot(s[f"xa_{mine}"] - s[f"xe_{theirs}"],
                           s[f"ya_{mine}"] - s[f"ye_{theirs}"])
            out[g, k] = (3 * (n - m) * d
                         + n * m * (1 * s["f"] * F_SCALE[posture] * s["phi_a"]
                                    - 3 * s["q"] * s["phi_e"])
                         + 5 * n * d / s["v"])
    return out


def hand_h(s: dict) -> np.ndarray:
    """H = c0 + c1 rho [k phi_a e_e (g_e + d_e) - g phi_e e_a (g_a + d_a)], c0 = 0, c1 = rho = 1."""
    return np.array([[k * s["phi_a"] * s["e_e"] * (GAMMA_E + DELTA_E)
                      - g * s["phi_e"] * s["e_a"] * (GAMMA_A + DELTA_A)
                      for g in (s["m"], 1)] for k in (1, 2, 3)])


@pytest.mark.parametrize("overrides", STATES, ids=["default", "outnumbered"])
def test_explore_matrices_match_the_brief_by_hand(explore, overrides):
    s = hand_state(overrides)
    subgames, _ = explore.expand(tree_state(overrides))
    assert subgames[0].level == "what"
    np.testing.assert_allclose(subgames[0].matrix, hand_w(s), rtol=1e-12)
    seen = {"who": 0, "how": 0}
    for sub in subgames[1:]:
        seen[sub.level] += 1
        if sub.level == "who":
            np.testing.assert_allclose(sub.matrix, hand_e(s, sub.path[0]), rtol=1e-12)
        else:
            np.testing.assert_allclose(sub.matrix, hand_h(s), rtol=1e-12)
    assert seen["who"] >= 1 and seen["how"] >= 1


def test_every_solved_subgame_is_an_equilibrium(explore):
    for overrides in STATES:
        for sub in explore.expand(tree_state(overrides))[0]:
            # in the ally-maximises convention: costs are negated, and so is the value
            sign = 1.0 if sub.objective == "max" else -1.0
            a, x, y = sign * sub.matrix, sub.solution.ally, sub.solution.adversary
            value = sign * sub.solution.value
            assert x @ a @ y == pytest.approx(value, rel=1e-9, abs=1e-9)
            scale = max(1.0, float(np.abs(a).max()))
            assert (a @ y).max() - value <= 1e-9 * scale  # no better ally row
            assert value - (x @ a).min() <= 1e-9 * scale  # no better adversary column


def test_children_exist_exactly_for_played_parent_strategies(explore):
    subgames, leaves = explore.expand()
    root = subgames[0]
    played = {s for s, p in zip(root.ally, root.solution.ally, strict=True) if p > 0}
    assert {sub.path[0] for sub in subgames if sub.level == "who"} == played


def random_tree(rng: np.random.Generator, depth: int) -> dict:
    """A tree of random table games whose children read the parent's binding."""
    levels = {}
    for i in range(depth):
        rows, cols = rng.integers(1, 5, size=2)
        ally = {f"a{i}_{g}": {f"w{i}": float(rng.normal())} for g in range(rows)}
        adversary = [f"b{i}_{k}" for k in range(cols)]
        parent = f" + w{i - 1}" if i else ""
        table = [[f"{rng.normal():.6f}{parent}" for _ in range(cols)] for _ in range(rows)]
        levels[f"level{i}"] = {"objective": "max" if rng.random() < 0.5 else "min",
                               "ally": ally, "adversary": adversary,
                               "payoff": {"table": table}}
    return {"name": "random", "levels": levels}


@pytest.mark.parametrize("seed", range(40))
def test_joint_over_leaves_sums_to_one_and_follows_the_chain_rule(seed):
    rng = np.random.default_rng(seed)
    tree = load_game(random_tree(rng, depth=int(rng.integers(1, 5))), source="random")
    subgames, leaves = tree.expand()
    assert sum(p for _, p in leaves) == pytest.approx(1.0, abs=1e-12)
    by_path = {(sub.level, sub.path): sub for sub in subgames}
    for path, p in leaves:  # chain rule: product of each level's ally probability
        product = 1.0
        for depth, name in enumerate(path):
            sub = by_path[(f"level{depth}", path[:depth])]
            product *= sub.solution.ally[sub.ally.index(name)]
        assert p == pytest.approx(product, rel=1e-12)


def test_rules_pick_map_first_nonzero_and_sample():
    # level 1 is matching pennies (mixed 1/2); the child under 'h' is a sure 'x' (row
    # dominates); under 't' the child is mixed 1/4 : 3/4
    config = {"levels": {
        "one": {"objective": "max", "ally": {"h": {"w": 0}, "t": {"w": 1}},
                "adversary": ["H", "T"], "payoff": {"table": [[1, -1], [-1, 1]]}},
        "two": {"objective": "max", "ally": ["x", "y"], "adversary": ["X", "Y"],
                "payoff": {"table": [["1 + w * 2", "1 - w * 2"], ["1 - w * 4 / 3", "1 + w"]]}},
    }}
    tree = load_game(config, source="inline")
    leaves = dict(tree.expand()[1])
    # w = 1 child: [[3, -1], [-1/3, 2]]; x* = (2 + 1/3) / (3 + 1/3 + 2 + 1) = 7/19
    assert leaves[("h", "x")] == pytest.approx(0.5)
    assert leaves[("t", "x")] == pytest.approx(0.5 * 7 / 19)
    assert leaves[("t", "y")] == pytest.approx(0.5 * 12 / 19)
    assert tree.solve(rule="map").path == ("h", "x")
    assert tree.solve(rule="first_nonzero").path == ("h", "x")
    rng = np.random.default_rng(0)
    draws = [tree.solve(rule="sample", rng=rng).path for _ in range(4000)]
    share = draws.count(("t", "y")) / len(draws)
    assert share == pytest.approx(0.5 * 12 / 19, abs=0.03)


def test_first_nonzero_differs_from_map_when_first_is_not_most_probable():
    config = {"levels": {"one": {"objective": "max", "ally": ["a", "b"], "adversary": ["A", "B"],
                                 "payoff": {"table": [[3, 0], [0, 1]]}}}}
    tree = load_game(config, source="inline")  # x* = (1/4, 3/4)
    assert tree.solve(rule="first_nonzero").path == ("a",)
    assert tree.solve(rule="map").path == ("b",)


def test_minimised_level_reports_cost_value(explore):
    sub = next(s for s in explore.expand()[0] if s.level == "how")
    # H is separable: ally picks the cheapest row, adversary the costliest column
    h = sub.matrix
    assert sub.solution.pure
    assert sub.solution.value == pytest.approx(h.max(axis=1).min())


def test_cache_makes_repeated_states_lookups(explore):
    tree = load_game(explore_config(), source="explore.yaml")
    tree.solve({"n": 9})
    hits, misses, built = tree.cache.hits, tree.cache.misses, tree.built_hits
    tree._memo.clear()  # the same inputs again: every sub-game from the store, none built
    tree.solve({"n": 9})
    assert tree.built_hits > built and tree.cache.misses == misses
    tree._memo.clear()
    tree._built.clear()  # matrices rebuilt: the matrix cache has every solution
    tree.solve({"n": 9})
    assert tree.cache.hits > hits and tree.cache.misses == misses


def test_code_variant_loads_and_reads_the_ratio_tables():
    tree = load_game(explore_config("explore_code"), source="explore_code.yaml")
    env = tree.environment({"n": 10, "m": 4})  # m/n = 0.4: the <= 4/9 row
    assert (env["a2"], env["a3"], env["a4"], env["a5"]) == (1.1, 0.3, 1.3, 0.8)
    env = tree.environment({"n": 10, "m": 1})  # <= 1/5
    assert (env["a2"], env["a3"], env["a4"], env["a5"]) == (1.3, 0.5, 0.8, 1.3)
    decision = tree.solve()
    assert len(decision.path) == 3


def test_state_override_of_unknown_variable_is_refused(explore):
    from gutlab.errors import ConfigError

    with pytest.raises(ConfigError, match=r"unknown state variable 'nn'.*did you mean 'n'"):
        explore.solve({"nn": 3})


def test_load_does_not_mutate_config():
    config = explore_config()
    before = copy.deepcopy(config)
    load_game(config, source="explore.yaml")
    assert config == before
