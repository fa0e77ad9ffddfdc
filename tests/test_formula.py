"""Safe formulas: what they compute, and what they refuse."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gutlab.errors import ConfigError
from gutlab.formula import MAX_EXPONENT, FormulaError, check_finite, compile_formula

NAMES = {"x", "y", "n", "m"}


def value(text, env=None, functions=None):
    return compile_formula(text, NAMES, functions=functions)(env or {"x": 2.0, "y": 3.0,
                                                                       "n": 5.0, "m": 4.0})


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("x + y * 2", 8.0),
        ("(x + y) / 2", 2.5),
        ("x ** 3", 8.0),
        ("-x + +y", 1.0),
        ("7 // 2 + 7 % 2", 4.0),
        ("4/3", 4 / 3),
        ("sqrt(x ** 2 + y ** 2)", math.sqrt(13)),
        ("max(x, y, 1) - min(x, y)", 1.0),
        ("x if y > 2 else 0", 2.0),
        ("(x < y) + (x >= y)", 1.0),
        ("1 < x < y", 1.0),
        ("(x > 1 and y > 5) + (x > 1 or y > 5)", 1.0),
        ("pi * e", math.pi * math.e),
        ("where(x > y, x, y)", 3.0),
        ("0.3 * ((x + y) / (n + m)) ** (m / n)", 0.3 * (5 / 9) ** 0.8),
    ],
)
def test_arithmetic(text, expected):
    assert float(value(text)) == pytest.approx(expected, rel=1e-15)


def test_numbers_compile_to_constants():
    formula = compile_formula(7, NAMES)
    assert formula({}) == 7.0
    assert formula.names_used == frozenset()


def test_broadcasts_rows_against_columns():
    rows = np.array([[1.0], [2.0]])
    cols = np.array([[10.0, 20.0, 30.0]])
    result = compile_formula("x * y", NAMES)({"x": rows, "y": cols})
    np.testing.assert_array_equal(result, [[10, 20, 30], [20, 40, 60]])


def test_names_used_records_only_read_names():
    assert compile_formula("x + 2 * y + pi", NAMES).names_used == {"x", "y"}


def test_helper_functions_are_callable_by_name():
    assert value("twice(x)", functions={"twice": lambda v: 2 * v}) == 4.0


MALICIOUS = [
    ("__import__('os').system('true')", "not allowed"),
    ("().__class__.__bases__[0].__subclasses__()", "not allowed"),
    ("x.__class__", "attribute access"),
    ("x.real", "attribute access"),
    ("__builtins__", "names starting with '_'"),
    ("_x", "names starting with '_'"),
    ("open('/etc/passwd')", "unknown function 'open'"),
    ("eval('1+1')", "unknown function 'eval'"),
    ("exec('x=1')", "unknown function 'exec'"),
    ("getattr(x, 'real')", "unknown function 'getattr'"),
    ("sqrt.__call__(4)", "calling a method"),
    ("x.conjugate()", "calling a method"),
    ("(lambda: 1)()", "calling anything but a function by name"),
    ("lambda: 1", "a lambda"),
    ("[i for i in range(10**9)]", "a comprehension"),
    ("'a' * 10**9", "the constant 'a'"),
    ("b'x' * 1000", "the constant b'x'"),
    ("f'{x}'", "an f-string"),
    ("x[0]", "indexing"),
    ("[1, 2, 3]", "a list"),
    ("{'a': 1}", "a dict"),
    ("(y := 3)", "assignment"),
    ("9 ** 9 ** 9", "exponent"),
    ("x ** 1000", "exponent"),
    ("2 ** -100", "exponent"),
    ("x << 100", "operator '<<'"),
    ("x @ y", "operator '@'"),
    ("~x", "'~'"),
    ("x is y", "comparison"),
    ("x in y", "comparison"),
    ("max(*[x, y])", "unpacked"),
    ("sqrt(x=4)", "keyword"),
    ("sqrt", "used as a value"),
    ("True + 1", "the constant True"),
    ("None", "the constant None"),
    ("...", "the constant Ellipsis"),
    ("1j", "the constant 1j"),
    ("x; import os", "cannot parse"),
    ("import os", "cannot parse"),
    ("-" * 5000 + "1", "characters long"),
    ("-" * 100 + "1", "nesting"),
    ("sqrt(" * 70 + "x" + ")" * 70, "nesting"),
]


@pytest.mark.parametrize(("text", "reason"), MALICIOUS)
def test_malicious_formulas_are_refused(text, reason):
    with pytest.raises(FormulaError) as raised:
        compile_formula(text, NAMES, file="game.yaml", key="levels.what.payoff")
    message = str(raised.value)
    assert reason in message
    assert message.startswith("game.yaml: levels.what.payoff: ")


def test_computed_exponent_is_bounded_at_evaluation():
    formula = compile_formula("x ** (y * 100)", NAMES, key="payoff")
    with pytest.raises(FormulaError, match="exceeds the limit"):
        formula({"x": 2.0, "y": 1.0})
    assert formula({"x": 2.0, "y": MAX_EXPONENT / 100}) == 2.0 ** MAX_EXPONENT


def test_unknown_variable_names_file_key_and_suggestion():
    with pytest.raises(ConfigError) as raised:
        compile_formula("a1 * t_ee", {"a1", "t_e", "t_a"}, file="conf/game/g.yaml",
                        key="levels.what.payoff")
    assert str(raised.value) == (
        "conf/game/g.yaml: levels.what.payoff: unknown variable 't_ee' in 'a1 * t_ee' "
        "(did you mean 't_e'?)"
    )


def test_unknown_function_suggests_close_name():
    with pytest.raises(FormulaError, match="did you mean 'sqrt'"):
        compile_formula("sqr(x)", NAMES)


def test_syntax_error_is_a_config_error():
    with pytest.raises(FormulaError, match=r"cannot parse 'x \+'"):
        compile_formula("x +", NAMES)


def test_evaluation_error_in_a_helper_is_reported():
    def broken(v):
        raise ValueError("bad input")

    with pytest.raises(FormulaError, match="bad input"):
        value("broken(x)", functions={"broken": broken})


def test_check_finite_names_the_cell():
    matrix = compile_formula("x / y", NAMES)({"x": np.array([[1.0], [1.0]]),
                                              "y": np.array([[1.0, 0.0]])})
    with pytest.raises(FormulaError) as raised:
        check_finite(matrix, file="g.yaml", key="levels.who.payoff",
                     labels=(["near", "far"], ["stay", "go"]))
    assert "g.yaml: levels.who.payoff: cell (ally 'near', adversary 'go') evaluates to inf" in (
        str(raised.value))
    check_finite(np.ones((2, 2)))  # finite: no error


def test_nan_is_reported():
    with pytest.raises(FormulaError, match="evaluates to nan"):
        check_finite(compile_formula("log(x) * 0 + sqrt(-y)", NAMES)({"x": 1.0, "y": 1.0}))


def test_excerpt_is_short_and_marks_the_column():
    from gutlab.formula import EXCERPT_WIDTH, excerpt

    assert excerpt("a + b") == "'a + b'"
    text = "a + " * 100 + "zz" + " + a" * 100
    shown = excerpt(text, text.index("zz"))
    assert "^zz" in shown and len(shown) <= EXCERPT_WIDTH + 10
    assert shown.startswith("...'") and shown.endswith("'...")
    assert excerpt("\x1b" * 50).count("\\x1b") == EXCERPT_WIDTH


def test_short_formula_errors_keep_the_whole_formula():
    with pytest.raises(FormulaError) as raised:
        compile_formula("x + zz", NAMES, file="g.yaml", key="k")
    assert str(raised.value).startswith("g.yaml: k: unknown variable 'zz' in 'x + zz' (")


def test_literal_sub_expressions_fold_to_the_same_numbers():
    assert compile_formula("4/3", NAMES)({}) == 4 / 3
    assert compile_formula("x * (2 ** 0.5)", NAMES)({"x": 2.0}) == 2.0 * 2 ** 0.5
    assert compile_formula("-(3 - 5) ** 2 + pi", NAMES)({}) == -4.0 + math.pi
