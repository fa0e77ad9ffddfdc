"""The ``pursuit`` domain: n pursuers vs one evader on the Robotarium (PURSUIT-BRIEF.md).

Registered under the entry-point group ``gutlab.domain``; a scenario names it with
``profile: pursuit``. One decider, the pursuer team, decides every ``decide_every`` steps:
the baselines keep their law, GUT solves the game with the per-formation distances it
observes (``features``) and the job's generator (the game's draws), and executes the chosen
strategies' actions (``actions``). The world is :class:`gutlab_pursuit.world.World`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from gutlab.domain import Decider, Domain, Fresh
from gutlab.errors import ConfigError
from gutlab.schedule import Schedule
from gutlab_pursuit.methods import APPROACHES, FORMATIONS, method_spec
from gutlab_pursuit.scenario import scenario_config
from gutlab_pursuit.world import World

FEATURES = {
    "formation_distance": "d_f: metres from each pursuer to its slot of the strategy's "
                          "formation, summed over pursuers",
    "pp_distance": "d_pp: the distance pure pursuit covers to those slots (= d_f)",
    "cb_distance": "d_cb: metres to each slot's constant-bearing intercept point, summed",
}
ACTIONS = {
    "formation": f"level 1: the slots the pursuers head for ({', '.join(FORMATIONS)})",
    "approach": f"level 2: the law they head there with ({', '.join(APPROACHES)})",
}


def _source(mapping: Mapping[str, Any], group: str) -> str:
    name = mapping.get("name") if isinstance(mapping, Mapping) else None
    return f"{group}/{name}.yaml" if name else group


def check_game(game: Any) -> None:
    """The tree must have two levels whose ally strategies carry the domain's actions."""
    if len(game.levels) != 2:
        raise ConfigError(f"a pursuit game has two levels, this one has {len(game.levels)}",
                          file=game.source, key="levels",
                          suggestion="level 1 the formation, level 2 the approach")
    for level, action, allowed in zip(game.levels, ACTIONS, (FORMATIONS, APPROACHES),
                                      strict=True):
        for strategy, actions in zip(level.ally.strategies, level.ally.actions or
                                     [{}] * len(level.ally.strategies), strict=True):
            if actions.get(action) not in allowed:
                raise ConfigError(f"strategy {strategy!r} needs action {action}: one of "
                                  f"{', '.join(allowed)}", file=game.source,
                                  key=f"levels.{level.name}.ally.{strategy}.action",
                                  suggestion=f"action: {{{action}: {allowed[0]}}}")
        for binding, feature in level.observe.items():
            if level is not game.levels[0] or feature not in FEATURES:
                raise ConfigError(f"the pursuit domain measures no feature {feature!r} here",
                                  file=game.source,
                                  key=f"levels.{level.name}.observe.{binding}",
                                  suggestion=f"level 1 may observe {', '.join(FEATURES)}")


class PursuitDomain(Domain):
    """Pursuers vs an evader on the Robotarium: formations, PP/CB, the official V2 step."""

    name = "pursuit"
    summary = ("Cooperative pursuit (PURSUIT-BRIEF): pursuers vs a random-waypoint evader on "
               "the Robotarium step, barrier certificates and error counts")
    features = FEATURES
    actions = ACTIONS

    def check(self, scenario: Mapping[str, Any], method: Mapping[str, Any], *, game: Any,
              scenario_file: str | None = None, method_file: str | None = None) -> None:
        scenario_config(scenario, source=scenario_file or _source(scenario, "scenario"))
        spec = method_spec(method, source=method_file or _source(method, "method"))
        if spec.plugin.needs_game:
            if game is None:
                raise ConfigError("the pursuit GUT needs a game tree", key="game",
                                  suggestion="game=pursuit")
            check_game(game)

    def make_world(self, scenario: Mapping[str, Any], method: Mapping[str, Any], *,
                   game: Any, rng: np.random.Generator, record: bool = False) -> World:
        self.check(scenario, method, game=game)
        sc = scenario_config(scenario, source=_source(scenario, "scenario"))
        spec = method_spec(method, source=_source(method, "method"))
        return World(sc, spec.plugin, spec.params, game, rng, record=record)

    def groups(self, world: World) -> Sequence[Decider]:
        return [Decider("pursuers", None, Schedule(every=world.sc.decide_every))]

    def decide(self, world: World, decider: Decider, rng: np.random.Generator) -> Any:
        if not world.plugin.needs_game:
            return world.strategy
        game = world.game
        first, second = game.levels
        points = world.points()
        state = {}
        for strategy, actions in zip(first.ally.strategies, first.ally.actions, strict=True):
            measured = world.features(actions["formation"], points)
            for binding, feature in first.observe.items():
                state[first.observed_key(strategy, binding)] = measured[feature]
        decision = game.solve(state, rule=str(world.params["rule"]), rng=rng)
        formation, approach = decision.path
        return (first.ally.actions[first.ally.strategies.index(formation)]["formation"],
                second.ally.actions[second.ally.strategies.index(approach)]["approach"])

    def apply(self, world: World, decisions: Sequence[Fresh]) -> None:
        for _, strategy, _ in decisions:
            world.adopt(strategy)

    def step(self, world: World) -> None:
        world.step()

    def done(self, world: World) -> bool:
        return world.ended

    def clock(self, world: World) -> tuple[int, int]:
        return world.steps, world.sc.max_steps

    def row(self, world: World) -> dict[str, Any]:
        return world.row()
