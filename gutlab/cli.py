"""The ``gutlab`` command: ``gutlab <command> [Hydra flags and overrides]``.

Commands that read a config compose ``conf/config.yaml`` with Hydra, so every Hydra flag
(``--cfg job``, ``--config-dir DIR``, ``-m``, ``hydra.searchpath=[...]``) and override works.
A user error (bad YAML, unknown name, bad formula) is printed as one line on stderr and the
exit status is 2; set ``GUTLAB_TRACEBACK=1`` to see the traceback instead.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from gutlab import __version__
from gutlab.errors import GutlabError
from gutlab.paths import config_dir

USAGE = """usage: gutlab <command> [options] [overrides]

commands:
  paper      the paper's three experiments on the local cores, then every table and figure
             (gutlab paper [trials=10] [--jobs N] [--only interaction,prediction,robotarium])
  tables     aggregate result rows into the paper's tables (--runs DIR --out DIR --trials N)
  figures    draw the paper's figure panels from the result rows (--runs DIR --out DIR)
  solve      solve the tree for one state and print every sub-game and the team decision
             (--nfg DIR also writes each sub-game as a Gambit .nfg file)
  run        run episodes of a scenario with a method; writes result.json in the job dir
             (gutlab run scenario=explore_25v25 method=gut_fc seed=0 trials=1)
  render     draw one episode: a PNG of chosen frames and an animated GIF
  validate   compose and check a config without running anything
  list       list the registered plugins (optionally of one kind)

Overrides use Hydra's syntax: gutlab solve game=explore game.state.n=7 rule=sample
Hydra's flags work too: --cfg job, --config-dir DIR, --help.
"""

EXIT_USAGE = 2
COMMANDS = ("paper", "run", "tables", "figures", "render", "solve", "validate", "list")


def _fail(error: BaseException) -> None:
    if os.environ.get("GUTLAB_TRACEBACK"):
        raise error
    print(f"gutlab: error: {error}", file=sys.stderr)
    raise SystemExit(EXIT_USAGE)


def _config_file(group: str, choice: str) -> str:
    """Where Hydra found ``group/choice.yaml``, for error messages."""
    try:
        from hydra.core.hydra_config import HydraConfig

        for source in HydraConfig.get().runtime.config_sources:
            if source.path and source.schema == "file":
                path = Path(source.path) / group / f"{choice}.yaml"
                if path.is_file():
                    return str(path)
    except Exception:  # noqa: BLE001 - best effort: only improves the message
        pass
    return f"{group}/{choice}.yaml"


def load_tree(cfg: Any):
    """The composed config's game, loaded and validated."""
    from hydra.core.hydra_config import HydraConfig
    from omegaconf import OmegaConf

    from gutlab.tree import load_game

    choice = HydraConfig.get().runtime.choices.get("game") or "game"
    game = OmegaConf.to_container(cfg.game, resolve=True)
    return load_game(game, source=_config_file("game", str(choice)), solver=str(cfg.solver))


# -- commands ------------------------------------------------------------------------------


def _solve(cfg: Any, nfg: str | None) -> None:
    import numpy as np

    from gutlab.report import format_decision

    tree = load_tree(cfg)
    seed = cfg.seed if cfg.seed is not None else 0
    decision = tree.solve(rule=str(cfg.rule), rng=np.random.default_rng(seed))
    print(format_decision(tree, decision))
    if nfg is not None:
        folder = Path(nfg)
        folder.mkdir(parents=True, exist_ok=True)
        for index, sub in enumerate(decision.subgames):
            name = "_".join((f"{index:02d}", sub.level, *sub.path)) + ".nfg"
            (folder / name).write_text(sub.to_nfg())
        print(f"\nwrote {len(decision.subgames)} .nfg files to {folder}")


def _episode_inputs(cfg: Any):
    """The composed scenario and method as plain mappings, their profile, and the game."""
    from omegaconf import OmegaConf

    from gutlab.registry import registry

    scenario = OmegaConf.to_container(cfg.scenario, resolve=True)
    method = OmegaConf.to_container(cfg.method, resolve=True)
    profile_name = scenario.get("profile")
    if profile_name is None:
        raise GutlabError("the scenario has no 'profile' key",
                          file=_config_file("scenario", _choice("scenario")), key="profile",
                          suggestion="profile: explore or profile: robotarium")
    method_profile = method.get("profile", "explore")
    if method_profile != profile_name:
        raise GutlabError(f"method {_choice('method')!r} is for the {method_profile!r} profile "
                          f"but scenario {_choice('scenario')!r} is {profile_name!r}",
                          file=_config_file("method", _choice("method")), key="profile",
                          suggestion="pick a method of that profile (gutlab list method)")
    run = registry("profile").get(str(profile_name))
    return scenario, method, run, load_tree(cfg)


def _choice(group: str) -> str:
    from hydra.core.hydra_config import HydraConfig

    return str(HydraConfig.get().runtime.choices.get(group))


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
    """Run the job's episodes; in a sweep (``-m``) each job is one episode, seed ``seed``."""
    import numpy as np
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    from gutlab.results import config_hash, write_row

    sweep = HydraConfig.get().mode == RunMode.MULTIRUN
    episodes = 1 if sweep else int(cfg.trials)
    if episodes < 1:
        raise GutlabError(f"trials must be at least 1, got {episodes}", key="trials")
    out = Path(_output_dir())
    names = ["result.json"] if episodes == 1 else [f"result_seed{int(cfg.seed) + i}.json"
                                                   for i in range(episodes)]
    digest = config_hash(cfg)
    if sweep and (out / names[0]).exists():
        if _stored_hash(out / names[0]) == digest:
            print(f"{out}: row exists, skipped")
            return
        print(f"{out}: the stored row was made with another config; running again")
    scenario, method, run, tree = _episode_inputs(cfg)
    seed0 = int(cfg.seed) if cfg.seed is not None else 0
    for trial, name in enumerate(names):
        seed = seed0 + trial
        label = f"{_choice('scenario')} {_choice('method')} seed {seed}"
        start = time.perf_counter()
        row = run(scenario, method, game=tree, rng=np.random.default_rng(seed),
                  progress=None if sweep else _progress(label))
        if sys.stderr.isatty() and not sweep:
            print(file=sys.stderr)
        row = {"experiment": cfg.experiment_name, "scenario": _choice("scenario"),
               "method": _choice("method"), "seed": seed, **row, "config_hash": digest,
               "gutlab_version": __version__,
               "timing": {"wall_seconds": round(time.perf_counter() - start, 3)}}
        write_row(out / name, row)
        summary = ", ".join(f"{k}={row[k]}" for k in ("outcome", "steps") if k in row)
        print(f"{label}: {summary} -> {out / name}")


def _stored_hash(path: Path) -> str | None:
    from gutlab.results import read_row

    try:
        return read_row(path).get("config_hash")
    except (OSError, ValueError, AttributeError):
        return None  # unreadable: run the job again


def _output_dir() -> str:
    from hydra.core.hydra_config import HydraConfig

    return HydraConfig.get().runtime.output_dir


def _render(cfg: Any) -> None:
    import importlib

    import numpy as np

    scenario, method, run, tree = _episode_inputs(cfg)
    module = importlib.import_module(run.__module__)
    draw = getattr(module, "render", None)
    if draw is None:
        raise GutlabError(f"the {scenario['profile']!r} profile cannot render yet")
    out = Path(_output_dir())
    png, gif = out / "episode.png", out / "episode.gif"
    seed = int(cfg.seed) if cfg.seed is not None else 0
    draw(scenario, method, game=tree, rng=np.random.default_rng(seed), png=str(png),
         gif=str(gif), frames=int(cfg.frames))
    print(f"wrote {png} and {gif}")


EXPERIMENTS = ("interaction", "prediction", "robotarium")
"""The paper's three sweeps (conf/experiment/), in the order `gutlab paper` runs them."""


def _paper(args: list[str]) -> None:
    """Run the three experiment sweeps on the local cores, then write every table and figure."""
    import subprocess

    jobs = int(_pop_option(args, "--jobs") or os.cpu_count() or 1)
    results = Path(_pop_option(args, "--results") or "results")
    only = _pop_option(args, "--only")
    chosen = EXPERIMENTS if only is None else tuple(only.split(","))
    for name in chosen:
        if name not in EXPERIMENTS:
            from gutlab.errors import did_you_mean

            raise GutlabError(f"unknown experiment {name!r}", key="--only",
                              suggestion=did_you_mean(name, EXPERIMENTS)
                              or f"one of {', '.join(EXPERIMENTS)}")
    launcher = (["hydra/launcher=joblib", f"hydra.launcher.n_jobs={jobs}"] if jobs > 1
                else [])
    start = time.perf_counter()
    codes = {}
    for index, name in enumerate(chosen, start=1):
        print(f"[{index}/{len(chosen)}] experiment {name} on {jobs} worker(s)", flush=True)
        command = [sys.executable, "-m", "gutlab", "run", "-m", f"experiment={name}",
                   f"hydra.sweep.dir={results}/runs/{name}", *launcher, *args]
        codes[name] = subprocess.run(command).returncode
    failed = [name for name, code in codes.items() if code != 0]
    for name in failed:
        print(f"experiment {name} failed; its finished rows are kept", file=sys.stderr)
    print(f"sweeps done in {time.perf_counter() - start:.1f} s", flush=True)
    trials = _trials(args)
    _write_outputs(results / "runs", results, trials)
    if failed:
        raise GutlabError(f"experiments {', '.join(failed)} did not finish",
                          suggestion="run `gutlab paper` again: finished jobs are skipped")


def _paper_rows(runs: Path):
    """The rows of the paper's sweeps: ``runs/<experiment>/`` for each experiment present."""
    from gutlab.tables import RowSet, load_rows

    rows: list = []
    problems: list = []
    for name in EXPERIMENTS:
        if (runs / name).is_dir():
            found = load_rows(runs / name)
            rows += found.rows
            problems += [f"{name}/{problem}" for problem in found.problems]
    if not rows and not problems:
        problems.append(f"{runs}: no rows of {', '.join(EXPERIMENTS)} yet")
    return RowSet(rows, problems)


def _trials(overrides: Sequence[str]) -> int:
    for item in overrides:
        if item.startswith("trials="):
            return int(item.split("=", 1)[1])
    return 10


def _output_args(args: list[str], command: str) -> tuple[Path, Path, int]:
    """``--runs DIR --out DIR --trials N`` of `gutlab tables` / `gutlab figures`."""
    runs = Path(_pop_option(args, "--runs") or "results/runs")
    out = Path(_pop_option(args, "--out") or "results")
    trials = int(_pop_option(args, "--trials") or 10)
    if args:
        raise GutlabError(f"unexpected arguments {' '.join(args)}",
                          suggestion=f"gutlab {command} [--runs DIR] [--out DIR] [--trials N]")
    return runs, out, trials


def _write_outputs(runs: Path, out: Path, trials: int, *, tables: bool = True,
                   figures: bool = True) -> None:
    """Read the paper's rows once; write the tables and/or figures into ``out``."""
    loaded = _paper_rows(runs)
    if tables:
        from gutlab.tables import build_tables, missing_report, write_tables

        for problem in loaded.problems:
            print(f"warning: {problem}", file=sys.stderr)
        for line in missing_report(loaded.rows, trials):
            print(f"missing: {line}", file=sys.stderr)
        written = write_tables(build_tables(loaded.rows, trials=trials), out)
        print(f"{len(loaded.rows)} rows -> " + ", ".join(str(p) for p in written))
    if figures:
        from gutlab.figures import draw_figures

        written = draw_figures(loaded.rows, out, trials=trials)
        print("figures -> " + ", ".join(str(p) for p in written))


def _validate(cfg: Any) -> None:
    from gutlab.registry import registry

    tree = load_tree(cfg)
    registry("rule").resolve(str(cfg.rule))
    levels = ", ".join(f"{lv.name} ({len(lv.ally.strategies)}x{len(lv.adversary.strategies)})"
                       for lv in tree.levels)
    print(f"ok: game {tree.name!r} from {tree.source}: {levels}")


def _list(args: Sequence[str]) -> None:
    from gutlab.registry import KINDS, REGISTRIES

    kinds = list(args) or list(KINDS)
    for kind in kinds:
        if kind not in REGISTRIES:
            from gutlab.errors import did_you_mean

            raise GutlabError(f"unknown plugin kind {kind!r}",
                              suggestion=did_you_mean(kind, KINDS)
                              or f"kinds: {', '.join(KINDS)}")
    for kind in kinds:
        names = REGISTRIES[kind].names()
        print(f"{kind}:")
        for name in names:
            try:
                about = REGISTRIES[kind].describe(name)
            except GutlabError as error:
                about = f"(not loadable: {error.message})"
            print(f"  {name:<24} {about}")
        if not names:
            print("  (none)")


def run_hydra(command: str, args: Sequence[str], task: Callable[[Any], None],
              extra: Sequence[str] = ()) -> None:
    """Compose the config with Hydra from ``args`` and run ``task`` on it."""
    import hydra

    @hydra.main(version_base="1.3", config_path=str(config_dir()), config_name="config")
    def app(cfg: Any) -> None:
        try:
            task(cfg)
        except GutlabError as error:
            _fail(error)

    flags, overrides = _split_flags(args)
    saved = sys.argv
    sys.argv = [f"gutlab {command}", *flags, *extra, *overrides]
    try:
        app()
    except (ValueError, TypeError) as error:  # Hydra's own argument checks
        _fail(GutlabError(str(error), suggestion="see gutlab --help and Hydra's --help"))
    except SystemExit as stop:
        if stop.code not in (0, None):
            raise SystemExit(EXIT_USAGE) from None
    finally:
        sys.argv = saved


VALUE_FLAGS = frozenset({"--config-dir", "-cd", "--config-path", "-cp", "--config-name", "-cn",
                         "--cfg", "-c", "--package", "-p", "--experimental-rerun"})
"""Hydra flags that take the next argument as their value."""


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


def _pop_option(args: list[str], flag: str) -> str | None:
    for index, arg in enumerate(args):
        if arg == flag:
            if index + 1 >= len(args):
                raise GutlabError(f"{flag} needs a value", suggestion=f"{flag} DIR")
            value = args[index + 1]
            del args[index:index + 2]
            return value
        if arg.startswith(flag + "="):
            del args[index]
            return arg.split("=", 1)[1]
    return None


def main(argv: Sequence[str] | None = None) -> None:
    """Entry point of the ``gutlab`` console script."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help", "help"):
        print(USAGE)
        return
    if args[0] == "--version":
        print(f"gutlab {__version__}")
        return
    command, rest = args[0], args[1:]
    try:
        if command == "list":
            _list(rest)
        elif command == "solve":
            nfg = _pop_option(rest, "--nfg")
            run_hydra("solve", rest, lambda cfg: _solve(cfg, nfg), QUIET)
        elif command == "run":
            run_hydra("run", rest, _run)
        elif command == "render":
            run_hydra("render", rest, _render)
        elif command == "paper":
            _paper(rest)
        elif command == "tables":
            _write_outputs(*_output_args(rest, "tables"), figures=False)
        elif command == "figures":
            _write_outputs(*_output_args(rest, "figures"), tables=False)
        elif command == "validate":
            run_hydra("validate", rest, _validate, QUIET)
        else:
            from gutlab.errors import did_you_mean

            raise GutlabError(f"unknown command {command!r}",
                              suggestion=did_you_mean(command, COMMANDS)
                              or "run gutlab --help")
    except GutlabError as error:
        _fail(error)


if __name__ == "__main__":
    main()
