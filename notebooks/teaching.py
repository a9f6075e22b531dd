"""Helpers the teaching notebooks share: a projector style, one legend, sliders with a static fallback.

* :func:`projector_style` -- matplotlib settings whose text stays readable
  when a notebook is projected (10 pt and more);
* :func:`readable` -- raise every text of a figure to at least 10 pt,
  including labels a drawing function wrote smaller;
* :func:`legend_handles` -- the legend entries of the scene's parts, in the
  colours of :data:`pfik.viz.scene.COLORS` (and, for the particle filter, of
  :func:`pfik.viz.particles.draw_cloud`: end-effectors coloured by weight,
  infeasible ones in red), so every figure names the base, the joints, the
  goal, the obstacles and the particles the same way;
* :func:`draw_base` -- the base, in the same style, where no scene is drawn;
* :func:`sliders` -- ipywidgets sliders for a drawing function in Jupyter,
  and the figures of a few chosen settings (or of the defaults) where there
  is no live front end (the executed copies the docs render;
  ``docs/execute_notebooks.py`` sets ``PFIK_STATIC_WIDGETS=1``).
"""

from __future__ import annotations

import inspect
import os
from collections.abc import Callable
from typing import Any

import matplotlib as mpl
import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from pfik.viz.particles import INFEASIBLE, WEIGHT_COLOURS
from pfik.viz.scene import COLORS

__all__ = ["WEIGHTS", "draw_base", "legend_handles", "projector_style", "readable", "show", "sliders"]

MIN_POINTS = 10.0

#: draw_cloud's colours of a particle's weight relative to the heaviest (viridis, over
#: pfik.viz.particles.WEIGHT_COLOURS): colour ``w / w.max()`` with it, vmin 0, vmax 1.
WEIGHTS = mpl.colors.ListedColormap(mpl.colormaps["viridis"](np.linspace(*WEIGHT_COLOURS, 256)), "weights")
_HEAVY = WEIGHTS(1.0)

_LEGEND = {
    "base": lambda: Line2D([], [], ls="", marker="s", ms=8, color=COLORS["base"], label="base $x_0$"),
    "arm": lambda: Line2D([], [], lw=3, color=COLORS["arm"], label="arm (links)"),
    "joints": lambda: Line2D([], [], ls="", marker="o", ms=5, color=COLORS["joint"], label="joints"),
    "goal": lambda: Line2D([], [], ls="", marker="*", ms=13, color=COLORS["goal"], label="goal $G$"),
    "obstacles": lambda: Patch(facecolor=COLORS["obstacle"], edgecolor=COLORS["obstacle_edge"],
                               label="obstacles $S$"),
    "start": lambda: Line2D([], [], lw=3, color="0.6", label="start pose $R_0$"),
    "target": lambda: Line2D([], [], ls="", marker="*", ms=13, color=COLORS["goal"], mec="black",
                             mew=0.5, label="target"),
    "particles": lambda: Line2D([], [], ls="", marker="o", ms=6, color=_HEAVY,
                                label="particles (end-effectors),\ncoloured by weight"),
    "unweighed": lambda: Line2D([], [], ls="", marker="o", ms=6, color="0.5",
                                label="particles, not weighed yet"),
    "infeasible": lambda: Line2D([], [], ls="--", lw=1.5, marker="x", ms=7, mew=2, color=INFEASIBLE,
                                 label="infeasible particle (fac = 0)"),
    "path": lambda: Line2D([], [], lw=2, ls="--", color=COLORS["path"], label="graph path"),
    "optimal": lambda: Line2D([], [], lw=2, color=COLORS["optimal"], label="optimal path"),
    "targets": lambda: Line2D([], [], ls="", marker="o", ms=4, color=COLORS["targets"],
                              label="intermediate targets"),
    "trace": lambda: Line2D([], [], lw=1.5, color=COLORS["trace"], label="path of the end-effector"),
}


def draw_base(ax: Any, chain: Any) -> Any:
    """The base of ``chain`` as :func:`pfik.viz.draw_scene` draws it (for figures without a scene)."""
    return ax.scatter(*chain.base, marker="s", s=50, color=COLORS["base"], zorder=6)


def projector_style() -> None:
    """Set matplotlib's text sizes for projection: nothing under 10 pt."""
    mpl.rcParams.update({
        "font.size": 11, "axes.titlesize": 12, "axes.labelsize": 11, "xtick.labelsize": 10,
        "ytick.labelsize": 10, "legend.fontsize": 10, "figure.titlesize": 13,
        "legend.framealpha": 0.9,
    })


def readable(fig: Any, minimum: float = MIN_POINTS) -> Any:
    """Raise every text of ``fig`` (titles, labels, ticks, annotations) to ``minimum`` points."""
    for text in fig.findobj(mpl.text.Text):
        if text.get_text() and text.get_fontsize() < minimum:
            text.set_fontsize(minimum)
    return fig


def legend_handles(*parts: str) -> list[Any]:
    """Legend entries for ``parts`` (default: base, joints, goal, obstacles) in pfik's colours."""
    parts = parts or ("base", "joints", "goal", "obstacles")
    unknown = [p for p in parts if p not in _LEGEND]
    if unknown:
        raise ValueError(f"parts: expected some of {sorted(_LEGEND)}, got {unknown}")
    return [_LEGEND[p]() for p in parts]


def sliders(draw: Callable[..., Any], static: list[dict[str, Any]] | None = None,
            **widgets: Any) -> None:
    """Call ``draw`` with sliders in Jupyter; a few fixed settings where there is no live front end.

    ``widgets`` maps the parameters of ``draw`` to ipywidgets controls. Where
    ``PFIK_STATIC_WIDGETS=1`` (the executed copies the docs render), ``draw``
    is called once for each setting of ``static`` -- a dict of the parameters
    to change from their defaults -- so the page shows what moving the slider
    does; without ``static``, once with the defaults.
    """
    if os.environ.get("PFIK_STATIC_WIDGETS") == "1":
        defaults = {k: v.default for k, v in inspect.signature(draw).parameters.items()
                    if v.default is not inspect.Parameter.empty}
        for setting in static or [{}]:
            unknown = sorted(set(setting) - set(defaults))
            if unknown:
                raise ValueError(f"static: {unknown} are not parameters of {draw.__name__} with defaults")
            draw(**{**defaults, **setting})
        return
    from ipywidgets import interact

    interact(draw, **widgets)


def show(fig: Any = None) -> None:
    """Show ``fig`` (default: the current figure) with every text at 10 pt or more."""
    import matplotlib.pyplot as plt

    readable(fig or plt.gcf())
    plt.show()
