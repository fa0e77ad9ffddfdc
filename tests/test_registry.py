"""Plugin registries: versions, duplicates, did-you-mean, entry points."""

from __future__ import annotations

from importlib import metadata

import pytest

from gutlab.registry import KINDS, PluginError, Registry, registry


def test_versioned_names_resolve_to_the_highest_version():
    reg = Registry("helper")
    reg._scanned = True  # an isolated registry: no entry points
    reg.register("spread.v1", lambda: 1)
    reg.register("spread.v2", lambda: 2)
    assert reg.get("spread")() == 2
    assert reg.get("spread.v1")() == 1
    assert reg.resolve("spread") == "spread.v2"


def test_registering_twice_raises():
    reg = Registry("helper")
    reg._scanned = True
    reg.register("twice", object())
    with pytest.raises(PluginError, match="'twice' is registered twice"):
        reg.register("twice", object())


def test_decorator_form_registers_and_returns_the_object():
    reg = Registry("method")
    reg._scanned = True

    @reg.register("mine.v1")
    def mine():
        """My method."""

    assert reg.get("mine") is mine
    assert reg.describe("mine.v1") == "My method."


def test_unknown_name_lists_available_and_closest():
    with pytest.raises(PluginError) as raised:
        registry("rule").get("mpa")
    message = str(raised.value)
    assert "unknown rule 'mpa'; available: first_nonzero, map, sample" in message
    assert "did you mean 'map'" in message


def test_bad_names_are_refused():
    reg = Registry("helper")
    reg._scanned = True
    with pytest.raises(PluginError, match="bad helper name 'Bad-Name'"):
        reg.register("Bad-Name", object())


def test_unknown_kind_suggests():
    with pytest.raises(PluginError, match="did you mean 'solver'"):
        registry("solvr")


def test_builtins_come_from_entry_points_like_third_party_plugins():
    groups = {kind: {ep.name for ep in metadata.entry_points(group=f"gutlab.{kind}")}
              for kind in KINDS}
    assert {"map", "sample", "first_nonzero"} <= groups["rule"]
    assert "gambit" in groups["solver"]
    assert {"poisson_mean", "piecewise"} <= groups["helper"]
    for kind, names in groups.items():
        assert set(registry(kind).names()) >= names


def test_entry_point_plugin_is_loaded_lazily(monkeypatch):
    fake = metadata.EntryPoint(name="third", value="math:sqrt", group="gutlab.helper")
    monkeypatch.setattr(metadata, "entry_points", lambda group: [fake] if group ==
                        "gutlab.helper" else [])
    reg = Registry("helper")
    assert reg.names() == ["third"]
    assert reg.get("third")(9.0) == 3.0
    with pytest.raises(PluginError, match="registered twice"):
        reg.register("third", object())


def test_duplicate_entry_points_from_two_packages_raise(monkeypatch):
    one = metadata.EntryPoint(name="dup", value="math:sqrt", group="gutlab.helper")
    two = metadata.EntryPoint(name="dup", value="math:exp", group="gutlab.helper")
    monkeypatch.setattr(metadata, "entry_points", lambda group: [one, two])
    with pytest.raises(PluginError, match="'dup' is registered twice"):
        Registry("helper").names()


def test_a_plugin_that_fails_to_import_is_a_clear_error(monkeypatch):
    broken = metadata.EntryPoint(name="broken", value="no_such_module_xyz:thing",
                                 group="gutlab.helper")
    monkeypatch.setattr(metadata, "entry_points", lambda group: [broken])
    reg = Registry("helper")
    with pytest.raises(PluginError, match="helper 'broken' .* cannot be loaded: "
                       "ModuleNotFoundError"):
        reg.get("broken")
