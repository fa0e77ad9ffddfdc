"""The Robotarium control stack: barrier-certificate QP, si <-> unicycle maps, closed loop.

The QP answers are checked against references that do not use gutlab: the constraint rows are
rebuilt here with explicit loops from the official formulas, optimality is checked through
the KKT conditions (non-negative multipliers found by scipy's NNLS on the active rows) and
against scipy's SLSQP. The closed loops are judged by the kinematics profile, which is itself
checked against recorded official trajectories (test_robotarium_kinematics.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize, nnls

from gutlab.errors import GutlabError
from gutlab.robotarium import replay
from gutlab.robotarium.control import (
    barrier_constraints,
    limit_wheel_speeds,
    si_barrier_certificate,
    si_position_controller,
    si_to_uni,
    uni_to_si,
    uni_to_si_states,
    unicycle_barrier_certificate,
)
from gutlab.robotarium.kinematics import step

ARENA = (-1.6, 1.6, -1.0, 1.0)


# -- independent references ----------------------------------------------------------------


def reference_rows(
    x: np.ndarray, gain: float = 100.0, radius: float = 0.17, walls: tuple = ARENA
) -> tuple[np.ndarray, np.ndarray]:
    """The official certificate's A, b written out row by row (pairs, then +y -y +x -x)."""
    n = x.shape[1]
    rows, rhs = [], []
    for i in range(n - 1):
        for j in range(i + 1, n):
            e = x[:, i] - x[:, j]
            row = np.zeros(2 * n)
            row[2 * i : 2 * i + 2] = -2 * e
            row[2 * j : 2 * j + 2] = 2 * e
            rows.append(row)
            rhs.append(gain * (e @ e - radius**2) ** 3)
    for k in range(n):
        for axis, sign, dist in (
            (1, 1.0, walls[3] - radius / 2 - x[1, k]),
            (1, -1.0, -walls[2] - radius / 2 + x[1, k]),
            (0, 1.0, walls[1] - radius / 2 - x[0, k]),
            (0, -1.0, -walls[0] - radius / 2 + x[0, k]),
        ):
            row = np.zeros(2 * n)
            row[2 * k + axis] = sign
            rows.append(row)
            rhs.append(0.4 * gain * dist**3)
    return np.array(rows).reshape(-1, 2 * n), np.array(rhs)


def capped(dxi: np.ndarray, limit: float) -> np.ndarray:
    out = dxi.copy()
    for k in range(dxi.shape[1]):
        norm = np.linalg.norm(dxi[:, k])
        if norm > limit:
            out[:, k] *= limit / norm
    return out


def random_instance(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Points in clusters (so pair rows bind), some near walls, and fast nominal inputs."""
    centres = rng.uniform([-1.4, -0.8], [1.4, 0.8], size=(max(1, n // 3), 2))
    x = np.empty((2, n))
    for k in range(n):
        for _ in range(1000):  # keep points at least 0.175 apart: a feasible, safe start
            p = centres[k % len(centres)] + rng.normal(0.0, 0.15, 2)
            p = np.clip(p, [-1.5, -0.9], [1.5, 0.9])
            if k == 0 or np.min(np.linalg.norm(x[:, :k].T - p, axis=1)) > 0.175:
                break
        x[:, k] = p
    dxi = rng.normal(0.0, 0.25, (2, n))
    return x, dxi


# -- barrier certificate QP ----------------------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
def test_constraint_rows_match_official_structure(seed: int) -> None:
    rng = np.random.default_rng(seed)
    x, _ = random_instance(rng, 2 + 3 * seed)
    a, b = barrier_constraints(x)
    a_ref, b_ref = reference_rows(x)
    np.testing.assert_allclose(a, a_ref, rtol=0, atol=1e-15)
    np.testing.assert_allclose(b, b_ref, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("seed", range(40))
def test_certificate_is_feasible_and_kkt_optimal(seed: int) -> None:
    rng = np.random.default_rng(1000 + seed)
    n = int(rng.integers(2, 21))
    x, dxi = random_instance(rng, n)
    nominal = capped(dxi, 0.2).reshape(-1, order="F")
    a, b = reference_rows(x)
    u = si_barrier_certificate(dxi, x).reshape(-1, order="F")

    slack = b - a @ u
    assert slack.min() >= -1e-9 * max(1.0, np.abs(b).max())
    # KKT: 2 (u - u_nom) + A_activeᵀ λ = 0 with λ >= 0 on the rows that are (nearly) tight
    active = slack <= 1e-7
    gradient = 2.0 * (u - nominal)
    if active.any():
        _, residual = nnls(a[active].T, -gradient)
    else:
        residual = np.linalg.norm(gradient)
    assert residual <= 1e-6


@pytest.mark.parametrize("seed", range(8))
def test_certificate_objective_not_worse_than_slsqp(seed: int) -> None:
    rng = np.random.default_rng(2000 + seed)
    n = int(rng.integers(2, 9))
    x, dxi = random_instance(rng, n)
    nominal = capped(dxi, 0.2).reshape(-1, order="F")
    a, b = reference_rows(x)
    result = minimize(
        lambda u: float((u - nominal) @ (u - nominal)),
        np.zeros(2 * n),
        jac=lambda u: 2.0 * (u - nominal),
        constraints=[{"type": "ineq", "fun": lambda u: b - a @ u, "jac": lambda u: -a}],
        method="SLSQP",
        options={"ftol": 1e-14, "maxiter": 500},
    )
    assert result.success
    ours = si_barrier_certificate(dxi, x).reshape(-1, order="F")
    assert np.sum((ours - nominal) ** 2) <= result.fun + 1e-9
    np.testing.assert_allclose(ours, result.x, atol=1e-5)


def test_certificate_binds_in_the_random_instances() -> None:
    """Guard against vacuous QP tests: most instances move the nominal input."""
    moved = 0
    for seed in range(40):
        rng = np.random.default_rng(1000 + seed)
        n = int(rng.integers(2, 21))
        x, dxi = random_instance(rng, n)
        moved += not np.allclose(si_barrier_certificate(dxi, x), capped(dxi, 0.2))
    assert moved >= 30


def test_certificate_leaves_safe_inputs_alone_and_does_not_mutate() -> None:
    x = np.array([[-0.5, 0.5], [0.0, 0.0]])
    dxi = np.array([[0.1, 0.1], [0.0, 0.05]])
    before = dxi.copy()
    np.testing.assert_array_equal(si_barrier_certificate(dxi, x), dxi)
    np.testing.assert_array_equal(dxi, before)


def test_certificate_stops_robots_when_infeasible() -> None:
    # a corridor 0.2 wide with two overlapping points outside its safe core: the walls push
    # the left point right and the right point left, the pair row wants them apart
    x = np.array([[-0.05, 0.05], [0.0, 0.0]])
    dxi = np.array([[0.1, -0.1], [0.0, 0.0]])
    out = si_barrier_certificate(dxi, x, boundary=(-0.1, 0.1, -1.0, 1.0))
    np.testing.assert_array_equal(out, np.zeros((2, 2)))


def test_unicycle_certificate_keeps_projected_points_apart() -> None:
    rng = np.random.default_rng(7)
    x, _ = random_instance(rng, 10)
    poses = np.vstack((x, rng.uniform(-np.pi, np.pi, 10)))
    dxu = np.vstack((rng.uniform(-0.2, 0.2, 10), rng.uniform(-2.0, 2.0, 10)))
    safe = unicycle_barrier_certificate(dxu, poses)
    points = uni_to_si_states(poses)
    # official: 0.12 + projection distance 0.05 between the points 0.05 ahead
    a, b = reference_rows(points, radius=0.17)
    dxi = uni_to_si(safe, poses).reshape(-1, order="F")
    assert (a @ dxi - b).max() <= 1e-8
    assert not np.allclose(safe, dxu)


# -- si <-> unicycle -----------------------------------------------------------------------


def test_si_uni_round_trip() -> None:
    rng = np.random.default_rng(3)
    poses = np.vstack((rng.uniform(-1, 1, (2, 50)), rng.uniform(-np.pi, np.pi, 50)))
    dxi = rng.normal(0.0, 0.05, (2, 50))  # slow enough that |ω| < π (no clipping)
    dxu = si_to_uni(dxi, poses)
    assert np.abs(dxu[1]).max() < np.pi
    np.testing.assert_allclose(uni_to_si(dxu, poses), dxi, atol=1e-15)
    dxu = np.vstack((rng.uniform(-0.2, 0.2, 50), rng.uniform(-3.0, 3.0, 50)))
    np.testing.assert_allclose(si_to_uni(uni_to_si(dxu, poses), poses), dxu, atol=1e-14)


def test_projected_point_moves_with_the_si_velocity() -> None:
    """Independent of the formulas: drive the exact unicycle arc and difference the point."""
    poses = np.array([[0.3], [-0.2], [0.7]])
    dxi = np.array([[0.04], [-0.03]])
    v, w = si_to_uni(dxi, poses)[:, 0]
    h = 1e-6
    theta = 0.7 + w * h
    moved = np.array(
        [
            [0.3 + v / w * (np.sin(theta) - np.sin(0.7))],
            [-0.2 - v / w * (np.cos(theta) - np.cos(0.7))],
            [theta],
        ]
    )
    velocity = (uni_to_si_states(moved) - uni_to_si_states(poses)) / h
    np.testing.assert_allclose(velocity, dxi, atol=1e-7)


def test_si_to_uni_clips_angular_velocity() -> None:
    poses = np.zeros((3, 2))
    dxu = si_to_uni(np.array([[0.0, 0.0], [1.0, -1.0]]), poses)  # sideways: ω = ±20
    np.testing.assert_allclose(dxu, [[0.0, 0.0], [np.pi, -np.pi]])


def test_position_controller_gain_and_cap() -> None:
    xi = np.array([[0.0, 0.0], [0.0, 0.0]])
    goals = np.array([[0.1, 3.0], [0.0, 4.0]])
    dxi = si_position_controller(xi, goals)
    np.testing.assert_allclose(dxi, [[0.1, 0.09], [0.0, 0.12]], atol=1e-15)


def test_wheel_limit_scales_both_components() -> None:
    dxu = np.array([[0.2, 0.05, 0.1], [3.0, 0.5, -10.0]])
    limited = limit_wheel_speeds(dxu)
    wheels = np.abs(np.vstack((limited[0] - 0.055 * limited[1], limited[0] + 0.055 * limited[1])))
    assert (wheels / 0.016 <= 12.5).all()
    np.testing.assert_array_equal(limited[:, 1], dxu[:, 1])  # already legal: untouched
    ratio = limited[:, [0, 2]] / dxu[:, [0, 2]]
    np.testing.assert_allclose(ratio[0], ratio[1])  # same factor on v and ω
    assert (ratio < 1).all()


@pytest.mark.parametrize(
    ("call", "fragment"),
    [
        (lambda: si_barrier_certificate(np.zeros((2, 3)), np.zeros((2, 4))), "dxi"),
        (lambda: si_barrier_certificate(np.zeros((3, 3)), np.zeros((3, 3))), "positions"),
        (lambda: si_to_uni(np.zeros((2, 3)), np.zeros((2, 3))), "poses"),
        (lambda: uni_to_si(np.zeros((1, 3)), np.zeros((3, 3))), "dxu"),
        (lambda: si_position_controller(np.zeros((2, 3)), np.zeros((2, 2))), "goals"),
        (lambda: unicycle_barrier_certificate(np.zeros((2, 3)), np.zeros((3,))), "poses"),
    ],
)
def test_bad_shapes_raise_gutlab_error(call, fragment: str) -> None:
    with pytest.raises(GutlabError) as excinfo:
        call()
    assert fragment in str(excinfo.value)


# -- closed loop through the profile -------------------------------------------------------


def closed_loop(poses: np.ndarray, goals: np.ndarray, steps: int) -> np.ndarray:
    """Position controller -> si certificate -> si->uni -> wheel limit, one profile step each."""
    commands = np.empty((steps, 2, poses.shape[1]))
    x = poses
    for t in range(steps):
        xi = uni_to_si_states(x)
        dxi = si_barrier_certificate(si_position_controller(xi, goals), xi)
        commands[t] = limit_wheel_speeds(si_to_uni(dxi, x))
        x, _ = step(x, commands[t])
    return commands


@pytest.mark.parametrize("n", [7, 20])
def test_closed_loop_swap_through_the_centre(n: int) -> None:
    angles = 2 * np.pi * np.arange(n) / n
    start = np.stack((1.3 * np.cos(angles), 0.8 * np.sin(angles)))
    # facing the centre (head-on crossings); headings slightly perturbed, because a perfectly
    # symmetric swap is a known deadlock of barrier certificates
    headings = np.arctan2(-start[1], -start[0]) + np.random.default_rng(n).normal(0, 0.05, n)
    poses = np.vstack((start, headings))
    goals = -start
    commands = closed_loop(poses, goals, 1600)
    trajectory, errors = replay(poses, commands)
    assert errors == {"boundary": 0, "collision": 0, "actuator": 0}
    # the certificate must not have frozen the robots: they got (nearly) to the far side
    points = uni_to_si_states(trajectory[-1])
    assert np.linalg.norm(points - goals, axis=0).max() < 0.05


@pytest.mark.parametrize("n", [7, 20])
def test_closed_loop_goals_outside_the_arena(n: int) -> None:
    """Goals beyond the walls: only the boundary constraints keep the robots inside."""
    rng = np.random.default_rng(n)
    gx, gy = np.meshgrid(np.linspace(-1.3, 1.3, 5), np.linspace(-0.75, 0.75, 4))
    start = np.stack((gx.ravel(), gy.ravel()))[:, rng.permutation(20)[:n]]
    poses = np.vstack((start, rng.uniform(-np.pi, np.pi, n)))
    goals = 5.0 * np.sign(rng.normal(size=(2, n)))
    commands = closed_loop(poses, goals, 1000)
    trajectory, errors = replay(poses, commands)
    assert errors == {"boundary": 0, "collision": 0, "actuator": 0}
    # and they did press against the walls (so the boundary rows were exercised)
    assert np.abs(trajectory[-1, 0]).max() > 1.4 or np.abs(trajectory[-1, 1]).max() > 0.8
