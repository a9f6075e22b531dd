"""The optimal end-effector path of section 5.3 of the paper.

A roadmap path zigzags through the centres and wall midpoints of its
trapezoids. Section 5.3 straightens it: every intermediate vertex keeps its x
and slides vertically -- along its wall, or along the vertical through it
inside its trapezoid -- to minimise the total length

.. math::

    \\min_{y_1 \\dots y_{n-1}} \\sum_{i=0}^{n-1} \\sqrt{(x_{i+1} - x_i)^2 + (y_{i+1} - y_i)^2}
    \\quad \\text{s.t.} \\quad y_{i,\\min} < y_i < y_{i,\\max}.

Each term is a Euclidean norm of an affine function of ``y``, so the problem
is convex, with box bounds: any local minimum is the global one. The
shortest path hugs the obstacle corners, so at the optimum some vertices sit
at the end of their wall and the paper's *strict* bounds cannot hold. We
therefore shrink every interval by a clearance ``margin`` (scene units) and
solve the closed problem with L-BFGS-B (``scipy.optimize.minimize``) and the
analytic gradient

.. math::

    \\frac{\\partial L}{\\partial y_i} = \\frac{y_i - y_{i-1}}{\\ell_{i-1}} - \\frac{y_{i+1} - y_i}{\\ell_i},
    \\qquad \\ell_i = \\sqrt{\\Delta x_i^2 + \\Delta y_i^2}.

Every vertex stays on its wall (or inside its trapezoid) and every piece
joins two points of one convex trapezoid, so the optimal path is still free
by construction, and stays at least ``margin`` (measured vertically) from the
obstacle corners it passes.

One refinement of the paper: a trapezoid-centre vertex is dropped from the
path unless the path turns back there (both its neighbours on one side of the
trapezoid, round an obstacle's tip). Its neighbours -- walls of its
trapezoid, or the start or the goal -- lie in the same convex trapezoid, so
the straight piece between them is free and no longer than any way through
the centre; the paper's fixed x would force a detour when the start lies
between its trapezoid's centre and the first wall. The result is then the
shortest path through the same walls: in a corridor crossed in one direction
it is exactly the taut string that the funnel algorithm computes (the tests
check this). Where the path does turn back, the turning vertex keeps its
centre's x, as in the paper, so there the result can be longer than the
shortest path round the obstacle (:func:`pfik.freespace.shortest_path`).
"""

from __future__ import annotations

import contextlib
import itertools
from collections.abc import Iterator
from functools import lru_cache
from typing import Any

import numpy as np
from scipy.optimize import minimize

from pfik.freespace._common import FreeSpaceError
from pfik.freespace.roadmap import FreePath, polyline_length
from pfik.freespace.trapezoidal_map import TrapezoidalMap

__all__ = ["optimal_path", "path_bounds"]

# The rough first solve: L-BFGS-B's gtol and ftol, and how close to a bound
# (relative to the scene's size) a vertex must be to count as resting on it.
_COARSE = (1e-6, 1e-9, 1e-6)


@lru_cache(maxsize=1)
def _blas_controller() -> Any:
    try:
        from threadpoolctl import ThreadpoolController
    except ImportError:  # pragma: no cover - threadpoolctl is a dependency
        return None
    return ThreadpoolController()


@contextlib.contextmanager
def _one_blas_thread() -> Iterator[None]:
    """Run the block with BLAS on one thread.

    L-BFGS-B does many tiny BLAS calls; with OpenBLAS's thread pool they run
    no faster but keep other cores spinning (measured here: twice the CPU
    time and 3-8 times the wall time on a busy 2-core machine).
    """
    ctl = _blas_controller()
    if ctl is None:  # pragma: no cover
        yield
        return
    with ctl.limit(limits=1, user_api="blas"):
        yield


def _polish(x: np.ndarray, y: np.ndarray, lo: np.ndarray, hi: np.ndarray,
            slides: np.ndarray, near: float) -> np.ndarray:
    """Make the taut path exactly straight between its bends.

    L-BFGS-B leaves the vertices within about 1e-6 of the optimum (the length
    is flat there). At the optimum the path is straight between consecutive
    *bends* -- vertices held at a bound, the ends, and centres where it turns
    back -- so snapping the near-bound walls to their bounds and putting the
    other walls on the straight lines between bends gives the vertices to
    rounding error. The polished path is kept only if it is feasible and no
    longer.
    """
    if not slides.any():
        return y
    scale = float(np.abs(y).max() + np.abs(x).max()) + 1.0
    near *= scale
    at_lo = slides & (y - lo <= near)
    at_hi = slides & (hi - y <= near) & ~at_lo
    bend = ~slides | at_lo | at_hi
    z = y.copy()
    z[at_lo], z[at_hi] = lo[at_lo], hi[at_hi]
    anchors = np.flatnonzero(bend)
    for a, b in itertools.pairwise(anchors):
        if b > a + 1:  # walls strictly between two bends: x is monotone there
            u = (x[a + 1:b] - x[a]) / (x[b] - x[a])
            z[a + 1:b] = z[a] + u * (z[b] - z[a])
    if np.any(z < lo - 1e-12 * scale) or np.any(z > hi + 1e-12 * scale):
        return y
    z = np.clip(z, lo, hi)
    return z if polyline_length(np.column_stack([x, z])) <= polyline_length(np.column_stack([x, y])) else y


def _gradient(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Gradient of the polyline's length with respect to its heights."""
    d = np.diff(np.column_stack([x, y]), axis=0)
    ell = np.hypot(d[:, 0], d[:, 1])
    s = np.divide(d[:, 1], ell, out=np.zeros_like(ell), where=ell > 0)
    g = np.zeros_like(y)
    g[:-1] -= s
    g[1:] += s
    return g


def _kkt_violation(x: np.ndarray, y: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
    """How far (x, y) is from optimal: the largest projected gradient component.

    The problem is convex, so a zero projected gradient (no feasible vertical
    move shortens the path, to first order) proves the optimum.
    """
    g = _gradient(x, y)
    free = lo < hi
    g = np.where(free & (y <= lo), np.minimum(g, 0.0), g)  # at a lower bound only g < 0 counts
    g = np.where(free & (y >= hi), np.maximum(g, 0.0), g)
    return float(np.abs(g[free]).max()) if free.any() else 0.0


def _solve(x: np.ndarray, y0: np.ndarray, lo: np.ndarray, hi: np.ndarray, gtol: float,
           ftol: float, max_iterations: int) -> np.ndarray:
    """Minimise the length of the polyline (x, y) over the y with lo < hi (L-BFGS-B)."""
    free = np.flatnonzero(lo < hi)
    y = np.clip(y0, lo, hi)
    if not free.size:
        return y
    dx2 = np.diff(x) ** 2
    scale = float(np.abs(x).max() + np.abs(y).max()) + 1.0
    # A vanishing piece (two vertices on one vertical) has no gradient; this
    # tiny floor keeps the objective smooth there and changes the length by
    # at most ~1e-12 scene units per piece.
    floor = (1e-12 * scale) ** 2
    work = y.copy()

    def length_and_gradient(yv: np.ndarray) -> tuple[float, np.ndarray]:
        work[free] = yv
        dy = np.diff(work)
        ell = np.sqrt(dx2 + dy * dy + floor)
        s = dy / ell
        grad = np.zeros_like(work)
        grad[:-1] -= s
        grad[1:] += s
        return float(ell.sum()), grad[free]

    res = minimize(
        length_and_gradient, y[free], jac=True, method="L-BFGS-B",
        bounds=list(zip(lo[free], hi[free])),
        options={"maxiter": int(max_iterations), "ftol": ftol, "gtol": gtol, "maxcor": 10},
    )
    y[free] = np.clip(res.x, lo[free], hi[free])
    return y


def path_bounds(path: FreePath, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper y of every vertex after shrinking its interval by ``margin``.

    An interval shorter than ``2 * margin`` shrinks to its midpoint (the vertex
    is then fixed there). The start and goal are always fixed.
    """
    lim = np.asarray(path.y_limits, dtype=float)
    lo, hi = lim[:, 0] + margin, lim[:, 1] - margin
    narrow = lo > hi
    mid = 0.5 * (lim[:, 0] + lim[:, 1])
    lo[narrow] = hi[narrow] = mid[narrow]
    y = path.points[:, 1]
    lo[0] = hi[0] = y[0]
    lo[-1] = hi[-1] = y[-1]
    return lo, hi


def optimal_path(tmap: TrapezoidalMap, path: FreePath, margin: float = 0.01,
                 tol: float = 1e-9, max_iterations: int = 10_000) -> FreePath:
    """The shortest path with the same vertices' x, each sliding vertically (section 5.3).

    Parameters
    ----------
    tmap : TrapezoidalMap
        The map ``path`` was found on.
    path : FreePath
        A roadmap path (:meth:`pfik.freespace.Roadmap.paths`).
    margin : float
        Clearance (scene units, >= 0) kept between each vertex and the ends of
        its wall (or the bottom and top of its trapezoid), so the path passes
        obstacle corners at least this far away, measured vertically. ``0``
        gives the taut path, which touches the corners. Default 0.01.
    tol : float
        Optimality tolerance: the result's projected gradient (the first-order
        change of length per unit of vertical move, dimensionless) is at most
        ``tol`` -- since the problem is convex, that certifies the optimum.
        Default 1e-9.
    max_iterations : int
        Iteration limit of L-BFGS-B. Default 10,000.

    Returns
    -------
    FreePath
        The start, the goal, the walls and the centres where the path turns
        back, each at its x with an optimised height, and the new length.
        Other centres are dropped (see the module docstring); each piece
        still lies in one trapezoid. It is never longer than ``path`` and
        never shorter than the straight distance from start to goal.

    Raises
    ------
    FreeSpaceError
        For a negative or non-finite ``margin``, or a path whose trapezoids
        do not belong to ``tmap``.

    Examples
    --------
    >>> from pfik.freespace import Roadmap, TrapezoidalMap
    >>> tmap = TrapezoidalMap((0, 0, 4, 4), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=0)
    >>> path = Roadmap(tmap).paths((0.5, 1.5), (3.5, 1.5))[0]
    >>> path.points[2:5].tolist()                        # over the box, through its walls
    [[1.0, 3.0], [1.5, 3.0], [2.0, 3.0]]
    >>> opt = optimal_path(tmap, path, margin=0.0)       # taut over the corners (1, 2), (2, 2)
    >>> round(opt.length, 6), round(float(np.hypot(0.5, 0.5) + 1 + np.hypot(1.5, 0.5)), 6)
    (3.288246, 3.288246)
    """
    if not isinstance(path, FreePath):
        raise FreeSpaceError("path", f"expected a FreePath, got {type(path).__name__}")
    m = float(margin)
    if not np.isfinite(m) or m < 0:
        raise FreeSpaceError("margin", f"expected a finite clearance >= 0 (scene units), got {margin!r}")
    n_traps = len(tmap.trapezoids)
    if any(not (0 <= t < n_traps) for t in path.trapezoids):
        raise FreeSpaceError("path", f"its trapezoids {list(path.trapezoids)} are not all in the map "
                             f"(which has {n_traps})")
    pts = np.array(path.points, dtype=float)
    lo, hi = path_bounds(path, m)
    x = pts[:, 0]
    y = np.clip(pts[:, 1], lo, hi)
    # Centres are dropped unless the path turns back there, i.e. unless both
    # neighbours lie on one vertical line (see the module docstring).
    inner = np.arange(1, len(pts) - 1)
    kinds = np.array(path.kinds)
    dropped = inner[(kinds[inner] == "centre") & (x[inner - 1] != x[inner + 1])]
    keep = np.setdiff1d(np.arange(len(pts)), dropped)
    xk, lok, hik, slides = x[keep], lo[keep], hi[keep], kinds[keep] == "wall"
    with _one_blas_thread():
        # A rough solve finds which vertices rest on a bound; _polish then
        # makes the path exactly straight between them. If the result is not
        # optimal to `tol` (a bound was misjudged), solve again, tightly. The
        # start is the straight line between the ends, clipped to the bounds
        # (10 % fewer iterations than from the roadmap's midpoints).
        t = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(xk)))])
        t = t / t[-1] if t[-1] > 0 else t
        y = np.clip(y[0] + t * (y[-1] - y[0]), lok, hik)
        rough_g, rough_f, near = _COARSE
        y = _solve(xk, y, lok, hik, rough_g, rough_f, max_iterations)
        y = _polish(xk, y, lok, hik, slides, near)
        if _kkt_violation(xk, y, lok, hik) > tol:
            y = _solve(xk, y, lok, hik, tol, 1e-15, max_iterations)
            y = _polish(xk, y, lok, hik, slides, 1e-6)
    out = np.column_stack([xk, y])
    # piece keep[j] -> keep[j + 1] lies where piece keep[j] -> keep[j] + 1 did
    # (through a dropped centre, both of its pieces are in its trapezoid)
    traps = tuple(path.trapezoids[k] for k in keep[:-1])
    nodes = tuple(path.nodes[k] for k in keep) if len(path.nodes) == len(pts) else ()
    return FreePath(points=out, length=polyline_length(out), trapezoids=traps,
                    kinds=tuple(kinds[keep].tolist()), y_limits=np.asarray(path.y_limits)[keep],
                    nodes=nodes)
