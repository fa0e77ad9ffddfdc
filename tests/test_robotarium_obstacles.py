"""Obstacle regions: the distance geometry, the barrier rows and the router."""

from __future__ import annotations

import numpy as np

from gutlab.robotarium.control import si_barrier_certificate, si_to_uni, uni_to_si_states
from gutlab.robotarium.kinematics import step
from gutlab.robotarium.obstacles import Router, barrier_rows, circle, polygon, signed_distance
from gutlab.routes import VisibilityGraph


def test_signed_distance_of_a_square_and_a_circle() -> None:
    square = polygon([[0, 0], [0, 1], [1, 1], [1, 0]])  # clockwise in, reordered
    points = np.array([[0.5, 2.0, -1.0, 0.5], [0.5, 0.5, -1.0, 0.9]])
    d, normal = signed_distance(square, points)
    np.testing.assert_allclose(d, [-0.5, 1.0, np.sqrt(2), -0.1])
    np.testing.assert_allclose(normal[:, 1], [1.0, 0.0])
    np.testing.assert_allclose(normal[:, 3], [0.0, 1.0])  # outward, also from inside
    d, _ = signed_distance(circle((0.0, 0.0), 1.0), np.array([[2.0], [0.0]]))
    np.testing.assert_allclose(d, [1.0])


def test_a_robot_driven_at_a_region_stops_outside_it() -> None:
    region = circle((0.0, 0.0), 0.2)
    poses = np.array([[-0.8], [0.0], [0.0]])
    closest = np.inf
    for _ in range(600):
        points = uni_to_si_states(poses)
        dxi = np.array([[0.15], [0.0]])  # straight at the centre
        extra = barrier_rows((region,), points, clearance=0.12, gain=100.0)
        dxi = si_barrier_certificate(dxi, points, extra=extra)
        poses, _ = step(poses, si_to_uni(dxi, poses))
        closest = min(closest, float(signed_distance(region, poses[:2])[0][0]))
    assert closest > 0.055  # the robot's body never touches the region


def test_router_goes_around_and_keeps_clear_goals() -> None:
    region = polygon([[-0.2, -0.4], [0.2, -0.4], [0.2, 0.4], [-0.2, 0.4]])
    router = Router((region,), clearance=0.12, bounds=(-1.5, 1.5, -0.9, 0.9))
    start, goal = np.array([-1.0, 0.0]), np.array([1.0, 0.0])
    assert router.blocked(start, goal)
    point = router.waypoint(start, goal)
    assert signed_distance(region, point[:, None])[0][0] > 0.12
    assert abs(point[1]) > 0.4  # past a corner, not through the block
    assert not router.blocked(start, point)
    free = np.array([-1.0, 0.8])
    np.testing.assert_allclose(router.waypoint(start, free), free)


# The shared planner (gutlab.routes), tested here because the Robotarium's Router is one of its
# two users (the Explore Navigator, tested in tests/explore/test_safety.py, is the other).


def test_visibility_graph_routes_through_the_shortest_chain() -> None:
    inf = np.inf
    # nodes 0-1-2 in a line (1 + 1) and a detour 0-3-2 (1 + 2); 0 and 2 do not see each other
    lengths = np.array([
        [inf, 1.0, inf, 1.0],
        [1.0, inf, 1.0, inf],
        [inf, 1.0, inf, 2.0],
        [1.0, inf, 2.0, inf],
    ])
    graph = VisibilityGraph(lengths)
    assert graph.route(np.array([0.5, inf, inf, inf]), np.array([inf, inf, 0.5, inf])) == [0, 1, 2]
    # the goal seen from node 3 only: the detour's last leg
    assert graph.route(np.array([0.5, inf, inf, inf]), np.array([inf, inf, inf, 0.1])) == [0, 3]
    # the start sees node 1 and node 3, both 1 from the goal's node 0: the tie goes to node 1
    assert graph.route(np.array([inf, 1.0, inf, 1.0]), np.array([0.0, inf, inf, inf])) == [1, 0]


def test_visibility_graph_without_a_route_says_none() -> None:
    inf = np.inf
    lengths = np.array([[inf, inf], [inf, inf]])  # two nodes that do not see each other
    graph = VisibilityGraph(lengths)
    assert graph.route(np.array([1.0, inf]), np.array([inf, 1.0])) is None
    assert VisibilityGraph(np.zeros((0, 0))).route(np.zeros(0), np.zeros(0)) is None
