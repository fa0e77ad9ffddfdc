"""Time the Robotarium profile against the official simulator's reference figures.

Run: ``python benchmarks/robotarium_step.py``. Prints the median wall time of

* one profile step (kinematics + error counting, ``gutlab.robotarium.step``), 7 and 20 robots;
* one control loop (si position controller + si->uni + the V2 unicycle barrier certificate
  with boundary + step, the scenarios' default), the same with the legacy si certificate, and
  without a certificate, 7 and 20 robots;

and the ratio to the official simulator at 20 robots (0.40 ms per step, 4.6 ms per control
loop with barrier certificates; the target is >= 4x faster), judged on the V2 loop. Where
cvxopt and the official source (../shared/robotarium/rps) are present, the official V2
certificate itself is timed on the same states too. The loops run a crossing swap, so that the
certificate's QP has binding constraints for most of the run.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

from gutlab.robotarium.control import (
    si_barrier_certificate,
    si_position_controller,
    si_to_uni,
    uni_to_si_states,
    unicycle_barrier_certificate_v2,
)
from gutlab.robotarium.kinematics import step

OFFICIAL_STEP_MS = 0.40
OFFICIAL_LOOP_MS = 4.6
TARGET_RATIO = 4.0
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


def main() -> int:
    print(f"Robotarium profile benchmark ({STEPS} iterations of a crossing swap, median)")
    print(f"python {sys.version.split()[0]}, numpy {np.__version__}")
    results: dict[tuple[str, int], float] = {}
    official = official_v2()
    for n in (7, 20):
        control_loop(n, barrier="v2")  # warm-up: imports, caches, solver
        loop_bc, steps, bound = control_loop(n, barrier="v2")
        loop_legacy, _, bound_legacy = control_loop(n, barrier="legacy")
        loop_plain, steps_plain, _ = control_loop(n, barrier=None)
        results["step", n] = statistics.median(steps + steps_plain)
        results["loop_bc", n] = statistics.median(loop_bc)
        results["loop", n] = statistics.median(loop_plain)
        print(
            f"N={n:2d}  step {results['step', n]:.4f} ms   "
            f"loop with V2 barrier {results['loop_bc', n]:.4f} ms "
            f"(p95 {np.percentile(loop_bc, 95):.4f} ms; QP moved the input in "
            f"{bound}/{STEPS} iterations)   "
            f"with legacy barrier {statistics.median(loop_legacy):.4f} ms "
            f"({bound_legacy}/{STEPS})   "
            f"without barrier {results['loop', n]:.4f} ms"
        )
        if official is not None:
            loop_official, _, _ = control_loop(n, barrier="v2", certificate=official)
            print(f"       the same loop with the official V2 certificate (cvxopt) "
                  f"{statistics.median(loop_official):.4f} ms")
    step_ratio = OFFICIAL_STEP_MS / results["step", 20]
    loop_ratio = OFFICIAL_LOOP_MS / results["loop_bc", 20]
    print()
    print(
        f"N=20 step:                 official {OFFICIAL_STEP_MS:.2f} ms / gutlab "
        f"{results['step', 20]:.4f} ms = {step_ratio:.1f}x faster"
    )
    print(
        f"N=20 loop with barrier:    official {OFFICIAL_LOOP_MS:.2f} ms / gutlab "
        f"{results['loop_bc', 20]:.4f} ms = {loop_ratio:.1f}x faster"
    )
    ok = step_ratio >= TARGET_RATIO and loop_ratio >= TARGET_RATIO
    print(f"target >= {TARGET_RATIO:.0f}x on both: {'met' if ok else 'NOT met'}")
    return 0 if ok else 1


def official_v2():
    """The official V2 certificate (needs cvxopt and ../shared), or None where absent."""
    try:
        import cvxopt  # noqa: F401
    except ImportError:
        return None
    if not OFFICIAL_SOURCE.is_dir():
        return None
    sys.path.insert(0, str(OFFICIAL_SOURCE))
    from rps.utilities.barrier_certificates import create_uni_barrier_certificate_with_boundary

    return create_uni_barrier_certificate_with_boundary()


if __name__ == "__main__":
    raise SystemExit(main())
