"""The Explore domain's action vocabulary: what a chosen strategy makes a group of explorers do.

A game's strategies say what they do under ``action:`` (see :data:`ALLY_ACTIONS`); the tree
engine keeps those values and never reads them. This module checks them against a loaded tree
(:func:`check_game`), measures what the target scores pick (:func:`measure`: the per-strategy
values of the level's ``observe`` bindings) and turns a chosen path into a
:class:`~gutlab.explore.types.GroupOrder` (:func:`order_from_path`).

A *target score* is a formula over the features of each candidate opponent
(:data:`FEATURES`); the candidate with the lowest score is engaged. The strategies of a side
pick in declared order and take distinct opponents where there are enough (an earlier strategy
keeps its best; ties go to the lowest id). The paper's rules are ``distance`` (nearest),
``energy`` (lowest energy) and ``-energy`` (highest energy).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from gutlab.errors import ConfigError, did_you_mean
from gutlab.explore.formations import LAYOUTS
from gutlab.explore.types import POSTURES, GroupOrder
from gutlab.formula import Formula, check_finite, compile_formula

ALLY_ACTIONS = {
    "mode": "attack (close in on the target in triangles) or defend (advance toward the "
            "treasure in the defend layout)",
    "formation": f"the sub-groups' layout, one of {', '.join(LAYOUTS)} (default: the "
                 "scenario's for the mode)",
    "spacing": "the layout's spacing (default: the scenario's for the mode)",
    "advance": "defend only: the fraction of the explorers' speed the formation advances at "
               "(default: formations.defend_advance)",
    "target": "a score formula over the candidate aliens' features; the lowest is engaged",
    "groups": "how many energy-balanced sub-groups the group splits into (a whole number)",
}
"""What an ally (explorer) strategy's ``action`` may set, with what it means."""
ADVERSARY_ACTIONS = {
    "target": "a score formula over the candidate explorers' features: the explorer the "
              "aliens' strategy goes for (fills the level's observed adversary bindings)",
}
"""What an adversary (alien) strategy's ``action`` may set in the explorers' tree. A GUT alien
runs the tree with the sides swapped and reads the ally actions ``mode`` and ``target``."""
FEATURES = {
    "distance": "an alien's distance to the deciding group's centroid; an explorer's distance "
                "to the nearest perceived alien",
    "energy": "energy, percent (estimated by the information model for aliens)",
    "hp": "HP, percent",
    "attack_cost": "energy per attack, percent (estimated for aliens)",
    "x": "position relative to the deciding group's centroid",
    "y": "position relative to the deciding group's centroid",
}
"""Per-candidate features a target score reads, and that a level's ``observe`` can name."""
OBSERVABLES = {
    "n": "explorers deciding together", "m": "aliens they perceive",
    "e_e": "mean explorer energy", "e_a": "mean perceived alien energy (estimated)",
    "phi_e": "explorer area", "phi_a": "alien area",
    "f": "explorer energy per attack", "q": "mean alien energy per attack (estimated)",
    "v": "explorer speed",
}
"""The state variables the Explore domain fills at a decision (a game declares those it reads)."""
DEFAULT_MODE = "attack"
"""[gutlab] The mode of a path with no ``mode`` action (a tree without a posture level): a
tree that picks a target and no posture engages it."""
DEFAULT_TARGET = "distance"
"""[gutlab] The target score of a path with no ``target`` action: the nearest alien."""
MAX_GROUPS = 100
"""Most sub-groups a strategy may ask for (the paper: 3); a group splits into at most one
sub-group per member anyway."""
MAX_SPACING = 1e4
"""Largest layout spacing or advance fraction accepted (the arena is 1000 units wide)."""
ENERGY_FLOOR = 1e-3
"""Energies are floored here: the tree divides by mean energies, and a side drained to zero
may still be in view for a step before the world removes it."""


@dataclass(frozen=True)
class Scores:
    """One side's target scores at one level: which strategies pick, with which formula."""

    level: str
    strategies: tuple[str, ...]
    formulas: tuple[Formula, ...]
    observed: Mapping[str, str]  # binding -> feature, for this side's observed bindings


@dataclass(frozen=True)
class GameActions:
    """A checked tree's actions, compiled once: what :func:`measure` and
    :func:`order_from_path` read at every decision."""

    ally_scores: Scores | None
    adversary_scores: Scores | None
    ally: Mapping[tuple[str, str], Mapping[str, Any]]  # (level, strategy) -> actions
    default_target: Formula


def _score(text: Any, *, file: str | None, key: str) -> Formula:
    if isinstance(text, bool) or not isinstance(text, str | int | float):
        raise ConfigError(f"a target score is a formula over {', '.join(FEATURES)}, got "
                          f"{text!r}", file=file, key=key, suggestion="for example: distance")
    return compile_formula(str(text), set(FEATURES), functions={}, file=file, key=key)


def _number(value: Any, *, file: str | None, key: str, whole: bool = False,
            lo: float = 0.0, hi: float = MAX_SPACING, closed: bool = False) -> None:
    ok = not isinstance(value, bool) and isinstance(value, int | float)
    if ok and whole:
        ok = float(value).is_integer()
    closed = closed or whole
    if not ok or not (lo <= float(value) <= hi if closed else lo < float(value) <= hi):
        what = "a whole number" if whole else "a number"
        raise ConfigError(f"expected {what} in {'[' if closed else '('}{lo:g}, {hi:g}], got "
                          f"{value!r}", file=file, key=key)


def _check_action(name: str, value: Any, mode: str | None, *, file: str | None,
                  key: str) -> None:
    if name == "mode" and value not in POSTURES:
        raise ConfigError(f"unknown mode {value!r}", file=file, key=key,
                          suggestion=did_you_mean(str(value), POSTURES)
                          or f"one of {', '.join(POSTURES)}")
    if name == "formation" and value not in LAYOUTS:
        raise ConfigError(f"unknown formation {value!r}", file=file, key=key,
                          suggestion=did_you_mean(str(value), LAYOUTS)
                          or f"one of {', '.join(LAYOUTS)}")
    if name == "spacing":
        _number(value, file=file, key=key)
    if name == "advance":
        _number(value, file=file, key=key, closed=True)
        if mode != "defend":
            raise ConfigError("advance applies to the defend mode only", file=file, key=key,
                              suggestion="add mode: defend, or drop advance")
    if name == "groups":
        _number(value, file=file, key=key, whole=True, lo=1, hi=MAX_GROUPS)


def check_game(tree: Any) -> GameActions:
    """Refuse, at load, a tree the Explore domain cannot execute; compile its actions.

    Every action must be in the vocabulary (:data:`ALLY_ACTIONS`, :data:`ADVERSARY_ACTIONS`)
    with a usable value; at most one level per side picks targets, and there every strategy
    does; an observed binding names a :data:`FEATURES` entry on a side that picks targets;
    every declared state variable must be one the domain observes (:data:`OBSERVABLES`).
    """
    file = getattr(tree, "source", None)
    unobserved = sorted(set(tree.state) - set(OBSERVABLES))
    if unobserved:
        raise ConfigError(f"state variable {unobserved[0]!r} is not observed by the Explore "
                          f"domain", file=file, key=f"state.{unobserved[0]}",
                          suggestion=f"observed: {', '.join(OBSERVABLES)}; per-strategy "
                          f"values of a target come from a level's observe: "
                          f"{', '.join(FEATURES)}")
    scores: dict[str, Scores | None] = {"ally": None, "adversary": None}
    ally: dict[tuple[str, str], Mapping[str, Any]] = {}
    for level in tree.levels:
        for side_name, side, vocabulary in (("ally", level.ally, ALLY_ACTIONS),
                                            ("adversary", level.adversary, ADVERSARY_ACTIONS)):
            base = f"levels.{level.name}.{side_name}"
            targets = []
            for strategy, actions in zip(side.strategies, side.actions or
                                         ({},) * len(side.strategies), strict=True):
                key = f"{base}.{strategy}.action"
                for name, value in actions.items():
                    if name not in vocabulary:
                        raise ConfigError(f"unknown {side_name} action {name!r}", file=file,
                                          key=f"{key}.{name}",
                                          suggestion=did_you_mean(name, vocabulary)
                                          or f"actions: {', '.join(vocabulary)}")
                    _check_action(name, value, actions.get("mode", DEFAULT_MODE), file=file,
                                  key=f"{key}.{name}")
                if "target" in actions:
                    targets.append(_score(actions["target"], file=file, key=f"{key}.target"))
                if side_name == "ally":
                    ally[(level.name, strategy)] = actions
            observed = {b: f for b, f in level.observe.items() if b in side.bindings}
            for binding, feature in observed.items():
                if feature not in FEATURES:
                    raise ConfigError(f"unknown feature {feature!r}", file=file,
                                      key=f"levels.{level.name}.observe.{binding}",
                                      suggestion=did_you_mean(feature, FEATURES)
                                      or f"one of {', '.join(FEATURES)}")
            if not targets:
                if observed:
                    binding = next(iter(observed))
                    raise ConfigError(f"binding {binding!r} is observed, but no {side_name} "
                                      f"strategy of the level picks a target", file=file,
                                      key=f"levels.{level.name}.observe.{binding}",
                                      suggestion="give every strategy an action target, or "
                                      "drop the observe entry")
                continue
            if len(targets) != len(side.strategies):
                lacking = next(s for s, a in zip(side.strategies, side.actions, strict=True)
                               if "target" not in a)
                raise ConfigError(f"strategy {lacking!r} picks no target while others of the "
                                  f"level do", file=file, key=f"{base}.{lacking}.action",
                                  suggestion="give every strategy of the level a target")
            if scores[side_name] is not None:
                raise ConfigError(f"two levels pick {side_name} targets "
                                  f"({scores[side_name].level} and {level.name})", file=file,
                                  key=f"{base}", suggestion="pick targets at one level")
            scores[side_name] = Scores(level.name, side.strategies, tuple(targets), observed)
    default = compile_formula(DEFAULT_TARGET, set(FEATURES), functions={}, file=None,
                              key="target")
    return GameActions(scores["ally"], scores["adversary"], ally, default)


# -- measuring ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Side:
    """The candidates of one side at an encounter: features per candidate, and their ids."""

    ids: np.ndarray  # (k,) agent ids
    features: Mapping[str, np.ndarray]  # feature -> (k,)


def candidates(ids: np.ndarray, pos: np.ndarray, energy: np.ndarray, hp: np.ndarray,
               attack_cost: np.ndarray, distance: np.ndarray, centroid: np.ndarray) -> Side:
    """A side's candidates with their :data:`FEATURES` (energies floored)."""
    rel = np.asarray(pos, dtype=float).reshape(-1, 2) - centroid
    return Side(np.asarray(ids, dtype=int), {
        "distance": np.asarray(distance, dtype=float),
        "energy": np.maximum(np.asarray(energy, dtype=float), ENERGY_FLOOR),
        "hp": np.asarray(hp, dtype=float),
        "attack_cost": np.asarray(attack_cost, dtype=float),
        "x": rel[:, 0], "y": rel[:, 1],
    })


def pick(scores: Scores | None, side: Side, *, file: str | None = None) -> dict[str, int]:
    """The candidate index each strategy's score picks: distinct in declared order where there
    are enough candidates, else a strategy falls back to its own best; ties to the lowest."""
    if scores is None:
        return {}
    chosen: dict[str, int] = {}
    taken: list[int] = []
    k = len(side.ids)
    for strategy, formula in zip(scores.strategies, scores.formulas, strict=True):
        value = np.broadcast_to(np.asarray(formula(side.features), dtype=float), (k,))
        check_finite(value, file=file, key=formula.key)
        order = np.argsort(value, kind="stable")
        free = order[~np.isin(order, taken)]
        best = int(free[0] if free.size else order[0])
        taken.append(best)
        chosen[strategy] = best
    return chosen


def observed_state(scores: Scores | None, picked: Mapping[str, int], side: Side
                   ) -> dict[str, float]:
    """The observed bindings' values for the tree: ``level.strategy.binding`` keys."""
    if scores is None:
        return {}
    return {f"{scores.level}.{strategy}.{binding}": float(side.features[feature][index])
            for strategy, index in picked.items()
            for binding, feature in scores.observed.items()}


def base_state(n: int, m: int, own_energy: np.ndarray, opp_energy: np.ndarray, *,
               own_radius: float, opp_radius: float, own_unit_cost: float,
               opp_unit_cost: np.ndarray, speed: float) -> dict[str, float]:
    """The :data:`OBSERVABLES` of one encounter, seen from the deciding side."""
    return {
        "n": float(n),
        "m": float(m),
        "e_e": float(np.maximum(own_energy, ENERGY_FLOOR).mean()),
        "e_a": float(np.maximum(opp_energy, ENERGY_FLOOR).mean()),
        "phi_e": math.pi * own_radius ** 2,
        "phi_a": math.pi * opp_radius ** 2,
        "f": float(own_unit_cost),
        "q": float(np.asarray(opp_unit_cost, dtype=float).mean()),
        "v": float(speed),
    }


def path_actions(actions: GameActions, levels: Sequence[str], path: Sequence[str]
                 ) -> dict[str, Any]:
    """The ally actions along a chosen path, merged (a deeper level's value wins)."""
    merged: dict[str, Any] = {}
    for level, strategy in zip(levels, path, strict=True):
        merged.update(actions.ally.get((level, strategy), {}))
    return merged


def engaged(actions: GameActions, chosen: Mapping[str, Any], levels: Sequence[str],
            path: Sequence[str], picked: Mapping[str, int], opponents: Side) -> list[int]:
    """The opponent ids the path engages, ranked: its target strategy's pick first, then the
    other candidates by the same score (the targets of further sub-groups, see
    :func:`order_from_path`). Without a target level, the default score's ranking."""
    scores = actions.ally_scores
    formula, first = actions.default_target, None
    if scores is not None and scores.level in levels:
        strategy = path[list(levels).index(scores.level)]
        formula = scores.formulas[scores.strategies.index(strategy)]
        first = picked[strategy]
    value = np.broadcast_to(np.asarray(formula(opponents.features), dtype=float),
                            (len(opponents.ids),))
    ranked = [int(i) for i in np.argsort(value, kind="stable")]
    if first is not None:
        ranked.remove(first)
        ranked.insert(0, first)
    return [int(opponents.ids[i]) for i in ranked]


def order_from_path(members: tuple[int, ...], targets: Sequence[int], chosen: Mapping[str, Any],
                    decision: object | None = None) -> GroupOrder:
    """The group order for a path's merged actions and its ranked engaged aliens.

    With ``groups: k``, sub-group j (0-based) engages the j-th ranked alien, cycling when
    fewer aliens are perceived than groups: a split can engage several aliens at once."""
    groups = int(chosen.get("groups", 1))
    return GroupOrder(members, str(chosen.get("mode", DEFAULT_MODE)), int(targets[0]),
                      groups, decision, also=tuple(int(t) for t in targets[1:groups]),
                      formation=chosen.get("formation"),
                      spacing=None if chosen.get("spacing") is None else float(chosen["spacing"]),
                      advance=None if chosen.get("advance") is None else float(chosen["advance"]))
