"""Reference policies, registered like any method and runnable in every domain.

They are how we check that a world rewards decisions: a team that ignores the aliens
(``patrol``) should not win a world built around engaging them, and a team that picks its
strategy uniformly at random (``random_posture``) sets the level any method that reasons must
beat. Each is one object that speaks both domains' method protocols (Explore: ``groups`` and
``order``; the Robotarium: ``choose``), with ``profile = "any"`` so that a method file can
name it from any scenario.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Pick:
    """A path chosen without solving the tree (what a row's decision mix counts)."""

    path: tuple[str, ...]


class _WholeTeam:
    """What both references share: every domain, the whole team decides together, no
    parameters."""

    profile = "any"
    communication = "full"
    needs_game = False
    defaults: Mapping[str, Any] = {}

    def groups(self, view: Any) -> list[tuple[int, ...]]:
        from gutlab.explore.decide import communication_groups

        return communication_groups(self.communication, view)


class Patrol(_WholeTeam):
    """Reference: never engage; the whole team patrols to the treasure whatever it senses."""

    decision = "patrol"
    uses_tree = False

    def order(self, members: tuple[int, ...], aliens: tuple[int, ...], view: Any, *,
              rng: np.random.Generator, context: Any) -> Any:
        from gutlab.explore.decide import patrol

        return patrol(members)

    def choose(self, observed: Mapping[str, float], strategies: Sequence[tuple[str, str]], *,
               game: Any, params: Mapping[str, Any], rng: np.random.Generator) -> None:
        return None  # the Robotarium team's patrol: no strategy


class RandomPosture(_WholeTeam):
    """Reference: a uniformly random strategy at every level, at every decision.

    Drawn from the job's generator and executed like a GUT path; the whole team decides
    together. In Explore it sees the aliens as they are (it reads no estimate but the
    targets' features, so no information model is consulted)."""

    decision = "random"
    uses_tree = True

    def order(self, members: tuple[int, ...], aliens: tuple[int, ...], view: Any, *,
              rng: np.random.Generator, context: Any) -> Any:
        from gutlab.explore.decide import check_tree, observe, order

        tree = context.tree
        path = tuple(level.ally.strategies[int(rng.integers(len(level.ally.strategies)))]
                     for level in tree.levels)
        observation = observe(tree, check_tree(tree), members, view,
                              np.asarray(aliens, dtype=int))
        return order(tree, check_tree(tree), members, observation, Pick(path))

    def choose(self, observed: Mapping[str, float], strategies: Sequence[tuple[str, str]], *,
               game: Any, params: Mapping[str, Any], rng: np.random.Generator) -> Any:
        # the composite strategies are the product of the levels' strategy sets, so a uniform
        # pick among them is a uniform pick at every level
        return strategies[int(rng.integers(len(strategies)))]


PATROL = Patrol()
RANDOM_POSTURE = RandomPosture()
