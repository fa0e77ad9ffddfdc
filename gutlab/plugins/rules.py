"""Built-in rules that pick the executed root-to-leaf path from the tree's joint distribution.

A rule gets the joint probabilities of the leaves in depth-first, declaration order and the
job's random generator, and returns the index of the chosen leaf.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def most_probable(joint: Sequence[float], rng: np.random.Generator | None) -> int:
    """MAP: the most probable path (ties go to the first declared); the paper's rule."""
    return int(np.argmax(np.asarray(joint)))


def sample(joint: Sequence[float], rng: np.random.Generator | None) -> int:
    """Draw a path from the joint distribution with the job's generator."""
    if rng is None:
        raise ValueError("the 'sample' rule needs the job's random generator")
    p = np.asarray(joint, dtype=float)
    return int(rng.choice(len(p), p=p / p.sum()))


def first_nonzero(joint: Sequence[float], rng: np.random.Generator | None) -> int:
    """The authors' Unity behaviour: at every level the first strategy with non-zero weight.

    Leaves are listed depth-first in declaration order with zero-weight branches pruned, so
    the first leaf is exactly that path. For comparison only.
    """
    return 0
