"""The Robotarium control stack: position control, barrier certificates, si <-> unicycle maps.

Scripts that run on the Robotarium plan for single integrators (points that move where they are
told), keep them apart and inside the arena with barrier certificates, and turn the result into
unicycle commands with a near-identity map of a point a little ahead of each robot. This module
is that stack as the official ``rps.utilities`` build it (same formulas, same defaults, same
constraint rows), written for speed: everything is vectorised over robots and the certificate's
QP is solved with DAQP, a dual active-set solver that starts from the unconstrained minimum
(the nominal input) and only adds the few constraints that bind. The official tools use
cvxopt's interior-point solver with loose tolerances (1e-2); this QP is solved to 1e-9.

Two certificates, both with the arena walls:

* :func:`unicycle_barrier_certificate_v2`, the official V2 simulator's
  ``create_uni_barrier_certificate_with_boundary`` (gain 150, projection 0.03 m, points kept
  0.12 + 2 x 0.03 m apart, each robot's speed bounded *inside* the QP by an octagon inscribed
  in the 0.2 m/s circle, no cap on the nominal input);
* :func:`si_barrier_certificate` / :func:`unicycle_barrier_certificate`, the older
  formulation (gain 100, projection 0.05 m, 0.17 m apart, the nominal input capped at 0.2 m/s
  *before* a QP without speed rows), kept as the scenarios' ``barrier: legacy``.

Shapes follow the Robotarium convention: poses (3, N) [x; y; θ], single-integrator velocities
and positions (2, N), unicycle commands (2, N) [v; ω]. Inputs are never modified in place
(the official certificate rescales its ``dxi`` argument in place; this one does not).

Another domain on the Robotarium (the pursuit example, docs/tutorial.md §6) builds its step
from these public functions, in this order, and nothing else of the Explore game:
:func:`uni_to_si_states` (the points to steer), :func:`limit_norms` (speed limits, one per
robot if need be), :func:`si_barrier_certificate` (or :func:`unicycle_barrier_certificate_v2`
on unicycle commands), :func:`si_to_uni`, :func:`limit_wheel_speeds` (so no wheel is clipped:
no actuator error), then :func:`gutlab.robotarium.kinematics.step`, which returns the error
counts the row should carry.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache

import numpy as np

from gutlab.errors import GutlabError
from gutlab.robotarium.kinematics import BASE_LENGTH, BOUNDARY, MAX_WHEEL_SPEED, WHEEL_RADIUS

try:  # optional at import time so that the kinematics profile works without the QP solver
    import daqp as _daqp
except ImportError:  # pragma: no cover - depends on the environment
    _daqp = None

PROJECTION_DISTANCE = 0.05
ANGULAR_VELOCITY_LIMIT = np.pi
POSITION_GAIN = 1.0
POSITION_MAGNITUDE_LIMIT = 0.15
BARRIER_GAIN = 100.0
SAFETY_RADIUS = 0.17  # between single-integrator points (create_si_..._with_boundary default)
UNICYCLE_SAFETY_RADIUS = 0.12  # create_unicycle_..._with_boundary adds the projection distance
BARRIER_MAGNITUDE_LIMIT = 0.2
BOUNDARY_GAIN_FACTOR = 0.4  # the wall constraints use 0.4 x the barrier gain
QP_TOLERANCE = 1e-9

V2_BARRIER_GAIN = 150.0
"""``create_uni_barrier_certificate_with_boundary``'s default barrier gain (V2 simulator)."""
V2_PROJECTION_DISTANCE = 0.03
"""V2's projection distance (m): the certified points are this far ahead of each robot."""
V2_SAFETY_RADIUS = 0.12
"""V2's safety radius (m); the certified points are kept this plus twice the projection apart."""
V2_MAGNITUDE_LIMIT = 0.2
"""V2's speed limit (m/s) inside the QP: the robots' maximum linear velocity."""
SPEED_POLYGON_SIDES = 8
"""V2 bounds each point's speed by a regular octagon inscribed in the speed-limit circle."""


def _check_2n(name: str, array: np.ndarray, n: int | None = None) -> np.ndarray:
    """Return ``array`` as floats, raising a clear error unless it is (2, N) (N == n if given)."""
    array = np.asarray(array, dtype=float)
    if array.ndim != 2 or array.shape[0] != 2 or (n is not None and array.shape[1] != n):
        want = f"(2, {n})" if n is not None else "(2, N)"
        raise GutlabError(f"{name} must have shape {want}, got {array.shape}")
    return array


def _check_poses(poses: np.ndarray) -> np.ndarray:
    poses = np.asarray(poses, dtype=float)
    if poses.ndim != 2 or poses.shape[0] != 3:
        raise GutlabError(
            f"poses must have shape (3, N), got {poses.shape}",
            suggestion="rows are x, y, theta; one column per robot",
        )
    return poses


def limit_norms(velocities: np.ndarray, limit: float | np.ndarray) -> np.ndarray:
    """Scale each column whose Euclidean norm exceeds ``limit`` (one value, or one per
    column) down to it (a copy)."""
    velocities = np.asarray(velocities, dtype=float)
    norms = np.sqrt(velocities[0] * velocities[0] + velocities[1] * velocities[1])
    limits = np.broadcast_to(np.asarray(limit, dtype=float), norms.shape)
    over = norms > limits
    if not over.any():
        return velocities.copy()
    scale = np.ones_like(norms)
    scale[over] = limits[over] / norms[over]
    return velocities * scale


def limit_wheel_speeds(dxu: np.ndarray, max_wheel_speed: float = MAX_WHEEL_SPEED) -> np.ndarray:
    """Scale each robot's [v; ω] so that both wheels stay within ±``max_wheel_speed``.

    The simulator clips each wheel separately, which bends the path and counts an actuator
    error; scaling both components by one factor keeps the path's curvature and makes the
    command legal, so the actuator count stays zero. Returns a copy.
    """
    dxu = _check_2n("dxu", dxu)
    two_v = 2.0 * dxu[0]
    lw = BASE_LENGTH * dxu[1]
    inv_2r = 1.0 / (2.0 * WHEEL_RADIUS)
    peak = np.maximum(np.abs(inv_2r * (two_v - lw)), np.abs(inv_2r * (two_v + lw)))
    over = peak > max_wheel_speed
    if not over.any():
        return dxu.copy()
    scale = np.ones_like(peak)
    # a hair below the limit so that round-off in the simulator's own conversion cannot
    # land a wheel a few ulps above it
    scale[over] = max_wheel_speed * (1.0 - 1e-12) / peak[over]
    return dxu * scale


# -- single integrator <-> unicycle ---------------------------------------------------------


def uni_to_si_states(
    poses: np.ndarray, *, projection_distance: float = PROJECTION_DISTANCE
) -> np.ndarray:
    """The points ``projection_distance`` ahead of each robot: the states the si layer steers."""
    poses = _check_poses(poses)
    theta = poses[2]
    return np.stack(
        (
            poses[0] + projection_distance * np.cos(theta),
            poses[1] + projection_distance * np.sin(theta),
        )
    )


def si_to_uni(
    dxi: np.ndarray,
    poses: np.ndarray,
    *,
    projection_distance: float = PROJECTION_DISTANCE,
    angular_velocity_limit: float = ANGULAR_VELOCITY_LIMIT,
) -> np.ndarray:
    """Unicycle [v; ω] that move the projected point with velocity ``dxi`` (2, N).

    The near-identity diffeomorphism of ``create_si_to_uni_mapping``: exact for the point ahead
    of the robot as long as ω is not clipped to ±``angular_velocity_limit``.
    """
    poses = _check_poses(poses)
    dxi = _check_2n("dxi", dxi, poses.shape[1])
    cos, sin = np.cos(poses[2]), np.sin(poses[2])
    v = cos * dxi[0] + sin * dxi[1]
    w = (1.0 / projection_distance) * (-sin * dxi[0] + cos * dxi[1])
    np.clip(w, -angular_velocity_limit, angular_velocity_limit, out=w)
    return np.stack((v, w))


def uni_to_si(
    dxu: np.ndarray, poses: np.ndarray, *, projection_distance: float = PROJECTION_DISTANCE
) -> np.ndarray:
    """Velocity (2, N) of the projected point under unicycle commands [v; ω]: si_to_uni inverse."""
    poses = _check_poses(poses)
    dxu = _check_2n("dxu", dxu, poses.shape[1])
    cos, sin = np.cos(poses[2]), np.sin(poses[2])
    v, w = dxu[0], dxu[1]
    return np.stack(
        (cos * v - projection_distance * sin * w, sin * v + projection_distance * cos * w)
    )


# -- position controller --------------------------------------------------------------------


def si_position_controller(
    positions: np.ndarray,
    goals: np.ndarray,
    *,
    gain: float = POSITION_GAIN,
    magnitude_limit: float = POSITION_MAGNITUDE_LIMIT,
) -> np.ndarray:
    """Proportional velocity toward ``goals`` (2, N), each robot's speed capped at the limit."""
    positions = _check_2n("positions", positions)
    goals = _check_2n("goals", goals, positions.shape[1])
    return limit_norms(gain * (goals - positions), magnitude_limit)


# -- barrier certificates -------------------------------------------------------------------


@lru_cache(maxsize=64)
def _pairs(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Index arrays of the pair constraints for N robots (the pattern is fixed, values move)."""
    i, j = np.triu_indices(n, k=1)
    return i, j, np.arange(i.size)


def _pair_rows(
    positions: np.ndarray, barrier_gain: float, safety_radius: float
) -> tuple[np.ndarray, np.ndarray]:
    """Pair rows ``-2 Δpᵀ (u_i - u_j) <= γ h³``, ``h = |Δp|² - r²``, on u = [ux0, uy0, ux1, ...]."""
    n = positions.shape[1]
    i, j, rows = _pairs(n)
    x, y = positions[0], positions[1]
    dx = x[i] - x[j]
    dy = y[i] - y[j]
    h = dx * dx + dy * dy - safety_radius * safety_radius
    a = np.zeros((rows.size, 2 * n))
    a[rows, 2 * i] = -2.0 * dx
    a[rows, 2 * i + 1] = -2.0 * dy
    a[rows, 2 * j] = 2.0 * dx
    a[rows, 2 * j + 1] = 2.0 * dy
    return a, barrier_gain * h**3


def _wall_bounds(
    positions: np.ndarray,
    barrier_gain: float,
    safety_radius: float,
    boundary: tuple[float, float, float, float],
) -> tuple[np.ndarray, np.ndarray]:
    """The wall rows as bounds ``lower <= u <= upper`` on each robot's own velocity.

    Each wall row of the official certificate involves one variable (``±u_x`` or ``±u_y``), so
    the four rows per robot are exactly simple bounds; the solver handles those more cheaply.
    """
    x_min, x_max, y_min, y_max = boundary
    half = safety_radius / 2.0
    k = BOUNDARY_GAIN_FACTOR * barrier_gain
    x, y = positions[0], positions[1]
    upper = np.empty(2 * x.size)
    lower = np.empty(2 * x.size)
    upper[0::2] = k * (x_max - half - x) ** 3
    lower[0::2] = -(k * (-x_min - half + x) ** 3)
    upper[1::2] = k * (y_max - half - y) ** 3
    lower[1::2] = -(k * (-y_min - half + y) ** 3)
    return lower, upper


def barrier_constraints(
    positions: np.ndarray,
    *,
    barrier_gain: float = BARRIER_GAIN,
    safety_radius: float = SAFETY_RADIUS,
    boundary: tuple[float, float, float, float] = BOUNDARY,
) -> tuple[np.ndarray, np.ndarray]:
    """The certificate's linear constraints ``A u <= b`` on the stacked input u (2N,).

    Same rows, in the same order, as ``create_single_integrator_barrier_certificate_with_
    boundary``: u is [u_x0, u_y0, u_x1, u_y1, ...]; one row per pair (i < j), then four rows
    per robot for the walls (+y, -y, +x, -x) with ``(x_min, x_max, y_min, y_max)`` shrunk by
    r/2, each ``±u <= 0.4 γ h_wall³``. Public so that callers and tests can inspect the QP.
    """
    positions = _check_2n("positions", positions)
    n = positions.shape[1]
    a_pairs, b_pairs = _pair_rows(positions, barrier_gain, safety_radius)
    lower, upper = _wall_bounds(positions, barrier_gain, safety_radius, boundary)
    a_walls = np.zeros((4 * n, 2 * n))
    b_walls = np.empty(4 * n)
    robots = np.arange(n)
    a_walls[4 * robots, 2 * robots + 1] = 1.0
    b_walls[0::4] = upper[1::2]
    a_walls[4 * robots + 1, 2 * robots + 1] = -1.0
    b_walls[1::4] = -lower[1::2]
    a_walls[4 * robots + 2, 2 * robots] = 1.0
    b_walls[2::4] = upper[0::2]
    a_walls[4 * robots + 3, 2 * robots] = -1.0
    b_walls[3::4] = -lower[0::2]
    return np.vstack((a_pairs, a_walls)), np.concatenate((b_pairs, b_walls))


def solve_barrier_qp(
    u_nominal: np.ndarray,
    a: np.ndarray,
    b: np.ndarray,
    lower: np.ndarray | None = None,
    upper: np.ndarray | None = None,
    *,
    tolerance: float = QP_TOLERANCE,
) -> np.ndarray | None:
    """min |u - u_nominal|² s.t. ``a u <= b`` and ``lower <= u <= upper``; u is (2N,).

    Returns None when the constraints are inconsistent (robots already deep inside each other
    or a wall), so that the caller decides what a safe fallback is.
    """
    if _daqp is None:  # pragma: no cover - depends on the environment
        raise GutlabError(
            "the barrier certificates need the 'daqp' QP solver", suggestion="pip install daqp"
        )
    m = u_nominal.size
    if lower is None:
        lower = np.full(m, -np.inf)
    if upper is None:
        upper = np.full(m, np.inf)
    bupper = np.ascontiguousarray(np.concatenate((upper, b)), dtype=float)
    blower = np.ascontiguousarray(np.concatenate((lower, np.full(b.size, -np.inf))), dtype=float)
    # DAQP: min ½ uᵀHu + fᵀu, H = 2I, f = -2 u_nom, i.e. |u - u_nom|² up to a constant; the
    # first m entries of the bounds are simple bounds on u, the rest belong to the rows of a.
    u, _, flag, _ = _daqp.solve(
        2.0 * np.eye(m),
        -2.0 * np.ascontiguousarray(u_nominal, dtype=float),
        np.ascontiguousarray(a, dtype=float),
        bupper,
        blower,
        np.zeros(bupper.size, dtype=np.intc),
        primal_tol=tolerance,
        eps_prox=0.0,
    )
    if flag != 1:
        return None
    return np.asarray(u, dtype=float)


def si_barrier_certificate(
    dxi: np.ndarray,
    positions: np.ndarray,
    *,
    barrier_gain: float = BARRIER_GAIN,
    safety_radius: float = SAFETY_RADIUS,
    magnitude_limit: float = BARRIER_MAGNITUDE_LIMIT,
    boundary: tuple[float, float, float, float] = BOUNDARY,
    extra: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """Closest velocities to ``dxi`` (2, N) that keep the points apart and inside the arena.

    As ``create_single_integrator_barrier_certificate_with_boundary``: the nominal input is
    first capped at ``magnitude_limit``, then the QP of ``barrier_constraints`` is solved (its
    answer is not capped again, as in the official tool). If the QP has no solution, which
    only happens when points are already well inside each other's safety radius and wedged
    against a wall, every robot is stopped.

    ``extra`` = (A, b) adds rows ``A u <= b`` on the same stacked input (u = [ux0, uy0, ...]),
    e.g. the obstacle-region rows of :mod:`gutlab.robotarium.obstacles`: the scene's own
    constraints join the same QP rather than filtering its answer afterwards, which could
    undo the separation the certificate guarantees.
    """
    positions = _check_2n("positions", positions)
    dxi = _check_2n("dxi", dxi, positions.shape[1])
    n = positions.shape[1]
    nominal = limit_norms(dxi, magnitude_limit)
    if n == 0:
        return nominal
    u_nom = nominal.reshape(-1, order="F")
    a, b = _pair_rows(positions, barrier_gain, safety_radius)
    if extra is not None and extra[0].shape[0]:
        a = np.vstack((a, extra[0]))
        b = np.concatenate((b, extra[1]))
    lower, upper = _wall_bounds(positions, barrier_gain, safety_radius, boundary)
    if np.all(a @ u_nom <= b) and np.all(u_nom <= upper) and np.all(u_nom >= lower):
        return nominal  # nothing binds: the nominal input is the optimum
    u = solve_barrier_qp(u_nom, a, b, lower, upper)
    if u is None:
        return np.zeros((2, n))
    return u.reshape((2, n), order="F")


def unicycle_barrier_certificate(
    dxu: np.ndarray,
    poses: np.ndarray,
    *,
    barrier_gain: float = BARRIER_GAIN,
    safety_radius: float = UNICYCLE_SAFETY_RADIUS,
    projection_distance: float = PROJECTION_DISTANCE,
    magnitude_limit: float = BARRIER_MAGNITUDE_LIMIT,
    boundary: tuple[float, float, float, float] = BOUNDARY,
) -> np.ndarray:
    """Make unicycle commands [v; ω] safe: map to the projected points, certify, map back.

    As ``create_unicycle_barrier_certificate_with_boundary``: the points ahead of the robots
    are kept ``safety_radius + projection_distance`` (0.17 m by default) apart.
    """
    poses = _check_poses(poses)
    dxu = _check_2n("dxu", dxu, poses.shape[1])
    points = uni_to_si_states(poses, projection_distance=projection_distance)
    dxi = uni_to_si(dxu, poses, projection_distance=projection_distance)
    dxi = si_barrier_certificate(
        dxi,
        points,
        barrier_gain=barrier_gain,
        safety_radius=safety_radius + projection_distance,
        magnitude_limit=magnitude_limit,
        boundary=boundary,
    )
    return si_to_uni(dxi, poses, projection_distance=projection_distance)


# -- the official V2 certificate ------------------------------------------------------------


@lru_cache(maxsize=64)
def _diagonal_speed_rows(n: int) -> np.ndarray:
    """The octagon's four diagonal rows per robot (directions π/4, 3π/4, 5π/4, 7π/4) on the
    stacked input; its four axis rows are simple bounds (see si_barrier_certificate_v2)."""
    angles = np.arange(1, SPEED_POLYGON_SIDES, 2) * (2.0 * np.pi / SPEED_POLYGON_SIDES)
    diagonal = np.stack((np.cos(angles), np.sin(angles)), axis=1)  # (4, 2)
    a = np.zeros((4 * n, 2 * n))
    for robot in range(n):
        a[4 * robot : 4 * robot + 4, 2 * robot : 2 * robot + 2] = diagonal
    a.setflags(write=False)
    return a


def si_barrier_certificate_v2(
    dxi: np.ndarray,
    positions: np.ndarray,
    *,
    barrier_gain: float = V2_BARRIER_GAIN,
    safety_radius: float = V2_SAFETY_RADIUS + 2.0 * V2_PROJECTION_DISTANCE,
    magnitude_limit: float = V2_MAGNITUDE_LIMIT,
    boundary: tuple[float, float, float, float] = BOUNDARY,
    extra: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """The single-integrator QP inside V2's unicycle certificate, on the points ``positions``.

    min |u - dxi|² subject to the pair rows and wall rows of :func:`barrier_constraints`
    (here with V2's gain and radius) and, per robot, the eight rows ``d_k·u <= limit·cos(π/8)``
    of an octagon inscribed in the ``magnitude_limit`` circle. The nominal input is not capped
    first: the speed limit is a constraint like the others, so the answer is the closest
    input that is safe *and* within the limit. With fewer than two points the input is
    returned unchanged (as V2 does: no walls either); an infeasible QP stops every robot.
    ``extra`` = (A, b): more rows on the same stacked input (obstacle regions).
    """
    positions = _check_2n("positions", positions)
    dxi = _check_2n("dxi", dxi, positions.shape[1])
    n = positions.shape[1]
    if n < 2:
        return dxi.copy()
    u_nom = dxi.reshape(-1, order="F")
    a, b = _pair_rows(positions, barrier_gain, safety_radius)
    polygon = _diagonal_speed_rows(n)
    side = magnitude_limit * np.cos(np.pi / SPEED_POLYGON_SIDES)
    a = np.vstack((a, polygon))
    b = np.concatenate((b, np.full(4 * n, side)))
    if extra is not None and extra[0].shape[0]:
        a = np.vstack((a, extra[0]))
        b = np.concatenate((b, extra[1]))
    lower, upper = _wall_bounds(positions, barrier_gain, safety_radius, boundary)
    # the octagon's axis rows (±u_x, ±u_y <= side) are simple bounds, like the walls
    upper = np.minimum(upper, side)
    lower = np.maximum(lower, -side)
    if np.all(a @ u_nom <= b) and np.all(u_nom <= upper) and np.all(u_nom >= lower):
        return dxi.copy()  # nothing binds: the nominal input is the optimum
    u = solve_barrier_qp(u_nom, a, b, lower, upper)
    if u is None:
        return np.zeros((2, n))
    return u.reshape((2, n), order="F")


def unicycle_barrier_certificate_v2(
    dxu: np.ndarray,
    poses: np.ndarray,
    *,
    barrier_gain: float = V2_BARRIER_GAIN,
    safety_radius: float = V2_SAFETY_RADIUS,
    projection_distance: float = V2_PROJECTION_DISTANCE,
    magnitude_limit: float = V2_MAGNITUDE_LIMIT,
    boundary: tuple[float, float, float, float] = BOUNDARY,
    extra: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]] | None = None,
) -> np.ndarray:
    """The official V2 ``create_uni_barrier_certificate_with_boundary`` applied to [v; ω].

    The commands are mapped to the velocities of the points ``projection_distance`` ahead,
    certified by :func:`si_barrier_certificate_v2` with the points kept ``safety_radius + 2 ×
    projection_distance`` apart, and mapped back with V2's map, which does not clip ω (the
    wheel limit is the caller's, see :func:`limit_wheel_speeds`). ``extra(points)`` returns
    more rows (A, b) on the points' stacked velocities, e.g. obstacle regions.
    """
    poses = _check_poses(poses)
    dxu = _check_2n("dxu", dxu, poses.shape[1])
    if poses.shape[1] < 2:
        return dxu.copy()
    points = uni_to_si_states(poses, projection_distance=projection_distance)
    dxi = uni_to_si(dxu, poses, projection_distance=projection_distance)
    dxi = si_barrier_certificate_v2(
        dxi,
        points,
        barrier_gain=barrier_gain,
        safety_radius=safety_radius + 2.0 * projection_distance,
        magnitude_limit=magnitude_limit,
        boundary=boundary,
        extra=None if extra is None else extra(points),
    )
    return si_to_uni(dxi, poses, projection_distance=projection_distance,
                     angular_velocity_limit=np.inf)
