"""The Robotarium profile step against trajectories recorded from the official simulator.

The reference vectors (tests/data/robotarium/reference-trajectories.npz) were recorded by
running random commands through the official Robotarium Python simulator; nothing in them is
produced by gutlab. The edge-condition tests pin the order of operations and the comparisons
(<= for collisions, strict > for the wheel limit, strict outside for the arena) with values
worked out by hand from the simulator's definition.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gutlab.errors import GutlabError
from gutlab.robotarium import replay
from gutlab.robotarium.kinematics import count_errors, limit_velocities, step

DATA = Path(__file__).parent / "data" / "robotarium" / "reference-trajectories.npz"
CASES = range(5)


@pytest.fixture(scope="module")
def reference() -> dict[str, np.ndarray]:
    with np.load(DATA) as data:
        return {key: data[key] for key in data.files}


@pytest.mark.parametrize("case", CASES)
def test_replay_matches_official_trajectory(reference: dict[str, np.ndarray], case: int) -> None:
    initial = reference[f"c{case}_initial_poses"]
    commands = reference[f"c{case}_velocities"]
    expected = reference[f"c{case}_poses"]
    poses, errors = replay(initial, commands)
    assert poses.shape == expected.shape
    # bit for bit: the official expression order, (DT * v) * cos, not DT * cos * v
    np.testing.assert_array_equal(poses, expected)
    boundary, collision, actuator = (int(v) for v in reference[f"c{case}_errors"])
    assert errors == {"boundary": boundary, "collision": collision, "actuator": actuator}


def test_reference_cases_exercise_every_error_kind(reference: dict[str, np.ndarray]) -> None:
    """Guard against a vacuous comparison: the vectors contain all three kinds of error."""
    totals = sum(reference[f"c{case}_errors"] for case in CASES)
    assert (totals > 0).all()


def test_replay_does_not_modify_its_inputs(reference: dict[str, np.ndarray]) -> None:
    initial = reference["c3_initial_poses"].copy()
    commands = reference["c3_velocities"].copy()
    replay(initial, commands)
    np.testing.assert_array_equal(initial, reference["c3_initial_poses"])
    np.testing.assert_array_equal(commands, reference["c3_velocities"])


# -- edge conditions, values worked out by hand --------------------------------------------


def test_heading_wraps_into_half_open_interval() -> None:
    # θ = 3.1 turning at +2 rad/s for one step: 3.1 + 0.066 = 3.166 -> 3.166 - 2π.
    poses = np.array([[0.0], [0.0], [3.1]])
    new, _ = step(poses, np.array([[0.0], [2.0]]))
    assert new[2, 0] == pytest.approx(3.166 - 2 * np.pi, abs=1e-12)
    # exactly π stays π (the interval is (-π, π]); -π maps to π as arctan2 does
    new, _ = step(np.array([[0.0], [0.0], [np.pi]]), np.zeros((2, 1)))
    assert new[2, 0] == pytest.approx(np.pi, abs=1e-15) and new[2, 0] > 0


def test_euler_uses_heading_before_the_step() -> None:
    # v = 0.1, ω = 1: x moves along the old heading 0, not the new heading 0.033
    new, _ = step(np.array([[0.0], [0.0], [0.0]]), np.array([[0.1], [1.0]]))
    assert new[0, 0] == pytest.approx(0.033 * 0.1, abs=1e-15)
    assert new[1, 0] == 0.0
    assert new[2, 0] == pytest.approx(0.033, abs=1e-15)


def test_wheels_are_clipped_separately() -> None:
    # v = 0.3, ω = 0: both wheels 18.75 rad/s -> 12.5 -> v = 0.2, no rotation
    limited = limit_velocities(np.array([[0.3], [0.0]]))
    np.testing.assert_allclose(limited[:, 0], [0.2, 0.0], atol=1e-15)
    # v = 0.15, ω = 2: wheels (0.3 ∓ 0.22)/0.032 = 2.5 and 16.25 -> 2.5 and 12.5
    # -> v = 0.008 (2.5 + 12.5) = 0.12, ω = 0.016/0.11 (12.5 - 2.5) = 1.4545...
    limited = limit_velocities(np.array([[0.15], [2.0]]))
    np.testing.assert_allclose(limited[:, 0], [0.12, 0.016 / 0.11 * 10.0], atol=1e-12)
    new, errors = step(np.zeros((3, 1)), np.array([[0.15], [2.0]]))
    assert new[0, 0] == pytest.approx(0.033 * 0.12, abs=1e-15)
    assert errors.actuator == 1


def test_actuator_limit_is_strict() -> None:
    # v = 0.2, ω = 0: wheels exactly 12.5 -> not an error; a hair above -> an error
    assert count_errors(np.zeros((3, 1)), np.array([[0.2], [0.0]])).actuator == 0
    assert count_errors(np.zeros((3, 1)), np.array([[0.2 + 1e-9], [0.0]])).actuator == 1
    # pure rotation: wheel = 0.055 ω / 0.016 -> limit at ω = 0.2/0.055
    assert count_errors(np.zeros((3, 1)), np.array([[0.0], [3.6]])).actuator == 0
    assert count_errors(np.zeros((3, 1)), np.array([[0.0], [3.7]])).actuator == 1


def test_boundary_counts_once_per_step_and_edges_are_inside() -> None:
    zero = np.zeros((2, 3))
    on_edges = np.array([[1.6, -1.6, 0.0], [1.0, -1.0, 1.0], [0.0, 0.0, 0.0]])
    assert count_errors(on_edges, zero).boundary == 0
    two_out = np.array([[1.7, -1.7, 0.0], [0.0, 0.0, 1.01], [0.0, 0.0, 0.0]])
    assert count_errors(two_out, zero).boundary == 1
    # counted on the poses *before* the step: leaving the arena shows up one step later
    poses = np.array([[1.6], [0.0], [0.0]])
    _, inside_errors = step(poses, np.array([[0.2], [0.0]]))
    assert inside_errors.boundary == 0
    _, totals = replay(poses, np.array([[[0.2], [0.0]]] * 3))
    assert totals["boundary"] == 2


def test_collision_uses_offset_points_and_counts_pairs() -> None:
    zero = np.zeros((2, 3))
    # side by side, same heading: offset points exactly 0.135 apart -> a collision (<=)
    side = np.array([[0.0, 0.0, 1.0], [0.0, 0.135, 0.0], [0.0, 0.0, 0.0]])
    assert count_errors(side, zero).collision == 1
    side[1, 1] += 1e-9
    assert count_errors(side, zero).collision == 0
    # facing each other 0.18 apart: offset points 0.13 apart -> a collision
    facing = np.array([[0.0, 0.18, 1.0], [0.0, 0.0, 0.0], [0.0, np.pi, 0.0]])
    assert count_errors(facing, zero).collision == 1
    # back to back 0.1 apart: offset points 0.15 apart -> no collision although centres touch
    back = np.array([[0.0, 0.1, 1.0], [0.0, 0.0, 0.0], [np.pi, 0.0, 0.0]])
    assert count_errors(back, zero).collision == 0
    # three robots on top of each other: three pairs in one step
    pile = np.array([[0.0, 0.01, 0.02], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    assert count_errors(pile, zero).collision == 3


# -- input checking ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("initial", "commands", "fragment"),
    [
        (np.zeros((2, 3)), np.zeros((5, 2, 3)), "initial_poses"),
        (np.zeros(3), np.zeros((5, 2, 1)), "initial_poses"),
        (np.zeros((3, 0)), np.zeros((5, 2, 0)), "initial_poses"),
        (np.zeros((3, 21)), np.zeros((5, 2, 21)), "N <= 20"),
        (np.zeros((3, 3)), np.zeros((5, 2, 4)), "(T, 2, 3)"),
        (np.zeros((3, 3)), np.zeros((2, 3)), "(T, 2, 3)"),
        (np.zeros((3, 3)), np.zeros((5, 3, 3)), "(T, 2, 3)"),
        (np.zeros((3, 1)), np.full((5, 2, 1), np.nan), "finite"),
    ],
)
def test_replay_rejects_bad_inputs(
    initial: np.ndarray, commands: np.ndarray, fragment: str
) -> None:
    with pytest.raises(GutlabError) as excinfo:
        replay(initial, commands)
    assert fragment in str(excinfo.value)


def test_step_rejects_bad_shapes() -> None:
    with pytest.raises(GutlabError, match="velocities"):
        step(np.zeros((3, 2)), np.zeros((2, 3)))


def test_replay_of_zero_steps_is_empty() -> None:
    poses, errors = replay(np.zeros((3, 2)), np.zeros((0, 2, 2)))
    assert poses.shape == (0, 3, 2)
    assert errors == {"boundary": 0, "collision": 0, "actuator": 0}
