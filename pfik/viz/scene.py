"""Drawing a scene: the environment B, the obstacles S, the goal G and the arm.

The colours and z-order defined here are shared by every pfik figure, so a
scene looks the same in the CLI's PNGs, the notebooks and the explorer.
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon, Rectangle
from numpy.typing import ArrayLike

from pfik.chain import Chain
from pfik.scene import Scene

__all__ = ["COLORS", "FONT_SIZE", "draw_arm", "draw_scene", "scene_figure"]

#: Colours used across pfik's figures.
COLORS = {
    "environment": "#f7f7f2",
    "border": "#333333",
    "obstacle": "#8c8c8c",
    "obstacle_edge": "#404040",
    "goal": "#2a9d4b",
    "arm": "#1f4e9c",
    "joint": "#0b2a5c",
    "base": "#111111",
    "path": "#d1495b",
    "optimal": "#edae49",
    "targets": "#00798c",
    "trace": "#6a4c93",
}

#: Smallest text size (points) of pfik's figures: readable when projected.
FONT_SIZE = 10


def draw_arm(
    ax: Axes,
    chain: Chain,
    theta: ArrayLike,
    color: str | None = None,
    alpha: float = 1.0,
    linewidth: float = 3.0,
    joints: bool = True,
    zorder: float = 5,
    **kwargs: Any,
) -> list[Artist]:
    """Draw the arm at configuration ``theta`` (radians): links as lines, joints as dots."""
    pts = chain.joint_positions(np.asarray(theta, dtype=float))
    color = color or COLORS["arm"]
    lw = max(linewidth, chain.thickness * 72) if chain.thickness else linewidth
    (line,) = ax.plot(pts[:, 0], pts[:, 1], "-", color=color, lw=lw, alpha=alpha,
                      solid_capstyle="round", zorder=zorder, **kwargs)
    artists: list[Artist] = [line]
    if joints:
        artists.append(ax.scatter(pts[1:-1, 0], pts[1:-1, 1], s=14, color=COLORS["joint"],
                                  alpha=alpha, zorder=zorder + 0.1))
        artists.append(ax.scatter(pts[-1:, 0], pts[-1:, 1], s=20, marker="o", facecolor="white",
                                  edgecolor=color, alpha=alpha, zorder=zorder + 0.2))
    return artists


def draw_scene(
    ax: Axes,
    scene: Scene,
    arm: bool = True,
    labels: bool = False,
    title: str | None = None,
    reach: bool = False,
) -> list[Artist]:
    """Draw ``B``, the obstacles, the goal and (optionally) the arm at ``R_0``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    scene : Scene
        The scene.
    arm : bool
        Draw the arm at its initial configuration and its base.
    labels : bool
        Write the obstacles' names (or indices) at their centroids.
    title : str, optional
        Axes title; default the scene's name.
    reach : bool
        Draw the circles the end-effector cannot leave: the arm's reach and,
        when one link is longer than the others together, its inner reach.

    Returns
    -------
    list of Artist
    """
    xmin, ymin, xmax, ymax = scene.bounds
    artists: list[Artist] = [
        ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, facecolor=COLORS["environment"],
                               edgecolor=COLORS["border"], lw=1.5, zorder=0))
    ]
    for i, verts in enumerate(scene.obstacles):
        artists.append(ax.add_patch(Polygon(verts, closed=True, facecolor=COLORS["obstacle"],
                                            edgecolor=COLORS["obstacle_edge"], lw=1, zorder=2)))
        if labels:
            c = verts.mean(axis=0)
            artists.append(ax.text(c[0], c[1], scene.obstacle_names[i] or str(i), ha="center",
                                   va="center", fontsize=7, color="white", zorder=3))
    goal = scene.goal
    if goal.polygon is not None:
        artists.append(ax.add_patch(Polygon(goal.polygon, closed=True, facecolor=COLORS["goal"],
                                            alpha=0.5, edgecolor=COLORS["goal"], zorder=3)))
    else:
        r = max(goal.radius, 0.01 * float(min(xmax - xmin, ymax - ymin)))
        artists.append(ax.add_patch(Circle(goal.center, r, facecolor=COLORS["goal"], alpha=0.6,
                                           edgecolor=COLORS["goal"], zorder=3)))
    artists.append(ax.scatter(*goal.center, marker="*", s=80, color=COLORS["goal"], zorder=4))
    if reach:
        for radius in (scene.chain.reach, scene.chain.inner_reach):
            if radius > 0:
                artists.append(ax.add_patch(Circle(scene.chain.base, radius, fill=False, ls=":",
                                                   color="0.4", zorder=1)))
    if arm:
        artists += draw_arm(ax, scene.chain, scene.initial)
        artists.append(ax.scatter(*scene.chain.base, marker="s", s=50, color=COLORS["base"], zorder=6))
    pad = 0.03 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")
    ax.set_title(scene.name if title is None else title, fontsize=10)
    return artists


def scene_figure(scene: Scene, labels: bool = True, size: float = 5.0) -> Figure:
    """A new figure showing ``scene``, with a caption of its description.

    Examples
    --------
    >>> import pfik
    >>> fig = scene_figure(pfik.load_scene("corridor"))
    >>> len(fig.axes)
    1
    """
    fig, ax = plt.subplots(figsize=(size, size))
    draw_scene(ax, scene, labels=labels)
    if scene.description:
        fig.text(0.5, 0.01, scene.description, ha="center", va="bottom", fontsize=8, wrap=True)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig
