"""Every bad game config fails at load with the file, the key path and a suggestion."""

from __future__ import annotations

import copy

import pytest

from gutlab.errors import ConfigError, GutlabError
from gutlab.tree import load_game

GOOD = {
    "name": "tiny",
    "params": {"a": 2.0},
    "state": {"n": 3},
    "derived": {"an": "a * n"},
    "levels": {
        "what": {"objective": "max", "needs": "teaming",
                 "ally": {"push": {"x": 1.0}, "hold": {"x": 2.0}},
                 "adversary": ["push", "hold"],
                 "payoff": {"table": [["an * x", "1"], ["0", "x"]]}},
        "how": {"objective": "min", "ally": {"one": {"y": 1}, "two": {"y": 2}},
                "adversary": ["up", "down"], "payoff": "x + n * y"},
    },
}


def edited(change) -> dict:
    config = copy.deepcopy(GOOD)
    change(config)
    return config


def message_of(config) -> str:
    with pytest.raises(ConfigError) as raised:
        load_game(config, source="conf/game/tiny.yaml")
    return str(raised.value)


def test_good_config_loads():
    assert [lv.name for lv in load_game(GOOD, source="tiny").levels] == ["what", "how"]


CASES = {
    "unknown top key": (
        lambda c: c.update(level={}),
        "conf/game/tiny.yaml: level: unknown key 'level' (did you mean 'levels'?)"),
    "unknown level key": (
        lambda c: c["levels"]["what"].update(payof="1"),
        "conf/game/tiny.yaml: levels.what.payof: unknown key 'payof' (did you mean 'payoff'?)"),
    "empty strategy set": (
        lambda c: c["levels"]["how"].update(adversary=[]),
        "conf/game/tiny.yaml: levels.how.adversary: the strategy set is empty "
        "(list at least one strategy)"),
    "unknown variable": (
        lambda c: c["levels"]["how"].update(payoff="xx + n * y"),
        "conf/game/tiny.yaml: levels.how.payoff: unknown variable 'xx' in 'xx + n * y' "
        "(did you mean 'x'?)"),
    "unknown variable in a table cell": (
        lambda c: c["levels"]["what"]["payoff"]["table"][1].__setitem__(0, "ann"),
        "conf/game/tiny.yaml: levels.what.payoff.table[1][0]: unknown variable 'ann'"),
    "child binding read by the parent": (
        lambda c: c["levels"]["what"]["payoff"]["table"][0].__setitem__(1, "y"),
        "levels.what.payoff.table[0][1]: unknown variable 'y'"),
    "bad objective": (
        lambda c: c["levels"]["what"].update(objective="maximise"),
        "conf/game/tiny.yaml: levels.what.objective: objective must be 'max' or 'min', "
        "got 'maximise'"),
    "unknown needs level": (
        lambda c: c["levels"]["what"].update(needs="teming"),
        "levels.what.needs: unknown needs level 'teming' (did you mean 'teaming'?)"),
    "missing payoff": (
        lambda c: c["levels"]["how"].pop("payoff"),
        "conf/game/tiny.yaml: levels.how.payoff: missing required key 'payoff'"),
    "no levels": (
        lambda c: c.update(levels={}),
        "conf/game/tiny.yaml: levels: the game has no levels"),
    "uneven bindings": (
        lambda c: c["levels"]["what"]["ally"].update(hold={"z": 1.0}),
        "levels.what.ally.hold: strategy 'hold' binds ['z'] but 'push' binds ['x']"),
    "table of the wrong shape": (
        lambda c: c["levels"]["what"]["payoff"].update(table=[["1", "2"]]),
        "levels.what.payoff.table: the table must be 2 rows (ally strategies) of 2 cells"),
    "param that is not a number": (
        lambda c: c["params"].update(a="2 * 3"),
        "conf/game/tiny.yaml: params.a: expected a number, got '2 * 3' "
        "(write expressions under 'derived')"),
    "name declared twice": (
        lambda c: c["state"].update(a=1.0),
        "conf/game/tiny.yaml: state.a: 'a' is declared twice (first at params.a)"),
    "built-in name as variable": (
        lambda c: c["params"].update(sqrt=1.0),
        "params.sqrt: 'sqrt' is the name of a built-in function or constant"),
    "infinite cell at the default state": (
        lambda c: c["levels"]["how"].update(payoff="x / (n - 3)"),
        "conf/game/tiny.yaml: levels.how.payoff: cell (ally 'one', adversary 'up') "
        "evaluates to inf"),
    "malicious formula": (
        lambda c: c["derived"].update(an="a.__class__"),
        "conf/game/tiny.yaml: derived.an: attribute access ('.__class__') is not allowed"),
    "level that is not a mapping": (
        lambda c: c["levels"].update(how="x"),
        "conf/game/tiny.yaml: levels.how: expected a level mapping, got str 'x'"),
}


@pytest.mark.parametrize("case", CASES, ids=list(CASES))
def test_bad_config_message(case):
    change, expected = CASES[case]
    assert expected in message_of(edited(change))


def test_unknown_solver_is_refused_at_load():
    with pytest.raises(GutlabError, match="unknown solver 'gambti'.*did you mean 'gambit'"):
        load_game(GOOD, source="tiny", solver="gambti")
