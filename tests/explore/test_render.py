"""`gutlab render` for Explore: files are written, frames are the world's, the row is unchanged.

Small on purpose (5 vs 5, 150 steps) so the GIF's 120 frames stay within a few seconds.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from PIL import Image

from gutlab.explore import render
from gutlab.explore.domain import ExploreDomain
from gutlab.explore.scenario import SCENARIO_DIR, compose_file
from gutlab.explore.world import ExploreWorld
from gutlab.tree import load_game

ROOT = Path(__file__).resolve().parents[2]
SEED = 3


@pytest.fixture(scope="module")
def game():
    path = ROOT / "conf" / "game" / "explore.yaml"
    return load_game(yaml.safe_load(path.read_text()), source=str(path))


@pytest.fixture(scope="module")
def scenario() -> dict[str, Any]:
    """explore_obstacles, 5 vs 5, 150 steps: obstacles and greedy aliens are drawn too."""
    data = compose_file(SCENARIO_DIR / "explore_obstacles.yaml")
    data["explorers"]["count"] = 5
    data["aliens"]["count"] = 5
    data["max_steps"] = 150
    return data


@pytest.fixture(scope="module")
def method() -> dict[str, Any]:
    return yaml.safe_load((ROOT / "conf" / "method" / "qmix_pc.yaml").read_text())


@pytest.fixture(scope="module")
def recording(scenario, method, game) -> render.Recording:
    return render.record(scenario, method, game=game, rng=np.random.default_rng(SEED))


def test_render_writes_png_and_gif(tmp_path, scenario, method, game):
    png, gif = tmp_path / "episode.png", tmp_path / "episode.gif"
    ExploreDomain().render(
        scenario,
        method,
        game=game,
        rng=np.random.default_rng(SEED),
        png=str(png),
        gif=str(gif),
        frames=4,
    )
    assert png.stat().st_size > 0 and gif.stat().st_size > 0
    with Image.open(png) as image:
        assert image.format == "PNG" and min(image.size) > 200
    with Image.open(gif) as image:
        assert image.format == "GIF"
        assert image.n_frames == min(render.GIF_MAX_FRAMES, 150)
    assert gif.stat().st_size < 5_000_000


def test_gif_is_optional(tmp_path, scenario, method, game):
    png = tmp_path / "only.png"
    render.render(
        scenario, method, game=game, rng=np.random.default_rng(SEED), png=str(png), gif=None
    )
    assert png.stat().st_size > 0
    assert list(tmp_path.iterdir()) == [png]


def test_the_registered_domain_renders():
    from gutlab.domain import domain

    assert "render" in vars(type(domain("explore")))  # its own, not the base class's refusal


def test_frame_selection_is_even_and_includes_both_ends():
    picks = render.select_frames(150, 6)
    assert picks == [0, 30, 60, 89, 119, 149]
    assert render.select_frames(150, 120)[0] == 0 and render.select_frames(150, 120)[-1] == 149
    assert len(render.select_frames(150, 120)) == 120
    assert render.select_frames(4, 6) == [0, 1, 2, 3]  # never a frame twice
    assert render.select_frames(10, 1) == [9]
    assert render.select_frames(0, 6) == []


@pytest.mark.parametrize("frames", [6, 4])
def test_png_has_the_requested_number_of_panels(recording, frames):
    fig, panels = render.grid_figure(recording, frames)
    picks = render.select_frames(len(recording.snapshots), frames)
    assert len(panels) == len(picks) == frames
    for ax, index in zip(panels, picks, strict=True):
        assert ax.get_title().startswith(f"step {recording.snapshots[index].step},")
    assert recording.snapshots[picks[0]].step == 1
    assert recording.snapshots[picks[-1]].step == recording.row["steps"]


def test_snapshots_are_the_worlds_state_at_each_step(recording, scenario, method, game):
    seen: dict[int, tuple[np.ndarray, ...]] = {}

    def keep(world: ExploreWorld) -> None:
        e, a = world.explorers, world.aliens
        seen[world.step_count] = (
            e.pos.copy(),
            a.pos.copy(),
            e.hp.copy(),
            a.hp.copy(),
            e.dead.copy(),
            a.dead.copy(),
            e.retreated.copy(),
        )

    ExploreDomain().run(scenario, method, game=game, rng=np.random.default_rng(SEED), on_step=keep)
    assert [s.step for s in recording.snapshots] == sorted(seen)
    for shot in recording.snapshots:
        e_pos, a_pos, e_hp, a_hp, e_dead, a_dead, e_ret = seen[shot.step]
        np.testing.assert_array_equal(shot.explorer_pos, e_pos)
        np.testing.assert_array_equal(shot.alien_pos, a_pos)
        np.testing.assert_array_equal(shot.explorer_hp, e_hp)
        np.testing.assert_array_equal(shot.alien_hp, a_hp)
        np.testing.assert_array_equal(shot.explorer_dead, e_dead)
        np.testing.assert_array_equal(shot.alien_dead, a_dead)
        np.testing.assert_array_equal(shot.explorer_retreated, e_ret)


def test_orders_are_recorded(recording):
    groups = [s.group for s in recording.snapshots]
    assert all((g >= 0).any() for g in groups)  # every alive explorer is in some order
    for shot in recording.snapshots:
        active = ~shot.explorer_dead & ~shot.explorer_retreated
        assert all(shot.posture[i] in ("attack", "defend") for i in np.flatnonzero(active))
        assert (shot.group[~active] == -1).all()


def test_recording_does_not_change_the_row(recording, scenario, method, game):
    row = ExploreDomain().run(scenario, method, game=game, rng=np.random.default_rng(SEED))
    assert recording.row == row


def test_view_follows_the_action(recording):
    for shot in recording.snapshots[:: len(recording.snapshots) // 5]:
        x0, x1, y0, y1 = render.view_box(recording, shot)
        assert x1 - x0 == pytest.approx(y1 - y0)  # fixed aspect
        active = np.concatenate(
            [
                shot.explorer_pos[~shot.explorer_dead & ~shot.explorer_retreated],
                shot.alien_pos[~shot.alien_dead & ~shot.alien_retreated],
                recording.treasure[None, :],
            ]
        )
        assert (active[:, 0] > x0).all() and (active[:, 0] < x1).all()
        assert (active[:, 1] > y0).all() and (active[:, 1] < y1).all()
        assert x1 - x0 < 0.5 * recording.arena[0]  # zoomed in, not the whole arena


def test_dead_retreated_and_attack_lines_are_drawn(recording):
    """Every drawing branch, on a snapshot edited to hold each state at once."""
    from dataclasses import replace

    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

    shot = recording.snapshots[-1]
    n = len(shot.explorer_pos)
    shot = replace(
        shot,
        explorer_dead=np.arange(n) == 0,
        explorer_retreated=np.arange(n) == 1,
        alien_dead=np.arange(len(shot.alien_pos)) == 1,
        alien_retreated=np.arange(len(shot.alien_pos)) == 2,
        posture=("", "", *["attack"] * (n - 2)),
        target=np.array([-1, -1, *[0] * (n - 2)]),
        group=np.array([-1, -1, *[0] * (n - 2)]),
    )
    ax = Figure().add_subplot(1, 1, 1)
    render.draw_snapshot(ax, recording, shot)
    lines = [c for c in ax.collections if isinstance(c, LineCollection)]
    attack = [c for c in lines if c.get_linestyle()[0][1] is not None]  # dashed
    assert len(attack) == 1 and len(attack[0].get_segments()) == 1
    start, end = attack[0].get_segments()[0]
    np.testing.assert_allclose(start, shot.explorer_pos[2:].mean(axis=0))
    np.testing.assert_allclose(end, shot.alien_pos[0])
    assert "explorers" in ax.get_title() and f"step {shot.step}" in ax.get_title()
