"""One job's inputs, checked once: what ``gutlab run`` runs, ``gutlab validate`` checks and a
sweep checks for every configuration before its first job starts (one code path for all).

A job is the composed config (game, scenario, method, seed, trials, rule, solver). Checking
it means: every top-level key known, seed and trials integers in range, the scenario's domain
(its ``profile`` key) registered, the method made for that domain, the game loaded (every
formula compiled, every limit checked), the rule registered, and the domain's own check of
the scenario and method mappings, all without running an episode.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import sys
import threading
import time
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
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
    digests: dict[int, str] = field(default_factory=dict)  # seed -> row config hash, if known


_CHECKED_JOBS: dict[tuple[str, ...], Job] = {}
"""Jobs a sweep checked and runs in this process (with Hydra's local launcher the sweeper runs
the very config it composed), by :func:`sweep_job_key`: such a job needs no second check."""


def sweep_job_key(hydra_node: Any) -> tuple[str, ...]:
    """What tells one sweep job from every other: its sweep folder, its row folder (the
    sweeper refuses two jobs sharing one) and the overrides it was composed from."""
    return (str(hydra_node.sweep.dir), str(hydra_node.sweep.subdir),
            *(str(item) for item in hydra_node.overrides.task))


def remember_checked(cfg: Any, job: Job) -> None:
    """Keep the job a sweep checked for the composed ``cfg`` until it runs in this process."""
    _CHECKED_JOBS[sweep_job_key(cfg.hydra)] = job


def checked_job(hydra_node: Any) -> Job | None:
    """The job :func:`remember_checked` kept for the running sweep job (once), else None."""
    return _CHECKED_JOBS.pop(sweep_job_key(hydra_node), None)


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


def composed_file(cfg: Any, group: str, choice: str) -> str | None:
    """The file Hydra composed ``group/choice.yaml`` from, to read as a file: the first config
    source holding it, in Hydra's search order, when it is a folder and no other kind of
    source (a package, structured configs; Hydra's own package aside) comes before it. None
    when one does (only Hydra can tell whether it holds the file) or no folder holds it.
    Unlike :func:`source_file`, never a guess."""
    if "hydra" in cfg:
        sources = cfg.hydra.runtime.config_sources
    else:
        node = _hydra_config()
        sources = node.runtime.config_sources if node is not None else []
    for source in sources:
        if source.schema == "file":
            path = Path(str(source.path)) / group / f"{choice}.yaml"
            if path.is_file():
                return str(path)
        elif not (source.schema == "pkg" and source.provider == "hydra"):
            return None
    return None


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
    _check_game_picks(cfg, composed_file(cfg, "scenario", choices.get("scenario", "")),
                      composed_file(cfg, "method", choices.get("method", "")))
    # (after the domain check: another domain's method is the clearer error)
    try:
        world = domain(str(profile_name))
    except GutlabError as error:
        raise ConfigError(error.message, file=scenario_file, key="profile",
                          suggestion=error.suggestion) from None
    tree = load_tree(cfg)
    world.check(scenario, method, game=tree, scenario_file=scenario_file,
                method_file=method_file)
    return Job(scenario, method, world, tree, seed, trials, choices)


def _check_game_picks(cfg: Any, scenario_file: str | None, method_file: str | None) -> None:
    """A scenario and a method that pick different games leave the choice to the command
    line: Hydra would let the method's pick win without a word. (A file only Hydra can
    locate, see :func:`composed_file`, is not read.)"""
    from gutlab.config_guard import game_pick

    if scenario_file is None or method_file is None:
        return
    scenario_pick, method_pick = game_pick(scenario_file), game_pick(method_file)
    if scenario_pick is None or method_pick is None or scenario_pick == method_pick:
        return
    node = cfg.hydra if "hydra" in cfg else _hydra_config()
    task = [str(item) for item in (node.overrides.task if node is not None else [])]
    if any(item.split("=", 1)[0].lstrip("+") == "game" for item in task):
        return
    raise ConfigError(f"the scenario picks game {scenario_pick!r} ({scenario_file}) and the "
                      f"method picks {method_pick!r}", file=method_file, key="defaults",
                      suggestion=f"say which on the command line: game={method_pick} or "
                      f"game={scenario_pick}")


def _hydra_config() -> Any:
    from hydra.core.hydra_config import HydraConfig

    try:
        return HydraConfig.get()
    except ValueError:
        return None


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


def check_job(config: Any) -> Job:
    """A sweep's check of one composed job config (with its ``hydra`` node)."""
    return prepare_job(config)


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
                 stream: Any = None, interval: float = 0.5, since_ns: int | None = None) -> None:
        self.name = name
        self.folders = list(folders)
        self.stream = stream if stream is not None else sys.stderr
        self.interval = interval
        self.began_ns = time.time_ns() if since_ns is None else since_ns
        self.since = self.began_ns - CLOCK_SLACK_NS
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._bar = None

    def __enter__(self) -> SweepProgress:
        self.start = time.perf_counter() - max(time.time_ns() - self.began_ns, 0) / 1e9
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


class SweepQueue:
    """The sweeps of one ``gutlab paper --jobs N`` (N > 1) on one pool of N worker processes.

    Each sweep still composes and checks every job before any of its jobs runs; it then hands
    its jobs to the pool and returns, and the next sweep is composed and checked while they
    run. So the workers wait neither for each sweep's serial composition nor at the end of
    each sweep but the last. :meth:`drain` waits for every job under one progress line and
    runs each sweep's ``finish`` (its rows' notes, its failures), in order.
    """

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.since_ns = time.time_ns()
        self.sweeps: list[tuple[str, list[Path], Any]] = []
        self.futures: list[Any] = []
        self._executor: Any = None

    def executor(self) -> Any:
        """The pool, started at the first call: loky's process pool (as Hydra's joblib
        launcher uses, through joblib), workers limited to their share of BLAS threads as
        joblib limits them. The workers start with SIGINT ignored: a Ctrl-C, which a terminal
        sends to every process of its group, would print a traceback in a worker still
        importing; this process stops them itself (:meth:`abort`)."""
        if self._executor is None:
            from joblib import cpu_count
            from joblib.externals.loky import ProcessPoolExecutor

            threads = str(max(cpu_count() // self.workers, 1))
            env = {name: os.environ.get(name, threads) for name in WORKER_THREAD_VARIABLES}
            env.setdefault("ENABLE_IPC", os.environ.get("ENABLE_IPC", "1"))  # (TBB's, as joblib)
            executor = ProcessPoolExecutor(max_workers=self.workers, env=env)
            with _ctrl_c_ignored():
                executor.submit(int)  # (loky starts every worker at the first submit)
            self._executor = executor
        return self._executor

    def abort(self) -> None:
        """Stop at once: the workers are killed, no handed-over job finishes (its rows are
        written whole or not at all; its folder locks go with its process)."""
        if self._executor is not None:
            # killed here, not by loky's shutdown(kill_workers=True): its manager thread may
            # not get to them before this process exits (an orphan would run on), and it
            # reports the futures cancelled under it as a traceback
            for process in list(getattr(self._executor, "_processes", {}).values()):
                with contextlib.suppress(OSError, AttributeError, TypeError):
                    os.kill(process.pid, signal.SIGKILL)
            self._executor = None
        self.sweeps, self.futures = [], []

    def warm(self, task: Any) -> None:
        """Start the workers now, each running ``task`` (its imports) while this process
        composes the first sweep; once per queue."""
        if self._executor is None:
            executor = self.executor()
            for _ in range(self.workers):
                executor.submit(task)

    def hand_over(self, name: str, folders: Sequence[Path], futures: Sequence[Any],
                  finish: Any) -> None:
        """A sweep whose jobs were submitted (their ``futures``): ``finish()`` is called once
        they are done."""
        self.sweeps.append((name, list(folders), finish))
        self.futures.extend(futures)

    def failed(self) -> bool:
        """Whether a job handed over has already failed (``gutlab paper`` then starts no
        further sweep)."""
        for future in self.futures:
            if future.done() and (future.exception() is not None or getattr(
                    getattr(future.result(), "status", None), "name", None) == "FAILED"):
                return True
        return False

    def drain(self) -> BaseException | None:
        """Wait for every handed-over job; each sweep's ``finish`` in order. The first error
        is returned (None: every job succeeded), once all jobs are done."""
        first: BaseException | None = None
        try:
            if self.sweeps:
                folders = [folder for _, owned, _ in self.sweeps for folder in owned]
                names = ", ".join(name for name, _, _ in self.sweeps)
                with SweepProgress(names, folders, since_ns=self.since_ns):
                    for _, _, finish in self.sweeps:
                        try:
                            finish()
                        except BaseException as error:  # noqa: BLE001 - every job waited
                            if first is None:
                                first = error
                            if isinstance(error, KeyboardInterrupt):
                                raise
        except KeyboardInterrupt:
            self.abort()
            raise
        finally:
            self.sweeps, self.futures = [], []
            if self._executor is not None:
                self._executor.shutdown(wait=True)
                self._executor = None
        return first


@contextlib.contextmanager
def _ctrl_c_ignored() -> Iterator[None]:
    """SIGINT ignored in this block, and so in the processes it starts (an ignored signal
    stays ignored through exec). Only in the main thread, the one where Python lets a handler
    be set; a Ctrl-C within the block (a few ms) is lost."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        if previous is not None:  # (None: a handler set outside Python, not restorable)
            signal.signal(signal.SIGINT, previous)


WORKER_THREAD_VARIABLES = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                           "BLIS_NUM_THREADS", "VECLIB_MAXIMUM_THREADS", "NUMBA_NUM_THREADS",
                           "NUMEXPR_NUM_THREADS")
"""The thread-count variables joblib sets in its workers: their share of the cores
(``joblib.cpu_count()``, which respects CPU limits) unless this process sets them."""
WORKER_SWEEP: dict[str, Any] = {}
"""In a queue's worker: the running sweep's token and the objects its jobs share (Hydra's
context, the task, Hydra's singletons), unpickled once. Kept here, not in the sweeper's
module: Hydra's plugin scan executes that module again, and its globals with it."""
_SWEEP_QUEUE: list[SweepQueue] = []
"""The queue of the running ``gutlab paper`` (:func:`queued_sweeps`), if any."""


@contextlib.contextmanager
def queued_sweeps(workers: int) -> Iterator[SweepQueue]:
    """Sweeps in this block on ``workers`` > 1 joblib workers share one pool and overlap
    (:class:`SweepQueue`). Leaving waits for all their jobs; without another error, the first
    job's error is raised then."""
    queue = SweepQueue(workers)
    _SWEEP_QUEUE.append(queue)
    failed = True
    try:
        yield queue
        failed = False
    except KeyboardInterrupt:
        queue.abort()  # (as joblib does: no job of a stopped `gutlab paper` goes on)
        raise
    finally:
        _SWEEP_QUEUE.remove(queue)
        error = queue.drain()
        if error is not None and not failed:
            raise error


_FROZEN: list[bool] = []
"""Whether :func:`freeze_once` has run in this process."""


def freeze_once() -> None:
    """Once per process, after a sweep's first checks: collect, then freeze what is alive
    (modules, Hydra's state, the domains) out of the garbage collector's later passes
    (``gc.freeze``). A full pass over it took about 80 ms, ten times a `gutlab paper`."""
    import gc

    if not _FROZEN:
        _FROZEN.append(True)
        gc.collect()
        gc.freeze()


def sweep_queue() -> SweepQueue | None:
    """The running ``gutlab paper``'s :class:`SweepQueue`, if it overlaps its sweeps."""
    return _SWEEP_QUEUE[-1] if _SWEEP_QUEUE else None


def verbose() -> bool:
    """``-v``: Hydra's job listing and one line per episode (set by the CLI for its jobs)."""
    return os.environ.get("GUTLAB_VERBOSE") == "1"



# -- sweep jobs: which rows a job writes, which it keeps -------------------------------------


PLAN_KEY = "GUTLAB_SWEEP_ROWS"
"""The ``hydra.job.env_set`` entry in which gutlab's sweeper hands a job its rows: the seeds of
one configuration and each seed's row folder, ``seed@subdir:seed@subdir`` (one composition
and one check serve them all; a job without it writes its own seed's row in its folder)."""
MAX_SEEDS_PER_JOB = 5
"""Most seeds (episodes) one sweep job runs: a configuration's seeds share the job's
composition and checks, while the launcher still gets enough jobs to balance its workers (the
paper's presets have 10 seeds per configuration, so 2 jobs each)."""


def plan_text(rows: Sequence[tuple[Any, str]]) -> str:
    """A job's rows as the :data:`PLAN_KEY` value (seeds and subdirs are plain names)."""
    return ":".join(f"{seed}@{subdir}" for seed, subdir in rows)


def planned_rows(text: str | None, sweep_dir: Path) -> list[tuple[int, Path]] | None:
    """The (seed, row folder) pairs of a :data:`PLAN_KEY` value, or None when there is none."""
    if not text:
        return None
    rows = []
    for item in text.split(":"):
        seed, _, subdir = item.partition("@")
        if not seed.isdigit() or not subdir or ".." in Path(subdir).parts \
                or Path(subdir).is_absolute():
            raise GutlabError(f"a sweep job's {PLAN_KEY} entry {item[:60]!r} is not seed@folder",
                              suggestion="let gutlab's sweeper set it")
        rows.append((int(seed), sweep_dir / subdir))
    return rows


def row_hash(cfg: Any, seed: int) -> str:
    """The config hash of ``cfg``'s episode with ``seed`` (what that row stores): the composed
    config without its ``hydra`` node and with only the seed replaced, so that one
    composition serves every seed of a configuration."""
    return row_hashes(cfg, [seed])[0]


SEED_DEPENDENT = re.compile(r"seed|hydra|now")
"""What an interpolation's text may name for it to resolve alike for every seed and with or
without the ``hydra`` node (:func:`row_hashes`): neither the seed, the hydra node nor the
clock (a command-line ``+scenario.x=${seed}`` would name it)."""


def row_hashes(cfg: Any, seeds: Sequence[int]) -> list[str]:
    """:func:`row_hash` of each seed. The config without its ``hydra`` node is resolved once
    when no interpolation in it depends on the seed (:data:`SEED_DEPENDENT`), else copied
    once and resolved per seed (a copy without ``hydra`` costs three resolutions)."""
    from omegaconf import OmegaConf

    from gutlab.results import NOT_HASHED, config_hash

    keys = [key for key in cfg if key != "hydra"]
    plain = _resolved_alike(cfg, [key for key in keys if key not in NOT_HASHED])
    if plain is not None:  # (config_hash leaves out what was not resolved)
        return [config_hash({**plain, "seed": seed}) for seed in seeds]
    task = OmegaConf.masked_copy(cfg, keys)
    digests = []
    for seed in seeds:
        task.seed = seed
        digests.append(config_hash(task))
    return digests


def _resolved_alike(cfg: Any, keys: Sequence[str]) -> dict[str, Any] | None:
    """``cfg``'s ``keys`` resolved (what a copy of them resolves to), or None when an
    interpolation among them depends on the seed, the hydra node or the clock."""
    from omegaconf import OmegaConf

    plain: dict[str, Any] = {}
    for key in keys:
        node = cfg._get_node(key)
        if node._is_missing():
            return None
        if not OmegaConf.is_config(node) or node._is_none() or node._is_interpolation():
            raw = node._value()
            if isinstance(raw, str) and "${" in raw and SEED_DEPENDENT.search(raw):
                return None
            plain[key] = cfg[key]
            if OmegaConf.is_config(plain[key]):  # an interpolation naming a mapping
                return None
            continue
        value = OmegaConf.to_container(node, resolve=False)
        interpolations = list(_interpolations(value))
        if any(SEED_DEPENDENT.search(text) for text in interpolations):
            return None
        plain[key] = OmegaConf.to_container(node, resolve=True) if interpolations else value
    return plain


def _interpolations(value: Any) -> Any:
    """The strings holding ``${`` anywhere in a plain container (keys included)."""
    todo = [value]
    while todo:
        item = todo.pop()
        if isinstance(item, dict):
            todo.extend(item.keys())
            todo.extend(item.values())
        elif isinstance(item, list):
            todo.extend(item)
        elif isinstance(item, str) and "${" in item:
            yield item


def mark_reused(folder: Path) -> None:
    """Say that this sweep kept the folder's stored row (its progress counts the job done; see
    :class:`SweepProgress`): touch the empty marker file, never the row."""
    try:
        handle = os.open(folder / REUSED_MARK, os.O_WRONLY | os.O_CREAT | os.O_NOFOLLOW, 0o666)
        os.close(handle)
        os.utime(folder / REUSED_MARK, follow_symlinks=False)
    except OSError:
        pass  # a folder we may not mark still has its row: only the progress line is affected


def skip_reason(path: Path, digest: str, *, report: bool = True) -> str | None:
    """Why a sweep job need not run (its row exists, complete, same config), else None."""
    from gutlab.results import read_row, row_problem

    if not _small_file(path):
        return None  # no row, or not one this job wrote: running it again replaces it
    try:
        row = read_row(path)
    except (OSError, ValueError):
        return None  # unreadable: run the job again
    if not isinstance(row, dict):
        return None
    if row.get("config_hash") != digest:
        if report and verbose():
            print(f"{path.parent}: the stored row was made with another config; running again")
        return None
    problem = row_problem(row)
    if problem is not None:
        if report and verbose():
            print(f"{path.parent}: the stored row is not usable ({problem})")
        return None
    return "row exists"


def stored_seconds(path: Path) -> float | None:
    """The episode wall time a stored row records (to hand the longest jobs out first)."""
    from gutlab.results import read_row

    try:
        seconds = read_row(path).get("timing", {}).get("wall_seconds")
    except (OSError, ValueError, AttributeError):
        return None
    return float(seconds) if isinstance(seconds, int | float) and seconds >= 0 else None


class JobLock:
    """A lock per job folder, so two sweeps on one results folder never run a job twice.

    An advisory ``flock`` on ``.lock`` in the job's folder: the system releases it when its
    process ends however it ends, so a dead process's lock is never stale. The file holds
    ``host pid`` of the last holder, for the message; it is left in place (removing it would
    let a waiting process lock a file nobody else sees).
    """

    NAME = ".lock"

    def __init__(self, folder: Path) -> None:
        self.path = folder / self.NAME
        self.handle: int | None = None

    def acquire(self) -> str | None:
        """Take the lock; return a description of its holder if another process has it."""
        import fcntl
        import socket
        import stat

        self.path.parent.mkdir(parents=True, exist_ok=True)
        try:  # never through a link: a planted .lock symlink must not truncate its target
            handle = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o666)
        except OSError:
            return "an unusable .lock (a link or no permission)"
        if not stat.S_ISREG(os.fstat(handle).st_mode):
            os.close(handle)
            return "an unusable .lock (not a regular file)"
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            holder = os.read(handle, 200).decode("utf-8", "replace").split()
            os.close(handle)
            return (f"pid {holder[1]} on {holder[0]}" if len(holder) == 2
                    else "another process")
        os.ftruncate(handle, 0)
        os.write(handle, f"{socket.gethostname()} {os.getpid()}".encode())
        self.handle = handle
        return None

    def release(self) -> None:
        if self.handle is not None:
            os.close(self.handle)  # closing the descriptor releases the flock
            self.handle = None


INPUTS_MARK = ".inputs"
"""The file in a row's folder that names the inputs its row was checked against: a digest of
the config files, the versions and the job's overrides, then the row's config hash. A rerun
whose inputs are unchanged keeps the row without composing its configuration again."""


def inputs_digest(sources: Sequence[str], *versions: str) -> str:
    """A digest of every config file under the file ``sources`` and of ``versions``: what a
    composition reads besides its overrides (config files are data: no interpolation reads
    the machine, see :mod:`gutlab.config_guard`)."""
    import hashlib

    digest = hashlib.sha256("\0".join(versions).encode())
    for source in sources:
        root = Path(source)
        files = sorted(p for p in root.rglob("*") if p.suffix in (".yaml", ".yml")
                       and p.is_file()) if root.is_dir() else []
        digest.update(f"\0{root.resolve()}".encode())
        for path in files:
            digest.update(f"\0{path.relative_to(root)}\0".encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


def row_inputs(inputs: str, overrides: Sequence[str], seed: int) -> str:
    """The inputs of one row: the config files' digest, the job's own overrides, the seed."""
    import hashlib
    import json

    text = json.dumps([inputs, sorted(overrides), seed])
    return hashlib.sha256(text.encode()).hexdigest()[:32]


def kept_by_inputs(folder: Path, inputs: str) -> bool:
    """Whether ``folder``'s row was checked against these very inputs and is still usable."""
    from gutlab.results import read_row, row_problem

    note, path = folder / INPUTS_MARK, folder / "result.json"
    if not (_small_file(note) and _small_file(path)):
        return False
    try:
        stored = note.read_text(encoding="utf-8").split()
        if len(stored) != 2 or stored[0] != inputs:
            return False
        row = read_row(path)
    except (OSError, ValueError):
        return False
    return (isinstance(row, dict) and row.get("config_hash") == stored[1]
            and row_problem(row) is None)


def _small_file(path: Path) -> bool:
    """A regular file of at most a row's size (never a link, a FIFO or a device: no hang)."""
    import stat

    try:
        info = path.lstat()
    except OSError:
        return False
    return stat.S_ISREG(info.st_mode) and info.st_size <= 1 << 20


def note_inputs(folder: Path, inputs: str, digest: str) -> None:
    """Record that ``folder``'s row (config hash ``digest``) was checked against ``inputs``."""
    from gutlab.results import write_atomic

    try:
        write_atomic(folder / INPUTS_MARK, f"{inputs} {digest}\n".encode())
    except OSError:
        pass  # without the note a rerun composes the configuration again: only slower
