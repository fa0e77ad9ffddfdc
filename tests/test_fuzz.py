"""Fuzz: random formulas and small random games never hang, never execute anything, and fail
only with a one-line :class:`GutlabError` (ConfigError and FormulaError are ones).

Bounded so the suite stays quick: 300 formulas and 150 games, at most 2 s each (in practice
milliseconds); no example database is written.
"""

from __future__ import annotations

import builtins
import contextlib
import os
import subprocess
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gutlab.errors import GutlabError
from gutlab.formula import compile_formula
from gutlab.registry import registry
from gutlab.report import format_decision
from gutlab.tree import load_game

FUZZ = settings(max_examples=300, deadline=2000, database=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                      HealthCheck.function_scoped_fixture])

NAMES = ["x", "y", "a", "n", "w", "zz", "_x", "__import__", "os", "open", "sqrt", "pi",
         "\uff41", "\u0430", "\U0001d41a", "True", "None", "lambda"]
NUMBERS = ["0", "1", "2", "0.5", "3e2", "1e308", "1e999", "9" * 400, "64", "65", ".5", "0x10",
           "1_0", "1j"]
OPERATORS = ["+", "-", "*", "/", "//", "%", "**", "<", "<=", "==", "!=", ">", " and ", " or ",
             " not ", " if ", " else ", "~", "@", "<<", "^", "|", "&", " is ", " in "]
CALLS = ["sqrt(", "exp(", "log(", "abs(", "min(", "max(", "where(", "clip(", "floor(",
         "poisson_mean(", "piecewise(", "open(", "eval(", "exec(", "__import__(", "getattr("]
JUNK = ["(", ")", ",", ".", "[", "]", "'", '"', ":", ";", "=", ":=", "{", "}", "...", "#",
        "\\", "\n", "\x00", "\x1b[2J", "\u202e", " ", "*", "**", "lambda:", "__class__",
        ".__subclasses__()", "f'{x}'", "'a'*9**9"]

tokens = st.one_of(st.sampled_from(NAMES), st.sampled_from(NUMBERS),
                   st.sampled_from(OPERATORS), st.sampled_from(CALLS), st.sampled_from(JUNK))
formulas = st.lists(tokens, min_size=1, max_size=40).map("".join)
repeated = st.tuples(st.sampled_from(["x**", "-", "a+", "(", "not ", "sqrt("]),
                     st.integers(1, 1500)).map(lambda pair: pair[0] * pair[1] + "x")
any_formula = st.one_of(formulas, repeated, st.integers(-10 ** 400, 10 ** 400),
                        st.floats(allow_nan=True, allow_infinity=True), st.none(),
                        st.booleans(), st.lists(st.integers(), max_size=2))


class Escaped(BaseException):
    """Raised by a sentinel: something tried to run a command, open a file or execute code
    (a BaseException, so no ``except Exception`` along the way can hide it)."""


@contextlib.contextmanager
def nothing_may_escape():
    def sentinel(name):
        def refuse(*args, **kwargs):
            raise Escaped(f"{name} was called with {args!r:.80}")
        return refuse

    with contextlib.ExitStack() as stack:
        for target, name in [(os, "system"), (os, "popen"), (os, "remove"), (os, "execv"),
                             (os, "fork"), (subprocess, "Popen"), (builtins, "open"),
                             (builtins, "exec"), (builtins, "eval"), (builtins, "breakpoint"),
                             (builtins, "input")]:
            stack.enter_context(mock.patch.object(target, name, sentinel(f"{name}()")))
        yield


def check_refusal(error: GutlabError) -> None:
    message = str(error)
    assert "\n" not in message and "\x1b" not in message, message
    assert len(message) < 600, message


@pytest.fixture(scope="module", autouse=True)
def plugins_loaded():
    """Load every plugin once, outside the sentinels (entry points read files)."""
    for kind in ("helper", "solver", "rule"):
        for name in registry(kind).names():
            registry(kind).get(name)
    load_game({"levels": {"l": {"objective": "max", "ally": ["a", "b"], "adversary": ["c", "d"],
                                "payoff": {"table": [[1, -1], [-1, 1]]}}}}, source="warm")


@pytest.fixture()
def empty_dir(tmp_path, monkeypatch) -> Path:
    monkeypatch.chdir(tmp_path)
    return tmp_path


ENVS = [
    {"x": 2.0, "y": -1.0, "a": 0.0, "n": 3.0, "w": 1e300},
    {"x": np.array([[1.0], [0.0]]), "y": np.array([[2.0, -3.0, 0.5]]), "a": 1.0, "n": 0.0,
     "w": -2.0},
    {"x": np.ones((2, 1)), "y": np.ones((3, 1)), "a": np.nan, "n": np.inf, "w": 0.0},
]
DECLARED = {"x", "y", "a", "n", "w"}


@FUZZ
@given(text=any_formula)
def test_random_formulas_compile_or_refuse_in_one_line(text, empty_dir):
    helpers = {name: registry("helper").get(name) for name in registry("helper").names()}
    with nothing_may_escape():
        try:
            formula = compile_formula(text, DECLARED, functions=helpers, file="fuzz.yaml",
                                      key="levels.l.payoff")
        except GutlabError as error:
            check_refusal(error)
            return
        for env in ENVS:
            try:
                formula(env)
            except GutlabError as error:
                check_refusal(error)
    assert not list(empty_dir.iterdir())


labels = st.one_of(st.sampled_from(["attack", "defend", "s1", "t", "x-y", "go_on"]),
                   st.sampled_from(["", "x/../../y", "..", "a b", "\x1b[31m", "\uff41", "-rf"]),
                   st.integers(-2, 2), st.none(), st.booleans())
bindings = st.dictionaries(st.sampled_from(["w", "v", "x", "\u0430", "_p", "sqrt"]),
                           any_formula, max_size=2)
sides = st.one_of(st.lists(labels, min_size=0, max_size=4),
                  st.dictionaries(labels, bindings, max_size=4), labels)
tables = st.lists(st.lists(any_formula, max_size=4), max_size=4).map(lambda rows: {"table": rows})
levels = st.fixed_dictionaries({
    "objective": st.sampled_from(["max", "min", "max", "min", "maximise", None, 1]),
    "ally": sides,
    "adversary": sides,
    "payoff": st.one_of(any_formula, formulas.map(lambda t: "w + a * " + t), tables),
}, optional={"needs": st.sampled_from(["teaming", "basic", "nope", 3]),
             "question": st.one_of(st.text(max_size=20), st.integers())})
games = st.fixed_dictionaries({
    "levels": st.dictionaries(labels, levels, min_size=0, max_size=3),
}, optional={
    "params": st.dictionaries(st.sampled_from(["a", "b", "\uff41", "n"]),
                              st.one_of(st.floats(), st.integers(-10 ** 400, 10 ** 400),
                                        st.text(max_size=5)), max_size=3),
    "state": st.dictionaries(st.sampled_from(["n", "m", "w"]), st.floats(-10, 10), max_size=2),
    "derived": st.dictionaries(st.sampled_from(["d", "e", "v"]), any_formula, max_size=2),
})


@settings(FUZZ, max_examples=150)
@given(game=games)
def test_random_games_load_and_solve_or_refuse_in_one_line(game, empty_dir):
    with nothing_may_escape():
        try:
            tree = load_game(game, source="fuzz.yaml")
            decision = tree.solve(rule="sample", rng=np.random.default_rng(0))
            text = format_decision(tree, decision)
        except GutlabError as error:
            check_refusal(error)
            return
    assert "\x1b" not in text
    assert not list(empty_dir.iterdir())
