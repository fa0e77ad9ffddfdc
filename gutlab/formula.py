"""Safe payoff formulas: arithmetic over declared names, compiled once, evaluated on numpy.

Formulas come from YAML files that users share, so they are data, never code. A formula is
parsed with :mod:`ast` and every node is checked against a short whitelist: numbers, declared
names, the operators ``+ - * / // % **``, comparisons, ``and``/``or``/``not``,
``a if c else b``, and calls of whitelisted functions by bare name with a checked number of
arguments. Everything else (strings, attribute access, subscripts, lambdas, comprehensions,
keyword arguments, calls of anything that is not a plain function name, names starting with
``_``, any character that is not ASCII) is refused at load with the file, the key, what was
wrong and a short excerpt of the formula. Powers are bounded: a literal exponent above
:data:`MAX_EXPONENT` is refused at load, a computed one at evaluation. The checked tree is
turned, in one pass, into straight-line code over numpy: one assignment per operation, built
as a syntax tree of the compiler's own (never from the formula's text) and compiled to one
Python function (:class:`_Program`). Sub-expressions of literals are folded once, each name is
read once, a repeated sub-expression is computed once, so compiling is linear in the formula's
length, evaluation never goes through ``eval`` or ``exec``, and one call yields a whole matrix
when the bindings are row and column vectors. Every operation is the one numpy (or, for
``+ - *`` and a division of two floats, Python's identical IEEE arithmetic) performs on the
same operands in the same order, so results are bit for bit those of evaluating the formula
node by node. A small matrix's program is also unrolled over its cells
(:meth:`Formula.cellwise`): ``+ - * /`` and ``sqrt`` per cell in Python floats, ``**``, ``exp``,
``log`` and the other functions still on float64 arrays, so the same bits come without
numpy's fixed cost per call on 3x3 arrays.

(simpleeval would do the whitelisting, but it evaluates scalars node by node at every call and
its power bound is a global; a small compiler is both faster and stricter.)
"""

from __future__ import annotations

import ast
import inspect
import math
import operator
import re
import types
import unicodedata
from collections.abc import Callable, Collection, Mapping, Sequence
from typing import Any

import numpy as np

from gutlab.errors import ConfigError, did_you_mean

MAX_EXPONENT = 64.0
"""Largest power a formula may raise to, in absolute value (the paper's forms use m/n <= 30)."""
MAX_LENGTH = 4000
"""Longest formula text accepted; the paper's longest payoff is under 250 characters."""
MAX_DEPTH = 60
"""Deepest real nesting accepted (brackets, calls, unary signs, conditionals, right-hand
operands); a chain such as ``a + b - c + ...`` is flat. The paper's formulas nest 5 deep; the
limit keeps the recursive compiler and the evaluation far from Python's recursion limit."""
EXCERPT_WIDTH = 40
"""Characters of a formula quoted in an error; a longer formula is cut around the fault."""
MAX_CELLWISE_CELLS = 16
"""Largest matrix (rows x columns) a formula is also compiled for cell by cell
(:meth:`Formula.cellwise`); the paper's levels have at most 9 cells. Beyond a few dozen
cells numpy's fixed cost per call is spread thin and whole arrays are as fast."""
MAX_CELLWISE_TERMS = 2000
"""Most names the cell-by-cell code of one formula may write and read (each operation's
result and operands, cell by cell), which its compile time grows with; the shipped games'
largest payoff (explore's 3x3 ``who``) makes 371. It bounds what a long hostile formula costs
to compile, about 10 ms a level (measured on 4x4 levels: long sums, products, ``max`` of many
operands); beyond it the formula is evaluated on arrays only."""
MAX_CELLWISE_KEPT = 64
"""Cell codes a process keeps (by formula, vector shapes and sources) before it forgets them
all, so that a game loaded again (a sweep's worker runs job after job of the same games)
reuses its levels' code instead of compiling it again (a millisecond or two a level): the
paper's seven games have 3 levels or fewer, about 20 codes; at most 64 of the largest
(:data:`MAX_CELLWISE_TERMS`) hold a few megabytes."""

CONSTANTS = {"pi": math.pi, "e": math.e}

ASCII_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
"""What a declared name must look like.

Only ASCII: Python folds identifiers by NFKC (full-width 'ａ' and mathematical bold '𝐚' both
become 'a') while YAML keys are not folded, and NFKC leaves other look-alikes alone (Cyrillic
'а', Greek 'ο'), so a shared file could show one name and read another. Refusing every
non-ASCII name removes both problems at once (no two accepted names can collide after
normalisation), and the paper's names are all ASCII."""

_NOT_CONSTANT = object()

Evaluator = Callable[[Mapping[str, Any]], Any]


class FormulaError(ConfigError):
    """A formula that cannot be compiled or evaluated."""


def excerpt(text: str, column: int | None = None) -> str:
    """``text`` quoted (escaped like ``repr``); a long one cut to :data:`EXCERPT_WIDTH`
    characters around ``column`` (0-based), which is marked with a caret ``^``."""
    if len(text) <= EXCERPT_WIDTH:
        return repr(text)
    if column is None:
        return repr(text[:EXCERPT_WIDTH]) + "..."
    column = min(max(column, 0), len(text))
    start = max(0, min(column - EXCERPT_WIDTH // 2, len(text) - EXCERPT_WIDTH))
    end = start + EXCERPT_WIDTH
    piece = repr(text[start:column] + "^" + text[column:end])
    return ("..." if start else "") + piece + ("..." if end < len(text) else "")


def short_repr(value: Any) -> str:
    """``repr(value)``, cut to about :data:`EXCERPT_WIDTH` characters (values from a file can
    be any size)."""
    shown = repr(value)
    return shown if len(shown) <= EXCERPT_WIDTH else shown[:EXCERPT_WIDTH] + "..."


def describe_non_ascii(char: str) -> str:
    """Why ``char`` is refused, naming the ASCII letter it imitates when there is one."""
    code = f"U+{ord(char):04X}"
    name = unicodedata.name(char, "")
    label = f"{char!r} ({code} {name})" if name else f"{char!r} ({code})"
    folded = unicodedata.normalize("NFKC", char)
    imitated = re.search(r"(SMALL|CAPITAL) LETTER ([A-Z])\Z", name)
    if len(folded) == 1 and folded.isascii() and folded.isalpha():
        return f"{label} is not the Latin letter {folded!r}"
    if folded.isascii() and folded.isprintable() and folded.strip():
        return f"{label} is not {folded!r}"
    if imitated:
        letter = imitated.group(2) if imitated.group(1) == "CAPITAL" else imitated.group(2).lower()
        return f"{label} is not the Latin letter {letter!r}"
    return f"{label} is not an ASCII character"


def _first_non_ascii(text: str) -> int | None:
    if text.isascii():
        return None
    return next(i for i, char in enumerate(text) if not char.isascii())


# -- functions: each called with a fixed, checked number of positional arguments -----------
# (numpy ufuncs take ``out`` as an extra positional argument: ``sqrt(x, x)`` would write into
# the binding array x, so a builtin is never called with more arguments than it declares)


def _fold(combine: Callable) -> Callable:
    def call(first, *rest):
        result = first
        for value in rest:
            result = combine(result, value)
        return result

    return call


_BUILTINS: dict[str, tuple[Callable, int, float]] = {
    # name: (function, fewest arguments, most arguments)
    "sqrt": (np.sqrt, 1, 1),
    "exp": (np.exp, 1, 1),
    "log": (np.log, 1, 1),
    "abs": (np.abs, 1, 1),
    "floor": (np.floor, 1, 1),
    "ceil": (np.ceil, 1, 1),
    "min": (_fold(np.minimum), 2, math.inf),
    "max": (_fold(np.maximum), 2, math.inf),
    "where": (np.where, 3, 3),
    "clip": (np.clip, 3, 3),
}

BUILTIN_FUNCTIONS: dict[str, Callable] = {name: spec[0] for name, spec in _BUILTINS.items()}
"""Functions every formula may call (elementwise); registered helpers are added at load."""


def _arity(function: Callable) -> tuple[int, float]:
    """Fewest and most positional arguments ``function`` takes (ufuncs: exactly ``nin``)."""
    if isinstance(function, np.ufunc):
        return function.nin, function.nin
    try:
        parameters = inspect.signature(function).parameters.values()
    except (TypeError, ValueError):
        return 0, 0  # unreadable signature: callable with no arguments only
    positional = [p for p in parameters if p.kind in (p.POSITIONAL_ONLY,
                                                      p.POSITIONAL_OR_KEYWORD)]
    fewest = sum(1 for p in positional if p.default is p.empty)
    most = math.inf if any(p.kind is p.VAR_POSITIONAL for p in parameters) else len(positional)
    return fewest, most


def _count(number: float) -> str:
    return "any number of" if number == math.inf else str(int(number))


def _power(base, exponent):
    """``base ** exponent`` with a computed exponent, bounded by :data:`MAX_EXPONENT`."""
    exponent_array = np.asarray(exponent, dtype=float)
    if isinstance(exponent, float):  # the common case (m / n): no array reductions
        too_large = abs(exponent) > MAX_EXPONENT
    else:
        too_large = bool(np.any(np.abs(exponent_array) > MAX_EXPONENT))
    if too_large:
        raise ValueError(f"exponent {float(np.max(np.abs(exponent_array))):g} exceeds the "
                         f"limit {MAX_EXPONENT:g}")
    return np.power(np.asarray(base, dtype=float), exponent_array)


def _literal_power(base, exponent_array):
    """``base ** exponent`` for a literal exponent already checked at load (and held as a
    float array): the very ufunc call :func:`_power` makes, without the check."""
    return np.power(np.asarray(base, dtype=float), exponent_array)


def _divide(numerator, denominator):
    """``numerator / denominator`` as ``np.true_divide`` gives it, type included: a zero
    denominator gives inf or nan, never an exception. Two Python floats are divided by
    Python's ``/`` (the same IEEE division without a ufunc call's fixed cost) and returned as
    ``np.float64``, as numpy returns them, since a Python float beside float32 values would
    be rounded to float32 where numpy's float64 is not; an array's ``/`` is
    ``np.true_divide`` itself; everything else goes to numpy."""
    numerator_kind, denominator_kind = numerator.__class__, denominator.__class__
    if numerator_kind is float and denominator_kind is float:
        try:
            return _FLOAT64(numerator / denominator)
        except ArithmeticError:  # a zero denominator (or an overflow): numpy's inf or nan
            pass
    elif numerator_kind is np.ndarray or denominator_kind is np.ndarray:
        return numerator / denominator
    return np.true_divide(numerator, denominator)


_FLOAT64 = np.float64


def _compare_chain(*comparisons: Callable) -> Callable:
    """``a < b <= c``: every comparison evaluated, joined with a logical and, as floats."""
    first, *rest = comparisons

    def compare(*values):
        result = first(values[0], values[1])
        for i, op in enumerate(rest, start=1):
            result = np.logical_and(result, op(values[i], values[i + 1]))
        return np.asarray(result, dtype=float)

    return compare


def _as_number(result):
    """A logical result (``and``/``or``) as floats, like a comparison's."""
    return result.astype(float) if isinstance(result, np.ndarray) else float(result)


_BINARY = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: _divide,
    ast.FloorDiv: np.floor_divide,
    ast.Mod: np.mod,
    ast.Pow: _power,
}
_INFIX = (ast.Add, ast.Sub, ast.Mult)
"""Operators the compiled code writes as Python operators: on floats and numpy arrays they
are the very operation ``operator.add`` etc. performs, without a call."""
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
_READABLE = {"Lambda": "a lambda", "ListComp": "a comprehension", "List": "a list",
             "Tuple": "a tuple", "Dict": "a dict", "Set": "a set", "JoinedStr": "an f-string",
             "NamedExpr": "assignment (':=')", "Starred": "unpacking",
             "GeneratorExp": "a generator", "DictComp": "a comprehension",
             "SetComp": "a comprehension", "Await": "await", "Yield": "yield"}
_EVALUATION_ERRORS = (ValueError, TypeError, ArithmeticError, IndexError)


def _one_line(error: BaseException) -> str:
    """The first line of an error's text, cut short (a helper's message is not ours)."""
    line = (str(error).strip().splitlines() or [type(error).__name__])[0]
    return line if len(line) <= 3 * EXCERPT_WIDTH else line[:3 * EXCERPT_WIDTH] + "..."


class Formula:
    """A compiled formula: call it with a mapping of names to numbers or arrays."""

    def __init__(self, text: str, evaluate: Evaluator, names_used: frozenset[str], *,
                 file: str | None, key: str | None, constant: Any = None,
                 program: tuple[_Program, str] | None = None) -> None:
        self.text = text
        self.names_used = names_used
        self.file = file
        self.key = key
        self.constant = constant
        """The value when the formula is literals only (folded at load), else None: a tree
        reads it once instead of evaluating the formula at every decision."""
        self._evaluate = evaluate
        self._program = program  # the compiled code and its result variable, for cellwise()

    def __call__(self, env: Mapping[str, Any]) -> Any:
        with np.errstate(all="ignore"):
            return self.evaluate(env)

    def evaluate(self, env: Mapping[str, Any]) -> Any:
        """The value, for a caller that has already entered ``np.errstate(all="ignore")``
        (a tree enters it once per level, not once per formula: it costs microseconds)."""
        try:
            return self._evaluate(env)
        except KeyError as missing:
            raise FormulaError(f"{missing.args[0]!r} has no value here", file=self.file,
                               key=self.key) from None
        except _EVALUATION_ERRORS as error:
            raise FormulaError(f"cannot evaluate {excerpt(self.text)}: {_one_line(error)}",
                               file=self.file, key=self.key) from None

    def at(self, file: str | None, key: str | None) -> Formula:
        """This compiled formula where its text occurs again (a YAML alias): its errors name
        that ``key``."""
        return Formula(self.text, self._evaluate, self.names_used, file=file, key=key,
                       constant=self.constant, program=self._program)

    def cellwise(self, shapes: Mapping[str, tuple[int, int]], rows: int, cols: int,
                 sources: Mapping[str, Sequence[float | str]] | None = None, *,
                 compile_new: bool = True,
                 ) -> Callable[[Mapping[str, Any], Mapping[str, Any]], list] | None:
        """This formula as a function ``cells(env, vectors)`` giving the ``rows`` x ``cols``
        matrix's cells as a flat list (row by row), where the names in ``shapes`` are
        vectors of shape (rows, 1) or (1, cols), read from ``vectors`` as sequences of
        floats, and every other name is read from ``env`` and is a Python float. A vector
        in ``sources`` is not read from ``vectors``: each of its elements is a float (a
        fixed value) or the key of ``env`` holding it (a measured value).

        It performs, on every cell, the very operations :meth:`evaluate` performs on whole
        arrays (see :meth:`_Program.cellwise`), so its cells are bit for bit the matrix
        :meth:`evaluate` gives when every value it reads is a Python float. None when the
        formula holds an operation it does not do cell by cell, or is too large for it.
        The process keeps what it compiled (:data:`MAX_CELLWISE_KEPT`); with
        ``compile_new`` false, :data:`NOT_COMPILED` when it holds nothing for it yet."""
        if self._program is None:
            return None
        sources = sources or {}
        program, result = self._program
        # the functions its names call by identity: a helper registered later may give the
        # same text another function (a kept code's globals keep them, so their ids hold)
        functions = tuple(id(value) for value in program.namespace.values() if callable(value))
        key = (self.text, self.names_used, functions, tuple(sorted(shapes.items())), rows, cols,
               tuple(sorted((name, tuple((1, item) if isinstance(item, str)
                                         else (0, float(item).hex()) for item in items))
                            for name, items in sources.items())))
        try:
            return _CELLWISE_KEPT[key]
        except KeyError:
            if not compile_new:
                return NOT_COMPILED
        cells = program.cellwise(result, shapes, (rows, cols), sources)
        if len(_CELLWISE_KEPT) >= MAX_CELLWISE_KEPT:
            _CELLWISE_KEPT.clear()
        _CELLWISE_KEPT[key] = cells
        return cells

    def __repr__(self) -> str:
        return f"Formula({excerpt(self.text)})"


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
        raise FormulaError(f"expected a number or a formula string, got {short_repr(text)}",
                           file=file, key=key)
    if not isinstance(text, str):
        try:
            value = float(text)
        except OverflowError:
            value = math.inf
        if not math.isfinite(value):
            raise FormulaError(f"expected a finite number, got {short_repr(text)}",
                               file=file, key=key, suggestion="numbers must fit a float "
                               "(about 1.8e308 at most)")
        return Formula(repr(text), lambda env: value, frozenset(), file=file, key=key,
                       constant=value)
    if len(text) > MAX_LENGTH:
        raise FormulaError(f"formula is {len(text)} characters long, the limit is {MAX_LENGTH}",
                           file=file, key=key, suggestion="split it with 'derived' values")
    source = text.strip()
    if not source:
        raise FormulaError("the formula is empty", file=file, key=key)
    compiler = _Compiler(source, set(names), functions or {}, file=file, key=key)
    odd = _first_non_ascii(source)
    if odd is not None:
        raise compiler.fail(describe_non_ascii(source[odd]), odd,
                            "formulas are plain ASCII: retype the name")
    try:
        tree = ast.parse(source, mode="eval")
    except SyntaxError as error:
        column = _syntax_column(source, error)
        shown = compiler.quote(column)
        if len(source) <= EXCERPT_WIDTH:
            shown += f" at column {column + 1}"
        raise FormulaError(f"cannot parse {shown}: {error.msg}", file=file, key=key,
                           suggestion="write an arithmetic expression such as 'a * x + b'"
                           ) from None
    except (RecursionError, MemoryError):
        raise FormulaError(f"cannot parse {excerpt(source)}: it nests too deeply for the "
                           f"parser", file=file, key=key,
                           suggestion=f"the limit is {MAX_DEPTH} levels") from None
    result, value = compiler.compile(tree.body, 0)
    if value is _NOT_CONSTANT:
        evaluate = compiler.program.function(result)
    else:
        def evaluate(env):
            return value
    return Formula(text, evaluate, frozenset(compiler.used), file=file, key=key,
                   constant=None if value is _NOT_CONSTANT else value,
                   program=None if value is not _NOT_CONSTANT else (compiler.program, result))


def _syntax_column(source: str, error: SyntaxError) -> int:
    lines = source.split("\n")
    line = min(max((error.lineno or 1) - 1, 0), len(lines) - 1)
    return sum(len(earlier) + 1 for earlier in lines[:line]) + max((error.offset or 1) - 1, 0)


class _Compiler:
    """One pass over the checked tree; each node yields (the variable of the compiled code
    holding its value, its value if constant, else ``_NOT_CONSTANT``)."""

    def __init__(self, source: str, names: set[str], functions: Mapping[str, Callable], *,
                 file: str | None, key: str | None) -> None:
        self.source = source
        self.names = names
        self.functions = functions
        self.file = file
        self.key = key
        self.used: set[str] = set()
        self.program = _Program()
        self.line_starts = [0]
        for line in source.split("\n")[:-1]:
            self.line_starts.append(self.line_starts[-1] + len(line) + 1)

    # -- messages ---------------------------------------------------------------------------
    def column(self, node: ast.AST) -> int | None:
        """The node's 0-based offset in the source (ASCII only, so bytes are characters)."""
        line = getattr(node, "lineno", None)
        if line is None or not 1 <= line <= len(self.line_starts):
            return None
        return self.line_starts[line - 1] + node.col_offset

    def quote(self, column: int | None) -> str:
        """A short formula whole; a long one as an excerpt with a caret at ``column``."""
        if len(self.source) <= EXCERPT_WIDTH or column is None:
            return excerpt(self.source)
        return f"{excerpt(self.source, column)} (column {column + 1})"

    def fail(self, what: str, column: int | None, suggestion: str | None = None
             ) -> FormulaError:
        """``what`` at ``column``: the formula quoted, and the column (a caret if long)."""
        where = f" at column {column + 1}" if column is not None else ""
        if len(self.source) > EXCERPT_WIDTH:
            where = ""
        return FormulaError(f"{what} in {self.quote(column)}{where}", file=self.file,
                            key=self.key, suggestion=suggestion)

    def refuse(self, what: str, node: ast.AST, suggestion: str | None = None) -> FormulaError:
        return FormulaError(f"{what} is not allowed in a formula: "
                            f"{self.quote(self.column(node))}", file=self.file, key=self.key,
                            suggestion=suggestion)

    def unknown(self, kind: str, name: str, node: ast.AST, suggestion: str | None
                ) -> FormulaError:
        return FormulaError(f"unknown {kind} {name!r} in {self.quote(self.column(node))}",
                            file=self.file, key=self.key, suggestion=suggestion)

    # -- compiling --------------------------------------------------------------------------
    def compile(self, node: ast.AST, depth: int) -> tuple[str, Any]:
        """Emit the code of ``node``; returns the variable holding its value, and the value
        itself when it is literals only (folded here, once), else :data:`_NOT_CONSTANT`."""
        if depth > MAX_DEPTH:
            raise self.refuse(f"nesting deeper than {MAX_DEPTH}", node,
                              "split the formula with 'derived' values")
        deeper = depth + 1
        if isinstance(node, ast.Constant):
            return self.constant(node)
        if isinstance(node, ast.Name):
            return self.name(node)
        if isinstance(node, ast.BinOp):
            return self.chain(node, deeper)
        if isinstance(node, ast.UnaryOp):
            kind = type(node.op)
            if kind not in _UNARY:
                raise self.refuse("the operator '~'", node)
            operand = self.compile(node.operand, deeper)
            if kind is ast.Not:
                return self.apply(_UNARY[kind], [operand], node)
            return self.operate(_UNARY[kind], [operand], node,
                                lambda a: _node(ast.UnaryOp, kind(), a))
        if isinstance(node, ast.Compare):
            return self.comparison(node, deeper)
        if isinstance(node, ast.BoolOp):
            return self.boolean(node, deeper)
        if isinstance(node, ast.IfExp):
            parts = [self.compile(n, deeper) for n in (node.test, node.body, node.orelse)]
            return self.apply(np.where, parts, node)
        if isinstance(node, ast.Call):
            return self.call(node, deeper)
        if isinstance(node, ast.Attribute):
            raise self.refuse(f"attribute access ('.{node.attr}')", node)
        if isinstance(node, ast.Subscript):
            raise self.refuse("indexing ('[...]')", node)
        kind = type(node).__name__
        raise self.refuse(_READABLE.get(kind, f"the construct {kind}"), node)

    def operate(self, function: Callable, operands: Sequence[tuple[str, Any]], node: ast.AST,
                code: Callable[..., ast.expr], *, fold: bool = True) -> tuple[str, Any]:
        """``function`` of ``operands`` (each a variable and its constant value): folded to a
        literal when every operand is one (and ``fold``), else one line of code ``code``
        builds from the operands' variables."""
        if fold and all(value is not _NOT_CONSTANT for _, value in operands):
            try:
                with np.errstate(all="ignore"):
                    value = function(*(value for _, value in operands))
            except _EVALUATION_ERRORS as error:
                raise self.refuse(f"this expression ({_one_line(error)})", node) from None
            if isinstance(value, np.ndarray):
                value = value[()]  # an immutable scalar: nothing can write into a literal
            return self.program.literal(value), value
        variables = [_node(ast.Name, variable, ast.Load()) for variable, _ in operands]
        key = (function, *(variable for variable, _ in operands))
        return self.program.assign(code(*variables), key), _NOT_CONSTANT

    def apply(self, function: Callable, operands: Sequence[tuple[str, Any]], node: ast.AST,
              *, fold: bool = True) -> tuple[str, Any]:
        """:meth:`operate` with the code a call of ``function``."""
        callee = self.program.global_(function)
        return self.operate(function, operands, node,
                            lambda *args: _node(ast.Call, _node(ast.Name, callee, ast.Load()),
                                                list(args), []), fold=fold)

    def constant(self, node: ast.Constant) -> tuple[str, Any]:
        value = node.value
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.refuse(f"the constant {short_repr(value)}", node,
                              "formulas hold numbers and names only")
        try:
            number = float(value)
        except OverflowError:
            number = math.inf
        if not math.isfinite(number):
            raise self.refuse("a number this large", node, "numbers must fit a float "
                              "(about 1.8e308 at most)")
        return self.program.literal(number), number

    def name(self, node: ast.Name) -> tuple[str, Any]:
        name = node.id
        if name.startswith("_"):
            raise self.refuse(f"the name {name!r} (names starting with '_')", node)
        if name in self.names:
            self.used.add(name)
            return self.program.read(name), _NOT_CONSTANT
        if name in CONSTANTS:
            value = CONSTANTS[name]
            return self.program.literal(value), value
        if name in self.functions or name in _BUILTINS:
            raise self.refuse(f"the function {name!r} used as a value", node,
                              f"call it: {name}(...)")
        raise self.unknown("variable", name, node, did_you_mean(name, self.names)
                           or "declare it under params, state or derived, or bind it in a "
                           "strategy")

    def chain(self, node: ast.BinOp, depth: int) -> tuple[str, Any]:
        """``a + b - c * d``: the left spine of binary operators is one flat chain, one line
        of code per operator."""
        steps: list[ast.BinOp] = []
        while isinstance(node, ast.BinOp):
            if type(node.op) not in _BINARY:
                raise self.refuse(f"the operator {_SYMBOLS.get(type(node.op), '?')!r}", node)
            steps.append(node)
            node = node.left
        result = self.compile(node, depth)
        for step in reversed(steps):
            right = self.compile(step.right, depth)
            kind = type(step.op)
            if kind is ast.Pow and right[1] is not _NOT_CONSTANT:
                self.check_exponent(right[1], step.right)
                exponent = np.asarray(right[1], dtype=float)
                right = (self.program.literal(exponent), exponent)
                result = self.apply(_literal_power, [result, right], step)
            elif kind in _INFIX:
                result = self.operate(_BINARY[kind], [result, right], step,
                                      lambda a, b, op=kind: _node(ast.BinOp, a, op(), b))
            else:
                result = self.apply(_BINARY[kind], [result, right], step)
        return result

    def check_exponent(self, value: Any, node: ast.AST) -> None:
        """Refuse, at load time, a literal exponent beyond the limit (a computed one is
        bounded at evaluation)."""
        size = float(np.max(np.abs(value)))
        if not size <= MAX_EXPONENT:
            raise self.refuse(f"an exponent of {size:g} (the limit is {MAX_EXPONENT:g})", node)

    def comparison(self, node: ast.Compare, depth: int) -> tuple[str, Any]:
        ops = []
        for op in node.ops:
            function = _COMPARE.get(type(op))
            if function is None:
                raise self.refuse(f"the comparison {type(op).__name__!r}", node,
                                  "use <, <=, >, >=, == or !=")
            ops.append(function)
        parts = [self.compile(n, depth) for n in (node.left, *node.comparators)]
        return self.apply(_compare_chain(*ops), parts, node)

    def boolean(self, node: ast.BoolOp, depth: int) -> tuple[str, Any]:
        combine = np.logical_and if isinstance(node.op, ast.And) else np.logical_or
        parts = [self.compile(value, depth) for value in node.values]
        if all(value is not _NOT_CONSTANT for _, value in parts):
            def whole(*values):
                combined = values[0]
                for value in values[1:]:
                    combined = combine(combined, value)
                return _as_number(combined)

            return self.apply(whole, parts, node)
        result = parts[0]
        for part in parts[1:]:
            result = self.apply(combine, [result, part], node, fold=False)
        return self.apply(_as_number, [result], node, fold=False)

    def call(self, node: ast.Call, depth: int) -> tuple[str, Any]:
        if not isinstance(node.func, ast.Name):
            if isinstance(node.func, ast.Attribute):
                raise self.refuse(f"calling a method ('.{node.func.attr}(...)')", node)
            raise self.refuse("calling anything but a function by name", node)
        name = node.func.id
        if name.startswith("_"):
            raise self.refuse(f"the name {name!r} (names starting with '_')", node)
        if name in self.functions:
            function = self.functions[name]
            fewest, most = _arity(function)
        elif name in _BUILTINS:
            function, fewest, most = _BUILTINS[name]
        else:
            known = {*_BUILTINS, *self.functions}
            raise self.unknown("function", name, node, did_you_mean(name, known)
                               or f"available: {', '.join(sorted(known))}")
        if node.keywords or any(isinstance(arg, ast.Starred) for arg in node.args):
            raise self.refuse("keyword or unpacked arguments", node, "pass arguments by position")
        count = len(node.args)
        if not fewest <= count <= most:
            takes = (f"{fewest}" if fewest == most else
                     f"at least {fewest}" if most == math.inf else f"{fewest} to {_count(most)}")
            raise self.fail(f"{name}() takes {takes} argument{'s' * (most != 1)}, got {count}",
                            self.column(node), f"write {name}({', '.join(['x'] * fewest)}"
                            f"{', ...' if most > fewest else ''})")
        args = [self.compile(arg, depth) for arg in node.args]
        return self.apply(function, args, node, fold=False)  # a call is evaluated each time


def _node(kind: type, *fields: Any) -> Any:
    """A node of the compiled code, at line 1 (the code has no source text to point into)."""
    return kind(*fields, lineno=1, col_offset=0, end_lineno=1, end_col_offset=0)


class _Program:
    """The straight-line code a checked formula becomes: one assignment per operation, in the
    order the operations are evaluated, compiled to one Python function.

    The code is built as an :mod:`ast` tree by :class:`_Compiler`, never from text: its only
    identifiers are ``env`` and the program's own variables (``_v0``, ``_v1``, ...), which
    hold the declared names read (``env['x']``: a declared name is only ever a string key),
    the operations' results, and the literals and functions (globals of the program, whose
    builtins are empty). Each name is read once, and an operation already
    computed on the same variables is not computed again (``sqrt((ax - bx) ** 2 ...)``
    written twice is evaluated once: the same operations on the same values, so the same
    bits). Registered helpers are pure functions of their arguments (see
    :mod:`gutlab.plugins.helpers`), so a repeated helper call is shared too. Its cell code
    (:meth:`cellwise`) is built the same way; it adds ``vectors`` and names of its own
    (``_v1_0``: a variable's cell; ``_cell_...``: its functions), none of which a formula
    can spell (a declared name never starts with ``_``, and is read as a string key).
    """

    def __init__(self) -> None:
        self.namespace: dict[str, Any] = {"__builtins__": {}}
        self.body: list[ast.stmt] = []
        self.known: dict[tuple, str] = {}  # what a variable holds -> the variable
        self.count = 0
        # each line as data, in order: (variable, function or _READ, operand variables or name)
        self.operations: list[tuple[str, Any, Any]] = []

    def _variable(self) -> str:
        self.count += 1
        return f"_v{self.count}"

    def global_(self, value: Any) -> str:
        """The global variable holding a function (one per function)."""
        key = ("function", id(value))
        if key not in self.known:
            self.known[key] = variable = self._variable()
            self.namespace[variable] = value
        return self.known[key]

    def literal(self, value: Any) -> str:
        """The global variable holding a literal (one per type and exact bits)."""
        array = np.asarray(value)
        key = ("literal", type(value), array.dtype.str, array.shape, array.tobytes())
        if key not in self.known:
            self.known[key] = variable = self._variable()
            self.namespace[variable] = value
        return self.known[key]

    def read(self, name: str) -> str:
        """The variable holding ``env[name]``."""
        key = ("read", name)
        if key not in self.known:
            subscript = _node(ast.Subscript, _node(ast.Name, "env", ast.Load()),
                              _node(ast.Constant, name), ast.Load())
            self.known[key] = variable = self.assign(subscript, None)
            self.operations.append((variable, _READ, name))
        return self.known[key]

    def assign(self, expression: ast.expr, key: tuple | None) -> str:
        """A new line ``variable = expression``, or an earlier variable computed
        by the same ``key`` (operation and operand variables) instead."""
        if key is not None and key in self.known:
            return self.known[key]
        variable = self._variable()
        self.body.append(_node(ast.Assign, [_node(ast.Name, variable, ast.Store())], expression))
        if key is not None:
            self.known[key] = variable
            self.operations.append((variable, key[0], key[1:]))
        return variable

    def function(self, result: str) -> Evaluator:
        """The compiled function returning ``result``."""
        body = [*self.body, _node(ast.Return, _node(ast.Name, result, ast.Load()))]
        arguments = ast.arguments(posonlyargs=[], args=[_node(ast.arg, "env")], kwonlyargs=[],
                                  kw_defaults=[], defaults=[])
        definition = _node(ast.FunctionDef, "formula", arguments, body, [], None)
        module = ast.Module([definition], [])
        # the function's code object is taken from the compiled module without running it
        code = next(c for c in compile(module, "<formula>", "exec").co_consts
                    if isinstance(c, types.CodeType))
        return types.FunctionType(code, dict(self.namespace), "formula")

    def cellwise(self, result: str, shapes: Mapping[str, tuple[int, int]],
                 shape: tuple[int, int], sources: Mapping[str, Sequence[float | str]]
                 ) -> Callable[[Mapping[str, Any], Mapping[str, Any]], list] | None:
        """The program unrolled over the cells of a ``shape`` matrix (see
        :meth:`Formula.cellwise`), or None.

        Each line's operands have a shape known here: () for a scalar, a name's entry in
        ``shapes``, else numpy's broadcast of its operands'. ``+ - * /``, unary signs and
        ``sqrt`` are correctly rounded IEEE operations on Python floats and numpy arrays
        alike, so they are written once per element of their result, in Python; any other
        allowed function (``**``, ``exp``, ``log``, ...) is called, as in :meth:`function`,
        on float64 arrays of the shape and values its operands have there (a scalar as
        itself), and its result read back element by element. A Python division by zero or
        a square root of a negative number raises where numpy gives inf or nan: the caller
        then evaluates the arrays instead. Anything else (comparisons, conditionals,
        helpers) leaves the formula to arrays: None."""
        rows, cols = shape
        if rows * cols > MAX_CELLWISE_CELLS:
            return None
        namespace = dict(self.namespace)
        namespace.update(_cell_array=_cell_array, _cell_list=_cell_list, _cell_sqrt=math.sqrt)
        cells: dict[str, tuple[tuple[int, ...], list[str]]] = {}  # variable -> shape, cells

        def load(name: str) -> ast.expr:
            return _node(ast.Name, name, ast.Load())

        def store(name: str) -> ast.expr:
            return _node(ast.Name, name, ast.Store())

        def target(variable: str, of: tuple[int, ...], *, flat: bool = False
                   ) -> tuple[ast.expr, list[str]]:
            """``(_v1_0, _v1_1), (_v1_2, _v1_3)`` (``flat``: without the rows' brackets):
            the names a shape's elements unpack to."""
            names = [f"{variable}_{index}" for index in range(math.prod(of))]
            if flat:
                return _node(ast.Tuple, [store(n) for n in names], ast.Store()), names
            width = of[-1]
            nested = [_node(ast.Tuple, [store(n) for n in names[i:i + width]], ast.Store())
                      for i in range(0, len(names), width)]
            return _node(ast.Tuple, nested, ast.Store()), names

        def element(variable: str, i: int, j: int) -> str:
            of, names = cells.get(variable, ((), [variable]))  # a literal: a scalar global
            if not of:
                return names[0]
            return names[(i if of[0] > 1 else 0) * of[1] + (j if of[1] > 1 else 0)]

        body: list[ast.stmt] = []
        terms = 0  # the names the code writes and reads: what its compile time grows with
        for variable, function, operands in self.operations:
            if function is _READ:
                of = shapes.get(operands, ())
                source = sources.get(operands) if of else None
                subscript = _node(ast.Subscript, load("vectors" if of else "env"),
                                  _node(ast.Constant, operands), ast.Load())
                if source is not None:  # element by element: fixed values, measured keys
                    names = [f"{variable}_{index}" for index in range(len(source))]
                    for name, item in zip(names, source, strict=True):
                        if isinstance(item, str):
                            key = _node(ast.Constant, item)
                            body.append(_node(ast.Assign, [store(name)], _node(
                                ast.Subscript, load("env"), key, ast.Load())))
                        else:
                            namespace[name] = float(item)  # a global: its exact bits
                elif of:
                    unpacked, names = target(variable, of, flat=True)
                    body.append(_node(ast.Assign, [unpacked], subscript))
                else:
                    body.append(_node(ast.Assign, [store(variable)], subscript))
                    names = [variable]
                cells[variable] = (of, names)
                terms += len(names)
                continue
            kinds = [cells.get(operand, ((), None))[0] for operand in operands]
            try:
                of = np.broadcast_shapes(*kinds)
            except ValueError:
                return None
            positions = [(i, j) for i in range(of[0]) for j in range(of[1])] if of else [(0, 0)]
            names = [f"{variable}_{n}" for n in range(len(positions))] if of else [variable]
            exact = _identical(function, _CELL_INFIX)
            unary = _identical(function, _CELL_UNARY)
            if exact is not None or unary is not None or function is np.sqrt:
                terms += len(names) * (1 + len(operands))
                for name, (i, j) in zip(names, positions, strict=True):
                    args = [load(element(operand, i, j)) for operand in operands]
                    if exact is not None:
                        value = _node(ast.BinOp, args[0], exact(), args[1])
                    elif function is np.sqrt:
                        value = _node(ast.Call, load("_cell_sqrt"), args, [])
                    else:
                        value = _node(ast.UnaryOp, unary(), args[0])
                    body.append(_node(ast.Assign, [store(name)], value))
            elif any(function is allowed for allowed in _CELL_ARRAY_CALLS):
                callee = f"_cell_f{len(body)}"
                namespace[callee] = function
                if kinds[0] and function is _literal_power:  # an array base, made float64:
                    namespace[callee] = np.power  # _literal_power's own call
                elif kinds[0] and function is _power:
                    namespace[callee] = _array_power
                args = []
                terms += 1 + len(names)
                for operand, kind in zip(operands, kinds, strict=True):
                    listed = cells.get(operand, ((), [operand]))[1]
                    terms += len(listed)
                    args.append(load(listed[0]) if not kind else _node(
                        ast.Call, load("_cell_array"),
                        [_node(ast.List, [load(n) for n in listed], ast.Load()),
                         _node(ast.Constant, kind)], []))
                value = _node(ast.Call, load(callee), args, [])
                body.append(_node(ast.Assign, [store(variable)], value))
                if of:
                    unpacked, names = target(variable, of)
                    body.append(_node(ast.Assign, [unpacked],
                                      _node(ast.Call, load("_cell_list"), [load(variable)], [])))
            else:
                return None
            cells[variable] = (of, names)
            if terms > MAX_CELLWISE_TERMS:
                return None
        listed = [load(element(result, i, j)) for i in range(rows) for j in range(cols)]
        body.append(_node(ast.Return, _node(ast.List, listed, ast.Load())))
        arguments = ast.arguments(posonlyargs=[], args=[_node(ast.arg, "env"),
                                                        _node(ast.arg, "vectors")],
                                  kwonlyargs=[], kw_defaults=[], defaults=[])
        definition = _node(ast.FunctionDef, "cells", arguments, body, [], None)
        code = next(c for c in compile(ast.Module([definition], []), "<formula>", "exec")
                    .co_consts if isinstance(c, types.CodeType))
        return types.FunctionType(code, namespace, "cells")


_READ = object()
"""Marks a line of :attr:`_Program.operations` that reads a declared name."""
NOT_COMPILED: Any = object()
"""What :meth:`Formula.cellwise` gives, asked not to compile, for code it has not compiled."""
_CELLWISE_KEPT: dict[tuple, Callable | None] = {}
"""The process's compiled cell codes (None: a formula left to arrays), by their key."""
_CELL_INFIX = {operator.add: ast.Add, operator.sub: ast.Sub, operator.mul: ast.Mult,
               _divide: ast.Div}
"""Operations :meth:`_Program.cellwise` writes per element as Python operators: on floats
they are the IEEE operation numpy performs on each element (a division by zero raises)."""
_CELL_UNARY = {operator.neg: ast.USub, operator.pos: ast.UAdd}
_CELL_ARRAY_CALLS = (_power, _literal_power, np.exp, np.log, np.abs, np.floor, np.ceil,
                     np.floor_divide, np.mod, np.clip, _BUILTINS["min"][0], _BUILTINS["max"][0])
"""Functions :meth:`_Program.cellwise` calls on whole operands, as the array code does: each
broadcasts its operands and gives float64 elements, and pow, exp and log need not agree
between numpy's array loops and Python's libm, so they keep the arrays' own evaluation."""


def _array_power(base: np.ndarray, exponent: Any) -> Any:
    """:func:`_power` of a float64 array ``base`` (``np.asarray`` of it is itself): a float
    exponent within the limit makes its very ``np.power`` call without its other steps;
    anything else goes to :func:`_power`."""
    if exponent.__class__ is float and abs(exponent) <= MAX_EXPONENT:
        return np.power(base, np.asarray(exponent, dtype=float))
    return _power(base, exponent)


def _identical(function: Any, table: Mapping[Any, Any]) -> Any:
    """``table``'s entry for this very ``function`` (by identity: a helper need not hash)."""
    return next((entry for known, entry in table.items() if known is function), None)


def _cell_array(values: list, shape: tuple[int, int]) -> np.ndarray:
    """A float64 array of ``shape`` holding ``values``: an operand as the array code has it."""
    array = np.array(values, dtype=float)
    array.shape = shape
    return array


_cell_list = np.ndarray.tolist


def check_finite(
    values: Any,
    *,
    file: str | None = None,
    key: str | None = None,
    labels: Sequence[Sequence[str]] | None = None,
) -> None:
    """Raise naming the first cell that is NaN or infinite (``labels``: rows, columns)."""
    if isinstance(values, float):  # a scalar (a derived value): no array round trip
        if math.isfinite(values):
            return
    else:
        array = np.asarray(values, dtype=float)
        if np.isfinite(array).all():
            return
    array = np.asarray(values, dtype=float)
    bad = ~np.isfinite(array)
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
