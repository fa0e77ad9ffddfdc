"""A minimal Robotarium episode: explorers vs aliens on the profile, through the certificate.

This is the Robotarium experiment of brief §8 reduced to what the profile needs to judge a
script: every robot (explorers and aliens) is driven by single-integrator targets, passed
through the barrier certificate with the arena boundary, mapped to unicycle commands, limited
to the wheel speeds and stepped by the official V2 kinematics, which counts the errors that
would make the Robotarium refuse the script. The decision layer is deliberately small: the two
baselines "random" and "greedy" over the four composite strategies
{attack, defend} x {speed, direction}, implemented here; GUT itself lives elsewhere.

Model (brief §8 and its [code] values; where the brief is silent the choice is marked *):

- scenarios 1v1, 1v2, 4v3 with the [code] leader/alien speeds and sensing distances; every
  velocity is clipped to 0.15 m/s; dt 0.033 s; at most 5000 iterations;
- explorer energy and HP 100, alien 150; a robot that moved during a step pays 0.1 % of its
  initial energy; an *attack* is one step during which an attacker is within sensing
  distance of its victim, and costs the victim 0.3 % of its initial HP;
- as in the [code], fighting is proximity: every explorer-alien pair within sensing distance
  is one attack each way per step, whatever the postures; a robot with HP <= 0 is lost and
  stops (it stays in the arena as an obstacle: a real robot cannot vanish);
- the posture picks the anchor: * attack = the lowest-HP perceived alien, defend = the
  treasure; manoeuvre "speed" heads for the anchor 1.5x (1v1) or 1.05x (1v2, 4v3) faster
  (then clipped at 0.15 m/s); "direction" heads for a random point redrawn every 20 steps
  (* attack: within half the sensing distance of the anchor, defend: anywhere in the arena);
- * 4v3: followers hold a formation on the leader (spacing 0.3): "speed" = triangle (the
  complete graph of 4: three vertices and the centroid), "direction" = diamond (the leader
  plus a triangle of three followers);
- aliens patrol by oscillating around their post; * every 20 steps each alien draws follow
  (chase the nearest explorer within twice the sensing distance) or retreat (move away from
  an explorer within the sensing distance) with equal probability;
- explorers decide when the set of perceived aliens changes; with none perceived they patrol
  to the treasure;
- the episode ends when an explorer's HP <= 0 (1v1, 1v2) or all explorers are lost (4v3):
  "loss"; when an explorer is within 0.65 m of the treasure or all aliens are lost: "win";
  after the iteration limit: "timeout".

Not modelled: the 4v3 obstacle regions, GUT's own two-level tree, real robot noise.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gutlab.errors import GutlabError, did_you_mean
from gutlab.robotarium.control import (
    limit_norms,
    limit_wheel_speeds,
    si_barrier_certificate,
    si_to_uni,
    uni_to_si_states,
)
from gutlab.robotarium.kinematics import DT, _advance

STRATEGIES: tuple[tuple[str, str], ...] = (
    ("attack", "direction"),
    ("attack", "speed"),
    ("defend", "direction"),
    ("defend", "speed"),
)
METHODS = ("random", "greedy")

_COMMON: dict[str, Any] = {
    "max_steps": 5000,
    "velocity_limit": 0.15,
    "explorer_energy": 100.0,
    "explorer_hp": 100.0,
    "alien_energy": 150.0,
    "alien_hp": 150.0,
    "move_cost": 0.001,  # fraction of the initial energy per moving step
    "attack_cost": 0.003,  # fraction of the initial HP per attack received
    "goal_radius": 0.65,
    "treasure": (1.3, 0.0),
    "explorer_start": (-1.3, 0.0),
    "waypoint_period": 20,
    "alien_period": 20,
    "formation_spacing": 0.3,
    "patrol_amplitude": 0.2,
    # random baseline: score_i = 100 - c1 s_i1 d - c2 s_i2 n_a u_hp, s ~ N(mean, sd)
    "random_c": (1.0, 1.0),
    "random_means": (1.0, 2.0),
    "random_sd": 0.3,
}

SCENARIOS: dict[str, dict[str, Any]] = {
    "1v1": {
        "n_explorers": 1,
        "explorer_speed": 0.2,
        "alien_speed": 0.09,
        "sensing": 0.3,
        "speed_boost": 1.5,
        "aliens": ((0.1, 0.05),),
    },
    "1v2": {
        "n_explorers": 1,
        "explorer_speed": 0.15,
        "alien_speed": 0.09,
        "sensing": 0.6,
        "speed_boost": 1.05,
        "aliens": ((0.0, 0.3), (0.2, -0.3)),
    },
    "4v3": {
        "n_explorers": 4,
        "explorer_speed": 0.1,
        "alien_speed": 0.3,
        "sensing": 0.7,
        "speed_boost": 1.05,
        "aliens": ((-0.3, 0.4), (-0.1, 0.55), (0.6, -0.4)),  # two encounter regions
        "explorer_start": (-1.0, 0.0),  # the formation trails 0.45 m behind the leader
    },
}

# level-1 coefficients rows (attack, defend) x alien (attack, defend), payoff x100 ([code]);
# abilities from energy (brief §4 [code]): explorer attack/defence, alien attack/defence
_LEVEL1 = {"attack": (1.3, 0.7), "defend": (0.6, 1.4)}
_ABILITY = {"attack": (0.0111, 0.0107), "defend": (0.0222, 0.0143)}
# the two 4-robot formations in the leader's frame (+x toward the leader's target)
_TRIANGLE = np.array([[0.0, 0.0], [-1.0, 0.0], [-1.5, 0.866], [-1.5, -0.866]])
_DIAMOND = np.array([[0.0, 0.0], [-0.866, 0.5], [-0.866, -0.5], [-1.732, 0.0]])


def scenario_config(scenario: Mapping[str, Any]) -> dict[str, Any]:
    """The full parameter set of a scenario: its named defaults plus the given overrides."""
    if not isinstance(scenario, Mapping) or "name" not in scenario:
        raise GutlabError(
            "a Robotarium scenario is a mapping with a 'name' key",
            suggestion="e.g. {'name': '1v2'}; names: " + ", ".join(SCENARIOS),
        )
    name = str(scenario["name"])
    if name not in SCENARIOS:
        raise GutlabError(
            f"unknown Robotarium scenario {name!r}",
            key="name",
            suggestion=did_you_mean(name, SCENARIOS) or "names: " + ", ".join(SCENARIOS),
        )
    config = {**_COMMON, **SCENARIOS[name], "name": name}
    for key, value in scenario.items():
        if key not in config:
            raise GutlabError(
                f"unknown Robotarium scenario key {key!r}",
                key=str(key),
                suggestion=did_you_mean(str(key), config) or "see SCENARIOS and _COMMON",
            )
        config[key] = value
    if int(config["n_explorers"]) + len(config["aliens"]) > 20:
        raise GutlabError("the Robotarium has 20 robots; this scenario needs more")
    return config


@dataclass
class _State:
    """Everything that changes during an episode (explorers first, then aliens)."""

    poses: np.ndarray
    energy: np.ndarray
    hp: np.ndarray
    alive: np.ndarray
    alien_mode: np.ndarray  # True = follow, False = retreat
    strategy: tuple[str, str] | None = None
    perceived: frozenset[int] = frozenset()
    waypoint: np.ndarray = field(default_factory=lambda: np.zeros(2))


def _initial_poses(config: Mapping[str, Any], rng: np.random.Generator) -> np.ndarray:
    n_e = int(config["n_explorers"])
    leader = np.array(config["explorer_start"], dtype=float)
    if n_e == 1:
        explorers = leader[:, None]
    else:
        slots = _TRIANGLE[:n_e] * float(config["formation_spacing"])
        explorers = (leader + slots).T
    aliens = np.array(config["aliens"], dtype=float).T
    positions = np.hstack((explorers, aliens))
    headings = np.concatenate((np.zeros(n_e), np.full(aliens.shape[1], np.pi)))
    headings += rng.normal(0.0, 0.05, headings.size)  # break exact symmetries
    return np.vstack((positions, headings))


def _greedy_scores(config: Mapping[str, Any], state: _State, n_e: int) -> np.ndarray:
    """W_i · HP_i for the four strategies: level-1 row sum times level-2 row sum."""
    alive_e = np.flatnonzero(state.alive[:n_e])
    aliens = sorted(state.perceived)
    n, m = max(alive_e.size, 1), max(len(aliens), 1)
    e_e = float(np.mean(state.energy[alive_e])) if alive_e.size else 0.0
    e_a = float(np.mean(state.energy[aliens])) if aliens else float(config["alien_energy"])
    win = {}
    for posture, coefficients in _LEVEL1.items():
        own, other = _ABILITY[posture]
        ratio = (own * e_e) / max(other * e_a, 1e-12)
        win[posture] = sum(100.0 * c * ratio ** (m / n) for c in coefficients)
    # level 2: HP left after the expected exposure (steps in range) against follow / retreat
    limit = float(config["velocity_limit"])
    v_a = min(float(config["alien_speed"]), limit)
    speeds = {
        "speed": min(float(config["explorer_speed"]) * float(config["speed_boost"]), limit),
        "direction": 2.0 / np.pi * min(float(config["explorer_speed"]), limit),
    }
    hp_e = float(np.mean(state.hp[alive_e])) if alive_e.size else 0.0
    unit = float(config["attack_cost"]) * float(config["explorer_hp"])
    health = {}
    for manoeuvre, v in speeds.items():
        total = 0.0
        for relative in (max(v - v_a, 0.005), v + v_a):
            exposure = float(config["sensing"]) / (relative * DT)
            total += max(hp_e - m * unit * exposure, 0.0)
        health[manoeuvre] = total
    return np.array([win[p] * health[k] for p, k in STRATEGIES])


def _random_scores(
    config: Mapping[str, Any], state: _State, n_e: int, rng: np.random.Generator
) -> np.ndarray:
    """The brief's random baseline: 100 − c1·s_i1·d − c2·s_i2·n_a·u_hp, s ~ Gaussians."""
    c1, c2 = config["random_c"]
    mean1, mean2 = config["random_means"]
    sd = float(config["random_sd"])
    leader = _leader(state, n_e)
    d = float(np.linalg.norm(state.poses[:2, leader] - np.asarray(config["treasure"])))
    n_a = len(state.perceived)
    u_hp = float(config["attack_cost"]) * float(config["explorer_hp"])
    s1 = rng.normal(mean1, sd, len(STRATEGIES))
    s2 = rng.normal(mean2, sd, len(STRATEGIES))
    return 100.0 - c1 * s1 * d - c2 * s2 * n_a * u_hp


def _leader(state: _State, n_e: int) -> int:
    alive = np.flatnonzero(state.alive[:n_e])
    return int(alive[0]) if alive.size else 0


def _decide(
    config: Mapping[str, Any], method: str, state: _State, n_e: int, rng: np.random.Generator
) -> tuple[str, str] | None:
    if not state.perceived:
        return None  # patrol to the treasure
    if method == "greedy":
        scores = _greedy_scores(config, state, n_e)
    else:
        scores = _random_scores(config, state, n_e, rng)
    return STRATEGIES[int(np.argmax(scores))]


def _explorer_targets(
    config: Mapping[str, Any], state: _State, points: np.ndarray, n_e: int
) -> tuple[np.ndarray, np.ndarray]:
    """Target point and speed for each explorer (the leader steers, followers keep formation)."""
    speed = float(config["explorer_speed"])
    leader = _leader(state, n_e)
    target = np.asarray(config["treasure"], dtype=float)
    layout = _TRIANGLE
    if state.strategy is not None:
        posture, manoeuvre = state.strategy
        if manoeuvre == "speed":
            speed *= float(config["speed_boost"])
            target = _anchor(state, points, target)
        else:
            target = state.waypoint
            layout = _DIAMOND
    targets = np.tile(points[:, [leader]], (1, n_e))
    speeds = np.zeros(n_e)
    targets[:, leader] = target
    speeds[leader] = speed
    if n_e > 1:
        heading = target - points[:, leader]
        norm = float(np.hypot(*heading))
        heading = heading / norm if norm > 1e-9 else np.array([1.0, 0.0])
        rotation = np.array([[heading[0], -heading[1]], [heading[1], heading[0]]])
        slots = rotation @ (layout * float(config["formation_spacing"])).T
        followers = [k for k in range(n_e) if k != leader]
        for slot, k in enumerate(followers, start=1):
            targets[:, k] = points[:, leader] + slots[:, slot]
            speeds[k] = float(config["velocity_limit"])
    return targets, speeds


def _anchor(state: _State, points: np.ndarray, treasure: np.ndarray) -> np.ndarray:
    """Where the posture points the team: the weakest perceived alien, or the treasure."""
    if state.strategy is None or state.strategy[0] == "defend" or not state.perceived:
        return treasure
    weakest = min(state.perceived, key=lambda a: (state.hp[a], a))
    return points[:, weakest].copy()


def _new_waypoint(
    config: Mapping[str, Any], state: _State, points: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """The "direction" manoeuvre's random point: near the attacked alien, or anywhere."""
    treasure = np.asarray(config["treasure"], dtype=float)
    if state.strategy is not None and state.strategy[0] == "attack" and state.perceived:
        anchor = _anchor(state, points, treasure)
        radius = 0.5 * float(config["sensing"]) * np.sqrt(rng.random())
        angle = rng.uniform(-np.pi, np.pi)
        point = anchor + radius * np.array([np.cos(angle), np.sin(angle)])
        return np.clip(point, [-1.3, -0.75], [1.3, 0.75])
    return np.array([rng.uniform(-1.3, 1.3), rng.uniform(-0.75, 0.75)])


def _alien_targets(
    config: Mapping[str, Any], state: _State, points: np.ndarray, n_e: int, t: int
) -> np.ndarray:
    posts = np.array(config["aliens"], dtype=float).T
    sensing = float(config["sensing"])
    targets = posts.copy()
    targets[1] += float(config["patrol_amplitude"]) * np.sin(2 * np.pi * t / 300.0)
    alive_e = np.flatnonzero(state.alive[:n_e])
    if alive_e.size == 0:
        return targets
    for a in range(posts.shape[1]):
        me = points[:, n_e + a]
        gaps = points[:, alive_e] - me[:, None]
        dist = np.hypot(gaps[0], gaps[1])
        nearest = int(np.argmin(dist))
        if state.alien_mode[a] and dist[nearest] <= 2 * sensing:
            targets[:, a] = points[:, alive_e[nearest]]
        elif not state.alien_mode[a] and dist[nearest] <= sensing:
            targets[:, a] = me - gaps[:, nearest] / max(dist[nearest], 1e-9)
    return targets


def _fight(config: Mapping[str, Any], state: _State, points: np.ndarray, n_e: int) -> None:
    """One step of attacks: every attacker within sensing distance of a victim hits it once."""
    sensing = float(config["sensing"])
    gaps = points[:, :n_e, None] - points[:, None, n_e:]
    in_range = np.hypot(gaps[0], gaps[1]) <= sensing
    in_range &= state.alive[:n_e, None] & state.alive[None, n_e:]
    unit_e = float(config["attack_cost"]) * float(config["explorer_hp"])
    unit_a = float(config["attack_cost"]) * float(config["alien_hp"])
    state.hp[:n_e] -= unit_e * in_range.sum(axis=1)
    state.hp[n_e:] -= unit_a * in_range.sum(axis=0)
    state.alive &= state.hp > 0


def run_episode(scenario: Mapping[str, Any], method: str, rng: np.random.Generator) -> dict:
    """Run one episode and return its table row (outcome, costs, time and profile errors).

    ``verdict`` is "accepted" when the profile counted no boundary, collision or actuator
    error, i.e. the official simulator would let the script run on the real robots.
    """
    if method not in METHODS:
        raise GutlabError(
            f"unknown Robotarium method {method!r}",
            suggestion=did_you_mean(method, METHODS) or "methods: " + ", ".join(METHODS),
        )
    config = scenario_config(scenario)
    n_e = int(config["n_explorers"])
    n_a = len(config["aliens"])
    energy0 = np.concatenate(
        (
            np.full(n_e, float(config["explorer_energy"])),
            np.full(n_a, float(config["alien_energy"])),
        )
    )
    hp0 = np.concatenate(
        (np.full(n_e, float(config["explorer_hp"])), np.full(n_a, float(config["alien_hp"])))
    )
    state = _State(
        poses=_initial_poses(config, rng),
        energy=energy0.copy(),
        hp=hp0.copy(),
        alive=np.ones(n_e + n_a, dtype=bool),
        alien_mode=rng.random(n_a) < 0.5,
    )
    treasure = np.asarray(config["treasure"], dtype=float)
    sensing = float(config["sensing"])
    limit = float(config["velocity_limit"])
    errors = {"boundary": 0, "collision": 0, "actuator": 0}
    outcome = "timeout"
    steps = 0
    for t in range(int(config["max_steps"])):
        points = uni_to_si_states(state.poses)
        # perception: alive aliens within sensing distance of any alive explorer
        gaps = points[:, :n_e, None] - points[:, None, n_e:]
        seen = np.hypot(gaps[0], gaps[1]) <= sensing
        seen &= state.alive[:n_e, None] & state.alive[None, n_e:]
        perceived = frozenset(int(a) + n_e for a in np.flatnonzero(seen.any(axis=0)))
        if t % int(config["alien_period"]) == 0 and t > 0:
            state.alien_mode = rng.random(n_a) < 0.5
        changed = perceived != state.perceived or t == 0
        if changed:
            state.perceived = perceived
            state.strategy = _decide(config, method, state, n_e, rng)
        if changed or t % int(config["waypoint_period"]) == 0:
            state.waypoint = _new_waypoint(config, state, points, rng)

        targets = np.empty((2, n_e + n_a))
        speeds = np.empty(n_e + n_a)
        targets[:, :n_e], speeds[:n_e] = _explorer_targets(config, state, points, n_e)
        targets[:, n_e:] = _alien_targets(config, state, points, n_e, t)
        speeds[n_e:] = float(config["alien_speed"])
        gap = targets - points
        norm = np.hypot(gap[0], gap[1])
        scale = np.minimum(np.minimum(speeds, limit), norm) / np.maximum(norm, 1e-12)
        dxi = gap * scale
        dxi[:, ~state.alive] = 0.0
        dxi = limit_norms(si_barrier_certificate(dxi, points), limit)
        # lost robots get a zero nominal input but still obey the certificate (they may be
        # nudged aside): zeroing them after the QP could undo the separation it guarantees
        dxu = limit_wheel_speeds(si_to_uni(dxi, state.poses))
        new_poses, step_errors = _advance(state.poses, dxu)
        errors["boundary"] += step_errors.boundary
        errors["collision"] += step_errors.collision
        errors["actuator"] += step_errors.actuator
        moved = (np.hypot(*(new_poses[:2] - state.poses[:2])) > 1e-6) & state.alive
        state.energy -= float(config["move_cost"]) * energy0 * moved
        state.poses = new_poses
        _fight(config, state, uni_to_si_states(state.poses), n_e)
        steps = t + 1

        explorers_alive = state.alive[:n_e]
        lost = n_e - int(explorers_alive.sum())
        if (n_e == 1 and lost) or lost == n_e:
            outcome = "loss"
            break
        near = np.hypot(*(state.poses[:2, :n_e] - treasure[:, None])) <= config["goal_radius"]
        if (near & explorers_alive).any() or not state.alive[n_e:].any():
            outcome = "win"
            break

    lost_explorers = n_e - int(state.alive[:n_e].sum())
    return {
        "scenario": config["name"],
        "method": method,
        "outcome": outcome,
        "steps": steps,
        "time": steps * DT,
        "lost_explorers": lost_explorers,
        "energy_cost": float(energy0[:n_e].sum() - np.maximum(state.energy[:n_e], 0.0).sum()),
        "hp_cost": float(hp0[:n_e].sum() - np.maximum(state.hp[:n_e], 0.0).sum()),
        "errors": errors,
        "verdict": "accepted" if not any(errors.values()) else "rejected",
    }


__all__ = ["METHODS", "SCENARIOS", "STRATEGIES", "run_episode", "scenario_config"]
