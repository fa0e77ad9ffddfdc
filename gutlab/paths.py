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


CONF_GROUP = "gutlab.conf"
"""The entry-point group through which an installed package ships its own ``conf/``: each
entry's value is an importable package that holds a ``conf/`` folder of game, scenario,
method and experiment files (e.g. ``pursuit = "gutlab_pursuit"``)."""
MAX_CONF_PACKAGES = 100
"""Most conf packages read (one per installed domain package; the examples install one)."""


def conf_packages() -> tuple[Path, ...]:
    """The ``conf/`` folders of the installed packages of :data:`CONF_GROUP`, by entry name.

    They join Hydra's search path after gutlab's own ``conf/`` (so a package cannot replace a
    built-in file) and their experiment presets join ``gutlab tables``/``figures``. Their
    files are data from strangers: :mod:`gutlab.config_guard` checks them exactly as those of
    a ``--config-dir``. A package is located without being imported.
    """
    from importlib import metadata
    from importlib.util import find_spec

    entries = sorted({(e.name, e.value) for e in metadata.entry_points(group=CONF_GROUP)})
    if len(entries) > MAX_CONF_PACKAGES:
        raise GutlabError(f"{len(entries)} packages declare {CONF_GROUP}, the limit is "
                          f"{MAX_CONF_PACKAGES}", suggestion="uninstall the ones not in use")
    folders: dict[Path, None] = {}
    for name, value in entries:
        # a top-level package only: finding ``a.b`` would import (run) ``a``
        try:
            spec = find_spec(value) if value.isidentifier() else None
        except (ImportError, ValueError):
            spec = None
        locations = list(spec.submodule_search_locations or []) if spec is not None else []
        found = [Path(p) / "conf" for p in locations if (Path(p) / "conf").is_dir()]
        if not found:
            raise GutlabError(f"entry point {name} = {value!r} of {CONF_GROUP} names no "
                              "installed top-level package with a conf/ folder",
                              suggestion="name a top-level package (no dots); reinstall "
                              "that package, or uninstall it")
        folders[found[0].resolve()] = None
    return tuple(folders)
