"""The knob audit (gutlab issue 9): every numeric key of every scenario and method file does
something.

For each int/float key a file writes itself (a scenario file's own body; ``explore_base``'s
keys through ``explore_base`` itself), one seeded episode is played with the key perturbed and
one without, through the code path of ``gutlab run``: the Hydra-composed mappings, the game
loaded from the composed config, the domain's ``run`` from the registry. The rows must differ.
The perturbation is method-neutral: x2 (0 becomes 1) unless :data:`VALUES` gives another
value inside the key's valid range; :data:`EPISODES` points a key at an episode that reaches
the states it acts in. :data:`EXEMPT` lists the keys that cannot change a row, with the reason.
"""

from __future__ import annotations

import copy
import functools
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from gutlab.tree import load_game

CONF = Path(__file__).resolve().parents[1] / "conf"
SEED = 0
AUDIT_METHOD = {"explore": "gut_fc", "robotarium": "gut"}
"""The method a scenario key is audited with, unless :data:`EPISODES` says otherwise."""
AUDIT_SCENARIO = {"explore": "explore_25v25", "robotarium": "robotarium_1v2"}
"""The scenario a method key is audited in, unless :data:`EPISODES` says otherwise."""

VALUES: dict[tuple[str, str], Any] = {
    # the default episode ends well before the limit: a limit it reaches
    ("explore_base", "max_steps"): 100,
    ("robotarium_1v1", "max_steps"): 200,
    ("robotarium_1v2", "max_steps"): 200,
    ("robotarium_4v3", "max_steps"): 200,
    # x2 moves a wall out of everyone's way, x0.5 puts the treasure outside: a wall that the
    # aliens' spawn box (up to x 650, y 700) is clipped to
    ("explore_base", "arena.width"): 600,
    ("explore_base", "arena.height"): 650,
    # below the perception radius (15): partial communication then links fewer explorers
    ("explore_base", "explorers.communication"): 10,
    # HP thresholds and levels the fights of one episode reach
    ("explore_base", "explorers.retreat_hp"): 99.5,
    ("explore_base", "explorers.hp"): 11,
    ("explore_base", "aliens.retreat_hp"): 99.5,
    ("explore_base", "aliens.hp"): 11,
    ("explore_base", "formations.lead"): 3,
    ("explore_base", "physics.iterations"): 1,
    # speeds and limits: x2 is above the 0.15 m/s velocity limit, which clips it back
    ("robotarium_1v1", "velocity_limit"): 0.12,
    ("robotarium_1v2", "velocity_limit"): 0.12,
    ("robotarium_4v3", "velocity_limit"): 0.12,
    ("robotarium_1v1", "explorers.speed"): 0.1,
    ("robotarium_1v2", "explorers.speed"): 0.1,
    ("robotarium_4v3", "aliens.speed"): 0.1,
    ("robotarium_1v1", "explorers.speed_boost"): 0.5,
    ("robotarium_1v2", "explorers.speed_boost"): 0.5,
    # inside the valid range (diamond_pace <= 1, the 4v3 start triangle inside the walls)
    ("robotarium_4v3", "explorers.diamond_pace"): 0.5,
    ("robotarium_4v3", "explorers.formation_spacing"): 0.35,
    ("robotarium_4v3", "explorers.count"): 3,
    # levels the decisions and the fights of one episode feel
    ("robotarium_1v1", "aliens.energy"): 1,
    ("robotarium_1v2", "aliens.energy"): 1,
    ("robotarium_4v3", "aliens.energy"): 1,
    ("robotarium_1v1", "aliens.hp"): 1,
    ("robotarium_1v2", "aliens.hp"): 1,
    ("robotarium_4v3", "aliens.hp"): 1,
    ("robotarium_1v1", "aliens.move_cost"): 100,
    ("robotarium_1v2", "aliens.move_cost"): 100,
    ("robotarium_4v3", "aliens.move_cost"): 100,
    ("robotarium_1v2", "goal_radius"): 2.5,
    ("robotarium_1v2", "aliens.follow_factor"): 0.5,
    ("gut_nc", "replan_every"): 100,
    ("gut_pc", "replan_every"): 5,
    ("random", "c1"): 0.0,
    ("random", "c2"): 10.0,
}
SHORT = {"max_steps": 300}
"""Long episodes (qmix_pc's fights last over 800 steps) are cut here: the audit runs in CI."""
EPISODES: dict[tuple[str, str], dict[str, Any]] = {
    # how a key is reached: "scenario" / "method" (the files to audit with), "seed", and
    # "set" (dotted overrides of the scenario in both episodes)
    ("explore_base", "explorers.communication"): {"method": "gut_pc"},
    ("explore_base", "explorers.flee_factor"): {"set": {"explorers.retreat_hp": 99.5}},
    ("explore_base", "aliens.flee_factor"): {"set": {"aliens.retreat_hp": 99.5}},
    ("explore_base", "formations.attack_spacing"): {"method": "qmix_pc", "set": SHORT},
    ("explore_base", "formations.attack_standoff"): {"method": "qmix_pc", "set": SHORT},
    ("explore_base", "navigation.clearance"): {"scenario": "explore_obstacles", "set": SHORT},
    ("explore_base", "navigation.replan_every"): {"scenario": "explore_obstacles", "set": SHORT},
    ("robotarium_1v1", "waypoint_period"): {"method": "random"},
    ("robotarium_1v2", "waypoint_period"): {"method": "random"},
    ("robotarium_1v1", "explorers.avoid_gain"): {"method": "random"},
    ("robotarium_1v2", "explorers.avoid_gain"): {"method": "greedy"},
    ("robotarium_4v3", "explorers.avoid_gain"): {"method": "random"},
    ("qmix_pc", "replan_every"): {"set": SHORT},
    # the fitted GUT attacks wherever these scenarios take it (results/fit/explore/): the
    # defence formation and the treasure's rules are met by the brief's tree, which defends
    **{("explore_base", key): {"method": "gut_fc_brief"}
       for key in ("formations.defend_spacing", "formations.defend_advance",
                   "treasure.radius", "treasure.guard_radius")},
    # and on the fitted robotarium_single game GUT and greedy no longer attack in 1v2's
    # default episode: the random team does
    ("robotarium_1v2", "aliens.attacked_cost"): {"method": "random"},
    # an episode that ends still (qmix_pc seed 0 on 25v25: a stalemate at step 1475)
    ("explore_base", "stalemate_steps"): {"method": "qmix_pc"},
}
EXEMPT: dict[tuple[str, str], str] = {
    ("robotarium_1v1", "explorers.count"): "robotarium_single executes one explorer: any "
    "other count is refused at load (robotarium_4v3 audits the count)",
    ("robotarium_1v2", "explorers.count"): "robotarium_single executes one explorer: any "
    "other count is refused at load (robotarium_4v3 audits the count)",
    ("explore_base", "aliens.follow_distance"): "only aliens an alien policy plugin marks "
    "'follow' (dependent) keep it; no shipped policy does",
    **{("explore_base", key): "only orders with two or three sub-groups use it, and the "
       "shipped explore tree picks one group in every state these scenarios reach"
       for key in ("formations.group_offset", "formations.group_angle")},
    **{(name, key): "alien energy enters both Robotarium games only as t_a = gamma_a e_a and "
       "r_a = delta_a e_a, which scale every payoff of level 1 alike (no decision changes), "
       "and no row reports it"
       for name in ("robotarium_1v1", "robotarium_1v2", "robotarium_4v3")
       for key in ("aliens.energy", "aliens.move_cost")},
    **{(name, "aliens.hp"): "damage is a percent of the full HP, so an alien dies after the "
       "same number of hits whatever its full HP, the games read only hp_a / u_a, and no row "
       "reports alien HP" for name in ("robotarium_1v1", "robotarium_1v2")},
}


def _own_keys(data: Any, prefix: str = "") -> list[str]:
    """The dotted int/float keys of a mapping (lists and bools are not knobs of this audit)."""
    keys = []
    for key, value in data.items():
        if isinstance(value, dict):
            keys += _own_keys(value, f"{prefix}{key}.")
        elif isinstance(value, int | float) and not isinstance(value, bool):
            keys.append(prefix + str(key))
    return keys


def _yaml(group: str, name: str) -> dict[str, Any]:
    data = yaml.safe_load((CONF / group / f"{name}.yaml").read_text())
    data.pop("defaults", None)
    return data


def _profile(group: str, name: str) -> str:
    return _yaml(group, name).get("profile", "explore")


def _knobs() -> list[tuple[str, str, str]]:
    found = []
    for group in ("scenario", "method"):
        for path in sorted((CONF / group).glob("*.yaml")):
            found += [(group, path.stem, key) for key in _own_keys(_yaml(group, path.stem))]
    return found


KNOBS = _knobs()
AUDITED = [knob for knob in KNOBS if knob[1:] not in EXEMPT]


@functools.cache
def _composed(scenario: str, method: str) -> tuple[dict, dict, Any]:
    """Scenario and method mappings and the game, composed and loaded as ``gutlab run`` does."""
    with initialize_config_dir(config_dir=str(CONF), version_base=None):
        cfg = compose("config", overrides=[f"scenario={scenario}", f"method={method}"])
    game = load_game(OmegaConf.to_container(cfg.game, resolve=True), source="game",
                     solver=str(cfg.solver))
    return (OmegaConf.to_container(cfg.scenario, resolve=True),
            OmegaConf.to_container(cfg.method, resolve=True), game)


def _set(mapping: dict[str, Any], key: str, value: Any) -> None:
    *parents, last = key.split(".")
    for part in parents:
        mapping = mapping[part]
    mapping[last] = value


def _get(mapping: dict[str, Any], key: str) -> Any:
    for part in key.split("."):
        mapping = mapping[part]
    return mapping


def _row(scenario: dict, method: dict, game: Any) -> dict[str, Any]:
    from gutlab.domain import domain

    row = domain(str(scenario["profile"])).run(scenario, method, game=game,
                                               rng=np.random.default_rng(SEED))
    row.pop("timing", None)
    return row


@functools.cache
def _base_row(scenario: str, method: str, overrides: tuple) -> dict[str, Any]:
    """The unperturbed episode of an audit (shared by the keys audited in it)."""
    sc, me, game = (copy.deepcopy(x) for x in _composed(scenario, method))
    for key, value in overrides:
        _set(sc, key, value)
    return _row(sc, me, game)


def test_the_audit_sees_every_file():
    files = {(group, name) for group, name, _ in KNOBS}
    for group in ("scenario", "method"):
        for path in (CONF / group).glob("*.yaml"):
            if _own_keys(_yaml(group, path.stem)):
                assert (group, path.stem) in files
    listed = set(VALUES) | set(EPISODES) | set(EXEMPT)
    assert listed <= {(name, key) for _, name, key in KNOBS}, "a listed key no file has"


@pytest.mark.parametrize(("group", "name", "key"), AUDITED,
                         ids=[f"{name}:{key}" for _, name, key in AUDITED])
def test_knob_changes_the_episode(group, name, key):
    how = EPISODES.get((name, key), {})
    profile = _profile(group, name)
    if group == "scenario":
        scenario, method = how.get("scenario", name), how.get("method", AUDIT_METHOD[profile])
    else:
        scenario, method = how.get("scenario", AUDIT_SCENARIO[profile]), name
    sc, me, game = (copy.deepcopy(x) for x in _composed(scenario, method))
    for other, value in how.get("set", {}).items():
        _set(sc, other, value)
    target = sc if group == "scenario" else me
    before = _get(target, key)
    after = VALUES.get((name, key), before * 2 if before else type(before)(1))
    base = _base_row(scenario, method, tuple(sorted(how.get("set", {}).items())))
    _set(target, key, after)
    changed = _row(sc, me, game)
    assert changed != base, f"{name}.yaml {key}: {before} -> {after} changes no row field"
