"""Hydra's composition without two of its deep copies and a config it builds for nothing: the
same configs, made faster.

A sweep job's composition spent about a quarter of its time in two ``copy.deepcopy`` calls
that copy what no one else holds:

- each composition's config repository is a deep copy of the loader's, so that the search
  path it adds leaves the loader's list of sources alone. Deep-copying Hydra's structured
  config source copies Hydra's whole ``ConfigStore`` with it (about 6 ms), though a source
  only reads the store, through ``ConfigStore.load``, which copies what it returns. The
  sources Hydra makes for a composition's search path read the one ``ConfigStore`` too.
  With :func:`install`, a copy of that source reads the same store.
- each loaded file is copied again as it is embedded under its package
  (``ConfigLoaderImpl._embed_result_config``). :func:`embedded` does what Hydra's does, with
  :func:`gutlab.configcopy.copied` for ``copy.deepcopy``: the same tree, four times faster.

And one config it builds for nothing: every file's defaults list gets a config of the choices
known so far (``defaults_list._create_interpolation_map``), read only to resolve an entry
spelt as an interpolation (``- db: ${choice}``), which the defaults lists of gutlab's files
cannot hold. :func:`interpolation_map` builds it only for a list that has such an entry.

:func:`install` puts the three in place for the current process (Hydra 1.3, whose code these
follow; see ``tests/test_composition.py``).
"""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING, Any

from hydra._internal import defaults_list
from hydra._internal.config_loader_impl import ConfigLoaderImpl
from omegaconf import OmegaConf, flag_override

from gutlab.configcopy import copied

if TYPE_CHECKING:
    from hydra._internal.core_plugins.structured_config_source import StructuredConfigSource
    from hydra.plugins.config_source import ConfigResult

HYDRAS_EMBED = ConfigLoaderImpl.__dict__["_embed_result_config"].__func__
"""Hydra's own ``_embed_result_config`` (the tests compare :func:`embedded` with it)."""
HYDRAS_INTERPOLATION_MAP = defaults_list._create_interpolation_map
"""Hydra's own ``_create_interpolation_map`` (:func:`interpolation_map` calls it)."""


def _shared_store_copy(source: StructuredConfigSource, memo: dict[int, Any]
                       ) -> StructuredConfigSource:
    """A (deep) copy of Hydra's structured config source that reads the same ConfigStore
    (anything else it holds copied)."""
    made = copy.copy(source)
    for name, value in vars(source).items():
        if name != "store":
            setattr(made, name, copy.deepcopy(value, memo))
    return made


def embedded(ret: ConfigResult, package_override: str | None) -> ConfigResult:
    """``ConfigLoaderImpl._embed_result_config``: the loaded config ``ret`` under its package
    (``package_override`` if given, else its header's), a copy of it placed there."""
    package = ret.header["package"] if package_override is None else package_override
    if package is not None and package != "":
        cfg = OmegaConf.create()
        with flag_override(cfg, "no_deepcopy_set_nodes", True):  # (the copy is made here)
            OmegaConf.update(cfg, package, copied(ret.config), merge=False)
        ret = copy.copy(ret)
        ret.config = cfg
    return ret


def interpolation_map(overrides: Any, defaults: list[Any], self_added: bool) -> Any:
    """Hydra's ``_create_interpolation_map`` where an entry of ``defaults`` is an
    interpolation; None where none is (Hydra resolves only the entries that are, with it)."""
    try:
        needed = any(default.is_interpolation() for default in defaults)
    except Exception:  # noqa: BLE001 - whatever Hydra makes of such an entry, it makes below
        needed = True
    return HYDRAS_INTERPOLATION_MAP(overrides, defaults, self_added) if needed else None


def install() -> None:
    """Compose with structured sources copied by :func:`_shared_store_copy`, files embedded
    by :func:`embedded` and defaults lists resolved with :func:`interpolation_map`, in this
    process. (Hydra's repository finds its schema source by the class's name, so the copy is
    a method of Hydra's class, not a subclass.) A process without it (a Submitit worker
    composing its job again) composes the same configs with Hydra's own code."""
    from hydra._internal.sources_registry import SourcesRegistry
    from hydra.core.plugins import Plugins

    Plugins.instance()  # its scan runs Hydra's source modules again: their classes are new
    SourcesRegistry.instance().resolve("structured").__deepcopy__ = _shared_store_copy
    ConfigLoaderImpl._embed_result_config = staticmethod(embedded)
    defaults_list._create_interpolation_map = interpolation_map
