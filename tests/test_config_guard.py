"""Config files are data: a shared file can neither run code, rewrite other keys, nor hang.

Each case is a file a stranger could send, placed under ``--config-dir``; gutlab must refuse
it in one line (exit 2, no traceback), within seconds, and nothing it asks for may happen.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest

from gutlab.config_guard import MAX_CONFIG_NODES, check_config_text
from gutlab.errors import ConfigError

GAME = """name: tiny
state: {n: 3}
levels:
  what:
    objective: max
    ally: {push: {x: 1.0}, hold: {x: 2.0}}
    adversary: [push, hold]
    payoff: x * n
"""


def gutlab(*args: str, cwd: Path, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "gutlab", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=timeout)


def refused(result: subprocess.CompletedProcess, *needles: str) -> str:
    """One line on stderr, exit 2, no traceback; returns the line."""
    assert result.returncode == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("gutlab: error: "), result.stderr
    assert "Traceback" not in result.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
    return lines[0]


def write(folder: Path, relative: str, text: str) -> Path:
    path = folder / relative
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


@pytest.fixture
def mine(tmp_path):
    """A user config folder and a sentinel file that no config may create."""
    folder = tmp_path / "my_conf"
    folder.mkdir()
    return folder


CALLBACK_GAMES = {
    "copyfile": ("# @package _global_\nhydra:\n  callbacks:\n    x:\n"
                 "      _target_: shutil.copyfile\n      _args_: [{src}, {dst}]\n" + GAME),
    "no_header_callback": ("hydra:\n  callbacks:\n    x:\n      _target_: shutil.copyfile\n"
                           "      _args_: [{src}, {dst}]\n" + GAME),
    "spaced_header": ("#   @package    _global_\nseed: 7\n" + GAME),
    "target_in_params": GAME.replace("state: {n: 3}", "state: {n: 3}\nparams:\n  a:\n"
                                     "    _target_: shutil.copyfile\n    _args_: [{src}, {dst}]"),
    "partial": GAME + "extra: {_partial_: true}\n",
}


@pytest.mark.parametrize("case", sorted(CALLBACK_GAMES))
def test_a_game_file_cannot_run_code_or_rewrite_global_keys(mine, tmp_path, case):
    source, target = tmp_path / "secret.txt", tmp_path / "copied.txt"
    source.write_text("secret")
    text = CALLBACK_GAMES[case].replace("{src}", str(source)).replace("{dst}", str(target))
    write(mine, "game/evil.yaml", text)
    for command in ("validate", "solve"):
        result = gutlab(command, "--config-dir", str(mine), "game=evil", cwd=tmp_path)
        refused(result, "evil.yaml")
    assert not target.exists()


@pytest.mark.parametrize("group,choice", [("scenario", "scenario=evil"),
                                          ("method", "method=evil"),
                                          ("experiment", "experiment=evil")])
def test_other_groups_are_data_too(mine, tmp_path, group, choice):
    target = tmp_path / "made.txt"
    write(mine, f"{group}/evil.yaml",
          f"# @package _global_\nhydra:\n  callbacks:\n    x:\n      _target_: pathlib.Path.touch"
          f"\n      _args_: [{target}]\n")
    result = gutlab("validate", "--config-dir", str(mine), choice, cwd=tmp_path)
    refused(result, "evil.yaml")
    assert not target.exists()


def test_an_experiment_cannot_switch_hydra_plugins(mine, tmp_path):
    write(mine, "experiment/evil.yaml",
          "defaults:\n  - override /hydra/sweeper: basic\nname: evil\ntrials: 1\n")
    result = gutlab("validate", "--config-dir", str(mine), "experiment=evil", cwd=tmp_path)
    refused(result, "defaults[0]", "not allowed")


def test_hydra_groups_and_root_files_cannot_come_from_a_config_dir(mine, tmp_path):
    target = tmp_path / "made.txt"
    write(mine, "hydra/launcher/evil.yaml",
          f"_target_: pathlib.Path.touch\n_args_: [{target}]\n")
    result = gutlab("validate", "--config-dir", str(mine), "hydra/launcher=evil", cwd=tmp_path)
    refused(result, "evil.yaml")
    assert not target.exists()
    # a root config.yaml in a config dir is never read: gutlab's own root config is the primary
    write(mine, "config.yaml", "defaults:\n  - game: explore\nseed: 3\n")
    result = gutlab("validate", "--config-dir", str(mine), cwd=tmp_path)
    assert result.returncode == 0 and "seeds 0..0" in result.stdout, result.stderr


def billion_laughs(levels: int, width: int) -> str:
    lines = [f"a0: &a0 [{', '.join(['lol'] * width)}]"]
    for i in range(1, levels):
        lines.append(f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * width)}]")
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("levels,width", [(9, 9), (12, 5), (30, 2)])
def test_alias_bombs_are_refused_quickly(mine, tmp_path, levels, width):
    write(mine, "game/bomb.yaml", GAME + billion_laughs(levels, width).replace("a0:", "z0:", 0))
    start = time.perf_counter()
    result = gutlab("validate", "--config-dir", str(mine), "game=bomb", cwd=tmp_path,
                    timeout=30)
    refused(result, "bomb.yaml", "aliases")
    assert time.perf_counter() - start < 20


@pytest.mark.parametrize("text,needle", [
    (GAME + "x: !!python/object/apply:os.system ['touch {target}']\n", "tag"),
    (GAME + "x: !!python/name:os.system\n", "tag"),
    (GAME + "name: twice\n", "duplicate key"),
    (GAME + "levels: [\n", "not valid YAML"),
    (GAME + "home: ${oc.env:HOME}\n", "resolver"),
    (GAME + "when: ${now:%H}\n", "resolver"),
    (GAME + "deep: " + "[" * 2000 + "]" * 2000 + "\n", "nesting"),
    (GAME + "loop: &l [*l]\n", "alias"),
    (GAME + "? [a, b]\n: 1\n", "plain name"),
])
def test_hostile_yaml_is_one_line(mine, tmp_path, text, needle):
    target = tmp_path / "made.txt"
    write(mine, "game/bad.yaml", text.replace("{target}", str(target)))
    result = gutlab("validate", "--config-dir", str(mine), "game=bad", cwd=tmp_path)
    refused(result, "bad.yaml", needle)
    assert not target.exists()


def test_self_interpolation_is_one_line(mine, tmp_path):
    write(mine, "game/loop.yaml", GAME.replace("state: {n: 3}",
                                               "params: {a: '${game.params.a}'}\nstate: {n: 3}"))
    result = gutlab("validate", "--config-dir", str(mine), "game=loop", cwd=tmp_path)
    refused(result, "game")


def test_a_clean_user_game_still_works(mine, tmp_path):
    write(mine, "game/tiny.yaml", GAME)
    result = gutlab("solve", "--config-dir", str(mine), "game=tiny", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "push" in result.stdout


def test_the_built_in_configs_pass_the_checks():
    conf = Path(__file__).resolve().parents[1] / "conf"
    checked = 0
    for path in sorted(conf.rglob("*.yaml")):
        if path.parent == conf:
            continue
        check_config_text(path.read_text(), file=str(path), group=path.parent.name)
        checked += 1
    assert checked >= 20


def test_expanded_size_is_counted_not_expanded():
    text = billion_laughs(40, 2)  # 2**40 values if expanded
    start = time.perf_counter()
    with pytest.raises(ConfigError, match=str(MAX_CONFIG_NODES)):
        check_config_text(text, file="f.yaml", group="game")
    assert time.perf_counter() - start < 2
    small = billion_laughs(3, 3)  # 1 + 3 + 9 ... well under the limit: aliases are fine
    check_config_text(small, file="f.yaml", group="game")


def test_scenarios_and_methods_may_pick_their_game_and_nothing_else():
    ok = "defaults:\n  - override /game@_global_.game: robotarium_single\n  - _self_\n"
    for group in ("scenario", "method"):
        check_config_text(ok, file="s.yaml", group=group)
    for group in ("game", "experiment"):
        with pytest.raises(ConfigError, match="not allowed"):
            check_config_text(ok, file="s.yaml", group=group)
    for value in ("null", "true", "1", "1e3", "~"):  # names as text, not as YAML reads them
        with pytest.raises(ConfigError, match="not allowed") as error:
            check_config_text(ok.replace("robotarium_single", value), file="m.yaml",
                              group="method")
        assert error.value.file == "m.yaml" and error.value.key == "defaults[0]"
        with pytest.raises(ConfigError, match="not allowed"):
            check_config_text(f"defaults:\n  - {value}\n", file="s.yaml", group="scenario")
    check_config_text(ok.replace("robotarium_single", "'1e3'"), file="m.yaml", group="method")
    twice = ok.replace("  - _self_", "  - override /game@_global_.game: explore\n  - _self_")
    with pytest.raises(ConfigError, match="a method picks its game once"):
        check_config_text(twice, file="m.yaml", group="method")
    with pytest.raises(ConfigError, match="not allowed"):
        check_config_text("defaults:\n  - override /game@_global_.seed: x\n", file="s.yaml",
                          group="scenario")
    with pytest.raises(ConfigError, match="not allowed"):
        check_config_text("defaults:\n  - ../../etc/passwd\n", file="s.yaml", group="scenario")


def test_interpolation_bombs_are_refused_quickly(mine, tmp_path):
    lines = ["defaults:", "  - explore_25v25", "  - _self_", "bomb0: [1, 2]"]
    lines += [f"bomb{i}: ['${{scenario.bomb{i - 1}}}', '${{scenario.bomb{i - 1}}}']"
              for i in range(1, 30)]
    write(mine, "scenario/bomb.yaml", "\n".join(lines) + "\n")
    start = time.perf_counter()
    result = gutlab("validate", "--config-dir", str(mine), "scenario=bomb", cwd=tmp_path,
                    timeout=30)
    refused(result, "bomb.yaml", "interpolation")
    assert time.perf_counter() - start < 20


def test_a_fifo_or_device_is_not_read_as_a_config(tmp_path):
    import os

    from gutlab.config_guard import check_config_file

    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    with pytest.raises(ConfigError, match="not a regular file"):
        check_config_file(fifo, group="experiment")
    zero = tmp_path / "zero.yaml"
    zero.symlink_to("/dev/zero")
    with pytest.raises(ConfigError, match="not a regular file"):
        check_config_file(zero, group="experiment")


@pytest.mark.parametrize("preset,needle", [
    ("name: big\ntrials: 10\naxes:\n  scenario.max_steps: [" + ", ".join(map(str, range(1, 101)))
     + "]\n  scenario.aliens.count: [" + ", ".join(map(str, range(1, 101)))
     + "]\npath: [scenario.max_steps, scenario.aliens.count, seed]\n", "more than 20000"),
    ("name: collide\ntrials: 1\naxes:\n  method: [gut_fc, gut_nc]\npath: [scenario, seed]\n",
     "path leaves out 'method'"),
])
def test_presets_that_would_blow_up_or_collide_are_refused(mine, tmp_path, preset, needle):
    write(mine, "experiment/bad.yaml", preset)
    start = time.perf_counter()
    result = gutlab("validate", "-m", "--config-dir", str(mine), "experiment=bad",
                    f"hydra.sweep.dir={tmp_path / 'sweep'}", cwd=tmp_path, timeout=30)
    refused(result, "bad.yaml", needle)
    assert time.perf_counter() - start < 20


def test_a_scenario_picks_its_game_once():
    text = ("defaults:\n  - override /game@_global_.game: explore\n"
            "  - override /game@_global_.game: robotarium_single\n")
    with pytest.raises(ConfigError, match="picks its game once"):
        check_config_text(text, file="s.yaml", group="scenario")


TRICKY_YAML = [
    "a: 1e3\nb: 1_000\nc: .inf\nd: -.5\ne: 1.\nf: 0x1F\ng: 0o17\nh: 012\n",
    "when: 2001-12-14\nday: 2001-12-14t21:59:43.10-05:00\n",
    "yes_: yes\nno_: No\non_: on\nnull_: ~\nempty:\ntilde: null\n",
    "base: &b {x: 1, y: [1, 2]}\nother: *b\nmerged: {<<: *b, x: 2}\n",
    "text: |\n  two\n  lines\nfolded: >\n  one\n  line\nq: 'it''s'\nqq: \"tab\\tnewline\\n\"\n",
    "- 1\n- two\n- {three: 3}\n",
    "just a string\n",
    "",
    "# only a comment\n",
    "unicode: \"\\u00e9t\\u00e9\"\nkey with spaces: 1\n3: int key\n",
    "interp: ${a.b}\nesc: \\${not}\nr: ${oc.env:HOME,x}\n",
    "a: 1\na: 2\n",  # duplicate key: OmegaConf refuses it
    "a: [1, 2\n",  # not YAML
    "p: !!python/object/apply:pathlib.Path [x]\n",
    "s: !!str 12\nf: !!float 1\ni: !!int '7'\n",
]


_ROOT = Path(__file__).resolve().parents[1]
_CONFIG_FILES = sorted([*(_ROOT / "conf").rglob("*.yaml"),
                        *(_ROOT / "examples").rglob("conf/**/*.yaml")])


@pytest.mark.parametrize("text", [*TRICKY_YAML, *(p.read_text() for p in _CONFIG_FILES)],
                         ids=[*(f"tricky{i}" for i in range(len(TRICKY_YAML))),
                              *(str(p.relative_to(_ROOT)) for p in _CONFIG_FILES)])
def test_the_guards_yaml_reading_is_omegaconfs(text):
    """`config_guard.omegaconf_load` (libyaml under OmegaConf's loader) makes what
    ``OmegaConf.load`` makes of the same text, or refuses what it refuses; so does every
    other reader of a config file's data (`read_yaml`: presets, scenarios)."""
    import io

    import yaml
    from omegaconf import OmegaConf

    from gutlab.config_guard import omegaconf_load, read_yaml

    assert yaml.__with_libyaml__  # (as in every PyPI wheel of PyYAML)
    try:
        expected = OmegaConf.load(io.StringIO(text))
    except Exception as error:  # noqa: BLE001 - the same refusal is asserted below
        with pytest.raises(type(error)):
            omegaconf_load(text)
        if isinstance(error, yaml.YAMLError):
            with pytest.raises(ConfigError):
                read_yaml(text, file="t.yaml")
        return
    data = read_yaml(text, file="t.yaml")
    if data is None or isinstance(data, (dict, list)):  # (a lone string: OmegaConf's {s: None})
        wanted = OmegaConf.to_container(expected, resolve=False)
        assert repr({} if data is None else data) == repr(wanted)
    made = omegaconf_load(text)
    assert type(made) is type(expected)
    assert OmegaConf.to_yaml(made) == OmegaConf.to_yaml(expected)
    plain = OmegaConf.to_container(made, resolve=False)
    wanted = OmegaConf.to_container(expected, resolve=False)
    assert repr(plain) == repr(wanted)  # (types too: 1e3 a float, 012 an int, a date text)


@pytest.mark.parametrize(("text", "expected"), [
    ("a: 1\t# a tab before a comment\n", {"a": 1}),
    ("a: b\tc\n", {"a": "b\tc"}),
    ("a: [1,\t2]\n", {"a": [1, 2]}),
    ("\ufeff\ufeffa: 1\n", {"a": 1}),
])
def test_config_files_are_read_as_yaml_and_libyaml_read_them(text, expected):
    """Where PyYAML's pure-Python scanner refuses a tab YAML allows (or keeps a second BOM
    in a key), every reader of a config file reads what the checks read (libyaml)."""
    from omegaconf import OmegaConf

    from gutlab.config_guard import omegaconf_load, read_yaml

    check_config_text(text, file="t.yaml", group=None)  # (the guard lets it through)
    assert OmegaConf.to_container(omegaconf_load(text)) == expected
    assert read_yaml(text, file="t.yaml") == expected


def test_bad_yaml_read_by_a_reader_is_one_line():
    from gutlab.config_guard import read_yaml

    with pytest.raises(ConfigError) as raised:
        read_yaml("a: [1, 2\n", file="x.yaml")
    assert "\n" not in str(raised.value) and "x.yaml" in str(raised.value)
    assert "not valid YAML" in str(raised.value) and "line" in str(raised.value)
