"""`gutlab.configcopy.copied` against `copy.deepcopy`: the same tree, nothing shared."""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import AnyNode, DictConfig, ListConfig, OmegaConf, open_dict, read_write
from omegaconf.errors import ValidationError

from gutlab.configcopy import copied
from gutlab.paths import config_dir

ROOT = Path(__file__).resolve().parents[1]
CONFIG_FILES = sorted([*(ROOT / "conf").rglob("*.yaml"),
                       *(ROOT / "examples").rglob("conf/**/*.yaml")])


def _nodes(node, path="<root>"):
    yield path, node
    content = node.__dict__.get("_content")
    if isinstance(content, dict):
        for key, child in content.items():
            yield from _nodes(child, f"{path}.{key}")
    elif isinstance(content, list):
        for index, child in enumerate(content):
            yield from _nodes(child, f"{path}[{index}]")


def assert_same_tree(made, expected, original, *, parent=None):
    """``made`` is ``expected`` (what deepcopy made) node for node, and shares no node,
    metadata or flags with ``original``; its root's parent is ``expected``'s (or
    ``parent``)."""
    assert made is not original
    assert made.__dict__["_parent"] is (parent or expected.__dict__["_parent"])
    mine, theirs, source = (list(_nodes(tree)) for tree in (made, expected, original))
    assert [path for path, _ in mine] == [path for path, _ in theirs]
    originals = {id(node) for _, node in source}
    for (path, node), (_, want), (_, old) in zip(mine, theirs, source, strict=True):
        assert type(node) is type(want), path
        assert id(node) not in originals, path
        assert set(node.__dict__) == set(want.__dict__), path
        metadata, wanted = node.__dict__["_metadata"], want.__dict__["_metadata"]
        assert type(metadata) is type(wanted), path
        assert metadata.__dict__ == wanted.__dict__, path
        assert metadata is not old.__dict__["_metadata"], path
        assert metadata.flags is not old.__dict__["_metadata"].flags, path
        assert metadata.resolver_cache is not old.__dict__["_metadata"].resolver_cache, path
        if "_val" in want.__dict__:
            assert node.__dict__["_val"] is want.__dict__["_val"], path
            if "fields" in want.__dict__:  # an enum's: equal, its own
                assert node.enum_type is want.enum_type, path
                assert node.fields == want.fields and node.fields is not old.fields, path
        else:
            content = node.__dict__["_content"]
            if not isinstance(content, (dict, list)):
                assert content == want.__dict__["_content"], path
            for child in (content.values() if isinstance(content, dict)
                          else content if isinstance(content, list) else ()):
                assert child.__dict__["_parent"] is node, path
    assert OmegaConf.to_yaml(made) == OmegaConf.to_yaml(expected)


@pytest.fixture()
def no_fallback(monkeypatch):
    """Fail if :func:`copied` hands the tree to deepcopy (it must copy these itself)."""
    import gutlab.configcopy

    def refused(config):
        raise AssertionError("copied() fell back to copy.deepcopy")

    monkeypatch.setattr(gutlab.configcopy, "_deepcopy_whole", refused)


@pytest.mark.usefixtures("no_fallback")
@pytest.mark.parametrize("path", CONFIG_FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_config_file_copies_as_deepcopy(path):
    config = OmegaConf.load(path)
    assert_same_tree(copied(config), copy.deepcopy(config), config)


@pytest.fixture(scope="module")
def composed():
    """A job's config as Hydra composes it (its ``hydra`` node backed by dataclasses)."""
    from gutlab.cli import _register_resolvers
    from gutlab.config_guard import install

    install()
    _register_resolvers()
    with initialize_config_dir(version_base="1.3", config_dir=str(config_dir())):
        return compose(config_name="config", return_hydra_config=True,
                       overrides=["experiment=interaction", "scenario=explore_20v30",
                                  "method=gut_fc", "seed=3"])


@pytest.mark.usefixtures("no_fallback")
def test_a_composed_job_copies_as_deepcopy(composed):
    assert_same_tree(copied(composed), copy.deepcopy(composed), composed)
    hydra = composed._get_node("hydra")  # a node inside, its parent the composition
    assert_same_tree(copied(hydra), copy.deepcopy(hydra), hydra)


def test_the_copy_is_independent(composed):
    made = copied(composed)
    with read_write(made), open_dict(made):
        made.scenario.arena.width = -1.0
        made.method.name = "changed"
        made.game["levels"] = []
    assert composed.scenario.arena.width != -1.0
    assert composed.method.name != "changed"
    assert composed.game.levels
    assert OmegaConf.to_yaml(copied(composed)) == OmegaConf.to_yaml(composed)


@pytest.mark.usefixtures("no_fallback")
def test_flags_and_interpolations_behave_as_in_the_original():
    config = OmegaConf.create({"a": {"b": 1, "c": "${a.b}"}, "d": [1, "${a.b}"]})
    OmegaConf.set_struct(config, True)
    OmegaConf.set_readonly(config.a, True)
    made = copied(config)
    assert_same_tree(made, copy.deepcopy(config), config)
    assert made.a.c == 1 and made.d[1] == 1
    with pytest.raises(Exception, match="read-only"):
        made.a.b = 2
    with pytest.raises(Exception, match="not in struct"):
        made.e = 1
    made.d[0] = 5  # (not read-only: only ``a`` is)
    assert config.d[0] == 1


class Colour(Enum):
    RED = 1
    BLUE = 2


@dataclass
class Painted:
    colour: Colour = Colour.RED
    sizes: list[int] = field(default_factory=lambda: [1, 2])


@pytest.mark.usefixtures("no_fallback")
def test_typed_nodes_copy_as_deepcopy():
    config = OmegaConf.create({"paint": OmegaConf.structured(Painted), "x": 1})
    made = copied(config)
    assert_same_tree(made, copy.deepcopy(config), config)
    assert isinstance(made, DictConfig) and made is not config
    assert made.paint.colour is Colour.RED
    assert isinstance(made.paint._get_node("sizes"), ListConfig)
    made.paint.colour = Colour.BLUE
    made.paint.sizes.append(3)
    assert config.paint.colour is Colour.RED and list(config.paint.sizes) == [1, 2]
    with pytest.raises(ValidationError):  # (the copy is still typed as its dataclass says)
        made.paint.sizes.append("three")
    with pytest.raises(ValidationError):
        made.paint.colour = "GREEN"
    made.paint.colour = "RED"  # (by name, through the copied enum node's fields)
    assert made.paint.colour is Colour.RED


class _OwnNode(AnyNode):
    """A node type copied only by deepcopy (its own ``__deepcopy__``)."""

    def __deepcopy__(self, memo):
        res = _OwnNode()
        self._deepcopy_impl(res, memo)
        return res


def test_a_node_it_does_not_know_goes_to_deepcopy(monkeypatch):
    import gutlab.configcopy

    config = OmegaConf.create({"a": {"b": 1}})
    config.a._set_item_impl("own", _OwnNode(value="own"))
    whole = []
    monkeypatch.setattr(gutlab.configcopy, "_deepcopy_whole",
                        lambda tree: whole.append(tree) or copy.deepcopy(tree))
    made = copied(config)
    assert whole == [config]
    assert type(made.a._get_node("own")) is _OwnNode
    assert_same_tree(made, copy.deepcopy(config), config)


def test_a_resolver_cache_is_copied_not_shared():
    calls = []
    OmegaConf.register_new_resolver("gutlab_test_counted", lambda: calls.append(1) or
                                    len(calls), use_cache=True, replace=True)
    config = OmegaConf.create({"n": "${gutlab_test_counted:}"})
    assert config.n == 1
    made = copied(config)
    assert made.n == 1 and len(calls) == 1  # (cached, as a deepcopy keeps it)
    made._metadata.resolver_cache.clear()
    assert made.n == 2 and config.n == 1
    fresh = OmegaConf.create({"n": "${gutlab_test_counted:}"})  # an empty cache: not shared
    made = copied(fresh)
    assert made.n == 3
    assert not fresh._metadata.resolver_cache and fresh.n == 4


def test_the_sweepers_hydra_config_is_the_one_hydra_sets(composed):
    """The sweeper's job sets HydraConfig as Hydra's ``set_config`` does, with its own copy."""
    from hydra.core.hydra_config import HydraConfig

    from hydra_plugins.gutlab_sweeper.gutlab_sweeper import _set_hydra_config

    hydra = HydraConfig.instance()
    saved = hydra.cfg
    theirs_job, mine_job = copied(composed), copied(composed)
    try:
        hydra.set_config(theirs_job)
        theirs = hydra.cfg
        _set_hydra_config(hydra, mine_job)
        mine = hydra.cfg
    finally:
        hydra.cfg = saved
    assert list(mine) == list(theirs) == ["hydra"]
    assert mine.hydra._get_parent() is mine_job
    assert OmegaConf.is_readonly(mine_job.hydra) and OmegaConf.is_readonly(mine.hydra)
    assert_same_tree(mine._get_node("hydra"), theirs._get_node("hydra"),
                     mine_job._get_node("hydra"), parent=mine_job)
    assert mine.hydra.runtime.choices.scenario == "explore_20v30"

