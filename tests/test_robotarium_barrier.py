"""Robotarium fidelity: the V2 barrier certificate against the official simulator's own
function, change_speed's boost, and the rule for simultaneous falls.

The reference is ``create_uni_barrier_certificate_with_boundary`` of the official V2 simulator
(``../shared/robotarium/rps/``, beside the repository). It needs cvxopt, so its outputs on
crowded random states are recorded once into ``tests/data/robotarium_v2_barrier.json``:

    python tests/test_robotarium_barrier.py --record

The recorded test always runs; the live test re-runs the official function (and checks that
the recording is still what it returns) wherever cvxopt and the official source are present.

The comparison is on the certified points' velocities (the QP's variables): the official QP
is solved by cvxopt to a relative tolerance of 1e-2, and the map back to [v; ω] divides the
sideways component by the 0.03 m projection distance, so ω carries 33x the solver's error.
"""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from gutlab.errors import ConfigError
from gutlab.robotarium.control import (
    V2_PROJECTION_DISTANCE,
    si_barrier_certificate_v2,
    uni_to_si,
    uni_to_si_states,
    unicycle_barrier_certificate,
    unicycle_barrier_certificate_v2,
)
from gutlab.robotarium.episode import _Episode, _load_default_game
from gutlab.robotarium.methods import MethodSpec
from gutlab.robotarium.scenario import scenario_config, scenario_mapping

FIXTURE = Path(__file__).parent / "data" / "robotarium_v2_barrier.json"
OFFICIAL_SOURCE = Path(__file__).resolve().parents[2] / "shared" / "robotarium" / "rps"
OFFICIAL_TOLERANCE = 1e-2
"""The official QP's cvxopt tolerances (reltol, feastol); the two answers differ by less."""
STATES = 50
RECORD_SEED = 2026
LIVE_SEED = 7


def crowded_states(seed: int, count: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` (poses, dxu): 2-8 robots within 0.5 m of a random spot (some near a wall),
    random headings, commands up to the robots' limits, so that most QPs bind."""
    rng = np.random.default_rng(seed)
    states = []
    for _ in range(count):
        n = int(rng.integers(2, 9))
        centre = rng.uniform([-1.4, -0.8], [1.4, 0.8])
        xy = np.clip(centre[:, None] + rng.uniform(-0.25, 0.25, (2, n)),
                     [[-1.5], [-0.9]], [[1.5], [0.9]])
        poses = np.vstack((xy, rng.uniform(-np.pi, np.pi, n)))
        dxu = np.vstack((rng.uniform(-0.2, 0.2, n), rng.uniform(-2.0, 2.0, n)))
        states.append((poses, dxu))
    return states


def point_velocities(dxu: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Velocities of the points V2 certifies (0.03 m ahead) under the commands ``dxu``."""
    return uni_to_si(dxu, poses, projection_distance=V2_PROJECTION_DISTANCE)


def worst_gap(certificate, states) -> np.ndarray:
    """Per state: max |Δ point velocity| between ``certificate`` and the official output."""
    return np.array([
        np.abs(point_velocities(certificate(dxu, poses), poses)
               - point_velocities(official, poses)).max()
        for poses, dxu, official in states
    ])


def recorded_states() -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    data = json.loads(FIXTURE.read_text())
    return [(np.array(s["poses"]), np.array(s["dxu"]), np.array(s["official"]))
            for s in data["states"]]


def official_certificate():
    """The official V2 function, imported from the official source (needs cvxopt)."""
    pytest.importorskip("cvxopt", reason="the official certificate's QP solver")
    if not (OFFICIAL_SOURCE / "rps" / "utilities" / "barrier_certificates.py").is_file():
        pytest.fail(f"the official simulator's source is not at {OFFICIAL_SOURCE}")
    sys.path.insert(0, str(OFFICIAL_SOURCE))
    try:
        from rps.utilities.barrier_certificates import (
            create_uni_barrier_certificate_with_boundary,
        )
    finally:
        sys.path.remove(str(OFFICIAL_SOURCE))
    return create_uni_barrier_certificate_with_boundary()


# -- against the official function ---------------------------------------------------------


def test_recorded_states_are_crowded_enough_to_bind() -> None:
    """A state where nothing binds cannot tell two certificates apart."""
    states = recorded_states()
    assert len(states) == STATES
    moved = [not np.allclose(official, dxu, atol=1e-6) for _, dxu, official in states]
    assert sum(moved) >= 0.8 * STATES


def test_v2_matches_recorded_official_outputs() -> None:
    gaps = worst_gap(unicycle_barrier_certificate_v2, recorded_states())
    assert gaps.max() <= OFFICIAL_TOLERANCE, np.sort(gaps)[-5:]


def test_legacy_certificate_does_not_match_the_official_one() -> None:
    """The comparison above can fail: the older formulation fails it on most states."""
    gaps = worst_gap(unicycle_barrier_certificate, recorded_states())
    assert (gaps > OFFICIAL_TOLERANCE).sum() >= STATES // 2, np.median(gaps)


def test_v2_matches_the_live_official_function() -> None:
    official = official_certificate()
    for poses, dxu, recorded in recorded_states():  # the recording is still the official one
        np.testing.assert_allclose(official(dxu.copy(), poses.copy()), recorded, atol=1e-9)
    states = [(poses, dxu, official(dxu.copy(), poses.copy()))
              for poses, dxu in crowded_states(LIVE_SEED, STATES)]
    assert worst_gap(unicycle_barrier_certificate_v2, states).max() <= OFFICIAL_TOLERANCE


# -- the V2 formulation's own properties ---------------------------------------------------


def test_speed_limit_is_inside_the_qp_as_an_octagon() -> None:
    """No cap before the QP: a fast nominal input is answered by the closest point of the
    octagon inscribed in the 0.2 m/s circle (two robots far apart, mid-arena)."""
    positions = np.array([[-0.5, 0.5], [0.0, 0.0]])
    dxi = np.array([[0.5, 0.3], [0.0, 0.3]])  # along +x, and along the diagonal
    out = si_barrier_certificate_v2(dxi, positions)
    np.testing.assert_allclose(out[:, 0], [0.2 * np.cos(np.pi / 8), 0.0], atol=1e-9)
    np.testing.assert_allclose(np.hypot(*out[:, 1]), 0.2 * np.cos(np.pi / 8), atol=1e-9)


def test_safe_slow_input_is_left_alone_and_not_mutated() -> None:
    positions = np.array([[-0.5, 0.5], [0.0, 0.0]])
    dxi = np.array([[0.1, -0.1], [0.05, 0.0]])
    before = dxi.copy()
    np.testing.assert_array_equal(si_barrier_certificate_v2(dxi, positions), before)
    np.testing.assert_array_equal(dxi, before)


def test_one_robot_is_returned_unchanged_as_in_v2() -> None:
    poses = np.array([[1.55], [0.0], [0.0]])  # at the wall, driving into it
    dxu = np.array([[0.2], [0.0]])
    np.testing.assert_array_equal(unicycle_barrier_certificate_v2(dxu, poses), dxu)


def test_projected_points_stay_apart_in_a_head_on_approach() -> None:
    """Two robots driven at each other: the 0.03 m points never come closer than 0.18 m."""
    poses = np.array([[-0.4, 0.4], [0.0, 0.01], [0.0, np.pi]])
    dt = 0.033
    for _ in range(300):
        dxu = unicycle_barrier_certificate_v2(np.array([[0.2, 0.2], [0.0, 0.0]]), poses)
        v, w = dxu
        poses = poses + dt * np.vstack((v * np.cos(poses[2]), v * np.sin(poses[2]), w))
        points = uni_to_si_states(poses, projection_distance=V2_PROJECTION_DISTANCE)
        assert np.hypot(*(points[:, 0] - points[:, 1])) >= 0.18 - 5e-3


def test_an_unknown_barrier_is_one_config_error_naming_the_key() -> None:
    with pytest.raises(ConfigError) as caught:
        scenario_config(scenario_mapping("1v1", barrier="v3"), source="robotarium_1v1.yaml")
    assert caught.value.key == "barrier"
    assert "v2" in str(caught.value) and "legacy" in str(caught.value)


# -- change_speed and simultaneous falls ---------------------------------------------------


class _Fixed:
    """A method that always answers one composite strategy (the test drives the episode)."""

    profile = "robotarium"
    needs_game = False
    defaults: dict = {}

    def choose(self, observed, strategies, *, game, params, rng):  # pragma: no cover
        raise AssertionError("the test adopts the strategy itself")


def _episode(name: str, **overrides) -> _Episode:
    sc = scenario_config(scenario_mapping(name, **overrides))
    return _Episode(sc, MethodSpec("fixed", _Fixed(), {}), _load_default_game(sc.game),
                    np.random.default_rng(0))


@pytest.mark.parametrize("name", ["1v1", "1v2"])
def test_speed_boost_moves_the_leader_faster_than_normal(name) -> None:
    """defend + change_speed heads for the treasure at the boosted speed; the same move at
    speed: normal goes slower. The alien is parked far off the route so nothing else acts."""
    travelled = {}
    for speed in ("boost", "normal"):
        posts = [[0.0, 0.85], [0.5, 0.85]][: 1 if name == "1v1" else 2]
        episode = _episode(name, **{"aliens.posts": posts, "aliens.speed": 0.001})
        strategy = ("defend", "change_speed")
        assert episode.moves[strategy].speed == "boost"
        episode.moves[strategy] = replace(episode.moves[strategy], speed=speed)
        episode.adopt(strategy, frozenset({episode.n_e}), fresh=True)
        start = episode.state.poses[:2, 0].copy()
        for t in range(80):
            assert not episode.step(t)
        travelled[speed] = float(np.hypot(*(episode.state.poses[:2, 0] - start)))
    sc = episode.sc
    factor = min(episode.v * sc.speed_boost, 0.2) / episode.v
    assert factor > 1.0
    assert travelled["boost"] > (1.0 + 0.5 * (factor - 1.0)) * travelled["normal"], travelled


def _tie(episode: _Episode, explorers_hit: int) -> None:
    """Put every alien and the first ``explorers_hit`` explorers one hit from falling, each
    explorer within reach of every alien, far from the treasure."""
    st, n_e = episode.state, episode.n_e
    spots = np.array([[-0.6, -0.6, -0.3, -0.3], [-0.15, 0.15, -0.15, 0.15]])
    st.poses[:2, :n_e] = spots[:, :n_e]
    st.poses[:2, n_e:] = np.array([[-0.45], [0.0]]) + 0.05 * np.arange(episode.n_a)
    st.hp[n_e:] = episode.sc.aliens.unit_damage * 0.5
    st.hp[:explorers_hit] = episode.sc.explorers.unit_damage * 0.5 / episode.n_a


@pytest.mark.parametrize(("name", "explorers_hit"), [("1v1", 1), ("1v2", 1), ("4v3", 4),
                                                      ("4v3", 3)])
def test_explorers_lost_on_the_step_the_last_alien_falls_is_a_loss(name, explorers_hit):
    """A step on which the explorers' side is lost is a loss, even if every alien fell on the
    same step (1v1/1v2: first_lost, one explorer; 4v3: all_lost, so 3 of 4 is a win)."""
    episode = _episode(name)
    _tie(episode, explorers_hit)
    episode.fight()
    assert not episode.state.alive[episode.n_e:].any()  # the last alien fell
    assert episode.finished()
    side_lost = explorers_hit == episode.n_e or episode.sc.end == "first_lost"
    assert episode.outcome == ("loss" if side_lost else "win")


def test_last_alien_falling_alone_is_a_win() -> None:
    episode = _episode("1v1")
    _tie(episode, explorers_hit=0)
    episode.fight()
    assert episode.finished() and episode.outcome == "win"


def record() -> None:
    """Write the fixture from the official function (run once, where cvxopt is installed)."""
    import cvxopt  # noqa: F401  - fail here, clearly, if the official solver is missing

    sys.path.insert(0, str(OFFICIAL_SOURCE))
    from rps.utilities.barrier_certificates import create_uni_barrier_certificate_with_boundary

    official = create_uni_barrier_certificate_with_boundary()
    states = [{"poses": poses.tolist(), "dxu": dxu.tolist(),
               "official": official(dxu.copy(), poses.copy()).tolist()}
              for poses, dxu in crowded_states(RECORD_SEED, STATES)]
    payload = {"source": "rps create_uni_barrier_certificate_with_boundary() defaults, "
                         f"cvxopt {cvxopt.__version__}; tests/test_robotarium_barrier.py "
                         f"--record (seed {RECORD_SEED})",
               "states": states}
    FIXTURE.write_text(json.dumps(payload) + "\n")
    print(f"wrote {len(states)} states to {FIXTURE}")


if __name__ == "__main__":
    if sys.argv[1:] != ["--record"]:
        sys.exit("usage: python tests/test_robotarium_barrier.py --record")
    record()
