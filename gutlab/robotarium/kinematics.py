"""The Robotarium simulator profile: one V2 step of unicycle kinematics plus error counting.

The official simulator is the gate a script must pass before it runs on the real robots, so
this profile reproduces its step exactly (same order, same limits, same counting) rather than
approximating it: a trajectory computed here matches the official one to round-off.

Order of one step, as in the official V2 ``step()``:

1. count errors on the *current* poses and the *commanded* velocities
   (boundary: the step counts once if any robot is outside the arena; collision: every pair of
   robots whose collision points are within the threshold counts; actuator: the step counts
   once if any wheel speed is beyond the limit);
2. clip each wheel speed to ±``MAX_WHEEL_SPEED`` separately and convert back to [v; ω];
3. integrate forward Euler over ``DT``;
4. wrap θ to (−π, π].
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

import numpy as np

from gutlab.errors import GutlabError

ARENA_X: tuple[float, float] = (-1.6, 1.6)
ARENA_Y: tuple[float, float] = (-1.0, 1.0)
BOUNDARY: tuple[float, float, float, float] = (*ARENA_X, *ARENA_Y)
ROBOT_DIAMETER = 0.11
WHEEL_RADIUS = 0.016
BASE_LENGTH = 0.11
MAX_WHEEL_SPEED = 12.5
DT = 0.033
COLLISION_OFFSET = 0.025
COLLISION_DISTANCE = 0.135
ACTUATOR_LIMIT = 0.2 / 0.016

_HALF_BASE = BASE_LENGTH / 2.0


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
    """[v; ω] (2, N) -> [left; right] wheel angular speeds (2, N) in rad/s."""
    v = velocities[0]
    w = velocities[1] * _HALF_BASE
    return np.stack(((v - w) / WHEEL_RADIUS, (v + w) / WHEEL_RADIUS))


def wheels_to_uni(wheels: np.ndarray) -> np.ndarray:
    """[left; right] wheel angular speeds (2, N) -> [v; ω] (2, N)."""
    left, right = wheels[0], wheels[1]
    return np.stack(
        (WHEEL_RADIUS * (left + right) / 2.0, WHEEL_RADIUS * (right - left) / BASE_LENGTH)
    )


def _count(
    x: np.ndarray, y: np.ndarray, cos: np.ndarray, sin: np.ndarray, wheels: np.ndarray
) -> StepErrors:
    """Error counts from pieces the step computes anyway (so nothing is computed twice)."""
    outside = (x < ARENA_X[0]) | (x > ARENA_X[1]) | (y < ARENA_Y[0]) | (y > ARENA_Y[1])
    boundary = int(outside.any())
    n = x.shape[0]
    collision = 0
    if n > 1:
        cx = x + COLLISION_OFFSET * cos
        cy = y + COLLISION_OFFSET * sin
        i, j = _pair_indices(n)
        dist = np.hypot(cx[i] - cx[j], cy[i] - cy[j])
        collision = int(np.count_nonzero(dist <= COLLISION_DISTANCE))
    actuator = int((np.abs(wheels) > ACTUATOR_LIMIT).any())
    return StepErrors(boundary, collision, actuator)


def count_errors(poses: np.ndarray, velocities: np.ndarray) -> StepErrors:
    """Errors the official simulator would record for this step (before integrating)."""
    theta = poses[2]
    return _count(poses[0], poses[1], np.cos(theta), np.sin(theta), uni_to_wheels(velocities))


def limit_velocities(velocities: np.ndarray) -> np.ndarray:
    """Clip each wheel separately to ±MAX_WHEEL_SPEED and return the [v; ω] actually driven."""
    wheels = np.clip(uni_to_wheels(velocities), -MAX_WHEEL_SPEED, MAX_WHEEL_SPEED)
    return wheels_to_uni(wheels)


def step(poses: np.ndarray, velocities: np.ndarray) -> tuple[np.ndarray, StepErrors]:
    """One official V2 step: count errors, clip wheels, Euler-integrate, wrap θ.

    ``poses`` is (3, N) [x; y; θ], ``velocities`` (2, N) commanded [v; ω]. Returns the new
    poses (a new array; the input is not modified) and this step's ``StepErrors``.
    """
    if poses.ndim != 2 or poses.shape[0] != 3 or velocities.shape != (2, poses.shape[1]):
        raise GutlabError(
            f"step needs poses (3, N) and velocities (2, N), got {poses.shape} and "
            f"{velocities.shape}"
        )
    x, y, theta = poses[0], poses[1], poses[2]
    cos, sin = np.cos(theta), np.sin(theta)
    wheels = uni_to_wheels(velocities)
    errors = _count(x, y, cos, sin, wheels)
    np.clip(wheels, -MAX_WHEEL_SPEED, MAX_WHEEL_SPEED, out=wheels)
    left, right = wheels[0], wheels[1]
    v = WHEEL_RADIUS * (left + right) / 2.0
    w = WHEEL_RADIUS * (right - left) / BASE_LENGTH
    new = np.empty((3, poses.shape[1]))
    new[0] = x + DT * v * cos
    new[1] = y + DT * v * sin
    new_theta = theta + DT * w
    new[2] = np.arctan2(np.sin(new_theta), np.cos(new_theta))
    return new, errors


def replay(
    initial_poses: np.ndarray, velocities: np.ndarray
) -> tuple[np.ndarray, dict[str, int]]:
    """Run a recorded command sequence through the profile, as the official simulator would.

    ``initial_poses`` (3, N), ``velocities`` (T, 2, N). Returns the poses after each step
    (T, 3, N) and the total error counts ``{'boundary', 'collision', 'actuator'}`` that the
    official ``debug()`` reports.
    """
    initial = np.asarray(initial_poses, dtype=float)
    commands = np.asarray(velocities, dtype=float)
    if initial.ndim != 2 or initial.shape[0] != 3 or initial.shape[1] < 1:
        raise GutlabError(
            f"initial_poses must have shape (3, N) with N >= 1, got {initial.shape}",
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
    totals = {"boundary": 0, "collision": 0, "actuator": 0}
    poses = initial
    for t in range(commands.shape[0]):
        poses, errors = step(poses, commands[t])
        out[t] = poses
        totals["boundary"] += errors.boundary
        totals["collision"] += errors.collision
        totals["actuator"] += errors.actuator
    return out, totals
