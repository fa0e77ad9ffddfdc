"""Formation slot geometry (brief §5 [code]) and the greedy slot assignment."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gutlab.explore.formations import (
    assign_greedy,
    circle_slots,
    patrol_slots,
    place,
    polygon_slots,
    rows_slots,
    triangle_slots,
)


def test_patrol_rings_of_three():
    s = patrol_slots(7, 9.0)
    assert np.allclose(s[0], 0)
    for ring, idx in ((1, [1, 2, 3]), (2, [4, 5, 6])):
        assert np.allclose(np.linalg.norm(s[idx], axis=1), 9.0 * ring)
        angles = np.sort(np.mod(np.arctan2(s[idx, 1], s[idx, 0]), 2 * math.pi))
        assert np.allclose(angles, [0, 2 * math.pi / 3, 4 * math.pi / 3])


def test_triangle_rows():
    s = triangle_slots(10, 9.0)  # rows of 1, 2, 3, 4
    xs = np.round(s[:, 0], 9)
    rows = sorted(set(xs), reverse=True)
    assert [int(np.sum(xs == x)) for x in rows] == [1, 2, 3, 4]
    assert np.allclose(np.diff(rows), -9.0 * math.sin(2 * math.pi / 3))
    for x in rows:
        ys = np.sort(s[xs == x, 1])
        assert np.allclose(np.diff(ys), 9.0)
        assert ys.mean() == pytest.approx(0.0)  # rows centred on the apex line
    assert np.allclose(s[0], 0)  # the apex is the anchor


@pytest.mark.parametrize("n", [3, 4, 5, 8, 25])
def test_polygon_is_regular(n):
    s = polygon_slots(n, 15.0)
    r = np.linalg.norm(s, axis=1)
    assert np.allclose(r, r[0])
    sides = np.linalg.norm(s - np.roll(s, -1, axis=0), axis=1)
    assert np.allclose(sides, 15.0)


def test_rows_of_two_offset():
    s = rows_slots(6, 15.0)
    assert np.allclose(s[1] - s[0], [0, 15])
    assert np.allclose(s[2] - s[0], [-15, 7.5])  # odd row shifted by half a spacing
    assert np.allclose(s[4] - s[0], [-30, 0])


def test_small_and_circle():
    assert polygon_slots(1, 15).tolist() == [[0.0, 0.0]]
    assert np.allclose(np.linalg.norm(polygon_slots(2, 15)[0] - polygon_slots(2, 15)[1]), 15)
    assert np.allclose(np.linalg.norm(circle_slots(6, 20), axis=1), 20)


def test_place_rotates_and_translates():
    local = np.array([[1.0, 0.0], [0.0, 1.0]])
    world = place(local, np.array([10.0, 5.0]), np.array([0.0, 2.0]))  # heading +y
    assert np.allclose(world, [[10, 6], [9, 5]])


def test_assign_greedy_is_permutation_and_keeps_agents_on_their_slots():
    rng = np.random.default_rng(0)
    slots = rng.uniform(0, 100, (8, 2))
    perm = rng.permutation(8)
    got = assign_greedy(slots[perm] + 0.01, slots)
    assert got.tolist() == perm.tolist()
    pos = rng.uniform(0, 100, (6, 2))
    a = assign_greedy(pos, slots)
    assert len(set(a.tolist())) == 6
    d = np.linalg.norm(pos[:, None] - slots[None], axis=2)
    i, j = np.unravel_index(np.argmin(d), d.shape)
    assert a[i] == j  # the closest pair overall is matched first
