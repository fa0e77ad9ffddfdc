"""The compiled formula equals node-by-node evaluation bit for bit, and runs nothing but itself.

The reference here walks the parsed formula and applies, node by node, the numpy operation
each node stood for before formulas were compiled to one function (``operator.add`` for
``+``, ``np.true_divide`` for ``/``, ``np.power`` for ``**``, ...). The compiled function must
give the very same bits (``==`` on floats, NaN where NaN, the sign of a zero), on random
formulas, random scalars and row/column vectors, and on every formula of the shipped games.
"""

from __future__ import annotations

import ast
import math
import operator
import re
from pathlib import Path

import numpy as np
import pytest
import yaml

from gutlab import formula as formula_module
from gutlab.formula import BUILTIN_FUNCTIONS, CONSTANTS, FormulaError, compile_formula
from gutlab.registry import registry
from gutlab.tree import GameTree, load_game

CONF = Path(__file__).resolve().parent.parent / "conf" / "game"

_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: np.true_divide, ast.FloorDiv: np.floor_divide, ast.Mod: np.mod}
_COMPARE = {ast.Lt: np.less, ast.LtE: np.less_equal, ast.Gt: np.greater,
            ast.GtE: np.greater_equal, ast.Eq: np.equal, ast.NotEq: np.not_equal}


def reference(node: ast.AST, env: dict, functions: dict):
    """The value of ``node``, one numpy operation per node (errors raise as they come)."""
    def value(child):
        return reference(child, env, functions)

    if isinstance(node, ast.Constant):
        return float(node.value)
    if isinstance(node, ast.Name):
        return env[node.id] if node.id in env else CONSTANTS[node.id]
    if isinstance(node, ast.BinOp):
        left, right = value(node.left), value(node.right)
        if isinstance(node.op, ast.Pow):
            exponent = np.asarray(right, dtype=float)
            if np.any(np.abs(exponent) > formula_module.MAX_EXPONENT):
                raise ValueError("exponent beyond the limit")
            return np.power(np.asarray(left, dtype=float), exponent)
        return _BINARY[type(node.op)](left, right)
    if isinstance(node, ast.UnaryOp):
        operand = value(node.operand)
        if isinstance(node.op, ast.Not):
            return np.logical_not(operand)
        return -operand if isinstance(node.op, ast.USub) else +operand
    if isinstance(node, ast.Compare):
        values = [value(n) for n in (node.left, *node.comparators)]
        result = _COMPARE[type(node.ops[0])](values[0], values[1])
        for i, op in enumerate(node.ops[1:], start=1):
            result = np.logical_and(result, _COMPARE[type(op)](values[i], values[i + 1]))
        return np.asarray(result, dtype=float)
    if isinstance(node, ast.BoolOp):
        combine = np.logical_and if isinstance(node.op, ast.And) else np.logical_or
        result = value(node.values[0])
        for part in node.values[1:]:
            result = combine(result, value(part))
        return result.astype(float) if isinstance(result, np.ndarray) else float(result)
    if isinstance(node, ast.IfExp):
        return np.where(value(node.test), value(node.body), value(node.orelse))
    if isinstance(node, ast.Call):
        function = functions.get(node.func.id) or BUILTIN_FUNCTIONS[node.func.id]
        return function(*[value(arg) for arg in node.args])
    raise AssertionError(f"unexpected node {ast.dump(node)}")


def evaluate_reference(text: str, env: dict, functions: dict | None = None):
    with np.errstate(all="ignore"):
        return reference(ast.parse(text.strip(), mode="eval").body, env, functions or {})


def same_bits(a, b) -> bool:
    """Equal shapes and values, NaN where NaN, and the same sign of every zero."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return (a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
            and np.array_equal(np.signbit(a), np.signbit(b)))


def assert_matches(text: str, names, env: dict, functions: dict | None = None) -> None:
    compiled = compile_formula(text, names, functions=functions)
    try:
        expected = evaluate_reference(text, env, functions)
    except (ValueError, TypeError, ArithmeticError, IndexError):
        with pytest.raises(FormulaError):
            compiled(env)
        return
    got = compiled(env)
    assert same_bits(got, expected), (text, got, expected)


# -- random formulas -----------------------------------------------------------------------

LEAVES = ["x", "w", "y", "z", "0.5", "2", "3", "0", "1e-3", "7", "pi"]
OPERATORS = ["+", "-", "*", "/", "//", "%"]
FUNCTIONS = ["sqrt", "exp", "log", "abs", "floor", "ceil"]


def random_formula(rng: np.random.Generator, depth: int, pool: list[str]) -> str:
    """A random formula; sub-formulas already made are reused now and then (the compiler then
    computes them once)."""
    if pool and rng.random() < 0.15:
        return pool[rng.integers(len(pool))]
    if depth == 0 or rng.random() < 0.2:
        return LEAVES[rng.integers(len(LEAVES))]
    a = random_formula(rng, depth - 1, pool)
    b = random_formula(rng, depth - 1, pool)
    kind = rng.integers(10)
    if kind < 4:
        text = f"({a} {OPERATORS[rng.integers(len(OPERATORS))]} {b})"
    elif kind == 4:
        text = f"({a}) ** {['2', '0.5', '3', '-1', '(w / 4)'][rng.integers(5)]}"
    elif kind == 5:
        text = f"{FUNCTIONS[rng.integers(len(FUNCTIONS))]}({a})"
    elif kind == 6:
        text = f"{['min', 'max'][rng.integers(2)]}({a}, {b}, x)"
    elif kind == 7:
        text = f"({a} if {b} > {a} else -{b})"
    elif kind == 8:
        text = f"(({a} < {b} <= 3) + ({a} > 0 and not {b}) - ({b} or 0))"
    else:
        text = f"where({a} >= {b}, {b}, clip({a}, -1, 2))"
    pool.append(text)
    return text


def random_env(rng: np.random.Generator) -> dict:
    special = np.array([0.0, -0.0, 1.0, -1.0, 2.5, -3.25, 1e-300, 1e300, 0.1, 7.0])

    def pick(shape):
        values = np.where(rng.random(shape) < 0.4, rng.choice(special, shape),
                          rng.normal(0, 3, shape))
        return values

    return {"x": float(pick(())), "w": float(rng.uniform(-2, 2)),
            "y": pick((1, 3)), "z": pick((2, 1))}


@pytest.mark.parametrize("seed", range(8))
def test_random_formulas_equal_node_by_node_evaluation(seed):
    rng = np.random.default_rng(seed)
    names = {"x", "w", "y", "z"}
    for _ in range(60):
        pool: list[str] = []
        text = random_formula(rng, 4, pool)
        while len(text) > formula_module.MAX_LENGTH:
            pool = []
            text = random_formula(rng, 3, pool)
        for _ in range(3):
            assert_matches(text, names, random_env(rng))


@pytest.mark.parametrize("text", [
    "x / w", "1 / x", "x / 0", "0 / x", "-0.0 / x", "x / -0.0", "(x - x) / (w - w)",
    "1e300 / 1e-300", "x / w / w / x", "(x / 2) ** (w / 4)", "y / x", "x / z",
])
def test_divisions_of_scalars_and_arrays_are_numpy_divisions(text):
    names = {"x", "w", "y", "z"}
    for x in (0.0, -0.0, 3.0, -7.5, 1e-310, math.inf, math.nan):
        env = {"x": x, "w": 1.5, "y": np.array([[0.0, -0.0, 2.0]]), "z": np.ones((2, 1))}
        assert_matches(text, names, env)


def test_divisions_of_what_helpers_return_are_numpy_divisions():
    helpers = {"big": lambda v: 2 ** 60 + 3, "three": lambda v: 3, "pair": lambda v: [v, -v],
               "huge": lambda v: 10 ** 400}
    for text in ("big(x) / three(x)", "pair(x) / x", "x / pair(x)", "three(x) / 0",
                 "huge(x) / x"):
        assert_matches(text, {"x"}, {"x": 2.0}, helpers)


def shipped_formulas():
    """(game, key, formula text) of every formula in conf/game."""
    for path in sorted(CONF.glob("*.yaml")):
        config = yaml.safe_load(path.read_text())
        for name, text in (config.get("derived") or {}).items():
            yield path.stem, f"derived.{name}", text
        for level_name, level in config["levels"].items():
            payoff = level["payoff"]
            cells = ([("payoff", payoff)] if not isinstance(payoff, dict) else
                     [(f"payoff.table[{g}][{k}]", cell)
                      for g, row in enumerate(payoff["table"]) for k, cell in enumerate(row)])
            for key, text in cells:
                yield path.stem, f"levels.{level_name}.{key}", text


@pytest.mark.parametrize(("game", "key", "text"), [
    case for case in shipped_formulas() if isinstance(case[2], str)])
def test_shipped_game_formulas_equal_node_by_node_evaluation(game, key, text):
    helpers = {name: registry("helper").get(name) for name in registry("helper").names()}
    names = set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", text)) - set(helpers) - set(
        BUILTIN_FUNCTIONS) - set(CONSTANTS)
    rng = np.random.default_rng(sum(map(ord, key)))
    for trial in range(20):
        # each name a positive scalar, a row or a column (the shapes bindings take)
        env = {}
        for i, name in enumerate(sorted(names)):
            shape = [(), (1, 3), (3, 1)][(i + trial) % 3] if trial % 2 else ()
            env[name] = (float(rng.uniform(0.1, 50)) if shape == ()
                         else rng.uniform(-30, 30, shape))
        assert_matches(text, names, env, helpers)


# -- what the compiled function is -----------------------------------------------------------

def test_the_compiled_function_names_only_its_own_variables():
    # declared names that are also Python builtins stay keys of env, never identifiers
    formula = compile_formula("open * exec + eval - open / 2", {"open", "exec", "eval"})
    code = formula._evaluate.__code__
    identifiers = set(code.co_names) | set(code.co_varnames)
    assert all(re.fullmatch(r"env|_v\d+", name) for name in identifiers), identifiers
    assert formula._evaluate.__globals__["__builtins__"] == {}
    assert formula({"open": 4.0, "exec": 2.0, "eval": 1.0}) == 4.0 * 2.0 + 1.0 - 4.0 / 2


def counting(function, calls: list):
    def counted(*args):
        calls.append(args)
        return function(*args)
    return counted


def test_a_repeated_sub_expression_is_computed_once(monkeypatch):
    calls: list = []
    monkeypatch.setitem(formula_module._BUILTINS, "sqrt",
                        (counting(np.sqrt, calls), 1, 1))
    text = "sqrt((x - y) ** 2) + 2 * sqrt((x - y) ** 2) / sqrt((x - y) ** 2)"
    env = {"x": np.array([[1.0], [4.0]]), "y": np.array([[0.5, -2.0, 9.0]])}
    value = compile_formula(text, {"x", "y"})(env)
    assert len(calls) == 1
    assert same_bits(value, evaluate_reference(text, env, {"sqrt": np.sqrt}))


def test_a_repeated_helper_call_is_computed_once(monkeypatch):
    calls: list = []
    monkeypatch.setitem(formula_module._BUILTINS, "sqrt",
                        (counting(np.sqrt, calls), 1, 1))
    twice_calls: list = []
    helpers = {"twice": counting(lambda v: 2 * v, twice_calls)}
    value = compile_formula("twice(sqrt(x)) + twice(sqrt(x)) * sqrt(x)", {"x"},
                            functions=helpers)({"x": 4.0})
    assert (len(calls), len(twice_calls)) == (1, 1)  # helpers are pure (plugins/helpers.py)
    assert value == 4.0 + 4.0 * 2.0


# -- decisions: a level met again with the same inputs is neither built nor solved ----------

def explore() -> GameTree:
    return load_game(yaml.safe_load((CONF / "explore.yaml").read_text()), source="explore.yaml")


def observed_state(rng: np.random.Generator) -> dict:
    state = {"n": float(rng.integers(1, 30)), "m": float(rng.integers(1, 30)),
             "e_e": float(rng.uniform(20, 100)), "e_a": float(rng.uniform(20, 150))}
    for binding in ("ax", "ay", "bx", "by"):
        for rule in ("nearest", "lowest", "highest"):
            state[f"who.{rule}.{binding}"] = float(rng.uniform(-30, 30))
    return state


def built_levels(monkeypatch) -> list[str]:
    built: list[str] = []
    inner = GameTree._matrix

    def counted(self, level, env):
        built.append(level.name)
        return inner(self, level, env)

    monkeypatch.setattr(GameTree, "_matrix", counted)
    return built


def same_decision(a, b) -> bool:
    return (a.path == b.path and a.leaves == b.leaves and len(a.subgames) == len(b.subgames)
            and all(x.path == y.path and same_bits(x.matrix, y.matrix)
                    and same_bits(x.solution.ally, y.solution.ally)
                    and x.solution.value == y.solution.value
                    for x, y in zip(a.subgames, b.subgames, strict=True)))


def test_the_same_inputs_again_build_nothing_and_decide_the_same(monkeypatch):
    tree, fresh = explore(), explore()
    built = built_levels(monkeypatch)
    rng = np.random.default_rng(3)
    for state in [observed_state(rng) for _ in range(12)]:
        first = tree.solve(state)
        tree._memo.clear()
        before = len(built)
        again = tree.solve(state)
        assert len(built) == before  # every sub-game from the store by inputs
        assert same_decision(first, again)
        assert same_decision(first, fresh.solve(state))  # as a tree that never met it


def test_a_changed_measured_value_rebuilds_only_the_level_reading_it(monkeypatch):
    tree = explore()
    built = built_levels(monkeypatch)
    state = {**observed_state(np.random.default_rng(5)), "n": 6.0, "m": 6.0}
    tree.solve(state)
    del built[:]
    moved = {**state, "who.lowest.ax": state["who.lowest.ax"] + 1.0}
    decision = tree.solve(moved)
    assert set(built) == {"who"}
    assert same_decision(decision, explore().solve(moved))


def test_a_state_value_of_minus_zero_is_not_zero():
    game = {
        "state": {"x": 1.0},
        "levels": {"top": {"objective": "max", "ally": ["a", "b"], "adversary": ["r"],
                           "payoff": {"table": [["where(1 / x > 0, 1, 2)"], ["0"]]}}},
    }
    tree = load_game(game, source="signed.yaml")
    assert tree.solve({"x": 0.0}).subgames[0].matrix[0, 0] == 1.0
    assert tree.solve({"x": -0.0}).subgames[0].matrix[0, 0] == 2.0  # neither memo mixes them


def test_absent_measured_values_are_kept_apart_from_given_ones():
    tree = explore()
    default = tree.solve()  # no measured value: every strategy's declared default
    given = {f"who.{rule}.{b}": 0.5 for rule in ("nearest", "lowest", "highest")
             for b in ("ax", "ay", "bx", "by")}
    measured = tree.solve(given)
    who = [sub for sub in measured.subgames if sub.level == "who"]
    assert all(np.all(sub.matrix == who[0].matrix[0, 0]) for sub in who)  # d = 0 everywhere
    tree._memo.clear()
    assert same_decision(tree.solve(), default)
    assert same_decision(default, explore().solve())


def test_an_environment_holding_an_array_is_built_and_not_kept():
    tree = explore()
    level = tree.levels[2]  # 'how' reads e_e
    tree.solve_level(level, tree.environment(), ())
    assert len(tree._built) == 1
    column = np.array([[100.0], [50.0], [20.0]])  # a caller's own environment: one per row
    env = {**tree.environment(), "e_e": column}
    sub = tree.solve_level(level, env, ())
    assert len(tree._built) == 1  # an array is no key: built, solved, not kept
    rows = [tree.solve_level(level, {**tree.environment({"e_e": float(e)})}, ()).matrix[g]
            for g, e in enumerate(column.ravel())]
    assert same_bits(sub.matrix, np.array(rows))


def test_a_division_keeps_numpys_float64_beside_float32():
    """Two Python floats divide to numpy's float64, as np.true_divide gives them: a Python
    float beside a float32 helper value would be rounded to float32."""
    env = {"x": 3.0, "y": 7.0, "z": np.float32(0.1)}
    value = compile_formula("(x / y) * z", {"x", "y", "z"})(env)
    expected = np.true_divide(3.0, 7.0) * np.float32(0.1)
    assert type(value) is type(expected) and np.asarray(value).dtype == np.float64
    assert same_bits(value, expected)


def test_aliased_formulas_are_compiled_once_and_name_their_own_key():
    text = " + ".join(["x"] * 20)
    game = {"state": {"x": 1.0},
            "levels": {"top": {"objective": "max", "ally": ["a", "b"], "adversary": ["r", "s"],
                               "payoff": {"table": [[text, text], [text, "0"]]}}}}
    table = load_game(game, source="alias.yaml").levels[0].payoff
    assert table[0][0]._evaluate is table[1][0]._evaluate  # one compilation
    assert (table[0][1].key, table[1][0].key) == ("levels.top.payoff.table[0][1]",
                                                  "levels.top.payoff.table[1][0]")


def test_a_game_whose_aliases_repeat_too_much_formula_text_is_refused_at_once():
    from gutlab.errors import ConfigError
    from gutlab.tree import MAX_GAME_FORMULA_TEXT

    text = " + ".join(["x"] * 900)  # 3598 characters, under the per-formula limit
    cells = MAX_GAME_FORMULA_TEXT // len(text) + 1
    game = {"state": {"x": 1.0},
            "levels": {"top": {"objective": "max", "ally": [f"a{i}" for i in range(cells)],
                               "adversary": ["r"],
                               "payoff": {"table": [[text] for _ in range(cells)]}}}}
    with pytest.raises(ConfigError, match="more than 100000 characters") as refused:
        load_game(game, source="bomb.yaml")
    assert refused.value.file == "bomb.yaml" and "table" in refused.value.key


def test_the_store_by_inputs_holds_at_most_its_cells(monkeypatch):
    import gutlab.tree as tree_module

    monkeypatch.setattr(tree_module, "MAX_BUILT_CELLS", 40)
    tree = explore()
    rng = np.random.default_rng(3)
    for _ in range(30):
        tree.solve({"n": float(rng.integers(2, 30)), "m": float(rng.integers(2, 30))})
        held = sum(matrix.size for matrix, _ in tree._built.values())
        assert 0 < held <= 40
