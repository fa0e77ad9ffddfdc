"""A level's payoff computed cell by cell equals the array code bit for bit, or leaves it to it.

:meth:`gutlab.formula.Formula.cellwise` unrolls a compiled formula over a small matrix's cells
(``+ - * /`` and ``sqrt`` in Python floats, every other function on float64 arrays), and
:meth:`gutlab.tree.GameTree._matrix` uses it when every value a level reads is a Python float.
The array code (``Formula.evaluate`` on row and column vectors, :meth:`GameTree._array_matrix`)
is the reference: the cells must be its very bits (``==``, NaN where NaN, the sign of every
zero), on random formulas of every supported operation and random, hostile values; and where
the cell code cannot match it (a division by zero, a value that is not a float, a cell that is
not finite) the decision, its value or its error, must be the array code's.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from gutlab import formula as formula_module
from gutlab import tree as tree_module
from gutlab.errors import ConfigError
from gutlab.formula import compile_formula
from gutlab.solve import SolutionCache
from gutlab.tree import GameTree, load_game

CONF = Path(__file__).resolve().parent.parent / "conf" / "game"
SPECIAL = [0.0, -0.0, 1.0, -1.0, 2.5, -3.25, 1e-300, -1e-300, 1e300, -1e300, 0.1, 7.0, 1e154,
           5e-324]
"""Values that find differences: signed zeros, the smallest subnormal, values whose squares
and products overflow or underflow."""


@pytest.fixture(autouse=True)
def cells_at_once(monkeypatch):
    """Levels use cell code from their first build (a tree waits CELLWISE_AFTER_BUILDS)."""
    monkeypatch.setattr(tree_module, "CELLWISE_AFTER_BUILDS", 0)


def same_bits(a, b) -> bool:
    """Equal shapes and values, NaN where NaN, and the same sign of every zero."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return (a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
            and np.array_equal(np.signbit(a), np.signbit(b)))


# -- the formula's cell code against its array code ----------------------------------------

SCALARS = ("s", "t")
ROWS = ("x", "y")  # the ally's bindings: (rows, 1)
COLUMNS = ("u", "w")  # the adversary's: (1, cols)
NAMES = (*SCALARS, *ROWS, *COLUMNS)
LEAVES = [*NAMES, "0.5", "2", "3", "1e-3", "pi"]
INFIX = ["+", "-", "*", "/"]
CALLS = ["sqrt({a})", "exp({a})", "log({a})", "abs({a})", "floor({a})", "ceil({a})",
         "({a}) // ({b})", "({a}) % ({b})", "min({a}, {b})", "max({a}, {b}, s)",
         "clip({a}, -1, {b})", "({a}) ** 2", "({a}) ** 0.5", "({a}) ** -1", "({a}) ** (t / 4)"]


def random_formula(rng: np.random.Generator, depth: int) -> str:
    """A random formula of the operations cell code handles, mostly ``+ - * /``."""
    if depth == 0 or rng.random() < 0.2:
        return LEAVES[rng.integers(len(LEAVES))]
    a, b = random_formula(rng, depth - 1), random_formula(rng, depth - 1)
    kind = rng.integers(10)
    if kind < 6:
        return f"({a} {INFIX[rng.integers(len(INFIX))]} {b})"
    if kind == 6:
        return f"-({a})"
    return CALLS[rng.integers(len(CALLS))].format(a=a, b=b)


def random_values(rng: np.random.Generator, shape: tuple[int, int]) -> dict:
    """Python floats: scalars, and per vector name one float per row or column."""
    def pick(count: int) -> list[float]:
        return [float(rng.choice(SPECIAL)) if rng.random() < 0.4 else float(rng.normal(0, 3))
                for _ in range(count)]

    rows, cols = shape
    return {**{name: pick(1)[0] for name in SCALARS}, **{name: pick(rows) for name in ROWS},
            **{name: pick(cols) for name in COLUMNS}}


def shapes_of(rows: int, cols: int) -> dict:
    return {**{name: (rows, 1) for name in ROWS}, **{name: (1, cols) for name in COLUMNS}}


def array_matrix(formula, values: dict, shape: tuple[int, int]) -> np.ndarray:
    """The reference: the compiled formula on vectors as the tree builds them."""
    shapes = shapes_of(*shape)
    env = {name: (np.array(value).reshape(shapes[name]) if name in shapes else value)
           for name, value in values.items()}
    with np.errstate(all="ignore"):
        return np.broadcast_to(np.asarray(formula.evaluate(env), dtype=float), shape)


def cell_matrix(formula, values: dict, shape: tuple[int, int], sources=None):
    cells = formula.cellwise(shapes_of(*shape), *shape, sources)
    assert cells is not None, formula.text
    env = {name: values[name] for name in SCALARS}
    vectors = {name: values[name] for name in (*ROWS, *COLUMNS)}
    with np.errstate(all="ignore"):
        return np.array(cells(env, vectors)).reshape(shape)


@pytest.mark.parametrize("shape", [(3, 3), (2, 3), (3, 1), (1, 2), (1, 1), (4, 4)])
@pytest.mark.parametrize("seed", range(4))
def test_random_formulas_by_cells_equal_the_array_code(seed, shape):
    rng = np.random.default_rng([seed, *shape])
    compared = 0
    for _ in range(80):
        formula = compile_formula(random_formula(rng, 4), set(NAMES))
        if formula.constant is not None:
            continue
        for _ in range(3):
            values = random_values(rng, shape)
            try:
                expected = array_matrix(formula, values, shape)
            except ConfigError:
                continue  # an exponent beyond the limit: the tree reports it from the arrays
            try:
                got = cell_matrix(formula, values, shape)
            except (ArithmeticError, ValueError):
                continue  # a Python division by zero, sqrt of a negative: the arrays decide
            assert same_bits(got, expected), (formula.text, values, got, expected)
            compared += 1
    assert compared > 150  # most draws compare (a fallback is the exception)


@pytest.mark.parametrize("game", ["explore", "explore_fitted", "explore_code"])
def test_the_shipped_payoffs_by_cells_equal_the_array_code(game):
    tree = load_game(yaml.safe_load((CONF / f"{game}.yaml").read_text()), source=game)
    rng = np.random.default_rng(7)
    for level in tree.levels:
        rows, cols = len(level.ally.strategies), len(level.adversary.strategies)
        shapes = {b.name: b.shape for b in tree._bindings[level.name]}
        cells = level.payoff.cellwise(shapes, rows, cols)
        if cells is None:
            assert "poisson_mean" in level.payoff.text  # a helper: arrays only
            continue
        scalars = sorted(level.payoff.names_used - set(shapes))
        for _ in range(200):
            env = {name: float(rng.choice(SPECIAL)) if rng.random() < 0.2
                   else float(rng.uniform(-40, 120)) for name in scalars}
            vectors = {name: [float(rng.uniform(-30, 30)) for _ in range(max(shape))]
                       for name, shape in shapes.items()}
            arrays = {**env, **{name: np.array(v).reshape(shapes[name])
                                for name, v in vectors.items()}}
            with np.errstate(all="ignore"):
                try:
                    expected = np.broadcast_to(level.payoff.evaluate(arrays), (rows, cols))
                except ConfigError:  # an exponent beyond the limit (or inf): the cells fail too
                    with pytest.raises((ValueError, ArithmeticError)):
                        cells(env, vectors)
                    continue
                try:
                    got = np.array(cells(env, vectors)).reshape(rows, cols)
                except (ArithmeticError, ValueError):
                    continue
            assert same_bits(got, expected), (game, level.name, env, vectors)


def test_fixed_and_measured_elements_are_the_values_handed_over():
    formula = compile_formula("x * u - s / y", set(NAMES))
    values = {"s": 3.0, "t": 0.0, "x": [-0.0, 2.5, 1e300], "y": [7.0, -1e-300, 0.1],
              "u": [0.1, -3.25], "w": [1.0, 1.0]}
    expected = array_matrix(formula, values, (3, 2))
    # x as fixed literals, u as measured state keys, y and w from the vectors
    sources = {"x": tuple(values["x"]), "u": ("k.a.u", "k.b.u")}
    cells = formula.cellwise(shapes_of(3, 2), 3, 2, sources)
    env = {"s": 3.0, "t": 0.0, "k.a.u": 0.1, "k.b.u": -3.25}
    got = np.array(cells(env, {"y": values["y"], "w": values["w"]})).reshape(3, 2)
    assert same_bits(got, expected)


def test_cell_code_leaves_what_it_does_not_do_cell_by_cell_to_the_arrays():
    names = set(NAMES)
    for text in ("where(x > u, x, u)", "(x < u) + 1", "x if u > 0 else s", "(x and u) * 2"):
        assert compile_formula(text, names).cellwise(shapes_of(3, 3), 3, 3) is None, text
    big = formula_module.MAX_CELLWISE_CELLS + 1
    assert compile_formula("x * u", names).cellwise(shapes_of(big, 1), big, 1) is None
    chain = "+".join(f"x*u*{i}" for i in range(1, 300))  # 600 lines of code per cell
    assert compile_formula(chain, names).cellwise(shapes_of(3, 3), 3, 3) is None
    assert compile_formula(chain, names).cellwise(shapes_of(1, 1), 1, 1) is not None
    wide = "max(" + ", ".join(["x"] * 1000) + ")"  # one line of code, 4000 names at 4x4
    assert compile_formula(wide, names).cellwise(shapes_of(4, 4), 4, 4) is None
    assert compile_formula("max(x, u, s)", names).cellwise(shapes_of(4, 4), 4, 4) is not None


# -- decisions: cell code or arrays, the same decision ---------------------------------------


def without_cells(monkeypatch) -> None:
    """Every level on arrays: the reference tree."""
    monkeypatch.setattr(GameTree, "_cellwise_plan", lambda self, level: False)


def decision_record(tree: GameTree, state: dict, drawn: dict | None = None):
    """Everything a decision is (or its error), matrices and equilibria as exact bits."""
    try:
        subgames, leaves = tree.expand(state, drawn)
    except ConfigError as error:
        return ("error", str(error))
    return (leaves, [(s.level, s.path, s.matrix.tobytes(), s.matrix.shape,
                      s.solution.ally.tobytes(), s.solution.adversary.tobytes(),
                      repr(s.solution.value)) for s in subgames])


def hostile_states(rng: np.random.Generator, count: int) -> list[dict]:
    states = []
    for _ in range(count):
        state = {"n": float(rng.integers(1, 30)), "m": float(rng.integers(1, 30)),
                 "e_e": float(rng.uniform(20, 100)), "e_a": float(rng.uniform(20, 150))}
        for rule in ("nearest", "lowest", "highest"):
            for binding in ("ax", "ay", "bx", "by"):
                state[f"who.{rule}.{binding}"] = float(rng.uniform(-30, 30))
        if rng.random() < 0.5:  # zeros (divisions by zero), signed zeros, extremes
            key = ("n", "m", "e_e", "e_a", "who.nearest.ax", "who.lowest.by")[
                rng.integers(6)]
            state[key] = float(rng.choice(SPECIAL))
        states.append(state)
    return states


@pytest.mark.parametrize("game", ["explore", "explore_fitted"])
def test_decisions_by_cells_equal_decisions_by_arrays(game, monkeypatch):
    config = yaml.safe_load((CONF / f"{game}.yaml").read_text())
    states = hostile_states(np.random.default_rng(11), 120)
    fast = load_game(config, source=game)
    got = [decision_record(fast, state) for state in states]
    assert all(plan for plan in fast._cellwise.values())  # every level by cells
    without_cells(monkeypatch)
    reference = load_game(config, source=game)
    expected = [decision_record(reference, state) for state in states]
    assert not any(reference._cellwise.values())
    assert got == expected
    assert sum(record[0] == "error" for record in expected) > 0  # some states are hostile


DIVIDING = {
    "params": {"c": 2.0},
    "state": {"x": 1.0},
    "draws": {"beta": {"normal": [1.0, 0.1]}},
    "levels": {"only": {"objective": "max",
                        "ally": {"a": {"u": 1.0}, "b": {"u": 3.0}},
                        "adversary": {"p": {"v": 0.1}, "q": {"v": -0.7}},
                        "payoff": "min(u / x, c) + v * beta * 0.1 + c * 0.1 * u * v"}},
}
"""min(u / x, c) is finite at x = 0 (min(inf, c)), where Python's division raises."""


def test_a_division_by_zero_in_cell_code_leaves_the_cells_to_the_arrays(monkeypatch):
    tree = load_game(DIVIDING, source="dividing.yaml")
    level = tree.levels[0]
    env = tree.environment({"x": 0.0})
    with np.errstate(all="ignore"):
        assert tree._cell_matrix(level, env, tree._cellwise_plan(level)) is None
        matrix = tree.matrix(level, env)
        assert np.isfinite(matrix).all() and same_bits(matrix, tree._array_matrix(level, env))
    for x in (0.0, -0.0):  # the whole decision too: values and equilibria
        got = decision_record(tree, {"x": x})
        without_cells(monkeypatch)
        assert got == decision_record(load_game(DIVIDING, source="dividing.yaml"), {"x": x})
        monkeypatch.undo()


def test_a_payoff_that_is_not_finite_reports_the_array_codes_error(monkeypatch):
    config = {**DIVIDING, "state": {"x": 2.0},
              "levels": {"only": {**DIVIDING["levels"]["only"], "payoff": "u / (x - 1) + v"}}}
    tree = load_game(config, source="dividing.yaml")
    with pytest.raises(ConfigError) as fast:
        tree.solve({"x": 1.0})
    without_cells(monkeypatch)
    with pytest.raises(ConfigError) as reference:
        load_game(config, source="dividing.yaml").solve({"x": 1.0})
    assert str(fast.value) == str(reference.value)
    assert "levels.only.payoff" in str(fast.value) and "\n" not in str(fast.value)


FLOAT32 = np.float32(1.1)
"""A value whose float32 arithmetic differs from float64's: 1.1 * 0.1 in float32 is not the
float64 product, and NEP 50 keeps a float32 scalar times a Python float in float32, where the
array code's float64 vectors promote it."""


def test_values_that_are_not_python_floats_take_the_array_code():
    tree = load_game(DIVIDING, source="dividing.yaml")
    level = tree.levels[0]
    for env in ({**tree.environment({"x": 2.0}), "beta": FLOAT32},
                {**tree.environment({"x": 2.0}), "x": np.float32(2.0), "beta": FLOAT32},
                {**tree.environment({"x": 2.0}), "c": 2}):
        with np.errstate(all="ignore"):
            assert same_bits(tree.matrix(level, env), tree._array_matrix(level, env)), env
    by_cells = tree._cell_matrix
    with np.errstate(all="ignore"):  # the check matters: the cells alone would differ
        forced = by_cells(level, {**tree.environment({"x": 2.0}), "beta": FLOAT32,
                                  "(floats)": True}, tree._cellwise_plan(level))
        assert not same_bits(forced, tree._array_matrix(
            level, {**tree.environment({"x": 2.0}), "beta": FLOAT32}))


def test_draws_and_params_that_are_not_python_floats_take_the_array_code(monkeypatch):
    tree = load_game(DIVIDING, source="dividing.yaml")
    float32_params = dataclasses.replace(tree, params={**tree.params, "c": np.float32(0.3)})
    cases = [(tree, {"x": 2.0}, {"beta": FLOAT32}),
             (tree, {"x": 2.0}, {"beta": np.float64(1.1)}),
             (float32_params, {"x": 0.5}, None)]
    forged = decision_record(tree, {"x": 2.0}, {"beta": FLOAT32, "(floats)": True})
    got = [decision_record(t, state, drawn) for t, state, drawn in cases]
    without_cells(monkeypatch)
    reference = load_game(DIVIDING, source="dividing.yaml")
    reference_params = dataclasses.replace(reference,
                                           params={**reference.params, "c": np.float32(0.3)})
    expected = [decision_record(t, state, drawn) for t, state, drawn in
                [(reference, *cases[0][1:]), (reference, *cases[1][1:]),
                 (reference_params, *cases[2][1:])]]
    assert got == expected
    assert forged == expected[0]  # a caller's draws cannot mark the environment


# -- the solutions of cost games -----------------------------------------------------------


def test_a_cost_games_solution_is_the_negated_games_in_the_levels_units():
    cache = SolutionCache()
    cost = np.array([[3.0, 1.0], [4.0, 2.0]])  # the ally minimises: row 0, column 0
    solution = cache.solve_for(cost, "min")
    negated = SolutionCache().solve(-cost)
    assert solution.value == -negated.value == 3.0
    assert same_bits(solution.ally, negated.ally) and same_bits(solution.adversary,
                                                                negated.adversary)
    hits = cache.hits
    assert cache.solve_for(cost.copy(), "min") is solution and cache.hits == hits + 1
    assert cache.solve_for(cost, "max") is not solution  # the same matrix maximised
    cache.clear()
    assert cache.solve_for(cost, "min") is not solution and cache.misses == 1
    assert len(cache._store) == 1  # one entry per game: its memory bound is the store's


# -- when cell code is compiled ------------------------------------------------------------


def test_a_level_is_compiled_after_its_builds_and_its_code_reused_by_the_next_tree(
        monkeypatch):
    monkeypatch.setattr(tree_module, "CELLWISE_AFTER_BUILDS", 3)
    monkeypatch.setattr(formula_module, "_CELLWISE_KEPT", {})
    tree = load_game(DIVIDING, source="dividing.yaml")
    assert not formula_module._CELLWISE_KEPT  # loading compiles no cell code
    for x in (1.0, 2.0, 3.0):
        tree.solve({"x": x})
    assert not formula_module._CELLWISE_KEPT and not tree._cellwise
    tree.solve({"x": 4.0})  # the fourth build
    assert len(formula_module._CELLWISE_KEPT) == 1 and tree._cellwise["only"]
    again = load_game(DIVIDING, source="dividing.yaml")
    again.solve({"x": 5.0})  # its first build: the code this process holds
    assert again._cellwise["only"][0] is tree._cellwise["only"][0]
    assert decision_record(again, {"x": 6.0}) == decision_record(tree, {"x": 6.0})


@pytest.mark.parametrize("text", [
    "(x * u) ** exp(s)",  # a numpy scalar exponent: _power itself
    "(x - u) ** (s / t)",  # a float exponent, maybe beyond the limit, maybe nan
    "(x + w) ** (-t)", "s ** (x * 0 + 2)", "(y / u) ** 2 * (x - w) ** 0.5",
])
def test_powers_by_cells_equal_the_array_code(text):
    rng = np.random.default_rng(5)
    formula = compile_formula(text, set(NAMES))
    compared = 0
    for _ in range(300):
        values = random_values(rng, (3, 2))
        if rng.random() < 0.3:
            values["s"], values["t"] = float(rng.choice([70.0, -70.0, 1e300])), 1.0
        try:
            expected = array_matrix(formula, values, (3, 2))
        except ConfigError:  # beyond the limit: the cell code refuses it too
            with pytest.raises((ValueError, ArithmeticError)):
                cell_matrix(formula, values, (3, 2))
            continue
        try:
            got = cell_matrix(formula, values, (3, 2))
        except ArithmeticError:
            continue
        assert same_bits(got, expected), (text, values, got, expected)
        compared += 1
    assert compared > 100


# -- what the review found ----------------------------------------------------------------


def test_decisions_on_the_shipped_games_are_built_by_cells(monkeypatch):
    """The cell path is taken, not merely planned: most builds of explore_fitted's levels,
    their measured values given as in an episode, come from the cell code."""
    config = yaml.safe_load((CONF / "explore_fitted.yaml").read_text())
    tree = load_game(config, source="explore_fitted")
    by_cells, calls = [], GameTree._cell_matrix

    def counted(self, level, env, plan):
        matrix = calls(self, level, env, plan)
        by_cells.append((level.name, matrix is not None))
        return matrix

    monkeypatch.setattr(GameTree, "_cell_matrix", counted)
    rng = np.random.default_rng(3)
    for _ in range(40):  # states an episode gives: counts, energies, measured positions
        state = {"n": float(rng.integers(1, 30)), "m": float(rng.integers(1, 30)),
                 "e_e": float(rng.uniform(20, 100)), "e_a": float(rng.uniform(20, 150)),
                 **{f"who.{rule}.{binding}": float(rng.uniform(-30, 30))
                    for rule in ("nearest", "lowest", "highest")
                    for binding in ("ax", "ay", "bx", "by")}}
        tree.expand(state)
    for level in ("what", "who", "how"):
        taken = [used for name, used in by_cells if name == level]
        assert taken and sum(taken) >= 0.9 * len(taken), (level, sum(taken), len(taken))


def test_a_failing_binding_is_reported_as_the_array_code_reports_it():
    """Two bindings fail at one state: the error names the one the array code evaluates
    first (the ally's measured binding), at every build, cell code compiled or not."""
    game = {"state": {"s": 1.5, "t": 2.0}, "levels": {"only": {
        "objective": "max", "ally": {"a": {"y": "s ** t"}, "b": {"y": 2.0}},
        "adversary": {"p": {"v": "s ** t * 2"}, "q": {"v": 1.5}},
        "observe": {"y": "y"}, "payoff": "y * v + s"}}}
    tree = load_game(game, source="g.yaml")
    bad = {"s": 1.5, "t": 5000.0, "only.b.y": 2.0}  # t beyond the exponent limit
    with pytest.raises(ConfigError) as first:
        tree.solve(bad)
    for i in range(3):  # built cell by cell now
        tree.solve({"s": 1.0 + i / 1000, "t": 2.0, "only.a.y": 1.0, "only.b.y": 2.0})
    assert tree._cellwise["only"]
    with pytest.raises(ConfigError) as later:
        tree.solve(bad)
    assert str(later.value) == str(first.value)
    assert "levels.only.ally.a.y" in str(first.value)


def test_the_same_text_with_other_fixed_values_or_functions_gets_its_own_code(monkeypatch):
    """The process keeps cell code by formula text: another tree with other fixed values,
    or whose name calls another function (a helper registered since), must not reuse it."""
    from gutlab.registry import registry

    monkeypatch.setattr(formula_module, "_CELLWISE_KEPT", {})

    def game(values, payoff="x * u + s"):
        return {"state": {"s": 1.0}, "levels": {"only": {
            "objective": "max", "ally": {"a": {"x": values[0]}, "b": {"x": values[1]}},
            "adversary": {"p": {"u": 0.5}, "q": {"u": 1.5}}, "payoff": payoff}}}

    def both(tree):
        env = tree.environment({"s": 0.25})
        with np.errstate(all="ignore"):
            return tree.solve({"s": 0.25}).subgames[0].matrix, tree._array_matrix(
                tree.levels[0], env)

    load_game(game([1.0, 2.0]), source="a").solve({"s": 0.5})
    by_cells, by_arrays = both(load_game(game([3.0, 4.0]), source="b"))
    assert same_bits(by_cells, by_arrays)
    load_game(game([1.0, 2.0], "exp(x * u) + s"), source="c").solve({"s": 0.5})
    monkeypatch.setitem(registry("helper")._items, "exp", lambda v: np.asarray(v) * 0 + 42.0)
    by_cells, by_arrays = both(load_game(game([1.0, 2.0], "exp(x * u) + s"), source="d"))
    assert same_bits(by_arrays, np.full((2, 2), 42.25))  # the helper, by the arrays
    assert same_bits(by_cells, by_arrays)
