"""gutlab fit: engagements, the design, the SE-weighted fit, agreement, resume, CLI errors."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from gutlab import fit
from gutlab.domain import Domain
from gutlab.errors import ConfigError
from gutlab.solve import SolutionCache
from gutlab.tree import load_game

TRUE_P, TRUE_Q, NOISE = 2.5, -1.0, 0.5
ALLY_U = {"low": 1.0, "high": 2.0}
ADVERSARY_W = {"plus": 1.0, "minus": -1.0}


def synthetic_game(**fit_section):
    """One 2x2 level whose payoff is p * x * u * w + q; the fit frees p and q."""
    section = {"params": {"p": [-10.0, 10.0], "q": [-10.0, 10.0]},
               "ranges": {"x": [0.5, 4.0]}, "states": 12, "samples": 8, "seed": 0,
               "steps": 1, "holdout": 0.25, **fit_section}
    return {
        "name": "synthetic", "params": {"p": 1.0, "q": 0.0}, "state": {"x": 1.0},
        "levels": {"only": {
            "objective": "max", "measure": "payoff",
            "ally": {"low": {"u": 1.0}, "high": {"u": 2.0}},
            "adversary": {"plus": {"w": 1.0}, "minus": {"w": -1.0}},
            "payoff": "p * x * u * w + q"}},
        "fit": section,
    }


class Interrupted(Exception):
    """Raised by the synthetic domain to stand for a killed fit."""


class SyntheticDomain(Domain):
    """The true payoff plus Gaussian noise; counts its engagements."""

    name = "synthetic"
    measures = {"payoff": "the true payoff plus noise"}

    def __init__(self, fail_after: int | None = None) -> None:
        self.calls = 0
        self.fail_after = fail_after

    def engage(self, scenario, state, ally_path, adversary_path, rng, steps, *, game):
        if self.fail_after is not None and self.calls >= self.fail_after:
            raise Interrupted
        self.calls += 1
        true = TRUE_P * state["x"] * ALLY_U[ally_path[0]] * ADVERSARY_W[adversary_path[0]]
        return {"payoff": true + TRUE_Q + NOISE * rng.standard_normal()}


def run_fit(tmp_path, domain, game=None, **kwargs):
    game = game or synthetic_game()
    tree = load_game(game, source="synthetic.yaml")
    return fit.run(tree, game, {}, domain, out=tmp_path, names={"game": "synthetic",
                                                                "scenario": "none"}, **kwargs)


def test_the_fit_recovers_the_coefficients_within_three_standard_errors(tmp_path):
    domain = SyntheticDomain()
    report = run_fit(tmp_path, domain)
    for name, true in (("p", TRUE_P), ("q", TRUE_Q)):
        found = report["params"][name]
        assert 0 < found["se"] < 0.5, found
        assert abs(found["fitted"] - true) <= 3 * found["se"], (name, found)
    assert report["levels"]["only"]["r2"] > 0.95
    assert domain.calls == 12 * 4 * 8  # states x cells x samples
    fitted = (tmp_path / "game" / "synthetic_fitted.yaml").read_text()
    assert fitted.startswith("# Fitted by `gutlab fit`")
    assert "name: synthetic_fitted" in fitted
    loaded = load_game(__import__("yaml").safe_load(fitted), source="fitted")
    assert loaded.params["p"] == pytest.approx(report["params"]["p"]["fitted"], rel=1e-6)
    for name in ("report.json", "report.md", "fit.png", "empirical.json"):
        assert (tmp_path / name).stat().st_size > 0
    empirical = json.loads((tmp_path / "empirical.json").read_text())
    assert len(empirical["states"]) == 12
    sub = empirical["states"][0]["subgames"][0]
    assert np.shape(sub["mean"]) == (2, 2) and np.shape(sub["se"]) == (2, 2)


def test_a_param_no_measured_cell_reads_gets_no_standard_error(tmp_path):
    game = synthetic_game(states=3, samples=2)
    game["params"]["unused"] = 1.0
    game["fit"]["params"]["unused"] = [0.0, 2.0]
    report = run_fit(tmp_path, SyntheticDomain(), game=game)
    assert report["params"]["unused"]["se"] is None
    assert report["params"]["p"]["se"] > 0
    assert "unused 1 -> 1 (se n/a)" in (tmp_path / "game" / "synthetic_fitted.yaml").read_text()


def test_a_rerun_never_overwrites_the_fitted_game(tmp_path):
    run_fit(tmp_path, SyntheticDomain(), game=synthetic_game(states=2, samples=2))
    with pytest.raises(Exception, match="never overwrites"):
        run_fit(tmp_path, SyntheticDomain(), game=synthetic_game(states=2, samples=2))


def test_an_interrupted_fit_resumes_without_recomputing_finished_samples(tmp_path):
    game = synthetic_game(states=4, samples=3)
    total = 4 * 4 * 3
    with pytest.raises(Interrupted):
        run_fit(tmp_path, SyntheticDomain(fail_after=20), game=game)
    finished = list((tmp_path / fit.SAMPLES_DIR).glob("*/result.json"))
    assert len(finished) == 20 // 3  # whole cells only; the interrupted one left no file
    again = SyntheticDomain()
    report = run_fit(tmp_path, again, game=game)
    assert again.calls == total - 3 * len(finished)
    # the report says how many engagements it read back rather than ran
    assert report["engagements"] == total
    assert report["engagements_stored"] == 3 * len(finished)
    page = (tmp_path / "report.md").read_text()
    assert f"({3 * len(finished)} of them read from samples/" in page


def test_a_folder_of_another_fit_is_refused(tmp_path):
    with pytest.raises(Interrupted):
        run_fit(tmp_path, SyntheticDomain(fail_after=10), game=synthetic_game(states=3))
    with pytest.raises(Exception, match="another fit .*states"):
        run_fit(tmp_path, SyntheticDomain(), game=synthetic_game(states=5))


def test_engagement_seeds_differ_by_state_cell_and_sample():
    cells = [fit.Cell(0, 0, 0, 0, (), ()), fit.Cell(1, 0, 0, 0, (), ()),
             fit.Cell(0, 0, 1, 0, (), ()), fit.Cell(0, 0, 0, 1, (), ())]
    draws = {float(fit.cell_seed(7, c, s).random()) for c in cells for s in (0, 1)}
    assert len(draws) == 8
    assert fit.cell_seed(7, cells[0], 0).random() == fit.cell_seed(7, cells[0], 0).random()


def test_ally_support_on_constructed_matrices():
    cache = SolutionCache("gambit")
    assert fit.ally_support(np.array([[3.0, 2.0], [1.0, 0.0]]), "max", cache) == {0}
    assert fit.ally_support(np.array([[3.0, 2.0], [1.0, 0.0]]), "min", cache) == {1}
    pennies = np.array([[1.0, -1.0], [-1.0, 1.0]])
    assert fit.ally_support(pennies, "max", cache) == {0, 1}


def test_agreement_counts_informative_sub_games_where_the_model_plays_an_equilibrium():
    tree = load_game(synthetic_game(), source="synthetic.yaml")
    params = {"p": 1.0, "q": 0.0}
    model = fit.level_matrix(tree, params, {"x": 2.0}, 0, ())  # [[2, -2], [4, -4]]: row 0

    def measured(matrix):
        return fit.Estimate(0, 0, (), {"x": 2.0}, np.asarray(matrix, dtype=float),
                            np.zeros((2, 2)), 1)

    same = measured(model)
    pennies = measured([[1.0, -1.0], [-1.0, 1.0]])  # row 0 pure guarantees 1 below the value
    assert fit.agreement(tree, params, [same], 0.1) == (1.0, 1)
    assert fit.agreement(tree, params, [pennies], 0.1) == (0.0, 1)
    assert fit.agreement(tree, params, [same, pennies], 0.1) == (0.5, 2)
    # a matrix whose rows the measurement cannot tell apart says nothing: a constant one
    # (nobody won anywhere), one where the other row is only weakly worse, and one whose
    # rows differ by less than the tolerance; any model would "agree" with them
    flat = [measured(np.zeros((2, 2))), measured([[0.0, 0.0], [0.33, 0.0]]),
            measured([[1.0, 1.0], [1.0, 0.95]])]
    assert fit.agreement(tree, params, flat, 0.1) == (None, 0)
    assert fit.agreement(tree, params, [*flat, pennies], 0.1) == (0.0, 1)
    # an equal strategy other than the solver's pick agrees: [[2, 2], [2, 0]] has row 0 as
    # its only equilibrium; [[2, -2], [2, -2]] (rows equal) is not informative
    assert fit.agreement(tree, params, [measured([[2.0, 2.0], [2.0, 0.0]])], 0.1) == (1.0, 1)
    assert fit.agreement(tree, params, [measured([[0.0, 2.0], [2.0, 2.0]])], 0.1) == (0.0, 1)


def test_ally_regret_is_zero_for_every_equilibrium_strategy():
    cache = SolutionCache("gambit")
    tied = np.array([[1.0, 1.0], [1.0, 1.0]])
    assert fit.ally_regret(tied, "max", np.array([1.0, 0.0]), cache) == 0.0
    assert fit.ally_regret(tied, "max", np.array([0.0, 1.0]), cache) == 0.0
    costs = np.array([[3.0, 2.0], [1.0, 0.0]])  # min: row 1 guarantees 1, row 0 3
    assert fit.ally_regret(costs, "min", np.array([0.0, 1.0]), cache) == 0.0
    assert fit.ally_regret(costs, "min", np.array([1.0, 0.0]), cache) == pytest.approx(2.0)


def test_the_se_floor_is_the_pooled_se_then_the_spread():
    def estimate(se, mean=0.0):
        return fit.Estimate(0, 0, (), {}, np.full((1, 2), mean), np.array([se]), 2)

    pooled = fit.floored_se([estimate([0.0, 0.2]), estimate([0.4, 0.6])], 0)
    assert pooled == pytest.approx(np.sqrt((0.04 + 0.16 + 0.36) / 4))
    zero = [estimate([0.0, 0.0]), estimate([0.0, 0.0], mean=2.0)]
    assert fit.floored_se(zero, 0) == pytest.approx(1.0)  # std of 0, 0, 2, 2


def test_design_states_are_seeded_whole_where_declared_and_inside_the_ranges():
    spec = fit.FitSpec({}, {"n": (1, 8), "e": (20.0, 100.0)}, ("n",), states=40, seed=5)
    states = fit.design_states(spec)
    assert states == fit.design_states(spec)
    assert len(states) == 40
    ns = [s["n"] for s in states]
    assert all(float(n).is_integer() and 1 <= n <= 8 for n in ns)
    assert set(ns) == set(range(1, 9))  # a Latin hypercube covers every whole value
    assert all(20 <= s["e"] <= 100 for s in states)
    grid = fit.design_states(fit.FitSpec({}, {"n": (1, 8), "e": (20.0, 100.0)}, ("n",),
                                         design="grid", states=9))
    assert len(grid) == 9 and {s["e"] for s in grid} == {20.0, 60.0, 100.0}


@pytest.mark.parametrize(("section", "key", "text"), [
    ({"bogus": 1}, "fit.bogus", "unknown key"),
    ({"params": [["p", 0, 1]]}, "fit.params", "expected a mapping"),
    ({"params": {"nope": [0, 1]}}, "fit.params.nope", "not a param"),
    ({"params": {"p": [2, 1]}}, "fit.params.p", "low <= high"),
    ({"params": {"p": [2, 3]}}, "fit.params.p", "outside the bounds"),
    ({"ranges": {"y": [0, 1]}}, "fit.ranges.y", "not a state variable"),
    ({"integer": ["p"]}, "fit.integer", "has no range"),
    ({"states": 0}, "fit.states", "whole number"),
    ({"samples": 2.5}, "fit.samples", "whole number"),
    ({"holdout": 1}, "fit.holdout", "share"),
    ({"design": "sobol"}, "fit.design", "unknown design"),
])
def test_a_bad_fit_section_is_one_line_naming_its_key(section, key, text):
    game = synthetic_game()
    game["fit"] = {**game["fit"], **section}
    with pytest.raises(ConfigError, match=text) as caught:
        load_game(game, source="g.yaml")
    assert caught.value.key == key and "\n" not in str(caught.value)


def test_a_bad_measure_is_refused_at_load():
    game = synthetic_game()
    game["levels"]["only"]["measure"] = ["won"]
    with pytest.raises(ConfigError, match="measure"):
        load_game(game, source="g.yaml")


def test_a_measure_the_domain_lacks_is_one_line(tmp_path):
    game = synthetic_game()
    game["levels"]["only"]["measure"] = "paypff"
    with pytest.raises(ConfigError, match="measures no 'paypff'.*payoff"):
        run_fit(tmp_path, SyntheticDomain(), game=game)


def test_a_domain_without_engagements_is_one_line(tmp_path):
    class Plain(Domain):
        name = "plain"

    with pytest.raises(ConfigError, match="domain 'plain' offers no engagements"):
        run_fit(tmp_path, Plain())


def test_an_explore_engagement_runs_the_world_with_fixed_strategies():
    from gutlab.explore.decide import load_named_game
    from gutlab.explore.domain import ExploreDomain
    from gutlab.explore.scenario import compose_file
    from gutlab.paths import config_file

    scenario = compose_file(config_file("scenario", "explore_25v25"))
    tree = load_named_game("explore")
    state = {"n": 3, "m": 2, "e_e": 60.0, "e_a": 90.0}
    domain = ExploreDomain()
    measured = domain.engage(scenario, state, ("attack", "nearest", "one"),
                             ("attack", "nearest", "independent"),
                             np.random.default_rng(0), 60, game=tree)
    assert set(ExploreDomain.measures) <= set(measured)
    assert measured["won"] in (0.0, 1.0) and 1 <= measured["steps"] <= 60
    assert measured["energy_cost"] > 0  # the explorers moved and fought
    assert "who.nearest.ax" in measured  # the observed bindings, measured at the start
    again = domain.engage(scenario, state, ("attack", "nearest", "one"),
                          ("attack", "nearest", "independent"),
                          np.random.default_rng(0), 60, game=tree)
    assert again == measured
    with pytest.raises(ConfigError, match="cannot play adversary strategy 'charge'"):
        domain.engage(scenario, state, ("attack", "nearest", "one"),
                      ("charge", "nearest", "independent"), np.random.default_rng(0), 5,
                      game=tree)
    with pytest.raises(ConfigError, match="whole number n"):
        domain.engage(scenario, {**state, "n": 2.5}, ("attack", "nearest", "one"),
                      ("attack", "nearest", "independent"), np.random.default_rng(0), 5,
                      game=tree)


def gutlab(*args, cwd):
    return subprocess.run([sys.executable, "-m", "gutlab", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=120)


@pytest.mark.parametrize(("args", "text"), [
    (("fit.states=abc",), "fit.states: expected a whole number"),
    (("fit.bogus=1",), "fit.bogus: unknown key"),
    (("fit.states",), "needs a value"),
    (("game=explore_code",), "the game has no fit: section"),
    (("scenario=robotarium_1v1", "game=explore"), "domain does not play 'n'"),
])
def test_cli_errors_are_one_line_and_exit_2(tmp_path, args, text):
    result = gutlab("fit", *args, f"fit.out={tmp_path / 'out'}", cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and text in lines[0], result.stderr


def test_a_robotarium_engagement_plays_the_fixed_modes_from_the_state():
    import yaml

    from gutlab.paths import config_file
    from gutlab.robotarium.domain import RobotariumDomain
    from gutlab.tree import load_game_file

    scenario = yaml.safe_load(config_file("scenario", "robotarium_1v1").read_text())
    scenario.pop("defaults")
    tree = load_game_file(config_file("game", "robotarium_single"))
    domain = RobotariumDomain()
    state = {"n": 1, "m": 1, "e_e": 50.0, "hp_e": 40.0, "hp_a": 150.0}
    measured = domain.engage(scenario, state, ("attack", "change_speed"),
                             ("attack", "follow"), np.random.default_rng(0), 40, game=tree)
    assert set(RobotariumDomain.measures) <= set(measured)
    assert measured["steps"] == 40 and measured["won_percent"] == 100 * measured["won"]
    assert measured["hp_kept"] + measured["hp_cost"] == pytest.approx(40.0)  # from hp_e
    with pytest.raises(ConfigError, match="scenario's 1 aliens, the state says m=2"):
        domain.engage(scenario, {**state, "m": 2}, ("attack", "change_speed"),
                      ("attack", "follow"), np.random.default_rng(0), 5, game=tree)
    with pytest.raises(ConfigError, match="cannot play adversary strategy 'charge'"):
        domain.engage(scenario, state, ("attack", "change_speed"), ("attack", "charge"),
                      np.random.default_rng(0), 5, game=tree)


def test_fitted_params_that_break_the_default_state_are_refused_before_writing(tmp_path):
    import yaml

    game = synthetic_game()
    game["levels"]["only"]["payoff"] = "u * w * x / p + q"
    tree = load_game(game, source="synthetic.yaml")
    mapping = fit.fitted_mapping(game, "synthetic", {"p": 0.0, "q": 0.0}, ["p", "q"])
    with pytest.raises(Exception, match="unsolvable at its default state"):
        fit.check_fitted(yaml.safe_dump(mapping), mapping, tree, tmp_path / "f.yaml")
    fine = fit.fitted_mapping(game, "synthetic", {"p": 2.0, "q": 0.0}, ["p", "q"])
    fit.check_fitted(yaml.safe_dump(fine), fine, tree, tmp_path / "f.yaml")
    with pytest.raises(Exception, match="interpolation|\\$\\{"):
        bad = {**fine, "description": "${oc.env:HOME}"}
        fit.check_fitted(yaml.safe_dump(bad), bad, tree, tmp_path / "f.yaml")


def test_a_folder_with_files_but_no_fit_is_refused_and_left_untouched(tmp_path):
    (tmp_path / "report.md").write_text("precious\n")
    with pytest.raises(Exception, match="holds files but no fit"):
        run_fit(tmp_path, SyntheticDomain(), game=synthetic_game(states=2, samples=2))
    assert (tmp_path / "report.md").read_text() == "precious\n"


def test_stored_samples_of_another_state_are_not_reused(tmp_path):
    game = synthetic_game(states=3, samples=2)
    run_fit(tmp_path / "a", SyntheticDomain(), game=game)
    moved = 0
    for path in (tmp_path / "a" / fit.SAMPLES_DIR).glob("*/result.json"):
        data = json.loads(path.read_text())
        data["state"]["x"] += 0.125  # as if measured at another design state
        path.write_text(json.dumps(data))
        moved += 1
    (tmp_path / "a" / "game" / "synthetic_fitted.yaml").unlink()
    again = SyntheticDomain()
    run_fit(tmp_path / "a", again, game=game)
    assert moved > 0 and again.calls == 3 * 4 * 2  # every cell measured again


def test_a_grid_over_many_ranges_is_refused_before_it_is_built():
    spec = fit.FitSpec({}, {f"v{i}": (0.0, 1.0) for i in range(30)}, (), design="grid",
                       states=1)
    with pytest.raises(ConfigError, match="limit"):
        fit.design_states(spec)


def test_a_game_with_draws_fits_at_the_draws_means(tmp_path):
    game = synthetic_game(states=6, samples=4)
    game["draws"] = {"k": {"normal": [1.0, 0.1]}}
    game["levels"]["only"]["payoff"] = "p * x * u * w * k + q"
    report = run_fit(tmp_path, SyntheticDomain(), game=game)
    assert abs(report["params"]["p"]["fitted"] - TRUE_P) <= 3 * report["params"]["p"]["se"]


def test_integer_ranges_need_whole_bounds():
    with pytest.raises(ConfigError, match="whole bounds"):
        load_game(synthetic_game(ranges={"x": [0.5, 4.0]}, integer=["x"]),
                  source="synthetic.yaml")


@pytest.mark.parametrize(("ranges", "text"), [
    ({"v": [1.0, 50.0]}, "does not play 'v'"),
    ({"e_e": [150.0, 400.0]}, "outside what the world can play"),
])
def test_a_range_the_engagement_cannot_play_is_refused_before_any_runs(tmp_path, ranges, text):
    """Explore's engagement plays n, m and the energies up to full; anything else would be
    measured at the scenario's own value (or clamped) while the model reads the design's."""
    import yaml

    from gutlab.explore.domain import ExploreDomain
    from gutlab.explore.scenario import compose_file
    from gutlab.paths import config_file

    game = yaml.safe_load(config_file("game", "explore").read_text())
    game["fit"]["ranges"] = {**game["fit"]["ranges"], **ranges}
    tree = load_game(game, source="explore.yaml")
    scenario = compose_file(config_file("scenario", "explore_25v25"))
    with pytest.raises(ConfigError, match=text):
        fit.run(tree, game, scenario, ExploreDomain(), out=tmp_path / "fit",
                names={"game": "explore", "scenario": "explore_25v25"})
    assert not (tmp_path / "fit").exists()


def test_a_command_line_override_is_blamed_on_the_command_line_not_the_game_file():
    tree = load_game(synthetic_game(), source="synthetic.yaml")
    with pytest.raises(ConfigError) as caught:
        fit.apply_overrides(tree.fit, {"states": "abc"}, command_line=True)
    assert caught.value.file is None and caught.value.key == "fit.states"
    assert "command line" in str(caught.value) and "synthetic.yaml" not in str(caught.value)
    with pytest.raises(ConfigError) as in_file:
        load_game(synthetic_game(states="abc"), source="synthetic.yaml")
    assert in_file.value.file == "synthetic.yaml" and "command line" not in str(in_file.value)


def test_a_cli_override_error_names_the_command_line(tmp_path):
    result = gutlab("fit", "fit.states=abc", f"fit.out={tmp_path / 'out'}", cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    line = result.stderr.strip()
    assert "fit.states" in line and "command line" in line, line
    assert "explore.yaml" not in line, line


def four_ranges(**section):
    game = synthetic_game(**section)
    game["state"] = {"x": 1.0, "y": 1.0, "z": 1.0, "w2": 1.0}
    game["levels"]["only"]["payoff"] = "p * x * u * w + q + 0 * (y + z + w2)"
    game["fit"]["ranges"] = {"x": [0.5, 4.0], "y": [0, 1], "z": [0, 1], "w2": [0, 1]}
    return game


def test_a_grid_that_cannot_give_the_states_asked_is_refused_with_the_nearest_counts():
    with pytest.raises(ConfigError, match=r"16 or 81") as caught:
        load_game(four_ranges(design="grid", states=24), source="g.yaml")
    assert caught.value.key == "fit.states" and caught.value.file == "g.yaml"
    assert "\n" not in str(caught.value)
    tree = load_game(four_ranges(design="grid", states=16), source="g.yaml")
    assert len(fit.design_states(tree.fit)) == 16
    with pytest.raises(ConfigError, match=r"16 or 81.*command line|command line.*16 or 81"):
        fit.apply_overrides(tree.fit, {"states": 24}, command_line=True)
    lhs = load_game(four_ranges(states=24), source="g.yaml")  # a Latin hypercube: any count
    with pytest.raises(ConfigError, match="16 or 81"):
        fit.apply_overrides(lhs.fit, {"design": "grid"}, command_line=True)
    assert len(fit.design_states(lhs.fit)) == 24


def test_a_grid_over_a_whole_number_range_with_fewer_values_than_points_is_refused():
    spec = fit.FitSpec({}, {"n": (1, 2), "e": (0.0, 1.0)}, ("n",), design="grid", states=16)
    with pytest.raises(ConfigError, match="2 whole values"):
        fit.design_states(spec)


def test_a_draw_that_is_nan_at_some_seeds_cannot_stop_a_fit(tmp_path):
    """log(k) with k ~ normal(1, 2) is NaN at a third of the seeds; the fit solves at the
    draws' means (log 1 = 0), so it finishes, and recovers the true coefficients."""
    game = synthetic_game(states=6, samples=4)
    game["draws"] = {"k": {"normal": [1.0, 2.0]}}
    game["levels"]["only"]["payoff"] = "p * x * u * w + q + log(k)"
    report = run_fit(tmp_path, SyntheticDomain(), game=game)
    assert abs(report["params"]["p"]["fitted"] - TRUE_P) <= 3 * report["params"]["p"]["se"]


TRUE_A = 1.5


def cell_game(**fit_section):
    """Level 1: the adversary plays 'tails' (k = 1) where x < 2, 'heads' (k = 0) above; level
    2 (branch: cell) reads the parent's adversary binding k, so its sub-game depends on the
    whole cell, and both levels are measured."""
    section = {"params": {"a": [0.0, 10.0], "p": [-10.0, 10.0], "q": [-10.0, 10.0]},
               "ranges": {"x": [0.5, 4.0]}, "states": 10, "samples": 6, "seed": 0,
               "steps": 1, "holdout": 0.2, **fit_section}
    return {
        "name": "cells", "params": {"a": 1.0, "p": 1.0, "q": 0.0}, "state": {"x": 1.0},
        "levels": {
            "first": {"objective": "max", "measure": "top",
                      "ally": {"h": {"f": 0.0}, "t": {"f": 1.0}},
                      "adversary": {"heads": {"k": 0.0}, "tails": {"k": 1.0}},
                      "payoff": "a * (k * (x - 2) + f)"},
            "second": {"objective": "max", "branch": "cell", "measure": "payoff",
                       "ally": {"up": {"u": 1.0}, "down": {"u": 0.0}},
                       "adversary": {"left": {"v": 0.0}, "right": {"v": 1.0}},
                       "payoff": "p * (2 * k - 1) * (2 * u - 1) * x + q * v"}},
        "fit": section,
    }


class CellDomain(Domain):
    """The cell game's true payoffs plus noise, read from the strategies each side plays."""

    name = "cells"
    measures = {"top": "level 1's payoff", "payoff": "level 2's payoff"}

    def __init__(self) -> None:
        self.played = []

    def engage(self, scenario, state, ally_path, adversary_path, rng, steps, *, game):
        self.played.append((tuple(ally_path), tuple(adversary_path), state["x"]))
        f, k = float(ally_path[0] == "t"), float(adversary_path[0] == "tails")
        u, v = float(ally_path[1] == "up"), float(adversary_path[1] == "right")
        top = TRUE_A * (k * (state["x"] - 2) + f)
        payoff = TRUE_P * (2 * k - 1) * (2 * u - 1) * state["x"] + TRUE_Q * v
        return {"top": top + NOISE * rng.standard_normal(),
                "payoff": payoff + NOISE * rng.standard_normal()}


def test_a_level_below_a_cell_level_is_fitted_under_its_parent_cell(tmp_path):
    game = cell_game()
    tree = load_game(game, source="cells.yaml")
    domain = CellDomain()
    report = fit.run(tree, game, {}, domain, out=tmp_path, names={"game": "cells",
                                                                  "scenario": "none"})
    for name, true in (("a", TRUE_A), ("p", TRUE_P), ("q", TRUE_Q)):
        found = report["params"][name]
        assert abs(found["fitted"] - true) <= 3 * found["se"], (name, found)
    # level 2 is measured under the decided cell (t dominates; the column follows x)
    empirical = json.loads((tmp_path / "empirical.json").read_text())
    paths = {(s["path"][0], state["state"]["x"] < 2) for state in empirical["states"]
             for s in state["subgames"] if s["level"] == "second"}
    assert paths == {("t.vs.tails", True), ("t.vs.heads", False)}
    assert report["levels"]["second"]["r2"] > 0.9
    # under a level-1 cell, level 2 is played as the source game's sub-game of that cell
    below = {(a[0], b[0], a[1]) for a, b, _ in domain.played}
    assert ("h", "tails", "up") in below and ("h", "heads", "down") in below


def test_the_fit_names_parent_cells_as_the_tree_does():
    from gutlab.tree import CELL_SEPARATOR

    assert fit.CELL_SEPARATOR == CELL_SEPARATOR
