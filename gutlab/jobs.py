"""One job's inputs, checked once: what ``gutlab run`` runs, ``gutlab validate`` checks and a
sweep checks for every configuration before its first job starts (one code path for all).

A job is the composed config (game, scenario, method, seed, trials, rule, solver). Checking
it means: every top-level key known, seed and trials integers in range, the scenario's domain
(its ``profile`` key) registered, the method made for that domain, the game loaded (every
formula compiled, every limit checked), the rule registered, and the domain's own check of
the scenario and method mappings, all without running an episode.
"""

from __future__ import annotations

import os
import re
import sys
import threading
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gutlab.errors import ConfigError, GutlabError, did_you_mean

ROOT_KEYS = ("game", "scenario", "method", "experiment", "seed", "trials", "rule", "solver",
             "frames", "experiment_name")
"""The keys of the root config; any other (``+no_such_key=1``) is an error."""
MAX_TRIALS = 100_000
"""Most episodes one job or sweep preset may ask for; the paper runs 10 per configuration."""
MAX_SEED = 2**63 - 1
"""Largest seed (numpy accepts any non-negative integer; this keeps seeds printable)."""
MAX_FRAMES = 200
"""Most frames ``gutlab render`` draws in one PNG grid."""


def check_count(value: Any, key: str, *, limit: int = MAX_TRIALS, minimum: int = 1) -> int:
    """An integer in ``[minimum, limit]``: not a float, a bool or a string."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"expected an integer, got {_shown(value)}", key=key,
                          suggestion=f"for example {key}={minimum}")
    if not minimum <= value <= limit:
        allowed = (f"between {minimum} and 2**63 - 1" if limit >= MAX_SEED
                   else f"between {minimum} and {limit}")
        raise ConfigError(f"must be {allowed}, got {value}", key=key,
                          suggestion=f"for example {key}={minimum}")
    return value


def check_seed(value: Any) -> int:
    """A seed is a non-negative integer (``seed=1.5``, ``seed=-1``, ``seed=abc`` are errors)."""
    return check_count(value, "seed", limit=MAX_SEED, minimum=0)


def _shown(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


@dataclass
class Job:
    """A checked job: the mappings the domain runs, the domain, the game, seeds."""

    scenario: dict[str, Any]
    method: dict[str, Any]
    domain: Any           # the scenario's gutlab.domain.Domain
    tree: Any
    seed: int
    trials: int
    choices: Mapping[str, str]


def choices_of(cfg: Any) -> Mapping[str, str]:
    """The group choices of a job (``scenario`` -> ``explore_25v25``), wherever it is composed."""
    if "hydra" in cfg:
        choices = cfg.hydra.runtime.choices
    else:
        from hydra.core.hydra_config import HydraConfig

        choices = HydraConfig.get().runtime.choices
    return {str(k): None if v is None else str(v) for k, v in choices.items()}


def config_sources_of(cfg: Any) -> list[str]:
    if "hydra" in cfg:
        sources = cfg.hydra.runtime.config_sources
    else:
        try:
            from hydra.core.hydra_config import HydraConfig

            sources = HydraConfig.get().runtime.config_sources
        except ValueError:
            return []
    return [str(s.path) for s in sources if s.path and s.schema == "file"]


def source_file(cfg: Any, group: str, choice: str) -> str:
    """Where Hydra found ``group/choice.yaml``, for error messages."""
    for folder in config_sources_of(cfg):
        path = Path(folder) / group / f"{choice}.yaml"
        if path.is_file():
            return str(path)
    return f"{group}/{choice}.yaml"


def check_root(cfg: Any) -> tuple[int, int]:
    """The root keys every command reads: known keys, one choice per group, integer seed,
    trials and frames, registered rule and solver. Returns ``(seed, trials)``."""
    choices = choices_of(cfg)
    for key in cfg:
        if key not in ROOT_KEYS and key != "hydra":
            raise ConfigError("unknown key", key=str(key),
                              suggestion=did_you_mean(str(key), ROOT_KEYS)
                              or f"the root keys are {', '.join(ROOT_KEYS)}")
    for group in ("game", "scenario", "method", "experiment"):
        choice = choices.get(group)
        if (choice is None and group != "experiment") or (choice is not None
                                                          and not NAME.match(choice)):
            raise ConfigError(f"pick one {group} by name", key=group,
                              suggestion=f"{group}=NAME; sweep several with -m {group}=a,b")
    name = _resolved(cfg, "experiment_name")
    if name is not None and not isinstance(name, str):
        raise ConfigError(f"expected a name, got {_shown(name)}", key="experiment_name",
                          suggestion="it is set by the experiment preset")
    seed = check_seed(_resolved(cfg, "seed"))
    trials = check_count(_resolved(cfg, "trials"), "trials")
    check_count(_resolved(cfg, "frames"), "frames", limit=MAX_FRAMES)
    if seed + trials - 1 > MAX_SEED:
        raise ConfigError("seed + trials goes past the largest seed", key="trials")
    _plugin("rule", _resolved(cfg, "rule"))
    _plugin("solver", _resolved(cfg, "solver"))
    return seed, trials


NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]*\Z")
"""A group choice: one file name (``explore_25v25``), not a list or a path."""


def prepare_job(cfg: Any) -> Job:
    """Check a composed job config (see the module docstring) and return its inputs."""
    from gutlab.domain import domain

    choices = choices_of(cfg)
    seed, trials = check_root(cfg)
    scenario = _container(cfg, "scenario")
    method = _container(cfg, "method")
    scenario_file = source_file(cfg, "scenario", choices.get("scenario", "scenario"))
    method_file = source_file(cfg, "method", choices.get("method", "method"))
    profile_name = scenario.get("profile")
    if profile_name is None:
        raise ConfigError("the scenario has no 'profile' key", file=scenario_file,
                          key="profile", suggestion="profile: explore or profile: robotarium")
    method_profile = method.get("profile", "explore")
    if method_profile not in (profile_name, "any"):
        raise ConfigError(f"method {choices.get('method')!r} is for the {method_profile!r} "
                          f"domain but scenario {choices.get('scenario')!r} is "
                          f"{profile_name!r}", file=method_file, key="profile",
                          suggestion="pick a method of that domain (gutlab list method)")
    try:
        world = domain(str(profile_name))
    except GutlabError as error:
        raise ConfigError(error.message, file=scenario_file, key="profile",
                          suggestion=error.suggestion) from None
    tree = load_tree(cfg)
    world.check(scenario, method, game=tree, scenario_file=scenario_file,
                method_file=method_file)
    return Job(scenario, method, world, tree, seed, trials, choices)


def _plugin(kind: str, name: Any) -> None:
    from gutlab.registry import registry

    try:
        registry(kind).resolve(str(name))
    except ConfigError:
        raise
    except Exception as error:  # noqa: BLE001 - the registry's PluginError, with its key
        raise ConfigError(getattr(error, "message", str(error)), key=kind,
                          suggestion=getattr(error, "suggestion", None)) from None


def load_tree(cfg: Any) -> Any:
    """The composed config's game, loaded and checked (``gutlab solve`` needs no more)."""
    from omegaconf import OmegaConf

    from gutlab.tree import load_game

    source = source_file(cfg, "game", choices_of(cfg).get("game", "game"))
    try:
        game = OmegaConf.to_container(cfg.game, resolve=True)
    except Exception as error:  # noqa: BLE001 - OmegaConf's resolution errors, one line
        raise ConfigError(_omegaconf_problem(error), file=source, key="game") from None
    return load_game(game, source=source, solver=str(_resolved(cfg, "solver")))


def check_job(config: Any) -> None:
    """A sweep's check of one composed job config (with its ``hydra`` node)."""
    prepare_job(config)


def _resolved(cfg: Any, key: str) -> Any:
    try:
        return cfg[key]
    except Exception as error:  # noqa: BLE001 - interpolation errors, one line
        raise ConfigError(_omegaconf_problem(error), key=key) from None


def _container(cfg: Any, key: str) -> dict[str, Any]:
    from omegaconf import OmegaConf

    try:
        value = OmegaConf.to_container(cfg[key], resolve=True)
    except Exception as error:  # noqa: BLE001 - interpolation errors, one line
        raise ConfigError(_omegaconf_problem(error), key=key) from None
    if not isinstance(value, dict):
        raise ConfigError(f"expected a mapping, got {_shown(value)}", key=key)
    return value


def _omegaconf_problem(error: BaseException) -> str:
    text = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
    return text[:200]


# -- progress -------------------------------------------------------------------------------


PLAIN_EVERY = 10.0
"""Seconds between plain progress lines when stderr is not a terminal (CI logs, Slurm)."""


CLOCK_SLACK_NS = 50_000_000
"""How far a file's modification time may lag the clock read at the start of a sweep (file
systems stamp with a coarse clock); a row older than that belongs to an earlier sweep."""


REUSED_MARK = ".reused"
"""The file a sweep job touches in its folder when it keeps the stored row instead of running."""


def _changed_since(path: Path, since_ns: int) -> bool:
    try:
        return path.stat().st_mtime_ns >= since_ns
    except OSError:
        return False


class SweepProgress:
    """One progress bar per sweep: rows done / total, elapsed, ETA; reused rows counted apart.

    It watches the jobs' row files, so it works whatever runs the jobs (local cores,
    Slurm, Ray). A job is done when its row was written during this sweep, or when it kept its
    stored row, which it marks by touching :data:`REUSED_MARK` in its folder (``gutlab run``):
    a stale row of an earlier configuration, which the sweep replaces, is not counted as done
    before it is. On a terminal it is a tqdm bar; elsewhere a plain line every
    :data:`PLAIN_EVERY` seconds and one at the end.
    """

    def __init__(self, name: str, folders: Sequence[Path], *,
                 stream: Any = None, interval: float = 0.5) -> None:
        self.name = name
        self.folders = list(folders)
        self.stream = stream if stream is not None else sys.stderr
        self.interval = interval
        self.since = time.time_ns() - CLOCK_SLACK_NS
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._bar = None

    def __enter__(self) -> SweepProgress:
        self.start = time.perf_counter()
        interactive = hasattr(self.stream, "isatty") and self.stream.isatty()
        if interactive:
            from tqdm import tqdm

            self._bar = tqdm(total=len(self.folders), desc=self.name, unit="job",
                             file=self.stream, dynamic_ncols=True)
        self._thread = threading.Thread(target=self._watch, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        self._update(final=True)
        if self._bar is not None:
            self._bar.close()

    def counts(self) -> tuple[int, int]:
        """(jobs done in this sweep, of which rows reused)."""
        done = reused = 0
        for folder in self.folders:
            kept = _changed_since(folder / REUSED_MARK, self.since)
            reused += kept
            done += kept or _changed_since(folder / "result.json", self.since)
        return done, reused

    def done(self) -> int:
        return self.counts()[0]

    def line(self) -> str:
        (done, reused), total = self.counts(), len(self.folders)
        elapsed = time.perf_counter() - self.start
        new = done - reused
        left = total - done
        eta = f", ETA {elapsed / new * left:.0f} s" if new and left else ""
        kept = f" ({reused} already done)" if reused else ""
        return f"{self.name}: {done}/{total} jobs{kept}, {elapsed:.0f} s elapsed{eta}"

    def _watch(self) -> None:
        last_plain = time.perf_counter()
        while not self._stop.wait(self.interval):
            if self._bar is not None:
                self._update()
            elif time.perf_counter() - last_plain >= PLAIN_EVERY:
                last_plain = time.perf_counter()
                self._update()

    def _update(self, final: bool = False) -> None:
        if self._bar is not None:
            self._bar.n = self.done()
            self._bar.refresh()
        else:
            print(self.line(), file=self.stream, flush=True)


def verbose() -> bool:
    """``-v``: Hydra's job listing and one line per episode (set by the CLI for its jobs)."""
    return os.environ.get("GUTLAB_VERBOSE") == "1"

