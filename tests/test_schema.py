"""The schema reader itself: every refusal is one ConfigError naming the file and dotted key."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from gutlab.errors import ConfigError
from gutlab.schema import integer, number, point, points, read, section, text


@dataclass(frozen=True, kw_only=True)
class Limits:
    top: float = number(gt=0, doc="a bound")


@dataclass(frozen=True, kw_only=True)
class Inner:
    speed: float = number(gt=0, doc="how fast")
    share: float = number(ge=0, le=1, doc="a fraction")
    steps: int = integer(lo=1, hi=100, doc="how many")
    limits: Limits = section(doc="a section inside a section")


@dataclass(frozen=True, kw_only=True)
class Outer:
    mode: str = text(choices=("fast", "slow"), doc="a choice")
    where: np.ndarray = point(box=((0, 1), (0, 1)), doc="a point in the unit square")
    posts: np.ndarray = points(doc="some points")
    inner: Inner = section(doc="a nested section")
    label: str | None = text(default=None, doc="optional")


def good() -> dict:
    return {"mode": "fast", "where": [0.5, 0.25], "posts": [[1, 2], [3, 4]],
            "inner": {"speed": 2, "share": 0.5, "steps": 3, "limits": {"top": 1}}}


def refusal(**changes) -> ConfigError:
    """The error reading ``good()`` with dotted-key ``changes`` gives (``None`` deletes)."""
    data = good()
    for dotted, value in changes.items():
        *parents, last = dotted.split("__")
        target = data
        for part in parents:
            target = target[part]
        if value is None:
            del target[last]
        else:
            target[last] = value
    with pytest.raises(ConfigError) as caught:
        read(Outer, data, file="f.yaml")
    return caught.value


def test_a_valid_mapping_reads_into_typed_values():
    outer = read(Outer, good(), file="f.yaml")
    assert outer.mode == "fast" and outer.label is None
    assert outer.where.tolist() == [0.5, 0.25] and outer.posts.shape == (2, 2)
    assert type(outer.inner.speed) is float and outer.inner.speed == 2.0
    assert type(outer.inner.steps) is int and outer.inner.steps == 3


def test_unknown_key_names_file_full_key_and_suggests():
    error = refusal(inner__sped=1)
    assert str(error) == "f.yaml: inner.sped: unknown key 'sped' (did you mean 'speed'?)"


def test_unknown_key_without_a_close_name_lists_the_known_ones():
    error = refusal(zzz=1)
    assert str(error) == ("f.yaml: zzz: unknown key 'zzz' (known keys: mode, where, posts, "
                          "inner, label)")


def test_errors_two_sections_deep_name_the_whole_path():
    assert str(refusal(inner__limits__top=-1)) == (
        "f.yaml: inner.limits.top: expected a positive number, got -1")
    assert refusal(inner__limits__tpo=1).key == "inner.limits.tpo"


def test_missing_key_names_the_full_key():
    assert str(refusal(inner__steps=None)) == "f.yaml: inner.steps: missing key"


@pytest.mark.parametrize(("key", "value", "line"), [
    ("inner__speed", "fast", "inner.speed: expected a positive number, got 'fast'"),
    ("inner__speed", [1], "inner.speed: expected a positive number, got [1]"),
    ("inner__steps", 2.0, "inner.steps: expected a positive integer, got 2.0"),
    ("mode", 3, "mode: expected one of fast, slow, got 3"),
    ("where", [1], "where: expected a point [x, y], got [1]"),
    ("where", "0.5, 0.5", "where: expected a point [x, y], got '0.5, 0.5'"),
    ("posts", [[1, 2], [3]], "posts[1]: expected a point [x, y], got [3]"),
    ("inner", 3, "inner: expected a mapping, got 3"),
])
def test_wrong_type(key, value, line):
    assert str(refusal(**{key: value})) == f"f.yaml: {line}"


@pytest.mark.parametrize(("key", "line"), [
    ("inner__speed", "inner.speed: expected a positive number, got True"),
    ("inner__steps", "inner.steps: expected a positive integer, got True"),
])
def test_bool_is_not_a_number(key, line):
    assert str(refusal(**{key: True})) == f"f.yaml: {line}"


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_non_finite_numbers_are_refused(value):
    assert str(refusal(inner__speed=value)) == (
        f"f.yaml: inner.speed: expected a finite number, got {value!r}")
    assert refusal(where=[value, 0.5]).key == "where"


def test_an_int_too_large_for_a_float_is_a_config_error():
    assert refusal(inner__share=10**400).key == "inner.share"


@pytest.mark.parametrize(("key", "value", "line"), [
    ("inner__speed", 0, "inner.speed: expected a positive number, got 0"),
    ("inner__share", -0.1, "inner.share: expected a number >= 0 and <= 1, got -0.1"),
    ("inner__share", 1.5, "inner.share: expected a number >= 0 and <= 1, got 1.5"),
    ("inner__steps", 0, "inner.steps: expected a positive integer, got 0"),
    ("inner__steps", 101, "inner.steps: expected a positive integer of at most 100, got 101"),
    ("where", [1.0, 0.5], "where: point [1.0, 0.5] is outside x in (0, 1), y in (0, 1)"),
    ("posts", [], "posts: expected a list of at least 1 points [[x, y], ...], got []"),
])
def test_out_of_range(key, value, line):
    assert str(refusal(**{key: value})) == f"f.yaml: {line}"


def test_choices_suggest_the_closest():
    assert str(refusal(mode="fsat")) == (
        "f.yaml: mode: expected one of fast, slow, got 'fsat' (did you mean 'fast'?)")


def test_a_long_bad_value_stays_short():
    error = refusal(inner__speed="x" * 1000)
    assert len(str(error)) < 150 and str(error).endswith("...")


def test_top_level_must_be_a_mapping():
    with pytest.raises(ConfigError) as caught:
        read(Outer, [1, 2], file="f.yaml")
    assert str(caught.value) == "f.yaml: expected a mapping, got [1, 2]"


def test_explore_refuses_a_negative_spawn_box_instead_of_flipping_it():
    from gutlab.explore.scenario import load_scenario, scenario_from_mapping

    data = dict(load_scenario("explore_base").raw)
    data["aliens"] = {**data["aliens"], "spawn": {"center": [500, 600], "half_size": [-150, 100]}}
    with pytest.raises(ConfigError) as caught:
        scenario_from_mapping(data, file="s.yaml")
    assert caught.value.key == "aliens.spawn.half_size"
