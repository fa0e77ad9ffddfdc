"""The ``gutlab`` command: ``gutlab <command> [options] [overrides]``.

Commands that read a config compose ``conf/config.yaml`` with Hydra, so Hydra's flags
(``--cfg job``, ``--config-dir DIR``, ``-m``, ``hydra.searchpath=[...]``) and overrides work;
``gutlab <command> --help`` is gutlab's help (Hydra's own is ``--hydra-help``). Every config
file is checked as data before Hydra reads it (:mod:`gutlab.config_guard`). A user error (bad
YAML, unknown name or key, bad value, bad formula) is printed as one line on stderr and the
exit status is 2; set ``GUTLAB_TRACEBACK=1`` to see the traceback instead. Ctrl-C is one line
too, and the process then ends by SIGINT (status 130 in a shell), so a script running gutlab
stops with it.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, NoReturn

from gutlab import __version__
from gutlab.errors import ConfigError, GutlabError, did_you_mean
from gutlab.jobs import JobLock as _JobLock  # noqa: F401 - the name the lock tests use
from gutlab.paths import conf_packages, config_dir

EXIT_USAGE = 2

USAGE = """usage: gutlab <command> [options] [overrides]

commands:
  paper      the paper's three experiments on the local cores, then every table and figure
  run        run episodes of a scenario with a method (one row per episode)
  tables     aggregate result rows into the experiments' tables (.csv, .md, .tex)
  figures    draw the experiments' figure panels from the result rows (.png)
  render     draw one episode: a PNG of chosen frames and an animated GIF
  solve      solve the tree for one state and print every sub-game and the team decision
  validate   compose and check a job's config (game, scenario, method, seed, ...), run nothing
  calibrate  choose the Explore world's difficulty knob against a random team (issue 11)
  fit        fit a game's coefficients to engagements simulated in its world (issue 13)
  atlas      draw which path a game executes over a grid of two state variables (.png)
  list       list the registered plugins (optionally of one kind)

gutlab <command> --help shows a command's options and an example.
Overrides use Hydra's syntax: gutlab solve game=explore game.state.n=7 rule=sample
"""

_HYDRA_FLAGS = """Hydra's flags work too: --cfg job (print the composed config), --config-dir DIR
(your own game/, scenario/, method/, experiment/ files), -m (a sweep), --hydra-help."""

HELP = {
    "paper": """usage: gutlab paper [trials=N] [--jobs N] [--only NAMES] [--results DIR] [-v]

Run the paper's experiment sweeps (interaction, prediction, robotarium) on this machine's
cores, then write their tables and figures into DIR (default results/). Finished jobs are
skipped, so an interrupted run picks up where it stopped; a job another run has started is
left to it. Every job of a sweep is checked before any of them runs; on several workers the
next sweep is checked while they run, and a failed job is reported once the jobs already
handed to the workers are done.

options:
  trials=N           seeds 0 .. N-1 of every configuration (default: the presets' 10)
  --jobs N           worker processes (default: all cores)
  --only NAMES       only these experiments (comma separated); other outputs are untouched
  --results DIR      rows under DIR/runs, tables and figures in DIR (default results)
  -v                 Hydra's job listing and one line per episode

example:
  gutlab paper trials=3 --jobs 2 --only interaction
""",
    "run": f"""usage: gutlab run [overrides] [-m] [-v]

Run trials episodes of a scenario with a method; each episode's row goes to result.json (or
result_seed<k>.json) in the job's directory under results/runs/. With -m, a sweep: each job
is one episode, jobs whose row exists are skipped, and every job is checked before the
first starts.

common overrides:
  scenario=NAME method=NAME seed=K trials=N     (gutlab list, conf/scenario/, conf/method/)
  experiment=NAME                               a sweep preset, with -m (conf/experiment/)
  scenario.aliens.count=40 game.params.a1=0.5   any key of the composed config

{_HYDRA_FLAGS}

examples:
  gutlab run scenario=explore_25v25 method=gut_fc seed=0
  gutlab run -m experiment=interaction trials=3
""",
    "tables": """usage: gutlab tables [--runs DIR] [--out DIR] [--trials N] [--only NAMES]
                     [--config-dir DIR]

Aggregate the result rows under --runs (default results/runs) into the tables their
experiment presets declare, in --out (default results): .csv, .md and .tex. Missing seeds and
the rows left out (unreadable, impossible values, another version) are reported; a table
with no rows is never written (an existing one is kept). Rows of an experiment no preset
declares tables for are reported too.

options:
  --runs DIR        where the rows are (default results/runs)
  --out DIR         where the tables go (default results)
  --trials N        seeds expected per configuration (default 10)
  --only NAMES      only these experiments (comma separated)
  --config-dir DIR  also read DIR/experiment/*.yaml presets (repeatable)

example:
  gutlab tables --runs results/runs --trials 10
""",
    "figures": """usage: gutlab figures [--runs DIR] [--out DIR] [--trials N] [--only NAMES]
                      [--config-dir DIR]

Draw the figures (.png) the experiment presets declare (figures:, next to tables:; schema
in gutlab/tables.py) from the result rows, into --out; --config-dir DIR draws those of
DIR/experiment/*.yaml too. A figure with no rows is never drawn (an existing one is kept).
Options as for gutlab tables.

example:
  gutlab figures --runs results/runs
""",
    "render": f"""usage: gutlab render [overrides]

Run one episode and draw it: episode.png (a grid of `frames` frames) and episode.gif, in the
job's directory under results/runs/.

{_HYDRA_FLAGS}

example:
  gutlab render scenario=explore_obstacles method=gut_fc seed=2 frames=6
""",
    "solve": f"""usage: gutlab solve [overrides] [--nfg DIR]

Solve the game tree at one state and print every sub-game, its equilibrium and the team
decision. --nfg DIR also writes each sub-game as a Gambit .nfg file into DIR (existing files
are never overwritten).

common overrides:
  game=NAME  game.state.n=8  game.params.a1=0.5  rule=map|sample|first_nonzero  seed=K

{_HYDRA_FLAGS}

examples:
  gutlab solve game=explore game.state.n=8 game.state.m=3
  gutlab solve game=explore_code --nfg out/
""",
    "validate": f"""usage: gutlab validate [overrides] [-m]

Compose the job's config and check everything gutlab run checks before running: every key,
seed and trials, the game (formulas, limits), the scenario, the method and that it is made
for the scenario's profile. Runs nothing, writes nothing. With -m and a preset, every
configuration of the sweep is checked.

{_HYDRA_FLAGS}

examples:
  gutlab validate scenario=robotarium_1v1 method=gut
  gutlab validate -m experiment=interaction
""",
    "list": """usage: gutlab list [KIND ...]

List the registered plugins of every kind, or of the given kinds, with where each comes from;
methods are grouped by the domain (profile) they are made for.

example:
  gutlab list method
""",
}
HELP["calibrate"] = """usage: gutlab calibrate [--out DIR] [--jobs N]

Choose the Explore world's one difficulty knob (treasure.guard_radius) before any compared
method runs: the value of a fixed grid at which a uniformly random team (random_posture) wins
closest to half of the episodes on explore_25v25, calibration seeds 1000-1019, within 40-60 %.
Writes calibration.csv, .md and .png into DIR (default results/calibration) and prints the
chosen value beside the one frozen in conf/scenario/explore_base.yaml; it never edits a config
file. --jobs: worker processes (default: all cores). About 160 episodes.

example:
  gutlab calibrate --jobs 2"""

HELP["fit"] = f"""usage: gutlab fit [overrides] [fit.KEY=VALUE ...] [--jobs N]

Estimate every measured level's payoff matrix (the level's measure:) from engagements the
scenario's domain simulates on design states drawn from the game's fit.ranges, fit the params
of the game's fit: section by weighted least squares, and write into fit.out (default
results/fit/<game>): game/<game>_fitted.yaml (never over an existing file; the folder works
as --config-dir), report.json, report.md, fit.png, empirical.json and samples/ (finished
cells: a rerun with the same settings resumes).

options:
  fit.states=N fit.samples=N fit.steps=N fit.seed=K fit.holdout=0.25 fit.design=lhs|grid
                     (a grid: the same points per range, so states=k^d over d ranges)
  fit.out=DIR        where everything goes
  --jobs N           worker processes (default: all cores)

{_HYDRA_FLAGS}

example:
  gutlab fit game=explore scenario=explore_25v25 fit.states=6 fit.samples=2 fit.out=/tmp/fit
  gutlab solve --config-dir /tmp/fit game=explore_fitted
"""
HELP["atlas"] = f"""usage: gutlab atlas [overrides] x=VAR y=VAR out=FILE.png [x.range=[LO,HI]]
                    [y.range=[LO,HI]] [grid=N] [--empirical DIR]

Solve the game at every point of a grid over two state variables (the others at their
defaults, or game.state.NAME=VALUE) and draw the executed path, one colour per path. Ranges
default to the game's fit.ranges, else 0.5 to 2 times the default. --empirical DIR draws the
paths of a fit's empirical matrices (DIR/empirical.json) beside it. A whole-number variable
(the game's fit.integer) is solved at whole values only. An existing FILE.png is never
overwritten; a grid too costly to solve (gutlab.atlas.MAX_ATLAS_CELLS payoff cells) is refused.

{_HYDRA_FLAGS}

example:
  gutlab atlas game=explore x=n y=m out=atlas.png game.state.e_e=50
"""

COMMANDS = tuple(HELP)
HYDRA_COMMANDS = ("solve", "run", "render", "validate")


def _tracebacks() -> bool:
    return os.environ.get("GUTLAB_TRACEBACK", "") not in ("", "0")


def _fail(error: BaseException) -> None:
    if _tracebacks():
        raise error
    if _CTRL_C:  # (not the error a library made of a Ctrl-C)
        raise KeyboardInterrupt from error
    print(f"gutlab: error: {_one_line(str(error))}", file=sys.stderr)
    raise SystemExit(EXIT_USAGE)


def _one_line(text: str) -> str:
    return " ".join(text.split())


# -- commands ------------------------------------------------------------------------------


def _solve(cfg: Any, nfg: str | None) -> None:
    import numpy as np

    from gutlab.jobs import check_root, load_tree
    from gutlab.report import format_decision

    seed, _ = check_root(cfg)
    tree = load_tree(cfg)
    decision = tree.solve(rule=str(cfg.rule), rng=np.random.default_rng(seed))
    files = _nfg_files(nfg, decision) if nfg is not None else None
    print(format_decision(tree, decision))
    if files is not None:
        _write_new_files(files)
        print(f"\nwrote {len(files)} .nfg files to {nfg}")


def _write_new_files(files: Sequence[tuple[Path, Any]]) -> None:
    """Create every file (never over an existing one); on a failure remove those made."""
    made: list[Path] = []
    try:
        for path, sub in files:
            with open(path, "x", encoding="utf-8") as stream:
                made.append(path)
                stream.write(sub.to_nfg())
    except OSError as error:
        for path in made:
            path.unlink(missing_ok=True)
        raise GutlabError(f"cannot write {error.filename or path}: {error.strerror}",
                          key="--nfg", suggestion="choose an empty folder you can write") from None


def _nfg_files(folder_name: str, decision: Any) -> list[tuple[Path, Any]]:
    """One file per sub-game inside ``folder_name``, named safely; refuse existing files."""
    import re

    folder = Path(folder_name)
    if folder.exists() and not folder.is_dir():
        raise GutlabError(f"{folder} is not a folder", key="--nfg", suggestion="--nfg DIR")
    files = []
    for index, sub in enumerate(decision.subgames):
        stem = re.sub(r"[^A-Za-z0-9_.-]", "-", sub.file_stem(index)).lstrip(".")  # belt and braces
        files.append((folder / f"{stem}.nfg", sub))
    existing = [str(path) for path, _ in files if os.path.lexists(path)]
    if existing:
        raise GutlabError(f"{existing[0]} exists ({len(existing)} of {len(files)} files)",
                          key="--nfg", suggestion="choose an empty folder or remove the files")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise GutlabError(f"cannot make {folder}: {error.strerror}", key="--nfg",
                          suggestion="choose a folder you can write") from None
    return files


def _progress(label: str):
    """A progress callback for long episodes: a live line on a terminal, else every 25 %."""
    interactive = sys.stderr.isatty()
    last = [-1]

    def report(step: int, total: int) -> None:
        if step % 50 and step != total:
            return
        share = int(100 * step / max(total, 1))
        if interactive:
            print(f"\r{label}: step {step}/{total}", end="", file=sys.stderr, flush=True)
        elif share // 25 > last[0]:
            last[0] = share // 25
            print(f"{label}: step {step}/{total}", file=sys.stderr, flush=True)

    return report


def _run(cfg: Any) -> None:
    """Run the job's episodes: ``trials`` consecutive seeds from ``seed``; in a sweep (``-m``)
    the rows the sweeper planned for the job (one configuration, its seeds), else its seed."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    from gutlab.results import config_hash, write_row

    sweep = HydraConfig.get().mode == RunMode.MULTIRUN
    out = Path(HydraConfig.get().runtime.output_dir)
    job = _prepared(cfg, out, sweep)
    if sweep:
        _run_sweep_job(cfg, job, out)
        return
    episodes = job.trials
    names = ["result.json"] if episodes == 1 else [f"result_seed{job.seed + i}.json"
                                                   for i in range(min(episodes, 3))]
    taken = [name for name in names if (out / name).exists()]
    if taken:
        raise GutlabError(f"{out / taken[0]} exists; a run never writes over a row",
                          suggestion="choose another hydra.run.dir")
    digest = config_hash(cfg)
    for trial in range(episodes):
        seed = job.seed + trial
        name = "result.json" if episodes == 1 else f"result_seed{seed}.json"
        label = _label(job, seed)
        row = _episode(cfg, job, seed, digest, progress=_progress(label))
        if sys.stderr.isatty():
            print(file=sys.stderr)
        path = out / name
        if path.exists():
            raise GutlabError(f"{path} exists; a run never writes over a row",
                              suggestion="choose another hydra.run.dir")
        write_row(path, row)
        _report(label, row, path)


def _label(job: Any, seed: int) -> str:
    return f"{job.choices.get('scenario')} {job.choices.get('method')} seed {seed}"


def _report(label: str, row: dict[str, Any], path: Path) -> None:
    summary = ", ".join(f"{k}={row[k]}" for k in ("outcome", "steps") if k in row)
    print(f"{label}: {summary} -> {path}")


def _episode(cfg: Any, job: Any, seed: int, digest: str, *,
             progress: Callable[[int, int], None] | None) -> dict[str, Any]:
    """One episode of the checked job with ``seed``, as its row."""
    import numpy as np

    start = time.perf_counter()
    row = job.domain.run(job.scenario, job.method, game=job.tree,
                         rng=np.random.default_rng(seed), progress=progress)
    # the method and game files chosen name the row (a domain's row may name the method's
    # plugin, which two files can share: gut_fc and its ablation gut_fc_brief)
    return {"experiment": cfg.experiment_name, "scenario": job.choices.get("scenario"),
            "seed": seed, **row, "method": job.choices.get("method"),
            "game": job.choices.get("game"),
            "config_hash": digest, "gutlab_version": __version__,
            "timing": {"wall_seconds": round(time.perf_counter() - start, 3)}}


def _run_sweep_job(cfg: Any, job: Any, out: Path) -> None:
    """A sweep job: each planned row (seed, folder) is kept if it exists with this config,
    skipped if another process holds its folder's lock, else played and written. A failing
    episode does not stop the job's other seeds; the first failure is raised at the end."""
    from hydra.core.hydra_config import HydraConfig

    from gutlab.jobs import (
        PLAN_KEY,
        JobLock,
        mark_reused,
        planned_rows,
        row_hashes,
        skip_reason,
        verbose,
    )
    from gutlab.results import write_row

    hydra_cfg = HydraConfig.get()
    planned = planned_rows(hydra_cfg.job.env_set.get(PLAN_KEY), Path(hydra_cfg.sweep.dir))
    rows = planned or [(job.seed, out)]
    talk = verbose()
    failure: BaseException | None = None
    digests = dict(job.digests)  # the sweeper's, when it ran this job in this process
    unknown = [seed for seed, _ in rows if seed not in digests]
    if unknown:
        digests.update(zip(unknown, row_hashes(cfg, unknown), strict=True))
    for seed, folder in rows:
        digest = digests[seed]
        reason = skip_reason(folder / "result.json", digest)
        if reason is not None:
            mark_reused(folder)
            if talk:
                print(f"{folder}: {reason}, skipped")
            continue
        lock = JobLock(folder)
        holder = lock.acquire()
        if holder is not None:
            if talk:
                print(f"{folder}: running in another process ({holder}), skipped")
            continue
        try:
            if skip_reason(folder / "result.json", digest, report=False) is not None:
                mark_reused(folder)  # written meanwhile by another sweep
                if talk:
                    print(f"{folder}: row exists, skipped")
                continue
            row = _episode(cfg, job, seed, digest, progress=None)
            path = folder / "result.json"
            write_row(path, row)
            if talk:
                _report(_label(job, seed), row, path)
        except Exception as error:  # noqa: BLE001 - the other seeds still run; raised below
            failure = failure or error
        finally:
            lock.release()
    if failure is not None:
        raise failure


def _prepared(cfg: Any, out: Path, sweep: bool):
    """The checked job; a refused single run leaves no folder behind (Hydra made it first)."""
    import shutil

    from gutlab.jobs import checked_job, prepare_job

    if sweep:
        from hydra.core.hydra_config import HydraConfig

        checked = checked_job(HydraConfig.get())
        if checked is not None:
            return checked  # the sweeper checked this very config, in this process
    try:
        return prepare_job(cfg)
    except GutlabError:
        if not sweep and out.is_dir() and all(
                p.name == ".hydra" or p.suffix == ".log" and p.stat().st_size == 0
                for p in out.iterdir()):
            shutil.rmtree(out, ignore_errors=True)
        raise


def _render(cfg: Any) -> None:
    import numpy as np
    from hydra.core.hydra_config import HydraConfig

    out = Path(HydraConfig.get().runtime.output_dir)
    job = _prepared(cfg, out, sweep=False)
    png, gif = out / "episode.png", out / "episode.gif"
    try:
        job.domain.render(job.scenario, job.method, game=job.tree,
                          rng=np.random.default_rng(job.seed), png=str(png), gif=str(gif),
                          frames=int(cfg.frames))
    except NotImplementedError as error:
        raise GutlabError(str(error), suggestion="gutlab run plays it without drawing") from None
    print(f"wrote {png} and {gif}")


def _validate(cfg: Any) -> None:
    from gutlab.jobs import prepare_job

    job = prepare_job(cfg)
    tree = job.tree
    levels = ", ".join(f"{lv.name} ({len(lv.ally.strategies)}x{len(lv.adversary.strategies)})"
                       for lv in tree.levels)
    print(f"ok: game {tree.name!r} from {tree.source}: {levels}; scenario "
          f"{job.choices.get('scenario')!r} with method {job.choices.get('method')!r}, seeds "
          f"{job.seed}..{job.seed + job.trials - 1}")
    if job.choices.get("experiment") not in (None, "None"):
        print(f"note: preset {job.choices['experiment']!r} sweeps its axes only with -m; "
              "`gutlab validate -m ...` checks every configuration", file=sys.stderr)


def _paper(args: list[str]) -> None:
    """Run the three experiment sweeps on the local cores, then write their tables/figures.

    The sweeps are composed and checked in this process one after the other. On several
    workers they share one pool (:class:`gutlab.jobs.SweepQueue`), started once: a sweep hands
    its checked jobs over and the next is composed while they run."""
    from gutlab.jobs import check_count, queued_sweeps

    jobs = _int_option(args, "--jobs", os.cpu_count() or 1, limit=1024)
    results = Path(_pop_option(args, "--results") or "results")
    only = _pop_option(args, "--only")
    talk = _pop_flag(args, "-v")
    chosen = _experiments(only, known=_paper_experiments()) or _paper_experiments()
    unexpected = [a for a in args if a.startswith("-")]
    if unexpected:
        raise GutlabError(f"unexpected option {unexpected[0]}",
                          suggestion="see gutlab paper --help")
    trials = 10
    for item in args:
        if item.startswith("trials="):
            trials = check_count(_parse_int(item.split("=", 1)[1], "trials"), "trials")
    launcher = (["hydra/launcher=joblib", f"hydra.launcher.n_jobs={jobs}"] if jobs > 1
                else [])
    start = time.perf_counter()
    failed = []
    try:
        with queued_sweeps(jobs) if jobs > 1 else contextlib.nullcontext() as queue:
            for index, name in enumerate(chosen, start=1):
                if queue is not None and queue.failed():
                    break  # (reported once the jobs handed over are done)
                print(f"[{index}/{len(chosen)}] experiment {name} on {jobs} worker(s)",
                      flush=True)
                try:
                    _hydra_command("run", ["-m", f"experiment={name}",
                                           f"hydra.sweep.dir={results}/runs/{name}",
                                           *launcher, *args, *(["-v"] if talk else [])])
                except SystemExit as stop:
                    if stop.code == EXIT_USAGE:
                        raise  # a config error or a failed job, already reported in one line
                    if stop.code not in (0, None):
                        failed.append(name)
    except SystemExit:
        raise
    except Exception as error:  # noqa: BLE001 - a queued job's, once every job is done
        _fail(_hydra_error(error, args, []))
    for name in failed:
        print(f"experiment {name} failed; its finished rows are kept", file=sys.stderr)
    print(f"sweeps done in {time.perf_counter() - start:.1f} s", flush=True)
    _write_outputs(results / "runs", results, trials, experiments=chosen)
    if failed:
        raise GutlabError(f"experiments {', '.join(failed)} did not finish",
                          suggestion="run `gutlab paper` again: finished jobs are skipped")


def _paper_experiments() -> tuple[str, ...]:
    from gutlab.tables import EXPERIMENTS

    return EXPERIMENTS


def _experiments(only: str | None, *, known: Sequence[str]) -> tuple[str, ...] | None:
    """The experiments ``--only`` names (each checked against ``known``), or None for all."""
    if only is None:
        return None
    chosen = tuple(name.strip() for name in only.split(",") if name.strip())
    for name in chosen or ("",):
        if name not in known:
            raise GutlabError(f"unknown experiment {name!r}", key="--only",
                              suggestion=did_you_mean(name, known)
                              or f"one of {', '.join(known)}")
    return chosen


def _parse_int(text: str, key: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise GutlabError(f"expected an integer, got {text[:40]!r}", key=key,
                          suggestion=f"{key} 2" if key.startswith("-") else f"{key}=2") from None


def _int_option(args: list[str], flag: str, default: int, *, limit: int) -> int:
    from gutlab.jobs import check_count

    text = _pop_option(args, flag)
    if text is None:
        return default
    return check_count(_parse_int(text, flag), flag, limit=limit)


def _calibrate(args: list[str]) -> None:
    from gutlab import calibrate

    out = Path(_pop_option(args, "--out") or "results/calibration")
    jobs = _int_option(args, "--jobs", os.cpu_count() or 1, limit=1024)
    if args:
        raise GutlabError(f"unexpected arguments {' '.join(args)[:80]}",
                          suggestion="see gutlab calibrate --help")
    calibrate.run(out, jobs=jobs)


def _output_args(args: list[str], command: str) -> dict[str, Any]:
    """``--runs DIR --out DIR --trials N --only NAMES --config-dir DIR`` of `gutlab tables` /
    `gutlab figures`, as keyword arguments of :func:`_write_outputs`."""
    from gutlab.tables import load_presets

    runs = Path(_pop_option(args, "--runs") or "results/runs")
    out = Path(_pop_option(args, "--out") or "results")
    trials = _int_option(args, "--trials", 10, limit=100_000)
    only = _pop_option(args, "--only")
    config_dirs = []
    while (folder := _pop_option(args, "--config-dir")) is not None:
        if not Path(folder).is_dir():
            raise GutlabError(f"no folder {folder}", key="--config-dir",
                              suggestion="a folder holding experiment/<name>.yaml")
        config_dirs.append(Path(folder))
    if args:
        raise GutlabError(f"unexpected arguments {' '.join(args)[:80]}",
                          suggestion=f"see gutlab {command} --help")
    presets = load_presets([*conf_packages(), *config_dirs])
    known = tuple(name for name, preset in presets.items() if preset.tables)
    return {"runs": runs, "out": out, "trials": trials, "presets": presets,
            "experiments": _experiments(only, known=known)}


def _write_outputs(runs: Path, out: Path, trials: int, *,
                   experiments: Sequence[str] | None, tables: bool = True, figures: bool = True,
                   presets: Any = None) -> None:
    """The chosen experiments' rows (None: every declared one), read once, into tables and/or
    figures in ``out``; exit 2 when there was nothing to write (existing outputs are then
    left as they were)."""
    from gutlab.outputs import write_outputs

    report = write_outputs(runs, out, trials=trials,
                           experiments=None if experiments is None else tuple(experiments),
                           tables=tables, figures=figures, presets=presets)
    if report.nothing_written:
        raise SystemExit(EXIT_USAGE)


def _list(args: Sequence[str]) -> None:
    from gutlab.registry import KINDS, REGISTRIES

    kinds = list(args) or list(KINDS)
    for kind in kinds:
        if kind not in REGISTRIES:
            raise GutlabError(f"unknown plugin kind {kind!r}",
                              suggestion=did_you_mean(kind, KINDS)
                              or f"kinds: {', '.join(KINDS)}")
    for kind in kinds:
        names = REGISTRIES[kind].names()
        print(f"{kind}:")
        if kind == "method":
            _list_methods(REGISTRIES[kind], names)
            continue
        if kind == "domain" and args:
            _list_domains(names)
            continue
        for name in names:
            print(f"  {name:<24} {_about(REGISTRIES[kind], name)}")
        if not names:
            print("  (none)")


def _list_domains(names: Sequence[str]) -> None:
    """Each domain with what a game may use: observables, per-strategy features, actions."""
    from gutlab.domain import domain

    for name in names:
        try:
            found = domain(name)
        except GutlabError as error:
            print(f"  {name:<24} (not loadable: {error.message})")
            continue
        print(f"  {name:<24} {found.summary or _about_text(found)}")
        for title, entries in (("state variables", found.observables),
                               ("features (observe, target scores)", found.features),
                               ("actions (a strategy's action:)", found.actions)):
            if entries:
                print(f"    {title}:")
                for key, text in entries.items():
                    print(f"      {key:<20} {text}")
    if not names:
        print("  (none)")


def _about_text(obj: Any) -> str:
    doc = (getattr(obj, "__doc__", None) or "").strip().splitlines()
    return doc[0] if doc else ""


def _about(registry: Any, name: str) -> str:
    try:
        return registry.describe(name)
    except GutlabError as error:
        return f"(not loadable: {error.message})"


def _list_methods(registry: Any, names: Sequence[str]) -> None:
    """Methods grouped by the profile (domain) their method files say they are made for."""
    import yaml

    from gutlab.config_guard import data_loader

    profiles: dict[str, str] = {}
    files = [p for root in (config_dir(), *conf_packages())
             for p in sorted((root / "method").glob("*.yaml"))]
    for path in files:
        try:
            data = yaml.load(path.read_text(), Loader=data_loader()) or {}
        except (OSError, ValueError, yaml.YAMLError):
            continue
        if isinstance(data, dict):
            profiles[str(data.get("name", path.stem))] = str(data.get("profile", "explore"))
    groups: dict[str, list[str]] = {}
    for name in names:
        groups.setdefault(profiles.get(name.split(".")[0], "other"), []).append(name)
    for profile in sorted(groups):
        print(f"  [{profile}]")
        for name in groups[profile]:
            print(f"    {name:<22} {_about(registry, name)}")
    if not names:
        print("  (none)")

def _command_values(args: list[str], prefixes: Sequence[str],
                    text: Sequence[str] = ()) -> dict[str, Any]:
    """Pop ``KEY=VALUE`` arguments whose key is or starts with one of ``prefixes``; the
    values read as YAML scalars or lists (``fit.states=40``, ``x.range=[1,8]``), those of
    the ``text`` keys (names, paths) as given."""
    import yaml

    found: dict[str, Any] = {}
    for item in list(args):
        key, sep, value = item.partition("=")
        if not any(key == p or key.startswith(p + ".") for p in prefixes):
            continue
        args.remove(item)
        if not sep or not value:
            raise ConfigError(f"{item[:40]} needs a value", key=key,
                              suggestion=f"{key}=VALUE")
        if key in text:
            found[key] = value
            continue
        try:
            found[key] = yaml.safe_load(value)
        except yaml.YAMLError:
            raise ConfigError(f"cannot read the value {value[:40]!r}", key=key,
                              suggestion="a number, a name or a list like [1,8]") from None
    return found


def _fit(args: list[str]) -> None:
    jobs = _int_option(args, "--jobs", os.cpu_count() or 1, limit=1024)
    values = _command_values(args, ("fit",), text=("fit.out",))
    settings = {key.split(".", 1)[1] if "." in key else key: value
                for key, value in values.items()}
    if "fit" in settings:
        raise ConfigError("fit needs a key", key="fit", suggestion="fit.states=40")
    out = settings.pop("out", None)
    run_hydra("fit", args, lambda cfg: _fit_job(cfg, settings, out, jobs), QUIET)


def _fit_job(cfg: Any, settings: dict[str, Any], out: Any, jobs: int) -> None:
    from omegaconf import OmegaConf

    from gutlab import fit
    from gutlab.domain import domain
    from gutlab.jobs import SweepProgress, check_root, choices_of, load_tree, source_file

    check_root(cfg)
    tree = load_tree(cfg)
    choices = choices_of(cfg)
    if tree.fit is None:
        raise ConfigError("the game has no fit: section", file=tree.source, key="fit",
                          suggestion="see conf/game/explore.yaml")
    spec = fit.apply_overrides(tree.fit, settings, command_line=True)
    game = OmegaConf.to_container(cfg.game, resolve=True)
    scenario = OmegaConf.to_container(cfg.scenario, resolve=True)
    profile = scenario.get("profile") if isinstance(scenario, dict) else None
    if profile is None:
        raise ConfigError("the scenario has no 'profile' key", key="profile",
                          file=source_file(cfg, "scenario", choices.get("scenario", "")))
    folder = Path(str(out)) if out is not None else Path("results/fit") / choices["game"]
    names = {"game": choices["game"], "scenario": choices["scenario"]}
    report = fit.run(tree, game, scenario, domain(str(profile)), out=folder, spec=spec,
                     jobs=jobs, names=names,
                     progress=lambda folders: SweepProgress("gutlab fit", folders))
    for name, level in report["levels"].items():
        r2, agreement = level["r2"], level["agreement"]
        print(f"{name} ({level['measure']}): r2 "
              f"{'n/a' if r2 is None else f'{r2:.3f}'}, agreement "
              f"{'n/a' if agreement is None else f'{agreement:.2f}'}")
    print(f"wrote {folder / 'game' / (choices['game'] + '_fitted.yaml')}, report.json, "
          f"report.md, fit.png and empirical.json in {folder}")


def _atlas(args: list[str]) -> None:
    empirical = _pop_option(args, "--empirical")
    values = _command_values(args, ("x", "y", "out", "grid"), text=("x", "y", "out"))
    unknown = sorted(set(values) - {"x", "y", "out", "grid", "x.range", "y.range"})
    if unknown:
        raise ConfigError(f"unknown key {unknown[0]!r}", key=unknown[0],
                          suggestion="x=VAR y=VAR out=FILE.png x.range=[LO,HI] grid=N")
    for key in ("x", "y", "out"):
        if key not in values:
            raise ConfigError(f"missing {key}=", key=key,
                              suggestion="gutlab atlas game=explore x=n y=m out=atlas.png")
    run_hydra("atlas", args, lambda cfg: _atlas_job(cfg, values, empirical), QUIET)


def _atlas_job(cfg: Any, values: dict[str, Any], empirical: str | None) -> None:
    from gutlab import atlas
    from gutlab.jobs import check_count, check_root, load_tree

    check_root(cfg)
    tree = load_tree(cfg)
    x = atlas.check_axis(tree, values["x"], "x")
    y = atlas.check_axis(tree, values["y"], "y")
    if x == y:
        raise ConfigError(f"x and y are both {x!r}", key="y",
                          suggestion="two different state variables")
    ranges = {}
    for key in ("x.range", "y.range"):
        value = values.get(key)
        if value is not None and not (
                isinstance(value, list) and len(value) == 2
                and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
                and value[0] < value[1]):
            raise ConfigError(f"expected [low, high] with low < high, got {value!r:.40}",
                              key=key, suggestion=f"{key}=[1,8]")
        ranges[key] = value
    grid = check_count(values.get("grid", atlas.DEFAULT_GRID), "grid", limit=atlas.MAX_GRID,
                       minimum=2)
    data = atlas.read_empirical(Path(empirical)) if empirical is not None else None
    out = Path(str(values["out"]))
    names = atlas.draw(tree, x, y, out=out, x_range=ranges["x.range"],
                       y_range=ranges["y.range"], grid=grid, empirical=data)
    print(f"wrote {out}: {len(names)} paths ({', '.join(names)})")


# -- Hydra ----------------------------------------------------------------------------------


def _register_resolvers() -> None:
    """``${gutlab_run_id:}``: a short random suffix, so concurrent runs get their own folder."""
    import secrets

    from omegaconf import OmegaConf

    if not OmegaConf.has_resolver("gutlab_run_id"):
        token = secrets.token_hex(3)
        OmegaConf.register_new_resolver("gutlab_run_id", lambda: token, use_cache=True)


def _quiet_hydra_job_errors() -> None:
    """Hydra logs "Error executing job with overrides" before re-raising; gutlab reports the
    error itself, in one line."""
    import logging

    class _Drop(logging.Filter):
        def filter(self, record: logging.LogRecord) -> bool:
            return not str(record.msg).startswith("Error executing job")

    logger = logging.getLogger("hydra.core.utils")
    if not any(isinstance(f, _Drop) for f in logger.filters):
        logger.addFilter(_Drop())


def run_hydra(command: str, args: Sequence[str], task: Callable[[Any], None],
              extra: Sequence[str] = ()) -> None:
    """Compose the config with Hydra from ``args`` and run ``task`` on it; errors in one line."""
    import hydra

    from gutlab import composition
    from gutlab.config_guard import install

    install()
    composition.install()
    _register_resolvers()
    _quiet_hydra_job_errors()

    @hydra.main(version_base="1.3", config_path=str(config_dir()), config_name="config")
    def app(cfg: Any) -> None:
        try:
            task(cfg)
        except GutlabError as error:
            from gutlab.jobs import WORKER_SWEEP  # (looked up here, in the job's process)

            if WORKER_SWEEP:  # a `gutlab paper` worker: the paper's process reports it, once
                raise
            _fail(error)
        except BrokenPipeError:  # inside Hydra's job, which would report it as an error
            _end_quietly()

    flags, overrides = _split_flags(args)
    _check_flags(flags, command)
    overrides = with_conf_packages(overrides)
    saved_argv, saved_env = sys.argv, os.environ.get("HYDRA_FULL_ERROR")
    sys.argv = [f"gutlab {command}", *flags, *extra, *overrides]
    os.environ["HYDRA_FULL_ERROR"] = "1"  # Hydra raises; gutlab reports in one line
    try:
        with _mode_from_command_line(overrides):
            app()
    except GutlabError as error:
        _fail(error)
    except SystemExit as stop:
        if stop.code not in (0, None):
            raise SystemExit(EXIT_USAGE) from None
    except Exception as error:  # noqa: BLE001 - Hydra's and OmegaConf's errors, one line each
        if _tracebacks():
            raise
        _fail(_hydra_error(error, overrides, flags))
    finally:
        sys.argv = saved_argv
        if saved_env is None:
            os.environ.pop("HYDRA_FULL_ERROR", None)
        else:
            os.environ["HYDRA_FULL_ERROR"] = saved_env


@contextlib.contextmanager
def _mode_from_command_line(overrides: Sequence[str]) -> Iterator[None]:
    """Hydra composes the whole config once more before every command only to read
    ``hydra.mode`` (``Hydra.get_mode``, about 90 ms); no gutlab config file can set it (the
    root leaves it unset, the config guard refuses ``hydra:`` keys and files of Hydra's
    groups), so unless the command line names it the answer is Hydra's default, None."""
    from hydra._internal.hydra import Hydra

    if any("mode" in item for item in overrides):
        yield
        return
    asked = Hydra.get_mode
    Hydra.get_mode = _unset_mode
    try:
        yield
    finally:
        Hydra.get_mode = asked


def _unset_mode(self: Any, config_name: str | None, overrides: list[str]) -> None:
    """``Hydra.get_mode`` for a config that leaves ``hydra.mode`` unset."""
    return None


SEARCHPATH = "hydra.searchpath="


def with_conf_packages(overrides: Sequence[str]) -> list[str]:
    """``overrides`` with the installed conf packages (:func:`gutlab.paths.conf_packages`)
    appended to Hydra's search path, after the folders a ``hydra.searchpath=[...]`` override
    names; a sweep's jobs inherit it with the other Hydra overrides."""
    folders = [f"'file://{folder}'" for folder in conf_packages()]
    if not folders:
        return list(overrides)
    out, merged = [], False
    for override in overrides:
        if not merged and override.startswith(SEARCHPATH + "[") and override.endswith("]"):
            inner = override[len(SEARCHPATH) + 1:-1].strip()
            override = SEARCHPATH + "[" + ",".join([inner] * bool(inner) + folders) + "]"
            merged = True
        out.append(override)
    return out if merged else [*out, SEARCHPATH + "[" + ",".join(folders) + "]"]


def _hydra_error(error: BaseException, overrides: Sequence[str],
                 flags: Sequence[str]) -> GutlabError:
    """Hydra's exception as gutlab's one line, with the nearest names where Hydra has none."""
    import re

    from hydra.errors import MissingConfigException, OverrideParseException
    from omegaconf.errors import ConfigKeyError, OmegaConfBaseException

    cause = error
    while cause.__cause__ is not None and not isinstance(cause, GutlabError):
        cause = cause.__cause__
    if isinstance(cause, GutlabError):
        return cause
    if isinstance(error, MissingConfigException):
        missing = str(getattr(error, "missing_cfg_file", "") or "")
        group, _, name = missing.rpartition("/")
        options = list(getattr(error, "options", None) or [])
        if group and options:
            return ConfigError(f"unknown {group} {name!r}", key=group,
                               suggestion=did_you_mean(name, options)
                               or f"available: {', '.join(options)}")
        first = str(error).strip().splitlines()[0]
        return ConfigError(first, suggestion="check the names of the groups and files")
    if isinstance(error, OverrideParseException):
        return ConfigError(f"cannot parse the override: {_first(error)}",
                           suggestion="overrides look like key=value")
    key_error = error if isinstance(error, ConfigKeyError) else error.__cause__
    if isinstance(key_error, ConfigKeyError) or "Could not override" in str(error):
        found = re.search(r"Could not override '([^']+)'", str(error))
        key = found.group(1) if found else str(getattr(key_error, "full_key", "") or "")
        return _unknown_key(key, overrides, flags)
    if "Cannot merge DictConfig with ListConfig" in f"{error} {cause}":
        key = re.search(r"full_key: (\S+)", f"{error} {cause}")
        return ConfigError("a list cannot replace a mapping", key=key.group(1) if key else None,
                           suggestion="override the mapping's keys one by one (key.name=value)")
    if isinstance(error, OmegaConfBaseException) or isinstance(cause, OmegaConfBaseException):
        key = getattr(cause, "full_key", None) or getattr(error, "full_key", None)
        return ConfigError(_first(cause), key=str(key) if key else None)
    return ConfigError(_first(error), suggestion="see gutlab --help")


def _first(error: BaseException) -> str:
    lines = [line.strip() for line in str(error).strip().splitlines() if line.strip()]
    return (lines[0] if lines else type(error).__name__)[:300]


def _unknown_key(key: str, overrides: Sequence[str], flags: Sequence[str]) -> ConfigError:
    """An override of a key the config does not have, with the nearest keys at the level
    where the path first leaves the composed config."""
    others = [o for o in overrides if not o.lstrip("+~").startswith(key + "=")]
    parts = key.split(".")
    parent, leaf, keys = ".".join(parts[:-1]), parts[-1], []
    for depth in range(len(parts)):
        here = ".".join(parts[:depth])
        keys = _keys_at(here, others, flags)
        if parts[depth] not in keys:
            parent, leaf = here, parts[depth]
            break
    what = "key"
    if parent in ("game.state", "game.params"):
        what = "state variable" if parent == "game.state" else "parameter"
    hint = did_you_mean(leaf, keys) if keys else None
    if keys and not hint:
        more = ", ..." if len(keys) > 12 else ""
        hint = f"{parent or 'the config'} has {', '.join(sorted(keys)[:12])}{more}"
    where = f"{parent}.{leaf}" if parent else leaf
    return ConfigError(f"unknown {what} {leaf!r}" + (f" in {key}" if where != key else ""),
                       key=where,
                       suggestion=hint or "gutlab run --cfg job prints the composed config")


def _keys_at(parent: str, overrides: Sequence[str], flags: Sequence[str]) -> list[str]:
    """The keys of ``parent`` in the config composed from the other overrides (best effort)."""
    if any("," in o for o in overrides):
        return []
    try:
        from hydra import compose, initialize_config_dir
        from omegaconf import OmegaConf

        config_dirs = [flags[i + 1] for i, f in enumerate(flags[:-1])
                       if f in ("--config-dir", "-cd")]
        paths = ",".join(f"file://{Path(d).resolve()}" for d in config_dirs)
        search = [f"hydra.searchpath=[{paths}]"] if config_dirs else []
        with initialize_config_dir(version_base="1.3", config_dir=str(config_dir())):
            cfg = compose(config_name="config",
                          overrides=with_conf_packages([*overrides, *search]))
        node = OmegaConf.select(cfg, parent) if parent else cfg
        return [str(k) for k in node] if hasattr(node, "keys") else []
    except Exception:  # noqa: BLE001 - only improves the message
        return []


VALUE_FLAGS = frozenset({"--config-dir", "-cd", "--cfg", "-c", "--package", "-p"})
"""Hydra flags that take the next argument as their value."""
PLAIN_FLAGS = frozenset({"-m", "--multirun", "--resolve", "--help"})
"""Hydra flags without a value that gutlab passes on (--help only as --hydra-help)."""
REFUSED_FLAGS = {
    "--config-path": "gutlab's root config is fixed; add your files with --config-dir DIR",
    "-cp": "gutlab's root config is fixed; add your files with --config-dir DIR",
    "--config-name": "gutlab's root config is fixed; add your files with --config-dir DIR",
    "-cn": "gutlab's root config is fixed; add your files with --config-dir DIR",
    "--experimental-rerun": "it unpickles a file, which can run code",
    "--run": "gutlab decides the run mode (-m for a sweep)", "-r": "-m for a sweep",
    "--shell-completion": "not supported", "-sc": "not supported",
}
"""Hydra flags gutlab refuses, with the reason (each would let a file be more than data)."""
CFG_VALUES = ("job", "hydra", "all")


def _check_flags(flags: Sequence[str], command: str) -> None:
    """Only the Hydra flags gutlab supports, each with a value where it needs one."""
    tokens = iter(flags)
    for flag in tokens:
        name = flag.split("=", 1)[0]
        if name in REFUSED_FLAGS:
            raise GutlabError(f"option {name} is not available", suggestion=REFUSED_FLAGS[name])
        if name in VALUE_FLAGS:
            value = flag.split("=", 1)[1] if "=" in flag else next(tokens, None)
            if value is None or value.startswith("-") or "=" in value and name != "--cfg":
                raise GutlabError(f"option {name} needs a value",
                                  suggestion=f"see gutlab {command} --help")
            if name in ("--cfg", "-c") and value not in CFG_VALUES:
                raise GutlabError(f"--cfg takes one of {', '.join(CFG_VALUES)}, got {value!r}",
                                  suggestion="--cfg job")
            continue
        if name in PLAIN_FLAGS and "=" in flag:
            raise GutlabError(f"option {name} takes no value", suggestion=name)
        if name not in PLAIN_FLAGS:
            raise GutlabError(f"unknown option {flag[:40]}",
                              suggestion=did_you_mean(name, [*VALUE_FLAGS, *PLAIN_FLAGS])
                              or f"see gutlab {command} --help")


def _split_flags(args: Sequence[str]) -> tuple[list[str], list[str]]:
    """Hydra's flags (with their values) apart from the overrides, order kept in each."""
    flags: list[str] = []
    overrides: list[str] = []
    tokens = iter(args)
    for token in tokens:
        if token.startswith("-"):
            flags.append(token)
            if token in VALUE_FLAGS:
                value = next(tokens, None)
                if value is not None:
                    flags.append(value)
        else:
            overrides.append(token)
    return flags, overrides


QUIET = ("hydra.output_subdir=null", "hydra.run.dir=.", "hydra/job_logging=disabled",
         "hydra/hydra_logging=disabled")
"""Overrides for commands that write nothing: no outputs/ directory, no log files."""
SWEEP_QUIET = ("hydra/job_logging=disabled", "hydra/hydra_logging=disabled")
"""A sweep without -v: no job listing, no per-job log files."""
SWEEP_FILES = ("hydra.output_subdir=null",)
"""A sweep writes no ``.hydra/`` folder per job (its row holds the config hash); a user who
wants them asks with ``hydra.output_subdir=.hydra``."""


def _pop_option(args: list[str], flag: str) -> str | None:
    for index, arg in enumerate(args):
        if arg == flag:
            if index + 1 >= len(args):
                raise GutlabError(f"{flag} needs a value", suggestion=f"{flag} VALUE")
            value = args[index + 1]
            del args[index:index + 2]
            return value
        if arg.startswith(flag + "="):
            del args[index]
            return arg.split("=", 1)[1]
    return None


def _pop_flag(args: list[str], flag: str) -> bool:
    if flag in args:
        args.remove(flag)
        return True
    return False


def _hydra_command(command: str, rest: list[str]) -> None:
    if command == "solve":
        nfg = _pop_option(rest, "--nfg")
        run_hydra("solve", rest, lambda cfg: _solve(cfg, nfg), QUIET)
    elif command == "validate":
        if "-m" in rest or "--multirun" in rest:
            _validate_sweep(rest)
        else:
            run_hydra("validate", rest, _validate, QUIET)
    elif command == "run":
        talk = _pop_flag(rest, "-v")
        if talk:
            os.environ["GUTLAB_VERBOSE"] = "1"
        sweep = "-m" in rest or "--multirun" in rest
        extra = (*SWEEP_FILES, *(() if talk else SWEEP_QUIET)) if sweep else ()
        run_hydra("run", rest, _run, extra)
    else:
        run_hydra("render", rest, _render)


def _validate_sweep(rest: list[str]) -> None:
    """``gutlab validate -m ...``: the sweeper checks every configuration; no job runs."""
    os.environ["GUTLAB_VALIDATE_ONLY"] = "1"
    run_hydra("validate", rest, lambda cfg: None, SWEEP_QUIET)
    print("ok: every configuration of the sweep checked")


def main(argv: Sequence[str] | None = None) -> None:
    """Entry point of the ``gutlab`` console script.

    After a Ctrl-C (its one line printed) it raises KeyboardInterrupt, with SIGINT ignored
    and ``sys.excepthook`` silent for it, since the process is about to end."""
    args = list(sys.argv[1:] if argv is None else argv)
    _record_ctrl_c()
    try:
        _main(args)
    except BrokenPipeError:
        _end_quietly()
    except KeyboardInterrupt:
        if _tracebacks():
            raise
        _end_interrupted()
    except (SystemExit, Exception) as stop:
        if _CTRL_C and not _tracebacks() and getattr(stop, "code", 1) not in (0, None):
            _end_interrupted()  # (what a library made of a Ctrl-C: it stopped the command)
        raise


_CTRL_C: list[int] = []
"""Not empty once a Ctrl-C came during this command (gutlab's SIGINT handler, which raises
KeyboardInterrupt as Python's own does): a library may catch that KeyboardInterrupt, or have
another error in its clean-up replace it, and the command must still end as interrupted."""


def _record_ctrl_c() -> None:
    """Python's Ctrl-C, remembered in :data:`_CTRL_C`; left alone where SIGINT is ignored (a
    background job) or has a handler of its caller's, and outside the main thread."""
    _CTRL_C.clear()
    if (threading.current_thread() is threading.main_thread()
            and signal.getsignal(signal.SIGINT) is signal.default_int_handler):
        signal.signal(signal.SIGINT, _on_ctrl_c)


def _on_ctrl_c(signum: int, frame: Any) -> None:
    _CTRL_C.append(signum)
    raise KeyboardInterrupt


def _end_interrupted() -> NoReturn:
    """Ctrl-C: one line, then the process ends by SIGINT once Python has cleaned up, as it
    ends on any uncaught KeyboardInterrupt, so that a calling shell script stops too (status
    130 in a shell).

    Not ``SystemExit(130)``: under ``python -m``, CPython (3.11 here) ends a process by SIGINT
    anyway when the KeyboardInterrupt passed through an ``exec`` of source text (a dataclass
    being made, a namedtuple) on its way here, so the status depended on where the Ctrl-C
    landed.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C while Python cleans up
    try:
        sys.stdout.flush()  # (now, where a reader gone with the Ctrl-C can be handled)
    except OSError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    print("gutlab: interrupted; the rows already written are kept (run it again to go on)",
          file=sys.stderr)
    sys.excepthook = _quiet_interrupt
    raise KeyboardInterrupt from None


def _quiet_interrupt(kind: type[BaseException], error: BaseException, trace: Any) -> None:
    """``sys.excepthook`` once the interrupt was reported in one line: no traceback for it."""
    if not issubclass(kind, KeyboardInterrupt):
        sys.__excepthook__(kind, error, trace)


def _end_quietly() -> None:
    """The reader went away (gutlab solve | head): end quietly, as a pipeline expects."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    raise SystemExit(0) from None


def _main(args: list[str]) -> None:
    if args[:1] == ["help"] and len(args) > 1 and args[1] in HELP:
        print(HELP[args[1]])
        return
    if not args or args[0] in ("-h", "--help", "help"):
        print(USAGE)
        return
    if args[0] == "--version":
        print(f"gutlab {__version__}")
        return
    command, rest = args[0], args[1:]
    if command in HELP and ("-h" in rest or "--help" in rest):
        print(HELP[command])
        return
    if "--hydra-help" in rest and command in HYDRA_COMMANDS:
        rest = ["--help" if a == "--hydra-help" else a for a in rest]
    try:
        if command == "list":
            _list(rest)
        elif command in HYDRA_COMMANDS:
            _hydra_command(command, rest)
        elif command == "paper":
            _paper(rest)
        elif command == "tables":
            _write_outputs(**_output_args(rest, "tables"), figures=False)
        elif command == "figures":
            _write_outputs(**_output_args(rest, "figures"), tables=False)
        elif command == "calibrate":
            _calibrate(rest)
        elif command == "fit":
            _fit(rest)
        elif command == "atlas":
            _atlas(rest)
        else:
            raise GutlabError(f"unknown command {command!r}",
                              suggestion=did_you_mean(command, COMMANDS)
                              or "run gutlab --help")
    except GutlabError as error:
        _fail(error)


if __name__ == "__main__":
    main()
