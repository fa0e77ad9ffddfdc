"""A sweep job runs on the config the sweeper composed (gutlab_sweeper._run_composed, Hydra's
run_job without its copies): the task sees what Hydra's run_job gives it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

OBSERVE = textwrap.dedent('''
    """Test-only: each sweep job notes what its task sees (observed.json in its folder)."""
    import json
    import os
    from pathlib import Path

    import gutlab.cli as _cli

    _inner = _cli._run_sweep_job

    def _observed(cfg, job, out):
        from hydra.core.hydra_config import HydraConfig

        node = HydraConfig.get()
        (Path(out) / "observed.json").write_text(json.dumps({
            "foo": os.environ.get("GUTLAB_TEST_FOO"), "id": str(node.job.id),
            "num": node.job.num, "output_dir": node.runtime.output_dir, "out": str(out),
            "cwd": os.getcwd(), "scenario": cfg.scenario.profile}))
        return _inner(cfg, job, out)

    _cli._run_sweep_job = _observed
''')


@pytest.mark.parametrize("launcher", ["local", "joblib"])
def test_a_composed_job_sees_its_folder_env_and_numbers_as_hydra_gives_them(tmp_path,
                                                                            launcher):
    hooks = tmp_path / "hooks"
    hooks.mkdir()
    (hooks / "sitecustomize.py").write_text(OBSERVE)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(hooks), *filter(None, [os.environ.get("PYTHONPATH")])])}
    extra = (["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"] if launcher == "joblib"
             else [])
    done = subprocess.run(
        [sys.executable, "-m", "gutlab", "run", "-m", "experiment=robotarium", "trials=1",
         "scenario=robotarium_1v1", "method=random,greedy",
         "+hydra.job.env_set.GUTLAB_TEST_FOO=bar", *extra],
        capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    assert done.returncode == 0, done.stderr
    seen = [json.loads(p.read_text()) for p in sorted(tmp_path.rglob("observed.json"))]
    assert len(seen) == 2
    for item in seen:
        assert item["foo"] == "bar"  # hydra.job.env_set, during the job
        assert item["output_dir"] == str(Path(item["out"]).resolve())
        assert Path(item["out"]).is_relative_to(tmp_path / "results" / "runs" / "robotarium")
        assert item["cwd"] == str(tmp_path)  # hydra.job.chdir is false
        assert item["scenario"] == "robotarium"
    numbers = sorted(item["num"] for item in seen)
    assert numbers == [0, 1]
    ids = sorted(item["id"] for item in seen)
    assert ids == (["0", "1"] if launcher == "local" else ["cli_0", "cli_1"])
    assert "GUTLAB_TEST_FOO" not in os.environ
