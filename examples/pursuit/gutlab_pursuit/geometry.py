"""Formation slots and the two approach laws (PURSUIT-BRIEF §3, §4), numpy over pursuers.

Positions are (2, N) arrays like the Robotarium's single-integrator points; every function
returns new arrays.
"""

from __future__ import annotations

import math

import numpy as np

ARRIVAL_RADIUS = 0.05
"""Within this distance (m) of its target a pursuer switches to proportional control, so it
does not chatter around the point (brief §4 [ours])."""
ARRIVAL_GAIN = 1.0
"""Gain of that proportional control (the Robotarium scripts' own gain 1)."""


def circle_slots(centre: np.ndarray, n: int, radius: float) -> np.ndarray:
    """Pursuer i = 1..n at angle 2πi/n around ``centre`` (brief §3 [code]): (2, n)."""
    angles = 2 * np.pi * np.arange(1, n + 1) / n
    return centre[:, None] + radius * np.stack((np.cos(angles), np.sin(angles)))


def away_from_nearest_wall(point: np.ndarray, boundary: tuple[float, float, float, float]
                           ) -> float:
    """The direction (rad) from the arena wall nearest ``point`` toward it."""
    x_min, x_max, y_min, y_max = boundary
    gaps = (point[0] - x_min, x_max - point[0], point[1] - y_min, y_max - point[1])
    return (0.0, np.pi, np.pi / 2, -np.pi / 2)[int(np.argmin(gaps))]


def semicircle_slots(centre: np.ndarray, n: int, radius: float, facing: float) -> np.ndarray:
    """A half ring of ``radius`` centred on direction ``facing``: slot j at facing +
    π(j/(n-1) - 1/2), j = 0..n-1 (one slot at ``facing`` for n = 1) (brief §3 [ours]): the
    open side faces the other way, the wall behind the evader being its dead end."""
    if n == 1:
        angles = np.array([facing])
    else:
        angles = facing + np.pi * (np.arange(n) / (n - 1) - 0.5)
    return centre[:, None] + radius * np.stack((np.cos(angles), np.sin(angles)))


def code_line_slots(centre: np.ndarray, n: int, radius: float) -> np.ndarray:
    """The authors' "semicircle" (brief §3 [code], defect D11): slot i = 1..n at centre +
    radius·(sin 45°·(s − 1), cos 45°·(s + 1)), s = ⌊i/2⌋·(−1)^i, points on the line tangent
    to the circle at bearing 135°, ``radius`` apart."""
    i = np.arange(1, n + 1)
    s = (i // 2) * (-1.0) ** i
    half = math.sin(math.pi / 4)
    return centre[:, None] + radius * np.stack((half * (s - 1), half * (s + 1)))


def pure_pursuit(positions: np.ndarray, targets: np.ndarray, speed: float) -> np.ndarray:
    """PP: ``speed`` along each line of sight; proportional within :data:`ARRIVAL_RADIUS`."""
    gap = targets - positions
    distance = np.hypot(gap[0], gap[1])
    far = distance > ARRIVAL_RADIUS
    out = ARRIVAL_GAIN * gap
    out[:, far] = speed * gap[:, far] / distance[far]
    return out


def intercept_times(positions: np.ndarray, targets: np.ndarray, target_velocity: np.ndarray,
                    speed: float) -> np.ndarray:
    """The smallest positive t with ‖q + w t − p‖ = v t per pursuer (nan if none): when a
    pursuer at ``speed`` can meet a target moving at ``target_velocity`` (2,) or (2, N)."""
    w = np.broadcast_to(np.asarray(target_velocity, dtype=float).reshape(2, -1),
                        targets.shape)
    gap = targets - positions
    a = (w * w).sum(axis=0) - speed * speed
    b = 2 * (gap * w).sum(axis=0)
    c = (gap * gap).sum(axis=0)
    out = np.full(a.shape, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        linear = np.abs(a) < 1e-12
        t_lin = -c / b
        out[linear] = np.where(t_lin[linear] > 0, t_lin[linear], np.nan)
        root = np.sqrt(b * b - 4 * a * c)
        for sign in (-1.0, 1.0):
            t = (-b + sign * root) / (2 * a)
            ok = ~linear & np.isfinite(t) & (t > 0) & ~(out <= t)
            out[ok] = t[ok]
    return out


def intercept_points(positions: np.ndarray, targets: np.ndarray, target_velocity: np.ndarray,
                     speed: float) -> np.ndarray:
    """Where each pursuer meets its moving target, the target itself where it cannot."""
    t = intercept_times(positions, targets, target_velocity, speed)
    w = np.broadcast_to(np.asarray(target_velocity, dtype=float).reshape(2, -1),
                        targets.shape)
    return np.where(np.isfinite(t), targets + w * np.nan_to_num(t), targets)


def constant_bearing(positions: np.ndarray, targets: np.ndarray, target_velocity: np.ndarray,
                     speed: float) -> np.ndarray:
    """CB: the heading λ + asin((‖w‖/v) sin(θ_w − λ)) that keeps the line of sight's bearing,
    at ``speed``; pure pursuit where no intercept exists, proportional on arrival."""
    w = np.broadcast_to(np.asarray(target_velocity, dtype=float).reshape(2, -1),
                        targets.shape)
    gap = targets - positions
    sight = np.arctan2(gap[1], gap[0])
    ratio = np.hypot(w[0], w[1]) / speed * np.sin(np.arctan2(w[1], w[0]) - sight)
    lead = np.abs(ratio) <= 1
    lead &= np.isfinite(intercept_times(positions, targets, w, speed))
    lead &= np.hypot(gap[0], gap[1]) > ARRIVAL_RADIUS
    out = pure_pursuit(positions, targets, speed)
    heading = sight[lead] + np.arcsin(ratio[lead])
    out[:, lead] = speed * np.stack((np.cos(heading), np.sin(heading)))
    return out
