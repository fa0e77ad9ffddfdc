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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    alone = burn()
    with ProcessPoolExecutor(args.workers) as pool:
        start = time.perf_counter()
        each = list(pool.map(burn, [20_000_000] * args.workers))
        wall = time.perf_counter() - start
    ceiling = args.workers * alone / wall
    print(f"one loop alone: {alone:.2f} s; {args.workers} at once: "
          f"{', '.join(f'{t:.2f}' for t in each)} s each, {wall:.2f} s wall")
    print(f"throughput ceiling with {args.workers} workers: {ceiling:.2f}x")


if __name__ == "__main__":
    main()
