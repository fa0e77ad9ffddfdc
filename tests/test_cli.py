"""The gutlab command, run as a user runs it (a subprocess), including its failures."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

GUTLAB = [sys.executable, "-m", "gutlab"]


def gutlab(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([*GUTLAB, *args], capture_output=True, text=True, cwd=cwd,
                          timeout=120)


def assert_user_error(result: subprocess.CompletedProcess, *fragments: str) -> None:
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    for fragment in fragments:
        assert fragment in result.stderr, result.stderr


def test_console_script_is_installed():
    script = Path(sys.executable).parent / "gutlab"
    result = subprocess.run([str(script), "--version"], capture_output=True, text=True)
    assert result.returncode == 0 and result.stdout.startswith("gutlab ")


def test_solve_prints_a_three_level_decision(tmp_path):
    result = gutlab("solve", "game=explore", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    out = result.stdout
    for level in ("what", "who", "how"):
        assert f"level {level!r}" in out
    assert "joint probability of each team strategy" in out
    assert "team decision (map): what=" in out
    assert list(tmp_path.iterdir()) == []  # solve writes nothing unless asked


def test_state_overrides_change_the_matrices(tmp_path):
    base = gutlab("solve", cwd=tmp_path).stdout
    other = gutlab("solve", "game.state.n=2", "game.state.m=9", cwd=tmp_path).stdout
    assert base.split("\n")[2:6] != other.split("\n")[2:6]


def test_nfg_files_open_in_gambit_and_give_the_printed_value(tmp_path):
    import pygambit

    result = gutlab("solve", "--nfg", str(tmp_path / "nfg"), "game.state.m=6")
    assert result.returncode == 0, result.stderr
    files = sorted((tmp_path / "nfg").glob("*.nfg"))
    assert files and files[0].name == "00_what.nfg"
    values = [float(line.split("value ")[1]) for line in result.stdout.splitlines()
              if "equilibrium:" in line]
    assert len(values) == len(files)
    for path, printed in zip(files, values, strict=True):
        game = pygambit.read_nfg(str(path))
        equilibrium = pygambit.nash.lp_solve(game, rational=False).equilibria[0]
        ally = next(iter(game.players))
        value = float(equilibrium.payoff(ally))
        sign = -1.0 if "negated" in game.title else 1.0
        assert sign * value == pytest.approx(printed, rel=1e-5, abs=1e-9)


def test_validate_and_list():
    result = gutlab("validate", "game=explore_code")
    assert result.returncode == 0, result.stderr
    assert "ok: game 'explore_code'" in result.stdout
    listed = gutlab("list")
    assert listed.returncode == 0
    for name in ("gambit", "map", "sample", "first_nonzero", "poisson_mean", "piecewise"):
        assert f"  {name} " in listed.stdout
    only = gutlab("list", "rule").stdout
    assert only.startswith("rule:") and "solver:" not in only


def test_unknown_rule_is_one_line_with_suggestion():
    assert_user_error(gutlab("solve", "rule=mpa"), "unknown rule 'mpa'", "did you mean 'map'")


def test_unknown_game_is_a_user_error():
    assert_user_error(gutlab("solve", "game=explor"), "explor")


def test_unknown_override_key_is_a_user_error():
    assert_user_error(gutlab("solve", "game.state.nn=1"), "nn")


def test_unknown_command_suggests():
    assert_user_error(gutlab("slove"), "unknown command 'slove'", "did you mean 'solve'")


def test_unknown_list_kind():
    assert_user_error(gutlab("list", "rules"), "did you mean 'rule'")


def test_user_config_dir_and_its_errors_name_the_file(tmp_path):
    games = tmp_path / "game"
    games.mkdir()
    good = {"levels": {"only": {"objective": "max", "ally": ["a", "b"], "adversary": ["c", "d"],
                                "payoff": {"table": [[3, 0], [0, 1]]}}}}
    import yaml

    (games / "mine.yaml").write_text(yaml.safe_dump(good))
    result = gutlab("solve", "--config-dir", str(tmp_path), "game=mine")
    assert result.returncode == 0, result.stderr
    assert "ally:      a 0.2500, b 0.7500" in result.stdout
    good["levels"]["only"]["payoff"] = "3 * ab"
    (games / "bad.yaml").write_text(yaml.safe_dump(good))
    assert_user_error(gutlab("validate", "--config-dir", str(tmp_path), "game=bad"),
                      str(games / "bad.yaml"), "levels.only.payoff", "unknown variable 'ab'")


def test_searchpath_override_works(tmp_path):
    (tmp_path / "game").mkdir()
    (tmp_path / "game" / "pennies.yaml").write_text(
        "levels:\n  flip:\n    objective: max\n    ally: [h, t]\n    adversary: [h, t]\n"
        "    payoff: {table: [[1, -1], [-1, 1]]}\n")
    result = gutlab("solve", f"hydra.searchpath=[file://{tmp_path}]", "game=pennies")
    assert result.returncode == 0, result.stderr
    assert "value 0" in result.stdout and "h 0.5000, t 0.5000" in result.stdout


def test_sample_rule_uses_the_seed():
    first = gutlab("solve", "rule=sample", "seed=4", "game.state.m=6").stdout
    again = gutlab("solve", "rule=sample", "seed=4", "game.state.m=6").stdout
    assert first == again


INTERRUPTED = "gutlab: interrupted; the rows already written are kept (run it again to go on)\n"


def interrupted(tmp_path: Path, launch: list[str], body: str) -> subprocess.CompletedProcess:
    """``gutlab run`` whose work is ``body`` (lines of a function of ``args``), started as
    ``launch`` says, its stdout block-buffered as a pipe's is."""
    import os

    (tmp_path / "interrupt.py").write_text(
        "import atexit, os, signal, time\n"
        "import gutlab.cli as cli\n"
        "from gutlab.errors import GutlabError\n"
        "def stopped(args):\n" + "".join(f"    {line}\n" for line in body.splitlines())
        + "cli._main = stopped\n"
        "cli.main(['run'])\n")
    env = {name: value for name, value in os.environ.items() if name != "PYTHONUNBUFFERED"}
    return subprocess.run([sys.executable, *launch], capture_output=True, text=True,
                          cwd=tmp_path, env=env, timeout=60)


LAUNCHES = pytest.mark.parametrize("launch", [["-m", "interrupt"], ["interrupt.py"]],
                                   ids=["python -m", "a script"])


@LAUNCHES
@pytest.mark.parametrize("where", [
    "raise KeyboardInterrupt",  # a Ctrl-C in gutlab's own code
    "exec('raise KeyboardInterrupt')",  # in an exec of source text (dataclasses, namedtuple)
])
def test_ctrl_c_is_one_line_and_the_process_ends_by_sigint(tmp_path, where, launch):
    """Wherever the KeyboardInterrupt comes from and however gutlab was started, one line and
    death by SIGINT (a calling shell script sees the Ctrl-C; its $? is 130), after Python's
    clean-up (what was printed is flushed), a second Ctrl-C during it ignored. SystemExit(130)
    gave status 130, except under ``python -m`` after an exec, where CPython ended the
    process by SIGINT."""
    import signal

    done = interrupted(tmp_path, launch, "print('printed before the Ctrl-C')\n"
                       "atexit.register(lambda: (open('cleaned-up', 'w').close(),\n"
                       "                         os.kill(os.getpid(), signal.SIGINT)))\n"
                       + where)
    assert done.returncode == -signal.SIGINT, done.stderr
    assert done.stderr == INTERRUPTED
    assert done.stdout == "printed before the Ctrl-C\n"
    assert (tmp_path / "cleaned-up").exists()  # (the atexit callbacks ran)


@LAUNCHES
@pytest.mark.parametrize("made_of_it", [
    "cli._fail(GutlabError('a bad key'))",  # reported as gutlab's error, exit 2
    "raise SystemExit(2)",
    "raise AttributeError('a node half re-parented')",  # a traceback
])
def test_a_ctrl_c_a_library_turned_into_an_error_still_ends_as_interrupted(
        tmp_path, made_of_it, launch):
    import signal

    done = interrupted(tmp_path, launch, "try:\n"
                       "    os.kill(os.getpid(), signal.SIGINT)\n"
                       "    time.sleep(5)\n"
                       "except KeyboardInterrupt:\n"
                       f"    {made_of_it}")
    assert done.returncode == -signal.SIGINT, done.stderr
    assert done.stderr == INTERRUPTED and done.stdout == ""


def test_ctrl_c_with_the_reader_of_stdout_gone_is_still_one_line(tmp_path):
    """The Ctrl-C also stopped the program reading gutlab's output (``gutlab ... | less``):
    what gutlab had printed is dropped, with no BrokenPipeError at exit."""
    import os
    import signal

    interrupted(tmp_path, ["interrupt.py"], "pass")  # (writes the script)
    script = (tmp_path / "interrupt.py").read_text().replace(
        "    pass\n", "    print('printed before the Ctrl-C')\n    raise KeyboardInterrupt\n")
    (tmp_path / "interrupt.py").write_text(script)
    env = {name: value for name, value in os.environ.items() if name != "PYTHONUNBUFFERED"}
    reader, writer = os.pipe()
    os.close(reader)
    try:
        done = subprocess.run([sys.executable, "interrupt.py"], stdout=writer,
                              stderr=subprocess.PIPE, text=True, cwd=tmp_path, env=env,
                              timeout=60)
    finally:
        os.close(writer)
    assert done.returncode == -signal.SIGINT, done.stderr
    assert done.stderr == INTERRUPTED
