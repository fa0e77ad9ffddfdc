"""Record result rows of a fixed set of episodes, and compare two recordings.

A refactor that must not change behaviour is checked by recording the rows before it and
after it, then comparing them:

    python benchmarks/compare_rows.py record rows_before.json [--jobs N]
    ... refactor ...
    python benchmarks/compare_rows.py record rows_after.json [--jobs N]
    python benchmarks/compare_rows.py compare rows_before.json rows_after.json

Every episode runs through the command line (``python -m gutlab run OVERRIDES
hydra.run.dir=TMP``), one subprocess per configuration, so this script knows nothing of the
modules a refactor may rename. Every episode runs to its own end: the whole recording takes
about a minute on 2 cores, so no ``scenario.max_steps`` cut is needed. The rows are stored
without their wall-clock fields (:data:`WALL_CLOCK_KEYS`); ``compare`` then asks for exact
equality, floats included: a pure refactor reproduces every number bit for bit.
``compare`` exits 1 if any configuration differs or is missing on one side.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

FORMAT = 1
"""Version of the recording's layout; ``compare`` refuses files of another version."""

WALL_CLOCK_KEYS = ("timing",)
"""Row keys that depend on the machine's clock, not on the episode; never recorded.
(``seconds`` is simulated time, steps x dt, and is kept.)"""

EPISODE_TIMEOUT_SECONDS = 900
"""Longest wait for one episode; the longest here takes well under a minute."""

SHOWN_DIFFERENCES = 3
"""Differing keys printed per configuration; the first few are enough to start looking."""

_RATIOS = ("explore_20v30", "explore_25v25", "explore_30v20")
_EXPLORE_METHODS = ("gut_nc", "qmix_pc", "gut_pc", "gut_fc")
_ROBOTARIUM = ("robotarium_1v1", "robotarium_1v2", "robotarium_4v3")
_ROBOTARIUM_METHODS = ("random", "greedy", "gut")


def _configurations() -> dict[str, list[str]]:
    """Name -> overrides of every recorded episode: every method on every profile (seeds 0
    and 1), and every knob that picks another code path (information model, alien policy,
    game, rule, defend formation, end condition), once each."""
    runs: dict[str, list[str]] = {}

    def add(*overrides: str, seeds: Sequence[int] = (0,)) -> None:
        for seed in seeds:
            words = [*overrides, f"seed={seed}"]
            runs[" ".join(words)] = words

    for scenario in _RATIOS:
        for method in _EXPLORE_METHODS:
            add(f"scenario={scenario}", f"method={method}", seeds=(0, 1))
    for information in ("complete", "linear", "polynomial"):
        add("scenario=explore_obstacles", "method=gut_fc", f"scenario.information={information}")
    for policy in ("greedy", "gut"):
        add("scenario=explore_25v25", "method=gut_fc", f"scenario.alien_policy={policy}")
    add("scenario=explore_25v25", "method=gut_fc", "game=explore_code")
    add("scenario=explore_25v25", "method=gut_fc", "method.rule=sample")
    add("scenario=explore_20v30", "method=gut_pc", "method.rule=first_nonzero")
    add("scenario=explore_20v30", "method=gut_fc", "scenario.formations.defend=rows")
    # paths the paper's sizes never take: a crowd beyond the pair matrix and the sensing
    # groups' all-pairs notes, a team of one, energy running out, aliens outnumbering, the
    # reference policies and the ablation
    add("scenario=explore_25v25", "method=gut_pc", "scenario.explorers.count=70",
        "scenario.aliens.count=70", "scenario.max_steps=600")
    add("scenario=explore_25v25", "method=gut_fc", "scenario.explorers.count=1",
        "scenario.aliens.count=1")
    add("scenario=explore_25v25", "method=qmix_pc", "scenario.explorers.energy=3")
    add("scenario=explore_25v25", "method=gut_nc", "scenario.explorers.count=10",
        "scenario.aliens.count=60")
    for method in ("patrol", "random_posture", "gut_fc_brief"):
        add("scenario=explore_25v25", f"method={method}")
    for scenario in _ROBOTARIUM:
        for method in _ROBOTARIUM_METHODS:
            add(f"scenario={scenario}", f"method={method}", seeds=(0, 1))
    add("scenario=robotarium_1v1", "method=gut", "method.rule=sample")
    add("scenario=robotarium_4v3", "method=gut", "method.rule=first_nonzero")
    add("scenario=robotarium_4v3", "method=gut", "scenario.end=first_lost")
    return runs


CONFIGURATIONS = _configurations()


# -- record ---------------------------------------------------------------------------------


def run_episode(overrides: Sequence[str], folder: Path) -> dict[str, Any]:
    """One episode through ``python -m gutlab run``: its row without wall-clock keys and the
    wall seconds, or the command's last error line."""
    command = [sys.executable, "-m", "gutlab", "run", *overrides, f"hydra.run.dir={folder}"]
    try:
        done = subprocess.run(command, capture_output=True, text=True,
                              timeout=EPISODE_TIMEOUT_SECONDS, env=os.environ.copy())
    except subprocess.TimeoutExpired:
        return {"error": f"no row after {EPISODE_TIMEOUT_SECONDS} s"}
    row_file = folder / "result.json"
    if done.returncode != 0 or not row_file.is_file():
        lines = (done.stderr or done.stdout).strip().splitlines()
        return {"error": f"exit {done.returncode}: {lines[-1] if lines else 'no output'}"}
    row = json.loads(row_file.read_text(encoding="utf-8"))
    wall = row.get("timing", {}).get("wall_seconds")
    return {"row": {k: v for k, v in row.items() if k not in WALL_CLOCK_KEYS}, "wall": wall}


def gutlab_source() -> str:
    """Where the episodes' ``gutlab`` package is imported from (which checkout was recorded)."""
    done = subprocess.run([sys.executable, "-c", "import gutlab; print(gutlab.__file__)"],
                          capture_output=True, text=True, env=os.environ.copy())
    return done.stdout.strip() or f"not importable: {done.stderr.strip()[-200:]}"


def gutlab_commit(source: str) -> str:
    """The commit checked out where ``source`` (a ``gutlab/__init__.py``) lives, with
    ``+changes`` if its files differ from it: which code a recording is of."""
    folder = Path(source).parent
    head = subprocess.run(["git", "-C", str(folder), "rev-parse", "HEAD"],
                          capture_output=True, text=True)
    if head.returncode != 0:
        return "not a git checkout"
    dirty = subprocess.run(["git", "-C", str(folder), "status", "--porcelain",
                            "--untracked-files=no"], capture_output=True, text=True).stdout
    return head.stdout.strip() + (" +changes" if dirty.strip() else "")


def record(out: Path, jobs: int) -> int:
    """Run every configuration (``jobs`` at a time) and write the rows to ``out``."""
    start = time.perf_counter()
    source = gutlab_source()
    print(f"recording {len(CONFIGURATIONS)} configurations with gutlab from {source}")
    names = list(CONFIGURATIONS)
    with tempfile.TemporaryDirectory(prefix="compare_rows_") as scratch:
        folders = {name: Path(scratch) / f"run{index:03d}" for index, name in enumerate(names)}

        def one(name: str) -> dict[str, Any]:
            result = run_episode(CONFIGURATIONS[name], folders[name])
            shown = result.get("error") or f"{result['row'].get('outcome')}, " \
                f"{result['row'].get('steps')} steps, {result['wall']} s"
            print(f"{name}: {shown}", flush=True)
            return result

        with ThreadPoolExecutor(max_workers=jobs) as pool:
            results = dict(zip(names, pool.map(one, names), strict=True))
    failed = [name for name, result in results.items() if "error" in result]
    recording = {"format": FORMAT, "gutlab": source, "commit": gutlab_commit(source),
                 "configurations": {
        name: {"overrides": CONFIGURATIONS[name],
               **({"error": results[name]["error"]} if name in failed
                  else {"row": results[name]["row"]})}
        for name in names}}
    out.write_text(json.dumps(recording, indent=1, sort_keys=True) + "\n", encoding="utf-8")
    print(f"recorded {len(names) - len(failed)} of {len(names)} configurations in "
          f"{time.perf_counter() - start:.0f} s -> {out}")
    if failed:
        print(f"{len(failed)} failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


# -- compare --------------------------------------------------------------------------------


def flattened(value: Any, prefix: str = "") -> dict[str, Any]:
    """Nested mappings as one level of dotted keys (``{"a": {"b": 1}}`` -> ``{"a.b": 1}``)."""
    if not isinstance(value, Mapping) or (prefix and not value):
        return {prefix: value}
    flat: dict[str, Any] = {}
    for key in sorted(value):
        flat.update(flattened(value[key], f"{prefix}.{key}" if prefix else str(key)))
    return flat


class _Missing:
    """The value of a key one row has and the other has not."""

    def __repr__(self) -> str:
        return "<missing>"


MISSING = _Missing()


def differences(before: Any, after: Any) -> list[tuple[str, Any, Any]]:
    """``(key, before, after)`` for every key whose value differs, in key order."""
    old, new = flattened(before), flattened(after)
    keys = sorted(set(old) | set(new))
    return [(key, old.get(key, MISSING), new.get(key, MISSING)) for key in keys
            if key not in old or key not in new or not _same(old[key], new[key])]


def _same(a: Any, b: Any) -> bool:
    """The same JSON text: ``1``, ``1.0`` and ``true`` differ, so do two floats one bit apart
    (Python's float repr round-trips), and a NaN equals a NaN."""
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


def load_recording(path: Path) -> dict[str, Any]:
    """A recording written by ``record``, checked for its layout."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as error:
        raise SystemExit(f"compare_rows: cannot read {path}: {error}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT \
            or not isinstance(data.get("configurations"), dict):
        raise SystemExit(f"compare_rows: {path} is not a recording of format {FORMAT} "
                         "(write one with: compare_rows.py record FILE)")
    return data


def compare(before_path: Path, after_path: Path, ignore: Sequence[str] = ()) -> int:
    """Print equal / DIFFERENT per configuration and a summary; 1 if any differs, else 0."""
    first, second = load_recording(before_path), load_recording(after_path)
    print(f"before: {before_path} (gutlab from {first.get('gutlab', '?')}, "
          f"commit {first.get('commit', '?')})")
    print(f"after:  {after_path} (gutlab from {second.get('gutlab', '?')}, "
          f"commit {second.get('commit', '?')})")
    before, after = first["configurations"], second["configurations"]
    names = list(before) + [name for name in after if name not in before]
    identical = 0
    for name in names:
        if name not in before or name not in after:
            side = before_path if name not in before else after_path
            print(f"DIFFERENT {name}: not in {side}")
            continue
        failed = [f"{side}: {entry.get('error')}" for side, entry
                  in (("before", before[name]), ("after", after[name])) if "row" not in entry]
        if failed:
            print(f"DIFFERENT {name}: no row ({'; '.join(failed)})")
            continue
        found = [d for d in differences(before[name]["row"], after[name]["row"])
                 if not any(d[0] == key or d[0].startswith(key + ".") for key in ignore)]
        if not found:
            identical += 1
            print(f"equal     {name}")
            continue
        shown = "; ".join(f"{key}: {old!r} -> {new!r}" for key, old, new
                          in found[:SHOWN_DIFFERENCES])
        more = f" (and {len(found) - SHOWN_DIFFERENCES} more)" \
            if len(found) > SHOWN_DIFFERENCES else ""
        print(f"DIFFERENT {name}: {shown}{more}")
    print(f"{identical} of {len(names)} configurations identical")
    return 0 if identical == len(names) else 1


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    rec = commands.add_parser("record", help="run every configuration, write the rows")
    rec.add_argument("out", type=Path)
    rec.add_argument("--jobs", type=int, default=1, help="episodes at a time (default 1)")
    cmp = commands.add_parser("compare", help="compare two recordings; exit 1 if any differs")
    cmp.add_argument("before", type=Path)
    cmp.add_argument("after", type=Path)
    cmp.add_argument("--ignore", action="append", default=[], metavar="KEY",
                     help="a row key not compared, e.g. config_hash (repeatable)")
    args = parser.parse_args(argv)
    if args.command == "record":
        if args.jobs < 1:
            parser.error("--jobs must be at least 1")
        return record(args.out, args.jobs)
    return compare(args.before, args.after, args.ignore)


if __name__ == "__main__":
    raise SystemExit(main())
