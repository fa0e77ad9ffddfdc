"""A game's draws (random coefficients drawn per solve) and the failures they can cause.

A normal draw is unbounded, so a payoff the load checks at the draws' means (finite there)
can still be NaN at some seed mid-run. ``gutlab fit`` and ``gutlab atlas`` solve at the
means only, never at a seed's draw, so they cannot meet it (tested in test_fit/test_atlas);
a run can, and must then say which draw did it.
"""

from __future__ import annotations

import numpy as np
import pytest

from gutlab.errors import ConfigError
from gutlab.tree import load_game


def log_draw_game():
    """log(k) with k ~ normal(1, 0.5): finite at the mean, NaN for about 2% of the draws."""
    return load_game({
        "name": "drawn", "draws": {"k": {"normal": [1.0, 0.5]}, "j": {"uniform": [0.0, 1.0]}},
        "state": {"x": 1.0},
        "levels": {"only": {"objective": "max", "ally": {"a": {"u": 1.0}, "b": {"u": 2.0}},
                            "adversary": {"p": {"w": 1.0}, "q": {"w": -1.0}},
                            "payoff": "u * w * log(k) + j + log(x)"}},
    }, source="drawn.yaml")


def first_failure(tree, state):
    for seed in range(2000):
        try:
            tree.solve(state, rng=np.random.default_rng(seed))
        except ConfigError as error:
            return error
    pytest.fail("no seed made the payoff NaN")


def test_a_draw_that_makes_a_payoff_nan_mid_run_is_named_in_one_line():
    error = first_failure(log_draw_game(), {"x": 1.0})
    assert error.file == "drawn.yaml" and error.key == "levels.only.payoff"
    text = str(error)
    assert "draws.k" in text and "k=-" in text and "\n" not in text, text
    assert "draws.j" not in text, text  # j is fine at any of its values


def test_a_state_that_is_not_finite_at_the_means_is_not_blamed_on_a_draw():
    with pytest.raises(ConfigError, match="levels.only.payoff") as caught:
        log_draw_game().solve({"x": -1.0}, rng=np.random.default_rng(0))
    assert "draws." not in str(caught.value)
