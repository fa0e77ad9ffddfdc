"""The Explore episode loop: perception triggers decisions, the world executes them.

The decision layer is injected: ``decider(view, rng) -> list[GroupOrder]`` for the explorers
and ``alien_decider(view, rng) -> per-alien actions`` for the aliens. That keeps the world
testable with scripted deciders and lets any method plugin drive it;
:func:`method_decider` and :func:`alien_policy_decider` bind the real plugins
(``gutlab.explore.decide.Planner`` and ``gutlab.explore.methods.alien_policy``) by name.

When decisions happen is decided in one place, :mod:`gutlab.explore.schedule`: the episode
consults both deciders on every step (aliens first) and each keeps its last decision until
its schedule says otherwise. Explorer groups (the ``Planner``) re-decide when what they
perceive changes (throttled by ``method.replan_every``) and every
``decisions.redecide_every`` steps if that is non-zero; the aliens re-pick when any alien's
perception of explorers changes or an agent is lost, and every
``decisions.alien_redecide_every`` steps if non-zero (a random or GUT alien keeps its own
pick while what it senses is unchanged, for as long). Each fresh explorer order is one
communication round for its group if it has several members (see the world's rules).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from gutlab.explore.metrics import episode_row
from gutlab.explore.scenario import Scenario, load_scenario, scenario_from_mapping
from gutlab.explore.schedule import NEVER, Schedule
from gutlab.explore.types import GroupOrder, WorldView
from gutlab.explore.world import ExploreWorld

Decider = Callable[[WorldView, np.random.Generator], Sequence[GroupOrder]]
"""Explorer decision: a view and the job's generator in, the team's group orders out.

Called on every step; a decider keeps an order by handing back the same object (a new
object, even with the same content, is a new decision and communication round)."""

AlienDecider = Callable[[WorldView, np.random.Generator], Any]
"""Alien decision, called on every step: per-alien actions in any shape
:func:`normalise_alien_actions` accepts, or None to keep the current ones."""


class Episode:
    """A steppable episode (for renderers and tests); :func:`run_episode` runs one to the end."""

    def __init__(
        self,
        scenario: Scenario,
        decider: Decider,
        alien_decider: AlienDecider | None = None,
        *,
        rng: np.random.Generator,
        max_steps: int | None = None,
    ) -> None:
        if not isinstance(rng, np.random.Generator):
            raise TypeError("rng must be a numpy.random.Generator (seeds are explicit)")
        if max_steps is not None:
            from dataclasses import replace

            scenario = replace(scenario, max_steps=int(max_steps))
        self.scenario = scenario
        self.decider = decider
        self.alien_decider = alien_decider
        self.rng = rng
        self.world = ExploreWorld(scenario, rng)

    @property
    def done(self) -> bool:
        return self.world.done

    def decide(self) -> None:
        """Consult the deciders (aliens first); each decides itself whether to decide anew."""
        view = self.world.view()
        if self.alien_decider is not None:
            self.world.set_alien_actions(self.alien_decider(view, self.rng))
        self.world.set_orders(list(self.decider(view, self.rng)))

    def step(self) -> None:
        """Consult the deciders, then advance the world one step."""
        if self.world.outcome is None:
            self.decide()
        self.world.step()

    def row(self, **extra: Any) -> dict[str, Any]:
        """The metrics row of the episode so far."""
        return episode_row(self.world, **extra)


def run_episode(
    scenario: Scenario,
    decider: Decider,
    alien_decider: AlienDecider | None = None,
    *,
    rng: np.random.Generator,
    max_steps: int | None = None,
    on_step: Callable[[ExploreWorld], None] | None = None,
    **row_extra: Any,
) -> dict[str, Any]:
    """Run one episode to its outcome and return its metrics row.

    ``rng`` is the only source of randomness (spawn, patrol phases, and whatever the deciders
    draw); ``row_extra`` (e.g. ``seed=3, method="gut_fc"``) is copied into the row.
    ``on_step`` sees the world after every step (rendering, logging).
    """
    episode = Episode(scenario, decider, alien_decider, rng=rng, max_steps=max_steps)
    while not episode.done:
        episode.step()
        if on_step is not None:
            on_step(episode.world)
    return episode.row(**row_extra)


# --- binding the decision plugins by name -------------------------------------------------


def method_decider(
    method: str,
    config: Mapping[str, Any] | None = None,
    *,
    tree: Any = None,
    predictor: Any = "complete",
    redecide_every: int = 0,
) -> Decider:
    """The decision layer bound to one method for one episode: a per-episode ``Planner``
    (kept orders and the explorers' schedule; ``redecide_every`` is the scenario's
    ``decisions.redecide_every``)."""
    from gutlab.explore.decide import Planner

    planner = Planner({"name": method, **dict(config or {})}, tree=tree, predictor=predictor,
                      redecide_every=redecide_every)

    def planned(view: WorldView, rng: np.random.Generator) -> Sequence[GroupOrder]:
        return planner(view, rng=rng)

    planned.planner = planner  # type: ignore[attr-defined]
    return planned


def alien_policy_decider(policy: str, config: Mapping[str, Any] | None = None) -> AlienDecider:
    """An alien policy bound by name for one episode: one policy object, consulted on the
    aliens' schedule (see the module docstring).

    ``config`` is the scenario mapping: the aliens' perception and ``retreat_hp`` and the
    ``decisions.alien_redecide_every`` knob come from it (see :func:`alien_policy`).
    """
    from gutlab.explore.methods import alien_policy

    decide = alien_policy(policy, config)()
    config = config or {}
    perception = float((config.get("aliens") or {}).get("perception", 0.0))
    schedule = Schedule(every=int((config.get("decisions") or {}).get("alien_redecide_every", 0)))
    last: dict[str, Any] = {"step": None}

    def decider(view: WorldView, rng: np.random.Generator) -> Any:
        seen = _aliens_sense(view, perception)
        lost = (int(np.sum(~view.explorer_alive)), int(np.sum(~view.alien_alive)))
        changed = (last["step"] is None or lost != last["lost"]
                   or not np.array_equal(seen, last["seen"]))
        age = NEVER if last["step"] is None else view.step - last["step"]
        last["lost"] = lost
        if not schedule.due(age, changed):
            return None
        last.update(step=view.step, seen=seen)
        return decide(view, rng=rng)

    decider.policy = decide  # type: ignore[attr-defined]
    return decider


METHOD_META_KEYS = ("name", "profile")
"""Keys of a composed method mapping that name it rather than configure it."""


def run_configured(
    scenario: Mapping[str, Any],
    method: Mapping[str, Any],
    *,
    game: Any = None,
    rng: np.random.Generator,
    source: str | None = None,
    on_step: Callable[[ExploreWorld], None] | None = None,
) -> dict[str, Any]:
    """One episode from composed config mappings, deciders bound by name: the one place that
    builds them, so ``gutlab run`` (:func:`gutlab.explore.profile.run`) and the renderer play
    the same episode for a seed. ``source`` names the scenario file in config errors."""
    sc = scenario_from_mapping(scenario, file=source)
    name = str(method["name"])
    settings = {k: v for k, v in method.items() if k not in METHOD_META_KEYS}
    decider = method_decider(name, settings, tree=game, predictor=sc.information,
                             redecide_every=sc.redecide_every)
    aliens = alien_policy_decider(sc.alien_policy, sc.raw)
    return run_episode(
        sc,
        decider,
        aliens,
        rng=rng,
        on_step=on_step,
        method=name,
        alien_policy=sc.alien_policy,
        information=sc.information,
    )


def _aliens_sense(view: WorldView, perception: float) -> np.ndarray:
    """(m, n) bool: alien j senses explorer i (both in action, centres within perception)."""
    diff = view.explorer_pos[:, None, :] - view.alien_pos[None, :, :]
    d = np.sqrt(np.einsum("ijk,ijk->ij", diff, diff))
    both = view.explorer_alive[:, None] & view.alien_alive[None, :]
    return ((d <= perception) & both).T


def run(
    scenario: str | Scenario,
    method: str,
    seed: int = 0,
    *,
    method_config: Mapping[str, Any] | None = None,
    alien_policy: str | None = None,
) -> dict[str, Any]:
    """One seeded episode with the real plugins: load, bind, run, row (with seed and method).

    The alien policy defaults to the scenario's ``alien_policy``; the alien policy's config is
    the scenario mapping (it needs the aliens' ranges), the method's is ``method_config``.
    """
    sc = load_scenario(scenario) if isinstance(scenario, str) else scenario
    method_config = {k: v for k, v in dict(method_config or {}).items() if k != "name"}
    if seed is None:
        raise ValueError("seed must be given (seeds are explicit)")
    rng = np.random.default_rng(seed)
    policy = alien_policy if alien_policy is not None else sc.alien_policy
    return run_episode(
        sc,
        method_decider(method, method_config, predictor=sc.information,
                       redecide_every=sc.redecide_every),
        alien_policy_decider(policy, sc.raw),
        rng=rng,
        seed=seed,
        method=method,
        alien_policy=policy,
    )


# --- scripted deciders (tests, benchmarks, baselines without game theory) -----------------


def scripted_decider(posture: str = "attack", groups: int = 1) -> Decider:
    """The whole team as one group against the nearest perceived alien (none: patrol).

    A fully communicating team with a fixed posture; no game is solved. Deterministic. The
    order is kept (the same object) while its members and target stay the same.
    """
    kept: list[GroupOrder] = []

    def decider(view: WorldView, rng: np.random.Generator) -> Sequence[GroupOrder]:
        members = tuple(int(i) for i in np.flatnonzero(view.explorer_alive))
        if not members:
            return []
        ep = view.explorer_pos[list(members)]
        ap = view.alien_pos
        d = np.linalg.norm(ep[:, None, :] - ap[None, :, :], axis=2)
        d[:, ~view.alien_alive] = np.inf
        seen = d <= view.perception
        target = -1
        if seen.any():
            target = int(np.argmin(np.where(seen, d, np.inf).min(axis=0)))
        order = GroupOrder(members, posture, target, groups)
        if kept != [order]:
            kept[:] = [order]
        return list(kept)

    return decider


def scripted_aliens(mode: str = "attack") -> AlienDecider:
    """Every alien does ``mode`` against its nearest explorer. Deterministic."""

    def decider(view: WorldView, rng: np.random.Generator) -> list[str]:
        return [mode] * len(view.alien_pos)

    return decider
