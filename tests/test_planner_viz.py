"""Figures and animations of plans (pfik.viz.plan)."""

from __future__ import annotations

import itertools

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.collections import PathCollection
from PIL import Image

import pfik
from pfik.viz.plan import (
    LAYERS,
    animate_plan,
    draw_poses,
    draw_preprocessing,
    draw_summary,
    motion_frames,
    plan_figure,
    plan_html,
    pose_indices,
    preprocessing_figure,
    save_gif,
    summary_lines,
)


@pytest.fixture(scope="module")
def result():
    return pfik.plan(pfik.load_scene("gap"), rng=2)


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def test_pose_sequence_fades_to_solid(result):
    _fig, ax = plt.subplots()
    draw_poses(ax, result, max_poses=8, scene=False, trace=False)
    arms = [ln for ln in ax.lines]
    assert len(arms) == 8
    alphas = [ln.get_alpha() for ln in arms]
    assert alphas[0] == pytest.approx(0.15) and alphas[-1] == 1.0
    assert all(a < b for a, b in itertools.pairwise(alphas))
    # The last drawn arm is the last pose.
    np.testing.assert_allclose(np.column_stack(arms[-1].get_data()),
                               result.scene.chain.joint_positions(result.configurations[-1]))
    assert "reached" in ax.get_title()


def test_pose_indices_keep_first_and_last():
    assert pose_indices(5, 20).tolist() == [0, 1, 2, 3, 4]
    idx = pose_indices(100, 7)
    assert idx[0] == 0 and idx[-1] == 99 and len(idx) == 7


def test_stuck_point_is_marked():
    stuck = pfik.plan(pfik.load_scene("blocked_arm"), rng=0, attempts=1)
    _fig, ax = plt.subplots()
    draw_poses(ax, stuck)
    marks = [c for c in ax.collections if isinstance(c, PathCollection)
             and c.get_label() == "stuck here"]
    assert len(marks) == 1
    np.testing.assert_allclose(marks[0].get_offsets()[0], stuck.stuck.target)


def test_preprocessing_layers_add_and_name_their_artists(result):
    counts = {}
    for layer in LAYERS[:-1]:  # gap rules out no path: "ruled_out" is tested below
        _fig, ax = plt.subplots()
        base = len(draw_preprocessing(ax, result, layers=()))
        counts[layer] = len(draw_preprocessing(ax, result, layers=(layer,), scene=False))
        assert counts[layer] > 0, layer
        assert base > 0
    _, ax = plt.subplots()
    draw_preprocessing(ax, result, layers=("graph_path", "optimal", "targets"), scene=False)
    labels = ax.get_legend_handles_labels()[1]
    assert labels == ["graph path", "optimal path", "targets"]
    with pytest.raises(ValueError, match=r"^layers: expected names from \('map', 'roadmap', "
                                         r"'graph_path', 'optimal', 'targets', 'ruled_out'\), "
                                         r"got 'paths'$"):
        draw_preprocessing(ax, result, layers=("paths",))
    with pytest.raises(ValueError, match=r"^trajectory: expected a position in 0\.\."):
        draw_preprocessing(ax, result, trajectory=99)


def test_ruled_out_paths_are_drawn_dashed_and_listed():
    corridor = pfik.plan(pfik.load_scene("corridor"), rng=0)
    (ruled,) = corridor.ruled_out
    _fig, ax = plt.subplots()
    drawn = draw_preprocessing(ax, corridor, layers=("ruled_out",), scene=False)
    assert len(drawn) == 1 and drawn[0].get_label() == "ruled out: arm too short"
    np.testing.assert_array_equal(np.column_stack(drawn[0].get_data()), ruled.optimal_path)
    assert drawn[0].get_linestyle() == "--"
    assert f"path 0 ruled out: needs an arm of {ruled.needed:.3g}" in summary_lines(corridor)
    assert not any("ruled out" in line for line in summary_lines(pfik.plan(pfik.load_scene("gap"),
                                                                           rng=2)))


def test_loaded_plan_rebuilds_its_map(result, tmp_path):
    back = pfik.load_plan(pfik.save_plan(result, tmp_path / "p.json"))
    fig = preprocessing_figure(back)
    assert len(fig.axes) == 4
    assert next(a.get_title() for a in fig.axes) == "(a) trapezoidal map Trap(S)"


def test_summary_and_plan_figure(result, tmp_path):
    fig, ax = plt.subplots()
    draw_summary(ax, result)
    text = "\n".join(t.get_text() for t in ax.texts)
    assert text.startswith("REACHED")
    assert f"poses: {result.n_poses}" in text
    fig = plan_figure(result)
    assert len(fig.axes) == 4
    fig.savefig(tmp_path / "plan.png", dpi=60)
    with Image.open(tmp_path / "plan.png") as img:
        assert len(img.convert("RGB").getcolors(1 << 20)) > 50


def test_motion_frames_lie_on_the_motions(result):
    q = result.configurations
    frames = motion_frames(q, 40)
    assert len(frames) == 40
    np.testing.assert_array_equal(frames[0], q[0])
    np.testing.assert_allclose(frames[-1], q[-1])
    # Every frame is on the straight motion between some consecutive pair of poses.
    for f in frames:
        ok = False
        for a, b in itertools.pairwise(q):
            d = b - a
            j = int(np.argmax(np.abs(d)))
            if d[j] == 0:
                continue
            s = (f[j] - a[j]) / d[j]
            if -1e-9 <= s <= 1 + 1e-9 and np.allclose(a + s * d, f, atol=1e-9):
                ok = True
                break
        assert ok


def test_gif_and_html(result, tmp_path):
    path = save_gif(result, tmp_path / "a.gif", frames=12, hold=2, fps=10)
    with Image.open(path) as img:
        assert img.n_frames >= 12
        assert img.info["duration"] == 100
    html = plan_html(result, frames=5, hold=0)
    assert "<script" in html and "animation" in html.lower()
    with pytest.raises(ValueError, match=r"^frames: expected an integer >= 1, got 0$"):
        animate_plan(result, frames=0)
    with pytest.raises(TypeError, match=r"^result: expected a pfik.PlanResult, got int$"):
        draw_poses(plt.gca(), 3)
