"""Figure 3 of the paper: run time and proximity against each planner parameter.

One column per parameter, in the paper's order (a) iterations per stage,
(b) particles, (c) tolerance, (d) sigma; one row per measure (run time, the
end-effector's mean deviation from the optimal path, and the share of runs
that reached the goal). Each scene is a line: the median over its runs, with
the interquartile range as a band.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from pfik.experiments.grid import PARAMETERS, SweepError
from pfik.experiments.summary import summarize

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

__all__ = ["FIGURE3_ORDER", "LABELS", "draw_panel", "figure3"]

#: The parameters of figure 3 (a)-(d), in the paper's order.
FIGURE3_ORDER = ("iterations", "particles", "tolerance", "sigma")

#: Axis labels of parameters and measures (units in brackets).
LABELS: dict[str, str] = {
    "iterations": "iterations per stage",
    "particles": "particles",
    "tolerance": "tolerance [scene units]",
    "sigma": "sigma [rad]",
    "spacing": "target spacing [scene units]",
    "epsilon": "epsilon [scene units]",
    "final_iterations": "iterations of the last stage",
    "time_total": "run time [s]",
    "time_ik": "IK time [s]",
    "wall_time": "wall time [s]",
    "deviation_mean": "mean deviation from\noptimal path [scene units]",
    "deviation_max": "largest deviation from\noptimal path [scene units]",
    "final_distance": "final distance to G [scene units]",
    "n_poses": "poses",
    "reached": "reached [%]",
}

_PALETTE = ("#1f4e9c", "#d1495b", "#2a9d4b", "#edae49", "#6a4c93", "#00798c", "#8c8c8c")
# Different markers, the first ones larger, so that scenes with equal values
# (100 % reached, say) stay visible on top of each other.
_MARKERS = (("o", 7), ("s", 5), ("^", 4), ("D", 3.5), ("v", 3.5), ("P", 3.5), ("X", 3.5))


def _log_scale(values: np.ndarray) -> bool:
    v = values[np.isfinite(values)]
    return bool(len(v) > 1 and np.all(v > 0) and v.max() / v.min() >= 100)


def draw_panel(
    ax: Axes,
    results: pd.DataFrame,
    parameter: str,
    metric: str = "time_total",
    *,
    baseline: Mapping[str, Any] | None = None,
    scenes: Sequence[str] | None = None,
    colors: Mapping[str, str] | None = None,
) -> Axes:
    """Draw ``metric`` against ``parameter`` on ``ax``: a median line and an IQR band per scene.

    For ``metric="reached"`` the line is the percentage of runs that reached
    the goal (no band). See :func:`pfik.experiments.summarize` for
    ``baseline`` and ``scenes``.
    """
    table = summarize(results, parameter, metric, baseline=baseline, scenes=scenes)
    names = list(dict.fromkeys(table["scene"]))
    colors = dict(colors or {})
    order = list(colors) if colors else names
    for name in names:
        i = order.index(name) if name in order else names.index(name)
        color = colors.get(name, _PALETTE[i % len(_PALETTE)])
        marker, size = _MARKERS[i % len(_MARKERS)]
        style = dict(color=color, marker=marker, ms=size, lw=1.5, mfc="white", mew=1.3, label=name)
        part = table[table["scene"] == name]
        x = part[parameter].to_numpy(dtype=float)
        if metric == "reached":
            ax.plot(x, 100 * part["mean"].to_numpy(), **style)
            continue
        ax.fill_between(x, part["q25"].to_numpy(), part["q75"].to_numpy(), color=color,
                        alpha=0.18, lw=0)
        ax.plot(x, part["median"].to_numpy(), **style)
    values = np.asarray(table[parameter], dtype=float)
    if _log_scale(values):
        ax.set_xscale("log")
    if metric == "reached":
        ax.set_ylim(-5, 105)
    ax.set_xlabel(LABELS.get(parameter, parameter))
    ax.set_ylabel(LABELS.get(metric, metric))
    ax.grid(True, alpha=0.3)
    return ax


def figure3(
    results: pd.DataFrame,
    parameters: Sequence[str] | None = None,
    *,
    metrics: Sequence[str] = ("time_total", "deviation_mean", "reached"),
    baseline: Mapping[str, Any] | None = None,
    scenes: Sequence[str] | None = None,
    title: str | None = None,
    figsize: tuple[float, float] | None = None,
) -> Figure:
    """Figure 3 of the paper from a sweep's results.

    Parameters
    ----------
    results : pandas.DataFrame
        Rows of :meth:`pfik.experiments.Sweep.run` or
        :func:`pfik.experiments.load_results`.
    parameters : sequence of str, optional
        The x axes, one column each. Default: those of :data:`FIGURE3_ORDER`
        that vary in ``results`` (then any other parameter that varies).
    metrics : sequence of str
        The y axes, one row each: run time (``time_total``, s), proximity
        (``deviation_mean``, scene units) and the share reached by default.
    baseline : mapping, optional
        For a one-at-a-time sweep (:attr:`pfik.experiments.Sweep.baseline`):
        each column shows only the runs with the other parameters at the
        baseline. Without it, the other parameters are pooled.
    scenes : sequence of str, optional
        The scenes to draw (default: all).
    title, figsize
        Figure title and size (inches).

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    SweepError
        When no parameter varies in ``results`` (there is nothing to plot
        against) or a requested parameter is unknown.

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"scene": ["a"] * 4, "particles": [5, 5, 10, 10],
    ...                    "time_total": [0.1, 0.2, 0.3, 0.4], "deviation_mean": [0.01] * 4,
    ...                    "reached": [True] * 4})
    >>> fig = figure3(df)
    >>> len(fig.axes), fig.axes[0].get_ylabel(), fig.axes[-1].get_ylabel()  # a row per measure
    (3, 'run time [s]', 'reached [%]')
    >>> fig.axes[-1].get_xlabel()  # the x axis is shared down the column
    'particles'

    """
    if parameters is None:
        varied = [p for p in PARAMETERS if p in results.columns and results[p].nunique() > 1]
        parameters = [p for p in FIGURE3_ORDER if p in varied] + \
            [p for p in varied if p not in FIGURE3_ORDER]
        if not parameters:
            raise SweepError("parameters", "no planner parameter varies in these results: "
                             "nothing to plot against")
    for p in parameters:
        if p not in PARAMETERS:
            raise SweepError("parameters", f"expected planner parameters ({', '.join(PARAMETERS)}), "
                             f"got {p!r}")
    ncol, nrow = len(parameters), len(metrics)
    size = figsize or (3.4 * ncol + 0.6, 2.5 * nrow + 0.9)
    fig, axes = plt.subplots(nrow, ncol, figsize=size, squeeze=False, sharex="col",
                             layout="constrained")
    names = list(dict.fromkeys(results["scene"])) if scenes is None else list(scenes)
    colors = {name: _PALETTE[i % len(_PALETTE)] for i, name in enumerate(names)}
    for j, p in enumerate(parameters):
        for i, m in enumerate(metrics):
            ax = axes[i, j]
            draw_panel(ax, results, p, m, baseline=baseline, scenes=names, colors=colors)
            if i < nrow - 1:
                ax.set_xlabel("")
            if j > 0:
                ax.set_ylabel("")
        axes[0, j].set_title(f"({chr(ord('a') + j)}) {LABELS.get(p, p).split(' [')[0]}",
                             loc="left", fontsize=10)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if len(labels) > 1:
        fig.legend(handles, labels, loc="outside upper right", ncols=len(labels), frameon=False)
    # One panel is narrow: break the default title so it is not cut off.
    sep = "\n" if fig.get_figwidth() < 8 else " "
    pooled = "" if baseline is not None else f"{sep}(other parameters pooled)"
    default = f"Effect of each parameter:{sep}median and interquartile range over runs{pooled}"
    fig.suptitle(title or default, fontsize=11, x=0.01, ha="left")
    return fig
