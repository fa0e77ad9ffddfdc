"""The engine's one episode loop, on a toy domain that knows nothing of Explore or the
Robotarium: decisions are kept until what a decider perceives changes (throttled), until they
are due, or never for an unchanged idle decider; the domain sees every decision each step."""

from __future__ import annotations

import numpy as np

from gutlab.domain import Decider, Domain, Episode
from gutlab.schedule import Schedule


class Toy(Domain):
    """One decider whose perception is scripted per step; decisions are numbered."""

    name = "toy"

    def __init__(self, seen: list[tuple], schedule: Schedule) -> None:
        self.seen, self.schedule = seen, schedule
        self.made: list[int] = []  # the steps at which a fresh (non-idle) decision was made
        self.applied: list[tuple] = []

    def make_world(self, scenario, method, *, game, rng, record=False):
        return {"t": 0}

    def groups(self, world):
        seen = self.seen[world["t"]]
        return [Decider("team", seen, self.schedule, idle=not seen)]

    def decide(self, world, decider, rng):
        self.made.append(world["t"])
        return ("decision", world["t"], float(rng.random()))

    def idle(self, world, decider):
        return ("idle", world["t"])

    def apply(self, world, decisions):
        self.applied.extend((decision, fresh) for _, decision, fresh in decisions)

    def step(self, world):
        world["t"] += 1

    def done(self, world):
        return world["t"] >= len(self.seen)

    def clock(self, world):
        return world["t"], len(self.seen)

    def row(self, world):
        return {"steps": world["t"], "decisions": len(self.made)}


def play(seen, schedule):
    toy = Toy(seen, schedule)
    calls = []
    row = Episode(toy, toy.make_world({}, {}, game=None, rng=None),
                  rng=np.random.default_rng(0)).run(progress=lambda *c: calls.append(c))
    return toy, row, calls


def test_the_loop_keeps_decisions_until_the_perception_changes_throttled():
    a, b, c = ("a",), ("a", "b"), ("c",)
    seen = [a, a, b, b, c, c, c, (), (), a, a]
    toy, row, calls = play(seen, Schedule(throttle=3))
    # step 0: new; 2: changed but 2 steps old (throttled) until step 3; 4: changed, 1 step old,
    # acted on at 6; 7: to idle, at once and free; 9: from idle, at once
    assert toy.made == [0, 3, 6, 9]
    assert row == {"steps": 11, "decisions": 4}
    assert calls[-1] == (11, 11) and len(calls) == 11
    fresh = [f for _, f in toy.applied]
    assert fresh == [True, False, False, True, False, False, True, True, False, True, False]
    assert toy.applied[8][0] == ("idle", 7)  # the idle decision is kept, not refreshed


def test_every_refreshes_a_decision_but_never_an_idle_one():
    toy, _, _ = play([("a",)] * 9 + [()] * 9, Schedule(every=4))
    assert toy.made == [0, 4, 8]
    assert sum(f for _, f in toy.applied[9:]) == 1  # to idle once, then kept


def test_the_same_seed_gives_the_same_decisions():
    seen = [("a",), ("b",)] * 5
    first, _, _ = play(seen, Schedule())
    second, _, _ = play(seen, Schedule())
    assert first.applied == second.applied
