"""The fixed cost of a job (issue 12): what is composed, and what is taken from another
composition, without changing a config. No timing assertions: counts and equalities."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from gutlab.config_guard import install
from gutlab.paths import config_dir

COUNT_COMPOSITIONS = """
import os

from hydra._internal import config_loader_impl

inner = config_loader_impl.ConfigLoaderImpl.load_configuration


def counted(self, *args, **kwargs):
    with open(os.environ["GUTLAB_TEST_COMPOSED"], "a") as out:
        out.write("composed\\n")
    return inner(self, *args, **kwargs)


config_loader_impl.ConfigLoaderImpl.load_configuration = counted
"""


def _gutlab(tmp_path, *args: str) -> tuple[subprocess.CompletedProcess, int]:
    hook = tmp_path / "hook"
    hook.mkdir(exist_ok=True)
    (hook / "sitecustomize.py").write_text(COUNT_COMPOSITIONS)
    composed = tmp_path / "composed.txt"
    composed.write_text("")
    env = dict(os.environ, GUTLAB_TEST_COMPOSED=str(composed),
               PYTHONPATH=os.pathsep.join([str(hook), os.environ.get("PYTHONPATH", "")]))
    result = subprocess.run([sys.executable, "-m", "gutlab", *args], capture_output=True,
                            text=True, cwd=tmp_path, timeout=300, env=env)
    return result, len(composed.read_text().split())


def test_a_command_composes_its_config_once(tmp_path):
    """Hydra's ``get_mode`` composed the whole config a second time to read ``hydra.mode``,
    which no gutlab config file can set."""
    result, composed = _gutlab(tmp_path, "validate", "scenario=robotarium_1v1",
                               "method=random")
    assert result.returncode == 0, result.stderr
    assert composed == 1


def test_hydra_mode_on_the_command_line_is_still_read(tmp_path):
    """``hydra.mode=MULTIRUN`` (no ``-m``) still makes a sweep: its row is where the
    sweeper puts it, not in a single run's folder."""
    sweep = tmp_path / "sweep"
    result, _ = _gutlab(tmp_path, "run", "hydra.mode=MULTIRUN", "experiment=robotarium",
                        "scenario=robotarium_1v1", "method=random", "trials=1",
                        f"hydra.sweep.dir={sweep}")
    assert result.returncode == 0, result.stderr
    assert (sweep / "robotarium_1v1" / "random" / "seed0" / "result.json").is_file()


@pytest.fixture()
def compositions():
    """A sweeper's :class:`Compositions` on the robotarium preset, and Hydra's own loader."""
    from hydra.core.global_hydra import GlobalHydra

    import hydra_plugins.gutlab_sweeper.gutlab_sweeper as sweeper
    from gutlab.cli import _register_resolvers

    install()
    _register_resolvers()
    with initialize_config_dir(version_base="1.3", config_dir=str(config_dir())):
        master = compose(config_name="config", overrides=["experiment=robotarium"],
                         return_hydra_config=True)
        loader = GlobalHydra.instance().config_loader()
        yield sweeper.Compositions(loader, master), loader, master


def _job(scenario: str, method: str, *extra: str) -> list[str]:
    return ["seed=0", f"scenario={scenario}", f"method={method}", *extra,
            "hydra.sweep.dir=sweep", f"hydra.sweep.subdir={scenario}/{method}"]


@pytest.mark.parametrize(("jobs", "swapped"), [
    # the scenario's node from the first, the method's from the second, the game the
    # scenario picks from the first: one job taken from two compositions
    ([("robotarium_1v1", "random"), ("robotarium_1v2", "greedy"),
      ("robotarium_1v1", "greedy")], 1),
    # the game robotarium_4v3 picks was composed only alongside a method picking another
    # game (no composition to take it from): Hydra composes
    ([("robotarium_4v3", "gut_fc_brief"), ("robotarium_1v2", "greedy"),
      ("robotarium_4v3", "greedy")], 0),
    # a method picking its own game: the game follows the method (explore, not the
    # scenario's); both picks differ, so no composition gives its game to another
    ([("robotarium_1v1", "random"), ("robotarium_1v2", "gut_fc_brief"),
      ("robotarium_1v1", "gut_fc_brief")], 0),
])
def test_a_job_takes_nodes_only_from_compositions_that_choose_them_alike(compositions, jobs,
                                                                          swapped):
    made, loader, master = compositions
    for scenario, method in jobs:
        cfg = made.config(_job(scenario, method))
    assert made.swapped == swapped
    hydras = loader.load_sweep_config(master, _job(*jobs[-1]))
    assert OmegaConf.to_yaml(cfg) == OmegaConf.to_yaml(hydras)


def test_a_game_on_the_command_line_is_every_jobs_game(compositions):
    made, loader, master = compositions
    for scenario, method in [("robotarium_1v1", "random"), ("robotarium_1v2", "greedy"),
                             ("robotarium_1v1", "greedy")]:
        cfg = made.config(_job(scenario, method, "game=robotarium_multi"))
    assert made.swapped == 1
    assert cfg.hydra.runtime.choices.game == "robotarium_multi"
    hydras = loader.load_sweep_config(master, _job("robotarium_1v1", "greedy",
                                                   "game=robotarium_multi"))
    assert OmegaConf.to_yaml(cfg) == OmegaConf.to_yaml(hydras)


def test_another_value_inside_a_group_is_not_taken_from_a_composition_without_it(compositions):
    """``scenario.max_steps=7`` in one composition: its scenario node is no donor for a job
    without it (nor the other way round)."""
    made, loader, master = compositions
    made.config(_job("robotarium_1v1", "random", "scenario.max_steps=7"))
    made.config(_job("robotarium_1v2", "greedy"))
    cfg = made.config(_job("robotarium_1v1", "greedy"))
    assert made.swapped == 0
    assert cfg.scenario.max_steps != 7
    hydras = loader.load_sweep_config(master, _job("robotarium_1v1", "greedy"))
    assert OmegaConf.to_yaml(cfg) == OmegaConf.to_yaml(hydras)


def _searched_compositions(searchpath: str):
    from hydra.core.global_hydra import GlobalHydra

    import hydra_plugins.gutlab_sweeper.gutlab_sweeper as sweeper
    from gutlab.cli import _register_resolvers

    install()
    _register_resolvers()
    GlobalHydra.instance().clear()
    initialize_config_dir(version_base="1.3", config_dir=str(config_dir()))
    master = compose(config_name="config", overrides=[f"hydra.searchpath={searchpath}"],
                     return_hydra_config=True)
    loader = GlobalHydra.instance().config_loader()
    return sweeper.Compositions(loader, master), loader, master


def test_a_package_before_a_folder_holding_the_same_file_leaves_the_game_to_hydra(
        tmp_path, monkeypatch):
    """Hydra reads ``scenario/sa.yaml`` from the first source holding it: here a package
    that picks the brief's game, before a folder whose ``sa.yaml`` picks none. The sweeper
    must not read the folder's file and foretell the root's game: the job is Hydra's."""
    from hydra.core.global_hydra import GlobalHydra

    package = tmp_path / "pkgs" / "gutlab_test_searched"
    (package / "conf" / "scenario").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (package / "conf" / "__init__.py").write_text("")
    (package / "conf" / "scenario" / "sa.yaml").write_text(
        "defaults:\n  - explore_base\n  - override /game@_global_.game: explore\n  - _self_\n"
        "name: sa\n")
    folder = tmp_path / "folder" / "scenario"
    folder.mkdir(parents=True)
    (folder / "sa.yaml").write_text("defaults:\n  - explore_base\n  - _self_\nname: sa\n")
    monkeypatch.syspath_prepend(str(tmp_path / "pkgs"))
    searchpath = f"[pkg://gutlab_test_searched.conf,file://{tmp_path / 'folder'}]"
    try:
        made, loader, master = _searched_compositions(searchpath)
        for scenario, method in [("sa", "gut_fc_brief"), ("explore_25v25", "gut_fc"),
                                 ("sa", "gut_fc")]:
            cfg = made.config(_job(scenario, method))
        hydras = loader.load_sweep_config(master, _job("sa", "gut_fc"))
        assert hydras.hydra.runtime.choices.game == "explore"  # the package's pick
        assert OmegaConf.to_yaml(cfg) == OmegaConf.to_yaml(hydras)
    finally:
        GlobalHydra.instance().clear()


def test_a_game_foretold_wrong_stops_the_swaps_and_is_reported(compositions, monkeypatch):
    """Every composition Hydra makes checks the game the sweeper would have foretold for its
    files; one miss (here forced) means no more swaps, and ``missed`` tells the sweeper to
    compose again the jobs it swapped before."""
    made, loader, master = compositions
    monkeypatch.setattr(made, "_game", lambda overrides, cfg: "robotarium_multi_fitted")
    for scenario, method in [("robotarium_1v1", "random"), ("robotarium_1v2", "greedy"),
                             ("robotarium_1v1", "greedy")]:
        cfg = made.config(_job(scenario, method))
    assert made.missed and made.swapped == 0
    assert OmegaConf.to_yaml(cfg) == OmegaConf.to_yaml(
        loader.load_sweep_config(master, _job("robotarium_1v1", "greedy")))
    assert OmegaConf.to_yaml(made.compose(_job("robotarium_1v1", "greedy"))) == \
        OmegaConf.to_yaml(cfg)
