"""gutlab atlas: the executed path over a grid of two state variables, drawn as a PNG."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from gutlab import atlas
from gutlab.errors import GutlabError
from gutlab.tree import load_game


def threshold_game(cut: float = 3.0):
    """The ally goes 'up' exactly where x > cut, whatever y (a 2x1 level: a dominance)."""
    return load_game({
        "name": "threshold", "params": {"cut": cut}, "state": {"x": 1.0, "y": 1.0},
        "levels": {"only": {"objective": "max", "ally": {"down": {"u": -1.0}, "up": {"u": 1.0}},
                            "adversary": ["any"], "payoff": "u * (x - cut) + 0 * y"}},
    }, source="threshold.yaml")


def test_grid_paths_follow_the_known_split():
    xs, ys = np.arange(0.0, 5.0), np.array([0.0, 10.0])
    names, index = atlas.grid_paths(threshold_game(), "x", "y", xs, ys, {})
    assert names == ["down", "up"]
    assert index.tolist() == [[0, 0, 0, 0, 1], [0, 0, 0, 0, 1]]


def _pixels_near(image: np.ndarray, colour) -> int:
    return int(np.sum(np.all(np.abs(image[..., :3] - np.asarray(colour[:3])) < 0.02, axis=-1)))


def test_the_png_colours_each_path_over_its_own_area(tmp_path):
    import matplotlib.image
    import matplotlib.pyplot as plt

    png = tmp_path / "atlas.png"
    names = atlas.draw(threshold_game(), "x", "y", out=png, x_range=(0, 4), y_range=(0, 1),
                       grid=5)
    assert names == ["down", "up"]
    image = matplotlib.image.imread(png)
    palette = plt.get_cmap("tab10")
    down, up = _pixels_near(image, palette(0)), _pixels_near(image, palette(1))
    assert up > 0 and 3.0 < down / up < 5.0  # four grid columns of 'down', one of 'up'
    only = tmp_path / "only.png"
    assert atlas.draw(threshold_game(cut=10.0), "x", "y", out=only, x_range=(0, 4),
                      y_range=(0, 1), grid=5) == ["down"]
    assert _pixels_near(matplotlib.image.imread(only), palette(1)) == 0


def test_an_existing_png_is_never_overwritten(tmp_path):
    png = tmp_path / "atlas.png"
    png.write_bytes(b"mine")
    with pytest.raises(GutlabError, match="never overwrites"):
        atlas.draw(threshold_game(), "x", "y", out=png, x_range=(0, 4), y_range=(0, 1),
                   grid=3)
    assert png.read_bytes() == b"mine"


def test_empirical_paths_solve_the_measured_sub_games_level_by_level():
    def sub(path, mean, ally=("a", "b"), objective="max"):
        return {"level": f"l{len(path)}", "path": list(path), "ally": list(ally),
                "adversary": ["p", "q"], "objective": objective, "mean": mean}

    data = {"states": [
        # level 0 prefers b; the level-1 sub-game under b was measured: prefers its 'd' (min)
        {"state": {"x": 1.0}, "subgames": [sub([], [[0, 0], [1, 1]]),
                                           sub(["b"], [[5, 5], [1, 1]], ("c", "d"), "min")]},
        # level 0 prefers a, but the level-1 sub-game measured was the one under b
        {"state": {"x": 2.0}, "subgames": [sub([], [[1, 1], [0, 0]]),
                                           sub(["b"], [[5, 5], [1, 1]], ("c", "d"), "min")]},
    ]}
    assert [path for _, path in atlas.empirical_paths(data)] == ["b>d", "a>?"]


def test_the_empirical_panel_is_drawn_from_a_fit_folder(tmp_path):
    (tmp_path / "fit").mkdir()
    (tmp_path / "fit" / "empirical.json").write_text(json.dumps({"scenario": "s", "states": [
        {"state": {"x": 4.0, "y": 0.5}, "subgames": [
            {"level": "only", "path": [], "ally": ["down", "up"], "adversary": ["any"],
             "objective": "max", "mean": [[0.0], [1.0]]}]}]}))
    data = atlas.read_empirical(tmp_path / "fit")
    names = atlas.draw(threshold_game(cut=10.0), "x", "y", out=tmp_path / "a.png",
                       x_range=(0, 4), y_range=(0, 1), grid=3, empirical=data)
    assert names == ["down", "up"]  # 'up' only from the empirical point
    with pytest.raises(GutlabError, match="empirical.json"):
        atlas.read_empirical(tmp_path / "nowhere")


def gutlab(*args, cwd):
    return subprocess.run([sys.executable, "-m", "gutlab", *args], capture_output=True,
                          text=True, cwd=cwd, timeout=120)


def test_the_command_writes_the_png_and_refuses_bad_axes_in_one_line(tmp_path):
    result = gutlab("atlas", "game=explore", "x=n", "y=m", "out=atlas.png", "grid=4",
                    "game.state.e_e=50", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "atlas.png").stat().st_size > 0
    for args, text in ((("x=nn", "y=m", "out=b.png"), "'nn' is not a state variable"),
                       (("x=n", "y=m"), "missing out="),
                       (("x=n", "y=n", "out=d.png"), "x and y are both 'n'"),
                       (("x=n", "y=m", "out=c.png", "grid=1"), "grid"),
                       (("x=n", "y=m", "out=atlas.png"), "never overwrites"),
                       (("x=n", "y=m", "out=atlas.txt"), "is a PNG")):
        result = gutlab("atlas", *args, cwd=tmp_path)
        lines = result.stderr.strip().splitlines()
        assert result.returncode == 2 and len(lines) == 1 and text in lines[0], result.stderr


def whole_x_game():
    """The threshold game with x a whole-number variable (the game's fit.integer)."""
    return load_game({
        "name": "whole", "params": {"cut": 3.0}, "state": {"x": 1.0, "y": 1.0},
        "levels": {"only": {"objective": "max", "measure": "won",
                            "ally": {"down": {"u": -1.0}, "up": {"u": 1.0}},
                            "adversary": ["any"], "payoff": "u * (x - cut) + 0 * y"}},
        "fit": {"params": {"cut": [0, 10]}, "ranges": {"x": [0, 100], "y": [0, 1]},
                "integer": ["x"]},
    }, source="whole.yaml")


def test_a_whole_number_axis_is_solved_at_whole_values_only(tmp_path, monkeypatch):
    tree = whole_x_game()
    solved = []
    solve = tree.solve
    monkeypatch.setattr(tree, "solve", lambda state, **kw: solved.append(state) or solve(state))
    atlas.draw(tree, "x", "y", out=tmp_path / "a.png", grid=7)  # 101 whole x, 7 points
    xs = sorted({s["x"] for s in solved})
    assert len(xs) == 7 and xs[0] == 0 and xs[-1] == 100
    assert all(float(x).is_integer() for x in xs), xs
    assert len({s["y"] for s in solved}) == 7  # y is not whole: 7 points as asked
    solved.clear()
    atlas.draw(tree, "x", "y", out=tmp_path / "b.png", x_range=(1.5, 4.5), grid=7)
    assert sorted({s["x"] for s in solved}) == [2.0, 3.0, 4.0]  # fewer whole values than 7
    with pytest.raises(GutlabError, match="no whole value of 'x'") as caught:
        atlas.draw(tree, "x", "y", out=tmp_path / "c.png", x_range=(1.2, 1.8), grid=7)
    assert caught.value.key == "x.range" and "\n" not in str(caught.value)


def test_an_atlas_beyond_the_cost_limit_is_refused_before_any_solve(tmp_path, monkeypatch):
    levels = {f"l{i}": {"objective": "max",
                        "ally": {f"a{j}": {f"u{i}": float(j)} for j in range(6)},
                        "adversary": {f"d{j}": {f"w{i}": float(j)} for j in range(6)},
                        "payoff": f"u{i} - w{i} + 0 * (x + y)"} for i in range(4)}
    tree = load_game({"name": "wide", "state": {"x": 1.0, "y": 1.0}, "levels": levels},
                     source="wide.yaml")  # 1 + 6 + 36 + 216 sub-games of 36 cells each
    assert atlas.solve_cost(tree) == (1 + 6 + 36 + 216) * 36
    monkeypatch.setattr(tree, "solve", lambda *a, **k: pytest.fail("solved"))
    with pytest.raises(GutlabError, match="limit") as caught:
        atlas.draw(tree, "x", "y", out=tmp_path / "a.png", x_range=(0, 1), y_range=(0, 1),
                   grid=atlas.MAX_GRID)
    assert caught.value.key == "grid" and "\n" not in str(caught.value)
    assert not (tmp_path / "a.png").exists()


def test_the_paper_tree_at_the_finest_grid_is_within_the_cost_limit():
    from gutlab.explore.decide import load_named_game

    tree = load_named_game("explore")
    assert atlas.MAX_GRID ** 2 * atlas.solve_cost(tree) <= atlas.MAX_ATLAS_CELLS


def test_a_draw_that_is_nan_at_some_seeds_cannot_stop_an_atlas(tmp_path):
    """The atlas solves at the draws' means: log(k), k ~ normal(1, 2), is 0 there."""
    tree = load_game({
        "name": "drawn", "draws": {"k": {"normal": [1.0, 2.0]}}, "state": {"x": 1.0, "y": 1.0},
        "levels": {"only": {"objective": "max", "ally": {"down": {"u": -1.0}, "up": {"u": 1.0}},
                            "adversary": ["any"], "payoff": "u * (x - 3) + 0 * y + log(k)"}},
    }, source="drawn.yaml")
    names = atlas.draw(tree, "x", "y", out=tmp_path / "a.png", x_range=(0, 4), y_range=(0, 1),
                       grid=5)
    assert names == ["down", "up"]


def test_empirical_paths_follow_the_cell_a_cell_level_was_measured_under():
    def sub(path, mean, ally=("a", "b")):
        return {"level": f"l{len(path)}", "path": list(path), "ally": list(ally),
                "adversary": ["p", "q"], "objective": "max", "mean": mean}

    data = {"states": [
        # level 0: the ally prefers b, the adversary q; level 1 was measured under b.vs.q
        {"state": {}, "subgames": [sub([], [[0, 0], [2, 1]]),
                                   sub(["b.vs.q"], [[1, 1], [5, 5]], ("c", "d"))]},
        # level 0: b, but the adversary prefers p: the measured sub-game is another cell's
        {"state": {}, "subgames": [sub([], [[0, 0], [1, 2]]),
                                   sub(["b.vs.q"], [[1, 1], [5, 5]], ("c", "d"))]},
    ]}
    assert [path for _, path in atlas.empirical_paths(data)] == ["b>d", "b>?"]
