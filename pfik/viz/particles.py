"""Drawing the particle filter: clouds of arm poses, weights, resampling, convergence.

For notebook 04 and for teaching. Every function takes a matplotlib ``Axes``
and returns the artists it added. A *cloud* is an ``(N, n)`` array of joint
angles (radians), e.g. ``ParticleFilterIK.particles`` or
``IterationRecord.particles``.

Examples
--------
>>> import matplotlib
>>> matplotlib.use("Agg")
>>> import matplotlib.pyplot as plt
>>> import pfik
>>> from pfik.ik import solve_ik
>>> arm = pfik.Chain([1.0, 0.8, 0.6])
>>> res = solve_ik(arm, (1.2, 0.9), rng=0, history=True, direct=False)  # the cloud, not stage 0
>>> fig, ax = plt.subplots()
>>> artists = draw_cloud(ax, arm, res.history[1].particles, res.history[1].weights)
>>> len(artists) > 0
True
"""

from __future__ import annotations

from collections.abc import Sequence

import matplotlib as mpl
import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from numpy.typing import ArrayLike

from pfik.chain import Chain
from pfik.ik.result import IterationRecord
from pfik.viz.scene import COLORS

__all__ = [
    "draw_cloud",
    "draw_convergence",
    "draw_copies",
    "draw_end_effectors",
    "draw_target",
    "draw_weights",
]

INFEASIBLE = "#d62728"
#: The span of the colormap a particle's weight is drawn in: weight 0 at the first
#: value, the heaviest particle at the second (the ends of viridis are too dark / too pale).
WEIGHT_COLOURS = (0.15, 0.9)


def _weight_scale(weights: ArrayLike | None, n: int) -> np.ndarray:
    """Weights scaled to [0, 1] by the largest (all ones without weights)."""
    if weights is None:
        return np.ones(n)
    w = np.asarray(weights, dtype=float)
    top = w.max() if w.size and w.max() > 0 else 1.0
    return w / top


def draw_cloud(
    ax: Axes,
    chain: Chain,
    particles: ArrayLike,
    weights: ArrayLike | None = None,
    feasible: ArrayLike | None = None,
    cmap: str = "viridis",
    linewidth: float = 1.2,
    alpha: tuple[float, float] = (0.15, 0.9),
    zorder: float = 4,
) -> list[Artist]:
    """Every particle drawn as an arm; heavier particles brighter and more opaque.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    chain : Chain
    particles : (N, n) array_like
        Joint angles, radians.
    weights : (N,) array_like, optional
        Colours and opacity follow the weight relative to the heaviest.
    feasible : (N,) array_like of bool, optional
        Infeasible particles (``fac() = 0``) are drawn dashed in red.
    cmap : str
        Colormap for the weights.
    linewidth : float
    alpha : (float, float)
        Opacity of the lightest and of the heaviest particle.
    zorder : float

    Returns
    -------
    list of Artist
    """
    theta = chain.check_configuration(np.atleast_2d(particles), "particles")
    joints = chain.joint_positions(theta)  # (N, n+1, 2)
    scale = _weight_scale(weights, len(theta))
    ok = np.ones(len(theta), bool) if feasible is None else np.asarray(feasible, bool)
    lightest, heaviest = WEIGHT_COLOURS
    colours = mpl.colormaps[cmap](lightest + (heaviest - lightest) * scale)
    colours[:, 3] = alpha[0] + (alpha[1] - alpha[0]) * scale
    order = np.argsort(scale)  # heavy particles on top
    artists: list[Artist] = []
    good = order[ok[order]]
    if good.size:
        artists.append(ax.add_collection(LineCollection(
            list(joints[good]), colors=colours[good], linewidths=linewidth, zorder=zorder)))
        artists.append(ax.scatter(joints[good, -1, 0], joints[good, -1, 1], s=6,
                                  color=colours[good], zorder=zorder + 0.1))
    bad = order[~ok[order]]
    if bad.size:
        artists.append(ax.add_collection(LineCollection(
            list(joints[bad]), colors=INFEASIBLE, linewidths=linewidth * 0.8, linestyles="--",
            alpha=0.5, zorder=zorder - 0.1)))
    artists.append(ax.scatter(*chain.base, marker="s", s=40, color=COLORS["base"],
                              zorder=zorder + 0.2))
    ax.set_aspect("equal")
    ax.autoscale_view()
    return artists


def draw_end_effectors(
    ax: Axes,
    chain: Chain,
    particles: ArrayLike,
    weights: ArrayLike | None = None,
    size: float = 60.0,
    color: str | None = None,
    zorder: float = 6,
    **kwargs: object,
) -> list[Artist]:
    """The end-effectors of a cloud, dot area proportional to the weight."""
    theta = chain.check_configuration(np.atleast_2d(particles), "particles")
    ee = chain.end_effector(theta)
    scale = _weight_scale(weights, len(theta))
    return [ax.scatter(ee[:, 0], ee[:, 1], s=4 + size * scale, color=color or COLORS["arm"],
                       edgecolor="white", linewidth=0.4, zorder=zorder, **kwargs)]


def draw_target(ax: Axes, target: ArrayLike, tolerance: float | None = None) -> list[Artist]:
    """The target as a green star, with the tolerance disc when given (scene units)."""
    t = np.asarray(target, dtype=float)
    artists: list[Artist] = [ax.scatter(*t, marker="*", s=140, color=COLORS["goal"],
                                        edgecolor="black", linewidth=0.5, zorder=8)]
    if tolerance:
        artists.append(ax.add_patch(mpl.patches.Circle(t, tolerance, fill=False,
                                                       color=COLORS["goal"], zorder=8)))
    return artists


def draw_weights(
    ax: Axes,
    weights: ArrayLike,
    feasible: ArrayLike | None = None,
    threshold: float | None = None,
) -> list[Artist]:
    """Bar chart of the normalised weights, infeasible particles marked in red.

    ``threshold`` (a fraction of ``N``, like ``ParticleFilterIK.ess_threshold``)
    adds the effective sample size and the resampling threshold to the title.
    """
    w = np.asarray(weights, dtype=float)
    n = w.size
    ok = np.ones(n, bool) if feasible is None else np.asarray(feasible, bool)
    colours = np.where(ok, COLORS["arm"], INFEASIBLE)
    bars = ax.bar(np.arange(n), w, color=colours, width=0.8)
    if (~ok).any():
        ax.scatter(np.flatnonzero(~ok), np.zeros((~ok).sum()), marker="x", color=INFEASIBLE,
                   zorder=3)
    ax.axhline(1.0 / n, color="0.5", ls=":", lw=1)
    ax.set_xlabel("particle")
    ax.set_ylabel("weight")
    total = w.sum()
    ess = 0.0 if total <= 0 else float(total**2 / np.dot(w, w))
    title = f"ESS = {ess:.1f} of {n}"
    if threshold is not None:
        title += f" (resample below {threshold * n:.1f})"
    ax.set_title(title, fontsize=9)
    return list(bars)


def draw_copies(ax: Axes, weights: ArrayLike, indexes: ArrayLike, label: str | None = None,
                offset: float = 0.0, width: float = 0.8, **kwargs: object) -> list[Artist]:
    """How many copies of each particle a resampling kept, against ``N * w``.

    Bars are the copies filterpy's scheme chose (``indexes``); the black ticks
    are the expected numbers ``N * w_i``.
    """
    w = np.asarray(weights, dtype=float)
    n = w.size
    counts = np.bincount(np.asarray(indexes, dtype=int), minlength=n)
    x = np.arange(n) + offset
    bars = ax.bar(x, counts, width=width, label=label, **kwargs)
    ticks = ax.scatter(np.arange(n), n * w / w.sum(), marker="_", s=120, color="black", zorder=4)
    ax.set_xlabel("particle")
    ax.set_ylabel("copies kept")
    return [*bars, ticks]


def draw_convergence(
    ax: Axes,
    histories: Sequence[Sequence[IterationRecord]] | Sequence[IterationRecord],
    labels: Sequence[str] | None = None,
    tolerance: float | None = None,
    **kwargs: object,
) -> list[Artist]:
    """Best error (scene units, log scale) against iteration, one line per history."""
    if histories and isinstance(histories[0], IterationRecord):
        histories = [histories]  # type: ignore[list-item]
    artists: list[Artist] = []
    for i, hist in enumerate(histories):
        errs = [max(rec.best_error, 1e-17) for rec in hist]  # type: ignore[union-attr]
        its = [rec.iteration for rec in hist]  # type: ignore[union-attr]
        label = labels[i] if labels is not None else None
        artists += ax.semilogy(its, errs, marker="o", ms=3, label=label, **kwargs)
    if tolerance:
        artists.append(ax.axhline(tolerance, color=COLORS["goal"], ls="--", lw=1))
    ax.set_xlabel("iteration")
    ax.set_ylabel("best error (scene units)")
    return artists
