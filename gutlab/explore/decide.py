"""The Explore decision layer: from what a group of explorers knows to its team order.

The world hands over a :class:`~gutlab.explore.types.WorldView`; this module decides *who*
decides together (the communication mode of brief §6 turned into groups of explorer ids),
*what each group knows* (the aliens its members perceive, estimated by an information model)
and turns that knowledge into the explore tree's state variables. A method plugin
(:mod:`gutlab.explore.methods`) then maps one group's knowledge to a
:class:`~gutlab.explore.types.GroupOrder`.

:class:`Planner` is what the world calls every step. As in the Unity scene (brief §5) a group
re-decides only when the set of aliens it perceives changes, and at most once every
``replan_every`` steps: in a melee the perceived sets change almost every step, and the throttle
bounds the number of tree solves. A new group (new members) decides at once, and switching to
or from patrol (nothing perceived) is never delayed, since patrol costs no solve.
:func:`decide` is the one-shot form without caching.

Everything here is Explore vocabulary on purpose: the engine (:mod:`gutlab.tree`) stays
domain-free and only sees a mapping of state variables.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from gutlab.errors import ConfigError, GutlabError, did_you_mean
from gutlab.explore.schedule import Schedule
from gutlab.explore.types import POSTURES, GroupOrder, WorldView
from gutlab.registry import registry

COMMUNICATIONS = ("none", "partial", "full")
"""Brief §6: none = each explorer alone, partial = sensing-graph components, full = one team."""
DECISIONS = ("gut", "greedy")
"""How a group turns its knowledge into an order: the GUT tree, or QMIX's greedy rule."""
TARGET_RULES = ("nearest", "lowest", "highest")
"""The level-2 strategies of the explore tree, in declared order (the order of picking)."""
GROUP_COUNTS = {"one": 1, "two": 2, "three": 3}
"""Level-3 strategy names and the number of sub-groups each means."""
METHOD_KEYS = ("name", "communication", "decision", "game", "rule", "replan_every")
"""The keys of a ``conf/method/*.yaml`` file."""
BASE_STATE = ("n", "m", "e_e", "e_a", "phi_e", "phi_a", "f", "q", "v")
STATE_KEYS = BASE_STATE + tuple(
    f"{prefix}_{rule}" for rule in TARGET_RULES
    for prefix in ("xa", "ya", "ea", "xe", "ye", "ee")
)
"""Every state variable :func:`game_state` fills; an explore tree must declare all of them."""
ENERGY_FLOOR = 1e-3
"""Energies are floored here: the tree divides by mean energies, and a side drained to zero
may still be in view for a step before the world removes it."""
PATROL_POSTURE = "defend"
"""The posture written on a patrol order (target -1): the non-aggressive one; the world reads
target -1 as 'patrol toward the treasure' whatever the posture says."""


# -- knowledge ------------------------------------------------------------------------------


@dataclass(frozen=True)
class AlienEstimates:
    """What a group believes about the aliens it sees; arrays aligned with ``aliens``.

    Produced by a predictor plugin (complete / linear / polynomial information, brief §7 E2)
    so that the same game state code serves complete and incomplete information.
    """

    aliens: np.ndarray  # (k,) alien ids
    unit_attack_cost: np.ndarray  # (k,) percent energy per attack
    energy: np.ndarray  # (k,) percent


class GameState(dict):
    """The explore tree's state variables, plus the agents behind each target rule.

    A plain ``dict`` (so :meth:`GameTree.solve` takes it as is) that also remembers which alien
    id each explorer rule picked (``targets``) and which explorer id each alien rule picked
    (``threats``): the level-2 choice names a rule, the order needs the id.
    """

    def __init__(self, values: Mapping[str, float], targets: Mapping[str, int],
                 threats: Mapping[str, int]) -> None:
        super().__init__(values)
        self.targets = dict(targets)
        self.threats = dict(threats)


def perceived(view: WorldView) -> np.ndarray:
    """(n, m) bool: explorer i senses alien j (both alive, within the perception radius)."""
    delta = view.explorer_pos[:, None, :] - view.alien_pos[None, :, :]
    close = np.einsum("ijk,ijk->ij", delta, delta) <= view.perception ** 2
    return close & view.explorer_alive[:, None] & view.alien_alive[None, :]


def subgroups(positions: np.ndarray, alive: np.ndarray, radius: float) -> list[tuple[int, ...]]:
    """Connected components of the sensing graph over the alive agents (brief §6, partial).

    Two agents are linked when they are within ``radius`` of each other; a group is everyone
    reachable through such links, since information is relayed hop by hop. Groups are sorted
    tuples of agent ids, ordered by their smallest id; dead agents belong to no group.
    """
    positions = np.asarray(positions, dtype=float).reshape(-1, 2)
    alive = np.asarray(alive, dtype=bool)
    if alive.shape != (len(positions),):
        raise ValueError(f"alive has shape {alive.shape}, positions {positions.shape}")
    if not radius >= 0:
        raise ValueError(f"the sensing radius must be >= 0, got {radius!r}")
    ids = np.flatnonzero(alive)
    if ids.size == 0:
        return []
    tree = cKDTree(positions[ids])
    # Weight every link 1: a pair on the same spot has distance 0, which a graph routine
    # could read as 'no edge'.
    pairs = tree.sparse_distance_matrix(tree, radius, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs["i"], pairs["j"])),
                       shape=(ids.size, ids.size))
    _, labels = connected_components(graph, directed=False)
    order = np.argsort(labels, kind="stable")
    parts = np.split(ids[order], np.cumsum(np.bincount(labels))[:-1])
    return sorted((tuple(int(i) for i in part) for part in parts), key=lambda g: g[0])


def communication_groups(communication: str, view: WorldView) -> list[tuple[int, ...]]:
    """The deciding groups of explorers for one communication mode (brief §6).

    ``none``: every alive explorer alone; ``partial``: components of the sensing graph (an
    agent shares only with those it senses; limited further by the communication radius if
    that is the smaller); ``full``: all alive explorers as one team (complete graph).
    """
    alive = np.asarray(view.explorer_alive, dtype=bool)
    ids = [int(i) for i in np.flatnonzero(alive)]
    if communication == "none":
        return [(i,) for i in ids]
    if communication == "partial":
        radius = min(view.perception, view.communication)
        return subgroups(view.explorer_pos, alive, radius)
    if communication == "full":
        return [tuple(ids)] if ids else []
    raise ConfigError(f"unknown communication mode {communication!r}", key="communication",
                      suggestion=did_you_mean(communication, COMMUNICATIONS)
                      or f"one of {', '.join(COMMUNICATIONS)}")


def _pick_distinct(scores: Sequence[np.ndarray]) -> list[int]:
    """For each score vector in turn, the lowest-scoring index not yet picked.

    Rules are served in order, so an earlier rule keeps its best agent and a later one takes
    its next best; when there are fewer agents than rules, a rule falls back to its own best.
    Ties go to the lowest index (stable sort), so the result is deterministic.
    """
    chosen: list[int] = []
    for score in scores:
        order = np.argsort(score, kind="stable")
        free = order[~np.isin(order, chosen)]
        chosen.append(int(free[0] if free.size else order[0]))
    return chosen


def encounter_state(
    own_pos: np.ndarray,
    own_energy: np.ndarray,
    opp_pos: np.ndarray,
    opp_energy: np.ndarray,
    opp_unit_cost: np.ndarray,
    *,
    own_radius: float,
    opp_radius: float,
    own_unit_cost: float,
    speed: float,
) -> tuple[dict[str, float], dict[str, int], dict[str, int]]:
    """The explore state seen from one side (the deciding group) against the other.

    Returns (state values, opponent index per own target rule, own index per opponent rule),
    indices local to the given arrays. Side-neutral so that aliens can run the same tree with
    the roles swapped. Own target rules: ``nearest`` = opponent closest to the group centroid
    (the group moves as a formation anchored there), ``lowest`` / ``highest`` = lowest /
    highest energy (abilities are linear in energy, brief §4). Opponent rules, picking group
    members: ``nearest`` = the member closest to any opponent (each opponent goes for whoever
    is closest to it), ``lowest`` / ``highest`` by energy. Distinct agents where possible.
    """
    own_pos = np.asarray(own_pos, dtype=float).reshape(-1, 2)
    opp_pos = np.asarray(opp_pos, dtype=float).reshape(-1, 2)
    own_energy = np.maximum(np.asarray(own_energy, dtype=float), ENERGY_FLOOR)
    opp_energy = np.maximum(np.asarray(opp_energy, dtype=float), ENERGY_FLOOR)
    opp_unit_cost = np.asarray(opp_unit_cost, dtype=float)
    if len(own_pos) == 0 or len(opp_pos) == 0:
        raise ValueError("an encounter needs at least one agent on each side")
    centroid = own_pos.mean(axis=0)
    to_centroid = np.linalg.norm(opp_pos - centroid, axis=1)
    gaps = np.linalg.norm(own_pos[:, None, :] - opp_pos[None, :, :], axis=2).min(axis=1)
    targets = dict(zip(TARGET_RULES, _pick_distinct((to_centroid, opp_energy, -opp_energy)),
                       strict=True))
    threats = dict(zip(TARGET_RULES, _pick_distinct((gaps, own_energy, -own_energy)),
                       strict=True))
    values = {
        "n": float(len(own_pos)),
        "m": float(len(opp_pos)),
        "e_e": float(own_energy.mean()),
        "e_a": float(opp_energy.mean()),
        "phi_e": math.pi * own_radius ** 2,
        "phi_a": math.pi * opp_radius ** 2,
        "f": float(own_unit_cost),
        "q": float(opp_unit_cost.mean()),
        "v": float(speed),
    }
    for rule in TARGET_RULES:
        a, e = targets[rule], threats[rule]
        values[f"xa_{rule}"], values[f"ya_{rule}"] = (float(c) for c in opp_pos[a] - centroid)
        values[f"ea_{rule}"] = float(opp_energy[a])
        values[f"xe_{rule}"], values[f"ye_{rule}"] = (float(c) for c in own_pos[e] - centroid)
        values[f"ee_{rule}"] = float(own_energy[e])
    return values, targets, threats


def game_state(
    members: Sequence[int],
    view: WorldView,
    aliens_seen: Sequence[int],
    alien_estimates: AlienEstimates | None = None,
) -> GameState:
    """A deciding group's knowledge as the explore tree's state variables (``STATE_KEYS``).

    Means are over the group's members and the aliens it sees; positions are relative to the
    group centroid. Alien energy and unit attack cost come from ``alien_estimates`` (an
    information model's output, aligned with ``aliens_seen``); ``None`` means the true values
    (complete information). ``targets`` / ``threats`` of the result hold agent ids.
    """
    members = np.asarray(members, dtype=int).reshape(-1)
    seen = np.asarray(aliens_seen, dtype=int).reshape(-1)
    if members.size == 0:
        raise ValueError("a deciding group needs at least one explorer")
    if seen.size == 0:
        raise ValueError("a group that perceives no alien has no game to play: it patrols")
    if alien_estimates is None:
        cost, energy = view.alien_unit_attack_cost[seen], view.alien_energy[seen]
    else:
        if not np.array_equal(np.asarray(alien_estimates.aliens), seen):
            raise ValueError("alien_estimates are not aligned with aliens_seen")
        cost, energy = alien_estimates.unit_attack_cost, alien_estimates.energy
    values, targets, threats = encounter_state(
        view.explorer_pos[members], view.explorer_energy[members], view.alien_pos[seen],
        energy, cost, own_radius=view.explorer_radius, opp_radius=view.alien_radius,
        own_unit_cost=view.explorer_unit_attack_cost, speed=view.explorer_speed)
    return GameState(values, {r: int(seen[i]) for r, i in targets.items()},
                     {r: int(members[i]) for r, i in threats.items()})


# -- reading a solved tree ------------------------------------------------------------------


def check_tree(tree: Any) -> None:
    """Refuse, at load, a tree whose levels or state the explore decision cannot read.

    Level 1's ally strategies must be postures, level 2's target rules, level 3's (if any)
    group counts; every variable :func:`game_state` fills must be a declared state variable.
    """
    source = getattr(tree, "source", None)
    levels = getattr(tree, "levels", ())
    if len(levels) < 2:
        raise ConfigError(f"the explore decision reads two or three levels, the tree has "
                          f"{len(levels)}", file=source, key="levels",
                          suggestion="level 1 = posture, level 2 = target rule, level 3 = groups")
    expected = [("posture", POSTURES), ("target rule", TARGET_RULES),
                ("group count", tuple(GROUP_COUNTS))]
    for level, (what, allowed) in zip(levels, expected, strict=False):
        for name in level.ally.strategies:
            if name not in allowed:
                raise ConfigError(f"ally strategy {name!r} is not a {what}", file=source,
                                  key=f"levels.{level.name}.ally.{name}",
                                  suggestion=did_you_mean(name, allowed)
                                  or f"one of {', '.join(allowed)}")
    missing = [k for k in STATE_KEYS if k not in tree.state]
    if missing:
        raise ConfigError(f"the tree does not declare state variable {missing[0]!r} "
                          f"({len(missing)} missing)", file=source, key="state",
                          suggestion=f"declare {', '.join(missing)}")


def read_decision(path: Sequence[str]) -> tuple[str, str, int]:
    """(posture, target rule, number of groups) from a chosen root-to-leaf path."""
    posture, rule = path[0], path[1]
    groups = GROUP_COUNTS[path[2]] if len(path) > 2 else 1
    return posture, rule, groups


def patrol(members: Sequence[int]) -> GroupOrder:
    """The order for a group that perceives no alien: travel toward the treasure."""
    return GroupOrder(tuple(int(i) for i in members), PATROL_POSTURE, -1, 1)


# -- loading trees by name ------------------------------------------------------------------

SWAPPED_PARAMS = (("gamma_e", "gamma_a"), ("delta_e", "delta_a"), ("b12_e", "b12_a"))
"""Explore-tree parameters that belong to one side; :func:`swap_sides` exchanges them."""


def swap_sides(game: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of an explore game mapping for aliens: the side-specific parameters exchanged.

    The tree's formulas are written for 'explorers' (rows) against 'aliens' (columns); an
    alien running it as the row player must see its own abilities under the explorers'
    names. The state needs no rewriting: the alien policy fills it from the alien's side.
    """
    swapped = dict(game)
    params = dict(game.get("params") or {})
    for a, b in SWAPPED_PARAMS:
        if a in params and b in params:
            params[a], params[b] = params[b], params[a]
    swapped["params"] = params
    swapped["name"] = f"{game.get('name', 'explore')}_aliens"
    return swapped


@functools.lru_cache(maxsize=16)
def load_named_game(game: str, *, aliens: bool = False, solver: str = "gambit") -> Any:
    """A game tree from ``conf/game/<game>.yaml`` (or a path to a YAML file), loaded once.

    For callers outside the CLI (the episode loop, notebooks) that know a game only by the
    name in a method file. ``aliens=True`` gives the :func:`swap_sides` version. The tree is
    shared between calls, so its solved-sub-game cache is too.
    """
    from gutlab.paths import config_file
    from gutlab.tree import load_game_file

    return load_game_file(config_file("game", game), solver=solver,
                          transform=swap_sides if aliens else None)


# -- configuration --------------------------------------------------------------------------


@dataclass(frozen=True)
class MethodConfig:
    """A validated ``conf/method/*.yaml``."""

    name: str
    communication: str
    decision: str
    game: str = "explore"
    rule: str = "map"
    replan_every: int = 10


def _config_error(error: GutlabError, *, file: str | None, key: str) -> ConfigError:
    return ConfigError(error.message, file=file, key=key, suggestion=error.suggestion)


def load_method_config(mapping: Mapping[str, Any], *, source: str | None = None) -> MethodConfig:
    """Validate a method mapping (as Hydra composes it) against the method plugin it names.

    ``communication`` and ``decision`` are written in the YAML so a reader sees what the
    method does; they must agree with the registered plugin, so a copy-edited file cannot
    silently run a different method than it claims (left out, they default to the plugin's).
    """
    if not isinstance(mapping, Mapping):
        raise ConfigError(f"expected a method mapping, got {type(mapping).__name__}",
                          file=source)
    for key in mapping:
        if key not in METHOD_KEYS:
            raise ConfigError(f"unknown key {key!r}", file=source, key=str(key),
                              suggestion=did_you_mean(str(key), METHOD_KEYS)
                              or f"allowed keys: {', '.join(METHOD_KEYS)}")
    if not isinstance(mapping.get("name"), str):
        raise ConfigError("missing or non-text 'name'", file=source, key="name",
                          suggestion="see conf/method/gut_fc.yaml")
    try:
        plugin = registry("method").get(mapping["name"])
    except GutlabError as error:
        raise _config_error(error, file=source, key="name") from None
    chosen = {}
    for key, allowed in (("communication", COMMUNICATIONS), ("decision", DECISIONS)):
        declared = getattr(plugin, key, None)
        value = mapping.get(key, declared)  # may be left out when the plugin declares it
        if not isinstance(value, str):
            raise ConfigError(f"missing or non-text {key!r}", file=source, key=key,
                              suggestion=f"one of {', '.join(allowed)}")
        if declared is not None and value != declared:
            raise ConfigError(f"method {mapping['name']!r} has {key} {declared!r}, the file "
                              f"says {value!r}", file=source, key=key,
                              suggestion=f"write {key}: {declared}, or pick another method")
        if declared is None and value not in allowed:
            raise ConfigError(f"unknown {key} {value!r}", file=source, key=key,
                              suggestion=did_you_mean(value, allowed)
                              or f"one of {', '.join(allowed)}")
        chosen[key] = value
    rule = mapping.get("rule", "map")
    try:
        registry("rule").resolve(str(rule))
    except GutlabError as error:
        raise _config_error(error, file=source, key="rule") from None
    every = mapping.get("replan_every", MethodConfig.replan_every)
    if isinstance(every, bool) or not isinstance(every, int) or every < 0:
        raise ConfigError(f"replan_every must be a whole number of steps >= 0, got {every!r}",
                          file=source, key="replan_every",
                          suggestion="0 re-decides at every change of the perceived set")
    game = mapping.get("game", "explore")
    if not isinstance(game, str):
        raise ConfigError(f"game must be a game name, got {game!r}", file=source, key="game")
    return MethodConfig(mapping["name"], chosen["communication"], chosen["decision"],
                        game, str(rule), int(every))


# -- planning -------------------------------------------------------------------------------


Predictor = Callable[..., AlienEstimates]
"""``predictor(view, aliens, *, rng) -> AlienEstimates``: an information model."""


@dataclass(frozen=True)
class DecisionContext:
    """What a method needs beyond the view: its settings, the tree, the information model."""

    config: MethodConfig
    tree: Any  # a GameTree, or None for methods that do not solve one
    predictor: Predictor


class MethodPlugin(Protocol):
    """A ``method`` plugin: who decides together, and how one group decides."""

    def groups(self, view: WorldView) -> list[tuple[int, ...]]: ...

    def order(self, members: tuple[int, ...], aliens: tuple[int, ...], view: WorldView, *,
              rng: np.random.Generator, context: DecisionContext) -> GroupOrder: ...


def resolve_predictor(predictor: str | Predictor) -> Predictor:
    """A predictor plugin by name (``complete``, ``linear``, ``polynomial``) or as given."""
    if isinstance(predictor, str):
        try:
            return registry("predictor").get(predictor)
        except GutlabError as error:
            raise _config_error(error, file=None, key="predictor") from None
    if not callable(predictor):
        raise ConfigError(f"a predictor must be a name or callable, got {predictor!r}",
                          key="predictor")
    return predictor


class Planner:
    """Per-episode decision maker: the world calls it once per step for the current orders.

    Orders are kept per group (its members) and remade by the explorers'
    :class:`~gutlab.explore.schedule.Schedule`: a group decides when it is new; when the
    aliens it perceives differ from those its order was made for *and* the order is at least
    ``replan_every`` steps old (0 or 1: at once); and when an order on perceived aliens is
    ``redecide_every`` steps old (the scenario's ``decisions.redecide_every``; 0: never; a
    patrol order has nothing to refresh). A group that perceives nothing patrols at once, and
    a patrolling group decides at once on first contact. ``decisions`` counts the method's
    decisions (tree solves or greedy rules; patrol orders are free), for metrics.
    """

    def __init__(
        self,
        config: MethodConfig | Mapping[str, Any],
        *,
        tree: Any = None,
        predictor: str | Predictor = "complete",
        source: str | None = None,
        redecide_every: int = 0,
    ) -> None:
        self.config = (config if isinstance(config, MethodConfig)
                       else load_method_config(config, source=source))
        self.schedule = Schedule(every=int(redecide_every), throttle=self.config.replan_every)
        try:
            self.method: MethodPlugin = registry("method").get(self.config.name)
        except GutlabError as error:
            raise _config_error(error, file=source, key="name") from None
        if getattr(self.method, "uses_tree", False):
            if tree is None:
                tree = load_named_game(self.config.game)
            check_tree(tree)
        self.context = DecisionContext(self.config, tree, resolve_predictor(predictor))
        self._orders: dict[tuple[int, ...], tuple[int, tuple[int, ...], GroupOrder]] = {}
        self.decisions = 0

    def reset(self) -> None:
        """Forget every kept order (a new episode)."""
        self._orders.clear()
        self.decisions = 0

    def __call__(self, view: WorldView, *, rng: np.random.Generator) -> list[GroupOrder]:
        """The orders for this step: kept ones where allowed, fresh ones elsewhere."""
        sensed = perceived(view)
        kept: dict[tuple[int, ...], tuple[int, tuple[int, ...], GroupOrder]] = {}
        orders = []
        for members in self.method.groups(view):
            aliens = tuple(int(j) for j in np.flatnonzero(sensed[list(members)].any(axis=0)))
            entry = self._orders.get(members)
            if entry is None or self._due(entry, aliens, view):
                if aliens:
                    order = self.method.order(members, aliens, view, rng=rng,
                                              context=self.context)
                    self.decisions += 1
                else:
                    order = patrol(members)
                entry = (view.step, aliens, order)
            kept[members] = entry
            orders.append(entry[2])
        self._orders = kept
        return orders

    def _due(self, entry: tuple[int, tuple[int, ...], GroupOrder], aliens: tuple[int, ...],
             view: WorldView) -> bool:
        """Whether a kept order is remade now (see :class:`Planner`)."""
        changed = entry[1] != aliens
        if not (changed or aliens):
            return False  # an unchanged patrol order: nothing to refresh
        urgent = changed and (not aliens or not entry[1])  # to or from patrol: no solve to save
        return bool(self.schedule.due(view.step - entry[0], changed, urgent))


def decide(
    method: str,
    view: WorldView,
    *,
    rng: np.random.Generator,
    config: MethodConfig | Mapping[str, Any] | None = None,
    tree: Any = None,
    predictor: str | Predictor = "complete",
) -> list[GroupOrder]:
    """Every deciding group's order for one view, with no caching (a fresh :class:`Planner`).

    ``config`` is the method's YAML (or a :class:`MethodConfig`); without it the plugin's own
    communication and decision and the defaults are used. ``tree`` is the loaded explore tree
    for GUT methods (default: the config's ``game`` loaded by name, once per process);
    ``predictor`` the information model estimating alien states.
    """
    if config is None:
        try:
            plugin = registry("method").get(method)
        except GutlabError as error:
            raise _config_error(error, file=None, key="method") from None
        config = MethodConfig(method, getattr(plugin, "communication", "full"),
                              getattr(plugin, "decision", "gut"))
    elif not isinstance(config, MethodConfig):
        config = load_method_config({"name": method, **config})
    if config.name != method:
        raise ConfigError(f"decide() was asked for method {method!r} with the config of "
                          f"{config.name!r}", key="name", suggestion="pass matching names")
    return Planner(config, tree=tree, predictor=predictor)(view, rng=rng)
