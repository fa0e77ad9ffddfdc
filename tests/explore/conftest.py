"""Shared helpers for the Explore world tests: small scenarios built by overriding the base."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from gutlab.explore.scenario import Scenario, load_scenario


def scenario(name: str = "explore_25v25", **overrides: Any) -> Scenario:
    """A shipped scenario with nested overrides, e.g. scenario(explorers={"count": 1}).

    One cost event per step unless asked otherwise, so counts read as steps in the tests.
    """
    overrides.setdefault("events_per_step", 1)
    return load_scenario(name, overrides)


def random_aliens(view, rng: np.random.Generator) -> list[tuple[str, int]]:
    """A test-only alien decider whose randomness comes only from the generator passed in."""
    modes = ("patrol", "attack", "defend", "follow", "flee")
    m = len(view.alien_pos)
    picks = rng.integers(0, len(modes), m)
    return [(modes[k], -1) for k in picks]


@pytest.fixture
def make_scenario():
    return scenario
