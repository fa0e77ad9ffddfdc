"""What makes a decision cheap without changing it: literal bindings read once, sibling
sub-games that read no differing ancestor binding built once, exact keys for that reuse."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from gutlab.formula import FormulaError, compile_formula
from gutlab.tree import GameTree, load_game

CONF = Path(__file__).resolve().parent.parent / "conf" / "game"


def explore() -> GameTree:
    return load_game(yaml.safe_load((CONF / "explore.yaml").read_text()), source="explore.yaml")


def test_literal_formulas_carry_their_value_and_others_do_not():
    assert compile_formula("4/3", set()).constant == 4 / 3
    assert compile_formula(2, set()).constant == 2.0
    assert compile_formula("x * 2", {"x"}).constant is None
    assert compile_formula("sqrt(4)", set()).constant is None  # a call is evaluated each time


def test_a_computed_exponent_is_still_bounded():
    formula = compile_formula("x ** (m / n)", {"x", "m", "n"})
    assert formula({"x": 2.0, "m": 6.0, "n": 2.0}) == 8.0
    with pytest.raises(FormulaError, match="exceeds the limit"):
        formula({"x": 2.0, "m": 650.0, "n": 1.0})
    with pytest.raises(FormulaError, match="exceeds the limit"):
        formula({"x": 2.0, "m": np.array([1.0, 650.0]), "n": 1.0})


def test_siblings_that_read_no_ancestor_binding_are_built_once(monkeypatch):
    tree = explore()
    built = []
    inner = GameTree._matrix

    def counting(self, level, env):
        built.append(level.name)
        return inner(self, level, env)

    monkeypatch.setattr(GameTree, "_matrix", counting)
    # a state where level 1 mixes, so both postures get a 'who' and each target a 'how'
    state = {"n": 6.0, "m": 6.0, "e_e": 100.0, "e_a": 100.0}
    decision = tree.solve(state)
    how = [sub for sub in decision.subgames if sub.level == "how"]
    assert len(how) > 1  # several parents reach the 'how' level ...
    assert built.count("how") == 1  # ... whose payoff reads no parent binding: built once
    assert len({sub.path for sub in how}) == len(how)  # every sub-game keeps its own path
    for sub in how[1:]:
        assert np.array_equal(sub.matrix, how[0].matrix)
        assert sub.matrix is not how[0].matrix  # each its own array
    # 'who' reads the posture's f_scale: one per posture, as before
    assert built.count("who") == sum(sub.level == "who" for sub in decision.subgames)


def test_ancestor_values_equal_under_equality_but_not_the_same_get_their_own_game():
    # 0.0 == -0.0, yet 1/x tells them apart: the two children must not share a matrix
    game = {
        "levels": {
            "top": {"objective": "max", "ally": {"a": {"x": 0.0}, "b": {"x": "-0.0"}},
                    "adversary": ["p", "q"], "payoff": {"table": [[1, 0], [0, 1]]}},
            "low": {"objective": "max", "ally": ["c", "d"], "adversary": ["r"],
                    "payoff": {"table": [["where(1 / x > 0, 1, 2)"], ["0"]]}},
        },
    }
    tree = load_game(game, source="signed.yaml")
    low = {sub.path: sub.matrix for sub in tree.solve().subgames if sub.level == "low"}
    assert low[("a",)][0, 0] == 1.0
    assert low[("b",)][0, 0] == 2.0
