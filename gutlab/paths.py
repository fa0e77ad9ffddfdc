"""Where gutlab's built-in configs live: the one place that knows the layout on disk."""

from __future__ import annotations

from pathlib import Path

from gutlab.errors import GutlabError


def config_dir() -> Path:
    """The built-in config root (``conf/`` beside the package in a source checkout)."""
    here = Path(__file__).resolve().parent
    for candidate in (here.parent / "conf", here / "conf"):
        if (candidate / "config.yaml").is_file():
            return candidate
    raise GutlabError(f"cannot find gutlab's conf/ directory next to {here}",
                      suggestion="install gutlab from a source checkout: pip install -e .")
