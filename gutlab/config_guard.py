"""Config files are data: the checks every YAML file passes before Hydra or OmegaConf reads it.

Game, scenario, method and experiment files are shared between researchers like a paper's
supplementary material, so gutlab reads them as data from strangers. Hydra would let such a
file run code (``hydra.callbacks.x._target_``), rewrite any global key (``# @package
_global_``), or exhaust memory through YAML aliases ("billion laughs"). Before Hydra sees a
file, :func:`check_config_text` checks its text, without running or expanding anything:

- size at most :data:`MAX_CONFIG_BYTES`, nesting at most :data:`MAX_CONFIG_DEPTH`, and at most
  :data:`MAX_CONFIG_NODES` nodes once every alias is expanded (counted, never expanded);
- only the plain YAML types (mappings, lists, strings, numbers, booleans, null): no tags such
  as ``!!python/object/apply``, no complex keys, no duplicate keys;
- no Hydra header directive (``# @package ...``), no ``hydra:`` key, no key spelt like an
  OmegaConf/Hydra instruction (``_target_``, ``_args_``, ``_partial_``, any ``_name_``), no
  YAML merge key (``<<``, which would bring such keys in unseen);
- a ``defaults`` list may only name other files of the same group (``- explore_base``) and
  ``_self_``; a scenario or a method may also pick its game
  (``- override /game@_global_.game: NAME``), which only selects another file of the ``game``
  group, itself checked the same way (a scenario and a method picking different games are
  refused by :mod:`gutlab.jobs` unless the command line says ``game=``);
- no interpolations (``${...}``): a resolver call (``${oc.env:HOME}``) reads the machine, and
  references to collections double in size at each step when resolved (an "interpolation
  bomb"); a config file writes its values out.

:func:`install` puts the check in front of Hydra's file and package config sources for the
current process; the sources are pickled by class into sweep workers (joblib, submitit, Ray),
so jobs composed there are checked too. gutlab's own root ``conf/config.yaml`` is the one
trusted file: it configures Hydra itself.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path
from typing import Any

from gutlab.errors import ConfigError

MAX_CONFIG_BYTES = 64 << 10
"""Largest config file read (64 KiB); the paper's largest file is about 6 KB. Kept this low
because Hydra's composition of a file takes time in proportion to its values."""
MAX_CONFIG_DEPTH = 40
"""Deepest nesting of mappings and lists in a file; the paper's files nest 4 deep."""
MAX_CONFIG_NODES = 10_000
"""Most YAML values in a file with every alias expanded; the paper's largest has about 400."""
MAX_CACHED_CONFIGS = 1024
"""Checked and parsed config files one process keeps (:func:`_checked_result`), keyed on
their text: a sweep composes every job from the same few dozen files (the paper's: about
30, Hydra's own included)."""
MAX_CACHED_TEXT = 512 * 1024
"""Total characters of config text the cache of checked files holds (:func:`_checked_result`;
a file alone larger than this is checked every time, never kept). A parsed file costs about a
hundred times its text (7 MB for a 57 KB file of 9,500 values), so this bounds the cache near
60 MB whatever a stranger's config directory holds; the paper's files total about 60 KB."""

USER_GROUPS = ("game", "scenario", "method", "experiment")
"""The config groups a file may belong to; anything else in a config directory is refused."""

NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]*\Z")
"""A config file name as a defaults entry or group choice may spell it."""

_PLAIN_TAGS = frozenset(f"tag:yaml.org,2002:{t}" for t in
                        ("str", "int", "float", "bool", "null", "map", "seq"))
_INSTRUCTION_KEY = re.compile(r"_.*_\Z")
_RESOLVER = re.compile(r"\$\{\s*[^{}:]*:")
GAME_PICKERS = ("scenario", "method")
"""The groups whose files may pick the job's game (a command-line ``game=`` still wins): a
world its own tree (the Robotarium scenarios), a method an ablation's tree (``gut_fc_brief``).
When both pick, the method's pick wins (it comes later in the root defaults)."""

_GAME_CHOICE = re.compile(r"override\s+/game@_global_\.game\Z")


def check_config_text(text: str, *, file: str, group: str | None) -> None:
    """Refuse a config file that is more than data (see the module docstring); one line each."""
    import yaml

    if len(text.encode("utf-8", "surrogatepass")) > MAX_CONFIG_BYTES:
        raise ConfigError(f"the file is larger than {MAX_CONFIG_BYTES} bytes", file=file,
                          suggestion="config files are small data files; split it up")
    _check_header(text, file)
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml when present: faster
    try:
        _check_events(yaml.parse(text, Loader=loader), file)
        root = yaml.compose(text, Loader=loader)
    except yaml.YAMLError as error:
        raise ConfigError(f"not valid YAML: {_yaml_problem(error)}", file=file) from None
    if root is None:
        return
    if not isinstance(root, yaml.MappingNode):
        raise ConfigError("the file must be a mapping of keys to values", file=file)
    _check_tree(root, file, group)


@functools.cache
def data_loader() -> type:
    """The YAML loader of every reader of a config file's data (Hydra's loads, the games files
    pick, presets, scenarios, defaults lists): OmegaConf's own rules (its scalar types, such
    as ``1e3`` a float; its refusal of duplicate keys; no timestamps), so that a file reads
    alike wherever it is read, as Hydra composes it; on libyaml's parser where present, the
    parser the checks use (PyYAML's pure-Python scanner refuses a tab between tokens that
    YAML and libyaml allow: ``a: 1<tab># c``). Without libyaml, OmegaConf's class itself."""
    import yaml
    from omegaconf._utils import get_yaml_loader

    if not getattr(yaml, "__with_libyaml__", False):
        return get_yaml_loader()
    from yaml.constructor import SafeConstructor
    from yaml.cyaml import CParser
    from yaml.resolver import Resolver

    class Loader(CParser, get_yaml_loader()):
        def __init__(self, stream) -> None:  # (as yaml.CSafeLoader's)
            CParser.__init__(self, stream)
            SafeConstructor.__init__(self)
            Resolver.__init__(self)

    return Loader


def read_yaml(text: str, *, file: str) -> Any:
    """The data of a checked config file's text (:func:`data_loader`); bad YAML in one line."""
    import yaml

    try:
        return yaml.load(text, Loader=data_loader())
    except yaml.YAMLError as error:
        raise ConfigError(f"not valid YAML: {_yaml_problem(error)}", file=file) from None


def check_config_file(path: Path, *, group: str | None) -> str:
    """Read and check ``path``; return its text (for a caller that then loads it)."""
    text = check_config_file_raw(Path(path))
    check_config_text(text, file=str(path), group=group)
    return text


def _yaml_problem(error: Exception) -> str:
    problem = getattr(error, "problem", None) or str(error).splitlines()[0]
    mark = getattr(error, "problem_mark", None)
    if mark is not None:
        return f"{problem} at line {mark.line + 1}, column {mark.column + 1}"
    return str(problem)


def _check_header(text: str, file: str) -> None:
    for number, line in enumerate(text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if not stripped.startswith("#"):
            return
        if re.match(r"#\s*@", stripped):
            raise ConfigError(f"line {number}: header directive {stripped[:40]!r} is not "
                              "allowed", file=file,
                              suggestion="a config file's keys stay in its own group; remove "
                                         "the line")


def _check_events(events, file: str) -> None:
    """Depth, tags and the expanded size, from the event stream (no recursion, no expansion)."""
    import yaml

    sizes: dict[str, int] = {}  # anchor -> expanded node count
    stack: list[list] = []      # open collections: [anchor, node count]
    total = 0
    for event in events:
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            _check_tag(event, file)
            stack.append([event.anchor, 1])
            if len(stack) > MAX_CONFIG_DEPTH:
                raise ConfigError(f"nesting deeper than {MAX_CONFIG_DEPTH} levels at line "
                                  f"{event.start_mark.line + 1}", file=file)
            continue
        if isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            anchor, count = stack.pop()
            if anchor is not None:
                sizes[anchor] = count
            size = count
        elif isinstance(event, yaml.ScalarEvent):
            _check_tag(event, file)
            size = 1
            if event.anchor is not None:
                sizes[event.anchor] = 1
        elif isinstance(event, yaml.AliasEvent):
            if event.anchor not in sizes:
                raise ConfigError(f"alias *{event.anchor} at line {event.start_mark.line + 1} "
                                  "refers to a collection that contains it", file=file)
            size = sizes[event.anchor]
        else:
            continue
        if stack:
            stack[-1][1] += size
        else:
            total += size
        if sum(frame[1] for frame in stack[:1]) + total > MAX_CONFIG_NODES:
            raise ConfigError(f"more than {MAX_CONFIG_NODES} values once its aliases are "
                              "expanded", file=file,
                              suggestion="YAML aliases (*name) copy what they refer to; "
                                         "write the values out")


def _check_tag(event, file: str) -> None:
    tag = event.tag
    if tag is None or tag == "!" or tag in _PLAIN_TAGS:
        return
    raise ConfigError(f"YAML tag {tag[:60]!r} at line {event.start_mark.line + 1} is not "
                      "allowed", file=file,
                      suggestion="config files hold plain mappings, lists, strings and numbers")


def _check_tree(root, file: str, group: str | None) -> None:
    import yaml

    seen: set[int] = set()
    todo = [(root, "")]
    while todo:
        node, path = todo.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        if isinstance(node, yaml.ScalarNode):
            _check_scalar(node, path, file)
        elif isinstance(node, yaml.SequenceNode):
            todo.extend((item, f"{path}[{i}]") for i, item in enumerate(node.value))
        else:
            keys: set[str] = set()
            for key_node, value in node.value:
                key = _key_of(key_node, path, file)
                where = f"{path}.{key}" if path else key
                if key in keys:
                    raise ConfigError(f"duplicate key (line {key_node.start_mark.line + 1})",
                                      file=file, key=where,
                                      suggestion="each key may appear once in a mapping")
                keys.add(key)
                if key == "<<":
                    raise ConfigError("YAML merge keys (<<) are not allowed", file=file,
                                      key=where, suggestion="write the keys out")
                if _INSTRUCTION_KEY.match(key):
                    raise ConfigError(f"keys spelt like {key!r} are Hydra/OmegaConf "
                                      "instructions, not data", file=file, key=where,
                                      suggestion="rename the key")
                if node is root and key == "hydra":
                    raise ConfigError("a config file cannot set Hydra's settings", file=file,
                                      key=where,
                                      suggestion="pass hydra.* overrides on the command line")
                if node is root and key == "defaults":
                    _check_defaults(value, file, group)
                    continue
                todo.append((value, where))


def _key_of(node, path: str, file: str) -> str:
    import yaml

    if not isinstance(node, yaml.ScalarNode):
        raise ConfigError(f"a key at line {node.start_mark.line + 1} is not a plain name",
                          file=file, key=path or None, suggestion="keys are names")
    return str(node.value)


def _check_scalar(node, path: str, file: str) -> None:
    value = node.value
    if "${" not in value:
        return
    kind = "calls a resolver" if _RESOLVER.search(value) else "is not allowed"
    raise ConfigError(f"interpolation {value[:60]!r} {kind}", file=file, key=path or None,
                      suggestion="config files are data: write the value out")


def game_pick(path: str) -> str | None:
    """The game a checked scenario or method file picks in its own defaults list (``-
    override /game@_global_.game: NAME``), or None (no pick, or not a file here)."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, ValueError):
        return None
    return _pick_in(text) if len(text) <= MAX_CONFIG_BYTES else None  # (checked at load)


@functools.lru_cache(maxsize=256)
def _pick_in(text: str) -> str | None:
    import yaml

    try:
        data = yaml.load(text, Loader=data_loader())
    except yaml.YAMLError:
        return None
    for entry in (data.get("defaults") or []) if isinstance(data, dict) else []:
        if isinstance(entry, dict) and len(entry) == 1:
            (key, value), = entry.items()
            if isinstance(key, str) and _GAME_CHOICE.match(key.strip()):
                return str(value)
    return None


def _is_name(node) -> bool:
    """A scalar YAML reads as a string: ``explore``, not ``null``, ``true``, ``1`` or ``1e3``
    (which :data:`NAME` would match as text, and Hydra would then refuse without a file)."""
    import yaml

    if not isinstance(node, yaml.ScalarNode) or node.tag != "tag:yaml.org,2002:str":
        return False
    if node.style:  # quoted (libyaml gives a plain scalar the style "", PyYAML None)
        return True
    # a plain scalar as OmegaConf's loader reads it (it takes 1e3 for a float, PyYAML not)
    return (_omegaconf_resolver().resolve(yaml.ScalarNode, node.value, (True, False))
            == "tag:yaml.org,2002:str")


@functools.cache
def _omegaconf_resolver():
    """An instance of :func:`data_loader`'s class, for OmegaConf's tag resolution."""
    return data_loader()("")


def _check_defaults(node, file: str, group: str | None) -> None:
    import yaml

    allowed = ("a defaults entry may only name another file of this group (- explore_base) "
               "or _self_" + (f"; a {group} may pick its game with "
                              "- override /game@_global_.game: NAME" if group in GAME_PICKERS
                              else ""))
    if not isinstance(node, yaml.SequenceNode):
        raise ConfigError("defaults must be a list", file=file, key="defaults",
                          suggestion=allowed)
    game_choices = 0
    for index, item in enumerate(node.value):
        key = f"defaults[{index}]"
        if _is_name(item) and (item.value == "_self_" or NAME.match(item.value)):
            continue
        if (group in GAME_PICKERS and isinstance(item, yaml.MappingNode) and len(item.value) == 1
                and isinstance(item.value[0][0], yaml.ScalarNode)
                and _is_name(item.value[0][1])
                and _GAME_CHOICE.match(item.value[0][0].value.strip())
                and NAME.match(item.value[0][1].value)):
            game_choices += 1
            if game_choices > 1:
                raise ConfigError(f"a {group} picks its game once", file=file, key=key,
                                  suggestion="keep one override /game@_global_.game entry")
            continue
        shown = item.value if isinstance(item, yaml.ScalarNode) else "a mapping"
        raise ConfigError(f"entry {str(shown)[:60]!r} is not allowed", file=file, key=key,
                          suggestion=allowed)


# -- Hydra ----------------------------------------------------------------------------------


def _group_of(config_path: str) -> str | None:
    parts = Path(config_path).parts
    return parts[0] if len(parts) > 1 else None


def _check_source_file(provider: str, config_path: str, text: str, shown: str,
                       trusted: bool = False) -> None:
    group = _group_of(config_path)
    if provider == "hydra":
        return  # Hydra's own package configs
    if group is None:
        if trusted and Path(config_path).stem == "config":
            return  # gutlab's root config.yaml: it configures Hydra itself
        raise ConfigError("a config directory may hold only files of the groups "
                          f"{', '.join(USER_GROUPS)}", file=shown,
                          suggestion="move it into one of those folders")
    if group not in USER_GROUPS:
        raise ConfigError(f"files of the group {group!r} cannot come from a config directory",
                          file=shown, suggestion="choose Hydra's settings on the command line "
                                                 "(e.g. hydra/launcher=joblib)")
    check_config_text(text, file=shown, group=group)


def _is_builtin_root(folder: str) -> bool:
    """Whether ``folder`` is gutlab's own conf/ (the one place a root config.yaml is trusted)."""
    import os

    from gutlab.paths import config_dir

    return os.path.realpath(folder) == os.path.realpath(config_dir())


def install() -> None:
    """Route Hydra's ``file://`` and ``pkg://`` config sources through the checks."""
    from hydra._internal.sources_registry import SourcesRegistry
    from hydra.core.plugins import Plugins

    Plugins.instance()  # registers Hydra's own sources first, so none replaces ours later
    registry = SourcesRegistry.instance()
    registry.types["file"] = CheckedFileSource
    registry.types["pkg"] = CheckedPackageSource


def _file_source():
    from hydra._internal.core_plugins.file_config_source import FileConfigSource

    return FileConfigSource


def _package_source():
    from hydra._internal.core_plugins.importlib_resources_config_source import (
        ImportlibResourcesConfigSource,
    )

    return ImportlibResourcesConfigSource


_CHECKED: dict[tuple[str, ...], object] = {}
"""(source, file, text, ...) -> the ConfigResult parsed from that very text after it passed
the checks; see :func:`_checked_result`."""


def _checked_result(source, normalized: str, text: str, shown: str, trusted: bool = False):
    """The file's text checked and parsed as Hydra's own source would parse it, once per
    process for a given text: every sweep job composes from the same files, and the checks
    (two YAML passes) and OmegaConf's parse are most of a composition.

    The key is the text itself (read again at every load, so an edited file is a new key and
    is checked again; nothing stale is ever served), the file and the source. The config is
    parsed from the checked text, never read a second time, so what Hydra gets is what was
    checked; each load gets its own copy (Hydra edits what it loads)."""
    key = (type(source).__name__, source.provider, source.path, normalized, shown,
           str(trusted), text)
    found = _CHECKED.get(key)
    if found is None:
        _check_source_file(source.provider, normalized, text, shown, trusted=trusted)
        found = _parsed(source, text)
        if len(text) <= MAX_CACHED_TEXT:
            held = sum(len(k[-1]) for k in _CHECKED)
            if len(_CHECKED) >= MAX_CACHED_CONFIGS or held + len(text) > MAX_CACHED_TEXT:
                _CHECKED.clear()
            _CHECKED[key] = found
    return _copied(found)


def _copied(result):
    """A ConfigResult of its own: Hydra pops ``defaults`` from the config it loads."""
    import dataclasses

    from gutlab.configcopy import copied

    return dataclasses.replace(result, config=copied(result.config),
                               header=dict(result.header))


def _parsed(source, text: str):
    """A ConfigResult from ``text`` as Hydra's file and package sources make one: the file
    read in text mode (universal newlines), its header from the first 512 characters."""
    from hydra.plugins.config_source import ConfigResult, ConfigSource

    text = text.replace("\r\n", "\n").replace("\r", "\n")
    return ConfigResult(config=omegaconf_load(text),
                        path=f"{source.scheme()}://{source.path}", provider=source.provider,
                        header=ConfigSource._get_header_dict(text[:512]))


def omegaconf_load(text: str) -> Any:
    """``OmegaConf.load`` of ``text``, read by :func:`data_loader` (OmegaConf's own loader on
    libyaml's parser): OmegaConf.load's config, its YAML read about eight times faster; a
    tab between tokens is read as YAML allows, where OmegaConf.load refuses it."""
    import yaml
    from omegaconf import OmegaConf

    data = yaml.load(text, Loader=data_loader())
    if data is not None and not isinstance(data, (list, dict, str)):
        raise OSError(f"Invalid loaded object type: {type(data).__name__}")  # (as OmegaConf)
    return OmegaConf.create() if data is None else OmegaConf.create(data)


class CheckedFileSource(_file_source()):
    """Hydra's file config source, checking each file before OmegaConf parses it."""

    def load_config(self, config_path: str):
        import os

        normalized = self._normalize_file_name(config_path)
        full = Path(os.path.realpath(os.path.join(self.path, normalized)))
        if not full.is_file():
            return super().load_config(config_path)  # Hydra's own "not found"
        text = check_config_file_raw(full)
        return _checked_result(self, normalized, text, str(full),
                               trusted=_is_builtin_root(self.path))


class CheckedPackageSource(_package_source()):
    """Hydra's package config source (``pkg://``), checking each file first."""

    def load_config(self, config_path: str):
        from importlib import resources

        normalized = self._normalize_file_name(config_path)
        resource = resources.files(self.path).joinpath(normalized)
        if not resource.is_file():
            return super().load_config(config_path)
        data = resource.read_bytes()
        if len(data) > MAX_CONFIG_BYTES:
            raise ConfigError(f"the file is larger than {MAX_CONFIG_BYTES} bytes",
                              file=f"pkg://{self.path}/{normalized}")
        return _checked_result(self, normalized, _decode(data, normalized),
                               f"pkg://{self.path}/{normalized}")


def check_config_file_raw(path: Path) -> str:
    """The text of ``path``, refusing a file too large or not UTF-8 (no content checks)."""
    import os
    import stat

    try:
        if not stat.S_ISREG(os.stat(path).st_mode):  # a FIFO or a device would hang or flood
            raise ConfigError("not a regular file", file=str(path),
                              suggestion="config files are plain YAML files")
        with open(path, "rb") as stream:
            data = stream.read(MAX_CONFIG_BYTES + 1)
        if len(data) > MAX_CONFIG_BYTES:
            raise ConfigError(f"the file is larger than {MAX_CONFIG_BYTES} bytes",
                              file=str(path), suggestion="config files are small data files")
        return _decode(data, str(path))
    except OSError as error:
        raise ConfigError(f"cannot read: {error.strerror}", file=str(path)) from None


def _decode(data: bytes, file: str) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ConfigError(f"not UTF-8 text (byte {error.start})", file=file) from None


# Hydra's registry refuses a second class for a scheme unless it has the same ``__name__``
# (plugin discovery in a sweep worker registers Hydra's own classes again); pickling looks
# classes up by ``__qualname__``, which stays ours.
CheckedFileSource.__name__ = "FileConfigSource"
CheckedPackageSource.__name__ = "ImportlibResourcesConfigSource"
