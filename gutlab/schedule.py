"""When deciders decide: the one rule every domain's deciders follow.

A *decider* is whoever decides together at a step (an Explore explorer group, the Explore
alien side, the Robotarium team; see :class:`gutlab.domain.Decider`), and inside a random or
GUT alien policy every single alien. The engine's episode loop (:class:`gutlab.domain.Episode`)
consults the deciders on every step; each keeps its last decision and decides afresh only when
:meth:`Schedule.due` says so:

- it has never decided;
- what it perceives changed, once its decision is ``throttle`` steps old (0 or 1: at once),
  or at once when the change is ``urgent`` (to or from idle, which costs no solve);
- its decision is ``every`` steps old (0: never), even though nothing changed.

Brief §5 [code]: decisions are "recomputed when the set of perceived aliens changes". The
Explore knobs: ``method.replan_every`` is the explorers' throttle,
``scenario.decisions.redecide_every`` their ``every``,
``scenario.decisions.alien_redecide_every`` the aliens' ``every``; the Robotarium's
``replan_every`` is the team's ``every``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

NEVER = 10**9
"""The age of a decision that was never made: older than any ``every`` or ``throttle``."""


@dataclass(frozen=True)
class Schedule:
    """A decider's re-decision rule (see the module docstring)."""

    every: int = 0
    throttle: int = 0

    def due(self, age: int | np.ndarray, changed: bool | np.ndarray,
            urgent: bool | np.ndarray = False) -> bool | np.ndarray:
        """Whether a decision ``age`` steps old is remade; elementwise for arrays.

        ``age`` is :data:`NEVER` for a decider that has not decided yet; ``changed``: what it
        perceives differs from what its decision was made on.
        """
        if type(age) is int and type(changed) is bool and type(urgent) is bool:
            # the Episode loop's scalar case, without numpy's cost on Python scalars
            return (age >= NEVER or (changed and (urgent or age >= self.throttle))
                    or bool(self.every and age >= self.every))
        age = np.asarray(age)
        due = (age >= NEVER) | (np.asarray(changed) & (np.asarray(urgent) | (age >= self.throttle)))
        if self.every:
            due = due | (age >= self.every)
        return bool(due) if due.ndim == 0 else due
