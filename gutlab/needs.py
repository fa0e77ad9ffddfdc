"""The agent needs hierarchy (brief §1): five levels of expected feature utilities.

Each level's need is the expectation of its feature utilities, Σ_i u_i · P(u_i | ...), where
the probabilities are conditioned on the level below; the caller supplies them already
conditioned. A team's need at a level is the sum over its agents, which is what a GUT level's
payoff matrix holds. Another agent is an adversary when its presence raises an agent's needs,
friendly when it lowers them, neutral otherwise.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from enum import StrEnum

import numpy as np

from gutlab.errors import GutlabError

NEED_LEVELS = ("safety", "basic", "capability", "teaming", "learning")
"""Ordered from the bottom of the hierarchy (N_s) to the top (N_l)."""


class Relation(StrEnum):
    """How another agent relates to an agent, by the change it makes to its needs."""

    ADVERSARY = "adversary"
    FRIENDLY = "friendly"
    NEUTRAL = "neutral"


def expected_need(utilities: Sequence[float], probabilities: Sequence[float]) -> float:
    """One level's need: Σ_i u_i · P(u_i), probabilities already conditioned on the level below."""
    u = np.asarray(utilities, dtype=float)
    p = np.asarray(probabilities, dtype=float)
    if u.shape != p.shape:
        raise GutlabError(f"{u.size} utilities but {p.size} probabilities")
    if (p < 0).any() or (p > 1).any():
        raise GutlabError("need probabilities must lie in [0, 1]")
    return float(u @ p)


def agent_needs(
    features: Mapping[str, tuple[Sequence[float], Sequence[float]]],
) -> dict[str, float]:
    """Needs per level for one agent from ``{level: (utilities, probabilities)}``.

    Levels not given count as 0; an unknown level name is an error.
    """
    unknown = set(features) - set(NEED_LEVELS)
    if unknown:
        raise GutlabError(f"unknown needs level {sorted(unknown)[0]!r}; "
                          f"levels: {', '.join(NEED_LEVELS)}")
    return {
        level: expected_need(*features[level]) if level in features else 0.0
        for level in NEED_LEVELS
    }


def team_needs(agents: Iterable[Mapping[str, float]]) -> dict[str, float]:
    """The team's needs: the per-level sum over its agents (N_e = Σ_i N_i)."""
    total = dict.fromkeys(NEED_LEVELS, 0.0)
    for needs in agents:
        for level, value in needs.items():
            if level not in total:
                raise GutlabError(f"unknown needs level {level!r}")
            total[level] += float(value)
    return total


def total_need(needs: Mapping[str, float]) -> float:
    """N_j as one number: the levels' needs added up."""
    return float(sum(needs.values()))


def classify(with_other: float, without_other: float, *, tolerance: float = 1e-12) -> Relation:
    """Relation of another agent from N(ψ ∪ other, T) − N(ψ, T): > 0 adversary, < 0 friendly."""
    change = with_other - without_other
    if change > tolerance:
        return Relation.ADVERSARY
    if change < -tolerance:
        return Relation.FRIENDLY
    return Relation.NEUTRAL
