"""Built-in Explore plugins: decision methods, alien policies and information models.

They are registered by entry points (groups ``gutlab.method``, ``gutlab.alien_policy``,
``gutlab.predictor``) exactly as a third-party package would register its own; nothing here
registers itself on import.

- **method** plugins (brief §6) are :class:`Method` objects: a communication mode (who decides
  together, :func:`gutlab.explore.decide.communication_groups`) and a decision (how one group
  turns its knowledge into a :class:`~gutlab.explore.types.GroupOrder`).
- **alien_policy** plugins are factories: called with keyword parameters they return a
  per-episode callable ``policy(view, *, rng) -> AlienOrders``. Aliens do not communicate
  (brief §5), so every alien decides on what it senses itself.
- **predictor** plugins are callables ``predictor(view, aliens, *, rng) -> AlienEstimates``:
  the explorers' belief about the aliens they see, complete or predicted from observable HP
  costs (brief §7, E2).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gutlab.errors import ConfigError, GutlabError, did_you_mean
from gutlab.explore import nearby
from gutlab.explore.decide import (
    COMMUNICATIONS,
    DECISIONS,
    AlienEstimates,
    DecisionContext,
    check_tree,
    communication_groups,
    encounter,
    load_named_game,
    observe,
    order,
)
from gutlab.explore.types import GroupOrder, WorldView
from gutlab.schedule import NEVER, Schedule

WIN_THRESHOLD = 0.5
"""The greedy alien policy attacks when its head-count win rate reaches this (the explorers'
greedy method reads its own ``win_threshold`` from its method file)."""


def win_rate(own: int | np.ndarray, opponents: int | np.ndarray) -> float | np.ndarray:
    """Win rate from head counts alone, own / (own + opponents): all the greedy rule sees."""
    own = np.asarray(own, dtype=float)
    total = own + np.asarray(opponents, dtype=float)
    rate = np.divide(own, total, out=np.ones_like(total), where=total > 0)
    return float(rate) if rate.ndim == 0 else rate


# -- decisions ------------------------------------------------------------------------------


def gut_order(members: tuple[int, ...], aliens: tuple[int, ...], view: WorldView, *,
              rng: np.random.Generator, context: DecisionContext) -> GroupOrder:
    """Solve the explore tree on the group's knowledge; the chosen path's actions are the order.

    The information model estimates the seen aliens (each deciding group draws its own
    noise), :func:`~gutlab.explore.decide.observe` turns the group's knowledge into the tree's
    state, and the method's rule (MAP by default) picks the executed path.
    """
    seen = np.asarray(aliens, dtype=int)
    estimates = context.predictor(view, seen, rng=context.predictor_rng or rng)
    game = check_tree(context.tree)
    observation = observe(context.tree, game, members, view, seen, estimates)
    decision = context.tree.solve(observation.state, rule=context.config.rule, rng=rng)
    return order(context.tree, game, members, observation, decision)


def greedy_order(members: tuple[int, ...], aliens: tuple[int, ...], view: WorldView, *,
                 rng: np.random.Generator, context: DecisionContext) -> GroupOrder:
    """QMIX's decision part (brief §6): win rate from head counts, always the lowest-HP alien.

    Attack when explorers / (explorers + aliens) observed reaches the method file's
    ``win_threshold``, else defend; the target is the seen alien with the lowest HP (ties:
    lowest id); one group.
    """
    seen = np.asarray(aliens, dtype=int)
    rate = win_rate(len(members), len(seen))
    posture = "attack" if rate >= context.config.win_threshold else "defend"
    target = int(seen[np.argmin(view.alien_hp[seen])])
    return GroupOrder(members, posture, target, 1, {"win_rate": rate})


DECIDE_GROUP = {"gut": gut_order, "greedy": greedy_order}


@dataclass(frozen=True)
class Method:
    """A decision method: a communication mode and a group decision (brief §6)."""

    communication: str
    decision: str
    summary: str = ""

    def __post_init__(self) -> None:
        for key, value, allowed in (("communication", self.communication, COMMUNICATIONS),
                                    ("decision", self.decision, DECISIONS)):
            if value not in allowed:
                raise ConfigError(f"unknown {key} {value!r}", key=key,
                                  suggestion=did_you_mean(value, allowed)
                                  or f"one of {', '.join(allowed)}")
        if self.summary:  # what `gutlab list method` prints for this instance
            object.__setattr__(self, "__doc__", self.summary)

    @property
    def uses_tree(self) -> bool:
        """Whether the method needs a loaded game tree."""
        return self.decision == "gut"

    def groups(self, view: WorldView) -> list[tuple[int, ...]]:
        """The deciding groups this step."""
        return communication_groups(self.communication, view)

    def grouper(self) -> Callable[[WorldView], list[tuple[int, ...]]]:
        """:meth:`groups` for one episode: partial communication keeps its sensing-graph
        groups while no link can have changed (:class:`SensingGroups`)."""
        return SensingGroups() if self.communication == "partial" else self.groups

    def order(self, members: tuple[int, ...], aliens: tuple[int, ...], view: WorldView, *,
              rng: np.random.Generator, context: DecisionContext) -> GroupOrder:
        """One group's order, given the aliens it perceives (at least one)."""
        return DECIDE_GROUP[self.decision](members, aliens, view, rng=rng, context=context)


LINK_SLACK = 1e-9
"""Relative distance from a link's edge (``|distance - radius|``, per unit of radius) under
which a pair's link is not trusted to a numpy distance (the sensing graph's own comparison
may round the other way there): the groups are then searched afresh."""


class SensingGroups:
    """The partial-communication groups of one episode (components of the sensing graph,
    :func:`~gutlab.explore.decide.subgroups`), without a graph search on most steps; the
    groups are the very same as a search every step would give.

    A search notes the alive explorers, their positions, and the pairs closer than twice the
    radius (every pair, in a team small enough for its dense matrix) with whether each is
    linked. On a later step with the same explorers alive and the same radius, while each
    explorer's displacement from the team's mean displacement is under half the radius (or
    when every pair is noted), no pair left unnoted can have come within the radius, so
    the links are the noted pairs' links now: when every one is clear of the radius by
    :data:`LINK_SLACK` (so no rounding can decide it), the groups are those links'
    components, unchanged when the links are. Anything else searches afresh; a search's own
    groups are its noted links' components too when every noted pair is clear of the
    radius (the graph's links then), and the sensing graph's components otherwise.
    """

    def __init__(self) -> None:
        self._groups: list[tuple[int, ...]] | None = None
        self._alive = b""  # the alive mask's bytes at the search
        self._anchor = np.zeros((0, 2))
        self._radius = -1.0
        self._pairs = np.zeros((0, 2), dtype=int)
        self._first = self._second = np.zeros(0, dtype=int)  # the pairs' columns
        self._flat = np.zeros(0, dtype=int)  # the pairs' flat indices in an (n, n) matrix
        self._linked = np.zeros(0, dtype=bool)
        self._trusted = False  # every noted pair was clear of the radius at the search
        self._every_pair = False  # every pair is noted (a team small enough for its matrix)
        self._label: np.ndarray | None = None  # per noted position its group's number
        self.searches = 0  # graph searches made (the benchmark reports them)

    def __call__(self, view: WorldView) -> list[tuple[int, ...]]:
        alive = np.asarray(view.explorer_alive, dtype=bool)
        positions = np.asarray(view.explorer_pos, dtype=float)[alive]
        radius = float(min(view.perception, view.communication))
        linked = self._links_now(alive, positions, radius)
        if linked is None:
            self._note(alive, positions, radius)
            self.searches += 1
            if self._trusted:  # the graph's links are the noted pairs' links: no rounding
                self._groups = _components(alive.nonzero()[0], self._pairs[self._linked])
            else:
                self._groups = communication_groups("partial", view)
            self._label = None
        elif self._groups is None or linked.tobytes() != self._linked.tobytes():
            if self._groups is None or not self._same_components(linked):
                self._groups = _components(alive.nonzero()[0], self._pairs[linked])
                self._label = None
            self._linked = linked
        return self._groups

    def _same_components(self, linked: np.ndarray) -> bool:
        """Whether the noted pairs' links ``linked`` have the components of the kept links
        (the kept groups): every link added joins two members of one group, and the two ends
        of every link broken still share a linked neighbour. Then every link is inside a
        group and every group is still connected: the same partition. (In a formation the
        groups almost never change while links come and go.)"""
        if self._label is None:  # each noted position's group
            ids = np.frombuffer(self._alive, dtype=bool).nonzero()[0]
            self._label = np.empty(len(ids), dtype=int)
            for number, members in enumerate(self._groups or ()):
                self._label[np.searchsorted(ids, members)] = number
        label, first, second = self._label, self._first, self._second
        added = linked & ~self._linked
        if np.count_nonzero(label[first[added]] != label[second[added]]):
            return False  # a link between two groups: they merge
        broken = self._linked & ~linked
        if not np.count_nonzero(broken):
            return True
        adjacent = np.zeros((len(label), len(label)), dtype=bool)
        adjacent[first[linked], second[linked]] = True
        adjacent[second[linked], first[linked]] = True
        shared = adjacent[first[broken]] & adjacent[second[broken]]
        return bool(shared.any(axis=1).all())

    def _links(self, positions: np.ndarray) -> np.ndarray | None:
        """The noted pairs' links at ``positions``; None if one is too close to call."""
        squares = nearby.dense_squares(positions, positions)
        if squares is not None:  # a small team: every pair at once, then the noted ones
            distances = np.sqrt(squares.ravel()[self._flat])  # (the same differences and sum)
        else:
            gaps = positions[self._first] - positions[self._second]
            distances = np.sqrt(np.einsum("ij,ij->i", gaps, gaps))
        slack = LINK_SLACK * max(1.0, self._radius)
        if np.count_nonzero(np.abs(distances - self._radius) <= slack):
            return None
        return distances <= self._radius

    def _note(self, alive: np.ndarray, positions: np.ndarray, radius: float) -> None:
        from scipy.spatial import cKDTree

        self._alive, self._anchor, self._radius = alive.tobytes(), positions.copy(), radius
        count = len(positions)
        # a team whose matrix is taken anyway notes every pair (no pair can come near
        # unnoted, so no spread check); a larger one the pairs within twice the radius
        self._every_pair = count > 1 and count * count <= nearby.DENSE_PAIRS
        if self._every_pair:
            self._pairs = np.column_stack(np.triu_indices(count, 1))
        else:
            self._pairs = (cKDTree(positions).query_pairs(2.0 * radius, output_type="ndarray")
                           if count > 1 else np.zeros((0, 2), dtype=int))
        self._first, self._second = self._pairs[:, 0].copy(), self._pairs[:, 1].copy()
        self._flat = self._first * len(positions) + self._second  # in an (n, n) matrix
        linked = self._links(positions)
        self._linked = linked if linked is not None else np.zeros(0, dtype=bool)
        self._trusted = linked is not None

    def _links_now(self, alive: np.ndarray, positions: np.ndarray,
                   radius: float) -> np.ndarray | None:
        """The links of the noted pairs now, or None when a graph search is needed."""
        if self._groups is None or not self._trusted or radius != self._radius \
                or alive.tobytes() != self._alive:
            return None
        if len(positions) > 1 and not self._every_pair:
            moved = positions - self._anchor
            spread = moved - np.add.reduce(moved, axis=0) / len(moved)  # from the mean
            # any (a count costs less than max(); where they differ, on NaN, it searches)
            if np.count_nonzero(np.einsum("ij,ij->i", spread, spread) >= (0.5 * radius) ** 2):
                return None  # a pair noted as far apart may have come within the radius
        return self._links(positions)


def _components(ids: np.ndarray, links: np.ndarray) -> list[tuple[int, ...]]:
    """The connected components of ``ids`` (indexed 0..len-1) under ``links`` (index pairs),
    as :func:`~gutlab.explore.decide.subgroups` gives them: sorted tuples of ids, ordered by
    their smallest id (a search from each index not yet reached, in ascending order, starts
    at its component's smallest)."""
    count = len(ids)
    adjacent: list[list[int]] = [[] for _ in range(count)]
    for a, b in links.tolist():
        adjacent[a].append(b)
        adjacent[b].append(a)
    agents = ids.tolist()
    reached = [False] * count
    groups = []
    for start in range(count):
        if reached[start]:
            continue
        reached[start] = True
        todo, members = [start], []
        while todo:
            index = todo.pop()
            members.append(agents[index])
            for other in adjacent[index]:
                if not reached[other]:
                    reached[other] = True
                    todo.append(other)
        members.sort()
        groups.append(tuple(members))
    return groups


GUT_NC = Method("none", "gut", "GUT (NC): each explorer runs GUT alone on its own perception.")
GUT_PC = Method("partial", "gut",
                "GUT (PC): each sensing-graph subgroup runs one GUT on its members' perception.")
GUT_FC = Method("full", "gut", "GUT (FC): the whole team runs one GUT on shared information.")
QMIX_PC = Method("partial", "greedy",
                 "Greedy/QMIX (PC): each sensed subgroup attacks or defends by its head-count "
                 "win rate, against the lowest-HP alien.")


# -- information models ---------------------------------------------------------------------


def _observables(view: WorldView, aliens: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    aliens = np.asarray(aliens, dtype=int)
    return (np.asarray(view.alien_unit_hp_cost, dtype=float)[aliens],
            np.asarray(view.alien_avg_hp_cost, dtype=float)[aliens])


def _noise(rng: np.random.Generator | None, k: int) -> np.ndarray:
    """(2, k) standard normals: row 0 for E_uc, row 1 for E_el, from the job's generator."""
    if rng is None:
        raise ValueError("an incomplete-information predictor needs the job's generator")
    return rng.standard_normal((2, k))


@dataclass(frozen=True)
class CompletePredictor:
    """Complete information: an explorer sensing an alien knows its true state (brief §7)."""

    def __call__(self, view: WorldView, aliens: np.ndarray, *,
                 rng: np.random.Generator | None = None) -> AlienEstimates:
        aliens = np.asarray(aliens, dtype=int)
        return AlienEstimates(aliens, np.asarray(view.alien_unit_attack_cost, float)[aliens],
                              np.asarray(view.alien_energy, float)[aliens])


@dataclass(frozen=True)
class LinearPredictor:
    """Linear model: E_uc = HP_uc·β_uc0 + ε, E_el = 100 − HP_asc·β_asc0 + ε (brief §7)."""

    beta_uc0: float = 0.08
    beta_asc0: float = 0.03

    def estimate(self, hp_uc: np.ndarray, hp_asc: np.ndarray,
                 noise: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The formulas on given observables and noise ``(2, k)``; (E_uc, E_el)."""
        return (hp_uc * self.beta_uc0 + noise[0], 100.0 - hp_asc * self.beta_asc0 + noise[1])

    def __call__(self, view: WorldView, aliens: np.ndarray, *,
                 rng: np.random.Generator | None = None) -> AlienEstimates:
        hp_uc, hp_asc = _observables(view, aliens)
        uc, el = self.estimate(hp_uc, hp_asc, _noise(rng, len(hp_uc)))
        return AlienEstimates(np.asarray(aliens, dtype=int), uc, el)


@dataclass(frozen=True)
class PolynomialPredictor:
    """Polynomial model: E_uc = HP_uc²·β_uc2 + HP_uc·β_uc1 + ε, E_el likewise (brief §7)."""

    beta_uc1: float = 0.03
    beta_uc2: float = 0.0001
    beta_asc1: float = 0.0003
    beta_asc2: float = 0.00001

    def estimate(self, hp_uc: np.ndarray, hp_asc: np.ndarray,
                 noise: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The formulas on given observables and noise ``(2, k)``; (E_uc, E_el)."""
        uc = hp_uc ** 2 * self.beta_uc2 + hp_uc * self.beta_uc1 + noise[0]
        el = 100.0 - hp_asc ** 2 * self.beta_asc2 - hp_asc * self.beta_asc1 + noise[1]
        return uc, el

    def __call__(self, view: WorldView, aliens: np.ndarray, *,
                 rng: np.random.Generator | None = None) -> AlienEstimates:
        hp_uc, hp_asc = _observables(view, aliens)
        uc, el = self.estimate(hp_uc, hp_asc, _noise(rng, len(hp_uc)))
        return AlienEstimates(np.asarray(aliens, dtype=int), uc, el)


COMPLETE = CompletePredictor()
LINEAR = LinearPredictor()
POLYNOMIAL = PolynomialPredictor()


# -- alien policies -------------------------------------------------------------------------

ALIEN_MODES = ("patrol", "attack", "defend", "flee")


@dataclass(frozen=True)
class AlienOrders:
    """Every alien's action this step: ``mode[j]`` in :data:`ALIEN_MODES`, ``target[j]`` an
    explorer id or -1. Dead aliens get ``patrol``/-1, which the world ignores."""

    mode: np.ndarray  # (m,) str
    target: np.ndarray  # (m,) int

    def __post_init__(self) -> None:
        mode, target = np.asarray(self.mode), np.asarray(self.target)
        if mode.shape != target.shape or mode.ndim != 1:
            raise ValueError(f"mode {mode.shape} and target {target.shape} must be equal 1-d")
        bad = set(mode.tolist()) - set(ALIEN_MODES)
        if bad:
            raise ValueError(f"unknown alien modes {sorted(bad)}; modes: {ALIEN_MODES}")

    def __len__(self) -> int:
        return len(self.mode)

    def __iter__(self) -> Iterator[tuple[str, int]]:
        """Per-alien ``(mode, target)`` pairs: the sequence form the world's reader accepts."""
        return zip((str(x) for x in self.mode), (int(t) for t in self.target), strict=True)


@dataclass(frozen=True)
class AlienSenses:
    """What every alien senses: the (alien, explorer) pairs, both alive, within the aliens'
    perception (squared distances against its square, as the dense masks compared them),
    sorted by alien, then explorer. A range query, not an m x n array."""

    alien: np.ndarray
    explorer: np.ndarray
    m: int
    n: int

    @property
    def counts(self) -> np.ndarray:
        """(m,) how many explorers each alien senses."""
        return np.bincount(self.alien, minlength=self.m)

    def first_by(self, key: np.ndarray) -> np.ndarray:
        """(m,) per alien the sensed explorer with the smallest ``key`` (one per pair), the
        lowest explorer id among equals, as ``argmin`` over a masked row (0 if none)."""
        order = np.lexsort((self.explorer, key, self.alien))
        return np.maximum(nearby.first_per(self.alien[order], self.explorer[order], self.m), 0)

    def of(self, alien: int) -> np.ndarray:
        """The explorers one alien senses, ascending."""
        lo, hi = np.searchsorted(self.alien, [alien, alien + 1])
        return self.explorer[lo:hi]


def alien_senses(view: WorldView, perception: float) -> AlienSenses:
    """What every alien senses (see :class:`AlienSenses`)."""
    if view.pair_squares is not None:
        j, i = nearby.pairs_in(view.pair_squares.T, perception, view.alien_alive,
                               view.explorer_alive, squared=True)
        return AlienSenses(j, i, len(view.alien_pos), len(view.explorer_pos))
    aliens = np.flatnonzero(view.alien_alive)
    explorers = np.flatnonzero(view.explorer_alive)
    j, i = nearby.pairs_within(view.alien_pos[aliens], view.explorer_pos[explorers],
                               perception, squared=True)
    return AlienSenses(aliens[j], explorers[i], len(view.alien_pos), len(view.explorer_pos))


def _base_orders(view: WorldView, flee_hp: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Patrol everywhere, flee where HP is low; and the mask of aliens still free to choose."""
    m = len(view.alien_pos)
    mode = np.full(m, "patrol", dtype="<U6")
    target = np.full(m, -1, dtype=int)
    fleeing = view.alien_alive & (view.alien_hp <= flee_hp)
    mode[fleeing] = "flee"
    return mode, target, view.alien_alive & ~fleeing


def _check_params(name: str, **values: float) -> None:
    for key, value in values.items():
        if isinstance(value, bool) or not isinstance(value, int | float) or value < 0:
            raise ConfigError(f"{name}: {key} must be a number >= 0, got {value!r}", key=key)


_ATTACK_OR_DEFEND = np.array(["attack", "defend"])
"""What a random alien draws from (``rng.choice(_ATTACK_OR_DEFEND, size=k)``'s draws are
``_ATTACK_OR_DEFEND[rng.integers(0, 2, size=k)]``, the same numbers from the same stream)."""


@dataclass
class RandomAlienPolicy:
    """E1 aliens: each alone draws attack or defend at random, against its nearest explorer.

    Self-interested: an alien acts only on what it senses and goes for the explorer closest
    to it. A draw is kept while the set it senses is unchanged and younger than
    ``redecide_every`` steps (0: until the set changes), so aliens do not flicker each step;
    in an episode ``redecide_every`` is the scenario's ``decisions.alien_redecide_every``.
    A view with the world's pair matrix is read as (alien, explorer) masks (the same pairs,
    the same squared distances, ties to the lowest id); without it, as sensed pairs.
    """

    perception: float = 30.0
    flee_hp: float = 10.0
    redecide_every: int = 20
    _last: np.ndarray | None = field(default=None, init=False, repr=False)  # pair codes,
    #   or the (m, n) sensed mask when the last view had the pair matrix
    _shape: tuple[int, int] = field(default=(-1, -1), init=False, repr=False)
    _mode: np.ndarray | None = field(default=None, init=False, repr=False)
    _drawn: np.ndarray | None = field(default=None, init=False, repr=False)
    _schedule: Schedule = field(default=Schedule(), init=False, repr=False)

    def __post_init__(self) -> None:
        _check_params("random alien policy", perception=self.perception,
                      flee_hp=self.flee_hp, redecide_every=self.redecide_every)
        self._schedule = Schedule(every=self.redecide_every)

    def _start(self, shape: tuple[int, int]) -> None:
        """Fresh memory for ``shape`` (aliens, explorers): nothing sensed, nothing drawn."""
        m = shape[0]
        self._last = None
        self._shape = shape
        self._mode = np.full(m, "attack", dtype="<U6")
        self._drawn = np.full(m, -NEVER, dtype=int)

    def __call__(self, view: WorldView, *, rng: np.random.Generator) -> AlienOrders:
        mode, target, free = _base_orders(view, self.flee_hp)
        shape = (len(view.alien_pos), len(view.explorer_pos))
        if self._last is None or self._shape != shape:
            self._start(shape)
        if view.pair_squares is not None:
            sensing, changed, nearest = self._sense_matrix(view)
        else:
            sensing, changed, nearest = self._sense_pairs(view)
        if self._schedule.every != self.redecide_every:  # (a setting changed since)
            self._schedule = Schedule(every=self.redecide_every)
        due = self._schedule.due(view.step - self._drawn, changed)
        redraw = due & free & sensing
        draws = int(np.count_nonzero(redraw))
        if draws:  # (no draw takes nothing from the stream)
            self._mode[redraw] = _ATTACK_OR_DEFEND[rng.integers(0, 2, size=draws)]
            self._drawn[redraw] = view.step
        engaged = free & sensing
        mode[engaged] = self._mode[engaged]
        target[engaged] = nearest[engaged]
        return AlienOrders(mode, target)

    def _sense_matrix(self, view: WorldView) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(sensing, changed, nearest) per alien from the view's pair matrix: the mask
        :func:`alien_senses` takes its pairs from, compared with the last one row by row,
        and per row the first minimum of the sensed squares (:meth:`AlienSenses.first_by`'s
        key and tie-break)."""
        squares = view.pair_squares.T  # (m, n)
        within = squares <= self.perception ** 2
        within &= view.alien_alive[:, None]
        within &= view.explorer_alive[None, :]
        last = self._last
        if last is None:
            changed = within.any(axis=1)
        elif last.ndim == 2:
            changed = (within != last).any(axis=1)
        else:  # codes of the pairs view: their mask
            before = np.zeros(within.size, dtype=bool)
            before[last] = True
            changed = (within != before.reshape(within.shape)).any(axis=1)
        self._last = within
        sensing = within.any(axis=1)
        if squares.shape[1] == 0:  # no explorer: nobody sensed, no nearest to pick
            return sensing, changed, np.zeros(len(squares), dtype=int)
        nearest = np.where(within, squares, np.inf).argmin(axis=1)  # the first minimum
        return sensing, changed, nearest

    def _sense_pairs(self, view: WorldView) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(sensing, changed, nearest) per alien from the sensed pairs
        (:func:`alien_senses`), the set changed where the pairs' codes differ."""
        senses = alien_senses(view, self.perception)
        codes = senses.alien * senses.n + senses.explorer  # one number per pair, ascending
        last = self._last
        if last is None:
            last = np.zeros(0, dtype=int)
        elif last.ndim == 2:  # the mask of the matrix view: its codes
            last = np.flatnonzero(last)
        changed = np.zeros(senses.m, dtype=bool)  # the aliens whose sensed set changed
        changed[np.setxor1d(codes, last, assume_unique=True) // max(senses.n, 1)] = True
        self._last = codes
        sensing = senses.counts > 0
        gap = view.alien_pos[senses.alien] - view.explorer_pos[senses.explorer]
        nearest = senses.first_by((gap ** 2).sum(axis=1))
        return sensing, changed, nearest


@dataclass
class GreedyAlienPolicy:
    """E2 obstacle-scenario aliens: QMIX's greedy rule, each alien on its own senses.

    Win rate from head counts (the aliens it senses, itself included, against the explorers
    it senses): attack at :data:`WIN_THRESHOLD` or above, else defend; always against the
    lowest-HP explorer it senses. Deterministic, so it needs no memory.
    """

    perception: float = 30.0
    flee_hp: float = 10.0

    def __post_init__(self) -> None:
        _check_params("greedy alien policy", perception=self.perception, flee_hp=self.flee_hp)

    def __call__(self, view: WorldView, *, rng: np.random.Generator | None = None
                 ) -> AlienOrders:
        mode, target, free = _base_orders(view, self.flee_hp)
        senses = alien_senses(view, self.perception)
        alive = np.flatnonzero(view.alien_alive)
        near, _ = nearby.pairs_within(view.alien_pos, view.alien_pos[alive], self.perception,
                                      squared=True)
        allies = np.bincount(near, minlength=len(mode))  # alive aliens in range, itself too
        counts = senses.counts
        rate = win_rate(allies, counts)
        engaged = free & (counts > 0)
        weakest = senses.first_by(view.explorer_hp[senses.explorer])
        mode[engaged] = np.where(rate >= WIN_THRESHOLD, "attack", "defend")[engaged]
        target[engaged] = weakest[engaged]
        return AlienOrders(mode, target)


@dataclass
class GutAlienPolicy:
    """Aliens running a GUT of their own: the explore tree with the sides swapped.

    Each alien alone (aliens do not communicate) is the row player with n = 1 against the
    explorers it senses; its own energy, unit attack cost, size and speed fill the 'explorer'
    state variables, the sensed explorers the 'alien' ones (aliens know explorers' true
    state). The chosen path's ally actions give its mode and target explorer (``mode`` and
    ``target``); the others (groups, formation) have no meaning for a single alien and are
    ignored. The default tree is ``conf/game/explore.yaml``
    through :func:`swap_sides`, so the abilities are the aliens'; any explore tree can be
    passed (an unswapped one runs too, with the explorers' abilities).
    A decision is kept until the sensed set changes or it is ``redecide_every`` steps old
    (in an episode: the scenario's ``decisions.alien_redecide_every``).
    """

    tree: Any = None
    rule: str = "map"
    perception: float = 30.0
    speed: float = 5.0
    flee_hp: float = 10.0
    redecide_every: int = 10
    _kept: dict = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self) -> None:
        if self.tree is None:
            self.tree = load_named_game("explore", aliens=True)
        check_tree(self.tree)
        _check_params("gut alien policy", perception=self.perception, speed=self.speed,
                      flee_hp=self.flee_hp, redecide_every=self.redecide_every)

    def __call__(self, view: WorldView, *, rng: np.random.Generator | None = None
                 ) -> AlienOrders:
        mode, target, free = _base_orders(view, self.flee_hp)
        senses = alien_senses(view, self.perception)
        game = check_tree(self.tree)
        kept = {}
        for j in np.flatnonzero(free & (senses.counts > 0)):
            seen = senses.of(int(j))
            key = (int(j), tuple(int(i) for i in seen))
            entry = self._kept.get(key)
            if entry is None or Schedule(every=self.redecide_every).due(
                    view.step - entry[0], changed=False):
                observation = encounter(
                    self.tree, game,
                    (np.array([j]), view.alien_pos[[j]], view.alien_energy[[j]],
                     view.alien_hp[[j]]),
                    (seen, view.explorer_pos[seen], view.explorer_energy[seen],
                     view.explorer_hp[seen], np.full(seen.size, view.explorer_unit_attack_cost)),
                    own_radius=view.alien_radius, opp_radius=view.explorer_radius,
                    own_unit_cost=float(view.alien_unit_attack_cost[j]), speed=self.speed)
                decision = self.tree.solve(observation.state, rule=self.rule, rng=rng)
                chosen = order(self.tree, game, (int(j),), observation, decision)
                entry = (view.step, chosen.posture, chosen.target)  # one alien: one target
            kept[key] = entry
            mode[j], target[j] = entry[1], entry[2]
        self._kept = kept
        return AlienOrders(mode, target)


def alien_policy(policy: str, config: Mapping[str, Any] | None = None,
                 **params: Any) -> Callable[[], Any]:
    """A maker of fresh ``policy`` objects bound to the scenario's numbers (resolved once).

    ``config`` is the scenario mapping: the aliens' ``perception``, ``speed`` and
    ``retreat_hp`` (as ``flee_hp``) are read from its ``aliens`` section and
    ``decisions.alien_redecide_every`` (as ``redecide_every``); ``params`` override them or
    add others the policy takes (``tree=``, ``rule=``).
    """
    from gutlab.registry import registry

    try:
        factory = registry("alien_policy").get(policy)
    except GutlabError as error:
        raise ConfigError(error.message, key="alien_policy",
                          suggestion=error.suggestion) from None
    side = dict((config or {}).get("aliens") or {})
    decisions = dict((config or {}).get("decisions") or {})
    given = {"perception": side.get("perception"), "speed": side.get("speed"),
             "flee_hp": side.get("retreat_hp"),
             "redecide_every": decisions.get("alien_redecide_every")}
    accepted = inspect.signature(factory).parameters
    kwargs = {k: v for k, v in given.items() if v is not None and k in accepted}
    kwargs.update(params)
    return lambda: factory(**kwargs)
