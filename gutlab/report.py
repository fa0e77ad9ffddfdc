"""Plain-text rendering of a solved tree, for ``gutlab solve`` and logs."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from gutlab.tree import Decision, GameTree, SubGame


def printable(text: str) -> str:
    """``text`` with each non-printable character escaped as ``repr`` writes it (``\\x1b``,
    ``\\u202e``): names and questions come from shared files and must not drive the terminal."""
    if text.isprintable():
        return text
    return "".join(char if char.isprintable() else repr(char)[1:-1] for char in text)


def _fmt(value: float) -> str:
    return f"{value:.6g}"


def format_matrix(matrix: np.ndarray, rows: Sequence[str], cols: Sequence[str]) -> str:
    """A labelled matrix, one ally strategy per row."""
    rows, cols = [printable(r) for r in rows], [printable(c) for c in cols]
    cells = [[_fmt(v) for v in row] for row in matrix]
    first = max(len(r) for r in rows)
    widths = [max(len(c), *(len(cells[g][k]) for g in range(len(rows))))
              for k, c in enumerate(cols)]
    lines = [" " * first + "  " + "  ".join(c.rjust(w) for c, w in zip(cols, widths,
                                                                       strict=True))]
    for name, row in zip(rows, cells, strict=True):
        lines.append(name.ljust(first) + "  " + "  ".join(v.rjust(w)
                                                         for v, w in zip(row, widths,
                                                                         strict=True)))
    return "\n".join(lines)


def _mix(names: Sequence[str], probabilities: np.ndarray) -> str:
    return ", ".join(f"{printable(n)} {p:.4f}"
                     for n, p in zip(names, probabilities, strict=True) if p > 0)


def format_subgame(sub: SubGame, question: str = "") -> str:
    """One sub-game: where it is, its matrix, its equilibrium and value."""
    where = printable(" > ".join(sub.path)) if sub.path else "root"
    goal = "ally maximises" if sub.objective == "max" else "ally minimises"
    kind = "pure saddle point" if sub.solution.pure else f"mixed ({sub.solution.solver})"
    head = f"level {sub.level!r} | given {where} | {goal}"
    if question:
        head += f" | {printable(question)}"
    return "\n".join([
        head,
        format_matrix(sub.matrix, sub.ally, sub.adversary),
        f"  equilibrium: {kind}; value {_fmt(sub.solution.value)}",
        f"  ally:      {_mix(sub.ally, sub.solution.ally)}",
        f"  adversary: {_mix(sub.adversary, sub.solution.adversary)}",
    ])


def format_decision(tree: GameTree, decision: Decision) -> str:
    """Every solved sub-game, the joint over the leaves, and the chosen path."""
    questions = {level.name: level.question for level in tree.levels}
    parts = [f"game {tree.name!r}: {len(decision.subgames)} sub-games solved"]
    parts += [format_subgame(sub, questions.get(sub.level, "")) for sub in decision.subgames]
    paths = [printable(" > ".join(path)) for path, _ in decision.leaves]
    width = max(len(path) for path in paths)
    joint = [f"  {path.ljust(width)}  {p:.6f}" for path, (_, p) in zip(paths, decision.leaves,
                                                                       strict=True)]
    parts.append("joint probability of each team strategy (chain rule):\n" + "\n".join(joint))
    chosen = printable(", ".join(f"{level}={name}" for level, name in decision.choice.items()))
    parts.append(f"team decision ({decision.rule}): {chosen} "
                 f"(joint probability {decision.probability:.6f})")
    return "\n\n".join(parts)
