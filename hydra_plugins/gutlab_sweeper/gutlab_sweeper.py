"""gutlab's Hydra sweeper: experiment presets as data, every job checked before any runs.

An experiment preset (``conf/experiment/<name>.yaml``) is a data file like any other: it names
the sweep's ``axes`` (config keys and their values), its ``trials`` and the ``path`` of each
row's folder below ``results/runs/<name>/``. This sweeper, the root config's default, turns
that into Hydra's sweep: the seeds ``0 .. trials-1`` outermost (so long and short episodes
interleave), then the axes in their order; a command-line value of an axis replaces the
preset's. Each job gets its row folder as a literal ``hydra.sweep.subdir``.

Before launching it composes one job per distinct configuration (seeds cannot break
composition) and runs gutlab's own checks on it, the ones ``gutlab validate`` runs, so a
sweep fails before its first job, not in its hundredth. While the launcher runs, a progress
line counts the rows that appear (any launcher: local cores, Slurm, Ray), skips included.
(No ``from __future__ import annotations`` here: Hydra executes plugin modules without
registering them, and dataclasses then cannot resolve string types.)
"""

import os
import re
from collections.abc import Sequence
from dataclasses import dataclass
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
        """Hydra's basic sweep, with every job checked first and a progress line per batch."""
        from hydra.core.override_parser.overrides_parser import OverridesParser

        from gutlab.jobs import SweepProgress

        parser = OverridesParser.create(config_loader=self.hydra_context.config_loader)
        overrides = parser.parse_overrides([*self._parse_config(), *arguments])
        self.overrides = self.split_arguments(overrides, self.max_batch_size)
        returns: list = []
        if os.environ.get("GUTLAB_VALIDATE_ONLY") == "1":  # gutlab validate -m: check, run none
            while not self.is_done():
                self.validate_batch_is_legal(self.get_job_batch())
            return returns
        sweep_dir = Path(self.sweep_dir)
        sweep_dir.mkdir(parents=True, exist_ok=True)
        OmegaConf.save(self.config, sweep_dir / "multirun.yaml")
        name = str(OmegaConf.select(self.config, "experiment.name") or "sweep")
        first = 0
        while not self.is_done():
            batch = self.get_job_batch()
            self.validate_batch_is_legal(batch)
            folders = [sweep_dir / job[-1].split("=", 1)[1] for job in batch]
            with SweepProgress(name, folders):
                results = self.launcher.launch(batch, initial_job_idx=first)
            for result in results:
                _ = result.return_value  # raises if the job failed
            first += len(batch)
            returns.append(results)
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
        """Compose one job per distinct non-seed override set and run gutlab's checks on it."""
        from gutlab.jobs import check_job

        distinct: dict[tuple[str, ...], Sequence[str]] = {}
        for overrides in batch:
            key = tuple(item for item in overrides
                        if not item.startswith(("seed=", "hydra.sweep.subdir=")))
            distinct.setdefault(key, overrides)
        loader = self.hydra_context.config_loader
        for overrides in distinct.values():
            check_job(loader.load_sweep_config(self.config, list(overrides)))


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
