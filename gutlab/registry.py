"""Plugin registries: one per kind, resolving the names written in YAML to code.

Built-in plugins live in ``gutlab/plugins/`` and are declared as entry points in
``pyproject.toml`` (group ``gutlab.<kind>``), exactly as a third-party package declares its own;
a registry reads its group the first time it is asked for a name. Code may also register
directly with the ``@REGISTRIES["kind"].register("name.v1")`` decorator.

Names may carry a version suffix (``nearest.v1``, ``nearest.v2``); asking for the bare name
gives the highest version.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator
from importlib import metadata
from typing import Any

from gutlab.errors import GutlabError, did_you_mean

KINDS = ("helper", "solver", "rule", "method", "alien_policy", "predictor", "domain")
"""The kinds of plugin; each has the entry-point group ``gutlab.<kind>``."""

_NAME = re.compile(r"^[a-z][a-z0-9_]*(\.v[0-9]+)?$")


class PluginError(GutlabError):
    """An unknown, duplicate or badly named plugin."""


def _split_version(name: str) -> tuple[str, int]:
    base, _, version = name.partition(".v")
    return base, int(version) if version else 0


class Registry:
    """Named plugins of one kind."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self.group = f"gutlab.{kind}"
        self._items: dict[str, Any] = {}
        self._sources: dict[str, str] = {}
        self._pending: dict[str, metadata.EntryPoint] = {}
        self._scanned = False

    def register(self, name: str, obj: Any = None, *, source: str = "code") -> Any:
        """Register ``obj`` under ``name``; without ``obj``, return a decorator."""
        if obj is None:
            return lambda target: self.register(name, target, source=source)
        if not _NAME.match(name):
            raise PluginError(
                f"bad {self.kind} name {name!r}",
                suggestion="use lower_case letters, digits and _, optionally ending in .vN",
            )
        self._scan()
        if name in self._items or name in self._pending:
            raise PluginError(
                f"{self.kind} {name!r} is registered twice "
                f"(first by {self._source_of(name)}, again by {source})",
                suggestion="give one of them a new name or a new version suffix",
            )
        self._items[name] = obj
        self._sources[name] = source
        return obj

    def get(self, name: str) -> Any:
        """The plugin called ``name``; a bare name gives its highest version."""
        self._scan()
        resolved = self.resolve(name)
        if resolved in self._pending:
            entry = self._pending[resolved]
            try:
                loaded = entry.load()
            except Exception as error:  # noqa: BLE001 - any import failure of a plugin
                raise PluginError(f"{self.kind} {resolved!r} (entry point {entry.value}) "
                                  f"cannot be loaded: {type(error).__name__}: {error}",
                                  suggestion="check that its package is installed") from error
            del self._pending[resolved]
            self._items[resolved] = loaded
            self._sources[resolved] = f"entry point {entry.value}"
        return self._items[resolved]

    def resolve(self, name: str) -> str:
        """The full (versioned) name that ``name`` stands for, or a PluginError."""
        self._scan()
        known = self.names()
        if name in known:
            return name
        versions = [n for n in known if _split_version(n)[0] == name and "." in n]
        if versions:
            return max(versions, key=lambda n: _split_version(n)[1])
        bases = {_split_version(n)[0] for n in known}
        hint = did_you_mean(name, list(known) + list(bases))
        available = ", ".join(known) if known else "none"
        raise PluginError(
            f"unknown {self.kind} {name!r}; available: {available}",
            suggestion=hint or f"`gutlab list {self.kind}` shows them",
        )

    def names(self) -> list[str]:
        """Every registered name, sorted."""
        self._scan()
        return sorted({*self._items, *self._pending})

    def describe(self, name: str) -> str:
        """A one-line description: the first docstring line of the plugin."""
        obj = self.get(name)
        doc = (getattr(obj, "__doc__", None) or "").strip().splitlines()
        return doc[0] if doc else ""

    def _source_of(self, name: str) -> str:
        if name in self._pending:
            return f"entry point {self._pending[name].value}"
        return self._sources.get(name, "code")

    def _scan(self) -> None:
        """Read this kind's entry-point group once (built-ins and third-party alike)."""
        if self._scanned:
            return
        self._scanned = True
        seen: dict[str, str] = {}
        for entry in metadata.entry_points(group=self.group):
            if seen.get(entry.name) == entry.value:
                continue  # the same distribution seen twice on sys.path
            if not _NAME.match(entry.name):
                raise PluginError(f"bad {self.kind} name {entry.name!r} in entry point "
                                  f"{entry.value}")
            if entry.name in seen or entry.name in self._items:
                raise PluginError(
                    f"{self.kind} {entry.name!r} is registered twice "
                    f"({seen.get(entry.name) or self._sources.get(entry.name)} and {entry.value})",
                    suggestion="uninstall one of the packages or rename its entry point",
                )
            seen[entry.name] = entry.value
            self._pending[entry.name] = entry

    def __contains__(self, name: str) -> bool:
        try:
            self.resolve(name)
        except PluginError:
            return False
        return True

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())


REGISTRIES: dict[str, Registry] = {kind: Registry(kind) for kind in KINDS}


def registry(kind: str) -> Registry:
    """The registry of one kind, with a did-you-mean error for an unknown kind."""
    try:
        return REGISTRIES[kind]
    except KeyError:
        raise PluginError(
            f"unknown plugin kind {kind!r}; kinds: {', '.join(KINDS)}",
            suggestion=did_you_mean(kind, KINDS),
        ) from None


def register(kind: str, name: str) -> Callable[[Any], Any]:
    """Decorator: ``@register("helper", "poisson_mean.v1")``."""
    return registry(kind).register(name)
