"""Tables declared in experiment presets: any experiment's rows, checked declarations."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import pytest
import yaml

from gutlab import tables as tb
from gutlab.errors import ConfigError
from gutlab.outputs import write_outputs
from gutlab.results import write_row

Z = 1.959963984540054  # the 97.5 % normal quantile


def wilson_by_hand(k: int, n: int) -> tuple[float, float]:
    """The Wilson score interval from its textbook formula (not scipy's)."""
    p = k / n
    denominator = 1 + Z * Z / n
    centre = (p + Z * Z / (2 * n)) / denominator
    half = Z / denominator * math.sqrt(p * (1 - p) / n + Z * Z / (4 * n * n))
    return centre - half, centre + half


MINE = """\
name: mine
trials: 3
axes:
  method: [random, gut]
path: [method, seed]
tables:
  - file: mine_reach
    title: "Mine: reaching the goal"
    rows:
      key: payload
      header: payload (kg)
      values: {1: one kg, 2: two kg}
    columns:
      key: method
      values: {random: Random, gut: GUT}
    where: {scenario: robotarium_1v1}
    outer: columns
    metrics:
      - {name: reach, label: reached, aggregate: rate, keys: [reached], equals: "yes",
         interval: wilson, digits: 3, show_n: when_short}
      - {name: distance, label: distance, aggregate: mean, keys: [distance_m], digits: 1}
      - {name: cost_w, label: cost/win, aggregate: mean, keys: [cost], per_win: true,
         digits: 2}
      - {name: spread, label: spread, aggregate: mean, keys: [distance_m],
         interval: bootstrap, hidden: true}
"""

# payload, method -> per seed (reached, distance_m, cost, outcome)
TRIALS = {
    (1, "random"): [("yes", 10.0, 4.0, "win"), ("no", 20.0, 6.0, "loss"),
                    ("yes", 30.0, 8.0, "win")],
    (1, "gut"): [("yes", 5.0, 1.0, "win"), ("yes", 7.0, 2.0, "win"), ("yes", 9.0, 3.0, "loss")],
    (2, "random"): [("no", 1.0, 9.0, "loss"), ("no", 2.0, 9.0, "timeout")],   # seed 2 missing
    (2, "gut"): [("no", 4.0, 2.0, "win"), ("yes", 8.0, 2.0, "loss"), ("no", 6.0, 5.0, "loss")],
}


def config_dir(tmp_path: Path, name: str = "mine", text: str = MINE) -> Path:
    folder = tmp_path / "conf"
    (folder / "experiment").mkdir(parents=True, exist_ok=True)
    (folder / "experiment" / f"{name}.yaml").write_text(text)
    return folder


def write_mine(runs: Path) -> None:
    for (payload, method), trials in TRIALS.items():
        for seed, (reached, distance, cost, outcome) in enumerate(trials):
            write_row(runs / "mine" / method / str(payload) / f"seed{seed}" / "result.json",
                      {"experiment": "mine", "scenario": "robotarium_1v1", "method": method,
                       "seed": seed, "outcome": outcome, "payload": payload,
                       "reached": reached, "distance_m": distance, "cost": cost})


def test_a_table_of_an_experiment_that_is_not_the_papers(tmp_path):
    presets = tb.load_presets([config_dir(tmp_path)])
    write_mine(tmp_path / "runs")
    said, warned = [], []
    report = write_outputs(tmp_path / "runs", tmp_path / "out", trials=3,
                              experiments=("mine",), presets=presets, echo=said.append,
                              warn=warned.append)
    assert sorted(p.name for p in report.written) == ["mine_reach.csv", "mine_reach.md",
                                                      "mine_reach.tex"]
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted(
        p.name for p in report.written)
    assert "missing: mine robotarium_1v1 random payload=2: 2/3 trials, missing seeds 2" in warned
    assert (f"warning: mine: declares no figures (add figures: to {presets['mine'].source})"
            in warned)

    records = list(csv.DictReader(io.StringIO((tmp_path / "out" / "mine_reach.csv")
                                              .read_text())))
    assert list(records[0]) == ["payload (kg)", "scenario", "method", "payload", "trials", "n",
                                "wins", "timeouts", "reach", "reach_lo", "reach_hi",
                                "distance", "cost_w", "spread", "spread_lo", "spread_hi"]
    assert [(r["payload"], r["method"]) for r in records] == [
        ("1", "random"), ("1", "gut"), ("2", "random"), ("2", "gut")]
    for record in records:
        trials = TRIALS[(int(record["payload"]), record["method"])]
        n = len(trials)
        reached = sum(t[0] == "yes" for t in trials)
        wins = sum(t[3] == "win" for t in trials)
        assert int(record["n"]) == n and int(record["wins"]) == wins
        assert int(record["timeouts"]) == sum(t[3] == "timeout" for t in trials)
        assert float(record["reach"]) == pytest.approx(reached / n, abs=1e-6)
        lo, hi = wilson_by_hand(reached, n)
        assert float(record["reach_lo"]) == pytest.approx(lo, abs=1e-6)
        assert float(record["reach_hi"]) == pytest.approx(hi, abs=1e-6)
        distances = [t[1] for t in trials]
        assert float(record["distance"]) == pytest.approx(sum(distances) / n, abs=1e-6)
        if wins:   # total cost over wins
            assert float(record["cost_w"]) == pytest.approx(sum(t[2] for t in trials) / wins,
                                                            abs=1e-6)
        else:
            assert record["cost_w"] == ""
        assert (min(distances) <= float(record["spread_lo"]) <= float(record["distance"])
                <= float(record["spread_hi"]) <= max(distances))

    markdown = (tmp_path / "out" / "mine_reach.md").read_text().splitlines()
    assert markdown[2] == ("| payload (kg) | Random reached | Random distance | Random cost/win "
                           "| GUT reached | GUT distance | GUT cost/win |")
    lo, hi = wilson_by_hand(2, 3)
    assert markdown[4] == (f"| one kg | 0.667 [{lo:.3f}, {hi:.3f}] | 20.0 | 9.00 "
                           f"| 1.000 [{wilson_by_hand(3, 3)[0]:.3f}, 1.000] | 7.0 | 3.00 |")
    lo, hi = wilson_by_hand(0, 2)
    assert markdown[5].startswith(f"| two kg | 0.000 [0.000, {hi:.3f}] (n=2) | 1.5 | — |")


def test_rows_no_preset_declares_are_reported_not_ignored(tmp_path):
    runs = tmp_path / "runs"
    write_mine(runs)
    row = {"experiment": None, "scenario": "explore_25v25", "method": "gut_fc", "seed": 0,
           "outcome": "win"}
    write_row(runs / "run" / "single" / "result.json", row)       # a single run: in no table
    warned = []
    report = write_outputs(runs, tmp_path / "out", trials=3, warn=warned.append,
                              echo=lambda line: None)
    assert report.nothing_written
    undeclared = [line for line in warned if "in no table" in line]
    assert undeclared == [f"warning: mine: 11 row file(s) under {runs / 'mine'} are in no "
                          "table (no preset is named 'mine'; pass the config dir holding it)"]

    no_tables = MINE.split("tables:")[0]
    presets = tb.load_presets([config_dir(tmp_path, text=no_tables)])
    warned = []
    write_outputs(runs, tmp_path / "out", trials=3, presets=presets, warn=warned.append,
                     echo=lambda line: None)
    assert [line for line in warned if "in no table" in line] == [
        f"warning: mine: 11 row file(s) under {runs / 'mine'} are in no table (add tables: to "
        f"{tmp_path / 'conf' / 'experiment' / 'mine.yaml'})"]
    with pytest.raises(ConfigError, match="mine.yaml: tables: experiment 'mine' declares no "
                                          "tables"):
        write_outputs(runs, tmp_path / "out", trials=3, presets=presets,
                         experiments=("mine",))


def test_known_experiments_list_the_papers_first(tmp_path):
    assert tb.known_experiments() == ("interaction", "prediction", "robotarium")
    extra = config_dir(tmp_path, "aaa", MINE.replace("name: mine", "name: aaa"))
    assert tb.known_experiments([extra]) == ("interaction", "prediction", "robotarium", "aaa")
    assert tb.known_experiments([extra, extra]) == tb.known_experiments([extra])


def test_two_presets_of_one_name_are_refused(tmp_path):
    clash = config_dir(tmp_path, "e1", MINE.replace("name: mine", "name: interaction"))
    with pytest.raises(ConfigError) as error:
        tb.load_presets([clash])
    assert str(error.value) == (f"{clash / 'experiment' / 'e1.yaml'}: name: experiment "
                                "'interaction' is declared in experiment/interaction.yaml too "
                                "(give each preset its own name)")
    stem = config_dir(tmp_path, "e2", MINE.replace("mine_reach", "robotarium"))
    (clash / "experiment" / "e1.yaml").unlink()
    with pytest.raises(ConfigError, match=r"e2.yaml: tables\[0\].file: table file 'robotarium' "
                                          "is declared in experiment/robotarium.yaml too"):
        tb.load_presets([stem])


def test_a_preset_is_checked_as_data_first(tmp_path):
    evil = config_dir(tmp_path, "evil", "name: evil\ntables: !!python/object/apply:os.system "
                                        "['true']\n")
    with pytest.raises(ConfigError, match="evil.yaml: YAML tag .* is not allowed"):
        tb.load_presets([evil])


def mine(**change) -> dict:
    """The MINE preset as data, with its table's keys changed."""
    data = yaml.safe_load(MINE)
    data["tables"][0].update(change)
    return data


def metric(**change) -> dict:
    data = mine()
    data["tables"][0]["metrics"][1].update(change)
    return data


BAD = [
    (metric(interval="wilsn"), "tables[0].metrics[1].interval: unknown interval 'wilsn' (did "
                               "you mean 'wilson'?)"),
    (metric(interval="wilson"), "tables[0].metrics[1].interval: a mean has no wilson interval "
                                "(use interval: bootstrap)"),
    (metric(aggregate="median"), "tables[0].metrics[1].aggregate: unknown aggregate 'median' "
                                 "(did you mean 'mean'?)"),
    (metric(digits=40), "tables[0].metrics[1].digits: 40 is not a whole number from 0 to 12"),
    (metric(intervl="none"), "tables[0].metrics[1].intervl: unknown key 'intervl' (did you "
                             "mean 'interval'?)"),
    (metric(aggregate="rate", per_win=True), "tables[0].metrics[1].per_win: only a mean can "
                                             "be divided by the win rate (use aggregate: mean)"),
    (metric(name="../x"), "tables[0].metrics[1].name: '../x' is not a plain name (letters, "
                          "digits, _ . - (e.g. interaction_win_rate))"),
    (metric(name="reach"), "tables[0].metrics: CSV column 'reach' appears twice (give each "
                           "metric its own name)"),
    (mine(rows={"key": "scenario", "values": {"explore_20v30": 1230}}),
     "tables[0].rows.values.explore_20v30: expected a text, got 1230 (quote it: YAML reads "
     "20:30 as a number)"),
    (mine(rows={"key": "payload", "blocks": [{"label": "a", "values": {1: "x"}},
                                             {"label": "b", "values": {1: "y"}}]}),
     "tables[0].rows.blocks[1].values.1: value '1' appears twice (list each value once)"),
    (mine(where={}), "tables[0]: the table does not fix 'scenario' (every cell is one scenario "
                     "and one method) (add it to rows, columns or where: {scenario: ...})"),
    (mine(where={"scenario": "robotarium_1v1", "method": "gut"}),
     "tables[0]: key 'method' is used twice (rows, columns, where) (each key has one role in "
     "a table)"),
    (mine(csv=["payload", "reach_high"]), "tables[0].csv[1]: unknown CSV column 'reach_high' "
                                          "(did you mean 'reach_hi' or 'reach_lo' or 'reach'?)"),
    (mine(outer="rows"), "tables[0].outer: unknown outer 'rows' (one of metrics, columns)"),
    (mine(file="out/mine"), "tables[0].file: 'out/mine' is not a plain name (letters, "
                            "digits, _ . - (e.g. interaction_win_rate))"),
    (mine(metrics=[{"name": f"m{i}", "aggregate": "rate"} for i in range(21)]),
     "tables[0].metrics: 21 entries, more than the limit of 20"),
    (mine(metric=[]), "tables[0].metric: unknown key 'metric' (did you mean 'metrics'?)"),
    (mine(assume={"informaton": "complete"}), "tables[0].assume.informaton: 'informaton' is "
                                              "not a key of the table (one of payload, method, "
                                              "scenario)"),
    ({**mine(), "tabels": []}, "tabels: unknown key 'tabels' (did you mean 'tables' or 'trials' or "
                          "'axes'?)"),
    ({**mine(), "defaults": ["interaction"]}, "defaults: a preset read for its tables cannot "
                                              "use defaults (write its keys out in the file)"),
    ({"tables": []}, "missing key 'name' (name: mine)"),
]


@pytest.mark.parametrize(("data", "message"), BAD)
def test_a_bad_declaration_is_one_line_naming_file_and_key(data, message):
    with pytest.raises(ConfigError) as error:
        tb.parse_preset(data, "experiment/mine.yaml")
    assert str(error.value) == f"experiment/mine.yaml: {message}"


def test_every_table_of_a_preset_fixes_the_keys_another_groups_by():
    data = mine()
    second = yaml.safe_load(MINE)["tables"][0]
    second.update(file="mine_other", rows={"key": "method", "values": {"gut": "GUT"}})
    del second["columns"]
    data["tables"].append(second)
    with pytest.raises(ConfigError) as error:
        tb.parse_preset(data, "experiment/mine.yaml")
    assert str(error.value) == ("experiment/mine.yaml: tables[1]: the table does not fix "
                                "'payload' (tables[0] groups by it) (add it to rows, columns "
                                "or where: {payload: ...})")


def test_the_papers_tables_are_declared_in_its_presets():
    presets = tb.load_presets()
    assert {name: [t.file for t in p.tables] for name, p in presets.items()} == {
        "interaction": ["interaction_win_rate", "interaction_decision_mix"],
        "prediction": ["system_utility", "prediction_decision_mix"],
        "robotarium": ["robotarium", "robotarium_decision_mix"]}
    assert len(tb.expected_cells()) == 15 + 18 + 9  # E1: 3 ratios x (4 methods + 1 ablation)
    assert not hasattr(tb, "TABLE_OF") and not hasattr(tb, "INTERACTION_METHODS")


def test_the_row_label_column_never_hides_a_key():
    data = mine(rows={"key": "payload", "values": {1: "one kg", 2: "two kg"}})
    (table,) = tb.parse_preset(data, "experiment/mine.yaml").tables
    assert table.csv[:4] == ("payload_label", "scenario", "method", "payload")
    data = mine(rows={"key": "payload", "field": "method", "values": {1: "one kg"}})
    with pytest.raises(ConfigError) as error:
        tb.parse_preset(data, "experiment/mine.yaml")
    assert str(error.value) == ("experiment/mine.yaml: tables[0].rows.field: CSV column "
                                "'method' is taken by a key or metric (field: method_label)")
