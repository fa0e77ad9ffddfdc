"""Aggregation of episode rows into the paper's tables (brief §7–8), on synthetic rows."""

from __future__ import annotations

import json
import math
import random
import re
from pathlib import Path

import numpy as np
import pytest

from gutlab import tables as tb
from gutlab.outputs import write_outputs


def make_rows(trials: int = 10, seed: int = 1, skip: frozenset = frozenset()) -> list[dict]:
    """One plausible row per (expected cell, seed), minus ``skip`` = {(cell, seed)}."""
    rng = np.random.default_rng(seed)
    rows = []
    for cell in tb.expected_cells():
        for s in range(trials):
            if (cell, s) in skip:
                continue
            outcome = str(rng.choice(["win", "win", "loss", "timeout"]))
            row = {"experiment": cell.experiment, "scenario": cell.scenario,
                   "method": cell.method, "seed": s, "outcome": outcome}
            if cell.experiment == "robotarium":
                row.update(energy_cost=float(rng.uniform(5, 50)),
                           hp_cost=float(rng.uniform(0, 80)),
                           lost_explorers=int(rng.integers(0, 2)),
                           time=float(rng.uniform(10, 160)))
            else:
                killed, lost = int(rng.integers(0, 4)), int(rng.integers(0, 4))
                hp = float(rng.uniform(100, 900))
                row.update(information=cell.information,
                           system_energy_cost=float(rng.uniform(100, 2000)), system_hp_cost=hp,
                           explorers_lost=lost, aliens_killed=killed,
                           explorer_avg_hp_cost=hp / 25, explorer_avg_energy_cost=3.0,
                           explorers_lost_per_alien_killed=lost / killed if killed else None,
                           hp_cost_per_alien_killed=hp / killed if killed else None, steps=100)
            rows.append(row)
    return rows


def write_rows(root: Path, rows: list[dict]) -> None:
    for row in rows:
        info = row.get("information") or "-"
        job = root / row["experiment"] / row["scenario"] / row["method"] / info
        path = job / f"seed{row['seed']}" / "result.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(row))


# --- statistics against hand computations -------------------------------------------------

@pytest.mark.parametrize(("wins", "n", "lo", "hi"), [
    # p = 0.7, z² = 3.841459, denominator 1 + z²/n = 1.384146,
    # centre (0.7 + 0.192073) / 1.384146 = 0.644494,
    # half 1.959964 / 1.384146 * sqrt(0.021 + 0.009604) = 0.247716
    (7, 10, 0.3968, 0.8922),
    # p = 0: centre = half = 0.192073 / 1.384146 = 0.138767
    (0, 10, 0.0, 0.2775),
    (10, 10, 0.7225, 1.0),
    # n = 2: denominator 2.920729, centre 0.5, half 0.671052 * sqrt(0.125 + 0.240091) = 0.405468
    (1, 2, 0.0945, 0.9055),
])
def test_wilson_matches_hand_computation(wins, n, lo, hi):
    got = tb.wilson(wins, n)
    assert got == pytest.approx((lo, hi), abs=5e-5)


def test_wilson_without_trials_is_undefined():
    assert all(math.isnan(v) for v in tb.wilson(0, 0))


def test_per_won_round_cost_is_mean_over_all_trials_over_win_rate():
    # mean (100 + 200 + 300 + 400) / 4 = 250, win rate 2/4 = 0.5 -> 500; a timeout is no win
    assert tb.per_win([100, 200, 300, 400], [True, False, True, False]) == pytest.approx(500.0)
    assert tb.per_win([100, 200], [False, False]) is None
    assert tb.per_win([], []) is None


def test_bootstrap_is_seeded_and_brackets_the_estimate():
    costs, wins = [100, 200, 300, 400, 250, 50], [True, False, True, True, False, True]
    a = tb.bootstrap_per_win(costs, wins, resamples=500, seed=3)
    assert a == tb.bootstrap_per_win(costs, wins, resamples=500, seed=3)
    assert a[0] <= tb.per_win(costs, wins) <= a[1]
    # one win in ten: many resamples have none, so the upper bound is unbounded
    lo, hi = tb.bootstrap_per_win([1.0] * 10, [True] + [False] * 9, resamples=500, seed=0)
    assert math.isinf(hi) and 10.0 / 4 <= lo <= 10.0 / 2  # lo = total 10 / (3 or 4 wins)
    m, lo, hi = tb.bootstrap_mean([0, 0, 1, 1], resamples=500, seed=0)
    assert m == 0.5 and 0.0 <= lo <= m <= hi <= 1.0


def test_system_utility_cell_against_hand_computation():
    cell = tb.Cell("prediction", "explore_20v30", "gut_fc", "complete")
    outcomes = ["win", "loss", "win", "timeout"]
    rows = [{"experiment": "prediction", "scenario": cell.scenario, "method": cell.method,
             "information": "complete", "seed": s, "outcome": o,
             "system_energy_cost": 100.0 * (s + 1), "system_hp_cost": 10.0 * (s + 1)}
            for s, o in enumerate(outcomes)]
    table = tb.build_tables(rows, trials=4, bootstrap=200)["system_utility"]
    record = table.records[0]
    assert (record["scenario"], record["information"]) == ("explore_20v30", "complete")
    assert record["n"] == 4 and record["wins"] == 2 and record["timeouts"] == 1
    assert record["wr"] == 0.5
    assert record["c_se_w"] == pytest.approx(500.0)   # 250 / 0.5
    assert record["c_shp_w"] == pytest.approx(50.0)   # 25 / 0.5
    assert table.rows[0].cells[0].startswith("0.50 [0.15, 0.85]")
    assert table.rows[0].cells[1].startswith("500.0 [")
    # every other cell is empty: printed as a dash, not a crash
    assert table.rows[1].cells[0] == tb.DASH + " (n=0)"
    assert table.rows[1].cells[1] == tb.DASH


def test_no_win_prints_a_dash():
    rows = [{"experiment": "prediction", "scenario": "explore_obstacles", "method": "gut_fc",
             "information": "linear", "seed": s, "outcome": "loss", "system_energy_cost": 5.0,
             "system_hp_cost": 1.0} for s in range(3)]
    table = tb.build_tables(rows, trials=3, bootstrap=50)["system_utility"]
    (obstacle,) = [r for r in table.rows if r.block == "with obstacles"]
    assert obstacle.cells[3:6] == ("0.00 [0.00, 0.56]", tb.DASH, tb.DASH)
    assert "c_se_w,c_se_w_lo" in table.to_csv()


def test_robotarium_naming_scheme_and_lost_explorers():
    rows = [{"experiment": "robotarium", "scenario": "robotarium_4v3", "method": "gut",
             "seed": s, "outcome": "win" if s < 3 else "loss", "energy_cost": 1.0,
             "hp_cost": 2.0, "lost_explorers": s % 2, "time": 3.0} for s in range(4)]
    table = tb.build_tables(rows, trials=4, bootstrap=100)["robotarium"]
    (record,) = [r for r in table.records if r["n"]]
    assert record["wr"] == 0.75 and record["lost_mean"] == 0.5
    assert record["lost_per_win"] == pytest.approx(0.5 / 0.75)
    assert table.rows[2].cells[2].startswith("0.75 [")


# --- layouts ------------------------------------------------------------------------------

def test_layouts_follow_the_brief():
    tables = tb.build_tables(make_rows(), trials=10, bootstrap=100)
    assert sorted(tables) == ["interaction_decision_mix", "interaction_win_rate",
                              "prediction_decision_mix", "robotarium",
                              "robotarium_decision_mix", "system_utility"]
    e1 = tables["interaction_win_rate"]
    assert [r.label for r in e1.rows] == ["20e vs 30a", "25e vs 25a", "30e vs 20a"]
    assert e1.columns == ("GUT (NC)", "QMIX (PC)", "GUT (PC)", "GUT (FC)", "GUT (FC), brief")
    assert all(re.fullmatch(r"\d\.\d\d \[\d\.\d\d, \d\.\d\d\] \(n=10\)", c)
               for r in e1.rows for c in r.cells)
    assert {"wr", "wr_lo", "wr_hi", "n"} <= set(e1.fields)
    assert [(r["scenario"], r["method"]) for r in e1.records[:5]] == [
        ("explore_20v30", m) for m in ("gut_nc", "qmix_pc", "gut_pc", "gut_fc", "gut_fc_brief")]

    e2 = tables["system_utility"]
    assert [(r.block, r.label) for r in e2.rows] == [
        *[("without obstacles", x) for x in ("20:30", "20:25", "25:25", "25:20", "30:20")],
        ("with obstacles", "25:25")]
    assert e2.groups == (("complete", 3), ("linear", 3), ("polynomial", 3))
    assert e2.columns == ("WR", "C_se/w", "C_shp/w") * 3
    assert e2.records[-1]["scenario"] == "explore_obstacles"

    rob = tables["robotarium"]
    assert [r.label for r in rob.rows] == ["1e vs 1a", "1e vs 2a", "4e vs 3a"]
    assert rob.groups == (("win rate", 3), ("lost explorers per round", 3))
    assert rob.columns == ("Random", "Greedy", "GUT") * 2
    for table in tables.values():
        assert all(len(r.cells) == len(table.columns) for r in table.rows)
        assert sum(span for _, span in table.groups) == len(table.columns)


def test_experiments_are_told_apart_by_the_experiment_key():
    base = {"scenario": "explore_25v25", "method": "gut_fc", "information": "complete",
            "system_energy_cost": 1.0, "system_hp_cost": 1.0}
    rows = [{**base, "experiment": "interaction", "seed": 0, "outcome": "win"},
            {**base, "experiment_name": "prediction", "seed": 0, "outcome": "loss"}]
    tables = tb.build_tables(rows, trials=1, bootstrap=10)
    e1 = next(r for r in tables["interaction_win_rate"].records if r["n"])
    e2 = next(r for r in tables["system_utility"].records if r["n"])
    assert (e1["scenario"], e1["wr"]) == ("explore_25v25", 1.0)
    assert (e2["scenario"], e2["wr"]) == ("explore_25v25", 0.0)


def test_latex_is_structurally_sound():
    tables = tb.build_tables(make_rows(trials=3), trials=3, bootstrap=50)
    for table in tables.values():
        tex = table.to_latex()
        assert "\\usepackage" not in tex.replace("% generated by gutlab tables; needs "
                                                 "\\usepackage{booktabs}", "")
        body = [line for line in tex.splitlines() if not line.startswith("%")]
        assert body[0] == "\\begin{tabular}{l" + "c" * len(table.columns) + "}"
        assert body[-1] == "\\end{tabular}"
        assert body.count("\\toprule") == 1 and body.count("\\bottomrule") == 1
        assert body.index("\\toprule") < body.index("\\midrule") < body.index("\\bottomrule")
        rows = [line for line in body if line.endswith("\\\\")]
        width = len(table.columns) + 1
        for line in rows:
            spans = [int(k) for k in re.findall(r"\\multicolumn\{(\d+)\}", line)]
            cells = line.count("&") + 1
            assert cells - len(spans) + sum(spans) == width, line
        assert tex.count("{") == tex.count("}")
        assert "_" not in re.sub(r"\$[^$]*\$", "", "\n".join(body))  # escaped or in math
        assert "—" not in "\n".join(body) and "∞" not in "\n".join(body)


def test_markdown_has_one_column_per_cell():
    table = tb.build_tables(make_rows(trials=2), trials=2, bootstrap=20)["system_utility"]
    lines = [line for line in table.to_markdown().splitlines() if line.startswith("|")]
    assert all(line.count(" | ") == len(table.columns) for line in lines if "---" not in line)
    assert lines[0].startswith("| ratio | complete WR | complete C_se/w |")


# --- reading, reporting, writing ----------------------------------------------------------

def test_missing_seed_duplicate_and_unreadable_file_are_reported(tmp_path):
    cell = tb.Cell("interaction", "explore_25v25", "gut_pc", "complete")
    rows = make_rows(trials=3, skip=frozenset({(cell, 1)}))
    write_rows(tmp_path, rows)
    broken = tmp_path / "interaction" / "broken" / "result.json"
    broken.parent.mkdir(parents=True)
    broken.write_text('{"scenario": "explore_25v25", "outco')       # a job killed mid-write
    (tmp_path / "interaction" / "broken" / "result_seed9.json").write_text("[1, 2]")
    stray = {**rows[0], "experiment": None}
    (tmp_path / "stray").mkdir()
    (tmp_path / "stray" / "result.json").write_text(json.dumps(stray))
    dup = tmp_path / "again" / "result_seed0.json"
    dup.parent.mkdir()
    dup.write_text(json.dumps(rows[0]))

    found = tb.load_rows(tmp_path)
    assert len(found.rows) == len(rows) + 1
    assert [p.split(":")[0] for p in found.problems] == [
        "interaction/broken/result.json", "interaction/broken/result_seed9.json",
        "stray/result.json"]
    assert "unreadable" in found.problems[0] and "not a JSON object" in found.problems[1]
    assert "missing key 'experiment'" in found.problems[2]

    report = tb.missing_report(found.rows, trials=3)
    assert "interaction explore_25v25 gut_pc complete: 2/3 trials, missing seeds 1" in report
    first = tb.expected_cells()[0]
    assert any(line.startswith(f"{first.label()}: duplicate seed 0 (") for line in report)
    assert len(report) == 2

    table = tb.build_tables(found.rows, trials=3, bootstrap=20)["interaction_win_rate"]
    assert table.rows[1].cells[2].endswith("(n=2)")
    assert any("explore_25v25 gut_pc complete (2/3)" in note for note in table.notes)


def test_out_of_range_seeds_and_unexpected_cells_are_reported():
    rows = make_rows(trials=2)
    rows.append({**rows[0], "seed": 7})
    rows.append({**rows[0], "method": "gut_xx"})
    rows.append({**rows[0], "outcome": "draw"})
    report = tb.missing_report(rows, trials=2)
    first = tb.expected_cells()[0].label()
    assert report == [
        "invalid row (in memory): unknown outcome 'draw' (expected one of ('win', 'loss', "
        "'timeout', 'stalemate'); run its job again)",
        f"{first}: seeds 7 outside 0..1, ignored",
        "interaction explore_20v30 gut_xx complete: 1 rows in no table (unexpected cell)"]
    assert tb.missing_report(make_rows(trials=2), trials=2) == []


def test_missing_directory_is_a_problem_not_a_crash(tmp_path):
    found = tb.load_rows(tmp_path / "nowhere")
    assert found.rows == [] and "no such directory" in found.problems[0]


def test_written_files_are_byte_identical_and_independent_of_row_order(tmp_path):
    rows = make_rows(trials=4, skip=frozenset({(tb.expected_cells()[5], 2)}))
    rows.append(dict(rows[3]))  # a duplicate, resolved the same way whatever the order
    first = tb.write_tables(tb.build_tables(rows, trials=4), tmp_path / "a")
    shuffled = list(rows)
    random.Random(5).shuffle(shuffled)
    second = tb.write_tables(tb.build_tables(shuffled, trials=4), tmp_path / "b")
    assert [p.name for p in first] == [p.name for p in second]
    assert {p.suffix for p in first} == {".csv", ".md", ".tex"} and len(first) == 18
    for a, b in zip(first, second, strict=True):
        assert a.read_bytes() == b.read_bytes(), a.name
    again = tb.write_tables(tb.build_tables(rows, trials=4), tmp_path / "a")
    assert again == first
    assert not [p for p in (tmp_path / "a").iterdir() if p.name.startswith(".")]  # no temp left


def test_csv_numbers_are_fixed_format():
    table = tb.build_tables(make_rows(trials=3), trials=3, bootstrap=50)["interaction_win_rate"]
    head, first, *_ = table.to_csv().splitlines()
    assert head.split(",")[-3:] == ["wr", "wr_lo", "wr_hi"]
    assert all(re.fullmatch(r"\d+\.\d{6}", v) for v in first.split(",")[-3:])


def test_refused_robotarium_rows_are_reported_and_accepted_ones_are_not():
    from gutlab.tables import missing_report

    base = {"experiment": "robotarium", "scenario": "robotarium_1v1", "method": "gut",
            "outcome": "win", "explorers_lost": 0}
    rows = [{**base, "seed": 0, "verdict": "would run on the Robotarium"},
            {**base, "seed": 1, "verdict": "refused: 2 boundary, 0 collision, 0 actuator"}]
    lines = [line for line in missing_report(rows, 2) if "robotarium_1v1 gut" in line]
    assert len(lines) == 1 and "seed 1" in lines[0] and "refused" in lines[0]


# --- write_outputs: what the CLI writes ---------------------------------------------------

OUTPUTS = {name: [f"{stem}.{ext}" for stem in stems for ext in ("csv", "md", "tex")] + [png]
           for name, stems, png in (
               ("interaction", ("interaction_win_rate", "interaction_decision_mix"),
                "interaction_costs.png"),
               ("prediction", ("system_utility", "prediction_decision_mix"),
                "prediction_obstacles.png"),
               ("robotarium", ("robotarium", "robotarium_decision_mix"),
                "robotarium_costs.png"))}


def committed(out: Path) -> dict[str, bytes]:
    """Stand-ins for the committed tables and figures in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    files = {name: f"committed {name}\n".encode() for names in OUTPUTS.values()
             for name in names}
    for name, data in files.items():
        (out / name).write_bytes(data)
    return files


def test_a_fresh_clone_keeps_the_committed_tables(tmp_path):
    out = tmp_path / "results"
    before = committed(out)
    said, warned = [], []
    report = write_outputs(out / "runs", out, trials=10, echo=said.append,
                              warn=warned.append)
    assert report.nothing_written and report.written == () and said == []
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert report.missing == tb.EXPERIMENTS
    assert warned[-1].startswith("nothing written: no trusted rows of interaction, "
                                 "prediction, robotarium under")
    assert sum("left as they were" in line for line in warned) == 3


def test_only_the_experiments_asked_for_are_written_and_reported(tmp_path):
    robot = tb.Cell("robotarium", "robotarium_1v2", "greedy", None)
    inter = tb.Cell("interaction", "explore_25v25", "gut_pc", "complete")
    write_rows(tmp_path / "runs", make_rows(trials=2, skip=frozenset({(robot, 1), (inter, 0)})))
    out = tmp_path / "results"
    before = committed(out)
    warned = []
    report = write_outputs(tmp_path / "runs", out, trials=2, experiments=("robotarium",),
                              warn=warned.append, echo=lambda line: None)
    assert sorted(p.name for p in report.written) == sorted(OUTPUTS["robotarium"])
    for name in OUTPUTS["interaction"] + OUTPUTS["prediction"]:
        assert (out / name).read_bytes() == before[name], name
    assert (out / "robotarium.md").read_bytes() != before["robotarium.md"]
    assert warned == ["missing: robotarium robotarium_1v2 greedy: 1/2 trials, missing seeds 1"]
    assert report.rows == 17 and report.missing == () and not report.nothing_written


def test_every_experiment_found_is_written(tmp_path):
    write_rows(tmp_path / "runs", [r for r in make_rows(trials=2)
                                   if r["experiment"] != "prediction"])
    out = tmp_path / "results"
    before = committed(out)
    warned = []
    report = write_outputs(tmp_path / "runs", out, trials=2, warn=warned.append,
                              echo=lambda line: None)
    assert sorted(p.name for p in report.written) == sorted(OUTPUTS["interaction"]
                                                            + OUTPUTS["robotarium"])
    assert all((out / name).read_bytes() == before[name] for name in OUTPUTS["prediction"])
    assert report.missing == ("prediction",)
    assert [line for line in warned if "prediction" in line] == [
        f"warning: prediction: no trusted rows under {tmp_path / 'runs' / 'prediction'}; its "
        "table and figure are left as they were"]


def test_impossible_values_are_reported_by_path_and_key_and_left_out(tmp_path):
    rows = make_rows(trials=2)
    runs = tmp_path / "runs"
    write_rows(runs, rows)
    job = runs / "robotarium" / "robotarium_4v3" / "gut" / "-"
    bad = {"seed0/result.json": {"lost_explorers": "abc"}, "seed1/result.json":
           {"lost_explorers": -5}}
    for name, change in bad.items():
        row = json.loads((job / name).read_text())
        (job / name).write_text(json.dumps({**row, **change}))
    nan = runs / "robotarium" / "robotarium_1v1" / "gut" / "-" / "seed0" / "result.json"
    nan.write_text(json.dumps({**json.loads(nan.read_text()), "energy_cost": math.nan}))

    found = tb.load_rows(runs / "robotarium")
    assert len(found.rows) == 9 * 2 - 3
    assert [p.split(": ")[:2] for p in found.problems] == [
        ["robotarium_1v1/gut/-/seed0/result.json", "energy_cost is nan, not a finite number >= 0"
         " (run its job again)"],
        ["robotarium_4v3/gut/-/seed0/result.json",
         "lost_explorers is 'abc', not a count (a whole number >= 0) (run its job again)"],
        ["robotarium_4v3/gut/-/seed1/result.json",
         "lost_explorers is -5, not a count (a whole number >= 0) (run its job again)"]]
    table = tb.build_tables(found.rows, trials=2, bootstrap=20)["robotarium"]
    record = next(r for r in table.records if (r["scenario"], r["method"]) ==
                  ("robotarium_4v3", "gut"))
    assert record["n"] == 0 and "-5" not in table.to_markdown()

    warned = []
    report = write_outputs(runs, tmp_path / "out", trials=2, warn=warned.append,
                              echo=lambda line: None)
    assert report.left_out == 3
    assert "warning: 3 row file(s) left out of the cells (above)" in warned
    assert any(line.startswith("warning: robotarium/robotarium_4v3/gut/-/seed1/result.json: "
                               "lost_explorers is -5") for line in warned)


def test_rows_of_another_config_or_version_are_left_out(tmp_path):
    rows = [r for r in make_rows(trials=1) if r["experiment"] == "robotarium"]
    for row in rows:
        row["config_hash"] = "aaaaaaaaaaaaaaaa"
    rows[0]["gutlab_version"] = "0.0.1"
    write_rows(tmp_path / "runs", rows)
    stale = "robotarium/robotarium_1v1/greedy/-/seed0/result.json"
    warned = []
    report = write_outputs(tmp_path / "runs", tmp_path / "out", trials=1,
                              expected_hashes={stale: "bbbbbbbbbbbbbbbb"},
                              warn=warned.append, echo=lambda line: None)
    assert report.rows == 7 and report.left_out == 2
    first = "robotarium/robotarium_1v1/random/-/seed0/result.json"
    assert f"warning: {first}: made by gutlab '0.0.1', this is '0.1.0' (run its job again to " \
           "remake it)" in warned
    assert any(line.startswith(f"warning: {stale}: config_hash 'aaaaaaaaaaaaaaaa' is not its "
                               "config's 'bbbbbbbbbbbbbbbb'") for line in warned)


def test_a_row_in_no_table_says_a_rerun_will_not_help(tmp_path):
    row = {"experiment": "mine", "scenario": "explore_25v25", "method": "gut_fc", "seed": 0,
           "outcome": "win"}
    assert tb.table_problem(row).endswith("rerunning will not replace it: move it out of the "
                                          "runs directory)")
    assert tb.table_problem({**row, "experiment": "interaction"}) is None


def test_unknown_experiment_asked_for_is_a_user_error(tmp_path):
    from gutlab.errors import GutlabError

    with pytest.raises(GutlabError, match="unknown experiment 'robotarum'.*did you mean"):
        write_outputs(tmp_path, tmp_path, trials=1, experiments=("robotarum",))


def test_a_figure_without_its_rows_is_left_alone(tmp_path):
    rows = [r for r in make_rows(trials=1) if r["experiment"] == "prediction"
            and r["scenario"] != "explore_obstacles"]      # E2's figure shows obstacles only
    write_rows(tmp_path / "runs", rows)
    out = tmp_path / "results"
    before = committed(out)
    warned = []
    report = write_outputs(tmp_path / "runs", out, trials=1, warn=warned.append,
                              echo=lambda line: None)
    assert sorted(p.name for p in report.written) == sorted(OUTPUTS["prediction"][:-1])
    assert (out / "prediction_obstacles.png").read_bytes() == before["prediction_obstacles.png"]
    assert ("warning: prediction: no rows its figure shows; prediction_obstacles.png is left "
            "as it was") in warned
