"""``gutlab calibrate``: choose the Explore world's one difficulty knob, method-neutrally.

The paper does not say how hard its world is, and how hard it is decides whether its numbers
measure anything: a world every policy wins, or none does, cannot tell decisions apart. So one
designated knob, :data:`KNOB` (the treasure's guard radius: how far around the treasure the
explorers must clear the aliens before it counts as secured), is chosen *before any compared
method runs*, against a reference policy only: the value of :data:`GRID` at which a uniformly
random team (``random_posture``) wins closest to half of the calibration episodes
(:data:`SCENARIO`, seeds :data:`SEEDS`, never the experiment seeds), among those inside
:data:`TARGET`. The chosen value is then frozen by hand in ``conf/scenario/explore_base.yaml``
(the command never edits a config file); the table (``calibration.csv``, ``.md``) and the plot
(``calibration.png``) it writes are committed under ``results/calibration/``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

KNOB = ("treasure", "guard_radius")
"""The designated difficulty knob: a [gutlab] constant of the task, not of the combat."""
GRID = (10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 80.0, 100.0)
"""Values tried (units): from the treasure radius itself to a tenth of the arena."""
SCENARIO = "explore_25v25"
METHOD = "random_posture"
SEEDS = tuple(range(1000, 1020))
"""Calibration seeds, disjoint from every experiment's 0 .. trials-1 and the issue's checks."""
TARGET = (0.4, 0.6)
"""The reference policy's win-rate band the chosen value must give."""


def _episode(job: tuple[float, int]) -> tuple[float, int, str]:
    import numpy as np

    from gutlab.domain import domain
    from gutlab.explore.scenario import load_scenario

    value, seed = job
    section, key = KNOB
    sc = load_scenario(SCENARIO, {section: {key: value}})
    row = domain("explore").run(sc.raw, {"name": METHOD}, game=None,
                                rng=np.random.default_rng(seed))
    return value, seed, str(row["outcome"])


def measure(grid: Sequence[float] = GRID, seeds: Sequence[int] = SEEDS, *,
            jobs: int = 1) -> dict[float, dict[str, int]]:
    """Outcome counts of the reference policy per knob value."""
    from tqdm import tqdm

    work = [(float(v), int(s)) for v in grid for s in seeds]
    counts: dict[float, dict[str, int]] = {float(v): {} for v in grid}
    with ProcessPoolExecutor(max_workers=max(1, jobs)) as pool:
        for value, _, outcome in tqdm(pool.map(_episode, work), total=len(work),
                                      desc="calibration episodes", unit="episode",
                                      disable=None):
            counts[value][outcome] = counts[value].get(outcome, 0) + 1
    return counts


def choose(counts: dict[float, dict[str, int]]) -> float | None:
    """The value whose win rate is inside :data:`TARGET` and closest to one half (ties: the
    smaller value, the easier world); None if no value lands inside."""
    inside = []
    for value, outcomes in counts.items():
        rate = outcomes.get("win", 0) / max(1, sum(outcomes.values()))
        if TARGET[0] <= rate <= TARGET[1]:
            inside.append((round(abs(rate - 0.5), 9), value))  # rounded: 0.45 ties 0.55
    return min(inside)[1] if inside else None


def write(counts: dict[float, dict[str, int]], chosen: float | None, out: Path) -> list[Path]:
    """``calibration.csv``, ``.md`` and ``.png`` into ``out``."""
    import csv
    import io

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from gutlab.results import write_atomic

    out.mkdir(parents=True, exist_ok=True)
    outcomes = sorted({o for c in counts.values() for o in c})
    name = ".".join(KNOB)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([name, "episodes", *outcomes, "win_rate", "chosen"])
    lines = [f"# Calibration: {METHOD} on {SCENARIO}, seeds {SEEDS[0]}-{SEEDS[-1]}", "",
             f"Knob `{name}`; target win rate {TARGET[0]:g}-{TARGET[1]:g}, closest to 0.5. "
             f"Chosen: {'none inside the target' if chosen is None else f'{chosen:g}'}.", "",
             f"| {name} | episodes | " + " | ".join(outcomes) + " | win rate |",
             "|---:|---:|" + "---:|" * len(outcomes) + "---:|"]
    rates = []
    for value in sorted(counts):
        c = counts[value]
        total = sum(c.values())
        rate = c.get("win", 0) / max(1, total)
        rates.append(rate)
        writer.writerow([f"{value:g}", total, *(c.get(o, 0) for o in outcomes), f"{rate:.3f}",
                         "yes" if value == chosen else ""])
        mark = " **(chosen)**" if value == chosen else ""
        lines.append(f"| {value:g}{mark} | {total} | " + " | ".join(str(c.get(o, 0))
                                                             for o in outcomes)
                     + f" | {rate:.2f} |")
    csv_path, md_path, png_path = (out / f"calibration.{ext}" for ext in ("csv", "md", "png"))
    write_atomic(csv_path, buffer.getvalue().encode())
    write_atomic(md_path, ("\n".join(lines) + "\n").encode())
    figure = Figure(figsize=(5.0, 3.2), dpi=100)
    FigureCanvasAgg(figure)
    axes = figure.subplots()
    values = sorted(counts)
    axes.axhspan(*TARGET, color="#dddddd", label="target")
    axes.plot(values, rates, marker="o", color="#4c72b0", label=f"{METHOD} win rate")
    if chosen is not None:
        axes.axvline(chosen, color="#c44e52", linestyle="--", label=f"chosen {chosen:g}")
    axes.set_xlabel(name)
    axes.set_ylabel("win rate")
    axes.set_ylim(0, 1)
    axes.set_title(f"Calibration on {SCENARIO}, {len(SEEDS)} seeds", fontsize=9)
    axes.legend(fontsize=8)
    figure.tight_layout()
    buffer_png = io.BytesIO()
    figure.savefig(buffer_png, format="png", metadata={"Software": None})
    write_atomic(png_path, buffer_png.getvalue())
    return [csv_path, md_path, png_path]


def frozen_value() -> Any:
    """The knob's value in ``conf/scenario/explore_base.yaml`` today."""
    from gutlab.explore.scenario import load_scenario

    return getattr(load_scenario(SCENARIO).goal, KNOB[1])  # the treasure section


def run(out: Path, *, jobs: int | None = None) -> float | None:
    """Measure, choose, write; print the choice beside the frozen value."""
    counts = measure(jobs=jobs or os.cpu_count() or 1)
    chosen = choose(counts)
    for path in write(counts, chosen, out):
        print(f"wrote {path}")
    frozen = frozen_value()
    name = ".".join(KNOB)
    if chosen is None:
        print(f"no value of {name} gives a win rate in {TARGET}: widen GRID")
    elif float(frozen) == chosen:
        print(f"{name} = {chosen:g}, as frozen in conf/scenario/explore_base.yaml")
    else:
        print(f"{name} = {chosen:g}; conf/scenario/explore_base.yaml has {frozen}: freeze "
              f"{chosen:g} there")
    return chosen
