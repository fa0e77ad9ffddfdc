"""The Explore world: pymunk bodies, per-event costs, combat and the end of an episode.

The rules, in one place (every number comes from the :class:`~gutlab.explore.scenario.Scenario`):

**Bodies.** Explorers and aliens are pymunk discs (radius, speed from the scenario) in a
walled arena with static convex obstacles; pymunk resolves every contact, so no body passes
through an obstacle, a wall or another body, whatever its controller asks for (a step is
split into ``physics.substeps`` pymunk steps because contacts are found at their start). Each step a
controller turns the agent's goal point into a velocity of at most its speed (aliens that flee
or retreat move at ``speed * flee_factor``); the space then advances ``dt`` seconds.

**States.** An agent is *dead* when its HP reaches 0 (its body leaves the space). An alive
agent whose HP falls to ``retreat_hp`` or below *retreats* for good: explorers head back to the
start, aliens flee from the nearest explorer; a retreating agent no longer attacks and no
longer takes part in decisions, but it can still be hit while within range. An agent whose
energy reaches 0 *stops*: it neither moves nor attacks. An explorer is *lost* when it is dead,
retreated or out of energy; an alien is *out of action* ("killed" in the paper's figures) when
it is dead or retreated.

**Costs (per event, exactly as configured).** Moving: ``costs.move`` energy for every step on
which the agent was commanded to move. Communication: ``costs.communicate`` energy for every
member of a deciding group with more than one member, once per decision round, i.e. each time
the group adopts a fresh order (a lone explorer deciding for itself communicates with nobody;
an order the decision layer merely keeps is not a new round). Attacking: ``costs.attack`` energy per
attack made. Being attacked: the victim's ``costs.attacked`` HP per attack received. Energy
and HP never go below 0; an attack needs at least ``costs.attack`` energy left.

**Events per step.** The paper's costs are per event, and in the authors' Unity scene an
event is one physics frame (50 per second). A world step of ``dt`` seconds stands for
``events_per_step`` such frames (5 at dt = 0.1 s): every per-step count above (moves, attacks
made, attacks received) is that many events, each charged as configured. This keeps the
paper's per-second costs without simulating 50 frames per second.

**Combat (proximity and time in zone).** On every step, every alive, non-retreated agent with
enough energy attacks once if an alive enemy is within its ``attack_range``: its ordered
target when that one is in range, otherwise the nearest enemy in range. An explorer fires only
under an order that engages an alien (attack or defend with a target); a patrol order (target
-1: its group perceives no alien, or its method never engages) holds fire and is still hit.
All attacks of a step are simultaneous. Damage therefore grows with the time enemies spend
within range of each other, and the paper's asymmetry (aliens 3x as capable) is the ratio of
the HP costs.

**End.** *Loss*: every explorer is lost; checked first, so a step that loses the last
explorer is a loss whatever else happened on it (brief §5 [code]: a trial is lost exactly when
all explorers are lost). *Win*: the treasure is secured: an alive, non-retreated explorer is
within ``treasure.radius`` of it and no active alien is within ``treasure.guard_radius``.
*Stalemate*: ``stalemate_steps`` steps passed with no agent moving and no attack made (the
world can no longer change by itself); never a win. *Timeout*: ``max_steps`` steps passed
without any of these. The outcome is checked after each step.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
import pymunk
import pymunk.batch as pbatch

from gutlab.explore import behaviour, nearby
from gutlab.explore.behaviour import ALIEN_MODES, PATROL
from gutlab.explore.formations import patrol_slots, place
from gutlab.explore.navigation import Navigator, inside_any
from gutlab.explore.scenario import Scenario
from gutlab.explore.team import Team
from gutlab.explore.types import GroupOrder, WorldView

EXPLORER_CAT = 0b0001
ALIEN_CAT = 0b0010
OBSTACLE_CAT = 0b0100
WALL_CAT = 0b1000

_MODE_ALIASES = {
    "dependent": "follow",
    "independent": "attack",
    "hold": "defend",
    "retreat": "flee",
}


class ExploreWorld:
    """One Explore episode's world. Randomness only from the generator given to the constructor."""

    def __init__(self, scenario: Scenario, rng: np.random.Generator) -> None:
        self.scenario = scenario
        self.rng = rng
        self.step_count = 0
        self.outcome: str | None = None
        self.decisions = 0
        self.still_steps = 0  # consecutive steps with no movement and no attack
        # what the deciders did, for the row (filled by gutlab.explore.domain)
        self.deciding_groups = 0  # explorer deciding groups, summed over steps
        self.engaged_decisions = 0  # fresh decisions on perceived aliens
        self.attack_decisions = 0  # ... of which in the attack mode
        self.groups_decided = 0  # ... their sub-group counts, summed
        self.decision_mix: dict[str, int] = {}  # executed paths of fresh tree decisions
        self.sides: Any = None  # the deciders bound to this world (gutlab.explore.domain)
        self.space = pymunk.Space()
        self.space.gravity = (0.0, 0.0)
        self.space.iterations = scenario.physics_iterations
        self.space.collision_slop = scenario.collision_slop
        self._build_static()
        e, a = scenario.explorers, scenario.aliens
        self.navigator = Navigator(
            scenario.obstacles,
            scenario.arena,
            self.space,
            max_radius=max(e.radius, a.radius),
            clearance=scenario.clearance,
            obstacle_category=OBSTACLE_CAT,
        )
        self.explorers = Team.create(e, self._explorer_start(), self.space, EXPLORER_CAT)
        self.aliens = Team.create(a, self._alien_spawn(), self.space, ALIEN_CAT)
        # both teams' positions in one array (explorers, then aliens), each team's a view of
        # it: the step reads them at once and writes pymunk's back in one assignment
        self._positions = np.concatenate([self.explorers.pos, self.aliens.pos])
        self.explorers.pos = self._positions[:e.count]
        self.aliens.pos = self._positions[e.count:]
        self.alien_home = self.aliens.pos.copy()
        # the aliens' unit costs for every view: constants, shared read-only
        self._alien_attack_costs = np.full(a.count, a.costs.attack)
        self._alien_hp_costs = np.full(a.count, a.costs.attacked)
        self._alien_attack_costs.flags.writeable = self._alien_hp_costs.flags.writeable = False
        # per agent (explorers, then aliens): top speed, flee factor, and the shortest step
        # that counts as moving (1e-3 of a full step, as each team's expression gives it)
        counts = (e.count, a.count)
        self._top_speed = np.repeat([float(e.speed), float(a.speed)], counts)
        self._flee_factor = np.repeat([float(e.flee_factor), float(a.flee_factor)], counts)
        self._flee_speed = self._top_speed * self._flee_factor  # (top * 1.0 is top itself)
        self._least_move = np.repeat([1e-3 * e.speed * scenario.dt,
                                      1e-3 * a.speed * scenario.dt], counts)
        angle = rng.uniform(0.0, 2.0 * math.pi, a.count)
        self.alien_axis = np.column_stack([np.cos(angle), np.sin(angle)])
        self.alien_phase = rng.uniform(0.0, 2.0 * math.pi, a.count)
        self.alien_mode = np.full(a.count, PATROL, dtype=int)
        self.orders: list[GroupOrder] = []
        self._adopted: dict[tuple[int, ...], GroupOrder] = {}
        self.plan = behaviour.TeamPlan.empty()
        self._given: tuple[tuple[GroupOrder, ...], bytes] | None = None  # last set_orders input
        # the last communication round was on the given orders, one per member set: the very
        # same orders again make no round (nothing to charge, nothing to note)
        self._round_kept = False
        self._waypoints = behaviour.WaypointCache(e.count)
        self._alien_waypoints = behaviour.WaypointCache(a.count)
        self._index_bodies()
        self._pairs_at: bytes | tuple[bytes, bytes] | None = None  # positions the pair cache is of
        self._pair_squares: np.ndarray | None = None
        self._pair_distances: np.ndarray | None = None
        self.set_orders([], communicate=False)

    # --- construction ----------------------------------------------------------------------

    def _build_static(self) -> None:
        w, h = (float(x) for x in self.scenario.arena)
        static = self.space.static_body
        wall_filter = pymunk.ShapeFilter(categories=WALL_CAT)
        thickness = 5.0
        corners = [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]
        for i in range(4):
            (x0, y0), (x1, y1) = corners[i], corners[(i + 1) % 4]
            # walls sit just outside the arena so a body touching one is still inside
            nx, ny = (y1 - y0), -(x1 - x0)
            norm = math.hypot(nx, ny)
            off = (thickness * nx / norm, thickness * ny / norm)
            seg = pymunk.Segment(
                static, (x0 + off[0], y0 + off[1]), (x1 + off[0], y1 + off[1]), thickness
            )
            seg.friction = 0.0
            seg.filter = wall_filter
            self.space.add(seg)
        for poly in self.scenario.obstacles:
            shape = pymunk.Poly(static, [(float(x), float(y)) for x, y in poly])
            shape.friction = 0.0
            shape.filter = pymunk.ShapeFilter(categories=OBSTACLE_CAT)
            self.space.add(shape)

    def _explorer_start(self) -> np.ndarray:
        sc = self.scenario
        heading = sc.treasure - sc.start
        slots = place(
            patrol_slots(sc.explorers.count, sc.formations.patrol_spacing), sc.start, heading
        )
        return self._clip(self.navigator.push_out(slots), sc.explorers.radius)

    def _alien_spawn(self) -> np.ndarray:
        sc, beh = self.scenario, self.scenario.alien_behaviour
        m = sc.aliens.count
        pos = np.zeros((m, 2))
        todo = np.ones(m, dtype=bool)
        for _ in range(100):
            k = int(todo.sum())
            if k == 0:
                break
            pos[todo] = beh.spawn_center + self.rng.uniform(-1.0, 1.0, (k, 2)) * beh.spawn_half_size
            pos[todo] = self._clip(pos[todo], sc.aliens.radius)
            todo &= inside_any(pos, self.navigator.keepout) if self.navigator.active else False
        if todo.any():
            pos[todo] = self.navigator.push_out(pos[todo])
        return pos

    def _clip(self, points: np.ndarray, radius: float) -> np.ndarray:
        return np.clip(points, radius, self.scenario.arena - radius)

    def pair_squares(self) -> np.ndarray | None:
        """(n, m) ``dx*dx + dy*dy`` of every explorer-alien pair now (dead ones included), or
        None in a world too large for a dense matrix (:func:`nearby.dense_squares`).

        Combat, the next step's perception and the aliens' goals all look at the same
        positions (nothing moves between the end of a step and the next decisions), so the
        matrix is computed once per set of positions and shared, read-only.
        """
        at = (self._positions.tobytes() if self._shared_positions()
              else (self.explorers.pos.tobytes(), self.aliens.pos.tobytes()))
        if at != self._pairs_at:
            self._pair_squares = nearby.dense_squares(self.explorers.pos, self.aliens.pos)
            self._pair_distances = None
            self._pairs_at = at
        return self._pair_squares

    def pair_distances(self) -> np.ndarray | None:
        """The square roots of :meth:`pair_squares` (read-only, computed once as well)."""
        squares = self.pair_squares()
        if squares is not None and self._pair_distances is None:
            self._pair_distances = np.sqrt(squares)
            self._pair_distances.flags.writeable = False
        return self._pair_distances

    # --- the contract with the decision layer ----------------------------------------------

    def view(self) -> WorldView:
        """A snapshot for the decision layer (copies, or arrays shared read-only: a method
        cannot change the world)."""
        e, a = self.explorers, self.aliens
        sc = self.scenario
        distances = self.pair_distances()  # (and the squares they are the roots of)
        return WorldView(
            step=self.step_count,
            explorer_pos=e.pos.copy(),
            explorer_energy=e.energy.copy(),
            explorer_hp=e.hp.copy(),
            explorer_alive=e.active,  # a fresh mask each call: nothing to copy
            alien_pos=a.pos.copy(),
            alien_energy=a.energy.copy(),
            alien_hp=a.hp.copy(),
            alien_alive=a.active,
            alien_unit_attack_cost=self._alien_attack_costs,
            alien_unit_hp_cost=self._alien_hp_costs,
            alien_avg_hp_cost=sc.aliens.hp - a.hp,
            explorer_radius=sc.explorers.radius,
            alien_radius=sc.aliens.radius,
            explorer_speed=sc.explorers.speed,
            explorer_unit_attack_cost=sc.explorers.costs.attack,
            perception=sc.explorers.perception,
            communication=sc.explorers.communication,
            treasure=sc.treasure.copy(),
            pair_squares=self._pair_squares if distances is not None else None,
            pair_distances=distances,
        )

    def set_orders(self, orders: Sequence[GroupOrder], *, communicate: bool = True) -> None:
        """Adopt the explorers' team actions; one decision (and communication) round.

        Explorers named in no order (and members of orders naming unknown or inactive ids)
        fall back to one shared patrol group, so the world never idles for want of an order.
        """
        e = self.explorers
        active = e.active
        given = (tuple(orders), active.tobytes())
        if self._given is not None and len(given[0]) == len(self._given[0]) \
                and all(a is b for a, b in zip(given[0], self._given[0], strict=True)) \
                and given[1] == self._given[1]:
            # the very order objects of the last round on the same active explorers: the
            # same team action (only a communication round can be due)
            if communicate and not self._round_kept:
                self._communicate(orders, active)
            return
        self._given = given
        self._round_kept = False
        clean: list[GroupOrder] = []
        seen: set[int] = set()
        for order in orders:
            members = tuple(
                int(i) for i in order.members if 0 <= int(i) < len(active) and active[int(i)]
            )
            members = tuple(i for i in members if i not in seen)
            seen.update(members)
            if members:
                clean.append(replace(order, members=members, target=int(order.target),
                                     groups=max(1, int(order.groups)), decision=None))
        rest = tuple(i for i in active.nonzero()[0].tolist() if i not in seen)
        if rest:
            clean.append(GroupOrder(rest, "defend", -1, 1))
        if communicate:
            self._communicate(orders, active)
        if clean == self.orders:
            return  # same team action: keep formations, anchors and slot assignments
        self.orders = clean
        self.plan = behaviour.TeamPlan.build(self, clean, self.plan)
        e.target[:] = -1
        for state in self.plan.orders:
            for sub in state.subgroups:
                e.target[sub.members] = state.order.target_of(sub.index)

    def _communicate(self, orders: Sequence[GroupOrder], active: np.ndarray) -> None:
        """Charge one communication round to every multi-member group with a fresh order.

        An order object handed back unchanged (a decision layer keeping its earlier order)
        was not re-negotiated, so it costs nothing; any new order object is a decision round.
        """
        e = self.explorers
        cost = self.scenario.explorers.costs.communicate
        previous = self._adopted
        self._adopted = {}
        fresh = False
        for order in orders:
            key = tuple(map(int, order.members))
            self._adopted[key] = order
            if previous.get(key) is order:
                continue
            fresh = True
            ids = [i for i in key if 0 <= i < len(active) and active[i]]
            if len(ids) > 1:
                idx = np.asarray(ids, dtype=int)
                e.comms[idx] += 1
                e.energy[idx] = np.maximum(e.energy[idx] - cost, 0.0)
        self.decisions += int(fresh)
        # handed these very orders again, every one finds itself noted: no fresh round
        self._round_kept = len(self._adopted) == len(orders)

    def set_alien_actions(self, actions: Any) -> None:
        """Adopt the aliens' per-alien actions (see :func:`normalise_alien_actions`)."""
        if actions is None:
            return
        modes, targets = normalise_alien_actions(actions, len(self.aliens.hp))
        self.alien_mode = modes
        self.aliens.target = targets

    # --- physics and rules -----------------------------------------------------------------

    def step(self) -> None:
        """Advance one step: controllers, physics, movement costs, combat, states, outcome."""
        sc = self.scenario
        e, a = self.explorers, self.aliens
        dt = sc.dt
        # who is active stays so until the state pass after combat: one mask each, shared
        e_active, a_active = e.active, a.active
        e_goal, e_fast = behaviour.explorer_goals(self, e_active)
        a_goal, a_fast = behaviour.alien_goals(self, e_active)
        e_goal = self._route(e, e_goal, self._waypoints)
        a_goal = self._route(a, a_goal, self._alien_waypoints)
        # both teams at once (elementwise: the numbers each team's own pass gave)
        fast = np.concatenate([e_fast, a_fast])
        can_move = ~np.concatenate([e.dead, a.dead])  # Team.can_move of both teams
        can_move &= np.concatenate([e.energy, a.energy]) > 0
        vel, moving = _velocities(
            self._both_positions(), np.concatenate([e_goal, a_goal]),
            np.where(fast, self._flee_speed, self._top_speed),
            can_move, self._least_move, dt)
        self._physics(vel, dt)
        e_moving, a_moving = moving[:len(e.hp)], moving[len(e.hp):]
        k = sc.events_per_step
        for team, moved in ((e, e_moving), (a, a_moving)):  # written only where it moved:
            np.add(team.moves, k, out=team.moves, where=moved)  # the same sums, in place
            np.maximum(team.energy - k * team.side.costs.move, 0.0, out=team.energy,
                       where=moved)
        attacked = self._combat(e_active, a_active)
        self._update_states()
        self.step_count += 1
        still = not (np.count_nonzero(moving) or attacked)
        self.still_steps = self.still_steps + 1 if still else 0
        self._check_outcome()

    def _index_bodies(self) -> None:
        """Map pymunk's native body order to agent ids (after any body is added or removed).

        Velocities and positions then move between numpy and pymunk in one batch call each
        instead of one Python attribute access per body, which dominates large worlds.
        """
        ids = {}
        for k, body in enumerate(self.explorers.bodies + self.aliens.bodies):
            ids[body.id] = k
        buf = pbatch.Buffer()
        pbatch.get_space_bodies(self.space, pbatch.BodyFields.BODY_ID, buf)
        native = np.frombuffer(buf.int_buf(), dtype=np.uintp)
        self._perm = np.array([ids.get(int(i), -1) for i in native], dtype=int)
        self._records = np.zeros((len(native), 2))
        self._update = pbatch.Buffer()  # reads the records in place, step after step
        self._update.set_float_buf(self._records)
        self._buf = pbatch.Buffer()
        # per native slot of an agent's body: the agent's row in the concatenated velocities,
        # and whether it is an explorer (its id) or an alien (its id), fixed until bodies change
        self._known = self._perm >= 0
        agents = self._perm[self._known]
        n = len(self.explorers.hp)
        self._is_explorer = agents < n
        self._explorer_ids = agents[self._is_explorer]
        self._alien_ids = agents[~self._is_explorer] - n
        self._agents = agents
        self._all_known = bool(self._known.all())  # no body of another owner in the space
        # per explorer and per alien with a body, its native slot (positions read from there)
        known_slots = np.flatnonzero(self._known)
        self._explorer_slots = known_slots[np.flatnonzero(self._is_explorer)]
        self._alien_slots = known_slots[np.flatnonzero(~self._is_explorer)]

    def _physics(self, vel: np.ndarray, dt: float) -> None:
        """Set every body's velocity, step the space, read positions back."""
        known = self._known
        records = self._records
        if self._all_known:
            np.take(vel, self._agents, axis=0, out=records)
        else:  # the rows of other bodies stay the zeros they were made with
            records[known] = vel[self._agents]
        pbatch.set_space_bodies(self.space, pbatch.BodyFields.VELOCITY, self._update)
        sub = self.scenario.substeps
        for _ in range(sub):  # contacts are found at the start of a (sub)step: keep it short
            self.space.step(dt / sub)
        buf = self._buf
        buf.clear()
        pbatch.get_space_bodies(self.space, pbatch.BodyFields.POSITION, buf)
        pos = np.frombuffer(buf.float_buf(), dtype=float).reshape(-1, 2)
        if self._shared_positions():  # every agent's row at once
            self._positions[self._agents] = pos if self._all_known else pos[known]
        else:
            self.explorers.pos[self._explorer_ids] = pos[self._explorer_slots]
            self.aliens.pos[self._alien_ids] = pos[self._alien_slots]

    def _shared_positions(self) -> bool:
        """Whether the teams' positions are still views of the one array (a caller may have
        given a team a new array)."""
        return self.explorers.pos.base is self._positions \
            and self.aliens.pos.base is self._positions

    def _both_positions(self) -> np.ndarray:
        """Every agent's position, explorers then aliens (the shared array, read-only use)."""
        if self._shared_positions():
            return self._positions
        return np.concatenate([self.explorers.pos, self.aliens.pos])

    def _route(self, team: Team, goals: np.ndarray, cache: behaviour.WaypointCache) -> np.ndarray:
        if not self.navigator.active:
            return goals
        return cache.waypoints(
            self.navigator,
            team.pos,
            goals,
            team.side.radius,
            team.alive,
            self.step_count,
            self.scenario.replan_every,
        )

    def _combat(self, e_active: np.ndarray | None = None,
                a_active: np.ndarray | None = None) -> bool:
        """One step of attacks; whether any was made (``e_active``, ``a_active``: the teams'
        :attr:`Team.active` masks, if the caller has them)."""
        e, a = self.explorers, self.aliens
        n, m = len(e.hp), len(a.hp)
        if n == 0 or m == 0:
            return False
        reach = max(e.side.attack_range, a.side.attack_range)
        distances = self.pair_distances()
        if distances is not None:  # straight from the step's matrix: the same victims
            if not distances.min() <= reach:
                return False  # nobody within reach of an enemy: no attack, nothing changes
            e_can = e.can_attack if e_active is None else e.attack_ready(e_active)
            a_can = a.can_attack if a_active is None else a.attack_ready(a_active)
            engaging = e_can & (e.target >= 0)  # an order with no target holds fire
            e_victim = nearby.victims_in(distances, e.side.attack_range, engaging, a.alive,
                                         e.target)
            a_victim = nearby.victims_in(distances.T, a.side.attack_range, a_can,
                                         e.alive, a.target)
        else:
            ei, aj, d = nearby.close_pairs(e.pos, a.pos, reach)
            if len(ei) == 0:
                return False  # nobody within reach of an enemy: no attack, nothing changes
            engaging = e.can_attack & (e.target >= 0)
            e_victim = _pick_victims(ei, aj, d, e.side.attack_range, engaging, a.alive,
                                     e.target, n)
            by_alien = np.lexsort((ei, d, aj))
            a_victim = _pick_victims(aj[by_alien], ei[by_alien], d[by_alien],
                                     a.side.attack_range, a.can_attack, e.alive, a.target, m)
        e_hitting, a_hitting = e_victim >= 0, a_victim >= 0
        if not (np.count_nonzero(e_hitting) or np.count_nonzero(a_hitting)):
            return False  # no attack: the updates below would add zeros (costs are finite)
        k = self.scenario.events_per_step  # each step stands for k attack events
        for attacker, victims, hitting, enemy in ((e, e_victim, e_hitting, a),
                                                  (a, a_victim, a_hitting, e)):
            np.add(attacker.attacks, k, out=attacker.attacks, where=hitting)
            np.maximum(attacker.energy - k * attacker.side.costs.attack, 0.0,
                       out=attacker.energy, where=hitting)
            received = k * np.bincount(victims[hitting], minlength=len(enemy.hp))
            enemy.hits += received
            enemy.hp = np.maximum(enemy.hp - received * enemy.side.costs.attacked, 0.0)
        return True

    def _update_states(self) -> None:
        for team in (self.explorers, self.aliens):
            hp = team.hp
            low = hp <= max(0.0, team.side.retreat_hp)
            if not np.count_nonzero(low):
                continue  # nobody at or below 0 HP or the retreat HP: no state changes
            # who can change: alive, at or below the threshold, and not a retreated agent
            # with HP left (one that already retreated changes only by dying)
            low &= ~(team.dead | (team.retreated & (hp > 0)))
            if not np.count_nonzero(low):
                continue  # every one of them is dead, or retreated and still alive
            newly_dead = team.alive & (team.hp <= 0)
            for i in np.flatnonzero(newly_dead):
                self.space.remove(team.bodies[i], team.shapes[i])
            team.dead |= newly_dead
            if np.count_nonzero(newly_dead):
                self._index_bodies()
            team.retreated |= team.alive & (team.hp <= team.side.retreat_hp)

    def _check_outcome(self) -> None:
        if self.outcome is not None:
            return
        sc = self.scenario
        lost = self.explorers_lost
        if np.count_nonzero(lost) == len(lost):  # all() (a count costs less)
            self.outcome = "loss"  # checked first: the last explorer's fall is a loss
        elif self.secured:
            self.outcome = "win"
        elif self.still_steps >= sc.stalemate_steps:
            self.outcome = "stalemate"
        elif self.step_count >= sc.max_steps:
            self.outcome = "timeout"

    @property
    def secured(self) -> bool:
        """An active explorer at the treasure and no active alien within its guard radius."""
        sc = self.scenario
        e, a = self.explorers, self.aliens
        near = behaviour.row_norms(e.pos - sc.treasure) <= sc.treasure_radius
        if not np.count_nonzero(near) or not np.count_nonzero(near & e.active):
            return False
        guarded = behaviour.row_norms(a.pos - sc.treasure) <= sc.goal.guard_radius
        return not np.count_nonzero(guarded & a.active)

    @property
    def explorers_lost(self) -> np.ndarray:
        """Dead, retreated or out of energy."""
        e = self.explorers
        return e.dead | e.retreated | (e.energy <= 0)

    @property
    def aliens_out(self) -> np.ndarray:
        """Dead or retreated: the paper's "killed"."""
        return self.aliens.dead | self.aliens.retreated

    @property
    def done(self) -> bool:
        return self.outcome is not None


def _velocities(
    pos: np.ndarray, goals: np.ndarray, top: np.ndarray, can_move: np.ndarray,
    least: np.ndarray, dt: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Velocity toward each goal, capped at ``top``; zero for agents that cannot move and for
    a step shorter than ``least`` (then not moving)."""
    delta = goals - pos
    dist = behaviour.row_norms(delta)
    speed = np.minimum(dist / dt, top)
    moving = can_move & (dist > least)
    scale = np.where(moving, speed / np.maximum(dist, 1e-12), 0.0)
    return delta * scale[:, None], moving


def _pick_victims(attacker: np.ndarray, enemy: np.ndarray, d: np.ndarray, reach: float,
                  can_attack: np.ndarray, enemy_alive: np.ndarray, target: np.ndarray,
                  count: int) -> np.ndarray:
    """Victim per attacker (-1 for none): its target if within reach, else the nearest in reach
    (the lowest id among equally near). The pairs come sorted by attacker, distance, enemy."""
    keep = (d <= reach) & can_attack[attacker] & enemy_alive[enemy]
    attacker, enemy = attacker[keep], enemy[keep]
    victim = nearby.first_per(attacker, enemy, count)
    target_ok = np.zeros(count, dtype=bool)
    target_ok[attacker[enemy == target[attacker]]] = True
    return np.where(target_ok, target, victim)


def normalise_alien_actions(actions: Any, m: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-alien (mode code, explorer target) arrays from what an alien policy returns.

    Accepted, so the policy side can choose its own shape: a mapping of arrays
    ``{"mode": [...], "target": [...]}``; a mapping ``{alien_id: item}``; or a sequence of m
    items, each a mode string, a ``(mode, target)`` pair, a mapping with ``mode``/``posture``
    and ``target`` (and optional ``dependent``), or an object with those attributes.
    Modes are :data:`ALIEN_MODES` (``dependent`` means follow, ``retreat`` means flee).
    An :class:`~gutlab.explore.methods.AlienOrders` (a sequence of ``(mode, target)`` pairs)
    is read from its arrays.
    """
    from gutlab.explore.methods import AlienOrders

    modes = np.full(m, PATROL, dtype=int)
    targets = np.full(m, -1, dtype=int)
    if isinstance(actions, AlienOrders):  # its (mode, target) pairs, read as arrays
        names, aimed = actions.mode[:m].tolist(), actions.target[:m].tolist()
        codes = {}
        for name in set(names):
            mode = _MODE_ALIASES.get(name, name)
            if mode not in ALIEN_MODES:
                raise ValueError(f"unknown alien mode {mode!r}; expected one of {ALIEN_MODES}")
            codes[name] = ALIEN_MODES.index(mode)
        modes[:len(names)] = [codes[name] for name in names]
        targets[:len(aimed)] = aimed
        return modes, targets
    if isinstance(actions, Mapping) and ("mode" in actions or "posture" in actions):
        raw_modes = actions.get("mode", actions.get("posture"))
        raw_targets = actions.get("target", [-1] * m)
        deps = actions.get("dependent", [False] * m)
        items: list[Any] = [
            {"mode": mo, "target": t, "dependent": dp}
            for mo, t, dp in zip(raw_modes, raw_targets, deps, strict=False)
        ]
        pairs = list(enumerate(items))
    elif isinstance(actions, Mapping):
        pairs = [(int(k), v) for k, v in actions.items()]
    else:
        pairs = list(enumerate(actions))
    for i, item in pairs:
        if not 0 <= i < m:
            continue
        mode, target, dependent = _one_action(item)
        if dependent:
            mode = "follow"
        mode = _MODE_ALIASES.get(mode, mode)
        if mode not in ALIEN_MODES:
            raise ValueError(f"unknown alien mode {mode!r}; expected one of {ALIEN_MODES}")
        modes[i] = ALIEN_MODES.index(mode)
        targets[i] = int(target)
    return modes, targets


def _one_action(item: Any) -> tuple[str, int, bool]:
    if isinstance(item, str):
        return item, -1, False
    if isinstance(item, (tuple, list)):
        return str(item[0]), int(item[1]) if len(item) > 1 else -1, bool(len(item) > 2 and item[2])
    get = item.get if isinstance(item, Mapping) else lambda k, d=None: getattr(item, k, d)
    mode = get("mode", None) or get("posture", None) or get("action", None) or "patrol"
    target = get("target", -1)
    target = -1 if target is None else int(target)
    return str(mode), target, bool(get("dependent", False))
