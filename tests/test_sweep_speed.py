"""What a sweep job no longer redoes, tested by behaviour: a config file's check and parse are
kept per text (an edited file is checked again, even with its size and time unchanged), a
job checked by the sweeper is not checked again where it runs, one copy of a config hashes
all its seeds as before."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra._internal.core_plugins.file_config_source import FileConfigSource
from omegaconf import OmegaConf, open_dict, read_write

from gutlab.config_guard import CheckedFileSource, install
from gutlab.errors import ConfigError
from gutlab.jobs import row_hashes
from gutlab.paths import config_dir
from gutlab.results import config_hash

GAME = "name: tiny\nstate: {n: 3}\ndescription: abcdef\n"
HOSTILE = "name: tiny\nstate: {n: 3}\n_target_: os.system\n"  # as long as GAME


def source(folder: Path) -> CheckedFileSource:
    return CheckedFileSource(provider="test", path=str(folder))


def test_an_edited_config_file_is_checked_again_even_with_its_size_and_time_kept(tmp_path):
    assert len(HOSTILE) == len(GAME)
    (tmp_path / "game").mkdir()
    path = tmp_path / "game" / "tiny.yaml"
    path.write_text(GAME)
    stamp = path.stat().st_mtime_ns
    assert source(tmp_path).load_config("game/tiny").config.name == "tiny"
    assert source(tmp_path).load_config("game/tiny").config.name == "tiny"  # from the cache
    path.write_text(HOSTILE)
    os.utime(path, ns=(stamp, stamp))  # same size, same modification time: only the text differs
    with pytest.raises(ConfigError, match="_target_"):
        source(tmp_path).load_config("game/tiny")
    path.write_text(GAME)
    assert source(tmp_path).load_config("game/tiny").config.name == "tiny"


def test_the_cache_of_checked_files_holds_a_bounded_amount_of_text(tmp_path, monkeypatch):
    import gutlab.config_guard as guard

    monkeypatch.setattr(guard, "MAX_CACHED_TEXT", 3 * len(GAME))
    monkeypatch.setattr(guard, "_CHECKED", {})
    (tmp_path / "game").mkdir()
    for i in range(10):
        (tmp_path / "game" / f"g{i}.yaml").write_text(GAME)
        assert source(tmp_path).load_config(f"game/g{i}").config.name == "tiny"
        assert sum(len(key[-1]) for key in guard._CHECKED) <= 3 * len(GAME)
    assert guard._CHECKED  # small files are kept
    big = GAME + "notes: '" + "x" * (3 * len(GAME)) + "'\n"
    (tmp_path / "game" / "big.yaml").write_text(big)
    guard._CHECKED.clear()
    assert source(tmp_path).load_config("game/big").config.name == "tiny"
    assert not guard._CHECKED  # larger than the bound alone: checked, never kept


def test_every_load_gets_its_own_config(tmp_path):
    (tmp_path / "game").mkdir()
    (tmp_path / "game" / "tiny.yaml").write_text(GAME)
    first = source(tmp_path).load_config("game/tiny")
    with open_dict(first.config):
        first.config.name = "changed"
        first.config.pop("state")
    first.header["package"] = "elsewhere"
    again = source(tmp_path).load_config("game/tiny")
    assert again.config.name == "tiny" and again.config.state.n == 3
    assert again.header["package"] is None


@pytest.mark.parametrize("newline", ["\n", "\r\n"])
def test_a_checked_file_parses_as_hydra_parses_it(tmp_path, newline):
    """Every built-in config file (and one with Windows line ends) gives the config and the
    header Hydra's own file source reads from the file."""
    folder = tmp_path / "conf"
    for original in sorted(config_dir().rglob("*.yaml")):
        copy = folder / original.relative_to(config_dir())
        copy.parent.mkdir(parents=True, exist_ok=True)
        copy.write_bytes(original.read_text().replace("\n", newline).encode())
    for path in sorted(folder.rglob("*.yaml")):
        name = str(path.relative_to(folder).with_suffix(""))
        if name == "config":
            continue  # the root config is trusted only in gutlab's own conf/
        ours = source(folder).load_config(name)
        hydras = FileConfigSource(provider="test", path=str(folder)).load_config(name)
        assert OmegaConf.to_container(ours.config) == OmegaConf.to_container(hydras.config)
        assert ours.header == hydras.header
        assert (ours.path, ours.provider) == (hydras.path, hydras.provider)


def test_row_hashes_are_the_hashes_of_a_copy_per_seed():
    install()
    from gutlab.cli import _register_resolvers

    _register_resolvers()
    with initialize_config_dir(version_base="1.3", config_dir=str(config_dir())):
        for overrides in (["experiment=robotarium", "scenario=robotarium_4v3", "method=gut"],
                          ["scenario=explore_obstacles", "scenario.information=linear"]):
            cfg = compose(config_name="config", overrides=overrides, return_hydra_config=True)
            expected = []
            for seed in (0, 4, 9):  # the hash as a row stores it: config minus hydra, its seed
                task = cfg.copy()
                with read_write(task), open_dict(task):
                    task.pop("hydra")
                    task.seed = seed
                expected.append(config_hash(task))
            assert row_hashes(cfg, [0, 4, 9]) == expected
            assert len(set(expected)) == 3


COUNT_CHECKS = """
import sys
import gutlab.jobs as jobs
import gutlab.cli as cli
calls = []
inner = jobs.prepare_job
jobs.prepare_job = lambda cfg: calls.append(1) or inner(cfg)
try:
    cli.main(sys.argv[1:])
finally:
    print("checks:", len(calls))
"""


def test_a_local_sweep_checks_each_job_once(tmp_path):
    folder = tmp_path / "sweep"
    result = subprocess.run(
        [sys.executable, "-c", COUNT_CHECKS, "run", "-m", "experiment=interaction", "trials=2",
         "scenario=explore_25v25", "scenario.explorers.count=4", "scenario.aliens.count=4",
         "scenario.max_steps=30", "method=gut_fc,gut_nc", f"hydra.sweep.dir={folder}"],
        capture_output=True, text=True, cwd=tmp_path, timeout=300, env=dict(os.environ))
    assert result.returncode == 0, result.stderr
    assert "checks: 2" in result.stdout  # two jobs (one per method), each checked once
    assert len(list(folder.rglob("result.json"))) == 4


def _pid() -> int:
    return os.getpid()


def test_joblib_workers_started_early_are_the_ones_the_launcher_then_uses():
    from hydra_plugins.hydra_joblib_launcher._core import process_joblib_cfg
    from hydra_plugins.hydra_joblib_launcher.joblib_launcher import JoblibLauncher
    from joblib import Parallel, delayed

    import hydra_plugins.gutlab_sweeper.gutlab_sweeper as sweeper

    launcher = JoblibLauncher(n_jobs=2, backend=None, prefer="processes", require=None,
                              verbose=0, timeout=None, pre_dispatch="2*n_jobs",
                              batch_size="auto", temp_folder=None, max_nbytes=None,
                              mmap_mode="r")  # the launcher's defaults (hydra/launcher=joblib)
    sweeper._WARMING.clear()
    sweeper.WARM_WORKERS.clear()
    sweeper._warm_joblib_workers(launcher)
    sweeper._warmed()
    assert len(sweeper.WARM_WORKERS) >= 1
    settings = dict(launcher.joblib, backend="loky")  # what Hydra's joblib launcher runs
    process_joblib_cfg(settings)
    used = set(Parallel(**settings)(delayed(_pid)() for _ in range(6)))
    assert used <= sweeper.WARM_WORKERS  # no new pool: the launcher reuses the started workers


def paper_configurations() -> list[list[str]]:
    """The overrides of every configuration the paper's presets sweep (seeds aside)."""
    import itertools

    import yaml

    from gutlab.tables import EXPERIMENTS

    found = []
    for name in EXPERIMENTS:
        preset = yaml.safe_load((config_dir() / "experiment" / f"{name}.yaml").read_text())
        axes = preset["axes"]
        for values in itertools.product(*axes.values()):
            found.append([f"experiment={name}",
                          *(f"{key}={value}" for key, value in zip(axes, values, strict=True))])
    return found


def _hashes_of_copies(cfg, seeds):
    expected = []
    for seed in seeds:
        task = cfg.copy()
        with read_write(task), open_dict(task):
            task.pop("hydra")
            task.seed = seed
        expected.append(config_hash(task))
    return expected


def test_one_resolution_hashes_every_paper_configuration_as_a_copy_per_seed_does():
    install()
    from gutlab.cli import _register_resolvers

    _register_resolvers()
    configurations = paper_configurations()
    assert len(configurations) == 42  # 15 interaction, 18 prediction, 9 robotarium
    with initialize_config_dir(version_base="1.3", config_dir=str(config_dir())):
        for overrides in configurations:
            cfg = compose(config_name="config", overrides=overrides, return_hydra_config=True)
            assert row_hashes(cfg, [0, 7]) == _hashes_of_copies(cfg, [0, 7]), overrides


@pytest.mark.parametrize("extra", ["+scenario.tag=${seed}", "+scenario.tag=seed${seed}",
                                   "seed=${oc.select:scenario.max_steps,0}",
                                   "+method.tag=${trials}", "+scenario.tag=${hydra:job.name}"])
def test_an_interpolation_on_the_command_line_hashes_as_a_copy_per_seed_does(extra):
    """One that names the seed must give each seed its own hash; the others resolve alike."""
    install()
    from gutlab.cli import _register_resolvers

    _register_resolvers()
    with initialize_config_dir(version_base="1.3", config_dir=str(config_dir())):
        cfg = compose(config_name="config", overrides=["scenario=robotarium_1v1", extra],
                      return_hydra_config=True)
        from hydra.core.hydra_config import HydraConfig

        HydraConfig.instance().set_config(cfg)
        assert row_hashes(cfg, [0, 3]) == _hashes_of_copies(cfg, [0, 3])


COMPARE_DERIVED = """
import sys
from hydra.core.plugins import Plugins
from omegaconf import OmegaConf
Plugins.instance()  # Hydra's plugin scan first: it executes the sweeper module again
import gutlab.cli as cli
from gutlab.jobs import row_hashes
from hydra_plugins.gutlab_sweeper import gutlab_sweeper as sweeper

counts = {"derived": 0, "swapped": 0}
inner = sweeper.Compositions.config

def task_part(cfg):
    return OmegaConf.to_container(OmegaConf.masked_copy(cfg, [k for k in cfg if k != "hydra"]),
                                  resolve=True)

def compared(self, overrides):
    derived, swapped = self.derived, self.swapped
    cfg = inner(self, overrides)
    if self.derived != derived:
        hydras = self.loader.load_sweep_config(self.master, list(overrides))
        assert OmegaConf.to_yaml(cfg) == OmegaConf.to_yaml(hydras), overrides
        assert OmegaConf.to_container(cfg) == OmegaConf.to_container(hydras), overrides
        assert task_part(cfg) == task_part(hydras), overrides
        assert row_hashes(cfg, [0, 1]) == row_hashes(hydras, [0, 1]), overrides
        assert OmegaConf.is_struct(cfg) and OmegaConf.is_struct(hydras)
        assert OmegaConf.is_readonly(cfg.hydra) == OmegaConf.is_readonly(hydras.hydra)
        assert OmegaConf.get_type(cfg, "hydra") is OmegaConf.get_type(hydras, "hydra")
        assert OmegaConf.get_cache(cfg) == OmegaConf.get_cache(hydras)
        for key in cfg:
            node, theirs = cfg._get_node(key), hydras._get_node(key)
            assert node._metadata == theirs._metadata, (overrides, key)
            assert node._get_parent() is cfg, (overrides, key)
        counts["derived"] += 1
        counts["swapped"] += self.swapped - swapped
    return cfg

sweeper.Compositions.config = compared
for name in sys.argv[1:]:
    try:
        cli.main(["validate", "-m", f"experiment={name}", "hydra.sweep.dir=sweep"])
    except SystemExit as stop:
        assert stop.code in (0, None), stop.code
print("derived:", counts["derived"], "swapped:", counts["swapped"])
"""


def test_a_derived_job_config_is_hydras_composition_for_every_paper_configuration(tmp_path):
    """The sweeper composes the first job of a set of group choices and derives the others
    (the second seed chunk, the other information models): for every job of the paper's
    three presets (10 seeds: two chunks each) the derived config is the one Hydra composes."""
    from gutlab.tables import EXPERIMENTS

    result = subprocess.run([sys.executable, "-c", COMPARE_DERIVED, *EXPERIMENTS],
                            capture_output=True, text=True, cwd=tmp_path, timeout=600,
                            env=dict(os.environ))
    assert result.returncode == 0, result.stderr[-3000:]
    # 84 jobs: 14 composed (interaction: 5 pairs covering its 3 scenarios and 5 methods;
    # the 6 prediction scenarios; robotarium: its diagonal), the other 70 derived, 32 of
    # them with other compositions' scenario, method and game nodes (interaction's other 10
    # pairs, robotarium's other 6, two seed chunks each), each compared with Hydra's own
    assert "derived: 70 swapped: 32" in result.stdout, result.stdout[-2000:]


COUNT_WORKER_COMPOSITIONS = """
import os

from hydra._internal import config_loader_impl

inner = config_loader_impl.ConfigLoaderImpl.load_sweep_config


def counted(self, master, overrides):
    with open(os.environ["GUTLAB_TEST_COMPOSED"], "a") as out:
        out.write(f"{os.getpid()}\\n")
    return inner(self, master, overrides)


config_loader_impl.ConfigLoaderImpl.load_sweep_config = counted
"""


def test_joblib_workers_run_the_configs_the_sweeper_composed(tmp_path):
    """Every process that composes a job's config notes its pid: with two joblib workers
    only the sweeper's process composes (two jobs of two seeds), and the rows are the ones
    Hydra's local launcher writes."""
    hook = tmp_path / "hook"
    hook.mkdir()
    (hook / "sitecustomize.py").write_text(COUNT_WORKER_COMPOSITIONS)
    composed = tmp_path / "composed.txt"
    env = dict(os.environ, GUTLAB_TEST_COMPOSED=str(composed),
               PYTHONPATH=os.pathsep.join([str(hook), os.environ.get("PYTHONPATH", "")]))
    rows = {}
    for launcher in ("joblib", "basic"):
        folder = tmp_path / launcher
        result = subprocess.run(
            [sys.executable, "-m", "gutlab", "run", "-m", "experiment=interaction", "trials=2",
             "scenario=explore_25v25", "scenario.explorers.count=4", "scenario.aliens.count=4",
             "scenario.max_steps=30", "method=gut_fc,gut_nc",
             f"hydra.sweep.dir={folder}", f"hydra/launcher={launcher}",
             *(["hydra.launcher.n_jobs=2"] if launcher == "joblib" else [])],
            capture_output=True, text=True, cwd=tmp_path, timeout=300, env=env)
        assert result.returncode == 0, result.stderr
        if launcher == "joblib":
            pids = composed.read_text().split()
            assert len(set(pids)) == 1, pids  # no worker composed a job
        rows[launcher] = {str(p.relative_to(folder)): json.loads(p.read_text())["config_hash"]
                          for p in folder.rglob("result.json")}
    assert len(rows["joblib"]) == 4 and rows["joblib"] == rows["basic"]


@pytest.mark.parametrize(("first", "second", "derived"), [
    ("seed=0", "seed=3", 1),
    ("scenario.max_steps=300", "scenario.max_steps=400", 1),
    ("scenario.max_steps=300", "scenario.max_steps=[3]", 0),  # a list: composed by Hydra
    ("scenario.end=all_lost", "~scenario.end", 0),  # another kind of override
    ("scenario=robotarium_1v1", "scenario=robotarium_1v2", 0),  # another group choice
])
def test_a_job_is_derived_only_from_values_it_can_set_as_hydra_does(first, second, derived):
    from hydra.core.global_hydra import GlobalHydra

    import hydra_plugins.gutlab_sweeper.gutlab_sweeper as sweeper

    install()
    from gutlab.cli import _register_resolvers

    _register_resolvers()
    rest = ["method=gut", "hydra.sweep.dir=sweep", "hydra.sweep.subdir=a"]
    with initialize_config_dir(version_base="1.3", config_dir=str(config_dir())):
        master = compose(config_name="config", overrides=["experiment=robotarium"],
                         return_hydra_config=True)
        loader = GlobalHydra.instance().config_loader()
        compositions = sweeper.Compositions(loader, master)
        base = ["scenario=robotarium_1v1", first, *rest]
        if second.startswith("scenario="):
            base = ["scenario.end=all_lost", first, *rest]
            second = ["scenario.end=all_lost", second, *rest]
        else:
            second = ["scenario=robotarium_1v1", second, *rest]
        compositions.config(base)
        cfg = compositions.config(second)
        assert compositions.derived == derived
        assert OmegaConf.to_yaml(cfg) == OmegaConf.to_yaml(loader.load_sweep_config(master,
                                                                                    second))


def _batch(configurations: int, seeds: int) -> list[list[str]]:
    """A preset's batch as the sweeper sees it: seeds outermost, a row folder per job."""
    return [[f"method=m{c}", f"seed={s}", f"hydra.sweep.subdir=m{c}/seed{s}"]
            for s in range(seeds) for c in range(configurations)]


@pytest.mark.parametrize(("configurations", "seeds"), [(3, 10), (5, 2), (1, 1), (2, 7), (1, 7)])
def test_a_sweep_on_several_workers_ends_on_single_seed_jobs(configurations, seeds):
    from gutlab.jobs import MAX_SEEDS_PER_JOB
    from hydra_plugins.gutlab_sweeper.gutlab_sweeper import _chunks

    batch = _batch(configurations, seeds)
    alone = _chunks(batch, 1)
    assert all(len(chunk) <= MAX_SEEDS_PER_JOB for chunk in alone)
    assert all(len({tuple(job[:1]) for job in chunk}) == 1 for chunk in alone)  # one config
    assert len(alone) == configurations * -(-seeds // MAX_SEEDS_PER_JOB)
    for workers in (2, 3):
        spread = _chunks(batch, workers)
        # the same jobs, each once, in the same order, the last `workers` chunks split
        assert [job for chunk in spread for job in chunk] == \
            [job for chunk in alone for job in chunk]
        kept = max(len(alone) - workers, 0)
        assert spread[:kept] == alone[:kept]
        assert all(len(chunk) == 1 for chunk in spread[kept:])
        assert len(spread) == kept + sum(len(chunk) for chunk in alone[kept:])


def test_jobs_are_handed_out_longest_first_a_never_timed_row_as_the_longest_row():
    from hydra_plugins.gutlab_sweeper.gutlab_sweeper import _Job, _longest_first

    def job(seeds, estimate=0.0):
        return _Job([f"seeds={seeds}"], None, [(s, f"s{s}") for s in range(seeds)],
                    estimate=estimate)

    order = _longest_first([job(1), job(2, 2.0), job(5, 10.0), job(5), job(1, 3.0)])
    assert [(len(j.rows), j.estimate) for j in order] == \
        [(5, 15.0), (5, 10.0), (1, 3.0), (1, 3.0), (2, 2.0)]  # the longest row: 3 s
    fresh = [job(5), job(1), job(2)]  # nothing timed yet: the order they came in
    assert _longest_first(list(fresh)) == fresh
    resumed = _longest_first([job(5, 5.0), job(1), job(2, 2.0)])  # the review's case
    assert [len(j.rows) for j in resumed] == [5, 2, 1]


def test_only_joblibs_workers_are_counted_for_the_tail():
    from hydra._internal.core_plugins.basic_launcher import BasicLauncher
    from hydra_plugins.hydra_joblib_launcher.joblib_launcher import JoblibLauncher

    from hydra_plugins.gutlab_sweeper.gutlab_sweeper import _joblib_workers

    def joblib(n_jobs):
        return JoblibLauncher(n_jobs=n_jobs, backend=None, prefer="processes", require=None,
                              verbose=0, timeout=None, pre_dispatch="2*n_jobs",
                              batch_size="auto", temp_folder=None, max_nbytes=None,
                              mmap_mode="r")

    assert _joblib_workers(BasicLauncher()) == 1  # one job at a time: no tail to split
    assert _joblib_workers(joblib(2)) == 2 and _joblib_workers(joblib(1)) == 1
    assert _joblib_workers(object()) == 1  # Ray, Slurm: not the sweeper's to see
