"""The README's Ray path, run: a sweep on a local Ray cluster gives the basic launcher's rows."""

from __future__ import annotations

import importlib.util
from collections.abc import Iterator
from pathlib import Path

import pytest

EXTRA = "pip install -e '.[ray]'"
for _module in ("ray", "hydra_plugins.hydra_ray_launcher"):
    if importlib.util.find_spec(_module) is None:
        pytest.skip(f"{_module} is not installed; the Ray launcher test needs the ray extra "
                    f"({EXTRA})", allow_module_level=True)

try:
    from ray_cluster import RayCluster, local_ray_cluster
    from test_cli_run import gutlab, rows
except ImportError:
    from tests.ray_cluster import RayCluster, local_ray_cluster
    from tests.test_cli_run import gutlab, rows

SWEEP = ["experiment=interaction", "trials=2", "scenario=explore_25v25",
         "method=gut_nc,gut_fc", "scenario.explorers.count=4", "scenario.aliens.count=4",
         "scenario.max_steps=60"]
"""Two methods x two seeds of the smallest world: two jobs (a configuration's seeds run in one
job), four rows, two jobs at a time on two CPUs."""

JOBS = 2


@pytest.fixture
def ray_cluster(monkeypatch: pytest.MonkeyPatch) -> Iterator[RayCluster]:
    with local_ray_cluster(num_cpus=2) as cluster:
        for name, value in cluster.driver_env.items():
            monkeypatch.setenv(name, value)
        yield cluster


def test_ray_launcher_gives_the_basic_launchers_rows(tmp_path: Path, ray_cluster: RayCluster):
    basic = gutlab("run", "-m", *SWEEP, f"hydra.sweep.dir={tmp_path / 'basic'}", cwd=tmp_path)
    assert basic.returncode == 0, basic.stderr
    # The README's command, plus the override hydra-ray-launcher 1.2 needs to join a running
    # cluster: it sets object_store_memory itself, and ray.init refuses it with an address.
    on_ray = gutlab("run", "-m", *SWEEP, f"hydra.sweep.dir={tmp_path / 'ray'}",
                    "hydra/launcher=ray", f"hydra.launcher.ray.init.address={ray_cluster.address}",
                    "+hydra.launcher.ray.init.object_store_memory=null", "-v", cwd=tmp_path)
    assert on_ray.returncode == 0, on_ray.stderr
    log = on_ray.stdout + on_ray.stderr
    assert f"Ray Launcher is launching {JOBS} jobs" in log
    assert f"Connecting to existing Ray cluster at address: {ray_cluster.address}" in log
    expected = rows(tmp_path / "basic")
    assert len(expected) == 2 * JOBS
    assert rows(tmp_path / "ray") == expected
