"""The Explore domain (brief §2-§7): explorers reach a treasure while aliens try to stop them.

The :class:`ExploreDomain` registered as ``explore`` (entry-point group ``gutlab.domain``).
Each step its deciders are, in this order, the alien side (one decider: the aliens' policy,
consulted when any alien's perception of explorers changes or an agent is lost, and every
``decisions.alien_redecide_every`` steps; a random or GUT alien keeps its own pick while what it
senses is unchanged) and the explorers' deciding groups (the method's communication mode: who
decides together; a group re-decides when the set of aliens it perceives changes, throttled by
``method.replan_every``, and every ``decisions.redecide_every`` steps if that is non-zero; a
group that perceives nothing patrols). The engine's loop (:class:`gutlab.domain.Episode`) keeps
the decisions. Each fresh explorer order is one communication round for its group if it has
several members (see the world's rules).

Actions: see :mod:`gutlab.explore.actions` (a GUT strategy's ``action:`` values). The row
counts the executed paths of fresh tree decisions (``decision_mix``, e.g.
``attack>nearest>one``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from types import SimpleNamespace
from typing import Any

import numpy as np

from gutlab.domain import Decider, Domain, Episode, Fresh
from gutlab.errors import ConfigError
from gutlab.explore import actions as vocabulary
from gutlab.explore import nearby
from gutlab.explore.metrics import episode_row
from gutlab.explore.scenario import Scenario, scenario_from_mapping
from gutlab.explore.types import GroupOrder, WorldView
from gutlab.explore.world import ExploreWorld
from gutlab.schedule import Schedule

METHOD_META_KEYS = ("name", "profile")
"""Keys of a composed method mapping that name it rather than configure it."""
EVERY_STEP = Schedule(every=1)
"""The schedule of a scripted decider: consulted on every step (it keeps what it likes)."""

ScriptedTeam = Callable[[WorldView, np.random.Generator], Sequence[GroupOrder]]
"""A scripted explorer side (tests, benchmarks): called every step, returns the team's orders;
it keeps an order by handing back the same object (a new object is a communication round)."""
ScriptedAliens = Callable[[WorldView, np.random.Generator], Any]
"""A scripted alien side: per-alien actions in any shape the world accepts, or None to keep."""

# -- engagements (gutlab fit) ---------------------------------------------------------------
ENGAGE_GAP = 40.0
"""[gutlab] An engagement's aliens start around a point this far from the explorers' start
(toward the scenario's treasure), which becomes the treasure they guard: within the aliens'
perception (30) of the front explorers, outside the explorers' attack range (12)."""
ENGAGE_SPREAD = 10.0
"""[gutlab] Half the side of the box an engagement's aliens start in, uniformly."""
ENGAGE_MEASURES = {
    "won": "1 if the explorers secured the treasure the aliens guard (the world's win), "
           "else 0",
    "energy_cost": "energy the explorers spent, summed over them (percent points)",
    "hp_cost": "HP the explorers lost, summed over them (percent points)",
    "aliens_out": "aliens put out of action (dead or retreated)",
    "explorers_lost": "explorers lost (dead, retreated or out of energy)",
    "steps": "steps the engagement lasted",
}
"""What an Explore engagement measures (:meth:`ExploreDomain.engage`)."""
ALIEN_MODE_STRATEGIES = {"attack": "attack", "defend": "defend"}
"""Adversary strategy names an engagement plays as the aliens' mode (the explore tree's
level 1); the explore tree's adversary strategies carry no mode action, so the name says it."""
ALIEN_FOLLOW_STRATEGIES = {"independent": False, "dependent": True}
"""Adversary strategy names that say whether the aliens follow one leader (dependent: every
alien but the first active one follows the nearest other, the world's follow mode)."""


MAX_ENGAGED = 10_000
"""Agents of one side in an engagement (the paper's largest side: 30)."""


def _engagement_count(state: Mapping[str, float], name: str, file: str | None) -> int:
    value = state.get(name)
    if value is None or not float(value).is_integer() or not 1 <= value <= MAX_ENGAGED:
        raise ConfigError(f"an Explore engagement needs a whole number {name} >= 1, got "
                          f"{value!r}", file=file, key=f"state.{name}",
                          suggestion=f"list {name} under fit.integer")
    return int(value)


def _alien_plan(game: Any, actions: Any, adversary_path: Sequence[str]
                ) -> tuple[str, bool, str | None]:
    """(mode, dependent, target strategy) of the aliens from their strategy per level."""
    mode, dependent, target = "attack", False, None
    scores = actions.adversary_scores
    for level, name in zip(game.levels, adversary_path, strict=True):
        if scores is not None and level.name == scores.level:
            target = name
        elif name in ALIEN_MODE_STRATEGIES:
            mode = ALIEN_MODE_STRATEGIES[name]
        elif name in ALIEN_FOLLOW_STRATEGIES:
            dependent = ALIEN_FOLLOW_STRATEGIES[name]
        else:
            known = ", ".join([*ALIEN_MODE_STRATEGIES, *ALIEN_FOLLOW_STRATEGIES])
            raise ConfigError(f"an Explore engagement cannot play adversary strategy {name!r}",
                              file=game.source, key=f"levels.{level.name}.adversary.{name}",
                              suggestion=f"it plays {known} and the strategies of the level "
                              "whose adversary picks targets")
    return mode, dependent, target


@dataclass
class Sides:
    """The deciders bound to one episode's world (kept on it as ``world.sides``)."""

    method: Any = None  # a method plugin (gutlab.explore.methods.Method), or None if scripted
    context: Any = None  # its DecisionContext
    explorer_schedule: Schedule = EVERY_STEP
    alien_policy: Any = None  # a per-episode alien policy object, or None
    alien_schedule: Schedule = EVERY_STEP
    alien_perception: float = 0.0
    team: ScriptedTeam | None = None
    aliens: ScriptedAliens | None = None
    alien_rng: np.random.Generator | None = None  # the aliens' own stream (None: the loop's)
    explorer_rng: np.random.Generator | None = None  # the explorers' decisions' own stream
    grouper: Callable[[WorldView], Sequence[tuple[int, ...]]] | None = None  # the method's
    #   groups for this episode (Method.grouper), or None: method.groups each step
    row_extra: dict[str, Any] = field(default_factory=dict)
    view: WorldView | None = None  # this step's view, shared by its deciders


def _aliens_sense(view: WorldView, perception: float) -> tuple[np.ndarray, np.ndarray]:
    """What the aliens sense: (alien ids, explorer ids) of every pair in action with centres
    within ``perception``, sorted by alien, then explorer (one order for one set of pairs)."""
    if view.pair_squares is not None:
        return nearby.pairs_in(view.pair_squares.T, perception, view.alien_alive,
                               view.explorer_alive, distances=view.pair_distances.T)
    explorers = np.flatnonzero(view.explorer_alive)
    aliens = np.flatnonzero(view.alien_alive)
    j, i = nearby.pairs_within(view.alien_pos[aliens], view.explorer_pos[explorers],
                               perception)
    return aliens[j], explorers[i]


def _aliens_sensed(view: WorldView, perception: float) -> bytes:
    """What the aliens sense (:func:`_aliens_sense`) as bytes equal between two views of one
    world exactly when the sensed pairs are: the (m, n) mask of the pairs when the view has
    the world's matrix (no pair list made), else the pairs' alien and explorer ids."""
    if view.pair_squares is None or not perception >= 0:
        alien, explorer = _aliens_sense(view, perception)
        return alien.tobytes() + b"|" + explorer.tobytes()
    within = view.pair_distances.T <= perception  # pairs_in's mask, without its nonzero
    within &= view.alien_alive[:, None]
    within &= view.explorer_alive[None, :]
    return within.tobytes()


class ExploreDomain(Domain):
    """Explorers vs aliens in a pymunk arena (see the module docstring)."""

    name = "explore"
    summary = "Explore (brief §2-§7): explorers reach a treasure past aliens, pymunk physics"
    observables = vocabulary.OBSERVABLES
    features = vocabulary.FEATURES
    actions = {**vocabulary.ALLY_ACTIONS,
               **{f"adversary {k}": v for k, v in vocabulary.ADVERSARY_ACTIONS.items()}}

    measures = ENGAGE_MEASURES

    # -- configuration ----------------------------------------------------------------------
    def check(self, scenario: Mapping[str, Any], method: Mapping[str, Any], *, game: Any,
              scenario_file: str | None = None, method_file: str | None = None) -> None:
        self._bind(scenario_from_mapping(scenario, file=scenario_file), method, game)

    def _bind(self, sc: Scenario, method: Mapping[str, Any], game: Any,
              predictor_rng: np.random.Generator | None = None) -> dict[str, Any]:
        """The method plugin, its context, the alien policy and schedules for a scenario."""
        from gutlab.explore.decide import (
            DecisionContext,
            check_tree,
            load_method_config,
            load_named_game,
            resolve_predictor,
        )
        from gutlab.explore.methods import alien_policy
        from gutlab.registry import registry

        settings = {k: v for k, v in method.items() if k not in METHOD_META_KEYS}
        config = load_method_config({"name": str(method["name"]), **settings})
        plugin = registry("method").get(config.name)
        if getattr(plugin, "uses_tree", False):
            game = game if game is not None else load_named_game(config.game)
            check_tree(game)
        context = DecisionContext(config, game, resolve_predictor(sc.information),
                                  predictor_rng)
        raw = sc.raw
        return {
            "method": plugin, "context": context,
            "explorer_schedule": Schedule(every=sc.redecide_every,
                                          throttle=config.replan_every),
            "alien_policy": alien_policy(sc.alien_policy, raw)(),
            "alien_schedule": Schedule(every=int((raw.get("decisions") or {})
                                                 .get("alien_redecide_every", 0))),
            "alien_perception": float((raw.get("aliens") or {}).get("perception", 0.0)),
            "row_extra": {"method": config.name, "alien_policy": sc.alien_policy,
                          "information": sc.information},
        }

    def make_world(self, scenario: Mapping[str, Any], method: Mapping[str, Any], *,
                   game: Any, rng: np.random.Generator, record: bool = False,
                   source: str | None = None) -> ExploreWorld:
        sc = scenario_from_mapping(scenario, file=source)
        # common random numbers (brief §7 E2): the world, the aliens, the information model
        # and the explorers' own draws each have a stream, so a predictor's draws cannot shift
        # anything else: one seed's complete / linear / polynomial rows differ only by what
        # the estimates change
        world_rng, alien_rng, predictor_rng, explorer_rng = rng.spawn(4)
        bound = self._bind(sc, method, game, predictor_rng)
        world = ExploreWorld(sc, world_rng)
        grouper = getattr(bound["method"], "grouper", None)
        world.sides = Sides(**bound, alien_rng=alien_rng, explorer_rng=explorer_rng,
                            grouper=grouper() if grouper is not None else None)
        return world

    # -- the decision loop ------------------------------------------------------------------
    def groups(self, world: ExploreWorld) -> list[Decider]:
        from gutlab.explore.decide import perceived_by

        view = world.view()
        world.sides.view = view
        out = []
        if world.sides.aliens is not None:
            out.append(Decider("aliens", None, EVERY_STEP))
        elif world.sides.alien_policy is not None:
            lost = (len(view.explorer_alive) - int(np.count_nonzero(view.explorer_alive)),
                    len(view.alien_alive) - int(np.count_nonzero(view.alien_alive)))
            out.append(Decider("aliens", (lost, _aliens_sensed(view,
                                                               world.sides.alien_perception)),
                               world.sides.alien_schedule))
        if world.sides.team is not None:
            out.append(Decider("team", None, EVERY_STEP))
            return out
        groups = (world.sides.grouper or world.sides.method.groups)(view)
        world.deciding_groups += len(groups)
        for members, aliens in zip(groups, perceived_by(view, groups), strict=True):
            out.append(Decider(members, aliens, world.sides.explorer_schedule, idle=not aliens))
        return out

    def decide(self, world: ExploreWorld, decider: Decider, rng: np.random.Generator) -> Any:
        view = world.sides.view
        if decider.key == "aliens":
            if world.sides.aliens is not None:
                return world.sides.aliens(view, rng)
            return world.sides.alien_policy(view, rng=world.sides.alien_rng or rng)
        if world.sides.team is not None:
            return list(world.sides.team(view, rng))
        return world.sides.method.order(decider.key, decider.perceives, view,
                                        rng=world.sides.explorer_rng or rng,
                                        context=world.sides.context)

    def idle(self, world: ExploreWorld, decider: Decider) -> GroupOrder:
        from gutlab.explore.decide import patrol

        return patrol(decider.key)

    def apply(self, world: ExploreWorld, decisions: Sequence[Fresh]) -> None:
        orders: list[GroupOrder] = []
        for decider, decision, fresh in decisions:
            if decider.key == "aliens":
                if fresh:
                    world.set_alien_actions(decision)
            elif decider.key == "team":
                orders.extend(decision)
            else:
                orders.append(decision)
                if fresh and not decider.idle:
                    world.engaged_decisions += 1
                    world.attack_decisions += decision.posture == "attack"
                    world.groups_decided += decision.groups
                    path = getattr(decision.decision, "path", None)
                    if path is not None:
                        label = ">".join(path)
                        world.decision_mix[label] = world.decision_mix.get(label, 0) + 1
        world.set_orders(orders)

    def step(self, world: ExploreWorld) -> None:
        world.step()

    def done(self, world: ExploreWorld) -> bool:
        return world.done

    def clock(self, world: ExploreWorld) -> tuple[int, int]:
        return world.step_count, world.scenario.max_steps

    # -- results ----------------------------------------------------------------------------
    def row(self, world: ExploreWorld) -> dict[str, Any]:
        return episode_row(world, **world.sides.row_extra)

    def snapshot(self, world: ExploreWorld) -> Any:
        from gutlab.explore.render import snapshot

        return snapshot(world)

    def render(self, scenario: Mapping[str, Any], method: Mapping[str, Any], *, game: Any,
               rng: np.random.Generator, png: str, gif: str | None, frames: int) -> None:
        from gutlab.explore.render import render as draw

        draw(scenario, method, game=game, rng=rng, png=png, gif=gif, frames=frames)

    def run(self, scenario: Mapping[str, Any], method: Mapping[str, Any], *, game: Any,
            rng: np.random.Generator, progress: Callable[[int, int], None] | None = None,
            on_step: Callable[[ExploreWorld], None] | None = None,
            source: str | None = None) -> dict[str, Any]:
        """One episode from composed config mappings; ``on_step(world)`` sees the world after
        every step (the renderer records it), ``source`` names the scenario file in errors."""
        world = self.make_world(scenario, method, game=game, rng=rng, source=source)
        return Episode(self, world, rng=rng).run(progress=progress, on_step=on_step)

    # -- engagements ------------------------------------------------------------------------
    def engagement_state(self, scenario: Mapping[str, Any]
                         ) -> Mapping[str, tuple[float, float]]:
        sc = scenario_from_mapping(scenario, file=getattr(scenario, "file", None))
        return {"n": (1.0, float(MAX_ENGAGED)), "m": (1.0, float(MAX_ENGAGED)),
                "e_e": (0.0, float(sc.explorers.energy)), "e_a": (0.0, float(sc.aliens.energy))}

    def engage(self, scenario: Mapping[str, Any], state: Mapping[str, float],
               ally_path: Sequence[str], adversary_path: Sequence[str],
               rng: np.random.Generator, steps: int, *, game: Any) -> dict[str, float]:
        """One engagement (see :meth:`gutlab.domain.Domain.engage`) in the scenario's world.

        ``n`` explorers start in the scenario's patrol formation at its start, ``m`` aliens
        uniformly in a box of half side :data:`ENGAGE_SPREAD` around a point
        :data:`ENGAGE_GAP` ahead, which is the treasure (the aliens guard it); energies are
        the state's ``e_e`` and ``e_a`` (the other state variables are the scenario's own).
        The explorers act as one group on the fixed ally path (its actions; the target rule
        is applied again whenever the set of active aliens changes); every alien plays the
        fixed adversary strategies (mode, target rule, dependence: see
        :data:`ALIEN_MODE_STRATEGIES`). The world's own step runs until its outcome or
        ``steps`` steps.
        """
        from gutlab.explore.decide import check_tree, observe
        from gutlab.explore.decide import order as order_of

        sc = scenario_from_mapping(scenario, file=getattr(scenario, "file", None))
        actions = check_tree(game)
        file = game.source
        if len(ally_path) != len(game.levels) or len(adversary_path) != len(game.levels):
            raise ConfigError("an engagement needs one strategy per level for each side",
                              file=file, key="levels")
        mode, dependent, target_strategy = _alien_plan(game, actions, adversary_path)
        n, m = (_engagement_count(state, "n", file), _engagement_count(state, "m", file))
        heading = sc.treasure - sc.start
        norm = float(np.hypot(*heading))
        heading = heading / norm if norm > 0 else np.array([0.0, 1.0])
        centre = np.clip(sc.start + heading * ENGAGE_GAP, 0.0, sc.arena)
        sc = replace(sc, max_steps=int(steps), goal=replace(sc.goal, position=centre),
                     explorers=replace(sc.explorers, count=n),
                     aliens=replace(sc.aliens, count=m, spawn=replace(
                         sc.aliens.spawn, center=centre,
                         half_size=np.array([ENGAGE_SPREAD, ENGAGE_SPREAD]))))
        world_rng, side_rng = rng.spawn(2)
        world = ExploreWorld(sc, world_rng)
        e, a = world.explorers, world.aliens
        for team, key, full in ((e, "e_e", sc.explorers.energy), (a, "e_a", sc.aliens.energy)):
            if key in state:
                team.energy[:] = min(max(float(state[key]), 0.0), full)
        energy0, hp0 = e.energy.copy(), e.hp.copy()
        measured: dict[str, float] = {}
        kept: dict[str, Any] = {}

        def team(view: WorldView, _rng: np.random.Generator) -> list[GroupOrder]:
            members = tuple(int(i) for i in np.flatnonzero(view.explorer_alive))
            aliens = tuple(int(j) for j in np.flatnonzero(view.alien_alive))
            key = (members, aliens)
            if kept.get("team_key") != key and members and aliens:
                seen = observe(game, actions, members, view, aliens)
                if not measured:
                    measured.update({k: v for k, v in seen.state.items() if "." in k})
                kept["team_key"] = key
                kept["orders"] = [order_of(game, actions, members, seen,
                                           SimpleNamespace(path=tuple(ally_path)))]
            return kept.get("orders", [])

        def aliens(view: WorldView, _rng: np.random.Generator) -> Any:
            active_e = np.flatnonzero(view.explorer_alive)
            active_a = np.flatnonzero(view.alien_alive)
            key = (tuple(active_e.tolist()), tuple(active_a.tolist()))
            if kept.get("alien_key") == key or not active_e.size or not active_a.size:
                return None
            kept["alien_key"] = key
            target = -1
            if target_strategy is not None:
                target = _aliens_target(view, actions.adversary_scores, target_strategy,
                                        active_e, active_a, file)
            modes = np.full(m, mode, dtype=object)
            if dependent:
                modes[active_a[1:]] = "follow"
            return {"mode": list(modes), "target": [target] * m}

        world.sides = Sides(team=team, aliens=aliens, alien_rng=side_rng)
        Episode(self, world, rng=side_rng).run()
        return {
            "won": 1.0 if world.outcome == "win" else 0.0,
            "energy_cost": float(np.sum(energy0 - e.energy)),
            "hp_cost": float(np.sum(hp0 - e.hp)),
            "aliens_out": float(np.sum(world.aliens_out)),
            "explorers_lost": float(np.sum(world.explorers_lost)),
            "steps": float(world.step_count),
            **measured,
        }


def _aliens_target(view: WorldView, scores: Any, strategy: str, explorers: np.ndarray,
                   aliens: np.ndarray, file: str | None) -> int:
    """The explorer the aliens' target strategy picks among the active ones (the tree's
    rule: scores over the explorers' features, seen from the explorers' centroid)."""
    from gutlab.explore import actions as vocabulary

    pos = view.explorer_pos[explorers]
    centroid = pos.mean(axis=0)
    gaps = np.linalg.norm(pos[:, None, :] - view.alien_pos[aliens][None, :, :],
                          axis=2).min(axis=1)
    members = vocabulary.candidates(explorers, pos, view.explorer_energy[explorers],
                                    view.explorer_hp[explorers],
                                    np.full(len(explorers), view.explorer_unit_attack_cost),
                                    gaps, centroid)
    picked = vocabulary.pick(scores, members, file=file)
    return int(explorers[picked[strategy]]) if strategy in picked else -1
