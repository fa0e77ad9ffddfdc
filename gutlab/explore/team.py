"""One side's agents as numpy arrays indexed by agent id, with their pymunk bodies.

A module of its own so the world and its behaviour layer (which the world imports) can both
name the type.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pymunk

from gutlab.explore.scenario import Side


@dataclass
class Team:
    """Per-agent state of one side, as numpy arrays indexed by agent id."""

    side: Side
    pos: np.ndarray
    energy: np.ndarray
    hp: np.ndarray
    dead: np.ndarray
    retreated: np.ndarray
    target: np.ndarray
    attacks: np.ndarray  # attacks made
    hits: np.ndarray  # attacks received
    moves: np.ndarray  # steps moved
    comms: np.ndarray  # communication rounds
    bodies: list[pymunk.Body]
    shapes: list[pymunk.Circle]

    @classmethod
    def create(cls, side: Side, pos: np.ndarray, space: pymunk.Space, category: int) -> Team:
        """Bodies at ``pos`` added to ``space``, full energy and HP."""
        n = len(pos)
        bodies, shapes = [], []
        for p in pos:
            body = pymunk.Body(1.0, math.inf)
            body.position = (float(p[0]), float(p[1]))
            shape = pymunk.Circle(body, side.radius)
            shape.friction = 0.0
            shape.elasticity = 0.0
            shape.filter = pymunk.ShapeFilter(categories=category)
            space.add(body, shape)
            bodies.append(body)
            shapes.append(shape)
        return cls(
            side=side,
            pos=np.array(pos, dtype=float),
            energy=np.full(n, side.energy),
            hp=np.full(n, side.hp),
            dead=np.zeros(n, dtype=bool),
            retreated=np.zeros(n, dtype=bool),
            target=np.full(n, -1, dtype=int),
            attacks=np.zeros(n, dtype=int),
            hits=np.zeros(n, dtype=int),
            moves=np.zeros(n, dtype=int),
            comms=np.zeros(n, dtype=int),
            bodies=bodies,
            shapes=shapes,
        )

    @property
    def alive(self) -> np.ndarray:
        return ~self.dead

    @property
    def active(self) -> np.ndarray:
        """Alive and not retreated: takes part in fights and decisions."""
        return ~self.dead & ~self.retreated

    @property
    def can_move(self) -> np.ndarray:
        return ~self.dead & (self.energy > 0)

    @property
    def can_attack(self) -> np.ndarray:
        return self.attack_ready(self.active)

    def attack_ready(self, active: np.ndarray) -> np.ndarray:
        """:attr:`can_attack` from the team's :attr:`active` mask (a caller that has it
        already saves a second one)."""
        return active & (self.energy >= self.side.costs.attack) & (self.energy > 0)
