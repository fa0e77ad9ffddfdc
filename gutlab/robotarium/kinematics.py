"""The Robotarium simulator profile: one V2 step of unicycle kinematics plus error counting.

The official simulator is the gate a script must pass before it runs on the real robots, so
this profile reproduces its step exactly (same order, same limits, same counting, same
floating-point expressions) rather than approximating it: a trajectory computed here matches
the official one to round-off (checked against recorded trajectories in the tests).

Order of one step, as in the official V2 ``step()``:

1. count errors on the *current* poses and the *commanded* velocities
   (boundary: the step counts once if any robot is strictly outside the closed arena
   rectangle; collision: every pair of robots whose collision points, each robot's centre
   moved ``COLLISION_OFFSET`` forward along its heading, are ``<= COLLISION_DISTANCE`` apart
   counts once; actuator: the step counts once if any wheel speed is ``> MAX_WHEEL_SPEED``);
2. clip each wheel speed to ±``MAX_WHEEL_SPEED`` separately and convert back to [v; ω];
3. integrate forward Euler over ``DT`` with the heading *before* the step;
4. wrap θ to (−π, π] with ``arctan2(sin θ, cos θ)``.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np

from gutlab.errors import GutlabError

ARENA_X: tuple[float, float] = (-1.6, 1.6)  # symmetric: the checks below rely on it
ARENA_Y: tuple[float, float] = (-1.0, 1.0)
BOUNDARY: tuple[float, float, float, float] = (*ARENA_X, *ARENA_Y)
MAX_ROBOTS = 20
ROBOT_DIAMETER = 0.11
WHEEL_RADIUS = 0.016
BASE_LENGTH = 0.11
MAX_LINEAR_VELOCITY = 0.2
MAX_WHEEL_SPEED = MAX_LINEAR_VELOCITY / WHEEL_RADIUS  # 12.5 rad/s exactly in binary64
DT = 0.033
COLLISION_OFFSET = 0.025
COLLISION_DISTANCE = 0.135

# The official expressions, kept literally so that round-off (and hence every <=, > and clip
# decision near a threshold) is the same: wheels = 1/(2r)·(2v ∓ lω), v = r/2·(ωl + ωr),
# ω = r/l·(ωr − ωl).
_INV_2R = 1.0 / (2.0 * WHEEL_RADIUS)
_R_OVER_2 = WHEEL_RADIUS / 2.0
_R_OVER_L = WHEEL_RADIUS / BASE_LENGTH


class StepErrors(NamedTuple):
    """Error counts of one step: 0/1 for boundary and actuator, number of pairs for collision."""

    boundary: int
    collision: int
    actuator: int


@lru_cache(maxsize=64)
def _pair_indices(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Upper-triangle index pairs (i < j), cached because N is fixed within a run."""
    i, j = np.triu_indices(n, k=1)
    return i, j


def uni_to_wheels(velocities: np.ndarray) -> np.ndarray:
    """[v; ω] (2, N) -> [left; right] wheel angular speeds (2, N) in rad/s (official formula)."""
    two_v = 2.0 * velocities[0]
    lw = BASE_LENGTH * velocities[1]
    return np.stack((_INV_2R * (two_v - lw), _INV_2R * (two_v + lw)))


def wheels_to_uni(wheels: np.ndarray) -> np.ndarray:
    """[left; right] wheel angular speeds (2, N) -> [v; ω] (2, N) (official formula)."""
    left, right = wheels[0], wheels[1]
    return np.stack((_R_OVER_2 * (left + right), _R_OVER_L * (right - left)))


def limit_velocities(velocities: np.ndarray) -> np.ndarray:
    """Clip each wheel separately to ±MAX_WHEEL_SPEED and return the [v; ω] actually driven."""
    wheels = np.clip(uni_to_wheels(velocities), -MAX_WHEEL_SPEED, MAX_WHEEL_SPEED)
    return wheels_to_uni(wheels)


def _count(
    x: np.ndarray, y: np.ndarray, cos: np.ndarray, sin: np.ndarray, wheels: np.ndarray
) -> StepErrors:
    """Error counts from pieces the step computes anyway (so nothing is computed twice)."""
    # |x| > 1.6 is exactly "x < -1.6 or x > 1.6" (negation is exact) in half the operations
    boundary = int(np.abs(x).max() > ARENA_X[1] or np.abs(y).max() > ARENA_Y[1])
    n = x.shape[0]
    collision = 0
    if n > 1:
        i, j = _pair_indices(n)
        cx = x + COLLISION_OFFSET * cos
        cy = y + COLLISION_OFFSET * sin
        dx = cx[i] - cx[j]
        dy = cy[i] - cy[j]
        collision = int(np.count_nonzero(np.sqrt(dx * dx + dy * dy) <= COLLISION_DISTANCE))
    actuator = int((np.abs(wheels) > MAX_WHEEL_SPEED).any())
    return StepErrors(boundary, collision, actuator)


def count_errors(poses: np.ndarray, velocities: np.ndarray) -> StepErrors:
    """Errors the official simulator would record for this step (before integrating)."""
    poses, velocities = _check_step_inputs(poses, velocities)
    theta = poses[2]
    return _count(poses[0], poses[1], np.cos(theta), np.sin(theta), uni_to_wheels(velocities))


def _check_step_inputs(poses: np.ndarray, velocities: np.ndarray) -> tuple[np.ndarray, ...]:
    poses = np.asarray(poses, dtype=float)
    velocities = np.asarray(velocities, dtype=float)
    if poses.ndim != 2 or poses.shape[0] != 3 or velocities.shape != (2, poses.shape[1]):
        raise GutlabError(
            f"a Robotarium step needs poses (3, N) and velocities (2, N), got {poses.shape} "
            f"and {velocities.shape}",
            suggestion="rows are x, y, theta and v, omega; one column per robot",
        )
    return poses, velocities


def _advance(poses: np.ndarray, velocities: np.ndarray) -> tuple[np.ndarray, StepErrors]:
    """The step itself, on already-validated float arrays."""
    x, y, theta = poses[0], poses[1], poses[2]
    cos, sin = np.cos(theta), np.sin(theta)
    wheels = uni_to_wheels(velocities)
    errors = _count(x, y, cos, sin, wheels)
    np.clip(wheels, -MAX_WHEEL_SPEED, MAX_WHEEL_SPEED, out=wheels)
    left, right = wheels[0], wheels[1]
    v = _R_OVER_2 * (left + right)
    w = _R_OVER_L * (right - left)
    new = np.empty_like(poses)
    travel = DT * v  # the official expression order, (DT·v)·cos: the same bits, not just close
    new[0] = x + travel * cos
    new[1] = y + travel * sin
    new_theta = theta + DT * w
    new[2] = np.arctan2(np.sin(new_theta), np.cos(new_theta))
    return new, errors


def step(poses: np.ndarray, velocities: np.ndarray) -> tuple[np.ndarray, StepErrors]:
    """One official V2 step: count errors, clip wheels, Euler-integrate, wrap θ.

    ``poses`` is (3, N) [x; y; θ], ``velocities`` (2, N) commanded [v; ω]. Returns the new
    poses (a new array; the input is not modified) and this step's ``StepErrors``.
    """
    poses, velocities = _check_step_inputs(poses, velocities)
    return _advance(poses, velocities)


def replay(initial_poses: np.ndarray, velocities: np.ndarray) -> tuple[np.ndarray, dict[str, int]]:
    """Run a recorded command sequence through the profile, as the official simulator would.

    ``initial_poses`` (3, N), ``velocities`` (T, 2, N) commanded [v; ω] before any limit.
    Returns the poses after each step (T, 3, N) and the total error counts
    ``{'boundary', 'collision', 'actuator'}`` that the official ``debug()`` reports, so a
    script can be checked here before it is submitted.
    """
    initial = np.asarray(initial_poses, dtype=float)
    commands = np.asarray(velocities, dtype=float)
    if initial.ndim != 2 or initial.shape[0] != 3 or not 1 <= initial.shape[1] <= MAX_ROBOTS:
        raise GutlabError(
            f"initial_poses must have shape (3, N) with 1 <= N <= {MAX_ROBOTS}, "
            f"got {initial.shape}",
            suggestion="rows are x, y, theta; one column per robot",
        )
    n = initial.shape[1]
    if commands.ndim != 3 or commands.shape[1:] != (2, n):
        raise GutlabError(
            f"velocities must have shape (T, 2, {n}) for {n} robots, got {commands.shape}",
            suggestion="one [v; omega] (2, N) command per step",
        )
    if not (np.isfinite(initial).all() and np.isfinite(commands).all()):
        raise GutlabError("initial_poses and velocities must be finite (no NaN or inf)")

    out = np.empty((commands.shape[0], 3, n))
    boundary = collision = actuator = 0
    poses = initial
    for t in range(commands.shape[0]):
        poses, errors = _advance(poses, commands[t])
        out[t] = poses
        boundary += errors.boundary
        collision += errors.collision
        actuator += errors.actuator
    return out, {"boundary": boundary, "collision": collision, "actuator": actuator}
