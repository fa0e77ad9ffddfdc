"""The Robotarium game trees: both levels' matrices recomputed by hand from the formulas
documented in conf/game/robotarium_{single,multi}.yaml, and the path GUT executes."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from gutlab.tree import load_game

GAMES = Path(__file__).resolve().parent.parent / "conf" / "game"
GAMMA_E, DELTA_E, GAMMA_A, DELTA_A = 0.0111, 0.0222, 0.0107, 0.0143
COEFFICIENTS = np.array([[1.3, 0.7], [0.6, 1.4]])  # [code] rows attack, defend


def _tree(name: str):
    path = GAMES / f"{name}.yaml"
    return load_game(OmegaConf.to_container(OmegaConf.load(path)), source=str(path))


def _level1(n, m, e_e, e_a) -> np.ndarray:
    own = np.array([GAMMA_E * e_e, DELTA_E * e_e])  # attack uses t, defend uses r
    other = np.array([GAMMA_A * e_a, DELTA_A * e_a])
    return 100.0 * COEFFICIENTS * (own[:, None] / other[None, :]) ** (m / n)


def _hp(n, m, hp_e, hp_a, k, v_f, sigma, v_a, s, u_e, u_a, dt=0.033, v_min=0.001) -> float:
    escape = s / (dt * max(v_f + sigma * v_a, v_min))
    steps = min(escape, hp_a / (k * u_a), hp_e / (m * u_e))
    return n * hp_e - u_e * m * k * steps


def test_single_game_matrices_by_hand() -> None:
    tree = _tree("robotarium_single")
    state = {"n": 1, "m": 2, "e_e": 80.0, "e_a": 140.0, "hp_e": 90.0, "hp_a": 120.0,
             "v": 0.15, "v_fast": 0.1575, "v_a": 0.09, "s": 0.6, "u_e": 0.3, "u_a": 0.45}
    decision = tree.solve(state)
    first = decision.subgames[0]
    np.testing.assert_allclose(first.matrix, _level1(1, 2, 80.0, 140.0), rtol=1e-12)
    speeds = {"change_speed": 0.1575, "change_direction": 2 / math.pi * 0.15}
    expected = np.array([[_hp(1, 2, 90.0, 120.0, 1, speeds[a], sigma, 0.09, 0.6, 0.3, 0.45)
                          for sigma in (-1, 1)] for a in ("change_speed", "change_direction")])
    for sub in decision.subgames[1:]:
        assert sub.ally == ("change_speed", "change_direction")
        assert sub.adversary == ("follow", "retreat")
        np.testing.assert_allclose(sub.matrix, expected, rtol=1e-12)
    # by hand: with m/n = 2 the level-1 game has a saddle point at (defend, attack)
    w = _level1(1, 2, 80.0, 140.0)
    assert w[1].min() == pytest.approx(w[:, 0].max())
    assert decision.choice["what"] == "defend"
    # change_speed opens the gap faster than a random heading, so it dominates
    assert decision.choice["how"] == "change_speed"
    assert decision.probability == pytest.approx(1.0)


def test_multi_game_matrices_by_hand() -> None:
    tree = _tree("robotarium_multi")
    state = {"n": 3, "m": 3, "e_e": 60.0, "e_a": 150.0, "hp_e": 70.0, "hp_a": 150.0,
             "v": 0.1, "v_diamond": 0.075, "v_a": 0.15, "s": 0.7, "u_e": 0.3, "u_a": 0.45}
    decision = tree.solve(state)
    np.testing.assert_allclose(decision.subgames[0].matrix, _level1(3, 3, 60.0, 150.0),
                               rtol=1e-12)
    shapes = {"triangle": (3.0, 0.1), "diamond": (2.0, 0.075)}  # k = n and (n + 1) / 2
    expected = np.array([[_hp(3, 3, 70.0, 150.0, k, v_f, sigma, 0.15, 0.7, 0.3, 0.45)
                          for sigma in (-1, 1)] for k, v_f in shapes.values()])
    assert len(decision.subgames) >= 2
    for sub in decision.subgames[1:]:
        assert sub.ally == ("triangle", "diamond")
        np.testing.assert_allclose(sub.matrix, expected, rtol=1e-12)
    assert (expected >= 0).all()  # the HP a team keeps is never negative


def test_level1_mixed_at_equal_numbers_and_map_takes_the_likelier_posture() -> None:
    tree = _tree("robotarium_single")
    decision = tree.solve({"m": 1})  # the 1v1 defaults
    w = _level1(1, 1, 100.0, 150.0)
    assert w.max(axis=1).min() != w.min(axis=0).max()
    assert w[0].min() < w[:, 1].max()  # no saddle point: the equilibrium is mixed
    first = decision.subgames[0].solution.ally
    # the explorer's mix equalises its payoff against both alien postures
    x = (w[1, 1] - w[1, 0]) / (w[0, 0] - w[1, 0] - w[0, 1] + w[1, 1])
    np.testing.assert_allclose(first, [x, 1 - x], atol=1e-9)
    assert decision.choice["what"] == ("attack" if x > 0.5 else "defend")
