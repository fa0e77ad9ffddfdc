"""Pursuit episodes: rows per brief §8, the speed ratio's one effect, seeds, bad scenarios,
and the preset's table and box-plot figures through gutlab's generic declarations."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from gutlab_pursuit.domain import PursuitDomain
from gutlab_pursuit.scenario import scenario_config

from gutlab import tables as tb
from gutlab.domain import Episode
from gutlab.errors import ConfigError
from gutlab.figures import build_figures
from gutlab.tree import load_game_file

CONF = Path(__file__).resolve().parent.parent / "gutlab_pursuit" / "conf"
SCENARIO = yaml.safe_load((CONF / "scenario" / "pursuit_3v1.yaml").read_text())
del SCENARIO["defaults"]
GAME = load_game_file(CONF / "game" / "pursuit.yaml")
METHODS = {name: {"name": name, "profile": "pursuit"} for name in
           ("pursuit_gut", "pursuit_cb", "pursuit_pp")}
ROW_KEYS = ("outcome", "captured", "steps", "capture_time_s", "pursuer_energy_cost_mean",
            "pursuer_energy_cost_sum", "pursuer_distance_m", "evader_distance_m",
            "final_distances_m", "strategy_share", "switches", "errors")


def scenario(**changes) -> dict:
    mapping = copy.deepcopy(SCENARIO)
    mapping.update(changes)
    return mapping


def run(method: str, seed: int, steps: int = 200, **changes) -> dict:
    domain = PursuitDomain()
    rng = np.random.default_rng(seed)
    world = domain.make_world(scenario(max_steps=steps, **changes), METHODS[method],
                              game=GAME, rng=rng)
    return Episode(domain, world, rng=rng).run()


def test_same_seed_gives_identical_rows_and_another_seed_does_not():
    first, again = run("pursuit_gut", 3), run("pursuit_gut", 3)
    assert json.dumps(first, sort_keys=True) == json.dumps(again, sort_keys=True)
    assert first != run("pursuit_gut", 4)


@pytest.mark.parametrize("method", sorted(METHODS))
def test_a_short_episode_row_has_the_brief_metrics_and_no_robotarium_error(method):
    row = run(method, 0, steps=150)
    assert set(ROW_KEYS) <= set(row)
    assert row["errors"] == {"boundary": 0, "collision": 0, "actuator": 0}
    assert row["outcome"] == "timeout" and row["capture_time_s"] is None  # 150 steps: early
    assert row["pursuer_energy_cost_sum"] == pytest.approx(
        10 * sum(row["pursuer_distance_m"]), abs=1e-4)
    assert sum(row["strategy_share"].values()) == pytest.approx(1.0)


def test_one_full_gut_episode_captures_without_errors():
    row = run("pursuit_gut", 0, steps=5000)
    assert row["captured"] and row["outcome"] == "win"
    assert row["capture_time_s"] == pytest.approx(row["steps"] * 0.033)
    assert max(row["final_distances_m"]) <= 0.33
    assert not any(row["errors"].values())


def test_the_speed_ratio_changes_only_the_pursuers_speed_limit():
    slow = scenario_config(scenario(speed_ratio=1.05), source="s.yaml")
    fast = scenario_config(scenario(speed_ratio=1.5), source="s.yaml")
    differ = {k for k in slow.__dataclass_fields__ if getattr(slow, k) != getattr(fast, k)}
    assert differ == {"speed_ratio"}
    assert fast.pursuer_speed == pytest.approx(0.15) and fast.evader_speed == 0.1
    domain = PursuitDomain()
    for sc_map, limit in ((scenario(speed_ratio=1.05), 0.105), (scenario(speed_ratio=1.5), 0.15)):
        world = domain.make_world(sc_map, METHODS["pursuit_pp"], game=None,
                                  rng=np.random.default_rng(0))
        u = world.commands(world.points())
        np.testing.assert_allclose(np.hypot(*u[:, 1:]), limit)  # PP at full speed, far away
        assert np.hypot(*u[:, 0]) == pytest.approx(0.1)


@pytest.mark.parametrize(("changes", "key", "message"), [
    ({"speed_ratio": "fast"}, "speed_ratio", "expected a number"),
    ({"speed_ratio": 3.0}, "speed_ratio", "not above 0.0 up to 2.0"),
    ({"max_steps": 0}, "max_steps", "whole number"),
    ({"capture": {"rule": "most"}}, "capture.rule", "unknown capture rule"),
    ({"capture": {"treshold": 0.3}}, "capture.treshold", "did you mean 'threshold'"),
    ({"pursuers": {"start": [[5.0, 0.0, 0.0]]}}, "pursuers.start[0]", "outside the arena"),
    ({"pursuers": {"start": [[0, 0, 0]] * 8}}, "pursuers.start", "1 to 7 poses"),
    ({"evader": {"start": [0, 0, 0], "waypoint_box": [1, -1, 0, 1]}}, "evader.waypoint_box",
     "minimum is above"),
    ({"speeed_ratio": 1.0}, "speeed_ratio", "unknown key"),
])
def test_a_bad_scenario_is_one_config_error(changes, key, message):
    with pytest.raises(ConfigError, match=message) as error:
        PursuitDomain().check(scenario(**changes), METHODS["pursuit_cb"], game=None,
                              scenario_file="pursuit_3v1.yaml")
    assert error.value.key == key and "pursuit_3v1.yaml" in str(error.value)


def test_a_game_without_the_domain_actions_is_refused():
    from gutlab.tree import load_game

    mapping = yaml.safe_load((CONF / "game" / "pursuit.yaml").read_text())
    del mapping["levels"]["approach"]["ally"]["cb"]["action"]
    game = load_game(mapping, source="pursuit.yaml")
    with pytest.raises(ConfigError, match="needs action approach") as error:
        PursuitDomain().check(SCENARIO, METHODS["pursuit_gut"], game=game)
    assert error.value.key == "levels.approach.ally.cb.action"


# -- the preset's outputs: gutlab's generic summary aggregates, row blocks and box panels ----

def synthetic_rows() -> list[dict]:
    rng = np.random.default_rng(2)
    rows = []
    for rho in (1.05, 1.5):
        for method in METHODS:
            for seed in range(10):
                captured = seed != 9 or method != "pursuit_cb"
                rows.append({"experiment": "pursuit_3v1", "scenario": "pursuit_3v1",
                             "method": method, "seed": seed, "speed_ratio": rho,
                             "outcome": "win" if captured else "timeout",
                             "captured": captured,
                             "capture_time_s": float(rng.uniform(5, 30)) if captured else None,
                             "pursuer_energy_cost_mean": float(rng.uniform(10, 20))})
    return rows


def presets():
    return tb.load_presets([CONF])


def test_the_table_holds_the_briefs_statistics_in_the_briefs_row_order():
    rows = synthetic_rows()
    table = tb.build_tables(rows, trials=10, presets=presets(),
                            experiments=["pursuit_3v1"])["pursuit_3v1"]
    order = [(r["speed_ratio"], r["method"]) for r in table.records]
    assert order == [(rho, m) for rho in ("1.05", "1.5")
                     for m in ("pursuit_cb", "pursuit_pp", "pursuit_gut")]
    for record in table.records:
        cell = [r for r in rows if str(r["speed_ratio"]) == record["speed_ratio"]
                and r["method"] == record["method"]]
        energy = np.array([r["pursuer_energy_cost_mean"] for r in cell])
        times = np.array([r["capture_time_s"] for r in cell if r["captured"]])
        assert record["capture_rate"] == pytest.approx(len(times) / len(cell))
        for prefix, values in (("energy", energy), ("time", times)):
            assert record[f"{prefix}_n"] == len(values)
            assert record[f"{prefix}_mean"] == pytest.approx(values.mean())
            assert record[f"{prefix}_std"] == pytest.approx(values.std(ddof=1))
            assert record[f"{prefix}_min"] == values.min()
            assert record[f"{prefix}_max"] == values.max()
            for name, q in (("q1", 25), ("median", 50), ("q3", 75)):
                assert record[f"{prefix}_{name}"] == pytest.approx(np.percentile(values, q))
    assert "| *rho = 1.05:1* |" in table.to_markdown()
    header = table.to_csv().splitlines()[0]
    assert header.startswith("speed_ratio,method,method_label,trials,capture_rate,energy_n")


def test_the_two_box_plot_figures_are_drawn():
    figures = build_figures(synthetic_rows(), trials=10, presets=presets(),
                            experiments=["pursuit_3v1"])
    assert set(figures) == {"pursuit_3v1_energy.png", "pursuit_3v1_time.png"}
    axes = figures["pursuit_3v1_time.png"].axes[0]
    assert "2 of 60 rows skipped" in axes.get_xlabel()  # CB's timeouts have no time
    assert axes.get_legend_handles_labels()[1] == ["CB", "PP", "GUT"]


@pytest.mark.parametrize(("old", "new", "message"), [
    ("aggregate: quantile, q: 0.25,", "aggregate: mean, q: 0.25,", "q goes with aggregate"),
    ("aggregate: quantile, q: 0.25,", "aggregate: quantile, q: 25,", "not a number from 0"),
    ("{label: energy cost, kind: box,", "{label: energy cost, kind: violin,",
     "unknown panel kind"),
    ("{label: energy cost, kind: box,", "{label: energy cost, kind: box, per_win: true,",
     "not a ratio per win"),
    ("where: {speed_ratio: 1.5},", "where: {seed: 1},", "same keys"),
])
def test_bad_output_declarations_are_one_line(tmp_path, old, new, message):
    text = (CONF / "experiment" / "pursuit_3v1.yaml").read_text()
    assert old in text
    (tmp_path / "experiment").mkdir()
    (tmp_path / "experiment" / "pursuit_3v1.yaml").write_text(text.replace(old, new, 1))
    with pytest.raises(ConfigError, match=message):
        tb.load_presets([tmp_path])


def test_the_code_speed_mode_multiplies_the_unicycle_commands_instead():
    domain = PursuitDomain()
    world = domain.make_world(scenario(speed_ratio_mode="unicycle_multiplier", speed_ratio=1.5),
                              METHODS["pursuit_pp"], game=None, rng=np.random.default_rng(0))
    np.testing.assert_allclose(np.hypot(*world.commands(world.points())[:, 1:]), 0.1)
    before = world.poses.copy()
    world.step()
    moved = np.hypot(*(world.poses[:2] - before[:2]))
    assert moved[1:].min() > 1.2 * moved[0]  # faster than the evader although limited alike
    with pytest.raises(ConfigError, match="unknown mode"):
        domain.check(scenario(speed_ratio_mode="wheels"), METHODS["pursuit_pp"], game=None)
