"""What speed-up this machine allows: one CPU-bound Python loop alone, then one per core.

`gutlab paper --jobs N` cannot beat this ratio; compare its speed-up with the figure printed
here. Run: ``python benchmarks/parallel_ceiling.py [--workers 2]``.
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor


def burn(count: int = 20_000_000) -> float:
    """Seconds for a pure-Python loop (no numpy, no I/O)."""
    start = time.perf_counter()
    total = 0
    for i in range(count):
        total += i * i
    return time.perf_counter() - start


def measure(workers: int = os.cpu_count() or 1) -> dict[str, float]:
    """``alone`` (s), ``wall`` (s, the workers at once) and ``ceiling``: the throughput ratio
    ``workers`` processes allow over one (``workers`` x alone / wall)."""
    alone = burn()
    with ProcessPoolExecutor(workers) as pool:
        start = time.perf_counter()
        each = list(pool.map(burn, [20_000_000] * workers))
        wall = time.perf_counter() - start
    return {"alone": alone, "wall": wall, "each_max": max(each),
            "ceiling": workers * alone / wall}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    figures = measure(args.workers)
    print(f"one loop alone: {figures['alone']:.2f} s; {args.workers} at once: "
          f"{figures['wall']:.2f} s wall (slowest {figures['each_max']:.2f} s)")
    print(f"throughput ceiling with {args.workers} workers: {figures['ceiling']:.2f}x")


if __name__ == "__main__":
    main()
