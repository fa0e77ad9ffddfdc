"""The contract between the engine and a simulated world: :class:`Domain`, and the one episode
loop (:class:`Episode`) that every domain's episodes run in.

A domain is a class registered under the entry-point group ``gutlab.domain`` (``gutlab list
domain`` shows them); a scenario file names its domain with ``profile: NAME``. In the shape of
VMAS's ``BaseScenario``, a domain builds a world from a scenario and says, step by step, who
decides (:meth:`Domain.groups`), what a fresh decision is (:meth:`Domain.decide`, typically:
observe the tree's state variables, solve the tree, read the chosen strategies' actions),
how decisions become actions (:meth:`Domain.apply`) and how the world advances
(:meth:`Domain.step`), and finally what the episode's row says (:meth:`Domain.row`).

The loop owns *when* decisions are made, for every domain alike. Each step it asks the domain
for its deciders (:class:`Decider`: a key, what it perceives, a
:class:`~gutlab.schedule.Schedule`)
and keeps each decider's last decision until

- the decider is new (no decision kept under its key), or
- what it perceives changed, once its decision is ``schedule.throttle`` steps old; at once
  when the change is to or from *idle* (nothing perceived: the domain's idle action, which
  costs no solve), or
- its decision is ``schedule.every`` steps old (0: never), unless it is idle.

The job's generator is the only source of randomness and is handed to every call that may
draw; ``progress(steps, max_steps)`` is called after every step.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from gutlab.schedule import Schedule


@dataclass(frozen=True)
class Decider:
    """One decision maker this step: a group of agents deciding together, or a whole side.

    ``key`` names it across steps (a group's member ids); a decision is kept under its key.
    ``perceives`` is what its decision is made on (hashable; a change makes it due).
    ``idle``: it perceives nothing to decide about, so :meth:`Domain.idle` acts for it.
    """

    key: Hashable
    perceives: Hashable
    schedule: Schedule
    idle: bool = False


Fresh = tuple[Decider, Any, bool]
"""What :meth:`Domain.apply` receives per decider: the decider, its decision (kept or new)
and whether the decision is new this step."""


class Domain:
    """A simulated world the engine can run episodes in (subclass it and register it).

    Class attributes document the domain for ``gutlab list domain`` and for game authors:
    ``observables`` (the state variables :meth:`decide` can fill: a game declares those it
    reads), ``features`` (per-strategy values a level's ``observe`` can name) and ``actions``
    (the action vocabulary a strategy's ``action:`` mapping may use), each name with a line
    saying what it means.
    """

    name: ClassVar[str] = ""
    summary: ClassVar[str] = ""
    observables: ClassVar[Mapping[str, str]] = {}
    features: ClassVar[Mapping[str, str]] = {}
    actions: ClassVar[Mapping[str, str]] = {}
    measures: ClassVar[Mapping[str, str]] = {}
    """What :meth:`engage` returns, each with what it means (a level's ``measure:``)."""

    # -- configuration ----------------------------------------------------------------------
    def check(self, scenario: Mapping[str, Any], method: Mapping[str, Any], *, game: Any,
              scenario_file: str | None = None, method_file: str | None = None) -> None:
        """Everything :meth:`make_world` checks, without building anything (``gutlab
        validate`` and a sweep's check of each configuration call it); raise ConfigError."""

    def make_world(self, scenario: Mapping[str, Any], method: Mapping[str, Any], *,
                   game: Any, rng: np.random.Generator, record: bool = False) -> Any:
        """A fresh world for one episode (``record``: keep what :meth:`snapshot` needs)."""
        raise NotImplementedError

    # -- the decision loop ------------------------------------------------------------------
    def groups(self, world: Any) -> Sequence[Decider]:
        """Who decides this step, in the order their decisions are made."""
        raise NotImplementedError

    def decide(self, world: Any, decider: Decider, rng: np.random.Generator) -> Any:
        """A fresh decision for ``decider`` (it perceives something)."""
        raise NotImplementedError

    def idle(self, world: Any, decider: Decider) -> Any:
        """The decision of a decider that perceives nothing to decide about (no solve)."""
        return None

    def apply(self, world: Any, decisions: Sequence[Fresh]) -> None:
        """Turn this step's decisions (kept and new) into the world's actions."""
        raise NotImplementedError

    def step(self, world: Any) -> None:
        """Advance the world one step."""
        raise NotImplementedError

    def done(self, world: Any) -> bool:
        """Whether the episode has ended (an outcome, or the step limit)."""
        raise NotImplementedError

    def clock(self, world: Any) -> tuple[int, int]:
        """(steps done, the step limit), for progress reports."""
        raise NotImplementedError

    # -- results ----------------------------------------------------------------------------
    def row(self, world: Any) -> dict[str, Any]:
        """The episode's result row (no wall-clock value: the same seed gives the same row)."""
        raise NotImplementedError

    def snapshot(self, world: Any) -> Any:
        """What a renderer draws of the world now (a copy)."""
        return None

    def render(self, scenario: Mapping[str, Any], method: Mapping[str, Any], *, game: Any,
               rng: np.random.Generator, png: str, gif: str | None, frames: int) -> None:
        """Play one episode and draw it (``gutlab render``); optional."""
        raise NotImplementedError(f"the {self.name!r} domain cannot render yet")

    # -- engagements (gutlab fit) -----------------------------------------------------------
    def engage(self, scenario: Mapping[str, Any], state: Mapping[str, float],
               ally_path: Sequence[str], adversary_path: Sequence[str],
               rng: np.random.Generator, steps: int, *, game: Any) -> Mapping[str, float]:
        """One short episode from a tree state, both sides playing fixed strategies.

        ``state`` holds the tree's state variables (n, m, energies ...), ``ally_path`` and
        ``adversary_path`` one strategy name per level of ``game`` (the tree); the world runs
        at most ``steps`` steps. Returns the :attr:`measures` (what a level's payoff claims to
        predict) and, under the tree's ``level.strategy.binding`` keys, the values of its
        observed bindings measured at the start. ``gutlab fit`` estimates payoffs from them.
        """
        from gutlab.errors import ConfigError

        raise ConfigError(f"domain {self.name!r} offers no engagements", key="profile",
                          suggestion="gutlab fit needs a domain with engage(); "
                          "gutlab list domain shows them")

    def engagement_state(self, scenario: Mapping[str, Any]
                         ) -> Mapping[str, tuple[float, float]] | None:
        """The state variables an engagement in ``scenario`` plays, each with the range the
        world can play (``gutlab fit`` refuses a design range outside it, rather than letting
        the world clamp or ignore it); None: not declared, nothing is checked."""
        return None

    # -- running ----------------------------------------------------------------------------
    def run(self, scenario: Mapping[str, Any], method: Mapping[str, Any], *, game: Any,
            rng: np.random.Generator, progress: Callable[[int, int], None] | None = None,
            ) -> dict[str, Any]:
        """One episode from composed config mappings to its row: what ``gutlab run`` calls."""
        world = self.make_world(scenario, method, game=game, rng=rng)
        return Episode(self, world, rng=rng).run(progress=progress)


class Episode:
    """The one episode loop (see the module docstring); steppable for renderers and tests."""

    def __init__(self, domain: Domain, world: Any, *, rng: np.random.Generator) -> None:
        if not isinstance(rng, np.random.Generator):
            raise TypeError("rng must be a numpy.random.Generator (seeds are explicit)")
        self.domain, self.world, self.rng = domain, world, rng
        self.steps = 0
        self._kept: dict[Hashable, tuple[int, Hashable, bool, Any]] = {}

    @property
    def done(self) -> bool:
        return self.domain.done(self.world)

    def _due(self, entry: tuple[int, Hashable, bool, Any], decider: Decider) -> bool:
        made, perceived, was_idle, _ = entry
        changed = perceived != decider.perceives
        if not changed and decider.idle:
            return False  # an unchanged idle decision: nothing to refresh
        urgent = changed and (decider.idle or was_idle)  # no solve to save
        return bool(decider.schedule.due(self.steps - made, changed, urgent))

    def decide(self) -> None:
        """Consult every decider; each keeps its decision unless it is due."""
        domain, world = self.domain, self.world
        kept: dict[Hashable, tuple[int, Hashable, bool, Any]] = {}
        decisions: list[Fresh] = []
        for decider in domain.groups(world):
            entry = self._kept.get(decider.key)
            fresh = entry is None or self._due(entry, decider)
            if fresh:
                decision = (domain.idle(world, decider) if decider.idle
                            else domain.decide(world, decider, self.rng))
                entry = (self.steps, decider.perceives, decider.idle, decision)
            kept[decider.key] = entry
            decisions.append((decider, entry[3], fresh))
        self._kept = kept
        domain.apply(world, decisions)

    def step(self) -> None:
        """Decide, then advance the world one step."""
        self.decide()
        self.domain.step(self.world)
        self.steps += 1

    def run(self, *, progress: Callable[[int, int], None] | None = None,
            on_step: Callable[[Any], None] | None = None) -> dict[str, Any]:
        """Step to the end; ``on_step(world)`` sees the world after every step."""
        while not self.done:
            self.step()
            if progress is not None:
                progress(*self.domain.clock(self.world))
            if on_step is not None:
                on_step(self.world)
        return self.domain.row(self.world)

    def row(self) -> dict[str, Any]:
        """The row of the episode so far."""
        return self.domain.row(self.world)


def domain(name: str) -> Domain:
    """The registered domain ``name`` (entry-point group ``gutlab.domain``), instantiated."""
    from gutlab.registry import registry

    found = registry("domain").get(name)
    return found() if isinstance(found, type) else found
