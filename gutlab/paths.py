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


def config_file(group: str, name: str, *, prefix: str = "") -> Path:
    """``conf/<group>/<name>.yaml``, or ``name`` itself when it is a path to a YAML file.

    ``prefix`` is prepended to a bare name that lacks it (``1v1`` -> ``robotarium_1v1``) and
    limits the suggestions. An unknown name is a ConfigError listing the closest names.
    """
    from gutlab.errors import ConfigError, did_you_mean

    if name.endswith((".yaml", ".yml")) or "/" in name:
        path = Path(name)
        if not path.is_file():
            raise ConfigError(f"no {group} file {name!r}", key=group)
        return path
    folder = config_dir() / group
    stem = name if name.startswith(prefix) else f"{prefix}{name}"
    path = folder / f"{stem}.yaml"
    if not path.is_file():
        names = sorted(p.stem for p in folder.glob(f"{prefix}*.yaml"))
        raise ConfigError(f"unknown {group} {name!r}", key=group,
                          suggestion=did_you_mean(stem, names)
                          or f"available: {', '.join(names)}")
    return path
