"""The code base stays ruff clean (the configuration is in pyproject.toml)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_ruff_clean():
    # ruff is in the test extra: a missing ruff fails here rather than passing unseen
    ruff = Path(sys.executable).parent / "ruff"
    if not ruff.exists():
        found = shutil.which("ruff")
        assert found is not None, "ruff is not installed (pip install -e '.[test]')"
        ruff = Path(found)
    folders = ["gutlab", "hydra_plugins", "tests", "benchmarks", "examples"]
    result = subprocess.run([str(ruff), "check", *folders], cwd=ROOT, capture_output=True,
                            text=True)
    assert result.returncode == 0, result.stdout + result.stderr
