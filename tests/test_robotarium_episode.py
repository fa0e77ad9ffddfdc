"""The Robotarium episode: every script would be accepted, rows are reproducible and well
formed, bad configs fail at load, decisions change the motion, and the renderer draws.

The safety claims are judged by the kinematics profile (itself checked against recorded
official trajectories); the bookkeeping by the brief's definitions (time = steps x 0.033 s,
costs = full level x N_e minus what remains).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from gutlab.domain import Episode
from gutlab.errors import ConfigError
from gutlab.robotarium.domain import RobotariumDomain
from gutlab.robotarium.episode import _Episode, _load_default_game
from gutlab.robotarium.kinematics import ROBOT_DIAMETER
from gutlab.robotarium.methods import MethodSpec, composite_strategies
from gutlab.robotarium.scenario import scenario_config, scenario_mapping

run = RobotariumDomain().run
render = RobotariumDomain().render
CONF = Path(__file__).resolve().parent.parent / "conf"
SCENARIOS = ("1v1", "1v2", "4v3")
METHODS = ("random", "greedy", "gut")
# 4v3 episodes run 1000-1400 steps at about 1 ms a step; the test caps them at 600 steps to
# stay fast (the full-length 10-seed check is run by hand: see the issue note)
CAP = {"1v1": None, "1v2": None, "4v3": 600}
KEYS = {"outcome", "steps", "time", "explorers_lost", "energy_cost", "hp_cost",
        "aliens_killed", "errors", "verdict", "decision_mix", "attack_share",
        "min_obstacle_distance"}


@pytest.fixture(scope="module")
def games():
    # the scenarios' own games (the fitted ones, conf/game/*_fitted.yaml) and their sources
    return {name: _load_default_game(name)
            for source in ("robotarium_single", "robotarium_multi")
            for name in (source, f"{source}_fitted")}


def _method(name: str) -> dict:
    return OmegaConf.to_container(OmegaConf.load(CONF / "method" / f"{name}.yaml"))


def _scenario(name: str, **overrides) -> dict:
    if CAP[name] is not None and "max_steps" not in overrides:
        overrides["max_steps"] = CAP[name]
    return scenario_mapping(name, **overrides)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name", SCENARIOS)
def test_ten_seeds_without_collision_or_boundary_errors(name, method, games) -> None:
    scenario = _scenario(name)
    game = games[scenario["game"]]
    n_e = scenario["explorers"]["count"]
    for seed in range(10):
        row = run(scenario, _method(method), game=game, rng=np.random.default_rng(seed))
        assert set(row) == KEYS
        assert row["errors"] == {"boundary": 0, "collision": 0, "actuator": 0}, (seed, row)
        assert row["verdict"] == "would run on the Robotarium"
        assert row["outcome"] in {"win", "loss", "timeout"}
        assert row["time"] == pytest.approx(row["steps"] * 0.033)
        assert 0 <= row["explorers_lost"] <= n_e
        assert 0 <= row["aliens_killed"] <= len(scenario["aliens"]["posts"])
        # 0.1 % of 100 per moving step and explorer
        assert 0 < row["energy_cost"] <= 0.1 * row["steps"] * n_e + 1e-9
        assert 0 <= row["hp_cost"] <= 100.0 * n_e
        if row["outcome"] == "loss":
            assert row["explorers_lost"] == (1 if n_e == 1 else n_e)
        if scenario["obstacles"]:
            # explorers never inside a region: the centre stays a robot radius away
            assert row["min_obstacle_distance"] > ROBOT_DIAMETER / 2, (seed, row)


def test_same_seed_same_row_and_seeds_matter(games) -> None:
    rows = {}
    for name in SCENARIOS:
        scenario = _scenario(name, max_steps=400)
        game = games[scenario["game"]]
        a = run(scenario, _method("gut"), game=game, rng=np.random.default_rng(3))
        b = run(scenario, _method("gut"), game=game, rng=np.random.default_rng(3))
        assert a == b
        rows[name] = (a, run(scenario, _method("gut"), game=game,
                             rng=np.random.default_rng(4)))
    assert any(first != second for first, second in rows.values())


def test_progress_is_reported_after_every_step(games) -> None:
    calls = []
    scenario = _scenario("4v3", max_steps=250)
    row = run(scenario, _method("greedy"), game=games["robotarium_multi"],
              rng=np.random.default_rng(0), progress=lambda s, t: calls.append((s, t)))
    assert calls == [(step, 250) for step in range(1, row["steps"] + 1)]


class _Fixed:
    """A test method that always answers the same composite strategy."""

    profile = "robotarium"
    needs_game = False
    defaults: dict = {}

    def __init__(self, strategy):
        self.strategy = strategy

    def choose(self, observed, strategies, *, game, params, rng):
        assert self.strategy in strategies
        return self.strategy


@pytest.mark.parametrize(("name", "steps"), [("1v1", 350), ("4v3", 600)])
def test_four_composite_strategies_give_four_trajectories(name, steps, games) -> None:
    sc = scenario_config(scenario_mapping(name, max_steps=steps))
    game = games[sc.game]
    paths = []
    for strategy in composite_strategies(game):
        spec = MethodSpec("fixed", _Fixed(strategy), {})
        episode = _Episode(sc, spec, game, np.random.default_rng(7), record=True)
        Episode(RobotariumDomain(), episode, rng=episode.rng).run()
        assert episode.decision_mix == {">".join(strategy): sum(episode.decision_mix.values())}
        paths.append(np.array(episode.record.poses)[:, :2, : sc.n_explorers])
    steps = min(len(p) for p in paths)
    for i in range(4):
        for j in range(i + 1, 4):
            gap = np.abs(paths[i][:steps] - paths[j][:steps]).max()
            assert gap > 0.05, (i, j, gap)


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        ({"sensign": 0.3}, "sensign"),
        ({"explorers.speeed": 0.2}, "explorers.speeed"),
        ({"aliens.hp": -1}, "aliens.hp"),
        ({"end": "sometimes"}, "end"),
        ({"treasure": [2.0, 0.0]}, "treasure"),
        ({"obstacles": [{"circle": {"center": [-1.3, 0.0], "radius": 0.2}}],
          "obstacle_clearance": 0.12}, "obstacles"),
        ({"obstacles": [{"blob": {}}]}, "obstacles[0]"),
        ({"obstacles": [{"circle": {"center": [0.0, 0.6], "radius": 0.1}}]},
         "obstacle_clearance"),
        # keys nothing would read are refused, not silently ignored
        ({"obstacle_clearance": 0.12}, "obstacle_clearance"),
        ({"explorers.diamond_pace": 0.75}, "explorers.diamond_pace"),
        ({"explorers.formation_spacing": 0.3}, "explorers.formation_spacing"),
    ],
)
def test_bad_scenarios_name_the_key(overrides, key, games) -> None:
    scenario = scenario_mapping("1v1", **overrides)
    with pytest.raises(ConfigError) as caught:
        run(scenario, _method("random"), game=games["robotarium_single"],
            rng=np.random.default_rng(0))
    assert caught.value.key == key
    assert key in str(caught.value)


def test_bad_methods_and_missing_game_are_config_errors(games) -> None:
    scenario = scenario_mapping("1v1")
    with pytest.raises(ConfigError, match="gready|greedy"):
        run(scenario, {"name": "gready"}, game=None, rng=np.random.default_rng(0))
    with pytest.raises(ConfigError) as caught:
        run(scenario, {"name": "random", "c3": 1.0}, game=None, rng=np.random.default_rng(0))
    assert caught.value.key == "c3"
    with pytest.raises(ConfigError, match="game"):
        run(scenario, _method("gut"), game=None, rng=np.random.default_rng(0))
    with pytest.raises(ConfigError, match="speed: pace with 1 explorer"):  # the team game on 1v1
        run(scenario, _method("gut"), game=games["robotarium_multi"],
            rng=np.random.default_rng(0))


def test_render_writes_png_and_gif(tmp_path, games) -> None:
    png, gif = tmp_path / "episode.png", tmp_path / "episode.gif"
    render(scenario_mapping("4v3", max_steps=120), _method("gut"),
           game=games["robotarium_multi"], rng=np.random.default_rng(0), png=str(png),
           gif=str(gif), frames=4)
    assert png.stat().st_size > 1000
    assert gif.stat().st_size > 1000
    assert gif.read_bytes()[:3] == b"GIF"
