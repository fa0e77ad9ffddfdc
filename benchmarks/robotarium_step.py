"""Time the Robotarium profile against the official simulator, side by side on this machine.

Run: ``python benchmarks/robotarium_step.py [--official PATH]``. Prints the median wall time of

* one profile step (kinematics + error counting, ``gutlab.robotarium.step``), 7 and 20 robots;
* one control loop (si position controller + si->uni + the V2 unicycle barrier certificate
  with boundary + step, the scenarios' default), the same with the legacy si certificate, and
  without a certificate, 7 and 20 robots;
* where the official Robotarium V2 source is importable (``--official PATH``, default
  ../shared/robotarium/rps, MIT licensed; it needs cvxopt, never a dependency of gutlab), the
  same loop in the official simulator (``Robotarium.step`` with its own controller, mapping
  and certificate, no figure, not real-time), and the ratios official / gutlab;
* and there, ``gutlab.robotarium.replay`` against the official simulator on new random cases
  (fresh initial poses and commands, about half beyond the wheel limit): how many pose
  entries differ at all (``!=``, not a tolerance) and whether the error counts agree.

The loops run a crossing swap, so that the certificate's QP has binding constraints for most
of the run. Without the official source no ratio is printed: figures are measured, not quoted.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from gutlab.robotarium.control import (
    si_barrier_certificate,
    si_position_controller,
    si_to_uni,
    uni_to_si_states,
    unicycle_barrier_certificate_v2,
)
from gutlab.robotarium.kinematics import replay, step

STEPS = 1500
OFFICIAL_SOURCE = Path(__file__).resolve().parents[2] / "shared" / "robotarium" / "rps"


def swap_scenario(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Robots on an ellipse facing the centre, each heading for the opposite point."""
    angles = 2 * np.pi * np.arange(n) / n
    start = np.stack((1.3 * np.cos(angles), 0.8 * np.sin(angles)))
    headings = np.arctan2(-start[1], -start[0]) + np.random.default_rng(n).normal(0, 0.05, n)
    return np.vstack((start, headings)), -start


def control_loop(
    n: int, *, barrier: str | None, certificate=unicycle_barrier_certificate_v2
) -> tuple[list[float], list[float], int]:
    """Run the swap with ``barrier`` None, "legacy" or "v2" (``certificate`` on [v; ω]); return
    per-iteration loop times, per-step times (ms) and QP-bound count."""
    poses, goals = swap_scenario(n)
    loop_ms: list[float] = []
    step_ms: list[float] = []
    bound = 0
    clock = time.perf_counter
    for _ in range(STEPS):
        t0 = clock()
        xi = uni_to_si_states(poses)
        dxi = si_position_controller(xi, goals)
        if barrier == "legacy":
            safe = si_barrier_certificate(dxi, xi)
            bound += not np.array_equal(safe, dxi)
            dxi = safe
        dxu = si_to_uni(dxi, poses)
        if barrier == "v2":
            safe = certificate(dxu, poses)
            bound += not np.allclose(safe, dxu)
            dxu = safe
        t1 = clock()
        poses, _ = step(poses, dxu)
        t2 = clock()
        loop_ms.append((t2 - t0) * 1e3)
        step_ms.append((t2 - t1) * 1e3)
    return loop_ms, step_ms, bound


def official_loop(rps: Any, n: int) -> tuple[list[float], list[float]]:
    """The swap in the official simulator: its position controller, si->uni mapping and V2
    certificate with boundary, ``Robotarium.step``; per-iteration loop and step times (ms)."""
    poses, goals = swap_scenario(n)
    robotarium = rps.robotarium.Robotarium(number_of_robots=n, show_figure=False,
                                           initial_conditions=poses, sim_in_real_time=False,
                                           skip_initialization=True)
    si_to_uni_dynamics, uni_to_si_states_official = \
        rps.utilities.transformations.create_si_to_uni_mapping()
    controller = rps.utilities.controllers.create_si_position_controller()
    certificate = rps.utilities.barrier_certificates.create_uni_barrier_certificate_with_boundary()
    ids = np.arange(n)
    loop_ms: list[float] = []
    step_ms: list[float] = []
    clock = time.perf_counter
    for _ in range(STEPS):
        t0 = clock()
        x = robotarium.get_poses()
        dxi = controller(uni_to_si_states_official(x), goals)
        dxu = certificate(si_to_uni_dynamics(dxi, x), x)
        robotarium.set_velocities(ids, dxu)
        t1 = clock()
        robotarium.step()
        t2 = clock()
        loop_ms.append((t2 - t0) * 1e3)
        step_ms.append((t2 - t1) * 1e3)
    return loop_ms, step_ms


REPLAY_CASES = ((1, 300), (2, 300), (3, 400), (7, 500), (20, 400))
"""(robots, steps) of the new random replay cases: the sizes of the shared reference's."""
REPLAY_SEED = 20261216
"""Seed of the new cases (not the reference's, whose commands are fixed in its file)."""


def random_case(rng: np.random.Generator, n: int, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Initial poses (3, n) spread over the arena and commands (steps, 2, n): each robot
    drives on at its own speed (0.05-0.2 m/s, with noise) and turns at random, so about half
    of the commands exceed a wheel's limit, robots leave the arena and some meet."""
    initial = np.vstack((rng.uniform(-1.4, 1.4, n), rng.uniform(-0.8, 0.8, n),
                         rng.uniform(-np.pi, np.pi, n)))
    speed = rng.uniform(0.05, 0.2, n) + rng.normal(0.0, 0.05, (steps, n))
    return initial, np.stack((speed, rng.normal(0.0, 1.5, (steps, n))), axis=1)


def official_replay(rps: Any, initial: np.ndarray, commands: np.ndarray
                    ) -> tuple[np.ndarray, dict[str, int]]:
    """The commands run through the official ``Robotarium``: poses after each step and the
    counts its ``debug()`` reports, under gutlab's names."""
    import contextlib
    import io

    n = initial.shape[1]
    with contextlib.redirect_stdout(io.StringIO()):  # its constructor prints a banner
        robotarium = rps.robotarium.Robotarium(number_of_robots=n, show_figure=False,
                                               initial_conditions=initial.copy(),
                                               sim_in_real_time=False,
                                               skip_initialization=True)
    ids = np.arange(n)
    out = np.empty((commands.shape[0], 3, n))
    for t, command in enumerate(commands):
        robotarium.get_poses()
        robotarium.set_velocities(ids, command.copy())
        robotarium.step()
        out[t] = robotarium._poses  # what the next get_poses() returns (a copy of it)
    errors = robotarium._errors
    return out, {"boundary": errors.get("robots_outside_boundaries", 0),
                 "collision": errors.get("robots_too_close", 0),
                 "actuator": errors.get("exceeded_actuator_limits", 0)}


def replay_against_official(rps: Any, seed: int = REPLAY_SEED) -> dict[str, float]:
    """``replay`` against the official simulator on the new random cases: ``replay_entries``
    (pose entries compared), ``replay_differing`` (entries not ``==``), ``replay_max_error``
    and ``replay_counts_differing`` (cases whose error counts disagree)."""
    rng = np.random.default_rng(seed)
    entries = differing = counts_differing = 0
    max_error = 0.0
    for n, steps in REPLAY_CASES:
        initial, commands = random_case(rng, n, steps)
        ours, our_counts = replay(initial, commands)
        theirs, their_counts = official_replay(rps, initial, commands)
        entries += ours.size
        differing += int(np.count_nonzero(ours != theirs))
        max_error = max(max_error, float(np.max(np.abs(ours - theirs))))
        counts_differing += our_counts != their_counts
    return {"replay_entries": entries, "replay_differing": differing,
            "replay_max_error": max_error, "replay_counts_differing": counts_differing}


def import_official(source: Path) -> Any:
    """The official ``rps`` package from ``source`` (the folder holding ``rps/``), or None
    where it or cvxopt is missing. Its ``__init__`` prints nothing we need; it is imported
    from that folder only."""
    try:
        import cvxopt  # noqa: F401
    except ImportError:
        return None
    if not (source / "rps" / "robotarium.py").is_file():
        return None
    sys.path.insert(0, str(source))
    try:
        import contextlib
        import io

        with contextlib.redirect_stdout(io.StringIO()):
            import rps.robotarium
            import rps.utilities.barrier_certificates
            import rps.utilities.controllers
            import rps.utilities.transformations
    except ImportError:
        return None
    finally:
        sys.path.remove(str(source))
    return rps


def measure(official_source: Path = OFFICIAL_SOURCE, *, show: bool = True
            ) -> dict[str, float]:
    """The figures (ms, medians): ``step_N``, ``loop_N`` (with the V2 barrier) for gutlab and
    ``official_step_N``, ``official_loop_N`` and the ``replay_*`` comparison
    (``replay_against_official``) where the official source is importable."""
    if show:
        print(f"Robotarium profile benchmark ({STEPS} iterations of a crossing swap, median)")
        print(f"python {sys.version.split()[0]}, numpy {np.__version__}")
    figures: dict[str, float] = {}
    rps = import_official(official_source)
    for n in (7, 20):
        control_loop(n, barrier="v2")  # warm-up: imports, caches, solver
        loop_bc, steps, bound = control_loop(n, barrier="v2")
        loop_legacy, _, bound_legacy = control_loop(n, barrier="legacy")
        loop_plain, steps_plain, _ = control_loop(n, barrier=None)
        figures[f"step_{n}"] = statistics.median(steps + steps_plain)
        figures[f"loop_{n}"] = statistics.median(loop_bc)
        if show:
            print(f"N={n:2d}  step {figures[f'step_{n}']:.4f} ms   "
                  f"loop with V2 barrier {figures[f'loop_{n}']:.4f} ms "
                  f"(p95 {np.percentile(loop_bc, 95):.4f} ms; QP moved the input in "
                  f"{bound}/{STEPS} iterations)   "
                  f"with legacy barrier {statistics.median(loop_legacy):.4f} ms "
                  f"({bound_legacy}/{STEPS})   "
                  f"without barrier {statistics.median(loop_plain):.4f} ms")
        if rps is not None:
            official_loop(rps, n)  # warm-up
            loop_official, step_official = official_loop(rps, n)
            figures[f"official_step_{n}"] = statistics.median(step_official)
            figures[f"official_loop_{n}"] = statistics.median(loop_official)
            if show:
                print(f"       official V2 simulator: step "
                      f"{figures[f'official_step_{n}']:.4f} ms   loop "
                      f"{figures[f'official_loop_{n}']:.4f} ms")
    if rps is not None:
        figures.update(replay_against_official(rps))
    if not show:
        return figures
    print()
    if rps is None:
        print(f"the official simulator is not importable from {official_source} (it needs "
              "cvxopt): no ratio measured")
        return figures
    for what in ("step", "loop"):
        ours, theirs = figures[f"{what}_20"], figures[f"official_{what}_20"]
        print(f"N=20 {what:4s}: official {theirs:.4f} ms / gutlab {ours:.4f} ms = "
              f"{theirs / ours:.1f}x faster")
    print(f"replay vs official on {len(REPLAY_CASES)} new random cases (seed {REPLAY_SEED}): "
          f"{figures['replay_differing']:.0f} of {figures['replay_entries']:.0f} pose entries "
          f"differ (largest difference {figures['replay_max_error']:.3g}); error counts differ "
          f"in {figures['replay_counts_differing']:.0f} cases")
    return figures


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--official", type=Path, default=OFFICIAL_SOURCE,
                        help="folder holding the official rps package")
    args = parser.parse_args()
    measure(args.official)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
