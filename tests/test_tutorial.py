"""docs/tutorial.md cannot rot: its files are written and its bash blocks run, in order, in an
empty folder, with a throwaway virtual environment layered on this one (so ``pip install -e .``
installs the tutorial's package there, never into the environment running the tests)."""

from __future__ import annotations

import importlib.util
import os
import re
import site
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
TUTORIAL = ROOT / "docs" / "tutorial.md"
FENCE = re.compile(r"^```(\w+)(?: file=(\S+))?\n(.*?)^```$", re.M | re.S)
"""A fenced block: its language, the file it writes (``file=...`` after the language) and its
text."""


def blocks() -> list[tuple[str, str | None, str]]:
    return FENCE.findall(TUTORIAL.read_text(encoding="utf-8"))


def _can_build_offline() -> bool:
    """Whether this environment builds an editable wheel itself (setuptools with bdist_wheel)."""
    import setuptools

    major, minor = (int(p) for p in setuptools.__version__.split(".")[:2])
    return importlib.util.find_spec("wheel") is not None or (major, minor) >= (70, 1)


def layered_venv(folder: Path) -> Path:
    """A venv without pip whose interpreter also sees this environment's packages (gutlab, its
    dependencies, pip), with ``gutlab`` and ``pip`` commands on its bin/; returns bin/."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(folder)], check=True,
                   timeout=120)
    bin_dir = folder / "bin"
    python = bin_dir / "python"
    own = subprocess.run([str(python), "-c", "import site; print(site.getsitepackages()[0])"],
                         capture_output=True, text=True, check=True).stdout.strip()
    parents = "; ".join(f"site.addsitedir({p!r})" for p in site.getsitepackages())
    Path(own, "_gutlab_parent.pth").write_text(f"import site; {parents}\n")
    isolation = "--no-build-isolation" if _can_build_offline() else ""
    shims = {
        "gutlab": f'exec "{python}" -m gutlab "$@"\n',
        "pip": (f'if [ "$1" = install ]; then shift; exec "{python}" -m pip install --no-deps '
                f'{isolation} "$@"; fi\nexec "{python}" -m pip "$@"\n'),
    }
    for name, body in shims.items():
        path = bin_dir / name
        path.write_text("#!/bin/sh\n" + body)
        path.chmod(0o755)
    return bin_dir


def test_every_block_is_a_file_or_a_command():
    found = blocks()
    assert sum(lang == "bash" for lang, _, _ in found) >= 4
    for lang, file, text in found:
        assert lang == "bash" or file, f"a {lang} block that writes no file:\n{text[:200]}"
        if file:
            assert not Path(file).is_absolute() and ".." not in Path(file).parts


def test_the_tutorial_runs_from_an_empty_folder(tmp_path):
    bin_dir = layered_venv(tmp_path / "venv")
    project = tmp_path / "project"
    project.mkdir()
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}",
           "VIRTUAL_ENV": str(bin_dir.parent), "PIP_DISABLE_PIP_VERSION_CHECK": "1"}
    env.pop("PYTHONHOME", None)
    outputs = []
    for _, file, text in blocks():
        if file:
            path = project / file
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
            continue
        result = subprocess.run(["bash", "-e", "-c", text], cwd=project, env=env,
                                capture_output=True, text=True, timeout=300)
        assert result.returncode == 0, f"$ {text}\n{result.stdout}\n{result.stderr}"
        outputs.append(result.stdout)
    solved = outputs[1]
    assert "level 'pace'" in solved and "level 'stride' | given run.vs.gusty" in solved
    assert "team decision (map): pace=" in solved
    table = (project / "results" / "corridor.md").read_text()
    assert "| always walk |" in table and "| GUT |" in table
    rows = sorted((project / "results" / "runs" / "corridor").rglob("result.json"))
    assert len(rows) == 6
