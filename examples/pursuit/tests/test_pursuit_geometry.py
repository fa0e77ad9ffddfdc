"""Slots, approach laws, the capture rule and the pure-saddle property (PURSUIT-BRIEF §2-§4, §8),
each against the brief's definitions written out here."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from gutlab_pursuit import geometry
from gutlab_pursuit.scenario import scenario_config
from gutlab_pursuit.world import World

from gutlab.tree import load_game_file

CONF = Path(__file__).resolve().parent.parent / "gutlab_pursuit" / "conf"
BOUNDARY = (-1.6, 1.6, -1.0, 1.0)


def test_circle_slots_sit_at_two_pi_i_over_n():
    centre = np.array([0.3, -0.2])
    for n in (1, 3, 5):
        slots = geometry.circle_slots(centre, n, 0.2)
        for i in range(1, n + 1):
            angle = 2 * math.pi * i / n
            expected = centre + 0.2 * np.array([math.cos(angle), math.sin(angle)])
            np.testing.assert_allclose(slots[:, i - 1], expected, atol=1e-12)


@pytest.mark.parametrize(("point", "facing"), [
    ((-1.5, 0.0), 0.0), ((1.5, 0.1), math.pi), ((0.0, -0.9), math.pi / 2),
    ((0.2, 0.95), -math.pi / 2)])
def test_semicircle_is_a_half_ring_facing_away_from_the_nearest_wall(point, facing):
    centre = np.array(point)
    assert geometry.away_from_nearest_wall(centre, BOUNDARY) == pytest.approx(facing)
    slots = geometry.semicircle_slots(centre, 3, 0.3, facing)
    gaps = slots - centre[:, None]
    np.testing.assert_allclose(np.hypot(*gaps), 0.3)
    angles = np.arctan2(gaps[1], gaps[0])
    expected = [facing - math.pi / 2, facing, facing + math.pi / 2]
    np.testing.assert_allclose(np.cos(angles - expected), 1.0)


def test_code_line_reproduces_the_codes_five_points():
    slots = geometry.code_line_slots(np.zeros(2), 5, 0.3)
    h = 0.3 * math.sqrt(0.5)
    expected = [(-h, h), (0, 2 * h), (-2 * h, 0), (h, 3 * h), (-3 * h, -h)]
    np.testing.assert_allclose(slots.T, expected, atol=1e-12)
    np.testing.assert_allclose(np.hypot(*slots), [0.3, 0.424264, 0.424264, 0.670820, 0.670820],
                               atol=1e-6)


def test_pure_pursuit_points_along_the_line_of_sight():
    rng = np.random.default_rng(1)
    p, q = rng.uniform(-1, 1, (2, 50)), rng.uniform(-1, 1, (2, 50))
    u = geometry.pure_pursuit(p, q, 0.105)
    far = np.hypot(*(q - p)) > geometry.ARRIVAL_RADIUS
    np.testing.assert_allclose(np.hypot(*u[:, far]), 0.105)
    gap = (q - p)[:, far]
    cross = u[0, far] * gap[1] - u[1, far] * gap[0]
    np.testing.assert_allclose(cross, 0.0, atol=1e-15)
    assert np.all((u[:, far] * gap).sum(axis=0) > 0)


def test_constant_bearing_holds_the_line_of_sight_against_a_straight_target():
    p = np.array([[0.0], [0.0]])
    q = np.array([[1.0], [0.5]])
    w = np.array([0.0, 0.08])  # the target moves straight north at 0.08 m/s
    speed, dt = 0.1, 0.01
    bearing = math.atan2(*(q - p)[::-1, 0])
    for _ in range(500):
        u = geometry.constant_bearing(p, q, w, speed)
        np.testing.assert_allclose(np.hypot(*u), speed)
        p = p + dt * u
        q = q + dt * w[:, None]
        if np.hypot(*(q - p)) < 0.1:
            break
        assert math.atan2(*(q - p)[::-1, 0]) == pytest.approx(bearing, abs=1e-9)


def test_intercept_time_solves_the_meeting_equation():
    p, q, w, v = np.array([[0.0], [0.0]]), np.array([[1.0], [0.5]]), np.array([0.0, 0.08]), 0.1
    t = geometry.intercept_times(p, q, w, v)[0]
    meet = q[:, 0] + w * t
    assert np.hypot(*meet) == pytest.approx(v * t)
    assert math.isnan(geometry.intercept_times(p, q, np.array([0.0, 0.5]), v)[0])  # too fast


def world(**capture) -> World:
    mapping = {"name": "t", "max_steps": 10, "speed_ratio": 1.05,
               "evader": {"start": [0.0, 0.0, 0.0]},
               "pursuers": {"start": [[1, 0.5, 0], [-1, 0.5, 0], [0, -0.8, 0]]},
               "capture": capture}
    sc = scenario_config(mapping, source="t.yaml")
    from gutlab_pursuit.methods import PP
    return World(sc, PP, {}, None, np.random.default_rng(0))


@pytest.mark.parametrize("formation", ["circle", "semicircle"])
def test_capture_fires_for_both_formations(formation):
    w = world()
    evader = np.array([0.1, 0.0])
    slots = w.slots(formation, evader)
    poses = np.zeros((3, 4))
    poses[:2, 0], poses[:2, 1:] = evader, slots
    assert w.capture(poses)
    gaps = slots - evader[:, None]
    poses[:2, 1:] = evader[:, None] + gaps * (0.34 / np.hypot(*gaps))  # just outside
    assert not w.capture(poses)


def test_the_mean_rule_tolerates_one_far_pursuer():
    poses = np.zeros((3, 4))
    poses[0, 1:] = [0.1, 0.1, 0.7]  # mean 0.3, one at 0.7
    assert world(rule="mean", threshold=0.33).capture(poses)
    assert not world(rule="all", threshold=0.33).capture(poses)


def test_the_pursuit_game_has_a_pure_saddle_picking_the_shorter_distances():
    """Each matrix is coefficient x distance (brief §2.1): the pursuers take the smaller d,
    the evader the larger coefficient, whatever the draws."""
    tree = load_game_file(CONF / "game" / "pursuit.yaml")
    first, second = tree.levels
    rng = np.random.default_rng(5)
    for _ in range(40):
        d = {s: rng.uniform(0.1, 3.0, 3) for s in first.ally.strategies}
        state = {first.observed_key(s, b): float(v) for s in d
                 for b, v in zip(("d_form", "d_pp", "d_cb"), d[s], strict=True)}
        decision = tree.solve(state, rng=rng)
        formation = min(d, key=lambda s: d[s][0])
        approach = "pp" if d[formation][1] < d[formation][2] else "cb"
        assert decision.path == (formation, approach)
        root = decision.subgames[0]
        assert root.solution.pure
        assert root.solution.adversary[1] == 1.0  # escape: alpha 1.2 > 0.8
        beta = decision.drawn
        against = 0 if beta["beta_dir"] > beta["beta_spd"] else 1
        for sub in decision.subgames[1:]:
            assert sub.solution.pure and sub.solution.adversary[against] == 1.0
