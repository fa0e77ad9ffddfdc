"""gutlab's Hydra sweeper: experiment presets as data, every job checked before any runs.

An experiment preset (``conf/experiment/<name>.yaml``) is a data file like any other: it names
the sweep's ``axes`` (config keys and their values), its ``trials`` and the ``path`` of each
row's folder below ``results/runs/<name>/``. This sweeper, the root config's default, turns
that into Hydra's sweep: the seeds ``0 .. trials-1`` and the axes in their order; a
command-line value of an axis replaces the preset's. Each seed's row folder is a literal
``hydra.sweep.subdir``.

A job is one configuration and up to ``gutlab.jobs.MAX_SEEDS_PER_JOB`` of its seeds: one
composition and one check serve them all, and each seed keeps its own row folder, row, lock
and resumption (the job reads its rows' plan from ``hydra.job.env_set``, see
``gutlab.jobs.PLAN_KEY``). Before launching, the sweeper composes every job and runs gutlab's
own checks on it, the ones ``gutlab validate`` runs, so a sweep fails before its first job,
not in its hundredth; a job whose rows all exist with its config hash is not launched at all,
and a row whose folder notes the very inputs it was checked against (``.inputs``: the config
files' digest, the versions, the job's overrides) is kept without even composing. Jobs with
stored timings are handed out longest first; on several joblib workers the last chunks run
one seed a job, so that the sweep ends on single episodes. Hydra composes the first job of
each set of group choices; a job differing from it only in values (another seed chunk,
another ``scenario.information``) is derived from it, and a job whose scenario and method were each
composed with the same other overrides takes their nodes from those compositions
(:class:`Compositions`; the jobs with new choices are composed first). The jobs of Hydra's
local and joblib launchers run on the configs already composed (:func:`_run_composed`, Hydra's
``run_job`` without its copies); under ``gutlab paper`` on several workers a sweep hands its
checked jobs to the paper's one pool and returns (:class:`gutlab.jobs.SweepQueue`). While the
jobs run, a progress line counts the rows that appear (any launcher: local cores, Slurm, Ray),
kept rows included.
(No ``from __future__ import annotations`` here: Hydra executes plugin modules without
registering them, and dataclasses then cannot resolve string types.)
"""

import functools
import logging
import os
import re
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper, BasicSweeperConf
from hydra.core.config_store import ConfigStore
from omegaconf import DictConfig, OmegaConf


@dataclass
class GutlabSweeperConf(BasicSweeperConf):
    _target_: str = "hydra_plugins.gutlab_sweeper.gutlab_sweeper.GutlabSweeper"


ConfigStore.instance().store(group="hydra/sweeper", name="gutlab", node=GutlabSweeperConf,
                             provider="gutlab")

SAFE_SEGMENT = re.compile(r"[A-Za-z0-9_.\-]+\Z")
"""A row folder's path segment: a name, never '..' or a separator."""
MAX_SWEEP_JOBS = 20_000
"""Most jobs a preset may sweep (trials x the axes' lengths); the paper's largest has 180."""
AXIS_KEY = re.compile(r"(game|scenario|method|solver)(\.[A-Za-z_][A-Za-z0-9_]*)*\Z")
"""What a preset may sweep: a group choice or a key inside one; never Hydra's settings."""
AXIS_VALUE = re.compile(r"[A-Za-z0-9_.\-]+\Z")
"""An axis value: a name or a number, never Hydra sweep syntax (commas, ranges, quotes)."""


class GutlabSweeper(BasicSweeper):
    """The basic sweeper, fed by the experiment preset, checking each configuration once."""

    def setup(self, *, hydra_context: Any, task_function: Any, config: DictConfig) -> None:
        super().setup(hydra_context=hydra_context, task_function=task_function, config=config)
        from gutlab.errors import ConfigError
        from gutlab.jobs import check_count

        experiment = config.get("experiment")
        self.path: list[str] | None = None
        try:
            trials = check_count(config.trials, "trials")
            preset = _preset(experiment, trials) if experiment is not None else None
        except ConfigError as error:
            from gutlab.jobs import choices_of, source_file

            if experiment is not None and error.key and error.key.startswith("experiment"):
                error.file = error.file or source_file(
                    config, "experiment", choices_of(config).get("experiment") or "experiment")
            raise
        self.sweep_dir = str(config.hydra.sweep.dir)  # after the preset's name is checked
        if preset is None:
            return
        params: dict[str, str] = {"seed": f"range(0,{trials})"}
        for key, values in preset["axes"].items():
            params[key] = ",".join(str(v) for v in values)
        params.update(self.params or {})
        self.params = params
        self.path = preset["path"]

    def sweep(self, arguments: list[str]) -> Any:
        """Hydra's basic sweep in jobs of one configuration's seeds, each composed and checked
        before any runs; the jobs whose rows all exist are not launched; a progress line."""
        from hydra.core.override_parser.overrides_parser import OverridesParser

        from gutlab.jobs import SweepProgress, freeze_once

        parser = OverridesParser.create(config_loader=self.hydra_context.config_loader)
        overrides = parser.parse_overrides([*self._parse_config(), *arguments])
        self.overrides = self.split_arguments(overrides, self.max_batch_size)
        returns: list = []
        validate_only = os.environ.get("GUTLAB_VALIDATE_ONLY") == "1"  # gutlab validate -m
        sweep_dir = Path(self.sweep_dir)
        if not validate_only:
            sweep_dir.mkdir(parents=True, exist_ok=True)
            OmegaConf.save(self.config, sweep_dir / "multirun.yaml")
        name = str(OmegaConf.select(self.config, "experiment.name") or "sweep")
        self.inputs = None if validate_only else self._inputs()
        self.warm = not validate_only
        self.queue = None if validate_only else _queue_for(self.launcher, self.hydra_context)
        first = 0
        while not self.is_done():
            batch = self.get_job_batch()
            jobs = self._composed_jobs(batch)  # every configuration checked before any runs
            if validate_only:
                continue
            freeze_once()  # (the checks imported the domains: what stays alive is known)
            folders = [sweep_dir / _value(job, "hydra.sweep.subdir") for job in batch]
            if self.queue is not None:  # `gutlab paper`: on to the next sweep while they run
                launched = self._unfinished(jobs, sweep_dir)
                futures = _submit(self.queue, self.launcher, launched, first)
                self.queue.hand_over(name, folders, futures, functools.partial(
                    self._finish, launched, futures, sweep_dir))
                if launched:
                    print(f"{name}: {len(launched)} jobs handed to the workers",
                          file=sys.stderr, flush=True)
                first += len(launched)
                continue
            with SweepProgress(name, folders):
                launched = self._unfinished(jobs, sweep_dir)
                if launched:
                    _warmed()  # the workers' head start is over (one pool at a time)
                results = self._launch(launched, first) if launched else []
            self._note_written(launched, sweep_dir)
            _raise_first_failure(results)
            first += len(launched)
            returns.append(results)
        return returns

    def _finish(self, jobs: list["_Job"], futures: list, sweep_dir: Path) -> None:
        """After a queued sweep's jobs (:class:`gutlab.jobs.SweepQueue`): note its rows'
        inputs, then raise the first job's error (each job waited for)."""
        failure: BaseException | None = None
        returns = []
        for future in futures:
            try:
                returns.append(future.result())
            except (Exception, SystemExit) as error:  # noqa: BLE001 - raised once all
                failure = failure or error  # are done (SystemExit: a job's one-line error)
        self._note_written(jobs, sweep_dir)
        if failure is not None:
            raise failure
        _raise_first_failure(returns)

    def _composed_jobs(self, batch: Sequence[Sequence[str]]) -> list["_Job"]:
        """One job per configuration and up to MAX_SEEDS_PER_JOB of its seeds, each composed
        once and checked as ``gutlab validate`` checks; its rows' (seed, folder) plan."""
        from gutlab.jobs import PLAN_KEY, kept_by_inputs, plan_text

        compositions = Compositions(self.hydra_context.config_loader, self.config)
        jobs: list = []
        pending: list[tuple[int, list[str], list, list[str], list[str]]] = []
        for chunk in _chunks(batch, _joblib_workers(self.launcher)):
            seeds = [_value(job, "seed") for job in chunk]
            subdirs = [str(_value(job, "hydra.sweep.subdir")) for job in chunk]
            overrides = list(chunk[0])
            if None not in seeds:  # (else one job per configuration: its own seed)
                plan = plan_text(list(zip(seeds, subdirs, strict=True)))
                overrides.append(f"+hydra.job.env_set.{PLAN_KEY}={plan}")
            notes = self._notes(overrides, seeds)
            if notes and all(kept_by_inputs(self._folder(subdir), note)
                             for note, subdir in zip(notes, subdirs, strict=True)):
                jobs.append(_Job(overrides, None, list(zip(seeds, subdirs, strict=True))))
                continue  # its rows were checked against these very inputs: kept
            if getattr(self, "warm", False) and any(
                    not (self._folder(subdir) / "result.json").is_file()
                    for subdir in subdirs):  # a row is missing: a job will run, start
                _warm_workers(self)  # the workers now (rows present
                # with changed inputs may all be kept: no workers for them)
            pending.append((len(jobs), overrides, seeds, subdirs, notes))
            jobs.append(None)
        swapped: list[tuple[int, list[str], list, list[str], list[str]]] = []
        for index, overrides, seeds, subdirs, notes in _new_choices_first(pending):
            cfg = compositions.config(overrides)
            if compositions.last_swapped:
                swapped.append((index, overrides, seeds, subdirs, notes))
            jobs[index] = self._checked_job(cfg, overrides, seeds, subdirs, notes)
        if swapped and compositions.missed:  # a later composition showed a foretold game
            for index, overrides, seeds, subdirs, notes in swapped:  # wrong: trust none
                jobs[index] = self._checked_job(compositions.compose(overrides), overrides,
                                                seeds, subdirs, notes)
        return jobs

    @staticmethod
    def _checked_job(cfg: DictConfig, overrides: list[str], seeds: list, subdirs: list[str],
                     notes: list[str]) -> "_Job":
        from gutlab.jobs import check_job, check_seed

        prepared = check_job(cfg)
        rows = [(check_seed(cfg.seed if seed is None else _seed(seed)), subdir)
                for seed, subdir in zip(seeds, subdirs, strict=True)]
        return _Job(overrides, cfg, rows, notes, prepared=prepared)

    def _unfinished(self, jobs: list["_Job"], sweep_dir: Path) -> list["_Job"]:
        """The jobs with a row to write, longest first (by the stored rows' episode times);
        the folders of the others are marked as kept (the progress line counts them)."""
        from gutlab.jobs import (
            mark_reused,
            note_inputs,
            row_hashes,
            skip_reason,
            stored_seconds,
            verbose,
        )

        talk = verbose()
        todo = []
        for job in jobs:
            missing, seconds = 0, []
            if job.cfg is not None:
                job.digests = row_hashes(job.cfg, [seed for seed, _ in job.rows])
            rows = job.rows if job.cfg is not None else []  # (a job kept whole: no rows)
            for index, ((_, subdir), digest) in enumerate(zip(rows, job.digests, strict=True)):
                row = sweep_dir / subdir / "result.json"
                if skip_reason(row, digest, report=False) is None:
                    missing += 1
                else:
                    seconds.append(stored_seconds(row))
                    if job.notes:
                        note_inputs(row.parent, job.notes[index], digest)
            if missing:
                known = [s for s in seconds if s is not None]
                job.estimate = len(job.rows) * (sum(known) / len(known) if known else 0.0)
                todo.append(job)
                continue
            for _, subdir in job.rows:
                mark_reused(sweep_dir / subdir)
                if talk:
                    print(f"{sweep_dir / subdir}: row exists, skipped")
        return _longest_first(todo)

    def _inputs(self) -> str:
        """The digest of what every composition of this sweep reads besides its overrides."""
        import hydra

        from gutlab import __version__
        from gutlab.jobs import inputs_digest

        sources = [str(s.path) for s in self.config.hydra.runtime.config_sources
                   if s.schema == "file" and s.path]
        return inputs_digest(sources, __version__, hydra.__version__)

    def _notes(self, overrides: Sequence[str], seeds: Sequence[str | None]) -> list[str]:
        """Each row's inputs (:func:`gutlab.jobs.row_inputs`); none without swept seeds."""
        from gutlab.jobs import row_inputs

        if self.inputs is None or None in seeds:
            return []
        own = [item for item in overrides if not item.startswith(
            ("seed=", "hydra.sweep.", "+hydra.job.env_set."))]
        return [row_inputs(self.inputs, own, _seed(str(seed))) for seed in seeds]

    def _folder(self, subdir: str) -> Path:
        return Path(self.sweep_dir) / subdir

    def _note_written(self, jobs: list["_Job"], sweep_dir: Path) -> None:
        """Note the inputs of every row the launched jobs wrote with the expected config."""
        from gutlab.jobs import note_inputs, skip_reason

        for job in jobs:
            for (_, subdir), note, digest in zip(job.rows, job.notes, job.digests,
                                                 strict=False):
                folder = sweep_dir / subdir
                if skip_reason(folder / "result.json", digest, report=False) is not None:
                    note_inputs(folder, note, digest)

    def _launch(self, jobs: list["_Job"], first: int) -> Any:
        """Launch the jobs; Hydra's local launcher's jobs run here on the configs already
        composed and checked (:func:`_run_composed`), as the launcher would run them."""
        from hydra._internal.core_plugins.basic_launcher import BasicLauncher
        from hydra.core.utils import configure_log, filter_overrides, setup_globals

        from gutlab.jobs import remember_checked

        if _is_joblib(self.launcher):
            return _launch_joblib(self.launcher, jobs, first)
        if type(self.launcher) is not BasicLauncher:  # composed again where the job runs
            return self.launcher.launch([job.overrides for job in jobs], initial_job_idx=first)
        setup_globals()  # (what BasicLauncher.launch does around its jobs)
        logging_cfg = self.config.hydra.hydra_logging, self.config.hydra.verbose
        configure_log(*logging_cfg)
        Path(str(self.config.hydra.sweep.dir)).mkdir(parents=True, exist_ok=True)
        log = logging.getLogger(__name__)
        log.info(f"Launching {len(jobs)} jobs locally")
        returns = []
        for index, job in enumerate(jobs, start=first):
            # run in this process, on the very config checked: no second check
            job.prepared.digests.update(
                (seed, digest) for (seed, _), digest in zip(job.rows, job.digests, strict=True))
            remember_checked(job.cfg, job.prepared)
            log.info(f"\t#{index} : {' '.join(filter_overrides(job.overrides))}")
            returns.append(_run_composed(job.cfg, self.hydra_context,
                                         self.launcher.task_function, job_id=index,
                                         job_num=index))
            configure_log(*logging_cfg)
        return returns

    def get_job_batch(self) -> Sequence[Sequence[str]]:
        from gutlab.errors import ConfigError

        batch = super().get_job_batch()
        folders: dict[str, Sequence[str]] = {}
        jobs = []
        for index, job in enumerate(batch):
            subdir = self._subdir(job, index)
            if subdir in folders:  # e.g. a command-line sweep of a key the path leaves out
                raise ConfigError(f"jobs {' '.join(folders[subdir])} and {' '.join(job)} would "
                                  f"share the row folder {subdir}", key="experiment.path",
                                  suggestion="add the swept key to the preset's path")
            folders[subdir] = job
            jobs.append([*job, f"hydra.sweep.dir={self.sweep_dir}",
                         f"hydra.sweep.subdir={subdir}"])
        return jobs

    def _subdir(self, job: Sequence[str], index: int) -> str:
        from gutlab.errors import ConfigError

        if self.path is None:
            return str(index)
        values = dict(item.split("=", 1) for item in job)
        parts = []
        for key in self.path:
            value = values.get(key)
            if value is None:
                value = OmegaConf.select(self.config, key)
            text = f"seed{value}" if key == "seed" else str(value)
            if not SAFE_SEGMENT.match(text) or text in (".", ".."):
                raise ConfigError(f"{key}={value!r} cannot name a row folder",
                                  key="experiment.path",
                                  suggestion="values on the path must be plain names")
            parts.append(text)
        return "/".join(parts)

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        """Compose and check every configuration of the batch (see :meth:`sweep`)."""
        self._composed_jobs(batch)


@dataclass
class _Job:
    """One launched job: its overrides, its composed and checked config, its rows' (seed,
    subdir), and its expected seconds (to hand the longest out first)."""

    overrides: list[str]
    cfg: Any  # None: kept whole, its rows checked against the same inputs before
    rows: list[tuple[Any, str]]
    notes: list[str] = field(default_factory=list)  # each row's inputs
    digests: list[str] = field(default_factory=list)  # each row's config hash
    estimate: float = 0.0
    prepared: Any = None  # the gutlab.jobs.Job its check made (reused by a local run)


DERIVED_KEY = re.compile(r"(\+hydra\.job\.env_set\.[A-Z_]+|hydra\.sweep\.subdir|seed|rule|solver"
                         r"|(game|scenario|method)(\.[A-Za-z_][A-Za-z0-9_]*)+)=")
"""The overrides in which two jobs' configurations may differ for one to be derived from the
other's composition (:class:`Compositions`): a seed, a row folder, a job's rows, a value
inside a group; a group choice only as :data:`SWAPPED_CHOICE` says."""
SWAPPED_CHOICE = re.compile(r"(scenario|method)=([A-Za-z0-9_][A-Za-z0-9_.\-]*)\Z")
"""A scenario or method choice a job may take from another composition (:class:`Compositions`):
each such file writes only its own group's node and may pick a game (the config guard refuses
any other package or defaults entry), so its node is the same in every composition with the
same choice and the same other overrides."""
ROW_KEY = re.compile(r"(\+hydra\.job\.env_set\.[A-Z_]+|hydra\.sweep\.subdir|seed)=")
"""The overrides that set no group's node (a seed, a row folder, a job's rows)."""
MAX_DEFAULTS_FILES = 16
"""Most files of a group's defaults lists (``- explore_base``) followed to find the game a
choice picks; the paper's files chain 2 deep. More are composed by Hydra."""
_CONFLICT = object()
"""A game choice the sweeper cannot tell without Hydra (two picks differ, a file elsewhere)."""
COMMAND_LINE = "game= on the command line"
"""The game prediction of a job whose overrides choose the game: the same for all its jobs."""


class Compositions:
    """A sweep's job configs: Hydra composes the first of every set of group choices; a job
    differing from it only in values (:data:`DERIVED_KEY`: another seed chunk, another
    ``scenario.information``) gets a copy with those values set as Hydra sets them, and
    Hydra's own records of its overrides (``hydra.overrides``, ``hydra.job.override_dirname``)
    rewritten. A job whose scenario or method choice is new but was composed with the very
    same other overrides (``scenario=a method=y`` after ``scenario=a method=x`` and
    ``scenario=b method=y``) takes those groups' nodes from those compositions, and its game
    from a composition whose files pick the same game (:meth:`_game`; every composition Hydra
    makes checks that rule; after a miss nothing is swapped, and the jobs swapped before it
are composed again). Any override it cannot follow (a
    list, a deletion, a key that is a mapping in the config) means a full composition, as
    does a base whose records do not match its overrides. Use :meth:`config` before any
    config it returned is run (a job edits its config)."""

    def __init__(self, loader: Any, master: DictConfig) -> None:
        from hydra.core.override_parser.overrides_parser import OverridesParser

        self.loader = loader
        self.master = master
        self.parser = OverridesParser.create()
        self.bases: dict[tuple[str, ...], tuple[list[str], DictConfig]] = {}
        self.derived = 0
        self.swapped = 0
        self._parsed: dict[str, Any] = {}
        self._templates: dict[tuple[str, ...], tuple[list[str], DictConfig]] = {}
        self._donors: dict[tuple[Any, ...], DictConfig] = {}
        self._games: dict[tuple[Any, ...], str] = {}
        self._swapping = True
        self.last_swapped = False  # the last config() took another composition's nodes

    @property
    def missed(self) -> bool:
        """Whether a composition showed a game other than :meth:`_game` foretold: the jobs
        swapped before it may hold the wrong game (the sweeper composes them again)."""
        return not self._swapping

    def compose(self, overrides: Sequence[str]) -> DictConfig:
        """Hydra's own composition of a job, nothing taken from another."""
        return self.loader.load_sweep_config(self.master, list(overrides))

    def config(self, overrides: Sequence[str]) -> DictConfig:
        """The composed config of a job with these overrides (as ``load_sweep_config``)."""
        overrides = list(overrides)
        self.last_swapped = False
        shape = tuple(found.group(0) if (found := DERIVED_KEY.match(item)) else item
                      for item in overrides)
        base = self.bases.get(shape)
        if base is not None:
            cfg = self._derived(*base, overrides)
            if cfg is not None:
                self.derived += 1
                return cfg
        else:
            swapped = self._swapped(overrides)
            cfg = None if swapped is None else self._derived(*swapped, overrides, fresh=True)
            if cfg is not None:
                self.derived += 1
                self.swapped += 1
                self.last_swapped = True
                return cfg
        cfg = self.loader.load_sweep_config(self.master, overrides)
        self.bases.setdefault(shape, (overrides, cfg))
        self._donate(overrides, cfg)
        return cfg

    def _override(self, line: str) -> Any:
        found = self._parsed.get(line)
        if found is None:
            found = self._parsed[line] = self.parser.parse_overrides([line])[0]
        return found

    @staticmethod
    def _masked(overrides: Sequence[str]) -> tuple[str, ...]:
        """The overrides with what a swap may change left out: rows, seeds, the choices."""
        out = []
        for item in overrides:
            if found := ROW_KEY.match(item):
                out.append(found.group(0))
            elif found := SWAPPED_CHOICE.match(item):
                out.append(found.group(1) + "=")
            else:
                out.append(item)
        return tuple(out)

    def _donate(self, overrides: list[str], cfg: DictConfig) -> None:
        """Keep Hydra's composition as the source of its scenario, method and game nodes."""
        masked = self._masked(overrides)
        self._templates.setdefault(masked, (overrides, cfg))
        for item in overrides:
            if found := SWAPPED_CHOICE.match(item):
                self._donors.setdefault((masked, *found.groups()), cfg)
        game = self._game(overrides, cfg)
        if game is _CONFLICT:
            return  # (no game foretold for these files: no job takes its game from here)
        actual = str(cfg.hydra.runtime.choices.get("game"))
        known = self._games.setdefault((masked, game), actual)
        if known != actual or game not in (None, COMMAND_LINE, actual):
            self._swapping = False  # Hydra chose otherwise than _game foretold: compose all
            return
        self._donors.setdefault((masked, "game", game), cfg)

    def _swapped(self, overrides: list[str]) -> tuple[list[str], DictConfig] | None:
        """A composed base with the job's scenario and method choices swapped in, and the
        overrides it stands for (the job's choices, the template's other values)."""
        from omegaconf import flag_override, open_dict, read_write

        from gutlab.configcopy import copied

        if not self._swapping:
            return None
        masked = self._masked(overrides)
        template = self._templates.get(masked)
        if template is None:
            return None
        base_overrides, base = template
        target = [new if SWAPPED_CHOICE.match(new) else old
                  for old, new in zip(base_overrides, overrides, strict=True)]
        nodes: dict[str, tuple[DictConfig, str]] = {}
        for item in target:
            if found := SWAPPED_CHOICE.match(item):
                group, choice = found.groups()
                donor = self._donors.get((masked, group, choice))
                if donor is None or group in nodes:
                    return None
                nodes[group] = (donor, choice)
        game = self._game(target, base)
        donor = self._donors.get((masked, "game", game))
        if game is _CONFLICT or donor is None:
            return None
        nodes["game"] = (donor, str(donor.hydra.runtime.choices.game))
        renamed = {old: new for old, new in zip(base_overrides, target, strict=True)
                   if old != new}
        cfg = copied(base)
        choices = cfg.hydra.runtime.choices
        with read_write(cfg), open_dict(cfg), flag_override(cfg, "no_deepcopy_set_nodes", True):
            for group, (donor, choice) in nodes.items():
                if str(choices.get(group)) != choice:  # (a copy, its parent this config)
                    cfg[group] = copied(donor._get_node(group))
        with read_write(cfg.hydra), open_dict(cfg.hydra):
            for group, (_, choice) in nodes.items():
                choices[group] = choice
        self._rename_records(cfg, renamed)
        return target, cfg

    def _rename_records(self, cfg: DictConfig, renamed: Mapping[str, str]) -> None:
        """Hydra's records of the overrides (``hydra.overrides``, ``override_dirname``) with
        the ``renamed`` lines, as Hydra would have written them for the new ones."""
        from omegaconf import open_dict, read_write

        with read_write(cfg.hydra), open_dict(cfg.hydra):
            records = cfg.hydra.overrides
            for name in ("task", "hydra"):
                lines = list(records[name])
                if any(line in renamed for line in lines):  # (a list set anew is checked
                    records[name] = [renamed.get(line, line) for line in lines]  # per item)
            cfg.hydra.job.override_dirname = self._dirname(cfg, records.task)

    def _game(self, overrides: Sequence[str], cfg: DictConfig) -> Any:
        """The game the job's files pick (None: the root's default), :data:`COMMAND_LINE`,
        or ``_CONFLICT`` when only Hydra can tell."""
        if any(item.lstrip("+~").startswith("game") and not item.startswith("game.")
               for item in overrides):
            return COMMAND_LINE if any(re.match(r"game=[A-Za-z0-9_][A-Za-z0-9_.\-]*\Z", item)
                                       for item in overrides) else _CONFLICT
        chosen = {str(k): str(v) for k, v in cfg.hydra.runtime.choices.items()}
        for item in overrides:
            if found := SWAPPED_CHOICE.match(item):
                chosen[found.group(1)] = found.group(2)
        picks = []
        for group in ("scenario", "method"):
            if group not in chosen:
                return _CONFLICT
            pick = _chain_pick(cfg, group, chosen[group])
            if pick is _CONFLICT:
                return _CONFLICT
            picks.append(pick)
        scenario_pick, method_pick = picks
        if scenario_pick is not None and method_pick is not None and scenario_pick != method_pick:
            return _CONFLICT  # (refused by the job's check unless game= says which)
        return method_pick or scenario_pick

    def _dirname(self, cfg: DictConfig, task: Sequence[str]) -> str:
        """``hydra.job.override_dirname`` of these task overrides, as Hydra writes it."""
        from hydra._internal.config_loader_impl import get_overrides_dirname

        naming = cfg.hydra.job.config.override_dirname
        return get_overrides_dirname(overrides=[self._override(line) for line in task],
                                     exclude_keys=list(naming.exclude_keys),
                                     item_sep=naming.item_sep, kv_sep=naming.kv_sep)

    def _derived(self, base_overrides: list[str], base: DictConfig,
                 overrides: list[str], *, fresh: bool = False) -> DictConfig | None:
        """``base`` (a copy of it, unless ``fresh``: made for this job) with the values of
        ``overrides`` that differ from ``base_overrides``; None if Hydra must compose."""
        from gutlab.configcopy import copied

        changed = [(old, new) for old, new in zip(base_overrides, overrides, strict=True)
                   if old != new]
        parsed = [self._override(new) for _, new in changed]
        for item in parsed:
            value = item.value()
            if (item.is_sweep_override() or item.is_delete() or item.is_force_add()
                    or item.package is not None
                    or value is not None and not isinstance(value, (str, int, float, bool))
                    or _leaf(base, item.key_or_group) is _NO_LEAF):
                return None
        lines = [*OmegaConf.to_container(self.master.hydra.overrides.hydra), *base_overrides]
        if any(lines.count(old) != 1 for old, _ in changed):
            return None
        records = base.hydra.overrides
        parsed_lines = [self._override(line) for line in lines]
        if ([line for line, item in zip(lines, parsed_lines, strict=True)
             if item.is_hydra_override()] != list(records.hydra)
                or [line for line, item in zip(lines, parsed_lines, strict=True)
                    if not item.is_hydra_override()] != list(records.task)):
            return None  # Hydra recorded the overrides otherwise than this class assumes
        for item in parsed:  # another override of the key, or a mapping merged above it
            key = item.key_or_group  # (``scenario=NAME`` above ``scenario.x`` is a choice)
            if sum(other.key_or_group == key or key.startswith(other.key_or_group + ".")
                   and isinstance(other.value(), dict) for other in parsed_lines) != 1:
                return None
        if self._dirname(base, records.task) != base.hydra.job.override_dirname:
            return None
        renamed = dict(changed)
        cfg = base if fresh else copied(base)
        OmegaConf.copy_cache(from_config=self.master, to_config=cfg)  # as load_sweep_config
        try:
            for item in parsed:
                OmegaConf.update(cfg, item.key_or_group, item.value(), merge=True,
                                 force_add=item.is_add())
        except Exception:  # noqa: BLE001 - a value refused: Hydra's composition reports it
            return None
        self._rename_records(cfg, renamed)
        return cfg


def _longest_first(jobs: list["_Job"]) -> list["_Job"]:
    """The jobs by their estimated seconds, longest first (a stable sort). A job none of
    whose rows was ever timed counts each of its rows as long as the longest timed row, so
    a never-timed 5-seed job comes first and a never-timed single seed of the tail does
    not pass a timed 2-seed job; with no row timed at all the order is kept."""
    longest = max((job.estimate / len(job.rows) for job in jobs if job.estimate),
                  default=0.0)
    for job in jobs:
        if not job.estimate:
            job.estimate = longest * len(job.rows)
    return sorted(jobs, key=lambda job: -job.estimate)


def _chunks(batch: Sequence[Sequence[str]], workers: int) -> list[list[Sequence[str]]]:
    """The batch's jobs in its order, each configuration's seeds in chunks of up to
    MAX_SEEDS_PER_JOB; with ``workers`` > 1 the last ``workers`` chunks go one seed each, so
    that a sweep ends on single episodes, not on one worker's chunk while the others idle
    (launched longest first, :func:`_longest_first`, single seeds still come last)."""
    from gutlab.jobs import MAX_SEEDS_PER_JOB

    by_configuration: dict[tuple[str, ...], list[Sequence[str]]] = {}
    for overrides in batch:
        key = tuple(item for item in overrides
                    if not item.startswith(("seed=", "hydra.sweep.subdir=")))
        by_configuration.setdefault(key, []).append(overrides)
    chunks = [members[start:start + MAX_SEEDS_PER_JOB]
              for members in by_configuration.values()
              for start in range(0, len(members), MAX_SEEDS_PER_JOB)]
    if workers < 2:
        return chunks
    last = max(len(chunks) - workers, 0)
    return [*chunks[:last], *([job] for chunk in chunks[last:] for job in chunk)]


def _joblib_workers(launcher: Any) -> int:
    """How many jobs Hydra's joblib launcher runs at once; 1 for any other launcher (the
    local one runs one at a time; a cluster's parallelism is not the sweeper's to see)."""
    if not _is_joblib(launcher):
        return 1
    from hydra_plugins.hydra_joblib_launcher._core import process_joblib_cfg
    from joblib import effective_n_jobs

    settings = dict(launcher.joblib)
    settings["backend"] = "loky"  # as the launcher sets it
    process_joblib_cfg(settings)
    return effective_n_jobs(settings.get("n_jobs", -1))


def _new_choices_first(pending: list[tuple]) -> list[tuple]:
    """The jobs in the order to compose them: first each job whose scenario and method
    choices are all new, then the others in their order, so that :class:`Compositions`
    composes as few as it can (a 3 x 3 sweep: the 3 of the diagonal; the job list keeps its
    order)."""
    seen: set[str] = set()
    first, rest = [], []
    for job in pending:
        choices = {item for item in job[1] if SWAPPED_CHOICE.match(item)}
        if choices and not choices & seen:
            first.append(job)
            seen |= choices
        else:
            rest.append(job)
    return first + rest


def _chain_pick(cfg: DictConfig, group: str, choice: str) -> Any:
    """The game that ``group/choice.yaml`` and the files of its group it names in its
    defaults pick (None: none picks); ``_CONFLICT`` if two differ or a file is not found in
    a folder of the config's sources (a package's file: Hydra composes)."""
    from gutlab.config_guard import game_pick
    from gutlab.jobs import composed_file

    picks, todo, seen = set(), [choice], set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        if len(seen) > MAX_DEFAULTS_FILES:
            return _CONFLICT
        found = composed_file(cfg, group, name)
        if found is None:  # a package's file, or none: Hydra composes
            return _CONFLICT
        path = Path(found)
        entries = _defaults_entries(path)
        if entries is None:
            return _CONFLICT
        todo.extend(entry for entry in entries if entry != "_self_")
        pick = game_pick(str(path))
        if pick is not None:
            picks.add(pick)
    return _CONFLICT if len(picks) > 1 else next(iter(picks), None)


def _defaults_entries(path: Path) -> tuple | None:
    """The names in a checked config file's defaults list (None if the list is not one this
    module follows: names of its group, ``_self_`` and the game's override)."""
    from gutlab.config_guard import MAX_CONFIG_BYTES

    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, ValueError):
        return None
    return _defaults_in(text) if len(text) <= MAX_CONFIG_BYTES else None


MAX_PARSED_DEFAULTS = 256
"""Most config files' defaults lists kept parsed per process (each text at most
``MAX_CONFIG_BYTES``, so 16 MiB at most; `gutlab paper` reads about 20 files)."""


@functools.lru_cache(maxsize=MAX_PARSED_DEFAULTS)
def _defaults_in(text: str) -> tuple | None:
    """:func:`_defaults_entries` of a file's text, parsed once per process (the key is the
    text itself, read again at every call: an edited file is parsed again)."""
    import yaml

    from gutlab.config_guard import data_loader

    try:
        data = yaml.load(text, Loader=data_loader())
    except (ValueError, yaml.YAMLError):
        return None
    entries = (data.get("defaults") or []) if isinstance(data, dict) else None
    if not isinstance(entries, list):
        return None
    for entry in entries:
        if isinstance(entry, dict):
            if len(entry) != 1 or not re.fullmatch(r"override\s+/game@_global_\.game",
                                                   str(next(iter(entry))).strip()):
                return None
        elif not isinstance(entry, str) or not SAFE_SEGMENT.match(entry):
            return None
    return tuple(entry for entry in entries if isinstance(entry, str))


_NO_LEAF = object()


def _leaf(cfg: DictConfig, key: str) -> Any:
    """The value at ``key`` if it is there and not a mapping or a list, else ``_NO_LEAF``."""
    try:
        found = OmegaConf.select(cfg, key, default=_NO_LEAF, throw_on_missing=False)
    except Exception:  # noqa: BLE001 - e.g. an interpolation that fails: Hydra's to report
        return _NO_LEAF
    return _NO_LEAF if OmegaConf.is_config(found) else found


WORKER_IMPORTS = ("gutlab.cli", "gutlab.jobs", "gutlab.domain", "gutlab.explore.domain",
                  "gutlab.robotarium.domain", "hydra._internal.config_loader_impl")
"""What a joblib worker imports while the sweeper checks the jobs (:func:`_warm_joblib_workers`):
the modules every sweep job needs, a second or more of start-up per worker."""


WARM_WORKERS: set[int] = set()
"""The process ids of the workers :func:`_warm_joblib_workers` started."""
_WARMING: list = []
"""The thread that started this process's joblib workers (once per process: joblib keeps its
workers between the sweeps of one ``gutlab paper``)."""


def _warm_joblib_workers(launcher: Any) -> None:
    """Start the joblib launcher's worker processes, and their imports, in a thread while this
    process composes and checks every job (serial work that used to come first): the
    launcher then finds them in joblib's reusable executor, since it asks for one with the
    very same arguments. Once per process; a sweep whose rows all exist never calls it (a
    sweep handing its jobs to ``gutlab paper``'s queue starts that pool instead,
    :func:`_warm_workers`)."""
    import threading

    if _WARMING:
        return
    workers = _joblib_workers(launcher)
    if workers < 2:
        return
    from hydra_plugins.hydra_joblib_launcher._core import process_joblib_cfg
    from joblib import Parallel, delayed

    settings = dict(launcher.joblib)
    settings["backend"] = "loky"  # as the launcher sets it
    process_joblib_cfg(settings)

    def warm() -> None:
        try:
            WARM_WORKERS.update(Parallel(**settings)(delayed(_import_for_jobs)()
                                                     for _ in range(workers)))
        except (Exception, KeyboardInterrupt):  # noqa: BLE001 - only a head start: the
            pass  # launcher starts its own (a worker's Ctrl-C comes back here as its error)

    thread = threading.Thread(target=warm, name="gutlab-warm-workers", daemon=True)
    _WARMING.append(thread)
    thread.start()


def _warm_workers(sweeper: GutlabSweeper) -> None:
    """Start the workers this sweep's jobs will run on: the queue's (``gutlab paper``, once
    for its sweeps) or the joblib launcher's (:func:`_warm_joblib_workers`)."""
    queue = getattr(sweeper, "queue", None)
    if queue is not None:
        queue.warm(_import_for_jobs)
    else:
        _warm_joblib_workers(sweeper.launcher)


def _warmed() -> None:
    """Wait for the workers' start (if begun): the launcher must find them started."""
    for thread in _WARMING:
        thread.join()


def _import_for_jobs() -> int:
    """In a worker: import what every job needs (see :data:`WORKER_IMPORTS`); its pid."""
    import importlib

    for name in WORKER_IMPORTS:
        try:
            importlib.import_module(name)
        except ImportError:
            pass
    return os.getpid()


def _is_joblib(launcher: Any) -> bool:
    try:
        from hydra_plugins.hydra_joblib_launcher.joblib_launcher import JoblibLauncher
    except ImportError:
        return False
    return type(launcher) is JoblibLauncher


def _queue_for(launcher: Any, hydra_context: Any) -> Any:
    """The running ``gutlab paper``'s :class:`gutlab.jobs.SweepQueue` if this sweep can hand
    its jobs to it: Hydra's joblib launcher with the queue's workers and joblib's defaults
    otherwise (the pool knows no other setting), and no Hydra callbacks (they are told a
    sweep ended when it returns); else None: the sweep waits for its jobs, as ever."""
    from gutlab.jobs import sweep_queue

    queue = sweep_queue()
    if queue is None or not _is_joblib(launcher):
        return None
    if hydra_context is not None and hydra_context.callbacks.callbacks:
        return None
    from hydra_plugins.hydra_joblib_launcher.config import JobLibLauncherConf

    defaults = JobLibLauncherConf()
    settings = dict(launcher.joblib)
    if any(settings.get(key) != getattr(defaults, key) for key in settings
           if key != "n_jobs" and hasattr(defaults, key)):
        return None
    return queue if _joblib_workers(launcher) == queue.workers else None


def _submit(queue: Any, launcher: Any, jobs: list["_Job"], first: int) -> list:
    """The jobs submitted to the queue's pool, each on the config the sweeper composed and
    checked (as :func:`_launch_joblib` runs them); their futures. What every job shares
    (Hydra's context, the task, Hydra's singletons) is pickled here, once a sweep, before
    the next sweep's composition changes any of it."""
    import uuid

    import cloudpickle
    from hydra.core.singleton import Singleton
    from hydra.core.utils import configure_log, setup_globals

    if not jobs:
        return []
    setup_globals()
    configure_log(launcher.config.hydra.hydra_logging, launcher.config.hydra.verbose)
    Path(str(launcher.config.hydra.sweep.dir)).mkdir(parents=True, exist_ok=True)
    logging.getLogger(__name__).info(f"Handing {len(jobs)} jobs to the {queue.workers} "
                                     "workers, each on the config the sweeper composed")
    shared = (uuid.uuid4().hex, cloudpickle.dumps(
        (launcher.hydra_context, launcher.task_function, Singleton.get_state())))
    executor = queue.executor()
    return [executor.submit(_run_queued, first + index, cloudpickle.dumps(job.cfg), shared)
            for index, job in enumerate(jobs)]


def _run_queued(index: int, cfg_bytes: bytes, shared: tuple[str, bytes]) -> Any:
    """In a queue's worker: a job :func:`_submit` pickled. Hydra's singletons are set once a
    sweep in each worker (``Singleton.set_state`` discovers Hydra's plugins again, about 35
    ms), not once a job as Hydra's joblib launcher sets them. What is alive then (modules,
    Hydra's state) is frozen out of the garbage collector's passes (``gc.freeze``): loky's
    workers collect after any task a second past the last collection (without psutil), and a
    pass over every module's objects took about 55 ms, between most jobs."""
    import gc
    import pickle

    from hydra.core.singleton import Singleton

    from gutlab.jobs import WORKER_SWEEP

    token, blob = shared
    if WORKER_SWEEP.get("token") != token:
        objects = pickle.loads(blob)
        WORKER_SWEEP.clear()
        WORKER_SWEEP.update(token=token, objects=objects)
        Singleton.set_state(objects[2])
        gc.unfreeze()  # (the sweep before's objects may be collected now)
        gc.collect()
        gc.freeze()
    hydra_context, task_function, _ = WORKER_SWEEP["objects"]
    return _run_returned(index, pickle.loads(cfg_bytes), hydra_context, task_function)


def _launch_joblib(launcher: Any, jobs: list["_Job"], first: int) -> Any:
    """Hydra's joblib launch (``hydra_joblib_launcher._core.launch``), the workers given the
    configs the sweeper composed and checked instead of composing each job again."""
    from hydra.core.singleton import Singleton
    from hydra.core.utils import configure_log, setup_globals
    from hydra_plugins.hydra_joblib_launcher._core import process_joblib_cfg
    from joblib import Parallel, delayed

    setup_globals()
    configure_log(launcher.config.hydra.hydra_logging, launcher.config.hydra.verbose)
    Path(str(launcher.config.hydra.sweep.dir)).mkdir(parents=True, exist_ok=True)
    settings = launcher.joblib
    settings["backend"] = "loky"  # as the launcher sets it: threads are no use to Hydra
    process_joblib_cfg(settings)
    logging.getLogger(__name__).info(f"Joblib.Parallel is launching {len(jobs)} jobs, "
                                     "each on the config the sweeper composed")
    state = Singleton.get_state()
    return Parallel(**settings)(
        delayed(_run_in_worker)(first + index, job.cfg, launcher.hydra_context,
                               launcher.task_function, state)
        for index, job in enumerate(jobs))


def _run_in_worker(index: int, cfg: DictConfig, hydra_context: Any, task_function: Any,
                   singleton_state: dict) -> Any:
    """In a joblib worker: a job on the config the sweeper composed, Hydra's singletons set
    as Hydra's joblib launcher sets them."""
    from hydra.core.singleton import Singleton

    Singleton.set_state(singleton_state)
    return _run_returned(index, cfg, hydra_context, task_function)


def _run_returned(index: int, cfg: DictConfig, hydra_context: Any, task_function: Any) -> Any:
    """In a worker: :func:`_run_composed`, its return going back without the configs (they
    are only the job's own copies)."""
    from hydra.core.utils import setup_globals

    setup_globals()
    done = _run_composed(cfg, hydra_context, task_function,
                         job_id=f"{cfg.hydra.job.name}_{index}", job_num=index)
    if not hydra_context.callbacks.callbacks:  # (a callback saw them in this worker)
        done.cfg = done.hydra_cfg = None
    return done


def _run_composed(cfg: DictConfig, hydra_context: Any, task_function: Any, *, job_id: Any,
                  job_num: int) -> Any:
    """Hydra's ``run_job`` (``hydra.core.utils``) on a config the sweeper composed, without
    the config's three copies and the second ``HydraConfig.set_config`` it makes (about 25 ms
    a job): gutlab's task runs on ``cfg`` itself, which keeps its ``hydra`` node (Hydra hands
    a copy without it; gutlab's checks and row hashes leave that node out either way). A job
    with Hydra callbacks, ``hydra.job.chdir`` or an ``hydra.output_subdir`` goes through
    Hydra's own ``run_job``, for the files and the configs they are given."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.core.utils import (
        JobReturn,
        JobRuntime,
        JobStatus,
        _flush_loggers,
        configure_log,
        env_override,
        run_job,
    )
    from omegaconf import open_dict, read_write

    with open_dict(cfg):  # (as the launchers set them)
        cfg.hydra.job.id = job_id
        cfg.hydra.job.num = job_num
    if (hydra_context.callbacks.callbacks or cfg.hydra.job.chdir
            or cfg.hydra.output_subdir is not None):
        return run_job(hydra_context=hydra_context, config=cfg, task_function=task_function,
                       job_dir_key="hydra.sweep.dir", job_subdir_key="hydra.sweep.subdir")
    hydra = HydraConfig.instance()
    saved = hydra.cfg
    try:
        _set_hydra_config(hydra, cfg)  # (the sweep folders may read the hydra node)
        output_dir = os.path.join(str(OmegaConf.select(cfg, "hydra.sweep.dir")),
                                  str(OmegaConf.select(cfg, "hydra.sweep.subdir")))
        for node in (cfg.hydra.runtime, hydra.cfg.hydra.runtime):
            with read_write(node), open_dict(node):
                node.output_dir = os.path.abspath(output_dir)
        done = JobReturn(overrides=OmegaConf.to_container(cfg.hydra.overrides.task),
                         hydra_cfg=hydra.cfg)
        Path(output_dir).mkdir(parents=True, exist_ok=True)
        done.working_dir = os.getcwd()
        configure_log(cfg.hydra.job_logging, cfg.hydra.verbose)
        done.cfg = cfg
        with env_override(hydra.cfg.hydra.job.env_set):
            try:
                done.return_value = task_function(cfg)
                done.status = JobStatus.COMPLETED
            except Exception as error:  # noqa: BLE001 - as run_job: the sweeper raises it
                done.return_value = error
                done.status = JobStatus.FAILED
        done.task_name = JobRuntime.instance().get("name")
        _flush_loggers()
        return done
    finally:
        hydra.cfg = saved


def _set_hydra_config(hydra: Any, cfg: DictConfig) -> None:
    """``HydraConfig.set_config(cfg)``, its copy of the ``hydra`` node made by
    :func:`gutlab.configcopy.copied` (OmegaConf's own copy of it took about 4 ms a job)."""
    from hydra.conf import HydraConf
    from omegaconf import flag_override

    from gutlab.configcopy import copied

    OmegaConf.set_readonly(cfg.hydra, True)
    kind = OmegaConf.get_type(cfg, "hydra")
    if kind is None or not issubclass(kind, HydraConf):
        hydra.set_config(cfg)  # (Hydra's own refusal)
        return
    shown = DictConfig(content={})  # (as OmegaConf.masked_copy(cfg, "hydra") makes it)
    with flag_override(shown, "no_deepcopy_set_nodes", True):
        shown["hydra"] = copied(cfg._get_node("hydra"))
    shown.hydra._set_parent(cfg)  # (Hydra's own hack: the job's config reads hydra's node)
    hydra.cfg = shown


def _raise_first_failure(returns: Sequence[Any]) -> None:
    """Raise the first failed job's error, as ``JobReturn.return_value`` does, without the
    line Hydra then writes to stderr: gutlab reports the error itself, in one line."""
    for done in returns:
        if done.status.name == "FAILED":
            raise done._return_value  # (return_value's own: it writes the line first)
        _ = done.return_value  # (not finished: Hydra's own error)


def _value(job: Sequence[str], key: str) -> str | None:
    """The value a job's override list gives ``key`` (``seed=3`` -> ``'3'``), or None."""
    for item in job:
        if item.startswith(key + "="):
            return item.split("=", 1)[1]
    return None


def _seed(text: str) -> Any:
    """A swept seed's text as Hydra reads it (an integer where it is one, for the check)."""
    try:
        return int(text)
    except ValueError:
        return text


def _preset(experiment: DictConfig, trials: int) -> dict:
    """The preset's sweep, checked: trials a positive integer, axes lists of plain values."""
    from gutlab.errors import ConfigError
    from gutlab.jobs import check_count
    from gutlab.tables import PRESET_KEYS

    plain = OmegaConf.to_container(experiment, resolve=True)
    unknown = sorted(set(plain) - set(PRESET_KEYS))
    if unknown:
        raise ConfigError(f"unknown preset key {unknown[0]!r}", key=f"experiment.{unknown[0]}",
                          suggestion=f"a preset has {', '.join(PRESET_KEYS)}")
    name = plain.get("name")
    if not isinstance(name, str) or not SAFE_SEGMENT.match(name) or name in (".", ".."):
        raise ConfigError(f"the preset's name must be a plain name, got {name!r}",
                          key="experiment.name",
                          suggestion="letters, digits, '_', '-', '.'; it names results/runs/<name>")
    check_count(plain.get("trials"), "experiment.trials")
    axes = plain.get("axes") or {}
    if not isinstance(axes, dict):
        raise ConfigError("axes must map config keys to lists of values", key="experiment.axes")
    for key, values in axes.items():
        if not AXIS_KEY.match(str(key)):
            raise ConfigError(f"axis {str(key)[:60]!r} is not a key of the game, scenario or "
                              "method", key="experiment.axes",
                              suggestion="scenario, method, game, or a dotted key inside them "
                                         "(scenario.information)")
        if not isinstance(values, list) or not values or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool)
                or isinstance(v, str) and AXIS_VALUE.match(v) for v in values):
            raise ConfigError("an axis is a non-empty list of plain names or numbers",
                              key=f"experiment.axes.{key}", suggestion="method: [gut_fc, gut_pc]")
    path = plain.get("path") or []
    if not isinstance(path, list) or not all(isinstance(p, str) for p in path):
        raise ConfigError("path must be a list of config keys", key="experiment.path",
                          suggestion="path: [scenario, method, seed]")
    jobs = trials
    for values in axes.values():
        jobs *= len(values)
    if jobs > MAX_SWEEP_JOBS:
        raise ConfigError(f"the preset sweeps {jobs} jobs, more than {MAX_SWEEP_JOBS}",
                          key="experiment.axes", suggestion="split it into several presets")
    missing = [key for key in ("seed", *(k for k, v in axes.items() if len(v) > 1))
               if key not in path]
    if missing:
        raise ConfigError(f"path leaves out {missing[0]!r}, so two jobs would share a row "
                          "folder", key="experiment.path",
                          suggestion="path lists seed and every axis")
    return {"axes": axes, "path": path}
