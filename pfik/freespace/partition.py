"""Partitioning a path into intermediate targets (the second section 5.3 of the paper).

The particle filter moves the arm best in small steps, so the end-effector
path is cut into targets "separated by a set distance" that the filter
reaches one after another. Each straight piece of length ``L`` is split into
``ceil(L / spacing)`` equal parts; the path's own vertices are kept, so the
targets lie on the path (and, for a :class:`~pfik.freespace.FreePath`, each
stays in the trapezoid of its piece).

With ``open_factor > 1`` and a ``clearance`` (for the planner,
:func:`free_clearance`: each point's distance to the obstacles and the walls
of ``B``) the targets are thinned where the end-effector has room: from each
kept target the next is the farthest of the even targets whose distance from
it is at most ``spacing``, or at most the smallest clearance on the way,
whichever is larger, and never more than ``open_factor * spacing``. Near
obstacles the targets stay ``spacing`` apart; in the open, where the
filter's steps are easy, there are fewer stages to pay for (on the
hairpin of 6 links, :func:`pfik.passages.hairpin`, ``open_factor = 2``
needs 26 poses instead of 41, and about 0.07 s instead of 0.09 s). The
path's vertices are still kept. This is pfik's
addition, not the paper's, which spaces its targets evenly (``open_factor =
1``, the default).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from pfik.freespace._common import FreeSpaceError
from pfik.freespace.roadmap import FreePath

__all__ = ["MAX_TARGETS", "free_clearance", "partition"]

FloatArray = NDArray[np.float64]

#: Most targets one partition may produce. Each target is a stage of the
#: planner (about a millisecond of IK and a motion check), so this bounds a
#: plan's work and memory before anything is allocated: a ``spacing`` a
#: million times too small is an error naming it, not an exhausted machine.
MAX_TARGETS = 100_000


def free_clearance(free_space: shapely.Geometry) -> Callable[[FloatArray], FloatArray]:
    """The clearance of points ``(k, 2)`` in ``free_space``: their distance to its boundary.

    ``free_space`` is ``B`` minus the obstacles (for instance
    :attr:`TrapezoidalMap.free_space <pfik.freespace.TrapezoidalMap>`), so the
    clearance is the distance to the nearest obstacle or wall of ``B``, scene
    units; 0 for a point outside it or on its boundary.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> free_clearance(box(0, 0, 4, 2).difference(box(1, 0, 2, 1)))([(3.0, 1.0), (1.5, 1.5)]).tolist()
    [1.0, 0.5]
    """
    edge = free_space.boundary

    def clearance(points: FloatArray) -> FloatArray:
        pts = shapely.points(np.asarray(points, dtype=float).reshape(-1, 2))
        d = np.asarray(shapely.distance(pts, edge), dtype=float)
        return np.where(shapely.contains(free_space, pts), d, 0.0)

    return clearance


def partition(points: ArrayLike | FreePath, spacing: float, *, open_factor: float = 1.0,
              clearance: Callable[[FloatArray], FloatArray] | None = None) -> FloatArray:
    """Resample a polyline so that consecutive points are at most ``spacing`` apart.

    Parameters
    ----------
    points : (m, 2) array_like or FreePath
        The path's vertices from start to goal (``m >= 1``), scene units.
    spacing : float
        Largest distance between consecutive targets, scene units (> 0);
        with ``open_factor > 1``, the largest where the end-effector's
        clearance is at most ``spacing``.
    open_factor : float
        Where the clearance allows, targets up to ``open_factor * spacing``
        apart (>= 1; see the module docstring). 1: every piece split evenly,
        as in the paper.
    clearance : callable, optional
        ``clearance(points (k, 2)) -> (k,)`` distances to the nearest
        obstacle, scene units (:func:`free_clearance`); needed only when
        ``open_factor > 1``.

    Returns
    -------
    (k, 2) ndarray
        The targets: the first is the path's start and the last its goal,
        exactly; the path's vertices are among them (repeated vertices once);
        with ``open_factor = 1`` every piece of the path is split evenly,
        otherwise the targets are some of those.

    Raises
    ------
    FreeSpaceError
        For a bad ``points`` array, a ``spacing`` that is not a finite
        positive number, or one that would give more than
        :data:`MAX_TARGETS` targets; an ``open_factor`` below 1, or above 1
        without a ``clearance``, or a ``clearance`` that does not give one
        distance (not NaN) per point.

    Examples
    --------
    >>> partition([(0, 0), (1, 0), (1, 0.5)], 0.4).tolist()
    [[0.0, 0.0], [0.3333333333333333, 0.0], [0.6666666666666666, 0.0], [1.0, 0.0], [1.0, 0.25], [1.0, 0.5]]

    With room around it (a clearance of 1 everywhere), a straight path needs
    fewer targets:

    >>> partition([(0, 0), (1, 0)], 0.25, open_factor=2.0,
    ...           clearance=lambda p: np.ones(len(p))).tolist()
    [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]]
    """
    if isinstance(points, FreePath):
        points = points.points
    try:
        pts = np.array(points, dtype=float)
    except (TypeError, ValueError):
        raise FreeSpaceError("points", f"expected an (m, 2) array of points, got {points!r}") from None
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) == 0:
        raise FreeSpaceError("points", f"expected an (m, 2) array with m >= 1, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise FreeSpaceError("points", "expected finite coordinates, got NaN or infinity")
    try:
        h = float(spacing)
    except (TypeError, ValueError):
        raise FreeSpaceError("spacing", f"expected a distance > 0 (scene units), got {spacing!r}") from None
    if not (math.isfinite(h) and h > 0):
        raise FreeSpaceError("spacing", f"expected a finite distance > 0 (scene units), got {spacing!r}")
    try:
        grow = float(open_factor)
    except (TypeError, ValueError):
        raise FreeSpaceError("open_factor", f"expected a factor >= 1, got {open_factor!r}") from None
    if not (math.isfinite(grow) and grow >= 1.0):
        raise FreeSpaceError("open_factor", f"expected a finite factor >= 1, got {open_factor!r}")
    if grow > 1.0 and clearance is None:
        raise FreeSpaceError("clearance", "expected a clearance function with open_factor > 1, "
                             "got None")
    lengths = np.hypot(*np.diff(pts, axis=0).T)
    with np.errstate(over="ignore"):
        needed = float(np.ceil(lengths / h).sum())
    if needed > MAX_TARGETS:
        total = float(lengths.sum())
        raise FreeSpaceError(
            "spacing", f"spacing {h!r} would cut the path (length {total:.6g} scene units) into about "
            f"{needed:.3g} targets, more than the {MAX_TARGETS} a plan may have; use a spacing of at "
            f"least {total / MAX_TARGETS:.3g} scene units")
    out = [pts[:1]]
    ends = [0]  # where each piece ends in the stacked targets
    for a, b in itertools.pairwise(pts):
        d = float(np.hypot(*(b - a)))
        if d == 0.0:
            continue  # a repeated vertex
        n = max(1, math.ceil(d / h))
        while True:
            u = np.arange(1, n + 1)[:, None] / n
            piece = a + u * (b - a)
            piece[-1] = b  # the vertex itself, not a rounded copy
            steps = np.hypot(*np.diff(np.vstack([a, piece]), axis=0).T)
            if steps.max() <= h:  # rounding can push a step a hair over h
                break
            n += 1
        out.append(piece)
        ends.append(ends[-1] + len(piece))
    even = np.vstack(out)
    if grow == 1.0 or len(even) < 3:
        return even
    assert clearance is not None
    expected = f"expected one distance (scene units, not NaN) for each of the {len(even)} points"
    try:
        room = np.asarray(clearance(even), dtype=float)
    except (TypeError, ValueError):
        raise FreeSpaceError("clearance", f"{expected}, got values that are not numbers") from None
    if room.shape != (len(even),) or np.isnan(room).any():
        raise FreeSpaceError("clearance", f"{expected}, got shape {room.shape}"
                             + (" with NaN" if np.isnan(room).any() else ""))
    return even[_thinned(even, room, h, grow * h, ends)]


def _thinned(even: FloatArray, room: FloatArray, h: float, most: float,
             ends: list[int]) -> list[int]:
    """Which of the even targets to keep (see the module docstring); every piece end is kept."""
    piece_ends = set(ends)
    pts, c = even.tolist(), room.tolist()  # Python scalars: this is a loop
    keep, i, last = [0], 0, len(pts) - 1
    while i < last:
        j, low = i + 1, min(c[i], c[i + 1])
        while j < last and j not in piece_ends:
            nxt = min(low, c[j + 1])
            if math.dist(pts[i], pts[j + 1]) > max(h, min(most, nxt)):
                break
            j, low = j + 1, nxt
        keep.append(j)
        i = j
    return keep
