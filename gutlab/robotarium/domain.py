"""The Robotarium domain (brief §8): explorers vs aliens on the official Robotarium step.

:class:`RobotariumDomain`, registered as ``robotarium`` (entry-point group ``gutlab.domain``).
The world is :class:`gutlab.robotarium.episode._Episode` (the model is described there). One
decider, the explorer team, decides in the engine's loop (:class:`gutlab.domain.Episode`) when
the set of sensed aliens changes and at least every ``replan_every`` steps while aliens are
sensed; with none sensed it patrols to the treasure.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from gutlab.domain import Decider, Domain, Episode, Fresh
from gutlab.errors import ConfigError
from gutlab.robotarium.episode import (
    ACTIONS,
    OBSERVABLES,
    _check_game,
    _Episode,
    _load_default_game,
)
from gutlab.robotarium.methods import method_spec
from gutlab.robotarium.scenario import scenario_config


def _source(mapping: Mapping[str, Any], group: str) -> str:
    name = mapping.get("name") if isinstance(mapping, Mapping) else None
    return f"{group}/{name}.yaml" if name else group


class RobotariumDomain(Domain):
    """Explorers vs aliens on the Robotarium: barrier certificates, the official V2 step."""

    name = "robotarium"
    summary = ("Robotarium (brief §8): GRITS robots, barrier certificates, the official "
               "V2 step and its error counts")
    observables = OBSERVABLES
    actions = ACTIONS

    def check(self, scenario: Mapping[str, Any], method: Mapping[str, Any], *, game: Any,
              scenario_file: str | None = None, method_file: str | None = None) -> None:
        sc = scenario_config(scenario, source=scenario_file or _source(scenario, "scenario"))
        spec = method_spec(method, source=method_file or _source(method, "method"))
        if game is None and spec.plugin.needs_game:
            raise ConfigError("the gut method needs the scenario's game tree, got none",
                              key="game", suggestion=f"game={sc.game}")
        _check_game(game if game is not None else _load_default_game(sc.game), sc)

    def make_world(self, scenario: Mapping[str, Any], method: Mapping[str, Any], *,
                   game: Any, rng: np.random.Generator, record: bool = False) -> _Episode:
        if not isinstance(rng, np.random.Generator):
            raise ConfigError("rng must be a numpy.random.Generator (seeds are explicit)",
                              key="rng", suggestion="numpy.random.default_rng(seed)")
        sc = scenario_config(scenario, source=_source(scenario, "scenario"))
        spec = method_spec(method, source=_source(method, "method"))
        return _Episode(sc, spec, game, rng, record=record)

    def groups(self, world: _Episode) -> Sequence[Decider]:
        sensed = world.sense()
        return [Decider("team", sensed, world.schedule, idle=not sensed)]

    def decide(self, world: _Episode, decider: Decider, rng: np.random.Generator) -> Any:
        return world.choose(decider.perceives)

    def apply(self, world: _Episode, decisions: Sequence[Fresh]) -> None:
        for decider, strategy, fresh in decisions:
            world.adopt(strategy, decider.perceives, fresh)

    def step(self, world: _Episode) -> None:
        world.step(world.steps)

    def done(self, world: _Episode) -> bool:
        return world.ended or world.steps >= world.sc.max_steps

    def clock(self, world: _Episode) -> tuple[int, int]:
        return world.steps, world.sc.max_steps

    def row(self, world: _Episode) -> dict[str, Any]:
        return world.row()

    def run(self, scenario: Mapping[str, Any], method: Mapping[str, Any], *, game: Any,
            rng: np.random.Generator, progress: Callable[[int, int], None] | None = None,
            ) -> dict[str, Any]:
        """One Robotarium episode's row. ``game`` is the loaded tree of the scenario's
        ``game`` (required for ``gut``; random and greedy load ``conf/game/<game>.yaml`` when
        it is None). The row holds no wall-clock value: the same inputs and seed give an
        identical row."""
        world = self.make_world(scenario, method, game=game, rng=rng)
        return Episode(self, world, rng=rng).run(progress=progress)

    def render(self, scenario: Mapping[str, Any], method: Mapping[str, Any], *, game: Any,
               rng: np.random.Generator, png: str, gif: str | None, frames: int = 6) -> None:
        """Run the episode and draw it to scale: a PNG grid of ``frames`` evenly spaced
        frames and, if ``gif`` is given, an animated GIF of the whole episode."""
        from gutlab.robotarium.render import draw_episode

        if frames < 1:
            raise ConfigError(f"frames must be at least 1, got {frames}", key="frames")
        world = self.make_world(scenario, method, game=game, rng=rng, record=True)
        row = Episode(self, world, rng=rng).run()
        for path in (png, gif):
            if path:
                Path(path).parent.mkdir(parents=True, exist_ok=True)
        draw_episode(world.sc, world.record, row, png=png, gif=gif, frames=frames)
