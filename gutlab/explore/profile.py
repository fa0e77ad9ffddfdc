"""The ``explore`` simulator profile: what ``gutlab run`` calls for an Explore scenario.

It glues the composed YAML (scenario and method mappings, the loaded game tree) to the
episode loop with the decision layer's plugins bound by name, so the CLI stays free of
domain knowledge and a test can run exactly what the CLI runs.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from gutlab.explore.episode import (
    METHOD_META_KEYS,
    alien_policy_decider,
    method_decider,
    run_configured,
)
from gutlab.explore.scenario import scenario_from_mapping
from gutlab.explore.world import ExploreWorld


def run(
    scenario: Mapping[str, Any],
    method: Mapping[str, Any],
    *,
    game: Any = None,
    rng: np.random.Generator,
    progress: Callable[[int, int], None] | None = None,
    source: str | None = None,
    on_step: Callable[[ExploreWorld], None] | None = None,
) -> dict[str, Any]:
    """One Explore episode from composed config mappings; returns its metrics row.

    ``game`` is the loaded GUT tree for tree-solving methods; ``progress(step, max_steps)``
    is called after every step; ``source`` names the scenario file in config errors;
    ``on_step(world)`` sees the world after every step (see :func:`run_configured`).
    """

    def after_step(world: ExploreWorld) -> None:
        if progress is not None:
            progress(world.step_count, world.scenario.max_steps)
        if on_step is not None:
            on_step(world)

    return run_configured(scenario, method, game=game, rng=rng, source=source,
                          on_step=after_step)


def render(
    scenario: Mapping[str, Any],
    method: Mapping[str, Any],
    *,
    game: Any = None,
    rng: np.random.Generator,
    png: str,
    gif: str | None = None,
    frames: int = 6,
) -> None:
    """Draw one episode (``gutlab render`` looks for ``render`` beside the profile's ``run``).

    A thin wrapper so matplotlib is imported only when rendering, never by ``gutlab run``.
    """
    from gutlab.explore.render import render as draw

    draw(scenario, method, game=game, rng=rng, png=png, gif=gif, frames=frames)


def check(
    scenario: Mapping[str, Any],
    method: Mapping[str, Any],
    *,
    game: Any = None,
    scenario_file: str | None = None,
    method_file: str | None = None,
) -> None:
    """Everything :func:`run` checks before its first step, without running (``gutlab
    validate`` and a sweep's check of each configuration call it)."""
    sc = scenario_from_mapping(scenario, file=scenario_file)
    name = str(method["name"])
    settings = {k: v for k, v in method.items() if k not in METHOD_META_KEYS}
    method_decider(name, settings, tree=game, predictor=sc.information)
    alien_policy_decider(sc.alien_policy, sc.raw)
