"""The one error type users see: a config or input problem, reported as one line.

The CLI prints ``str(error)`` and exits with status 2; no traceback unless asked for.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class GutlabError(Exception):
    """A user-facing error: where (file, key), what was wrong, and a suggestion."""

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        key: str | None = None,
        suggestion: str | None = None,
    ) -> None:
        self.message = message
        self.file = file
        self.key = key
        self.suggestion = suggestion
        super().__init__(str(self))

    def __str__(self) -> str:
        where = ": ".join(part for part in (self.file, self.key) if part)
        text = f"{where}: {self.message}" if where else self.message
        if self.suggestion:
            text += f" ({self.suggestion})"
        return text


class ConfigError(GutlabError):
    """A config that cannot be loaded: unknown key, bad value, bad formula."""


def did_you_mean(word: str, choices: Iterable[str], *, limit: int = 3) -> str | None:
    """A 'did you mean' hint naming the closest choices, or None if nothing is close."""
    close = difflib.get_close_matches(word, sorted(set(choices)), n=limit, cutoff=0.6)
    if not close:
        return None
    return "did you mean " + " or ".join(repr(c) for c in close) + "?"
