"""The pursuers' methods (brief §6), ``gutlab.method`` plugins of the ``pursuit`` profile.

- ``pursuit_pp`` and ``pursuit_cb``: the baselines, no game and no formation; every pursuer
  applies one approach law to the evader itself.
- ``pursuit_gut``: the two-level tree (formation, then approach toward its slot), re-solved
  every ``decide_every`` steps; the path the rule picks is executed.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from gutlab.errors import ConfigError, GutlabError, did_you_mean

APPROACHES = ("pp", "cb")
"""The approach laws (brief §4): pure pursuit, constant bearing."""
FORMATIONS = ("circle", "semicircle")
"""The formations (brief §3); ``none``: the baselines chase the evader itself."""
COMMON_KEYS = ("name", "profile", "description")


class Baseline:
    """A baseline: every pursuer applies the ``approach`` law to the evader (brief §6)."""

    profile = "pursuit"
    needs_game = False

    def __init__(self, approach: str, doc: str) -> None:
        self.approach = approach
        self.defaults: Mapping[str, Any] = {}
        self.__doc__ = doc  # what `gutlab list method` shows


class Gut:
    """GUT (brief §2): level 1 picks the formation, level 2 the approach toward its slot."""

    profile = "pursuit"
    needs_game = True
    defaults: Mapping[str, Any] = {"rule": "map"}


PP = Baseline("pp", "PP (brief §6): every pursuer heads straight at the evader.")
CB = Baseline("cb", "CB (brief §6): every pursuer holds its line-of-sight bearing to the evader.")
GUT = Gut()


@dataclass(frozen=True)
class MethodSpec:
    """A checked method file: its plugin and parameters."""

    name: str
    plugin: Baseline | Gut
    params: dict[str, Any]


def method_spec(mapping: Mapping[str, Any], *, source: str) -> MethodSpec:
    """Check a method mapping (``conf/method/pursuit_*.yaml``)."""
    from gutlab.registry import PluginError, registry

    name = mapping.get("name") if isinstance(mapping, Mapping) else None
    if not isinstance(name, str):
        raise ConfigError("a method is a mapping with a 'name' key", file=source, key="name",
                          suggestion="name: pursuit_gut")
    try:
        plugin = registry("method").get(name)
    except PluginError as error:
        raise ConfigError(error.message, file=source, key="name",
                          suggestion=error.suggestion) from None
    if not isinstance(plugin, Baseline | Gut):
        raise ConfigError(f"method {name!r} is not a pursuit method", file=source, key="name",
                          suggestion="pursuit_gut, pursuit_cb or pursuit_pp")
    defaults = dict(plugin.defaults or {})
    allowed = (*COMMON_KEYS, *defaults)
    for key in mapping:
        if key not in allowed:
            raise ConfigError(f"unknown key {key!r} for method {name!r}", file=source,
                              key=str(key), suggestion=did_you_mean(str(key), allowed)
                              or f"allowed keys: {', '.join(allowed)}")
    params = {**defaults, **{k: v for k, v in mapping.items() if k in defaults}}
    if "rule" in params:
        try:
            registry("rule").resolve(str(params["rule"]))
        except GutlabError as error:
            raise ConfigError(error.message, file=source, key="rule",
                              suggestion=error.suggestion) from None
    return MethodSpec(name, plugin, params)
