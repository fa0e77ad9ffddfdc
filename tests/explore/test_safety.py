"""No agent ever enters an obstacle or leaves the arena; routes bend around mountains."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import random_aliens, scenario

from gutlab.explore.episode import Episode, scripted_decider
from gutlab.explore.navigation import inflate, inside_any, signed_distance

TOL = 0.5  # pymunk resolves contacts with a small overlap ("collision slop")


def _distance_to_polygon(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """True distance from each point to a convex polygon (negative inside)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("pek,ek->pe", points[:, None] - a, ab) / np.sum(ab * ab, axis=1), 0, 1)
    nearest = a + t[..., None] * ab
    d = np.linalg.norm(points[:, None] - nearest, axis=2).min(axis=1)
    return np.where(signed_distance(points, poly) < 0, -d, d)


def _check(world, worst):
    sc = world.scenario
    for team in (world.explorers, world.aliens):
        alive = team.alive
        pos, r = team.pos[alive], team.side.radius
        if len(pos) == 0:
            continue
        assert np.all(pos >= r - TOL) and np.all(pos <= sc.arena - r + TOL), "outside the arena"
        for poly in sc.obstacles:
            clearance = _distance_to_polygon(pos, poly) - r  # >= 0: the disc is outside the polygon
            worst[0] = min(worst[0], float(clearance.min()))
            assert clearance.min() >= -TOL, "inside an obstacle"


@pytest.mark.parametrize("seed", range(6))
def test_no_agent_inside_obstacles_or_outside_arena(seed):
    posture = ("attack", "defend")[seed % 2]
    sc = scenario("explore_obstacles", max_steps=400)
    ep = Episode(
        sc, scripted_decider(posture, 1 + seed % 3), random_aliens, rng=np.random.default_rng(seed)
    )
    worst = [np.inf]
    _check(ep.world, worst)
    while not ep.done:
        ep.step()
        _check(ep.world, worst)
    assert worst[0] > -TOL


def test_crowd_pushed_against_a_wall_of_mountain_stays_out():
    # Explorers start right below a mountain and are ordered straight at the treasure behind it.
    sc = scenario(
        "explore_obstacles",
        max_steps=300,
        aliens={"count": 0},
        explorers={"count": 40, "start": [465, 430]},
    )
    ep = Episode(sc, scripted_decider("defend"), None, rng=np.random.default_rng(0))
    worst = [np.inf]
    while not ep.done:
        ep.step()
        _check(ep.world, worst)
    assert ep.world.outcome == "win"  # the team bent its route around and got there


def test_route_avoids_obstacles():
    sc = scenario("explore_obstacles", aliens={"count": 0})
    ep = Episode(sc, scripted_decider(), None, rng=np.random.default_rng(0))
    nav = ep.world.navigator
    start, goal = np.array([470.0, 420.0]), np.array([470.0, 580.0])
    path = [start, *nav.route(start, goal, 3.0)]
    assert len(path) > 2  # the straight line is blocked by mountain 1
    pts = np.concatenate([np.linspace(p, q, 50) for p, q in zip(path[:-1], path[1:], strict=True)])
    assert not inside_any(pts, [inflate(p, 3.0) for p in sc.obstacles]).any()
    direct = nav.route(np.array([100.0, 100.0]), np.array([900.0, 100.0]), 3.0)
    assert len(direct) == 1  # nothing in the way: go straight
