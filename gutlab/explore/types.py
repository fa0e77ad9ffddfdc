"""The contract between the Explore world (physics, rules) and the decision layer (methods).

The world fills a :class:`WorldView` each step from its pymunk bodies; a method turns the view
into :class:`GroupOrder` s; the world's behaviour layer (formations, targets, groups) executes
them. Keeping this the only shared surface lets either side change without the other.
Arrays are numpy, indexed by agent id (explorers 0..n-1, aliens 0..m-1); dead agents stay in
the arrays with ``alive`` False.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

POSTURES = ("attack", "defend")


@dataclass(frozen=True)
class WorldView:
    """Everything the explorers could know this step; methods filter it by perception."""

    step: int
    explorer_pos: np.ndarray  # (n, 2)
    explorer_energy: np.ndarray  # (n,) percent of full
    explorer_hp: np.ndarray  # (n,) percent of full
    explorer_alive: np.ndarray  # (n,) bool: alive and not retreated
    alien_pos: np.ndarray  # (m, 2)
    alien_energy: np.ndarray  # (m,)
    alien_hp: np.ndarray  # (m,)
    alien_alive: np.ndarray  # (m,) bool
    alien_unit_attack_cost: np.ndarray  # (m,) percent energy per attack (true value)
    alien_unit_hp_cost: np.ndarray  # (m,) percent HP an alien loses per hit it takes
    alien_avg_hp_cost: np.ndarray  # (m,) HP the alien has lost so far (observable)
    explorer_radius: float
    alien_radius: float
    explorer_speed: float
    explorer_unit_attack_cost: float  # percent energy per attack
    perception: float  # explorer perception (sensing) radius
    communication: float  # explorer communication radius
    treasure: np.ndarray  # (2,)
    # (n, m) dx*dx + dy*dy of every explorer-alien pair and its square roots, read-only, in a
    # world small enough for dense matrices (None otherwise): the world's own, so that
    # perception needs no distance pass of its own (nearby.pairs_in). They hold for these
    # explorer_pos and alien_pos only: a view made with other positions (dataclasses.replace)
    # must set them to None
    pair_squares: np.ndarray | None = field(default=None, compare=False, repr=False)
    pair_distances: np.ndarray | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class GroupOrder:
    """One deciding group's team action.

    ``members`` are explorer ids; ``target`` is an alien id (or -1 when no alien is engaged,
    which means patrol toward the treasure); ``groups`` is how many sub-groups to split into.
    ``decision`` carries the solved tree (if any) for logging and rendering. ``formation``,
    ``spacing`` and ``advance`` are a strategy's actions (see :mod:`gutlab.explore.actions`);
    None means the scenario's ``formations`` value for the posture.
    """

    members: tuple[int, ...]
    posture: str  # one of POSTURES: the mode
    target: int
    groups: int = 1
    decision: object | None = field(default=None, compare=False)
    formation: str | None = None
    spacing: float | None = None
    advance: float | None = None
    also: tuple[int, ...] = ()  # the targets of sub-groups 2, 3, ... (attack), ranked

    def target_of(self, index: int) -> int:
        """Sub-group ``index``'s target: the order's, then ``also`` in turn, cycling."""
        targets = (self.target, *self.also)
        return targets[index % len(targets)]
