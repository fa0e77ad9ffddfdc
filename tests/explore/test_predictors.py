"""The information models of brief §7 (E2), re-computed here from the brief's formulas.

    linear:     E_uc = HP_uc·0.08 + ε                       E_el = 100 − HP_asc·0.03 + ε
    polynomial: E_uc = HP_uc²·0.0001 + HP_uc·0.03 + ε       E_el = 100 − HP_asc²·0.00001
                                                                   − HP_asc·0.0003 + ε
ε ~ N(0, 1) from the job's generator: one (2, k) draw, row 0 for E_uc, row 1 for E_el.
"""

from __future__ import annotations

import numpy as np
import pytest

from gutlab.explore import methods
from gutlab.explore.decide import check_tree, load_named_game, observe
from gutlab.explore.types import WorldView

HP_UC = np.array([0.05, 0.15, 2.0, 10.0])
HP_ASC = np.array([0.0, 40.0, 90.0, 100.0])


def view(hp_uc=HP_UC, hp_asc=HP_ASC) -> WorldView:
    m = len(hp_uc)
    return WorldView(
        step=0,
        explorer_pos=np.zeros((1, 2)),
        explorer_energy=np.full(1, 100.0),
        explorer_hp=np.full(1, 100.0),
        explorer_alive=np.ones(1, bool),
        alien_pos=np.column_stack([np.arange(1.0, m + 1), np.zeros(m)]),
        alien_energy=np.linspace(50, 80, m),
        alien_hp=np.full(m, 100.0),
        alien_alive=np.ones(m, bool),
        alien_unit_attack_cost=np.full(m, 0.03),
        alien_unit_hp_cost=np.asarray(hp_uc, float),
        alien_avg_hp_cost=np.asarray(hp_asc, float),
        explorer_radius=3.0,
        alien_radius=5.0,
        explorer_speed=10.0,
        explorer_unit_attack_cost=0.01,
        perception=15.0,
        communication=1000.0,
        treasure=np.array([0.0, 200.0]),
    )


ALL = np.arange(4)


def test_complete_information_is_the_true_state():
    est = methods.COMPLETE(view(), np.array([3, 1]), rng=None)
    assert est.aliens.tolist() == [3, 1]
    assert est.unit_attack_cost.tolist() == [0.03, 0.03]
    assert est.energy.tolist() == [80.0, 60.0]


def test_linear_model_against_the_brief_without_noise():
    uc, el = methods.LINEAR.estimate(HP_UC, HP_ASC, np.zeros((2, 4)))
    assert uc == pytest.approx([0.004, 0.012, 0.16, 0.8])
    assert el == pytest.approx([100.0, 98.8, 97.3, 97.0])


def test_polynomial_model_against_the_brief_without_noise():
    uc, el = methods.POLYNOMIAL.estimate(HP_UC, HP_ASC, np.zeros((2, 4)))
    # 0.05: 0.0025e-4 + 0.0015; 2: 4e-4 + 0.06; 10: 100e-4 + 0.3
    assert uc == pytest.approx([0.00000025 + 0.0015, 0.00000225 + 0.0045, 0.0604, 0.31])
    # 40: 100 - 0.016 - 0.012; 90: 100 - 0.081 - 0.027; 100: 100 - 0.1 - 0.03
    assert el == pytest.approx([100.0, 99.972, 99.892, 99.87])


@pytest.mark.parametrize("seed", [0, 7, 2024])
def test_noise_is_standard_normal_from_the_given_generator(seed):
    eps = np.random.default_rng(seed).standard_normal((2, 4))
    lin = methods.LINEAR(view(), ALL, rng=np.random.default_rng(seed))
    assert lin.unit_attack_cost == pytest.approx(HP_UC * 0.08 + eps[0])
    assert lin.energy == pytest.approx(100 - HP_ASC * 0.03 + eps[1])
    poly = methods.POLYNOMIAL(view(), ALL, rng=np.random.default_rng(seed))
    assert poly.unit_attack_cost == pytest.approx(HP_UC**2 * 0.0001 + HP_UC * 0.03 + eps[0])
    assert poly.energy == pytest.approx(100 - HP_ASC**2 * 0.00001 - HP_ASC * 0.0003 + eps[1])


def test_noise_statistics_over_many_aliens():
    k = 20_000
    big = view(np.full(k, 1.0), np.full(k, 50.0))
    est = methods.LINEAR(big, np.arange(k), rng=np.random.default_rng(5))
    for residual in (est.unit_attack_cost - 0.08, est.energy - 98.5):
        assert abs(residual.mean()) < 0.05 and abs(residual.std() - 1.0) < 0.05
    assert abs(np.corrcoef(est.unit_attack_cost, est.energy)[0, 1]) < 0.05  # independent draws


def test_incomplete_models_need_the_generator_and_select_aliens():
    with pytest.raises(ValueError, match="generator"):
        methods.LINEAR(view(), ALL, rng=None)
    est = methods.POLYNOMIAL(view(), np.array([2]), rng=np.random.default_rng(0))
    eps = np.random.default_rng(0).standard_normal((2, 1))
    assert est.unit_attack_cost == pytest.approx([0.0604 + eps[0, 0]])
    assert est.energy == pytest.approx([99.892 + eps[1, 0]])


def test_estimates_feed_the_game_state():
    w = view()
    est = methods.LINEAR(w, np.array([1, 2]), rng=np.random.default_rng(3))
    tree = load_named_game("explore")
    observation = observe(tree, check_tree(tree), (0,), w, (1, 2), est)
    assert observation.state["q"] == pytest.approx(est.unit_attack_cost.mean())
    assert observation.state["e_a"] == pytest.approx(est.energy.mean())
    lowest = 1 if est.energy[0] < est.energy[1] else 2
    assert observation.opponents.ids[observation.picked["lowest"]] == lowest
