"""The one adapter to pygambit: solving a zero-sum game and writing a ``.nfg`` file.

Gambit's Python API is moving toward 17.x (labels only, no integer indexing of players), so
every pygambit call in gutlab is here; ``pygambit>=16.7,<17`` is pinned in pyproject.toml.
pygambit is imported when a mixed sub-game first reaches Gambit, not with this module: its
import (about 0.8 s, with scipy.stats and pandas) is wasted on episodes whose sub-games all
have saddle points and on methods that never solve a tree.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def _game(matrix: np.ndarray, title: str = "gutlab sub-game"):
    import pygambit as gbt

    return gbt.Game.from_arrays(matrix, -matrix, title=title)


def lp_solve(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gambit's linear-programming solver for two-player constant-sum games, in floats."""
    import pygambit as gbt

    game = _game(matrix)
    result = gbt.nash.lp_solve(game, rational=False)
    if not result.equilibria:
        raise RuntimeError("Gambit lp_solve returned no equilibrium")
    profile = result.equilibria[0]
    ally, adversary = game.players
    x = np.array([float(profile[s]) for s in ally.strategies])
    y = np.array([float(profile[s]) for s in adversary.strategies])
    return x, y


def to_nfg(
    matrix: np.ndarray,
    *,
    title: str,
    players: tuple[str, str] = ("ally", "adversary"),
    strategies: tuple[Sequence[str], Sequence[str]] | None = None,
) -> str:
    """The game as Gambit's ``.nfg`` text (opens in the Gambit GUI and command-line tools)."""
    game = _game(np.asarray(matrix, dtype=float), title=title)
    for player, label in zip(game.players, players, strict=True):
        player.label = label
    if strategies is not None:
        for player, labels in zip(game.players, strategies, strict=True):
            for strategy, label in zip(player.strategies, labels, strict=True):
                strategy.label = label
    return game.to_nfg()
