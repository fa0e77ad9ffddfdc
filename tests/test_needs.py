"""The needs hierarchy of brief §1."""

from __future__ import annotations

import pytest

from gutlab.errors import GutlabError
from gutlab.needs import (
    NEED_LEVELS,
    Relation,
    agent_needs,
    classify,
    expected_need,
    team_needs,
    total_need,
)


def test_expected_need_is_the_probability_weighted_sum():
    assert expected_need([10.0, -4.0, 2.0], [0.5, 0.25, 0.25]) == pytest.approx(5 - 1 + 0.5)


def test_levels_are_ordered_bottom_up():
    assert NEED_LEVELS == ("safety", "basic", "capability", "teaming", "learning")


def test_agent_and_team_needs():
    a = agent_needs({"safety": ([1.0, 3.0], [0.5, 0.5]), "basic": ([4.0], [0.25])})
    b = agent_needs({"safety": ([2.0], [1.0]), "teaming": ([10.0], [0.3])})
    assert a == {"safety": 2.0, "basic": 1.0, "capability": 0.0, "teaming": 0.0,
                 "learning": 0.0}
    team = team_needs([a, b])
    assert team["safety"] == 4.0 and team["basic"] == 1.0 and team["teaming"] == 3.0
    assert total_need(team) == pytest.approx(8.0)


@pytest.mark.parametrize(("with_other", "without", "expected"), [
    (5.0, 3.0, Relation.ADVERSARY),   # its presence raises the needs
    (2.0, 3.0, Relation.FRIENDLY),
    (3.0, 3.0, Relation.NEUTRAL),
])
def test_classification(with_other, without, expected):
    assert classify(with_other, without) is expected


def test_bad_inputs():
    with pytest.raises(GutlabError, match="2 utilities but 1 probabilities"):
        expected_need([1, 2], [1])
    with pytest.raises(GutlabError, match=r"\[0, 1\]"):
        expected_need([1], [1.5])
    with pytest.raises(GutlabError, match="unknown needs level 'saftey'"):
        agent_needs({"saftey": ([1], [1])})
