"""New strategies and levels by YAML alone, from a ``--config-dir`` outside the package.

Each case copies ``conf/game/explore.yaml`` into a temporary config folder, edits it as a user
would (no Python), runs ``gutlab run`` on it and reads the row: the episode must run, and the
row's ``decision_mix`` (the executed paths of its tree decisions) must show the new strategy.
To make sure the new strategy is the one chosen, its payoff is made clearly best with a
``bonus`` binding, itself plain YAML.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
GAME = yaml.safe_load((ROOT / "conf" / "game" / "explore.yaml").read_text())
RUN = ["scenario=explore_25v25", "method=gut_fc", "seed=0", "scenario.max_steps=400"]


def _with_bonus(side: dict, winner: str, bonus: float) -> None:
    for name, bindings in side.items():
        bindings["bonus"] = bonus if name == winner else 0.0


def add_target_rule(game: dict) -> str:
    """(a) engage the alien with the highest HP."""
    who = game["levels"]["who"]
    who["ally"]["toughest"] = {"action": {"target": "-hp"}, "ax": 10.0, "ay": 0.0}
    _with_bonus(who["ally"], "toughest", -1e6)  # a cost level: the lowest cost wins
    who["payoff"] += " + bonus"
    return "toughest"


def add_four_groups(game: dict) -> str:
    """(b) split into four groups."""
    how = game["levels"]["how"]
    how["ally"]["four"] = {"k": 4, "action": {"groups": 4}}
    _with_bonus(how["ally"], "four", -1e6)
    how["payoff"] += " + bonus"
    return "four"


def add_posture(game: dict) -> str:
    """(c) a posture made of an existing formation with other multipliers."""
    what = game["levels"]["what"]
    what["ally"]["cautious"] = {"x_att": 0.5, "x_def": 1.5, "f_scale": 1.0,
                                "action": {"mode": "defend", "formation": "rows",
                                           "advance": 0.25}}
    _with_bonus(what["ally"], "cautious", 1e6)  # level 1 maximises a win probability
    what["payoff"] += " + bonus"
    return "cautious"


def drop_a_level(game: dict) -> str:
    """(d) no 'how many groups' level: every group stays one group."""
    del game["levels"]["how"]
    return ""


CASES = {"a": add_target_rule, "b": add_four_groups, "c": add_posture, "d": drop_a_level}


def run_game(tmp_path: Path, name: str, game: dict) -> dict:
    conf = tmp_path / "my_conf"
    (conf / "game").mkdir(parents=True, exist_ok=True)
    game = {**game, "name": name}
    (conf / "game" / f"{name}.yaml").write_text(yaml.safe_dump(game, sort_keys=False))
    out = tmp_path / "run"
    env = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    done = subprocess.run(
        [sys.executable, "-m", "gutlab", "run", "--config-dir", str(conf), f"game={name}",
         *RUN, f"hydra.run.dir={out}"], capture_output=True, text=True, env=env, cwd=tmp_path,
        timeout=300)
    assert done.returncode == 0, done.stderr
    return json.loads((out / "result.json").read_text())


@pytest.mark.parametrize("case", sorted(CASES))
def test_a_yaml_edit_adds_a_strategy_the_episode_executes(tmp_path, case):
    game = yaml.safe_load(yaml.safe_dump(GAME))  # a deep copy
    strategy = CASES[case](game)
    row = run_game(tmp_path, f"mine_{case}", game)
    paths = [path.split(">") for path in row["decision_mix"]]
    assert paths, row  # the team met aliens and solved its tree
    if case == "d":
        assert all(len(path) == 2 for path in paths)
    else:
        assert all(strategy in path for path in paths), row["decision_mix"]
