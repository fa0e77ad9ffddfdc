"""A copy of an OmegaConf config, equal to ``copy.deepcopy`` and about four times faster.

A sweep copies configs all the time: each file Hydra loads gets its own copy of the parsed
file (``config_guard``), and every job the sweeper derives from a composition is a copy of it
with a few values changed. ``copy.deepcopy`` of a DictConfig goes through Python's generic
machinery for every node and its metadata (a dataclass rebuilt by ``__reduce_ex__``), which
was most of those copies' cost. :func:`copied` makes the same tree directly: each node a new
object of the same type, its metadata a new object with its own ``flags``, values kept as
they are (as OmegaConf's own ``__deepcopy__`` keeps them), children re-parented, the root's
parent retained. One difference no reader can see: each node's cache of the flags its
parents give starts empty (OmegaConf works it out again on the first lookup, as after any
re-parenting) where deepcopy copies the cache. A node it does not know (a subclass, an
attribute OmegaConf may add one day) sends the whole tree to ``copy.deepcopy`` instead.
"""

from __future__ import annotations

import copy
from collections import defaultdict
from enum import Enum
from typing import Any, TypeVar

from omegaconf import DictConfig, ListConfig
from omegaconf.nodes import (
    AnyNode,
    BooleanNode,
    BytesNode,
    EnumNode,
    FloatNode,
    IntegerNode,
    PathNode,
    StringNode,
)

Config = TypeVar("Config")

_CONTAINERS = (DictConfig, ListConfig)
_KNOWN = frozenset({DictConfig, ListConfig, AnyNode, StringNode, IntegerNode, FloatNode,
                    BooleanNode, BytesNode, PathNode, EnumNode})
"""Node types whose ``__deepcopy__`` copies exactly their metadata, value or content, and
parent (and an EnumNode's enum type, its ``fields`` made again from it)."""
_NODE_KEYS = frozenset({"_metadata", "_parent", "_flags_cache", "_val", "_content",
                        "enum_type", "fields"})
_ATOMIC = (type, str, int, float, bytes, Enum, type(None))
"""Metadata values ``copy.deepcopy`` returns as they are (types, keys); any other (a typing
hint such as ``Dict[str, Any]``) is deep-copied on its own, as deepcopy would."""


class _Unknown(Exception):
    """A node :func:`copied` does not copy itself."""


def copied(config: Config) -> Config:
    """A copy of ``config`` (a DictConfig or ListConfig) equal to ``copy.deepcopy(config)``."""
    try:
        return _node(config, config.__dict__["_parent"])
    except _Unknown:
        return _deepcopy_whole(config)


def _deepcopy_whole(config: Config) -> Config:
    """The copy of a tree holding a node :func:`copied` does not know."""
    return copy.deepcopy(config)


def _node(node: Any, parent: Any) -> Any:
    kind = type(node)
    state = node.__dict__
    if kind not in _KNOWN or not state.keys() <= _NODE_KEYS:
        raise _Unknown
    new = object.__new__(kind)
    fields = new.__dict__
    fields["_metadata"] = _metadata(state["_metadata"])
    fields["_parent"] = parent
    fields["_flags_cache"] = None  # (a cache of the flags its parents give: worked out again)
    if kind in _CONTAINERS:
        content = state["_content"]
        if isinstance(content, dict):
            content = {key: _node(child, new) for key, child in content.items()}
        elif isinstance(content, list):
            content = [_node(child, new) for child in content]
        fields["_content"] = content  # (else None, "???" or an interpolation: a string)
    else:
        fields["_val"] = state["_val"]  # (kept, not copied, as OmegaConf's deepcopy keeps it)
        if kind is EnumNode:
            fields["enum_type"] = state["enum_type"]
            fields["fields"] = dict(state["fields"])
    return new


def _metadata(metadata: Any) -> Any:
    state = metadata.__dict__
    new = object.__new__(type(metadata))
    fields = new.__dict__
    for name, value in state.items():
        if name == "flags":
            fields[name] = None if value is None else dict(value)
        elif name == "resolver_cache":
            fields[name] = (copy.deepcopy(value) if value or type(value) not in
                            (dict, defaultdict) else copy.copy(value))
        else:
            fields[name] = value if isinstance(value, _ATOMIC) else copy.deepcopy(value)
    return new
