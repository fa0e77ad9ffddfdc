"""Hydra's basic sweeper, checking one job per configuration rather than one per seed.

Before launching, Hydra's basic sweeper composes the config of every job in the parent process
to fail early; a paper sweep is a few configurations times ten seeds, and that serial
composition (about 0.2 s a job) left the workers idle for a fifth of a sweep. Seeds cannot
break composition, so composing each distinct set of the other overrides once keeps the early
failure and drops the wait. Select it with ``override /hydra/sweeper: gutlab`` (the presets in
``conf/experiment/`` do). (No ``from __future__ import annotations`` here: Hydra executes
plugin modules without registering them, and dataclasses then cannot resolve string types.)
"""


from collections.abc import Sequence
from dataclasses import dataclass

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper, BasicSweeperConf
from hydra.core.config_store import ConfigStore


@dataclass
class GutlabSweeperConf(BasicSweeperConf):
    _target_: str = "hydra_plugins.gutlab_sweeper.gutlab_sweeper.GutlabSweeper"


ConfigStore.instance().store(group="hydra/sweeper", name="gutlab", node=GutlabSweeperConf,
                             provider="gutlab")


class GutlabSweeper(BasicSweeper):
    """The basic sweeper; validation composes one job per distinct non-seed override set."""

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        distinct: dict[tuple[str, ...], Sequence[str]] = {}
        for overrides in batch:
            key = tuple(item for item in overrides if not item.startswith("seed="))
            distinct.setdefault(key, overrides)
        super().validate_batch_is_legal(list(distinct.values()))
