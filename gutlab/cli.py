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

USAGE = """usage: gutlab <command> [options] [overrides]

commands:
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
COMMANDS = ("solve", "run", "render", "validate", "list")


def config_dir() -> Path:
    """The built-in config root (``conf/`` beside the package in a source checkout)."""
    here = Path(__file__).resolve().parent
    for candidate in (here.parent / "conf", here / "conf"):
        if (candidate / "config.yaml").is_file():
            return candidate
    raise GutlabError(f"cannot find gutlab's conf/ directory next to {here}",
                      suggestion="install gutlab from a source checkout: pip install -e .")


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
        share = int(100 * step / max(total, 1))
        if interactive:
            print(f"\r{label}: step {step}/{total}", end="", file=sys.stderr, flush=True)
        elif share // 25 > last[0]:
            last[0] = share // 25
            print(f"{label}: step {step}/{total}", file=sys.stderr, flush=True)

    return report


def _run(cfg: Any) -> None:
    import numpy as np

    from gutlab.results import config_hash, write_row

    scenario, method, run, tree = _episode_inputs(cfg)
    trials = int(cfg.trials)
    if trials < 1:
        raise GutlabError(f"trials must be at least 1, got {trials}", key="trials")
    seed0 = int(cfg.seed) if cfg.seed is not None else 0
    digest = config_hash(cfg)
    out = Path(_output_dir())
    for trial in range(trials):
        seed = seed0 + trial
        label = f"{_choice('scenario')} {_choice('method')} seed {seed}"
        start = time.perf_counter()
        row = run(scenario, method, game=tree, rng=np.random.default_rng(seed),
                  progress=_progress(label))
        if sys.stderr.isatty():
            print(file=sys.stderr)
        row = {"scenario": _choice("scenario"), "method": _choice("method"), "seed": seed,
               **row, "config_hash": digest, "gutlab_version": __version__,
               "timing": {"wall_seconds": round(time.perf_counter() - start, 3)}}
        name = "result.json" if trials == 1 else f"result_seed{seed}.json"
        write_row(out / name, row)
        summary = ", ".join(f"{k}={row[k]}" for k in ("outcome", "steps") if k in row)
        print(f"{label}: {summary} -> {out / name}")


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
