"""An installed package's own conf/ (entry-point group gutlab.conf), found without --config-dir
and checked as data exactly as a --config-dir's files are."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from gutlab.cli import with_conf_packages
from gutlab.results import write_row

ROOT = Path(__file__).resolve().parent.parent

PENNIES = """\
name: pennies
levels:
  only:
    objective: max
    ally: [heads, tails]
    adversary: [heads, tails]
    payoff: {table: [[1, -1], [-1, 1]]}
"""

PRESET = """\
name: pkgexp
trials: 3
axes:
  method: [gut]
path: [method, seed]
tables:
  - file: pkg_table
    rows:
      key: method
      blocks:
        - {label: slow, where: {ratio: 1.05}, values: {gut: GUT}}
        - {label: fast, where: {ratio: 1.5}, values: {gut: GUT}}
    where: {scenario: robotarium_1v1}
    metrics:
      - {name: wr, aggregate: rate, interval: none}
      - {name: n, field: cost_n, aggregate: count, keys: [cost]}
      - {name: sd, aggregate: std, keys: [cost]}
      - {name: lo, aggregate: minimum, keys: [cost]}
      - {name: q1, aggregate: quantile, q: 0.25, keys: [cost]}
      - {name: hi, aggregate: maximum, keys: [cost]}
figures:
  - file: pkg_box
    groups: {key: ratio, values: {1.05: slow, 1.5: fast}}
    where: {scenario: robotarium_1v1, method: gut}
    panels:
      - {label: cost, kind: box, keys: [cost]}
"""
COSTS = {1.05: [1.0, 2.0, 4.0], 1.5: [3.0, 3.0, 9.0]}


def install_fake_package(site: Path, files: dict[str, str], *, value: str = "fakepkg") -> None:
    """A package ``fakepkg`` with ``conf/<files>`` and a dist-info declaring the entry point,
    found by importlib.metadata on ``site`` (what ``pip install`` leaves behind)."""
    package = site / "fakepkg"
    package.mkdir(parents=True)
    (package / "__init__.py").write_text("")
    for name, text in files.items():
        path = package / "conf" / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    info = site / "fakepkg-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: fakepkg\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[gutlab.conf]\nfake = {value}\n")


def gutlab(site: Path, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), str(ROOT)])}
    return subprocess.run([sys.executable, "-m", "gutlab", *args], capture_output=True,
                          text=True, cwd=cwd, env=env, timeout=120)


def test_a_package_game_is_found_without_config_dir(tmp_path):
    site = tmp_path / "site"
    install_fake_package(site, {"game/pennies.yaml": PENNIES})
    result = gutlab(site, "solve", "game=pennies", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "team decision (map): only=" in result.stdout
    without = gutlab(tmp_path / "empty", "solve", "game=pennies", cwd=tmp_path)
    assert without.returncode == 2 and "pennies" in without.stderr


def test_a_users_searchpath_and_the_package_are_both_searched(tmp_path):
    site = tmp_path / "site"
    install_fake_package(site, {"game/pennies.yaml": PENNIES})
    mine = tmp_path / "mine" / "game"
    mine.mkdir(parents=True)
    (mine / "other.yaml").write_text(PENNIES.replace("pennies", "other"))
    for game in ("pennies", "other"):
        result = gutlab(site, "solve", f"hydra.searchpath=[file://{mine.parent}]",
                        f"game={game}", cwd=tmp_path)
        assert result.returncode == 0, result.stderr


def test_a_package_file_is_checked_as_data(tmp_path):
    site = tmp_path / "site"
    evil = PENNIES + "hydra:\n  callbacks: {x: {_target_: os.system}}\n"
    install_fake_package(site, {"game/evil.yaml": evil})
    result = gutlab(site, "solve", "game=evil", cwd=tmp_path)
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert "evil.yaml" in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_a_package_cannot_replace_a_builtin_file(tmp_path):
    site = tmp_path / "site"
    install_fake_package(site, {"game/explore.yaml": PENNIES})
    result = gutlab(site, "solve", "game=explore", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "level 'what'" in result.stdout  # gutlab's own explore tree


def test_a_package_config_yaml_never_becomes_the_root(tmp_path):
    site = tmp_path / "site"
    install_fake_package(site, {"game/pennies.yaml": PENNIES, "config.yaml": "seed: 1\n"})
    result = gutlab(site, "solve", "game=pennies", "--cfg", "job", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "seed: 0" in result.stdout  # the package's config.yaml is never the root


def test_package_presets_join_gutlab_tables_and_figures(tmp_path):
    """Its preset's table (rows over two keys, descriptive statistics) and box-plot figure
    come out of the ordinary commands."""
    import csv

    site = tmp_path / "site"
    install_fake_package(site, {"experiment/pkgexp.yaml": PRESET})
    for ratio, costs in COSTS.items():
        for seed, cost in enumerate(costs):
            row = {"experiment": "pkgexp", "scenario": "robotarium_1v1", "method": "gut",
                   "seed": seed, "outcome": "win" if cost < 5 else "loss", "ratio": ratio,
                   "cost": cost}
            write_row(tmp_path / "runs" / "pkgexp" / str(ratio) / f"seed{seed}" / "result.json",
                      row)
    out = tmp_path / "out"
    for command in ("tables", "figures"):
        result = gutlab(site, command, "--runs", str(tmp_path / "runs"), "--out", str(out),
                        "--trials", "3", "--only", "pkgexp", cwd=tmp_path)
        assert result.returncode == 0, result.stderr
    records = list(csv.DictReader((out / "pkg_table.csv").open()))
    assert [(r["block"], r["ratio"]) for r in records] == [("slow", "1.05"), ("fast", "1.5")]
    slow, fast = records
    assert (slow["cost_n"], slow["lo"], slow["hi"]) == ("3", "1.000000", "4.000000")
    assert float(slow["sd"]) == pytest.approx(1.527525, abs=1e-6)  # sample sd of 1, 2, 4
    assert float(slow["q1"]) == pytest.approx(1.5)  # linear: halfway between 1 and 2
    assert float(fast["wr"]) == pytest.approx(2 / 3) and float(fast["q1"]) == 3.0
    assert (out / "pkg_box.png").read_bytes().startswith(b"\x89PNG")


def test_an_entry_point_without_conf_is_one_line(tmp_path):
    site = tmp_path / "site"
    install_fake_package(site, {"game/pennies.yaml": PENNIES}, value="no_such_package")
    result = gutlab(site, "solve", "game=pennies", cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "no_such_package" in result.stderr and "gutlab.conf" in result.stderr


def test_a_dotted_entry_point_is_refused_without_running_its_parent(tmp_path):
    """Finding ``fakepkg.sub`` would import ``fakepkg``: a conf entry point names a top-level
    package, and nothing of it runs."""
    site = tmp_path / "site"
    install_fake_package(site, {"game/pennies.yaml": PENNIES}, value="fakepkg.sub")
    (site / "fakepkg" / "__init__.py").write_text("print('RAN')\nraise RuntimeError('boom')\n")
    (site / "fakepkg" / "sub").mkdir()
    result = gutlab(site, "solve", "game=pennies", cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert "RAN" not in result.stdout and "top-level" in result.stderr


@pytest.mark.parametrize(("given", "expected"), [
    (["game=x"], ["game=x", "hydra.searchpath=['file:///pkg/conf']"]),
    (["hydra.searchpath=[file:///a]"], ["hydra.searchpath=[file:///a,'file:///pkg/conf']"]),
    (["hydra.searchpath=[]"], ["hydra.searchpath=['file:///pkg/conf']"]),
])
def test_the_search_path_override_merges_with_the_users(monkeypatch, given, expected):
    monkeypatch.setattr("gutlab.cli.conf_packages", lambda: (Path("/pkg/conf"),))
    assert with_conf_packages(given) == expected
