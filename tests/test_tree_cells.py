"""Children indexed by the parent's (ally, adversary) cell, and per-solve random draws."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from gutlab.errors import ConfigError
from gutlab.tree import CELL_SEPARATOR, load_game

# Level 1 is matching pennies (x = y = 1/2: every cell is played with 1/4). Level 2 reads the
# parent's adversary binding `k`: under column `tails` (k = 1) its ally prefers `up`, under
# `heads` (k = 0) `down`, each a pure saddle, so the child depends on the whole cell.
CELLS = {
    "name": "cells",
    "params": {"bias": 0.1},
    "levels": {
        "first": {
            "objective": "max",
            "ally": {"h": {"f": 0}, "t": {"f": 1}},
            "adversary": {"heads": {"k": 0}, "tails": {"k": 1}},
            "payoff": {"table": [[1, -1], [-1, 1]]},
        },
        "second": {
            "objective": "max",
            "branch": "cell",
            "ally": {"up": {"u": 1}, "down": {"u": 0}},
            "adversary": ["left", "right"],
            "payoff": "(2 * k - 1) * (2 * u - 1) + bias * f",
        },
    },
}


def game(**changes) -> dict:
    config = copy.deepcopy(CELLS)
    for path, value in changes.items():
        node = config
        *parents, last = path.split("__")
        for part in parents:
            node = node[part]
        node[last] = value
    return config


def test_one_sub_game_per_played_cell_reading_the_adversary_binding():
    tree = load_game(game(), source="cells.yaml")
    decision = tree.solve()
    children = {sub.path: sub for sub in decision.subgames if sub.level == "second"}
    assert set(children) == {(f"{a}{CELL_SEPARATOR}{k}",) for a in ("h", "t")
                             for k in ("heads", "tails")}
    for (label,), sub in children.items():
        ally, against = label.split(CELL_SEPARATOR)
        k, f = (against == "tails"), (ally == "t")
        expected = np.array([[1, 1], [-1, -1]]) * (1 if k else -1) + 0.1 * f
        np.testing.assert_allclose(sub.matrix, expected)
        assert sub.solution.ally[0 if k else 1] == pytest.approx(1.0)


def test_path_probability_multiplies_ally_adversary_and_child():
    tree = load_game(game(), source="cells.yaml")
    leaves = dict(tree.solve().leaves)
    # x_f * y_k * x_a|(f,k): 1/2 * 1/2 * 1 for the child's pure choice, 0 for the other
    for f in ("h", "t"):
        assert leaves[(f"{f}.vs.tails", "up")] == pytest.approx(0.25)
        assert leaves[(f"{f}.vs.heads", "down")] == pytest.approx(0.25)
    assert len(leaves) == 4
    assert sum(leaves.values()) == pytest.approx(1.0)


def test_the_executed_path_names_ally_strategies_only():
    decision = load_game(game(), source="cells.yaml").solve(rule="first_nonzero")
    assert decision.path == ("h", "down")
    assert decision.leaf == ("h.vs.heads", "down")
    assert decision.choice == {"first": "h", "second": "down"}
    assert decision.probability == pytest.approx(0.25)


def test_without_branch_the_child_cannot_read_the_adversary_binding():
    config = game()
    del config["levels"]["second"]["branch"]
    with pytest.raises(ConfigError, match="k"):
        load_game(config, source="cells.yaml")


def test_default_branch_is_one_sub_game_per_ally_strategy():
    config = game(levels__second__payoff="(2 * u - 1) + bias * f")
    del config["levels"]["second"]["branch"]
    paths = {sub.path for sub in load_game(config, source="c.yaml").solve().subgames
             if sub.level == "second"}
    assert paths == {("h",), ("t",)}


@pytest.mark.parametrize(("change", "message"), [
    ({"levels__first__branch": "cell"}, "no parent"),
    ({"levels__second__branch": "cells"}, "unknown branch"),
    ({"levels__second__branch": True}, "unknown branch"),
])
def test_bad_branch_is_one_config_error(change, message):
    with pytest.raises(ConfigError, match=message) as error:
        load_game(game(**change), source="cells.yaml")
    assert "branch" in str(error.value) and "cells.yaml" in str(error.value)


def test_cell_branching_counts_toward_the_sub_game_limit():
    # 40 x 40 at the root, then one sub-game per cell: 1600 > MAX_SUBGAMES (1000)
    wide = {f"s{i}": {"f": i} for i in range(40)}
    config = game(levels__first__ally=wide,
                  levels__first__adversary={f"c{i}": {"k": i} for i in range(40)},
                  levels__first__payoff="f - k")
    with pytest.raises(ConfigError, match="sub-games"):
        load_game(config, source="cells.yaml")
    del config["levels"]["second"]["branch"]
    config["levels"]["second"]["payoff"] = "u + f"
    load_game(config, source="cells.yaml")  # 1 + 40 sub-games without cells


# -- draws ----------------------------------------------------------------------------------

DRAWN = {
    "name": "drawn",
    "draws": {"beta": {"normal": [1.2, 0.1]}, "gamma": {"uniform": [0.5, 1.0]}},
    "levels": {
        "only": {
            "objective": "min",
            "ally": {"near": {"d": 1.0}, "far": {"d": 2.0}},
            "adversary": {"one": {"c": "beta"}, "two": {"c": "gamma"}},
            "payoff": "c * d",
        },
    },
}


def test_draws_come_from_the_generator_in_declared_order():
    tree = load_game(DRAWN, source="drawn.yaml")
    decision = tree.solve(rng=np.random.default_rng(7))
    rng = np.random.default_rng(7)
    beta, gamma = rng.normal(1.2, 0.1), rng.uniform(0.5, 1.0)
    assert decision.drawn == {"beta": beta, "gamma": gamma}
    np.testing.assert_allclose(decision.subgames[0].matrix,
                               [[beta, gamma], [2 * beta, 2 * gamma]])


def test_draws_are_fresh_per_solve_and_deterministic_for_a_seed():
    tree = load_game(DRAWN, source="drawn.yaml")
    rng = np.random.default_rng(3)
    first, second = tree.solve(rng=rng).drawn, tree.solve(rng=rng).drawn
    assert first != second
    again = np.random.default_rng(3)
    assert [tree.solve(rng=again).drawn for _ in range(2)] == [first, second]


def test_without_a_generator_draws_take_their_means():
    decision = load_game(DRAWN, source="drawn.yaml").solve()
    assert decision.drawn == {}
    np.testing.assert_allclose(decision.subgames[0].matrix, [[1.2, 0.75], [2.4, 1.5]])


@pytest.mark.parametrize(("draws", "message"), [
    ({"beta": {"normal": [1.0, -0.1]}}, "sd -0.1 is below 0"),
    ({"beta": {"uniform": [2.0, 1.0]}}, "high 1 is below low"),
    ({"beta": {"poisson": [1.0, 1.0]}}, "one distribution"),
    ({"beta": {"normal": [1.0]}}, r"expected \[mean, sd\]"),
    ({"beta": {"normal": ["a", 1.0]}}, "expected a number"),
    ({"beta": {"normal": [float("nan"), 1.0]}}, "finite"),
    ({"beta": 1.2}, "one distribution"),
    ({"pi": {"normal": [1.0, 1.0]}}, "built-in"),
    ({f"b{i}": {"normal": [1.0, 1.0]} for i in range(101)}, "limit is 100"),
])
def test_bad_draws_are_one_config_error(draws, message):
    config = {**DRAWN, "draws": draws}
    with pytest.raises(ConfigError, match=message) as error:
        load_game(config, source="drawn.yaml")
    assert "draws" in str(error.value) and "drawn.yaml" in str(error.value)


def test_a_draw_clashing_with_a_param_is_refused():
    config = {**DRAWN, "params": {"beta": 1.0}}
    with pytest.raises(ConfigError, match="declared twice"):
        load_game(config, source="drawn.yaml")
