"""The Explore episode loop: perception triggers decisions, the world executes them.

The decision layer is injected: ``decider(view, rng) -> list[GroupOrder]`` for the explorers
and ``alien_decider(view, rng) -> per-alien actions`` for the aliens. That keeps the world
testable with scripted deciders and lets any method plugin drive it;
:func:`method_decider` and :func:`alien_policy_decider` bind the real plugins
(``gutlab.explore.decide.Planner`` and ``gutlab.explore.methods.alien_policy``) by name.

When decisions happen (brief §5 [code]: "recomputed when the set of perceived aliens
changes"): explorers decide at the first step, whenever any explorer's set of perceived
active aliens changes, whenever an explorer is lost, whenever an ordered target goes out of
action, and every ``decisions.redecide_every`` steps if that is non-zero. Aliens re-pick when
their own perception of explorers changes, when an alien or explorer is lost, and every
``decisions.alien_redecide_every`` steps if non-zero. Each explorer decision round is one
communication round for every multi-member group (see the world's rules).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from gutlab.explore.metrics import episode_row
from gutlab.explore.scenario import Scenario, load_scenario
from gutlab.explore.types import GroupOrder, WorldView
from gutlab.explore.world import ExploreWorld

Decider = Callable[[WorldView, np.random.Generator], Sequence[GroupOrder]]
"""Explorer decision: a view and the job's generator in, the team's group orders out.

A decider with the attribute ``schedule = "every_step"`` is called on every step (it keeps
and throttles its own orders, like the decision layer's ``Planner``); any other is called
only when a decision is due (see the module docstring)."""

AlienDecider = Callable[[WorldView, np.random.Generator], Any]
"""Alien decision: per-alien actions in any shape :func:`normalise_alien_actions` accepts."""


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
        self._seen_e: np.ndarray | None = None
        self._seen_a: np.ndarray | None = None
        self._lost_e = -1
        self._lost_a = -1
        self._last_e = 0
        self._last_a = 0
        self._every_step = getattr(decider, "schedule", "on_change") == "every_step"

    @property
    def done(self) -> bool:
        return self.world.done

    def _perception(self) -> tuple[np.ndarray, np.ndarray]:
        w = self.world
        e, a = w.explorers, w.aliens
        d = w.distances()
        both = e.active[:, None] & a.active[None, :]
        return (d <= e.side.perception) & both, (d.T <= a.side.perception) & both.T

    def decide(self) -> None:
        """Run whichever deciders are due this step (see the module docstring)."""
        w = self.world
        seen_e, seen_a = self._perception()
        lost_e = int(np.sum(~w.explorers.active))
        lost_a = int(np.sum(~w.aliens.active))
        step = w.step_count
        sc = self.scenario
        target_gone = any(
            o.target >= 0 and not w.aliens.active[o.target]
            for o in w.orders
            if o.target < len(w.aliens.hp)
        )
        explorers_due = (
            self._every_step
            or self._seen_e is None
            or not np.array_equal(seen_e, self._seen_e)
            or lost_e != self._lost_e
            or target_gone
            or (sc.redecide_every and step - self._last_e >= sc.redecide_every)
        )
        aliens_due = self.alien_decider is not None and (
            self._seen_a is None
            or not np.array_equal(seen_a, self._seen_a)
            or lost_a != self._lost_a
            or lost_e != self._lost_e
            or (sc.alien_redecide_every and step - self._last_a >= sc.alien_redecide_every)
        )
        view = w.view() if (explorers_due or aliens_due) else None
        if aliens_due:
            w.set_alien_actions(self.alien_decider(view, self.rng))
            self._last_a = step
            self._seen_a = seen_a
            self._lost_a = lost_a
        if explorers_due:
            w.set_orders(list(self.decider(view, self.rng)))
            self._last_e = step
            self._seen_e = seen_e
        self._lost_e = lost_e

    def step(self) -> None:
        """Decide if due, then advance the world one step."""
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
) -> Decider:
    """The decision layer bound to one method for one episode.

    A per-episode ``Planner`` (kept orders, its own re-decision throttle), called every step.
    """
    from gutlab.explore.decide import Planner

    planner = Planner({"name": method, **dict(config or {})}, tree=tree, predictor=predictor)

    def planned(view: WorldView, rng: np.random.Generator) -> Sequence[GroupOrder]:
        return planner(view, rng=rng)

    planned.schedule = "every_step"  # type: ignore[attr-defined]
    planned.planner = planner  # type: ignore[attr-defined]
    return planned


def alien_policy_decider(policy: str, config: Mapping[str, Any] | None = None) -> AlienDecider:
    """An alien policy bound by name, resolved once per episode.

    Each call decides with a fresh policy object (as ``alien_orders`` does), so the episode's
    schedule alone decides how often aliens re-pick.
    """
    from gutlab.explore.methods import alien_policy

    make = alien_policy(policy, config)

    def decider(view: WorldView, rng: np.random.Generator) -> Any:
        return make()(view, rng=rng)

    return decider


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
        method_decider(method, method_config, predictor=sc.information),
        alien_policy_decider(policy, sc.raw),
        rng=rng,
        seed=seed,
        method=method,
        alien_policy=policy,
    )


# --- scripted deciders (tests, benchmarks, baselines without game theory) -----------------


def scripted_decider(posture: str = "attack", groups: int = 1) -> Decider:
    """The whole team as one group against the nearest perceived alien (none: patrol).

    A fully communicating team with a fixed posture; no game is solved. Deterministic.
    """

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
        return [GroupOrder(members, posture, target, groups)]

    return decider


def scripted_aliens(mode: str = "attack") -> AlienDecider:
    """Every alien does ``mode`` against its nearest explorer. Deterministic."""

    def decider(view: WorldView, rng: np.random.Generator) -> list[str]:
        return [mode] * len(view.alien_pos)

    return decider
