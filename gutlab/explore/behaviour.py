"""Behaviour execution: turning team orders and alien actions into goal points each step.

Why a separate layer: the decision side says *what* (posture, target, number of groups); this
module says *where every body should go now*, which is geometry (formations, anchors, slot
assignment, routes) rather than game theory. The world then turns goals into velocities.

Explorer groups (one :class:`~gutlab.explore.types.GroupOrder` each):

- the members are split into ``groups`` energy-balanced sub-groups
  (:func:`~gutlab.explore.partition.split_by_energy`);
- **patrol** (target -1, or the target no longer active): the order keeps an *anchor* that
  runs along the obstacle-free route toward the treasure at the explorers' speed but never more
  than ``formations.lead`` ahead of the members' centroid; each sub-group holds the patrol
  layout around the anchor, sub-groups side by side ``group_offset`` apart;
- **defend** (a live target, posture defend): the same, in the defend layout, with the anchor
  advancing at ``defend_advance`` of the speed;
- **attack** (a live target, posture attack): each sub-group forms a triangle whose apex sits
  ``attack_standoff`` from the target, sub-groups approaching from directions ``group_angle``
  degrees apart.

The episode ends at the win, so nothing is planned after it.

Slots are given to members by the greedy nearest-free-slot rule when a sub-group's mode or
membership changes, and kept until then, so formations do not reshuffle every step.
Retreating explorers head back to the start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from gutlab.explore import nearby
from gutlab.explore.formations import assign_greedy, layout, place
from gutlab.explore.navigation import Navigator
from gutlab.explore.partition import split_by_energy
from gutlab.explore.scenario import Scenario
from gutlab.explore.team import Team
from gutlab.explore.types import GroupOrder

_PATROL, _DEFEND, _ATTACK = "patrol", "defend", "attack"

ALIEN_MODES = ("patrol", "attack", "defend", "follow", "flee")
"""What an alien policy may ask of an alien; ``target`` is an explorer id or -1 (nearest)."""
PATROL, ATTACK, DEFEND, FOLLOW, FLEE = range(5)
"""The codes of :data:`ALIEN_MODES` in the world's ``alien_mode`` array."""


class WorldState(Protocol):
    """What this layer reads from the world (an ``ExploreWorld``), declared here because the
    world imports this module and must not be imported back."""

    scenario: Scenario
    navigator: Navigator
    explorers: Team
    aliens: Team
    plan: TeamPlan
    step_count: int
    alien_home: np.ndarray
    alien_axis: np.ndarray
    alien_phase: np.ndarray
    alien_mode: np.ndarray

    def pair_distances(self) -> np.ndarray | None: ...


@dataclass
class SubGroup:
    """Members of one sub-group and their cached slot assignment."""

    members: np.ndarray
    index: int
    assigned_mode: str | None = None
    assigned_members: tuple[int, ...] = ()
    assignment: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))


@dataclass
class OrderState:
    """One order's execution state: its sub-groups and its travelling anchor."""

    order: GroupOrder
    subgroups: list[SubGroup]
    anchor: np.ndarray
    waypoint: np.ndarray | None = None
    planned_at: int = -(10**9)
    members: np.ndarray = field(init=False, repr=False)  # the order's members as an array

    def __post_init__(self) -> None:
        self.members = np.asarray(self.order.members, dtype=int)


@dataclass
class TeamPlan:
    """Execution state of all current orders (rebuilt at each decision round)."""

    orders: list[OrderState]

    @classmethod
    def empty(cls) -> TeamPlan:
        return cls(orders=[])

    @classmethod
    def build(
        cls, world: WorldState, orders: list[GroupOrder], previous: TeamPlan | None = None
    ) -> TeamPlan:
        """Split every order into sub-groups by energy and start its anchor at the centroid.

        A sub-group whose members are unchanged from ``previous`` keeps its slot assignment,
        and an order whose members are unchanged keeps its anchor, so a new target or posture
        does not make the formation reshuffle or jump.
        """
        e = world.explorers
        old_subs: dict[tuple[int, ...], SubGroup] = {}
        old_anchor: dict[tuple[int, ...], OrderState] = {}
        for state in previous.orders if previous is not None else []:
            old_anchor[tuple(state.order.members)] = state
            for sub in state.subgroups:
                old_subs[tuple(int(i) for i in sub.members)] = sub
        states = []
        for order in orders:
            members = np.asarray(order.members, dtype=int)
            parts = split_by_energy(members, e.energy[members], order.groups)
            subs = []
            for g, part in enumerate(parts):
                sub = old_subs.get(tuple(part))
                if sub is None or sub.index != g:
                    sub = SubGroup(np.asarray(part, dtype=int), g)
                subs.append(sub)
            kept = old_anchor.get(tuple(order.members))
            if kept is not None:
                state = OrderState(order, subs, kept.anchor, kept.waypoint, kept.planned_at)
            else:
                state = OrderState(order, subs, _centroid(e.pos[members]))
            states.append(state)
        return cls(orders=states)


class WaypointCache:
    """Per-agent next waypoints on obstacle-free routes, re-planned only when needed.

    Planning costs pymunk segment queries, so an agent re-plans when its goal moved more than
    a few units, when it reached its waypoint, or every ``replan_every`` steps (staggered by
    agent id so the work spreads over steps). Segments whose bounding box touches no
    obstacle are never planned at all.
    """

    def __init__(self, n: int) -> None:
        self.waypoint = np.zeros((n, 2))
        self.goal = np.full((n, 2), np.inf)
        self.direct = np.ones(n, dtype=bool)
        self.planned_at = np.full(n, -(10**9), dtype=int)

    def waypoints(
        self,
        nav: Navigator,
        pos: np.ndarray,
        goals: np.ndarray,
        radius: float,
        alive: np.ndarray,
        step: int,
        every: int,
    ) -> np.ndarray:
        """The point each agent should head for this step."""
        out = goals.copy()
        risky = nav.maybe_blocked(pos, goals) & alive
        if not np.count_nonzero(risky):
            return out
        ids = np.flatnonzero(risky)
        moved = np.linalg.norm(goals[ids] - self.goal[ids], axis=1) > 3.0
        reached = (~self.direct[ids]) & (
            np.linalg.norm(pos[ids] - self.waypoint[ids], axis=1) < 1.0
        )
        due = (step - self.planned_at[ids]) >= every
        for i in ids[moved | reached | due]:
            wp = nav.next_waypoint(pos[i], goals[i], radius)
            self.direct[i] = bool(wp[0] == goals[i][0] and wp[1] == goals[i][1])
            self.waypoint[i] = wp
            self.goal[i] = goals[i]
            self.planned_at[i] = step
        indirect = ids[~self.direct[ids]]
        out[indirect] = self.waypoint[indirect]
        return out


def _centroid(points: np.ndarray) -> np.ndarray:
    """``points.mean(axis=0)`` without its overhead: the same sum and division."""
    return points.sum(axis=0) / len(points)


def _unit(v: np.ndarray) -> np.ndarray:
    norm = float(np.hypot(v[0], v[1]))
    return np.array([1.0, 0.0]) if norm < 1e-12 else v / norm


def _rotate(v: np.ndarray, degrees: float) -> np.ndarray:
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _anchor_waypoint(world: WorldState, state: OrderState) -> np.ndarray:
    """Next point on the anchor's route to the treasure (cached like agents' routes)."""
    nav, goal = world.navigator, world.scenario.treasure
    if not nav.active:
        return goal
    stale = world.step_count - state.planned_at >= world.scenario.replan_every
    reached = state.waypoint is not None and np.linalg.norm(state.waypoint - state.anchor) < 1.0
    if state.waypoint is None or stale or reached:
        state.waypoint = nav.next_waypoint(state.anchor, goal, world.scenario.explorers.radius)
        state.planned_at = world.step_count
    return state.waypoint


def explorer_goals(world: WorldState, active: np.ndarray | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Goal point per explorer and whether it moves at its fleeing speed (``active``: the
    explorers' :attr:`Team.active` mask, if the caller has it)."""
    sc = world.scenario
    e = world.explorers
    forms = sc.formations
    goals = e.pos.copy()
    fast = e.retreated.copy()
    if np.count_nonzero(fast):
        np.copyto(goals, sc.start, where=fast[:, None])
    active = e.active if active is None else active
    a_dead, a_retreated = world.aliens.dead, world.aliens.retreated
    m = len(a_dead)

    def alien_active(j: int) -> bool:  # Team.active of one alien, without the whole mask
        return 0 <= j < m and not (a_dead[j] or a_retreated[j])
    step_len = sc.explorers.speed * sc.dt
    far = sc.arena - sc.explorers.radius  # the slots' upper clip, once a step
    for state in world.plan.orders:
        order = state.order
        members = state.members
        members = members[active[members]]
        if len(members) == 0:
            continue
        centroid = _centroid(e.pos[members])
        t = order.target
        engaged = alien_active(t)
        mode = order.posture if engaged and order.posture in (_ATTACK, _DEFEND) else _PATROL
        k = len(state.subgroups)
        if mode == _ATTACK:
            frames = []
            for sub in state.subgroups:
                own = order.target_of(sub.index)
                if not alien_active(own):
                    own = t  # its alien is out of action: join the order's target
                target = world.aliens.pos[own]
                heading = _unit(target - centroid)
                if own == t:  # sub-groups on one alien approach it from different sides
                    heading = _rotate(heading, (sub.index - (k - 1) / 2.0) * forms.group_angle)
                frames.append((target - heading * forms.attack_standoff, heading))
            name = order.formation or "triangle"
            spacing = forms.attack_spacing if order.spacing is None else order.spacing
        else:
            frac = (1.0 if mode == _PATROL else forms.defend_advance if order.advance is None
                    else order.advance)
            waypoint = _anchor_waypoint(world, state)
            to_wp = waypoint - state.anchor
            dist = float(np.hypot(to_wp[0], to_wp[1]))
            # _unit(to_wp) without a second hypot: to_wp / its norm (above _unit's 1e-12)
            heading = to_wp / dist if dist > 1e-9 else _unit(sc.treasure - centroid)
            anchor = state.anchor + heading * min(frac * step_len, dist)
            lag = anchor - centroid
            lag_len = float(np.hypot(lag[0], lag[1]))
            if lag_len > forms.lead:
                anchor = centroid + lag * (forms.lead / lag_len)
            if world.navigator.active:
                anchor = world.navigator.push_out(anchor[None, :])[0]
            state.anchor = anchor
            side = np.array([-heading[1], heading[0]])
            frames = [
                (anchor + side * (sub.index - (k - 1) / 2.0) * forms.group_offset, heading)
                for sub in state.subgroups
            ]
            if mode == _PATROL:
                name, spacing = "patrol", forms.patrol_spacing
            else:
                name = order.formation or forms.defend
                spacing = forms.defend_spacing if order.spacing is None else order.spacing
        for sub, (anchor_g, heading_g) in zip(state.subgroups, frames, strict=True):
            ids = sub.members[active[sub.members]]
            if len(ids) == 0:
                continue
            slots = place(layout(name, len(ids), spacing), anchor_g, heading_g)
            if world.navigator.active:
                slots = world.navigator.push_out(slots)
            slots = clip(slots, sc.explorers.radius, far)
            key = tuple(ids.tolist())
            if sub.assigned_mode != name or sub.assigned_members != key:
                sub.assignment = assign_greedy(e.pos[ids], slots)
                sub.assigned_mode, sub.assigned_members = name, key
            goals[ids] = slots[sub.assignment]
    return goals, fast


def clip(x: np.ndarray, low: float, high: np.ndarray) -> np.ndarray:
    """``np.clip(x, low, high)``: the same ``min(max(x, low), high)`` per element, without
    its dispatch."""
    return np.minimum(np.maximum(x, low), high)


def row_norms(x: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(x, axis=1)`` of a real (k, 2) array: its own expression (the squares'
    sum, then the root; a sum of two numbers is the one addition, in either order), without
    its dispatch or a reduction, which cost more than the numbers of a 25-agent team."""
    squares = x * x
    return np.sqrt(squares[:, 0] + squares[:, 1])


def alien_goals(world: WorldState, explorers_active: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray]:
    """Goal point per alien (vectorised over all aliens) and whether it moves at flee speed
    (``explorers_active``: the explorers' :attr:`Team.active` mask, if the caller has it).

    Each mode's goals are computed only when an alien is in that mode, for all aliens
    (elementwise: the same numbers), and copied in only for those in it. (``np.count_nonzero``
    answers ``mask.any()`` at a third of its cost on arrays this small.)"""
    sc = world.scenario
    beh = sc.alien_behaviour
    a, e = world.aliens, world.explorers
    m = len(a.hp)
    pos = a.pos
    if m == 0:
        return pos.copy(), np.zeros(0, dtype=bool)
    t = world.step_count * sc.dt
    goals = world.alien_home + world.alien_axis * (
        beh.patrol_amplitude
        * np.sin(2.0 * math.pi * t / beh.patrol_period + world.alien_phase)[:, None]
    )
    fast = np.zeros(m, dtype=bool)
    mode = world.alien_mode
    if explorers_active is None:
        explorers_active = e.active
    if len(e.hp) and np.count_nonzero(explorers_active):
        distances = world.pair_distances()  # the nearest active explorer:
        nearest, d_near = (nearby.nearest(pos, e.pos, explorers_active) if distances is None
                           else nearby.nearest_in(distances.T, explorers_active))
        sees = d_near <= sc.aliens.perception
        use_attack = mode == ATTACK
        use_defend = mode == DEFEND
        attacking = bool(np.count_nonzero(use_attack))
        defending = bool(np.count_nonzero(use_defend))
        if attacking or defending:
            target = a.target
            explicit = (target >= 0) & (target < len(e.hp))
            safe = np.where(explicit, target, 0)
            explicit &= explorers_active[safe]
            tgt = np.where(explicit, safe, nearest)
            has_target = explicit | sees
            goal_of = e.pos[tgt]
            vec = goal_of - pos
            # the step's matrix holds these very norms (the same differences and sum)
            dist = np.maximum(row_norms(vec) if distances is None
                              else distances[tgt, np.arange(m)], 1e-9)
            u = vec / dist[:, None]
            if attacking:
                use_attack &= has_target
                attacking = bool(np.count_nonzero(use_attack))
            if defending:
                use_defend &= has_target
                defending = bool(np.count_nonzero(use_defend))
        # each goal only for the aliens that take it (elementwise: the same numbers)
        if attacking:
            close = max(sc.explorers.radius + sc.aliens.radius + 0.5,
                        0.85 * beh.attack_distance)
            attack = np.where((dist > close)[:, None], goal_of - u * close, pos)
            np.copyto(goals, attack, where=use_attack[:, None])
        if defending:
            defend = np.where(
                (dist < beh.defend_min)[:, None],
                pos - u * (beh.defend_min - dist)[:, None],
                np.where((dist > beh.defend_max)[:, None], goal_of - u * beh.defend_max,
                         pos),
            )
            np.copyto(goals, defend, where=use_defend[:, None])
        retreated = a.retreated
        fleeing = mode == FLEE
        if np.count_nonzero(fleeing) or np.count_nonzero(retreated):
            use_flee = fleeing & sees
            retreat = retreated & a.alive & np.isfinite(d_near)
            flee_some, retreat_some = np.count_nonzero(use_flee), np.count_nonzero(retreat)
            if flee_some or retreat_some:
                away = pos - (e.pos[nearest] - pos) / np.maximum(d_near, 1e-9)[:, None] * (
                    sc.aliens.speed * sc.aliens.flee_factor * sc.dt * 5.0
                )
            if flee_some:  # (each copy only where it applies; the order of the copies kept)
                np.copyto(goals, away, where=use_flee[:, None])
                fast |= use_flee
            still = fleeing & ~sees
            if np.count_nonzero(still):
                np.copyto(goals, pos, where=still[:, None])
            if retreat_some:
                np.copyto(goals, away, where=retreat[:, None])
            fast |= retreated
    follow = mode == FOLLOW
    if np.count_nonzero(follow):
        follow &= a.active
        if np.count_nonzero(follow):
            leader, d_lead = nearby.nearest(pos, pos, a.active, skip_self=True)
            ok = follow & np.isfinite(d_lead)
            vec = pos[leader] - pos
            u = vec / np.maximum(d_lead, 1e-9)[:, None]
            trail = np.where((d_lead > beh.follow_distance)[:, None],
                             pos[leader] - u * beh.follow_distance, pos)
            np.copyto(goals, trail, where=ok[:, None])
    lo = sc.aliens.radius
    goals = clip(goals, lo, sc.arena - lo)
    if world.navigator.active:
        goals = world.navigator.push_out(goals)
    return goals, fast
