"""Figures and animations of a plan: figure 2 of the paper, the section 7 views, a summary.

* :func:`draw_poses` -- the pose sequence of figure 2: the arm drawn along its
  path, faded from the first pose to solid at the last, with the
  end-effector's trace.
* :func:`draw_preprocessing` -- the pre-processing the paper's tool shows
  before running (section 7): the trapezoidal map, the initial graph path, the
  optimal path and the intermediate targets, as layers on one axes;
  :func:`preprocessing_figure` puts them on four panels.
* :func:`draw_summary` -- the outcome in words and the distance to the goal
  pose by pose; :func:`plan_figure` combines the three.
* :func:`animate_plan`, :func:`save_gif`, :func:`plan_html` -- the motion as
  an animation, from :mod:`pfik.viz.animation` (re-exported here).

Every ``draw_*`` function takes a matplotlib ``Axes`` and returns the artists
it added. Lengths are in scene units and angles in radians.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from pfik.planning import FreeSpace, PlanResult, Trajectory, prepare
from pfik.planning.result import as_plan_result
from pfik.viz.animation import (
    animate_configurations,
    animate_plan,
    motion_frames,
    plan_html,
    save_gif,
    write_gif,
)
from pfik.viz.freespace import draw_path, draw_roadmap, draw_targets, draw_trapezoids
from pfik.viz.scene import COLORS, FONT_SIZE, draw_arm, draw_scene

__all__ = [
    "LAYERS",
    "animate_configurations",
    "animate_plan",
    "draw_poses",
    "draw_preprocessing",
    "draw_summary",
    "free_space_of",
    "motion_frames",
    "plan_figure",
    "plan_html",
    "pose_indices",
    "preprocessing_figure",
    "save_gif",
    "summary_lines",
    "write_gif",
]

#: Pre-processing layers of section 7, in drawing order.
LAYERS = ("map", "roadmap", "graph_path", "optimal", "targets", "ruled_out")

def _trajectory(result: PlanResult, trajectory: int | None) -> Trajectory | None:
    """The tried trajectory to show: by position in ``result.trajectories``, default the best."""
    if trajectory is None:
        return None if result.best is None else result.trajectories[result.best]
    if not 0 <= trajectory < len(result.trajectories):
        raise ValueError(
            f"trajectory: expected a position in 0..{len(result.trajectories) - 1} of the "
            f"tried trajectories, got {trajectory!r}"
        )
    return result.trajectories[trajectory]


def free_space_of(result: PlanResult) -> FreeSpace:
    """The trapezoidal map and roadmap of a plan, rebuilt when the result has none.

    A result loaded from a file, or decided before the map was built
    (``beyond_reach``), does not carry them; :func:`pfik.planning.prepare`
    builds them again from the scene (the decomposition does not depend on the
    insertion order, so this gives the same trapezoids).
    """
    if result.free_space is not None:
        return result.free_space
    prep = prepare(result.scene, result.parameters, rng=result.seed or 0, reach_check=False)
    assert prep.free_space is not None  # built whenever the reach is not checked
    return prep.free_space


# -- figure 2 --------------------------------------------------------------------
def pose_indices(n_poses: int, max_poses: int) -> np.ndarray:
    """Up to ``max_poses`` evenly spread pose indices, always with the first and last."""
    if n_poses <= max_poses:
        return np.arange(n_poses)
    return np.unique(np.round(np.linspace(0, n_poses - 1, max_poses)).astype(int))


def draw_poses(
    ax: Axes,
    result: PlanResult,
    max_poses: int = 20,
    trajectory: int | None = None,
    scene: bool = True,
    trace: bool = True,
    color: str | None = None,
) -> list[Artist]:
    """Draw the pose sequence of a plan, faded to solid (figure 2 of the paper).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    result : PlanResult
        The plan.
    max_poses : int
        Draw at most this many poses, evenly spread (first and last always).
    trajectory : int, optional
        Position in ``result.trajectories`` of the tried trajectory to draw;
        default the returned one.
    scene : bool
        Draw the scene (``B``, obstacles, goal) underneath.
    trace : bool
        Draw the end-effector's path through the poses.
    color : str, optional
        Colour of the arm; default pfik's arm colour.

    Returns
    -------
    list of Artist

    Examples
    --------
    >>> import matplotlib.pyplot as plt, pfik
    >>> result = pfik.plan(pfik.load_scene("far_goal"), rng=0)
    >>> fig, ax = plt.subplots()
    >>> artists = draw_poses(ax, result)
    >>> plt.close(fig)
    """
    result = as_plan_result(result)
    traj = _trajectory(result, trajectory)
    q = result.configurations if trajectory is None or traj is None else traj.configurations
    chain = result.scene.chain
    artists: list[Artist] = []
    if scene:
        artists += draw_scene(ax, result.scene, arm=False, title="")
    idx = pose_indices(len(q), max_poses)
    # Early poses faint and thin, the last one solid: the motion reads left to right.
    fade = np.linspace(0.15, 1.0, len(idx)) if len(idx) > 1 else np.ones(1)
    for k, (i, alpha) in enumerate(zip(idx, fade, strict=True)):
        last = k == len(idx) - 1
        artists += draw_arm(ax, chain, q[i], color=color, alpha=float(alpha),
                            linewidth=3.0 if last else 1.6, joints=last or k == 0,
                            zorder=5 + k * 0.01)
    if trace and len(q) > 1:
        ee = _dense_end_effector(chain, q)
        (line,) = ax.plot(ee[:, 0], ee[:, 1], "-", color=COLORS["trace"], lw=1.2, alpha=0.9, zorder=4.5,
                          label="end-effector path")
        artists.append(line)
    artists.append(ax.scatter(*chain.base, marker="s", s=50, color=COLORS["base"], zorder=7))
    stuck = result.stuck if trajectory is None else (traj.stuck if traj is not None else None)
    if stuck is not None:
        artists.append(ax.scatter(*stuck.target, marker="x", s=60, color=COLORS["path"], lw=2,
                                  zorder=8, label="stuck here"))
        artists.append(ax.annotate("stuck", stuck.target, xytext=(6, 6),
                                   textcoords="offset points", fontsize=FONT_SIZE, color=COLORS["path"]))
    status = "reached" if result.reached else f"not reached: {result.reason}"
    ax.set_title(f"{result.scene.name or 'plan'}: {len(q)} poses, {status}", fontsize=FONT_SIZE + 1)
    return artists


def _dense_end_effector(chain: Any, q: np.ndarray, step: float = 0.01) -> np.ndarray:
    """End-effector positions along the joint-space motions, ``step`` radians apart at most."""
    pts = [chain.end_effector(q[:1])]
    for a, b in itertools.pairwise(q):
        k = max(1, int(np.ceil(np.max(np.abs(b - a)) / step)))
        s = np.linspace(0.0, 1.0, k + 1)[1:, None]
        pts.append(chain.end_effector(a + s * (b - a)))
    return np.vstack(pts)


# -- section 7: pre-processing -------------------------------------------------------
def draw_preprocessing(
    ax: Axes,
    result: PlanResult,
    layers: Sequence[str] = LAYERS,
    trajectory: int | None = None,
    scene: bool = True,
) -> list[Artist]:
    """Draw the pre-processing of section 7 as layers: map, roadmap, paths, targets.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    result : PlanResult
        The plan (a loaded plan works too: the map is rebuilt from its scene).
    layers : sequence of str
        Any of :data:`LAYERS`: ``"map"`` (the trapezoids of ``Trap(S)``),
        ``"roadmap"`` (the graph ``Traj(T)``), ``"graph_path"`` (the initial
        path through the graph), ``"optimal"`` (``Opt(t, T)``) and
        ``"targets"`` (the intermediate targets of the partition) and
        ``"ruled_out"`` (the optimal paths of candidates the arm is too short
        for, :attr:`~pfik.planning.PlanResult.ruled_out`, dashed).
    trajectory : int, optional
        Which tried trajectory's paths to draw (position in
        ``result.trajectories``); default the returned one.
    scene : bool
        Draw the scene underneath (with the arm at ``R_0``).

    Returns
    -------
    list of Artist
    """
    result = as_plan_result(result)
    unknown = [layer for layer in layers if layer not in LAYERS]
    if unknown:
        raise ValueError(f"layers: expected names from {LAYERS}, got {unknown[0]!r}")
    artists: list[Artist] = []
    if scene:
        artists += draw_scene(ax, result.scene, arm=True, title="")
    needs_map = {"map", "roadmap"} & set(layers)
    fs = free_space_of(result) if needs_map else None
    if "map" in layers and fs is not None:
        artists += draw_trapezoids(ax, fs.tmap, color_by="none", alpha=0.7)
    if "roadmap" in layers and fs is not None:
        artists += draw_roadmap(ax, fs.roadmap, color="#8aa9c8")
    traj = _trajectory(result, trajectory)
    if traj is not None:
        if "graph_path" in layers and traj.graph_path is not None:
            artists += draw_path(ax, traj.graph_path, color=COLORS["path"], lw=1.3,
                                 markers=False, label="graph path")
        if "optimal" in layers and traj.optimal_path is not None:
            artists += draw_path(ax, traj.optimal_path, color=COLORS["optimal"], lw=2.2,
                                 markers=False, label="optimal path")
        if "targets" in layers and len(traj.targets):
            artists += draw_targets(ax, traj.targets, size=14)
    if "ruled_out" in layers:
        for k, ruled in enumerate(result.ruled_out):
            artists += draw_path(ax, ruled.optimal_path, color="#8c8c8c", lw=1.4, markers=False,
                                 dashes=(4, 3), label="ruled out: arm too short" if k == 0 else None)
    return artists


def preprocessing_figure(result: PlanResult, size: float = 3.6) -> Figure:
    """Four panels of section 7: trapezoidal map, graph path, optimal path, targets.

    Examples
    --------
    >>> import matplotlib.pyplot as plt, pfik
    >>> result = pfik.plan(pfik.load_scene("far_goal"), rng=0)
    >>> fig = preprocessing_figure(result)
    >>> len(fig.axes)
    4
    >>> plt.close(fig)
    """
    result = as_plan_result(result)
    panels = [
        (("map",), "(a) trapezoidal map Trap(S)"),
        (("roadmap", "graph_path"), "(b) roadmap Traj(T), initial path"),
        (("graph_path", "optimal"), "(c) optimal path Opt(t, T)"),
        (("optimal", "targets"), "(d) intermediate targets"),
    ]
    # Two by two rather than a strip: each panel stays large enough to read when projected.
    fig, axes = plt.subplots(2, 2, figsize=(2 * size + 0.6, 2 * size + 0.6))
    for ax, (layers, title) in zip(axes.flat, panels, strict=True):
        draw_preprocessing(ax, result, layers)
        ax.set_title(title, fontsize=FONT_SIZE)
        _label_axes(ax)
    fig.suptitle(f"{result.scene.name or 'scene'}: pre-processing", fontsize=FONT_SIZE + 1)
    fig.tight_layout()
    return fig


def _label_axes(ax: Axes) -> None:
    """Scene-unit axis labels and ticks at the projector's smallest readable size."""
    ax.set_xlabel("x (scene units)", fontsize=FONT_SIZE)
    ax.set_ylabel("y (scene units)", fontsize=FONT_SIZE)
    ax.tick_params(labelsize=FONT_SIZE)


# -- summary --------------------------------------------------------------------------
def summary_lines(result: PlanResult) -> list[str]:
    """The summary panel's text, one line per item."""
    p = result.parameters
    t = result.timings
    lines = [
        "REACHED" if result.reached else f"NOT REACHED: {result.reason.replace('_', ' ')}",
        f"final distance to G: {result.final_distance:.3g} (epsilon {p.epsilon:g})",
        f"best distance: {result.best_distance:.3g}",
        f"poses: {result.n_poses}; trajectories tried: {len(result.trajectories)}",
    ]
    if result.chosen is not None:
        t_ = result.trajectories[result.chosen]
        lines.append(f"chosen: path {t_.index}, attempt {t_.attempt}")
    if result.stuck is not None:
        s = result.stuck
        lines.append(f"stuck from target {s.stage} at ({s.target[0]:.2f}, {s.target[1]:.2f})")
    for r in result.ruled_out:
        lines.append(f"path {r.index} ruled out: needs an arm of {r.needed:.3g}")
    lines.append(f"time {t['total'] * 1e3:.0f} ms: map {t['map'] * 1e3:.1f}, "
                 f"graph {t['graph'] * 1e3:.1f}, opt {t['optimisation'] * 1e3:.1f},")
    lines.append(f"  IK {t['ik'] * 1e3:.0f}, motion checks {t['motion'] * 1e3:.0f}")
    lines.append(f"particles {p.particles}, sigma {p.sigma:g}, iterations {p.iterations},")
    lines.append(f"  tolerance {p.tolerance:g}, spacing {p.spacing:g}")
    return lines


def draw_summary(ax: Axes, result: PlanResult, text_ax: Axes | None = None) -> list[Artist]:
    """The distance to ``G`` pose by pose, and the outcome in words.

    Each tried trajectory is one curve (distance of the end-effector to the
    goal region, scene units, against the pose index); the returned one is
    drawn solid, the dashed line at ``epsilon`` marks what counts as reached.
    The text goes on ``text_ax`` (its axis switched off) when given, else
    above ``ax``.
    """
    result = as_plan_result(result)
    scene = result.scene
    artists: list[Artist] = []
    for i, traj in enumerate(result.trajectories):
        ee = scene.chain.end_effector(traj.configurations)
        d = [scene.goal.distance(p) for p in ee]
        mine = i == result.best
        label = f"path {traj.index}, attempt {traj.attempt}" + (" (marked)" if traj.marked else "")
        (ln,) = ax.plot(d, "-", lw=2.0 if mine else 0.8, alpha=1.0 if mine else 0.45,
                        color=COLORS["arm"] if mine else "#888888", zorder=3 if mine else 2,
                        label=label if mine or i < 6 else None)
        artists.append(ln)
    if not result.trajectories:
        d0 = scene.goal.distance(scene.chain.end_effector(scene.initial))
        artists.append(ax.axhline(d0, color=COLORS["arm"], lw=1.2, label="R0 (nothing to try)"))
    artists.append(ax.axhline(result.parameters.epsilon, color=COLORS["goal"], ls="--", lw=1,
                              label="epsilon"))
    ax.set_xlabel("pose (index along the trajectory)", fontsize=FONT_SIZE)
    ax.set_ylabel("distance to G (scene units)", fontsize=FONT_SIZE)
    ax.tick_params(labelsize=FONT_SIZE)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=FONT_SIZE, loc="upper right", frameon=False)
    text = "\n".join(summary_lines(result))
    if text_ax is not None:
        text_ax.set_axis_off()
        artists.append(text_ax.text(0.0, 1.0, text, transform=text_ax.transAxes, va="top",
                                    ha="left", fontsize=FONT_SIZE, family="monospace", wrap=True))
    else:
        artists.append(ax.text(0.0, 1.03, text, transform=ax.transAxes, va="bottom", ha="left",
                               fontsize=FONT_SIZE, family="monospace"))
    return artists


def plan_figure(result: PlanResult, size: float = 4.2, max_poses: int = 20) -> Figure:
    """Pre-processing, pose sequence and summary of a plan side by side.

    Examples
    --------
    >>> import matplotlib.pyplot as plt, pfik
    >>> fig = plan_figure(pfik.plan(pfik.load_scene("far_goal"), rng=0))
    >>> len(fig.axes)
    4
    >>> plt.close(fig)
    """
    result = as_plan_result(result)
    # Two by two, at most about 10 in wide, every text at FONT_SIZE: readable when projected.
    fig = plt.figure(figsize=(2 * size + 1.2, 2 * size + 0.8))
    grid = fig.add_gridspec(2, 2, height_ratios=(1.0, 0.8), left=0.08, right=0.98, bottom=0.07,
                            top=0.95, wspace=0.25, hspace=0.22)
    ax_pre = fig.add_subplot(grid[0, 0])
    draw_preprocessing(ax_pre, result)
    ax_pre.set_title("pre-processing: map, paths, targets", fontsize=FONT_SIZE)
    ax_pose = fig.add_subplot(grid[0, 1])
    draw_poses(ax_pose, result, max_poses=max_poses)
    ax_text = fig.add_subplot(grid[1, 0])
    ax_sum = fig.add_subplot(grid[1, 1])
    draw_summary(ax_sum, result, text_ax=ax_text)
    handles, labels = ax_pre.get_legend_handles_labels()
    if handles:  # under the summary text, where it covers nothing
        ax_text.legend(handles, labels, fontsize=FONT_SIZE, loc="lower left", ncol=2,
                       frameon=False, title="pre-processing", title_fontsize=FONT_SIZE)
    for ax in (ax_pre, ax_pose):
        _label_axes(ax)
    return fig
