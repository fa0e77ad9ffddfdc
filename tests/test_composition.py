"""`gutlab.composition`: Hydra's composition with cheaper copies composes the same configs."""

from __future__ import annotations

import copy
import dataclasses

import pytest
from hydra import compose, initialize_config_dir
from hydra._internal import defaults_list
from hydra._internal.config_loader_impl import ConfigLoaderImpl
from hydra._internal.core_plugins.file_config_source import FileConfigSource
from hydra._internal.sources_registry import SourcesRegistry
from hydra.core.config_store import ConfigStore
from hydra.core.plugins import Plugins
from omegaconf import OmegaConf
from test_configcopy import _nodes

from gutlab import composition
from gutlab.paths import config_dir

JOBS = [
    ["experiment=interaction", "scenario=explore_20v30", "method=gut_fc", "seed=3"],
    ["experiment=prediction", "scenario=explore_obstacles", "method=gut_pc",
     "scenario.information=linear"],
    ["experiment=robotarium", "scenario=robotarium_4v3", "method=greedy"],
    ["experiment=interaction", "method=qmix_pc", "hydra/launcher=joblib"],
]
"""Jobs of the paper's three experiments (a Robotarium scenario picks its own game), and
one with a launcher's structured config."""


def assert_same_nodes(made, expected, *, shares_none_with=None):
    """``made`` is ``expected`` node for node (types, metadata but the flag cache, values,
    parents within the tree), and holds no node of ``shares_none_with``."""
    assert OmegaConf.to_yaml(made) == OmegaConf.to_yaml(expected)
    mine, theirs = list(_nodes(made)), list(_nodes(expected))
    assert [path for path, _ in mine] == [path for path, _ in theirs]
    others = {id(node) for _, node in _nodes(shares_none_with)} if shares_none_with else set()
    position = {id(node): path for path, node in mine}
    wanted_position = {id(node): path for path, node in theirs}
    for (path, node), (_, want) in zip(mine, theirs, strict=True):
        assert type(node) is type(want), path
        assert id(node) not in others, path
        assert _metadata(node) == _metadata(want), path
        if "_val" in want.__dict__:
            assert node.__dict__["_val"] == want.__dict__["_val"], path
        parent, wanted = node.__dict__["_parent"], want.__dict__["_parent"]
        assert position.get(id(parent)) == wanted_position.get(id(wanted)), path


def _metadata(node):
    """A node's metadata, but for what Hydra's ``${now:...}`` read off the clock when this
    composition resolved it (two compositions may straddle a second)."""
    fields = dict(node.__dict__["_metadata"].__dict__)
    cache = fields.get("resolver_cache")
    if cache:
        fields["resolver_cache"] = {name: entries for name, entries in cache.items()
                                    if name != "now"}
    return fields


@pytest.fixture()
def hydras_own(monkeypatch):
    """Hydra's own embedding and structured-source copy, whatever was installed before."""
    monkeypatch.setattr(ConfigLoaderImpl, "_embed_result_config",
                        staticmethod(composition.HYDRAS_EMBED))
    monkeypatch.setattr(defaults_list, "_create_interpolation_map",
                        composition.HYDRAS_INTERPOLATION_MAP)
    Plugins.instance()  # (its scan registers the sources)
    source = SourcesRegistry.instance().resolve("structured")
    monkeypatch.setattr(source, "__deepcopy__", None, raising=False)  # (undone: deleted)
    monkeypatch.delattr(source, "__deepcopy__")


def _composed(overrides):
    from gutlab.cli import _register_resolvers
    from gutlab.config_guard import install

    install()
    _register_resolvers()
    with initialize_config_dir(version_base="1.3", config_dir=str(config_dir())):
        return compose(config_name="config", return_hydra_config=True, overrides=overrides)


@pytest.mark.parametrize("overrides", JOBS, ids=lambda o: " ".join(o))
def test_every_embedding_is_hydras(hydras_own, monkeypatch, overrides):
    """Each loaded file, embedded by gutlab and by Hydra from copies of the same result: the
    same tree, the other fields the same, no node shared with what was loaded."""
    seen = []

    def both(ret, package_override):
        theirs = composition.HYDRAS_EMBED(copy.deepcopy(ret), package_override)
        mine = composition.embedded(ret, package_override)
        assert_same_nodes(mine.config, theirs.config,
                          shares_none_with=None if mine is ret else ret.config)
        for field in dataclasses.fields(ret):
            if field.name != "config":
                assert getattr(mine, field.name) == getattr(theirs, field.name), field.name
        seen.append(mine is not ret)
        return mine

    monkeypatch.setattr(ConfigLoaderImpl, "_embed_result_config", staticmethod(both))
    _composed(overrides)
    assert sum(seen) >= 10  # files under a package (experiment, scenario, hydra's own ...)
    assert not all(seen)  # and the root config, under none


@pytest.mark.parametrize("overrides", JOBS, ids=lambda o: " ".join(o))
def test_a_job_composes_as_with_hydras_own_copies(hydras_own, overrides):
    theirs = _composed(overrides)
    composition.install()
    mine = _composed(overrides)
    assert ConfigLoaderImpl.__dict__["_embed_result_config"].__func__ is composition.embedded
    assert defaults_list._create_interpolation_map is composition.interpolation_map
    assert_same_nodes(mine, theirs, shares_none_with=theirs)


def test_a_copied_structured_source_reads_the_one_store(hydras_own):
    composition.install()
    kind = SourcesRegistry.instance().resolve("structured")
    source = kind("hydra", "structured://")
    made = copy.deepcopy([source, source])
    assert made[0] is made[1] and made[0] is not source  # (one copy per copied object)
    assert made[0].store is ConfigStore.instance()
    assert made[0].provider == "hydra" and made[0].path == source.path
    loaded, again = made[0].load_config("hydra/config"), source.load_config("hydra/config")
    assert OmegaConf.to_yaml(loaded.config) == OmegaConf.to_yaml(again.config)


TWO_PACKAGES = {
    "config.yaml": "defaults:\n  - db@src: mysql\n  - db@dst: mysql\n  - db: headed\n"
                   "  - db@moved: headed\n  - flavour: ${db}\n  - _self_\ntop: 1\n",
    "db/mysql.yaml": "host: localhost\nnested:\n  ports: [1, 2]\n",
    "db/headed.yaml": "# @package under.here\nx: 1\n",
    "flavour/headed.yaml": "flavour: plain\n",
}
"""One file at two packages, a header's package, a package override of it, and a choice
spelt as an interpolation (Hydra's own file source: gutlab's guard refuses a ``db`` group, a
header and an interpolation)."""


def test_one_file_at_two_packages_composes_as_hydras(hydras_own, tmp_path, monkeypatch):
    for name, text in TWO_PACKAGES.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    monkeypatch.setitem(SourcesRegistry.instance().types, "file", FileConfigSource)

    def composed(overrides):
        with initialize_config_dir(version_base="1.3", config_dir=str(tmp_path)):
            return compose(config_name="config", overrides=overrides)

    overrides = ["src.nested.ports=[3]"]
    theirs = composed(overrides)
    composition.install()
    mine = composed(overrides)
    assert_same_nodes(mine, theirs, shares_none_with=theirs)
    assert mine.dst.nested.ports == [1, 2] and mine.under.here.x == 1 and mine.moved.x == 1
    assert mine.src.nested is not mine.dst.nested
    assert mine.flavour.flavour == "plain"
