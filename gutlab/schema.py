"""One schema system for scenario files: a section is a frozen dataclass, :func:`read` fills it.

Each YAML key is declared once, as a dataclass field made by :func:`number`, :func:`integer`,
:func:`text`, :func:`point`, :func:`points`, :func:`section` or :func:`custom`: the field's
name is the key, and the field carries the kind, the bounds and a one-line doc. A default on
the field makes the key optional; every other key must be written in the YAML. Every problem
is one :class:`~gutlab.errors.ConfigError` naming the file and the full dotted key, because a
typo found mid-sweep wastes the sweep. Rules tying several fields together stay with their
domain (its ``check``), written once.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import operator
import typing
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

import numpy as np

from gutlab.errors import ConfigError, did_you_mean

MAX_INTEGER = 10_000_000
"""Largest integer a field takes unless it says less: the paper's largest is 5000 steps, and
ten million steps would run for days, not fail."""
SHOWN_CHARACTERS = 80
"""Longest rendering of a bad value in a message: enough to recognise it, and one line even
when the value is a whole pasted section."""

T = TypeVar("T")


@dataclasses.dataclass(frozen=True)
class At:
    """Where a value sits (file and full dotted key), so that its error can say so."""

    file: str | None
    key: str = ""

    def child(self, name: str | int) -> At:
        if isinstance(name, int):
            return At(self.file, f"{self.key}[{name}]")
        return At(self.file, f"{self.key}.{name}" if self.key else name)

    def error(self, message: str, suggestion: str | None = None) -> ConfigError:
        return ConfigError(message, file=self.file, key=self.key or None, suggestion=suggestion)


Parse = Callable[[Any, At], Any]
"""A field's check: the YAML value and where it sits in, the typed value out (or an error)."""


def shown(value: Any) -> str:
    """A bad value as a message shows it: its repr, cut to :data:`SHOWN_CHARACTERS`."""
    text = repr(value)
    return text if len(text) <= SHOWN_CHARACTERS else text[: SHOWN_CHARACTERS - 3] + "..."


def custom(parse: Parse, *, doc: str, default: Any = dataclasses.MISSING) -> Any:
    """A field with its own check (obstacle lists): ``parse(value, at)`` returns the typed
    value or raises; every other kind below is one of these."""
    return dataclasses.field(default=default, metadata={"parse": parse, "doc": doc})


def is_number(value: Any) -> bool:
    """A finite int or float, not a bool (YAML reads ``yes`` as True)."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:  # an int too large for a float
        return False


def number(*, gt: float | None = None, ge: float | None = None, le: float | None = None,
           doc: str, default: Any = dataclasses.MISSING) -> Any:
    """A finite real, read as a float, with optional bounds ``> gt``, ``>= ge``, ``<= le``."""
    bounds = " and ".join(f"{op} {v:g}" for op, v in ((">", gt), (">=", ge), ("<=", le))
                          if v is not None)
    expected = {"> 0": "a positive number", ">= 0": "a non-negative number"}.get(
        bounds, f"a number {bounds}".rstrip())

    def parse(value: Any, at: At) -> float:
        if not is_number(value):
            kind = "a finite number" if isinstance(value, float) else expected  # nan, inf
            raise at.error(f"expected {kind}, got {shown(value)}")
        if ((gt is not None and not value > gt) or (ge is not None and not value >= ge)
                or (le is not None and not value <= le)):
            raise at.error(f"expected {expected}, got {shown(value)}")
        return float(value)

    return custom(parse, doc=doc, default=default)


def integer(*, lo: int = 0, hi: int = MAX_INTEGER, doc: str,
            default: Any = dataclasses.MISSING) -> Any:
    """A whole number in ``[lo, hi]`` (3.0 and True are refused: they are not written as one)."""
    expected = {0: "a non-negative integer", 1: "a positive integer"}.get(lo, f"an integer >= {lo}")

    def parse(value: Any, at: At) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or value < lo:
            raise at.error(f"expected {expected}, got {shown(value)}")
        if value > hi:
            raise at.error(f"expected {expected} of at most {hi}, got {shown(value)}")
        return int(value)

    return custom(parse, doc=doc, default=default)


def text(*, choices: tuple[str, ...] | None = None, doc: str,
         default: Any = dataclasses.MISSING) -> Any:
    """A non-empty string, one of ``choices`` when given."""

    def parse(value: Any, at: At) -> str:
        if choices is not None and value not in choices:
            raise at.error(f"expected one of {', '.join(choices)}, got {shown(value)}",
                           did_you_mean(str(value), choices))
        if not isinstance(value, str) or not value:
            raise at.error(f"expected a non-empty string, got {shown(value)}")
        return value

    return custom(parse, doc=doc, default=default)


Box = tuple[tuple[float, float], tuple[float, float]]
"""An open rectangle ``((x_low, x_high), (y_low, y_high))`` a point must lie strictly inside."""


def read_point(value: Any, at: At, *, box: Box | None = None,
               expected: str = "a point [x, y]") -> np.ndarray:
    """Two finite numbers as an array (2,), strictly inside ``box`` when given."""
    if not isinstance(value, list | tuple) or len(value) != 2 or not all(map(is_number, value)):
        raise at.error(f"expected {expected}, got {shown(value)}")
    p = np.asarray(value, dtype=float)
    if box is not None and not all(low < c < high for c, (low, high) in zip(p, box, strict=True)):
        raise at.error(f"point {list(value)} is outside x in {box[0]}, y in {box[1]}")
    return p


def read_points(value: Any, at: At, *, box: Box | None = None, least: int = 1) -> np.ndarray:
    """A list of at least ``least`` points as an array (n, 2); errors name the point's index."""
    if not isinstance(value, list | tuple) or len(value) < least:
        raise at.error(f"expected a list of at least {least} points [[x, y], ...], "
                       f"got {shown(value)}")
    return np.array([read_point(p, at.child(i), box=box) for i, p in enumerate(value)])


def point(*, box: Box | None = None, expected: str = "a point [x, y]", doc: str,
          default: Any = dataclasses.MISSING) -> Any:
    """A pair of finite numbers, an array (2,); ``expected`` names it in errors."""
    return custom(lambda value, at: read_point(value, at, box=box, expected=expected), doc=doc,
                  default=default)


def points(*, box: Box | None = None, least: int = 1, doc: str) -> Any:
    """A list of points, an array (n, 2)."""
    return custom(lambda value, at: read_points(value, at, box=box, least=least), doc=doc)


def section(*, doc: str, key: str | None = None) -> Any:
    """A nested mapping read into the dataclass the field is annotated with; ``key`` is the YAML
    key when the attribute of that name means something else (``arena`` the size array)."""
    return dataclasses.field(metadata={"parse": None, "doc": doc, "key": key})


def alias(path: str) -> property:
    """A read-only flat name for a nested field (``sc.clearance`` for ``navigation.clearance``),
    for code written against the flat objects."""
    return property(operator.attrgetter(path), doc=f"The value of ``{path}``.")


@functools.cache
def _declared(cls: type) -> dict[str, tuple[str, Parse | type, bool]]:
    """YAML key -> (attribute, check or section class, required) for one section class."""
    hints = typing.get_type_hints(cls)
    declared = {}
    for f in dataclasses.fields(cls):
        if "doc" not in f.metadata:
            continue  # filled by the loader (raw, file), not read from the YAML
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        declared[f.metadata.get("key") or f.name] = (
            f.name, f.metadata["parse"] or hints[f.name], required)
    return declared


def read(cls: type[T], mapping: Any, *, file: str | None, key: str = "",
         missing: str | None = None) -> T:
    """Validate ``mapping`` into the section dataclass ``cls`` (nested sections included).

    ``key`` is the mapping's dotted key in the file ("" at the top); ``missing`` is the
    suggestion a missing key's error carries (where the defaults come from).
    """
    at = At(file, key)
    if not isinstance(mapping, Mapping):
        raise at.error(f"expected a mapping, got {shown(mapping)}")
    declared = _declared(cls)
    for name in mapping:
        if name not in declared:
            raise at.child(str(name)).error(
                f"unknown key {str(name)!r}",
                did_you_mean(str(name), declared) or "known keys: " + ", ".join(declared))
    values = {}
    for name, (attribute, parse, required) in declared.items():
        here = at.child(name)
        if name not in mapping:
            if required:
                raise here.error("missing key", missing)
        elif isinstance(parse, type):
            values[attribute] = read(parse, mapping[name], file=file, key=here.key,
                                     missing=missing)
        else:
            values[attribute] = parse(mapping[name], here)
    return cls(**values)


def plain(value: Any) -> Any:
    """Plain dicts, lists and scalars from OmegaConf containers, mappings, tuples and arrays."""
    if type(value).__module__.startswith("omegaconf"):
        from omegaconf import OmegaConf  # only reached for Hydra-composed configs

        return OmegaConf.to_container(value, resolve=True)
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value
