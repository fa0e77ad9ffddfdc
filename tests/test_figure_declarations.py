"""Figures declared in experiment presets: any experiment's figure, checked declarations."""

from __future__ import annotations

from pathlib import Path

import pytest

from gutlab import cli
from gutlab import tables as tb
from gutlab.errors import ConfigError
from gutlab.figures import build_figures
from gutlab.results import write_row

PNG = b"\x89PNG\r\n\x1a\n"

TABLE = """\
name: carry
trials: 3
axes:
  method: [random, gut]
path: [method, seed]
tables:
  - file: carry_reach
    rows: {key: payload, values: {1: one kg, 2: two kg}}
    columns: {key: method, values: {random: Random, gut: GUT}}
    where: {scenario: robotarium_1v1}
    metrics:
      - {name: wr, aggregate: rate, interval: wilson}
"""

FIGURE = """\
figures:
  - file: carry_costs
    title: "Carry: costs"
    groups: {key: payload, values: {1: one kg, 2: two kg}}
    bars: {key: method, values: {random: Random, gut: GUT}}
    where: {scenario: robotarium_1v1}
    panels:
      - {label: cost per kg, keys: [cost], divide_by: {key: payload, values: {1: 1, 2: 2}}}
      - {label: cost per win, keys: [cost], per_win: true, undefined: no win}
      - {label: distance, keys: [distance_m]}
"""

# payload, method -> per seed (cost, distance_m or None, outcome)
TRIALS = {
    (1, "random"): [(4.0, 10.0, "win"), (6.0, 20.0, "loss"), (8.0, 30.0, "win")],
    (1, "gut"): [(1.0, 5.0, "win"), (2.0, 7.0, "win"), (3.0, None, "loss")],
    (2, "random"): [(9.0, 1.0, "loss"), (9.0, 2.0, "timeout")],            # no win, seed 2 missing
    (2, "gut"): [(2.0, 4.0, "win"), (2.0, 8.0, "loss"), (5.0, 6.0, "loss")],
}


def config_dir(tmp_path: Path, text: str = TABLE + FIGURE, name: str = "carry") -> Path:
    folder = tmp_path / "conf"
    (folder / "experiment").mkdir(parents=True, exist_ok=True)
    (folder / "experiment" / f"{name}.yaml").write_text(text)
    return folder


def carry_rows() -> list[dict]:
    rows = []
    for (payload, method), trials in TRIALS.items():
        for seed, (cost, distance, outcome) in enumerate(trials):
            row = {"experiment": "carry", "scenario": "robotarium_1v1", "method": method,
                   "seed": seed, "outcome": outcome, "payload": payload, "cost": cost}
            if distance is not None:
                row["distance_m"] = distance
            rows.append(row)
    return rows


def write_carry(runs: Path) -> None:
    for row in carry_rows():
        write_row(runs / "carry" / row["method"] / str(row["payload"]) / f"seed{row['seed']}"
                  / "result.json", row)


def test_gutlab_figures_draws_a_declared_figure_of_a_users_experiment(tmp_path, capsys):
    conf = config_dir(tmp_path)
    write_carry(tmp_path / "runs")
    out = tmp_path / "out"
    cli.main(["figures", "--runs", str(tmp_path / "runs"), "--out", str(out), "--trials", "3",
              "--config-dir", str(conf)])
    assert [p.name for p in out.iterdir()] == ["carry_costs.png"]  # no paper figure: no rows
    data = (out / "carry_costs.png").read_bytes()
    assert data.startswith(PNG) and len(data) > 10_000
    captured = capsys.readouterr()
    assert f"figures -> {out / 'carry_costs.png'}" in captured.out
    assert "carry" not in captured.err  # every row of it was used


def test_the_bars_are_the_declared_means(tmp_path):
    presets = tb.load_presets([config_dir(tmp_path)])
    figure = build_figures(carry_rows(), trials=3, bootstrap=20, presets=presets,
                           experiments=("carry",))["carry_costs.png"]
    per_kg, per_win, distance = figure.axes[:3]

    def heights(ax):  # the bars of series random, then of series gut, each along the groups
        return [bar.get_height() for bar in ax.patches]

    assert heights(per_kg) == pytest.approx([6.0, 4.5, 2.0, 1.5])      # cost / payload
    # mean cost / win rate: 6 / (2/3); no win for two kg Random; 2 / (2/3); 3 / (1/3)
    assert heights(per_win) == pytest.approx([9.0, 3.0, 9.0])
    assert "n/a" in [text.get_text() for text in per_win.texts]
    assert per_win.get_xlabel() == "2 of 11 rows skipped: undefined (no win)"
    assert heights(distance) == pytest.approx([20.0, 1.5, 6.0, 6.0])   # one gut row lacks it
    assert distance.get_xlabel() == "1 of 11 rows skipped: undefined (no distance_m)"
    assert [ax.get_title() for ax in figure.axes[:3]] == ["cost per kg", "cost per win",
                                                          "distance"]
    assert [t.get_text() for t in per_kg.get_xticklabels()] == ["one kg", "two kg"]
    assert [t.get_text() for t in figure.legends[0].get_texts()] == ["Random", "GUT"]


def test_a_bad_declaration_is_one_line_and_exit_2(tmp_path, capsys):
    conf = config_dir(tmp_path, TABLE + FIGURE.replace("per_win: true", "per_win: yes please"))
    write_carry(tmp_path / "runs")
    with pytest.raises(SystemExit) as exit_:
        cli.main(["figures", "--runs", str(tmp_path / "runs"), "--out", str(tmp_path / "out"),
                  "--config-dir", str(conf)])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err == (f"gutlab: error: {conf / 'experiment' / 'carry.yaml'}: "
                   "figures[0].panels[1].per_win: 'yes please' is not true or false\n")
    assert not (tmp_path / "out").exists()


def thirteen_panels() -> str:
    return "".join(f"      - {{label: p{i}, keys: [cost]}}\n" for i in range(13))


BAD = [
    ("{label: cost, keys: [cost], digits: 2}", "figures[0].panels[0].digits",
     "unknown key 'digits'"),
    ("{label: cost, keys: [cost], aggregate: rate}", "figures[0].panels[0].aggregate",
     "unknown aggregate of a figure 'rate' (one of mean)"),
    ("{label: cost, keys: [cost], interval: wilson}", "figures[0].panels[0].interval",
     "unknown interval of a figure 'wilson' (one of bootstrap)"),
    ("{keys: [cost]}", "figures[0].panels[0]", "missing key 'label'"),
    ("{label: cost}", "figures[0].panels[0]", "missing key 'keys'"),
    ("{label: cost, keys: []}", "figures[0].panels[0].keys", "expected a non-empty list"),
    ("{label: cost, keys: [cost], divide_by: {key: payload, values: {1: 1}}}",
     "figures[0].panels[0].divide_by.values", "no number for payload '2'"),
    ("{label: cost, keys: [cost], divide_by: {key: payload, values: {1: 0, 2: 2}}}",
     "figures[0].panels[0].divide_by.values.1", "0 is not a positive number"),
    ("{label: cost, keys: [cost], divide_by: {key: payload, values: {1: .nan, 2: 2}}}",
     "figures[0].panels[0].divide_by.values.1", "nan is not a positive number"),
    ("{label: cost, keys: [cost], divide_by: {key: payload, values: {1: 1, 2: 2, 3: 3}}}",
     "figures[0].panels[0].divide_by.values.3", "the figure shows no payload '3'"),
    ("{label: cost, keys: [cost], divide_by: {key: mass, values: {1: 1}}}",
     "figures[0].panels[0].divide_by.key", "'mass' is not a key the figure fixes"),
]


@pytest.mark.parametrize(("panel", "key", "message"), BAD)
def test_a_bad_panel_names_its_file_and_key(tmp_path, panel, key, message):
    head = FIGURE.split("    panels:")[0]
    conf = config_dir(tmp_path, TABLE + head + f"    panels:\n      - {panel}\n")
    with pytest.raises(ConfigError) as error:
        tb.load_presets([conf])
    text = str(error.value)
    assert "\n" not in text
    assert text.startswith(f"{conf / 'experiment' / 'carry.yaml'}: {key}: {message}"), text


BAD_FIGURES = [
    (("groups: {key: payload, values: {1: one kg, 2: two kg}}",
      "groups: {key: mass, values: {1: one kg, 2: two kg}}"),
     "figures[0]", "the tables do not group by 'mass'"),
    (("    where: {scenario: robotarium_1v1}\n    panels", "    panels"),
     "figures[0]", "the figure does not fix 'scenario' (the tables group by it)"),
    (("2: two kg}}\n    bars", "2: two kg, 3: three kg}}\n    bars"),
     "figures[0]", "no table shows the cell carry robotarium_1v1 random payload=3"),
    (("bars: {key: method", "bars: {key: payload"),
     "figures[0]", "key 'payload' is used twice (groups, bars, where)"),
    (("    panels:\n", "    panels:\n" + thirteen_panels()),
     "figures[0].panels", "15 entries, more than the limit of 12"),
    (("groups: {key: payload, values: {1: one kg, 2: two kg}}",
      "groups: {key: payload, values: {" + ", ".join(f"{i}: '{i}'" for i in range(61)) + "}}"),
     "figures[0]", "122 bars per panel (groups x bars), more than the limit of 120"),
    (("file: carry_costs", "file: ../costs"), "figures[0].file", "'../costs' is not a plain name"),
    (("title: \"Carry: costs\"", "title: \"Carry: costs\"\n    colour: red"),
     "figures[0].colour", "unknown key 'colour'"),
]


@pytest.mark.parametrize(("change", "key", "message"), BAD_FIGURES)
def test_a_bad_figure_names_its_file_and_key(tmp_path, change, key, message):
    old, new = change
    plain = "".join(line for line in FIGURE.splitlines(keepends=True)
                    if "divide_by" not in line)  # a figure's errors before its panels'
    assert old in plain
    conf = config_dir(tmp_path, TABLE + plain.replace(old, new, 1))
    with pytest.raises(ConfigError) as error:
        tb.load_presets([conf])
    text = str(error.value)
    assert "\n" not in text
    assert text.startswith(f"{conf / 'experiment' / 'carry.yaml'}: {key}: {message}"), text


def test_a_figure_needs_tables_and_its_own_file(tmp_path):
    no_tables = TABLE.split("tables:")[0] + FIGURE
    with pytest.raises(ConfigError, match=r"carry.yaml: figures: a figure draws from its "
                                          r"preset's table cells"):
        tb.load_presets([config_dir(tmp_path, no_tables)])
    clash = TABLE + FIGURE.replace("file: carry_costs", "file: interaction_costs")
    with pytest.raises(ConfigError) as error:
        tb.load_presets([config_dir(tmp_path, clash)])
    assert str(error.value).endswith("figures[0].file: figure file 'interaction_costs' is "
                                     "declared in experiment/interaction.yaml too (give each "
                                     "figure its own file)")


def test_a_preset_without_figures_is_said_and_the_papers_are_declared(tmp_path, capsys):
    assert {name: [f.file for f in preset.figures]
            for name, preset in tb.builtin_presets().items()} == {
        "interaction": ["interaction_costs"], "prediction": ["prediction_obstacles"],
        "robotarium": ["robotarium_costs"]}
    conf = config_dir(tmp_path, TABLE)
    write_carry(tmp_path / "runs")
    with pytest.raises(SystemExit) as exit_:
        cli.main(["figures", "--runs", str(tmp_path / "runs"), "--out", str(tmp_path / "out"),
                  "--trials", "3", "--only", "carry", "--config-dir", str(conf)])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.splitlines()
    assert err == [f"warning: carry: declares no figures (add figures: to "
                   f"{conf / 'experiment' / 'carry.yaml'})",
                   "nothing written: no figure of carry has rows to show"]
