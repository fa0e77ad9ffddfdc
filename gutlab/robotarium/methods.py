"""Decision methods of the Robotarium profile (brief §8), as ``method`` plugins.

Every method answers one question, whenever the episode asks: which composite strategy
(posture, manoeuvre) the explorers execute now. The composite strategies are the level-1 x
level-2 ally strategies of the scenario's game tree ({attack, defend} x {change_speed,
change_direction} for one explorer, x {triangle, diamond} for a team), so the three methods
choose from the same set and differ only in how:

- ``random``: the brief's baseline, argmax_i [100 − c1·s_i1·d − c2·s_i2·n_a·u_hp] with
  s_i1, s_i2 Gaussian, drawn from the job's generator;
- ``greedy``: argmax_i W_i·HP_i, the level-1 row sum times the level-2 row sum (the [code]
  greedy reward), a one-level GUT over the four composite strategies;
- ``gut``: the engine: solve the two-level tree and execute the path the rule picks (MAP).

They are registered through entry points (group ``gutlab.method``) like any third-party
method; nothing registers itself on import. :data:`BUILTIN` maps the names to the objects for
callers that run without the entry points installed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from gutlab.errors import ConfigError, GutlabError, did_you_mean
from gutlab.tree import GameTree

Strategy = tuple[str, str]
"""A composite strategy: (level-1 posture, level-2 manoeuvre or formation)."""

COMMON_KEYS = ("name", "profile", "description")


class RobotariumMethod(Protocol):
    """What the episode needs from a method plugin.

    ``needs_game``: the caller must pass the tree (GUT solves exactly the tree it is given);
    otherwise the episode may load the scenario's default tree when none is given.
    """

    profile: str
    needs_game: bool
    defaults: Mapping[str, Any]

    def choose(self, observed: Mapping[str, float], strategies: Sequence[Strategy], *,
               game: GameTree | None, params: Mapping[str, Any],
               rng: np.random.Generator) -> Strategy: ...


def composite_strategies(game: GameTree) -> tuple[Strategy, ...]:
    """Every (level-1, level-2) ally strategy pair of a two-level tree, in declared order."""
    if len(game.levels) != 2:
        raise ConfigError(f"a Robotarium game has two levels, this one has {len(game.levels)}",
                          file=game.source, key="levels",
                          suggestion="level 1 posture, level 2 manoeuvre or formation")
    first, second = game.levels
    return tuple((a, b) for a in first.ally.strategies for b in second.ally.strategies)


def _game_state(game: GameTree, observed: Mapping[str, float]) -> dict[str, float]:
    """The tree's state variables, read from what the episode observed."""
    return {name: float(observed[name]) for name in game.state}


class RandomMethod:
    """Random (brief §8): argmax_i [100 − c1·s_i1·d − c2·s_i2·n_a·u_hp], s ~ Gaussians.

    d (leader to goal), n_a (active aliens) and u_hp (their mean unit attack damage) are the
    same for every strategy, so the pick is random; what the observations change is the odds,
    through how strongly each Gaussian term weighs. The brief's Gaussians have means and one
    standard deviation, but a mean adds the same amount to every strategy's score and a
    common deviation scales every score's random part alike: neither can change the argmax,
    so the draws are standard normals and only c1 and c2 (through their ratio) are knobs.
    """

    profile = "robotarium"
    needs_game = False
    # [gutlab] the brief gives the form only: unit weights
    defaults: Mapping[str, Any] = {"c1": 1.0, "c2": 1.0}

    def scores(self, observed: Mapping[str, float], k: int, params: Mapping[str, Any],
               rng: np.random.Generator) -> np.ndarray:
        """The k strategies' random rewards for one decision."""
        s1 = rng.standard_normal(k)
        s2 = rng.standard_normal(k)
        d, n_a, u_hp = observed["d_goal"], observed["m"], observed["u_e"]
        return 100.0 - float(params["c1"]) * s1 * d - float(params["c2"]) * s2 * n_a * u_hp

    def choose(self, observed: Mapping[str, float], strategies: Sequence[Strategy], *,
               game: GameTree | None, params: Mapping[str, Any],
               rng: np.random.Generator) -> Strategy:
        return strategies[int(np.argmax(self.scores(observed, len(strategies), params, rng)))]


class GreedyMethod:
    """Greedy (brief §8): argmax_i W_i·HP_i over the composite strategies (a one-level GUT).

    W_i is the level-1 row sum of the posture, HP_i the level-2 row sum of the manoeuvre in
    the sub-game under that posture ([code] greedy reward): the payoffs of the same tree GUT
    solves, but each row judged against the adversary's average instead of its best reply.
    """

    profile = "robotarium"
    needs_game = False  # it reads the tree's payoffs; the episode loads the default tree
    defaults: Mapping[str, Any] = {}

    def scores(self, game: GameTree, observed: Mapping[str, float]) -> np.ndarray:
        """W·HP of every composite strategy, in :func:`composite_strategies` order."""
        first, second = game.levels
        for level in (first, second):
            if level.objective != "max":
                raise ConfigError(f"greedy multiplies utilities, but level {level.name!r} is "
                                  "a cost (objective: min)", file=game.source,
                                  key=f"levels.{level.name}.objective",
                                  suggestion="declare both levels as utilities to maximise")
        env = game.environment(_game_state(game, observed))
        win = game.matrix(first, env).sum(axis=1)
        out = []
        for g in range(len(first.ally.strategies)):
            child = dict(env)
            for binding, formulas in first.ally.bindings.items():
                child[binding] = float(formulas[g](env))
            health = game.matrix(second, child).sum(axis=1)
            out.extend(win[g] * health)
        return np.asarray(out)

    def choose(self, observed: Mapping[str, float], strategies: Sequence[Strategy], *,
               game: GameTree | None, params: Mapping[str, Any],
               rng: np.random.Generator) -> Strategy:
        if game is None:
            raise ConfigError("the greedy method needs the scenario's game tree", key="game")
        return strategies[int(np.argmax(self.scores(game, observed)))]


class GutMethod:
    """GUT (brief §3, §8): solve the two-level tree and execute the path the rule picks."""

    profile = "robotarium"
    needs_game = True
    defaults: Mapping[str, Any] = {"rule": "map"}

    def choose(self, observed: Mapping[str, float], strategies: Sequence[Strategy], *,
               game: GameTree | None, params: Mapping[str, Any],
               rng: np.random.Generator) -> Strategy:
        if game is None:
            raise ConfigError("the gut method needs a game tree", key="game")
        decision = game.solve(_game_state(game, observed), rule=str(params["rule"]), rng=rng)
        posture, manoeuvre = decision.path
        return posture, manoeuvre


RANDOM = RandomMethod()
GREEDY = GreedyMethod()
GUT = GutMethod()
BUILTIN: dict[str, RobotariumMethod] = {"random": RANDOM, "greedy": GREEDY, "gut": GUT}


@dataclass(frozen=True)
class MethodSpec:
    """A validated method file: the plugin and its parameters (defaults filled in)."""

    name: str
    plugin: RobotariumMethod
    params: dict[str, Any]


def resolve_method(name: str) -> RobotariumMethod:
    """The plugin called ``name``: from the registry, else the built-in of that name."""
    from gutlab.registry import PluginError, registry

    try:
        plugin = registry("method").get(name)
    except PluginError as error:
        if name not in BUILTIN:
            raise ConfigError(str(error.message), key="name",
                              suggestion=did_you_mean(name, BUILTIN)
                              or error.suggestion) from None
        plugin = BUILTIN[name]  # entry points not installed (e.g. a stale editable install)
    if getattr(plugin, "profile", None) not in ("robotarium", "any") or not hasattr(plugin,
                                                                                  "choose"):
        raise ConfigError(f"method {name!r} is not a Robotarium method", key="name",
                          suggestion="one of " + ", ".join(BUILTIN))
    return plugin


def method_spec(mapping: Mapping[str, Any], *, source: str | None = None) -> MethodSpec:
    """Validate a method mapping (``conf/method/<name>.yaml``) into a :class:`MethodSpec`."""
    if not isinstance(mapping, Mapping) or not mapping.get("name"):
        raise ConfigError("a method is a mapping with a 'name' key", file=source, key="name",
                          suggestion="e.g. {name: gut, profile: robotarium}")
    name = str(mapping["name"])
    try:
        plugin = resolve_method(name)
    except GutlabError as error:
        raise ConfigError(error.message, file=source, key="name",
                          suggestion=error.suggestion) from None
    profile = mapping.get("profile", "robotarium")
    if profile not in ("robotarium", "any"):
        raise ConfigError(f"method file is for the {profile!r} profile", file=source,
                          key="profile", suggestion="profile: robotarium")
    allowed = (*COMMON_KEYS, *plugin.defaults)
    params = dict(plugin.defaults)
    for key, value in mapping.items():
        if key not in allowed:
            raise ConfigError(f"unknown key {key!r} for method {name!r}", file=source,
                              key=str(key), suggestion=did_you_mean(str(key), allowed)
                              or f"allowed keys: {', '.join(allowed)}")
        if key in plugin.defaults:
            default = plugin.defaults[key]
            if isinstance(default, float) and (isinstance(value, bool)
                                               or not isinstance(value, int | float)):
                raise ConfigError(f"expected a number, got {value!r}", file=source, key=key)
            params[key] = value
    if "rule" in params:
        from gutlab.registry import PluginError, registry

        try:
            registry("rule").resolve(str(params["rule"]))
        except PluginError as error:
            raise ConfigError(error.message, file=source, key="rule",
                              suggestion=error.suggestion) from None
    return MethodSpec(name, plugin, params)
