"""The Explore decision layer: from what a group of explorers knows to its team order.

The world hands over a :class:`~gutlab.explore.types.WorldView`; this module decides *who*
decides together (the communication mode of brief §6 turned into groups of explorer ids),
*what each group knows* (the aliens its members perceive, estimated by an information model)
and turns that knowledge into the explore tree's state variables. A method plugin
(:mod:`gutlab.explore.methods`) then maps one group's knowledge to a
:class:`~gutlab.explore.types.GroupOrder`.

When a group decides is not decided here but by the engine's one episode loop
(:class:`gutlab.domain.Episode`, see :mod:`gutlab.explore.domain` for the Explore knobs);
:func:`decide` is the one-shot form for one view.

Everything here is Explore vocabulary on purpose: the engine (:mod:`gutlab.tree`) stays
domain-free and only sees a mapping of state variables.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from gutlab.errors import ConfigError, GutlabError, did_you_mean
from gutlab.explore import actions, nearby
from gutlab.explore.types import GroupOrder, WorldView
from gutlab.registry import registry

COMMUNICATIONS = ("none", "partial", "full")
"""Brief §6: none = each explorer alone, partial = sensing-graph components, full = one team."""
DECISIONS = ("gut", "greedy")
"""How a group turns its knowledge into an order: the GUT tree, or QMIX's greedy rule."""
METHOD_KEYS = ("name", "communication", "decision", "game", "rule", "replan_every",
               "win_threshold")
"""The keys of a ``conf/method/*.yaml`` file."""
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


@dataclass(frozen=True)
class Observation:
    """What one deciding side knows at an encounter, as the tree reads it.

    ``state`` holds the tree's state variables (the :data:`~gutlab.explore.actions.OBSERVABLES`
    it declares) and the measured values of its observed bindings; ``opponents`` are the
    candidates its target scores chose from, ``picked`` the candidate index each ally target
    strategy picked.
    """

    state: dict[str, float]
    opponents: actions.Side
    picked: dict[str, int]


def perceived_pairs(view: WorldView) -> tuple[np.ndarray, np.ndarray]:
    """Who senses whom: explorer ids and alien ids of every (explorer, alien) pair, both
    alive, within the perception radius; sorted by explorer, then alien. A range query
    (:func:`gutlab.explore.nearby.pairs_within`), not an n x m array, or the world's own
    pair distances where it has them."""
    if view.pair_squares is not None:
        return nearby.pairs_in(view.pair_squares, view.perception, view.explorer_alive,
                               view.alien_alive, squared=True)
    explorers = np.flatnonzero(view.explorer_alive)
    aliens = np.flatnonzero(view.alien_alive)
    i, j = nearby.pairs_within(view.explorer_pos[explorers], view.alien_pos[aliens],
                               view.perception, squared=True)
    return explorers[i], aliens[j]


def perceived(view: WorldView) -> np.ndarray:
    """(n, m) bool: explorer i senses alien j (both alive, within the perception radius)."""
    sensed = np.zeros((len(view.explorer_pos), len(view.alien_pos)), dtype=bool)
    sensed[perceived_pairs(view)] = True
    return sensed


def sensed_by(groups: Sequence[tuple[int, ...]], pairs: tuple[np.ndarray, np.ndarray],
              ) -> list[tuple[int, ...]]:
    """The aliens each group perceives (any member senses them), ascending ids, from the
    (explorer, alien) pairs of :func:`perceived_pairs`: one pass over the pairs, then per
    group one over its members or over the sensing explorers, whichever are fewer (groups
    may overlap)."""
    seen: dict[int, list[int]] = {}
    for explorer, alien in zip(pairs[0].tolist(), pairs[1].tolist(), strict=True):
        seen.setdefault(explorer, []).append(alien)
    out = []
    for members in groups:
        aliens: set[int] = set()
        if len(members) > len(seen):  # fewer explorers sense aliens than the group has
            group = set(members)
            for explorer, sensed in seen.items():
                if explorer in group:
                    aliens.update(sensed)
        else:
            for member in members:
                aliens.update(seen.get(int(member), ()))
        out.append(tuple(sorted(aliens)))
    return out


FEW_GROUPS = 4
"""Groups up to which :func:`perceived_by` reads each group's aliens from the perception
mask (one row selection and column search per group) instead of listing the pairs (a
Python pass over them): partial communication's groups in a 25v25 fight are one or two."""


def perceived_by(view: WorldView, groups: Sequence[tuple[int, ...]]) -> list[tuple[int, ...]]:
    """The aliens each group perceives, ascending ids: :func:`sensed_by` of
    :func:`perceived_pairs`, read from the perception mask of the view's pair matrix when
    there are few groups (the same mask the pairs are listed from)."""
    n = len(view.explorer_pos)
    if view.pair_squares is None or len(groups) > FEW_GROUPS or not view.perception >= 0 \
            or not all(0 <= min(g) and max(g) < n for g in groups if len(g)):
        return sensed_by(groups, perceived_pairs(view))  # (ids outside the team sense nothing)
    within = view.pair_squares <= view.perception ** 2  # nearby.pairs_in's mask
    within &= view.explorer_alive[:, None]
    within &= view.alien_alive[None, :]
    return [tuple(within[np.array(members)].any(axis=0).nonzero()[0].tolist()) if len(members)
            else () for members in groups]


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
    ids = alive.nonzero()[0].tolist()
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


def encounter(
    tree: Any,
    game: actions.GameActions,
    own: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    opp: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    *,
    own_radius: float,
    opp_radius: float,
    own_unit_cost: float,
    speed: float,
) -> Observation:
    """One side's observation of an encounter: ``own`` = (ids, positions, energies, HP) of
    the deciding group, ``opp`` = (ids, positions, energies, HP, unit attack costs) of the
    opponents it perceives (estimates where the information model gives them).

    Side-neutral, so that aliens run the same tree with the roles swapped. Positions are
    relative to the group centroid (the group moves as a formation anchored there); an
    opponent's ``distance`` is to that centroid, a member's to its nearest opponent.
    """
    own_ids, own_pos, own_energy, own_hp = own
    opp_ids, opp_pos, opp_energy, opp_hp, opp_cost = opp
    own_pos = np.asarray(own_pos, dtype=float).reshape(-1, 2)
    opp_pos = np.asarray(opp_pos, dtype=float).reshape(-1, 2)
    if len(own_pos) == 0 or len(opp_pos) == 0:
        raise ValueError("an encounter needs at least one agent on each side")
    centroid = own_pos.mean(axis=0)
    opponents = actions.candidates(opp_ids, opp_pos, opp_energy, opp_hp, opp_cost,
                                   np.linalg.norm(opp_pos - centroid, axis=1), centroid)
    base = actions.base_state(len(own_pos), len(opp_pos), own_energy, opp_energy,
                              own_radius=own_radius, opp_radius=opp_radius,
                              own_unit_cost=own_unit_cost, opp_unit_cost=opp_cost, speed=speed)
    state = {k: v for k, v in base.items() if k in tree.state}
    picked = actions.pick(game.ally_scores, opponents, file=tree.source)
    state.update(actions.observed_state(game.ally_scores, picked, opponents))
    if game.adversary_scores is not None:
        gaps = np.linalg.norm(own_pos[:, None, :] - opp_pos[None, :, :], axis=2).min(axis=1)
        members = actions.candidates(own_ids, own_pos, own_energy, own_hp,
                                     np.full(len(own_pos), float(own_unit_cost)), gaps,
                                     centroid)
        threats = actions.pick(game.adversary_scores, members, file=tree.source)
        state.update(actions.observed_state(game.adversary_scores, threats, members))
    return Observation(state, opponents, picked)


def observe(
    tree: Any,
    game: actions.GameActions,
    members: Sequence[int],
    view: WorldView,
    aliens_seen: Sequence[int],
    alien_estimates: AlienEstimates | None = None,
) -> Observation:
    """A deciding group's knowledge as the tree's state (see :func:`encounter`).

    Alien energy and unit attack cost come from ``alien_estimates`` (an information model's
    output, aligned with ``aliens_seen``); ``None`` means the true values (complete
    information).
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
    return encounter(
        tree, game,
        (members, view.explorer_pos[members], view.explorer_energy[members],
         view.explorer_hp[members]),
        (seen, view.alien_pos[seen], energy, view.alien_hp[seen], cost),
        own_radius=view.explorer_radius, opp_radius=view.alien_radius,
        own_unit_cost=view.explorer_unit_attack_cost, speed=view.explorer_speed)


def order(tree: Any, game: actions.GameActions, members: tuple[int, ...],
          observation: Observation, decision: Any) -> GroupOrder:
    """The order a solved tree's chosen path gives (its strategies' actions)."""
    levels = tuple(level.name for level in tree.levels)
    chosen = actions.path_actions(game, levels, decision.path)
    targets = actions.engaged(game, chosen, levels, decision.path, observation.picked,
                              observation.opponents)
    return actions.order_from_path(members, targets, chosen, decision)


# -- reading a solved tree ------------------------------------------------------------------


def check_tree(tree: Any) -> actions.GameActions:
    """Refuse, at load, a tree the Explore domain cannot execute (see
    :func:`gutlab.explore.actions.check_game`); its compiled actions, cached on the tree."""
    compiled = getattr(tree, "_explore_actions", None)
    if compiled is None:
        compiled = actions.check_game(tree)
        tree._explore_actions = compiled
    return compiled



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
    win_threshold: float = 0.5  # the greedy (QMIX) decision's attack threshold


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
    threshold = mapping.get("win_threshold", MethodConfig.win_threshold)
    if (isinstance(threshold, bool) or not isinstance(threshold, int | float)
            or not 0 <= threshold <= 1):
        raise ConfigError(f"win_threshold must be a number in [0, 1], got {threshold!r}",
                          file=source, key="win_threshold",
                          suggestion="the win rate at or above which the group attacks")
    if "win_threshold" in mapping and chosen["decision"] != "greedy":
        raise ConfigError("win_threshold is read by the greedy decision only", file=source,
                          key="win_threshold", suggestion="remove it")
    return MethodConfig(mapping["name"], chosen["communication"], chosen["decision"],
                        game, str(rule), int(every), float(threshold))


# -- planning -------------------------------------------------------------------------------


Predictor = Callable[..., AlienEstimates]
"""``predictor(view, aliens, *, rng) -> AlienEstimates``: an information model."""


@dataclass(frozen=True)
class DecisionContext:
    """What a method needs beyond the view: its settings, the tree, the information model."""

    config: MethodConfig
    tree: Any  # a GameTree, or None for methods that do not solve one
    predictor: Predictor
    predictor_rng: np.random.Generator | None = None  # its own stream (None: the caller's)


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


def decide(
    method: str,
    view: WorldView,
    *,
    rng: np.random.Generator,
    config: MethodConfig | Mapping[str, Any] | None = None,
    tree: Any = None,
    predictor: str | Predictor = "complete",
) -> list[GroupOrder]:
    """Every deciding group's order for one view, decided afresh (an episode keeps orders:
    see :class:`gutlab.domain.Episode`).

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
    plugin: MethodPlugin = registry("method").get(config.name)
    if getattr(plugin, "uses_tree", False):
        tree = tree if tree is not None else load_named_game(config.game)
        check_tree(tree)
    context = DecisionContext(config, tree, resolve_predictor(predictor))
    groups = plugin.groups(view)
    orders = []
    for members, aliens in zip(groups, perceived_by(view, groups), strict=True):
        orders.append(plugin.order(members, aliens, view, rng=rng, context=context)
                      if aliens else patrol(members))
    return orders
