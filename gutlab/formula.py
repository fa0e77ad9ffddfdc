"""Safe payoff formulas: arithmetic over declared names, compiled once, evaluated on numpy.

Formulas come from YAML files that users share, so they are data, never code. A formula is
parsed with :mod:`ast` and every node is checked against a short whitelist: numbers, declared
names, the operators ``+ - * / // % **``, comparisons, ``and``/``or``/``not``,
``a if c else b``, and calls of whitelisted functions by bare name. Everything else (strings,
attribute access, subscripts, lambdas, comprehensions, keyword arguments, calls of anything that
is not a plain function name, names starting with ``_``) is refused at load with the file, the
key and what was wrong. Powers are bounded: a literal exponent above :data:`MAX_EXPONENT` is
refused at load, a computed one at evaluation. The checked tree is turned into nested closures
over numpy, so evaluation never goes through ``eval`` and one call yields a whole matrix when
the bindings are row and column vectors.

(simpleeval would do the whitelisting, but it evaluates scalars node by node at every call and
its power bound is a global; a 150-line compiler to closures is both faster and stricter.)
"""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Callable, Collection, Mapping, Sequence
from typing import Any

import numpy as np

from gutlab.errors import ConfigError, did_you_mean

MAX_EXPONENT = 64.0
"""Largest power a formula may raise to, in absolute value."""
MAX_LENGTH = 4000
"""Longest formula text accepted."""
MAX_DEPTH = 60
"""Deepest expression nesting accepted (guards the recursive compiler)."""

CONSTANTS = {"pi": math.pi, "e": math.e}


def _nary(reduce: Callable) -> Callable:
    def call(*args):
        if not args:
            raise ValueError("needs at least one argument")
        result = args[0]
        for value in args[1:]:
            result = reduce(result, value)
        return result

    return call


BUILTIN_FUNCTIONS: dict[str, Callable] = {
    "sqrt": np.sqrt,
    "exp": np.exp,
    "log": np.log,
    "abs": np.abs,
    "floor": np.floor,
    "ceil": np.ceil,
    "min": _nary(np.minimum),
    "max": _nary(np.maximum),
    "where": np.where,
    "clip": np.clip,
}
"""Functions every formula may call (elementwise); registered helpers are added at load."""


class FormulaError(ConfigError):
    """A formula that cannot be compiled or evaluated."""


def _power(base, exponent):
    exponent_array = np.asarray(exponent, dtype=float)
    if np.any(np.abs(exponent_array) > MAX_EXPONENT):
        raise ValueError(f"exponent {float(np.max(np.abs(exponent_array))):g} exceeds the "
                         f"limit {MAX_EXPONENT:g}")
    return np.power(np.asarray(base, dtype=float), exponent_array)


_BINARY = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: np.true_divide,
    ast.FloorDiv: np.floor_divide,
    ast.Mod: np.mod,
    ast.Pow: _power,
}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos, ast.Not: np.logical_not}
_COMPARE = {
    ast.Lt: np.less,
    ast.LtE: np.less_equal,
    ast.Gt: np.greater,
    ast.GtE: np.greater_equal,
    ast.Eq: np.equal,
    ast.NotEq: np.not_equal,
}
_SYMBOLS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.FloorDiv: "//",
            ast.Mod: "%", ast.Pow: "**", ast.MatMult: "@", ast.BitAnd: "&", ast.BitOr: "|",
            ast.BitXor: "^", ast.LShift: "<<", ast.RShift: ">>"}

Evaluator = Callable[[Mapping[str, Any]], Any]


class Formula:
    """A compiled formula: call it with a mapping of names to numbers or arrays."""

    def __init__(self, text: str, evaluate: Evaluator, names_used: frozenset[str], *,
                 file: str | None, key: str | None) -> None:
        self.text = text
        self.names_used = names_used
        self.file = file
        self.key = key
        self._evaluate = evaluate

    def __call__(self, env: Mapping[str, Any]) -> Any:
        try:
            with np.errstate(all="ignore"):
                return self._evaluate(env)
        except KeyError as missing:
            raise FormulaError(f"{missing.args[0]!r} has no value here", file=self.file,
                               key=self.key) from None
        except (ValueError, TypeError, ArithmeticError) as error:
            raise FormulaError(f"cannot evaluate {self.text!r}: {error}", file=self.file,
                               key=self.key) from None

    def __repr__(self) -> str:
        return f"Formula({self.text!r})"


def compile_formula(
    text: str | int | float,
    names: Collection[str],
    *,
    functions: Mapping[str, Callable] | None = None,
    file: str | None = None,
    key: str | None = None,
) -> Formula:
    """Check ``text`` against the whitelist and compile it; numbers compile to constants."""
    if isinstance(text, bool) or not isinstance(text, str | int | float):
        raise FormulaError(f"expected a number or a formula string, got {text!r}", file=file,
                           key=key)
    if not isinstance(text, str):
        value = float(text)
        if not math.isfinite(value):
            raise FormulaError(f"expected a finite number, got {text!r}", file=file, key=key)
        return Formula(repr(text), lambda env: value, frozenset(), file=file, key=key)
    if len(text) > MAX_LENGTH:
        raise FormulaError(f"formula is {len(text)} characters long, the limit is {MAX_LENGTH}",
                           file=file, key=key, suggestion="split it with 'derived' values")
    if not text.strip():
        raise FormulaError("the formula is empty", file=file, key=key)
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as error:
        where = f" at column {error.offset}" if error.offset else ""
        raise FormulaError(f"cannot parse {text!r}{where}: {error.msg}", file=file, key=key,
                           suggestion="write an arithmetic expression such as 'a * x + b'"
                           ) from None
    compiler = _Compiler(text, set(names), {**BUILTIN_FUNCTIONS, **(functions or {})},
                         file=file, key=key)
    evaluate = compiler.compile(tree.body, 0)
    return Formula(text, evaluate, frozenset(compiler.used), file=file, key=key)


class _Compiler:
    def __init__(self, text: str, names: set[str], functions: Mapping[str, Callable], *,
                 file: str | None, key: str | None) -> None:
        self.text = text
        self.names = names
        self.functions = functions
        self.file = file
        self.key = key
        self.used: set[str] = set()

    def refuse(self, what: str, suggestion: str | None = None) -> FormulaError:
        return FormulaError(f"{what} is not allowed in a formula: {self.text!r}", file=self.file,
                            key=self.key, suggestion=suggestion)

    def compile(self, node: ast.AST, depth: int) -> Evaluator:
        if depth > MAX_DEPTH:
            raise self.refuse(f"nesting deeper than {MAX_DEPTH}")
        deeper = depth + 1
        if isinstance(node, ast.Constant):
            return self.constant(node)
        if isinstance(node, ast.Name):
            return self.name(node.id)
        if isinstance(node, ast.BinOp):
            op = _BINARY.get(type(node.op))
            if op is None:
                raise self.refuse(f"the operator {_SYMBOLS.get(type(node.op), '?')!r}")
            if op is _power:
                self.check_exponent(node.right, deeper)
            left, right = self.compile(node.left, deeper), self.compile(node.right, deeper)
            return lambda env: op(left(env), right(env))
        if isinstance(node, ast.UnaryOp):
            op = _UNARY.get(type(node.op))
            if op is None:
                raise self.refuse("the operator '~'")
            operand = self.compile(node.operand, deeper)
            return lambda env: op(operand(env))
        if isinstance(node, ast.Compare):
            return self.comparison(node, deeper)
        if isinstance(node, ast.BoolOp):
            combine = np.logical_and if isinstance(node.op, ast.And) else np.logical_or
            parts = [self.compile(value, deeper) for value in node.values]

            def boolean(env):
                result = parts[0](env)
                for part in parts[1:]:
                    result = combine(result, part(env))
                return result.astype(float) if isinstance(result, np.ndarray) else float(result)

            return boolean
        if isinstance(node, ast.IfExp):
            test, body, orelse = (self.compile(n, deeper) for n in (node.test, node.body,
                                                                       node.orelse))
            return lambda env: np.where(test(env), body(env), orelse(env))
        if isinstance(node, ast.Call):
            return self.call(node, deeper)
        if isinstance(node, ast.Attribute):
            raise self.refuse(f"attribute access ('.{node.attr}')")
        if isinstance(node, ast.Subscript):
            raise self.refuse("indexing ('[...]')")
        kind = type(node).__name__
        readable = {"Lambda": "a lambda", "ListComp": "a comprehension", "List": "a list",
                    "Tuple": "a tuple", "Dict": "a dict", "Set": "a set", "JoinedStr":
                    "an f-string", "NamedExpr": "assignment (':=')", "Starred": "unpacking",
                    "GeneratorExp": "a generator", "DictComp": "a comprehension",
                    "SetComp": "a comprehension", "Await": "await", "Yield": "yield"}
        raise self.refuse(readable.get(kind, f"the construct {kind}"))

    def constant(self, node: ast.Constant) -> Evaluator:
        value = node.value
        if isinstance(value, bool) or not isinstance(value, int | float):
            shown = repr(value) if len(repr(value)) < 30 else repr(value)[:27] + "..."
            raise self.refuse(f"the constant {shown}", "formulas hold numbers and names only")
        try:
            number = float(value)
        except OverflowError:
            raise self.refuse("a number this large") from None
        return lambda env: number

    def name(self, name: str) -> Evaluator:
        if name.startswith("_"):
            raise self.refuse(f"the name {name!r} (names starting with '_')")
        if name in self.names:
            self.used.add(name)
            return lambda env: env[name]
        if name in CONSTANTS:
            value = CONSTANTS[name]
            return lambda env: value
        if name in self.functions:
            raise self.refuse(f"the function {name!r} used as a value",
                              f"call it: {name}(...)")
        raise FormulaError(f"unknown variable {name!r} in {self.text!r}", file=self.file,
                           key=self.key, suggestion=did_you_mean(name, self.names)
                           or "declare it under params, state or derived, or bind it in a "
                           "strategy")

    def check_exponent(self, node: ast.AST, depth: int) -> None:
        """Refuse, at load time, an exponent made of literals only that is beyond the limit."""
        if any(isinstance(n, ast.Name | ast.Call) for n in ast.walk(node)):
            return  # depends on the state: bounded at evaluation
        try:
            with np.errstate(all="ignore"):
                value = float(np.max(np.abs(self.compile(node, depth)({}))))
        except (ValueError, TypeError, ArithmeticError) as error:
            raise self.refuse(f"this exponent ({error})") from None
        if not value <= MAX_EXPONENT:
            raise self.refuse(f"an exponent of {value:g} (the limit is {MAX_EXPONENT:g})")

    def comparison(self, node: ast.Compare, depth: int) -> Evaluator:
        ops = []
        for op in node.ops:
            function = _COMPARE.get(type(op))
            if function is None:
                raise self.refuse(f"the comparison {type(op).__name__!r}",
                                  "use <, <=, >, >=, == or !=")
            ops.append(function)
        operands = [self.compile(n, depth) for n in (node.left, *node.comparators)]

        def compare(env):
            values = [operand(env) for operand in operands]
            result = ops[0](values[0], values[1])
            for i, op in enumerate(ops[1:], start=1):
                result = np.logical_and(result, op(values[i], values[i + 1]))
            return np.asarray(result, dtype=float)

        return compare

    def call(self, node: ast.Call, depth: int) -> Evaluator:
        if not isinstance(node.func, ast.Name):
            if isinstance(node.func, ast.Attribute):
                raise self.refuse(f"calling a method ('.{node.func.attr}(...)')")
            raise self.refuse("calling anything but a function by name")
        name = node.func.id
        if name.startswith("_"):
            raise self.refuse(f"the name {name!r} (names starting with '_')")
        function = self.functions.get(name)
        if function is None:
            raise FormulaError(f"unknown function {name!r} in {self.text!r}", file=self.file,
                               key=self.key, suggestion=did_you_mean(name, self.functions)
                               or f"available: {', '.join(sorted(self.functions))}")
        if node.keywords or any(isinstance(arg, ast.Starred) for arg in node.args):
            raise self.refuse("keyword or unpacked arguments", "pass arguments by position")
        args = [self.compile(arg, depth) for arg in node.args]
        return lambda env: function(*(arg(env) for arg in args))


def check_finite(
    values: Any,
    *,
    file: str | None = None,
    key: str | None = None,
    labels: Sequence[Sequence[str]] | None = None,
) -> None:
    """Raise naming the first cell that is NaN or infinite (``labels``: rows, columns)."""
    array = np.asarray(values, dtype=float)
    bad = ~np.isfinite(array)
    if not bad.any():
        return
    index = tuple(int(i) for i in np.argwhere(bad)[0])
    value = array[index]
    if labels is not None and array.ndim == 2:
        cell = f"cell (ally {labels[0][index[0]]!r}, adversary {labels[1][index[1]]!r})"
    elif array.ndim:
        cell = f"cell {index}"
    else:
        cell = "the value"
    raise FormulaError(f"{cell} evaluates to {value}", file=file, key=key,
                       suggestion="check for a division by zero or a log of a non-positive "
                       "number at this state")
