"""Explore episodes with scripted sides, for tests and benchmarks that exercise the world.

The real episodes (``gutlab run``) are :meth:`gutlab.explore.domain.ExploreDomain.run`. Here a
side is a plain callable consulted on every step: ``team(view, rng) -> list[GroupOrder]`` for
the explorers and ``aliens(view, rng) -> per-alien actions`` (or None to keep them) for the
aliens. Both run in the engine's one episode loop, :class:`gutlab.domain.Episode`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from gutlab.domain import Episode as Loop
from gutlab.explore import nearby
from gutlab.explore.domain import ExploreDomain, ScriptedAliens, ScriptedTeam, Sides
from gutlab.explore.scenario import Scenario
from gutlab.explore.types import GroupOrder, WorldView
from gutlab.explore.world import ExploreWorld

DOMAIN = ExploreDomain()


class Episode(Loop):
    """A steppable episode with scripted sides; :func:`run_episode` runs one to the end."""

    def __init__(self, scenario: Scenario, team: ScriptedTeam,
                 aliens: ScriptedAliens | None = None, *, rng: np.random.Generator,
                 max_steps: int | None = None) -> None:
        if not isinstance(rng, np.random.Generator):
            raise TypeError("rng must be a numpy.random.Generator (seeds are explicit)")
        if max_steps is not None:
            scenario = replace(scenario, max_steps=int(max_steps))
        self.scenario = scenario
        world = ExploreWorld(scenario, rng)
        world.sides = Sides(team=team, aliens=aliens)
        super().__init__(DOMAIN, world, rng=rng)


def run_episode(scenario: Scenario, team: ScriptedTeam, aliens: ScriptedAliens | None = None,
                *, rng: np.random.Generator, max_steps: int | None = None,
                on_step: Callable[[ExploreWorld], None] | None = None,
                **row_extra: Any) -> dict[str, Any]:
    """Run one scripted episode to its outcome and return its metrics row.

    ``rng`` is the only source of randomness; ``row_extra`` (e.g. ``seed=3``) is copied into
    the row; ``on_step`` sees the world after every step.
    """
    episode = Episode(scenario, team, aliens, rng=rng, max_steps=max_steps)
    episode.world.sides.row_extra = dict(row_extra)
    return episode.run(on_step=on_step)


def scripted_decider(posture: str = "attack", groups: int = 1) -> ScriptedTeam:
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
        # each alien's nearest member; the target is the alien seen closest (lowest id on ties)
        _, gap = nearby.nearest(view.alien_pos, ep, np.ones(len(ep), dtype=bool))
        gap = np.where(view.alien_alive & (gap <= view.perception), gap, np.inf)
        target = int(np.argmin(gap)) if np.isfinite(gap).any() else -1
        order = GroupOrder(members, posture, target, groups)
        if kept != [order]:
            kept[:] = [order]
        return list(kept)

    return decider


def scripted_aliens(mode: str = "attack") -> ScriptedAliens:
    """Every alien does ``mode`` against its nearest explorer. Deterministic."""

    def decider(view: WorldView, rng: np.random.Generator) -> list[str]:
        return [mode] * len(view.alien_pos)

    return decider
