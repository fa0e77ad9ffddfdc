"""The Robotarium control stack: position control, barrier certificates, si <-> unicycle maps.

Scripts that run on the Robotarium plan for single integrators (points that move where they are
told), keep them apart and inside the arena with barrier certificates, and turn the result into
unicycle commands with a near-identity map of a point a little ahead of each robot. This module
is that stack, written for speed: everything is vectorised over robots and the certificate is a
small dense QP solved with DAQP (a dual active-set solver: it starts at the unconstrained
minimum, the nominal input, and only adds the few constraints that bind, which is why it beats
interior-point solvers such as cvxopt, the official simulator's choice, by an order of
magnitude on these problems).

Shapes follow the Robotarium convention: poses (3, N) [x; y; θ], single-integrator velocities
and positions (2, N), unicycle commands (2, N) [v; ω].
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from gutlab.errors import GutlabError
from gutlab.robotarium.kinematics import BOUNDARY

try:  # optional at import time so that the kinematics profile works without the QP solver
    import daqp as _daqp
except ImportError:  # pragma: no cover - depends on the environment
    _daqp = None

PROJECTION_DISTANCE = 0.05
LINEAR_VELOCITY_GAIN = 1.0
ANGULAR_VELOCITY_LIMIT = np.pi
POSITION_GAIN = 1.0
POSITION_MAGNITUDE_LIMIT = 0.15
BARRIER_GAIN = 100.0
SAFETY_RADIUS = 0.17
BARRIER_MAGNITUDE_LIMIT = 0.2
BOUNDARY_GAIN_FACTOR = 0.4  # the wall constraints use 0.4 x the barrier gain


def _check_2n(name: str, array: np.ndarray, n: int | None = None) -> None:
    """Raise a clear error for an array that is not (2, N) (and N == n if given)."""
    if array.ndim != 2 or array.shape[0] != 2 or (n is not None and array.shape[1] != n):
        want = f"(2, {n})" if n is not None else "(2, N)"
        raise GutlabError(f"{name} must have shape {want}, got {array.shape}")


def _check_poses(poses: np.ndarray) -> None:
    if poses.ndim != 2 or poses.shape[0] != 3:
        raise GutlabError(f"poses must have shape (3, N), got {poses.shape}")


def limit_norms(velocities: np.ndarray, limit: float) -> np.ndarray:
    """Scale each column whose Euclidean norm exceeds ``limit`` down to ``limit`` (a copy)."""
    norms = np.hypot(velocities[0], velocities[1])
    scale = np.where(norms > limit, limit / np.maximum(norms, 1e-300), 1.0)
    return velocities * scale


# -- single integrator <-> unicycle ---------------------------------------------------------


def uni_to_si_states(
    poses: np.ndarray, *, projection_distance: float = PROJECTION_DISTANCE
) -> np.ndarray:
    """The points ``projection_distance`` ahead of each robot: the states the si layer steers."""
    _check_poses(poses)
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
    linear_velocity_gain: float = LINEAR_VELOCITY_GAIN,
    angular_velocity_limit: float = ANGULAR_VELOCITY_LIMIT,
) -> np.ndarray:
    """Unicycle [v; ω] that move the projected point with velocity ``dxi`` (2, N).

    Exact for the point ahead of the robot (a near-identity diffeomorphism) as long as ω is
    not clipped and the gain is 1; ω is clipped to ±``angular_velocity_limit``.
    """
    _check_poses(poses)
    _check_2n("dxi", dxi, poses.shape[1])
    cos, sin = np.cos(poses[2]), np.sin(poses[2])
    v = linear_velocity_gain * (cos * dxi[0] + sin * dxi[1])
    w = (cos * dxi[1] - sin * dxi[0]) / projection_distance
    np.clip(w, -angular_velocity_limit, angular_velocity_limit, out=w)
    return np.stack((v, w))


def uni_to_si(
    dxu: np.ndarray, poses: np.ndarray, *, projection_distance: float = PROJECTION_DISTANCE
) -> np.ndarray:
    """Velocity (2, N) of the projected point under unicycle commands [v; ω]: inverse of si_to_uni."""
    _check_poses(poses)
    _check_2n("dxu", dxu, poses.shape[1])
    cos, sin = np.cos(poses[2]), np.sin(poses[2])
    v, w = dxu[0], dxu[1]
    pw = projection_distance * w
    return np.stack((cos * v - sin * pw, sin * v + cos * pw))


# -- position controller --------------------------------------------------------------------


def si_position_controller(
    positions: np.ndarray,
    goals: np.ndarray,
    *,
    gain: float = POSITION_GAIN,
    magnitude_limit: float = POSITION_MAGNITUDE_LIMIT,
) -> np.ndarray:
    """Proportional velocity toward ``goals`` (2, N), each robot's speed capped at the limit."""
    _check_2n("positions", positions)
    _check_2n("goals", goals, positions.shape[1])
    return limit_norms(gain * (goals - positions), magnitude_limit)


# -- barrier certificates -------------------------------------------------------------------


@lru_cache(maxsize=64)
def _constraint_pattern(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Index arrays of the constraint matrix for N robots (the pattern is fixed, values move)."""
    i, j = np.triu_indices(n, k=1)
    pairs = np.arange(i.size)
    robots = np.arange(n)
    return i, j, pairs, robots


def barrier_constraints(
    positions: np.ndarray,
    *,
    barrier_gain: float = BARRIER_GAIN,
    safety_radius: float = SAFETY_RADIUS,
    boundary: tuple[float, float, float, float] = BOUNDARY,
) -> tuple[np.ndarray, np.ndarray]:
    """The certificate's linear constraints ``A u <= b`` on the stacked input u (2N,).

    u is ordered [u_x0, u_y0, u_x1, u_y1, ...]. One row per pair (i < j):
    ``-2 Δpᵀ (u_i - u_j) <= γ h³`` with ``h = |Δp|² - r²``; then four rows per robot for the
    walls ``(x_min, x_max, y_min, y_max)`` shrunk by r/2, each ``±u <= 0.4 γ h_wall³``.
    """
    _check_2n("positions", positions)
    n = positions.shape[1]
    i, j, pairs, robots = _constraint_pattern(n)
    n_pairs = pairs.size
    a = np.zeros((n_pairs + 4 * n, 2 * n))
    b = np.empty(n_pairs + 4 * n)

    x, y = positions[0], positions[1]
    dx = x[i] - x[j]
    dy = y[i] - y[j]
    h = dx * dx + dy * dy - safety_radius * safety_radius
    a[pairs, 2 * i] = -2.0 * dx
    a[pairs, 2 * i + 1] = -2.0 * dy
    a[pairs, 2 * j] = 2.0 * dx
    a[pairs, 2 * j + 1] = 2.0 * dy
    b[:n_pairs] = barrier_gain * h**3

    x_min, x_max, y_min, y_max = boundary
    half = safety_radius / 2.0
    wall_gain = BOUNDARY_GAIN_FACTOR * barrier_gain
    rows = n_pairs + 4 * robots
    a[rows, 2 * robots + 1] = 1.0  # top wall: u_y <= k (y_max - r/2 - y)^3
    b[rows] = wall_gain * (y_max - half - y) ** 3
    a[rows + 1, 2 * robots + 1] = -1.0  # bottom wall
    b[rows + 1] = wall_gain * (y - y_min - half) ** 3
    a[rows + 2, 2 * robots] = 1.0  # right wall
    b[rows + 2] = wall_gain * (x_max - half - x) ** 3
    a[rows + 3, 2 * robots] = -1.0  # left wall
    b[rows + 3] = wall_gain * (x - x_min - half) ** 3
    return a, b


def solve_barrier_qp(
    u_nominal: np.ndarray, a: np.ndarray, b: np.ndarray, *, primal_tol: float = 1e-9
) -> np.ndarray:
    """min |u - u_nominal|² s.t. ``a u <= b``, for stacked u (2N,); returns u (2N,).

    If the constraints are inconsistent (robots already deep inside each other or a wall) the
    solver has no answer; the command that needs none is returned: zero velocity.
    """
    if _daqp is None:  # pragma: no cover - depends on the environment
        raise GutlabError(
            "the barrier certificates need the 'daqp' QP solver", suggestion="pip install daqp"
        )
    m = u_nominal.size
    # DAQP: min 1/2 uᵀHu + fᵀu s.t. A u <= b; with H = 2I, f = -2 u_nom that is |u - u_nom|².
    u, _, flag, _ = _daqp.solve(
        2.0 * np.eye(m),  # fresh each call: the solver takes writable buffers
        -2.0 * np.ascontiguousarray(u_nominal, dtype=float),
        np.ascontiguousarray(a, dtype=float),
        np.ascontiguousarray(b, dtype=float),
        primal_tol=primal_tol,
    )
    if flag < 1:
        return np.zeros(m)
    return np.asarray(u, dtype=float)


def si_barrier_certificate(
    dxi: np.ndarray,
    positions: np.ndarray,
    *,
    barrier_gain: float = BARRIER_GAIN,
    safety_radius: float = SAFETY_RADIUS,
    magnitude_limit: float = BARRIER_MAGNITUDE_LIMIT,
    boundary: tuple[float, float, float, float] = BOUNDARY,
) -> np.ndarray:
    """Closest velocities to ``dxi`` (2, N) that keep robots apart and inside the arena.

    The nominal input is first capped at ``magnitude_limit`` (as the official tools do), the QP
    of ``barrier_constraints`` is solved, and the result is capped at ``magnitude_limit`` again,
    since the robots cannot drive faster anyway.
    """
    _check_2n("positions", positions)
    _check_2n("dxi", dxi, positions.shape[1])
    n = positions.shape[1]
    nominal = limit_norms(dxi, magnitude_limit)
    if n == 0:
        return nominal
    a, b = barrier_constraints(
        positions, barrier_gain=barrier_gain, safety_radius=safety_radius, boundary=boundary
    )
    u_nom = nominal.reshape(-1, order="F")
    if np.all(a @ u_nom <= b):  # nothing binds: the nominal input is already safe
        return nominal
    u = solve_barrier_qp(u_nom, a, b)
    return limit_norms(u.reshape((2, n), order="F"), magnitude_limit)


def unicycle_barrier_certificate(
    dxu: np.ndarray,
    poses: np.ndarray,
    *,
    projection_distance: float = PROJECTION_DISTANCE,
    barrier_gain: float = BARRIER_GAIN,
    safety_radius: float = SAFETY_RADIUS,
    magnitude_limit: float = BARRIER_MAGNITUDE_LIMIT,
    boundary: tuple[float, float, float, float] = BOUNDARY,
) -> np.ndarray:
    """Make unicycle commands [v; ω] safe: map to the projected points, certify, map back."""
    _check_poses(poses)
    _check_2n("dxu", dxu, poses.shape[1])
    points = uni_to_si_states(poses, projection_distance=projection_distance)
    dxi = uni_to_si(dxu, poses, projection_distance=projection_distance)
    dxi = si_barrier_certificate(
        dxi,
        points,
        barrier_gain=barrier_gain,
        safety_radius=safety_radius,
        magnitude_limit=magnitude_limit,
        boundary=boundary,
    )
    return si_to_uni(dxi, poses, projection_distance=projection_distance)
