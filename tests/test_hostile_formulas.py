"""Hostile formulas and game files (issue 8): each is refused in one line, fast, before solving.

Every error must name the file and the key, say what was wrong in one line, and quote at most
a short excerpt of the input; nothing may take more than a moment or any real memory.
"""

from __future__ import annotations

import copy
import math
import time
import tracemalloc

import numpy as np
import pytest
from scipy import stats

from gutlab.errors import ConfigError
from gutlab.formula import EXCERPT_WIDTH, MAX_DEPTH, FormulaError, compile_formula
from gutlab.plugins.helpers import MAX_POISSON_TERMS, poisson_mean
from gutlab.registry import registry
from gutlab.report import format_decision
from gutlab.tree import (
    MAX_CELLS,
    MAX_FILE_STEM,
    MAX_LEVELS,
    MAX_STRATEGIES,
    MAX_SUBGAMES,
    MAX_TREE_CELLS,
    MAX_TREE_FORMULAS,
    load_game,
)

NAMES = {"x", "y", "a"}
ENV = {"x": 2.0, "y": 3.0, "a": 1.0}
FILE, KEY = "g.yaml", "levels.what.payoff"


def refusal(text, names=NAMES) -> str:
    """The one-line message ``text`` is refused with (it must be refused at compile)."""
    with pytest.raises(FormulaError) as raised:
        compile_formula(text, names, file=FILE, key=KEY)
    return one_line(str(raised.value), FILE, KEY)


def one_line(message: str, file: str, key: str) -> str:
    assert "\n" not in message and "\x1b" not in message
    assert message.startswith(f"{file}: {key}: "), message
    return message


GAME = {
    "params": {"a": 2.0},
    "levels": {"what": {"objective": "max", "ally": {"g1": {"x": 1.0}, "g2": {"x": 4.0}},
                        "adversary": ["attack", "defend"], "payoff": "a * x"}},
}


def game_refusal(change, key: str | None = None) -> str:
    config = copy.deepcopy(GAME)
    change(config)
    started = time.perf_counter()
    with pytest.raises(ConfigError) as raised:
        load_game(config, source="conf/game/g.yaml")
    assert time.perf_counter() - started < 2.0  # refused at load, before any real work
    message = str(raised.value)
    assert "\n" not in message and "\x1b" not in message and len(message) < 400, message
    if key is not None:
        assert message.startswith(f"conf/game/g.yaml: {key}: "), message
    return message


def what(config: dict) -> dict:
    return config["levels"]["what"]


# -- 1. power chains compile in linear time ------------------------------------------------

POWER_CHAINS = [
    "x" + "**1" * 40,
    "x" + "**(1)" * 40,
    "x" + "**-1" * 40,
    "2" + "**x**2" * 25,
    "x" + "**(1+0*1)" * 40,
    "(" * 40 + "x" + ")**1" * 40,
    "1" + "**1" * 55,
]


@pytest.mark.parametrize("text", POWER_CHAINS, ids=range(len(POWER_CHAINS)))
def test_power_chains_compile_at_once(text):
    started = time.perf_counter()
    try:
        compile_formula(text, NAMES, file=FILE, key=KEY)
    except FormulaError as error:  # refusing is fine (a deep one is); taking long is not
        one_line(str(error), FILE, KEY)
    assert time.perf_counter() - started < 0.5


def test_literal_power_chain_is_still_bounded():
    assert "exponent" in refusal("2 ** 2 ** 2 ** 2 ** 2")  # 2 ** 65536
    assert compile_formula("x" + " ** 1" * 40, NAMES)(ENV) == 2.0


def test_compile_time_is_linear_in_length():
    """A guard against a quadratic blow-up on long hostile input, not a performance figure: CPU
    time (not wall time, so a busy machine cannot fail it); 300 terms compile in about 5 ms, a
    quadratic compiler would take seconds."""
    def seconds(terms: int) -> float:
        text = " + ".join(f"{i % 7} * x ** 2" for i in range(terms))
        started = time.process_time()
        compile_formula(text, NAMES)
        return time.process_time() - started

    seconds(10)  # warm up
    assert seconds(300) < 1.0


# -- 2. depth is real nesting, not length --------------------------------------------------

def test_long_flat_sums_and_chains_are_not_nesting():
    assert compile_formula("+".join(["a"] * 62), NAMES)(ENV) == 62.0
    assert compile_formula("+".join(["a"] * 1999), NAMES)(ENV) == 1999.0
    mixed = "x" + " - a + a * 1 / 1" * 200
    assert compile_formula(mixed, NAMES)(ENV) == pytest.approx(2.0)
    rows = np.arange(3.0).reshape(3, 1)
    np.testing.assert_array_equal(compile_formula("+".join(["x"] * 500), NAMES)({"x": rows}),
                                  500 * rows)


@pytest.mark.parametrize("text", ["-" * 3000 + "1", "-" * 3999, "not " * 900 + "x",
                                  "(" * 250 + "x" + ")" * 250, "sqrt(" * 61 + "x" + ")" * 61,
                                  "x if a else " * 61 + "y", "x + (" * 61 + "x" + ")" * 61])
def test_deep_nesting_is_one_clean_error(text):
    message = refusal(text)
    assert len(message) < 300


def test_nesting_up_to_the_limit_is_accepted():
    assert compile_formula("-" * MAX_DEPTH + "x", NAMES)(ENV) == 2.0


# -- 3. errors quote a short excerpt with a caret -------------------------------------------

@pytest.mark.parametrize(("text", "fault"), [
    (" + ".join(["a"] * 500) + " + zz + " + " + ".join(["a"] * 400), "^zz"),
    ("a + " * 500 + "x.real", "^x.real"),
    ("a + " * 500 + "sqrt(x, x)", "^sqrt"),
    ("a + " * 500 + "x +* y", "^* y"),
    ("a + " * 900 + "'long string'", "^'"),
])
def test_errors_quote_an_excerpt_around_the_fault(text, fault):
    message = refusal(text)
    assert len(message) < 2 * EXCERPT_WIDTH + 220, message
    assert fault in message.replace("\\'", "'")
    assert "column" in message


def test_evaluation_errors_quote_an_excerpt():
    formula = compile_formula("x ** (y * 100)" + " + a" * 900, NAMES, file=FILE, key=KEY)
    with pytest.raises(FormulaError) as raised:
        formula(ENV)
    assert "exceeds the limit" in one_line(str(raised.value), FILE, KEY)
    assert len(str(raised.value)) < 250


# -- 4. names are exact: no look-alikes ------------------------------------------------------

LOOK_ALIKES = [
    ("\uff41", "U+FF41", "'a'"),       # full-width a: Python folds it to 'a'
    ("\U0001d41a", "U+1D41A", "'a'"),  # mathematical bold a: folded too
    ("\u0430", "U+0430", "'a'"),       # Cyrillic a: not folded, looks the same
    ("\u03bf", "U+03BF", None),        # Greek omicron
    ("\u212a", "U+212A", "'K'"),       # Kelvin sign
]


@pytest.mark.parametrize(("char", "code", "letter"), LOOK_ALIKES)
def test_look_alike_in_a_formula_is_refused(char, code, letter):
    message = refusal(f"{char} * x")
    assert code in message
    if letter:
        assert f"is not the Latin letter {letter}" in message


@pytest.mark.parametrize(("char", "code", "letter"), LOOK_ALIKES)
@pytest.mark.parametrize("where", ["params", "state", "derived", "binding"])
def test_look_alike_as_a_declared_name_is_refused(char, code, letter, where):
    def change(config):
        if where == "binding":
            what(config)["ally"] = {"g1": {char: 1.0}, "g2": {char: 4.0}}
        elif where == "derived":
            config["derived"] = {char: "2 * a"}
        else:
            config[where] = {char: 100.0}

    message = game_refusal(change)
    assert code in message
    if letter:
        assert f"is not the Latin letter {letter}" in message


def test_full_width_name_cannot_shadow_an_ascii_one():
    # the issue's example: 'ａ * x' used to read params.a (2.0), not params.ａ (100.0)
    message = game_refusal(lambda c: (c["params"].update({"\uff41": 100.0}),
                                      what(c).update(payoff="\uff41 * x")))
    assert "U+FF41" in message


# -- 5. helpers are pure and check their arguments -----------------------------------------

@pytest.mark.parametrize("text", ["sqrt(x, x)", "exp(x, x)", "log(x, x)", "abs(x, x)",
                                  "floor(x, x)", "ceil(x, x)", "clip(x, 0, 1, x)",
                                  "where(x > 1, x, y, x)", "where(x)", "where(x + y)",
                                  "where(x, y)", "min(x)", "max(y)", "sqrt()",
                                  "poisson_mean(x, 99, x)", "poisson_mean()"])
def test_helpers_take_a_fixed_number_of_arguments(text):
    helpers = {name: registry("helper").get(name) for name in registry("helper").names()}
    with pytest.raises(FormulaError) as raised:
        compile_formula(text, NAMES, functions=helpers, file=FILE, key=KEY)
    assert "takes" in one_line(str(raised.value), FILE, KEY)


@pytest.mark.parametrize("payoff", ["sqrt(x, x) + x", "clip(x, 0, 1, x) + x",
                                    "exp(x, x) + x", "floor(x, x) + x"])
def test_numpy_out_argument_cannot_reach_a_binding(payoff):
    # numpy's third positional argument is 'out': sqrt(x, x) wrote into the binding array x
    message = game_refusal(lambda c: what(c).update(payoff=payoff), key="levels.what.payoff")
    assert "takes" in message


def test_a_helper_that_writes_into_its_argument_fails_cleanly(monkeypatch):
    def scribble(value):
        value += 100.0  # in place on an array argument
        return value

    monkeypatch.setitem(registry("helper")._items, "scribble", scribble)
    message = game_refusal(lambda c: what(c).update(payoff="scribble(x) + x"),
                           key="levels.what.payoff")
    assert "read-only" in message


def test_mismatched_shapes_are_one_line():
    formula = compile_formula("where(x + y > 0, x, y)", NAMES, file=FILE, key=KEY)
    with pytest.raises(FormulaError) as raised:
        formula({"x": np.ones((2, 1)), "y": np.ones((3, 1)), "a": 1.0})
    assert "broadcast" in one_line(str(raised.value), FILE, KEY)
    piecewise = registry("helper").get("piecewise")
    with pytest.raises(ValueError, match="do not broadcast"):
        piecewise(np.ones((2, 1)), np.ones((3, 1)), 1.0, 0.0)


def test_a_helper_returning_the_wrong_shape_is_one_line(monkeypatch):
    monkeypatch.setitem(registry("helper")._items, "spread", lambda v: np.ones(7))
    assert "matrix" in game_refusal(lambda c: what(c).update(payoff="spread(x)"),
                                    key="levels.what.payoff")
    assert "one number" in game_refusal(
        lambda c: what(c).update(ally={"g1": {"x": "spread(a)"}, "g2": {"x": 1.0}}),
        key="levels.what.ally.g1.x")


# -- 6. poisson_mean is bounded and needs no terms x matrix array --------------------------

def test_poisson_terms_are_bounded():
    with pytest.raises(ValueError, match="terms must be one whole number"):
        poisson_mean(2.0, MAX_POISSON_TERMS + 1)
    for bad in (0, 2.5, -3, np.ones(2)):
        with pytest.raises(ValueError, match="terms must be one whole number"):
            poisson_mean(2.0, bad)
    message = game_refusal(lambda c: what(c).update(payoff="poisson_mean(x, 10000)"),
                           key="levels.what.payoff")
    assert str(MAX_POISSON_TERMS) in message


def test_poisson_mean_matches_scipy_and_uses_no_terms_x_matrix_memory():
    lam = np.random.default_rng(0).uniform(0.0, 30.0, size=(100, 100))
    lam[0, 0] = 0.0
    tracemalloc.start()
    try:
        total = poisson_mean(lam, MAX_POISSON_TERMS)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 2_000_000  # a few matrices of 80 kB; terms x matrix would be 80 MB
    k = np.arange(41)  # an independent truncated sum, for a few cells
    for cell in [(0, 0), (3, 7), (99, 99)]:
        expected = float((k * stats.poisson.pmf(k, lam[cell])).sum())
        assert poisson_mean(lam[cell], 40) == pytest.approx(expected, rel=1e-12, abs=1e-300)
        assert poisson_mean(np.array([[lam[cell]]]), 40)[0, 0] == pytest.approx(expected,
                                                                               rel=1e-12)
    assert total[3, 7] == pytest.approx(lam[3, 7], rel=1e-9)  # the tail is negligible


# -- 7. numbers must be finite floats -------------------------------------------------------

@pytest.mark.parametrize("value", [10 ** 400, -(10 ** 400), math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("where", ["params", "state", "binding", "table"])
def test_numbers_must_be_finite_floats(value, where):
    def change(config):
        if where == "binding":
            what(config)["ally"]["g1"]["x"] = value
        elif where == "table":
            what(config)["payoff"] = {"table": [[value, 1], [0, 1]]}
        else:
            config[where] = {"z": value}

    message = game_refusal(change)
    assert "finite number" in message
    assert len(message) < 250


def test_huge_literal_in_a_formula_is_refused():
    assert "a number this large" in refusal("1" * 400 + " * x")
    assert "a number this large" in refusal("1e999 * x")


def test_state_override_that_is_not_a_number_is_one_line():
    tree = load_game({**GAME, "state": {"n": 1.0}}, source="g.yaml")
    for bad in ("many", [1], 10 ** 400):
        with pytest.raises(ConfigError, match="state variable 'n' must be a finite number"):
            tree.solve({"n": bad})


# -- 8. strategy lists: strings, unique, non-empty ------------------------------------------

@pytest.mark.parametrize(("strategies", "expected"), [
    (["attack", "attack"], "listed twice"),
    ([1, 2], "not a name"),
    ([None, "attack"], "not a name"),
    ([True, False], "YAML reads yes/no"),
    (["", "attack"], "not usable"),
    ([1.5, "attack"], "not a name"),
    ([["a"], "attack"], "not a name"),
])
def test_strategy_lists_hold_unique_names(strategies, expected):
    message = game_refusal(lambda c: what(c).update(adversary=strategies))
    assert expected in message
    assert "levels.what.adversary" in message


@pytest.mark.parametrize("key", [True, 1, None, ""])
def test_ally_mapping_keys_are_names(key):
    message = game_refusal(lambda c: what(c).update(ally={key: {"x": 1.0}, "g2": {"x": 4.0}}))
    assert "levels.what.ally" in message and "strategy" in message


def test_binding_names_of_mixed_types_are_one_line():
    message = game_refusal(lambda c: what(c).update(ally={"g1": {1: 1.0}, "g2": {"x": 4.0}}),
                           key="levels.what.ally.g1[1]")
    assert "not a usable variable name" in message


# -- 9. size limits at load, before any solving ---------------------------------------------

def levels_of(count: int, strategies: int, adversaries: int = 2) -> dict:
    return {f"l{i}": {"objective": "max", "ally": [f"s{j}" for j in range(strategies)],
                      "adversary": [f"t{j}" for j in range(adversaries)],
                      "payoff": "a"} for i in range(count)}


@pytest.mark.parametrize(("levels", "expected"), [
    (levels_of(1, MAX_STRATEGIES + 1), f"the limit is {MAX_STRATEGIES}"),
    (levels_of(1, 2, MAX_STRATEGIES + 1), f"the limit is {MAX_STRATEGIES}"),
    (levels_of(1, 2000, 2000), f"the limit is {MAX_STRATEGIES}"),
    (levels_of(1, 60, 60), f"the limit is {MAX_CELLS}"),
    (levels_of(MAX_LEVELS + 1, 1), f"the limit is {MAX_LEVELS}"),
    (levels_of(7, 10), f"the limit is {MAX_SUBGAMES}"),
    (levels_of(10, 10), f"the limit is {MAX_SUBGAMES}"),
    (levels_of(3, 50, 50), f"the limit is {MAX_TREE_CELLS}"),
])
def test_trees_too_big_to_solve_are_refused_at_load(levels, expected, monkeypatch):
    def no_solving(*args, **kwargs):
        raise AssertionError("solved a sub-game of a tree that should have been refused")

    monkeypatch.setattr("gutlab.tree.GameTree.expand", no_solving)
    assert expected in game_refusal(lambda c: c.update(levels=levels))


def test_too_many_bindings_are_refused_at_load(monkeypatch):
    monkeypatch.setattr("gutlab.tree.GameTree.expand", lambda *a, **k: pytest.fail("solved"))
    # 100 sub-games at level two, each evaluating 100 strategies x 20 bindings
    many = {f"s{g}": {f"w{b}": 1.0 for b in range(20)} for g in range(100)}
    levels = {"one": {"objective": "max", "ally": [f"s{g}" for g in range(100)],
                      "adversary": ["t"], "payoff": "1"},
              "two": {"objective": "max", "ally": many, "adversary": ["t"], "payoff": "w0"}}
    assert f"the limit is {MAX_TREE_FORMULAS}" in game_refusal(lambda c: c.update(levels=levels))


def test_payoffs_near_the_float_limit_solve_or_refuse_cleanly():
    table = [[1.7e308, -1.7e308], [-1.7e308, 1.7e308]]  # their range overflows a float
    tree = load_game({"levels": {"l": {"objective": "max", "ally": ["a", "b"],
                                       "adversary": ["c", "d"], "payoff": {"table": table}}}},
                     source="g.yaml")
    np.testing.assert_allclose(tree.expand()[0][0].solution.ally, [0.5, 0.5])


def test_a_tree_at_the_limits_of_real_use_loads():
    assert load_game({**GAME, "levels": levels_of(3, 3, 3)}, source="g.yaml").solve().path


# -- 10. level and strategy names are safe for file names -----------------------------------

@pytest.mark.parametrize("name", ["x/../../y", "../etc", ".hidden", "-rf", "a b", "a.b",
                                  "nul\x00", "C:\\x", "a" * 41])
def test_level_names_are_safe_labels(name):
    message = game_refusal(lambda c: c.update(levels={name: what(c)}))
    assert "level" in message and "not usable" in message


@pytest.mark.parametrize("name", ["x/../../y", "..", "a b", "\x1b[2J"])
def test_strategy_names_are_safe_labels(name):
    assert "not usable" in game_refusal(lambda c: what(c).update(adversary=[name, "b"]))


def test_file_stem_is_safe_and_bounded():
    long_name = "s" * 40
    config = {**GAME, "levels": {f"{'l' * 38}{i}": {"objective": "max", "ally": [long_name],
                                                     "adversary": ["t"], "payoff": "a"}
                                 for i in range(MAX_LEVELS)}}
    subgames = load_game(config, source="g.yaml").expand()[0]
    stems = [sub.file_stem(index) for index, sub in enumerate(subgames)]
    assert all(len(stem) <= MAX_FILE_STEM for stem in stems)
    assert len(set(stems)) == len(stems)
    assert all("/" not in stem and ".." not in stem for stem in stems)
    assert subgames[0].file_stem(0) == f"00_{'l' * 38}0"


# -- 11. nothing from the file reaches the terminal raw -------------------------------------

def test_report_escapes_non_printable_text():
    config = copy.deepcopy(GAME)
    what(config)["question"] = "attack?\x1b[2J\x1b]0;owned\x07 \u202eevil"
    tree = load_game(config, source="g.yaml")
    text = format_decision(tree, tree.solve())
    assert "\x1b" not in text and "\x07" not in text and "\u202e" not in text
    assert "\\x1b[2J" in text and "\\u202e" in text


def test_names_with_control_characters_are_refused_in_one_escaped_line():
    message = game_refusal(lambda c: c["params"].update({"\x1b[2Jz": 1.0}))
    assert "\\x1b" in message
