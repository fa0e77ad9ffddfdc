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

ENGAGE_MEASURES = {
    "won": "1 if the explorers won (the treasure reached or every alien lost), else 0",
    "won_percent": "100 x won: the level-1 payoff's scale (w_scale 100)",
    "hp_kept": "HP the explorers keep, summed over them (what the level-2 payoff counts)",
    "hp_cost": "HP the explorers lost, summed over them",
    "energy_cost": "energy the explorers spent, summed over them",
    "aliens_lost": "aliens lost",
    "steps": "iterations the engagement lasted",
}
"""What a Robotarium engagement measures (:meth:`RobotariumDomain.engage`)."""
ALIEN_FOLLOW = {"follow": True, "retreat": False}
"""Adversary strategy names an engagement plays as every alien's mode for its whole length
(the episode otherwise redraws follow or retreat every ``mode_period`` steps)."""
ALIEN_POSTURES = ("attack", "defend")
"""Adversary strategy names of level 1 that the Robotarium world has no behaviour for (its
aliens only follow or retreat): an engagement plays them as nothing, so the level's columns
differ only by chance, which is what the world says about them."""
ENGAGE_METHOD = {"name": "random", "profile": "robotarium"}
"""The method the engagement's episode is built with; it never decides (the ally path is
fixed), it only satisfies the episode's constructor."""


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
    measures = ENGAGE_MEASURES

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

    def engagement_state(self, scenario: Mapping[str, Any]
                         ) -> Mapping[str, tuple[float, float]]:
        sc = scenario_config(scenario, source=_source(scenario, "scenario"))
        return {"e_e": (0.0, float(sc.explorers.energy)), "e_a": (0.0, float(sc.aliens.energy)),
                "hp_e": (0.0, float(sc.explorers.hp)), "hp_a": (0.0, float(sc.aliens.hp))}

    def engage(self, scenario: Mapping[str, Any], state: Mapping[str, float],
               ally_path: Sequence[str], adversary_path: Sequence[str],
               rng: np.random.Generator, steps: int, *, game: Any) -> dict[str, float]:
        """One engagement (see :meth:`gutlab.domain.Domain.engage`): the scenario's episode
        from its start, the explorers' energy and HP set to the state's ``e_e``, ``hp_e`` (the
        aliens' to ``e_a``, ``hp_a``), the explorers executing the fixed composite strategy
        whenever they sense an alien (patrolling otherwise, as in an episode), every alien in
        the fixed follow or retreat mode (:data:`ALIEN_FOLLOW`; level 1's attack and defend:
        :data:`ALIEN_POSTURES`), for at most ``steps`` iterations of the official step."""
        source = _source(scenario, "scenario")
        sc = scenario_config(scenario, source=source)
        world = _Episode(sc, method_spec(ENGAGE_METHOD, source="engagement"), game, rng)
        for name, count in (("n", world.n_e), ("m", world.n_a)):
            if name in state and float(state[name]) != count:
                raise ConfigError(f"a Robotarium engagement has the scenario's {count} "
                                  f"{'explorers' if name == 'n' else 'aliens'}, the state "
                                  f"says {name}={state[name]:g}", file=game.source,
                                  key=f"state.{name}",
                                  suggestion=f"game.state.{name}={count}, and no fit range "
                                  f"for {name}")
        strategy = tuple(ally_path)
        if strategy not in world.moves:
            raise ConfigError(f"{' > '.join(strategy)} is not a strategy of the game",
                              file=game.source, key="levels")
        follow = None
        for level, name in zip(game.levels, adversary_path, strict=True):
            if name in ALIEN_FOLLOW:
                follow = ALIEN_FOLLOW[name]
            elif name not in ALIEN_POSTURES:
                raise ConfigError(f"a Robotarium engagement cannot play adversary strategy "
                                  f"{name!r}", file=game.source,
                                  key=f"levels.{level.name}.adversary",
                                  suggestion=f"it plays {', '.join(ALIEN_FOLLOW)} "
                                  f"(and ignores {', '.join(ALIEN_POSTURES)})")
        st, n_e = world.state, world.n_e
        for key, values, side, full in (("e_e", st.energy, slice(0, n_e), sc.explorers.energy),
                                        ("e_a", st.energy, slice(n_e, None), sc.aliens.energy),
                                        ("hp_e", st.hp, slice(0, n_e), sc.explorers.hp),
                                        ("hp_a", st.hp, slice(n_e, None), sc.aliens.hp)):
            if key in state:
                values[side] = min(max(float(state[key]), 1e-9), full)
        energy0, hp0 = st.energy[:n_e].copy(), st.hp[:n_e].copy()
        last: frozenset[int] | None = None
        for t in range(int(steps)):
            if follow is not None:
                st.follow[:] = follow
            sensed = world.sense()
            if sensed != last:
                world.adopt(strategy if sensed else None, sensed, True)
                last = sensed
            if world.step(t):
                break
        hp = np.maximum(st.hp[:n_e], 0.0)
        return {
            "won": 1.0 if world.ended and world.outcome == "win" else 0.0,
            "won_percent": 100.0 if world.ended and world.outcome == "win" else 0.0,
            "hp_kept": float(hp.sum()),
            "hp_cost": float(np.sum(hp0 - hp)),
            "energy_cost": float(np.sum(energy0 - np.maximum(st.energy[:n_e], 0.0))),
            "aliens_lost": float(world.n_a - int(st.alive[n_e:].sum())),
            "steps": float(world.steps),
        }
