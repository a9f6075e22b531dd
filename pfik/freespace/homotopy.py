"""Shortest paths of a given homotopy class: how taut a curve through the free space can be pulled.

A curve through the free space can be deformed without crossing an obstacle,
its ends held fixed; the shortest curve it can be pulled to is its *taut*
version (Hershberger and Snoeyink, "Computing minimum length paths of a given
homotopy class", 1994). The trapezoidal map gives it cheaply:

1. Walk the curve through the map and write down the walls it crosses, in
   order, with the direction of each crossing. Every wall ends on an obstacle
   or on ``B``'s border and every trapezoid is convex, so crossing a wall and
   crossing straight back cancel out, and what remains after all such pairs
   cancel (a free reduction, done with a stack) is the same for every curve
   of the class: the free space retracts onto the graph of trapezoids and
   walls.
2. The trapezoids along the reduced word form a sleeve; the shortest curve
   through it crosses each wall once, and the funnel algorithm (Lee and
   Preparata, 1984) finds it in one pass over the walls, the *portals*.

Why the planner cares (see :func:`pfik.plan`): the base of the arm is fixed
and its links never cross an obstacle, so while the end-effector moves along
a path ``p``, the arm, seen as a curve from the base to the end-effector,
stays in the class of "the arm at ``R_0``, then ``p``". Its length never
changes, so a path along which that class needs more length than the arm has
-- typically one that would wrap the arm round an obstacle -- cannot be
followed, whatever the IK does. The test is a necessary condition, exact for
thin links, and costs a few hundred microseconds per path.

Lengths are in scene units.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pfik.freespace._common import FreeSpaceError
from pfik.freespace.trapezoidal_map import TrapezoidalMap

__all__ = ["first_taut_over", "taut_lengths", "taut_path", "wall_crossings"]

FloatArray = NDArray[np.float64]
Point = tuple[float, float]
Crossing = tuple[int, int]  # (wall id, +1 crossing left to right or -1 right to left)


def _polyline(points: ArrayLike) -> FloatArray:
    try:
        pts = np.array(points, dtype=float)
    except (TypeError, ValueError):
        raise FreeSpaceError("polyline", f"expected an (m, 2) array of points, got {points!r}") from None
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 1 or not np.all(np.isfinite(pts)):
        raise FreeSpaceError("polyline", f"expected a finite (m, 2) array with m >= 1, got shape {pts.shape}")
    return pts


class _Walker:
    """Follows straight segments through the trapezoids of a map, recording the walls crossed."""

    def __init__(self, tmap: TrapezoidalMap) -> None:
        self.traps = tmap.trapezoids
        self.walls = tmap.walls

    def _through(self, t: int, side: int, y: float) -> int | None:
        """The wall on side ``side`` (+1 right, -1 left) of trapezoid ``t`` strictly containing ``y``."""
        trap = self.traps[t]
        ids = trap.walls
        for w in ids:
            wall = self.walls[w]
            if (wall.left if side > 0 else wall.right) == t and wall.y_low < y < wall.y_high:
                return w
        return None  # through a wall's end: the segment touches an obstacle

    def segment(self, t: int, p: FloatArray, q: FloatArray, out: list[Crossing]) -> int | None:
        """Walk from ``p`` (in trapezoid ``t``) to ``q``; the trapezoid of ``q``, or None if blocked."""
        dx = q[0] - p[0]
        qx, qy = float(q[0]), float(q[1])
        for _ in range(len(self.traps) + 1):
            trap = self.traps[t]
            if trap.contains_xy(qx, qy):
                return t
            if dx == 0.0:
                return None  # leaves through the top or bottom: into an obstacle
            side = 1 if dx > 0 else -1
            x = trap.right_x if side > 0 else trap.left_x
            if (q[0] - x) * side <= 0.0:
                return None  # q is within the trapezoid's x-range yet outside it
            y = p[1] + (x - p[0]) * (q[1] - p[1]) / dx
            w = self._through(t, side, y)
            if w is None:
                return None
            out.append((w, side))
            t = self.walls[w].right if side > 0 else self.walls[w].left
        return None  # pragma: no cover - a walk visits each trapezoid at most once


def _reduce(stack: list[Crossing], crossing: Crossing) -> None:
    # Crossing a wall and at once crossing it back cancels (trapezoids are convex).
    if stack and stack[-1][0] == crossing[0]:
        stack.pop()
    else:
        stack.append(crossing)


def wall_crossings(tmap: TrapezoidalMap, polyline: ArrayLike,
                   stops: Sequence[int] | None = None) -> list[list[Crossing]] | None:
    """The reduced sequence of walls a free polyline crosses, up to each of its ``stops``.

    Parameters
    ----------
    tmap : TrapezoidalMap
        The map of the free space.
    polyline : (m, 2) array_like
        Vertices of a curve whose straight pieces are free, scene units.
    stops : sequence of int, optional
        Vertex indices (increasing) at which to report the word so far;
        default the last vertex only.

    Returns
    -------
    list of list of (int, int) or None
        For each stop, the crossings ``(wall id, direction)`` (direction +1
        left to right, -1 right to left) with every crossing-and-return
        cancelled. ``None`` when the polyline is not free in the map (a vertex
        inside an obstacle, or a piece entering one or passing through a
        corner): then its class is not defined. Vertices on an obstacle's
        boundary are accepted.

    Examples
    --------
    >>> tmap = TrapezoidalMap((0, 0, 4, 3), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=0)
    >>> there_and_back = [(0.5, 0.5), (3.5, 0.5), (0.5, 0.6)]
    >>> wall_crossings(tmap, there_and_back)
    [[]]
    >>> len(wall_crossings(tmap, [(0.5, 0.5), (3.5, 0.5), (3.5, 2.5), (0.5, 2.5)])[0])
    4
    """
    pts = _polyline(polyline)
    marks = [len(pts) - 1] if stops is None else [int(s) for s in stops]
    if any(b <= a for a, b in itertools.pairwise(marks)) or (
            marks and not 0 <= marks[0] <= marks[-1] < len(pts)):
        raise FreeSpaceError("stops", f"expected increasing vertex indices in [0, {len(pts) - 1}], "
                             f"got {marks!r}")
    start = tmap.locate(tuple(pts[0]))
    if start is None:
        return None
    walker = _Walker(tmap)
    t: int | None = start.id
    stack: list[Crossing] = []
    words: list[list[Crossing]] = []
    k = 0
    for i in range(len(pts)):
        if i > 0:
            crossed: list[Crossing] = []
            t = walker.segment(t, pts[i - 1], pts[i], crossed)
            if t is None:
                return None
            for c in crossed:
                _reduce(stack, c)
        while k < len(marks) and marks[k] == i:
            words.append(list(stack))
            k += 1
    return words


def _cross(o: Point, a: Point, b: Point) -> float:
    """Twice the signed area of (o, a, b): > 0 when b is left of the ray o -> a."""
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _funnel(start: Point, goal: Point, portals: list[tuple[Point, Point]]) -> list[Point]:
    """Shortest path from ``start`` to ``goal`` through ``portals`` (left, right) in order.

    The "simple stupid funnel" form of the funnel algorithm: the apex and the
    two sides of the funnel advance portal by portal; when one side would
    cross the other, that side's point becomes a corner of the path and the
    new apex.
    """
    seq = [(start, start), *portals, (goal, goal)]
    apex = left = right = start
    i_left = i_right = 0
    out = [start]
    i = 1
    while i < len(seq):
        p_left, p_right = seq[i]
        if _cross(apex, right, p_right) >= 0.0:  # the right side tightens
            if apex == right or _cross(apex, left, p_right) < 0.0:
                right, i_right = p_right, i
            else:  # it crossed the left side: the left point is a corner
                out.append(left)
                apex = right = left
                i_right = i_left
                i = i_left + 1
                continue
        if _cross(apex, left, p_left) <= 0.0:  # the left side tightens
            if apex == left or _cross(apex, right, p_left) > 0.0:
                left, i_left = p_left, i
            else:
                out.append(right)
                apex = left = right
                i_left = i_right
                i = i_right + 1
                continue
        i += 1
    out.append(goal)
    return out


def _portals(tmap: TrapezoidalMap, word: list[Crossing]) -> list[tuple[Point, Point]]:
    portals = []
    for w, side in word:
        wall = tmap.walls[w]
        top, bottom = (wall.x, wall.y_high), (wall.x, wall.y_low)
        # Travelling right, the top end is on the traveller's left.
        portals.append((top, bottom) if side > 0 else (bottom, top))
    return portals


def _taut_points(tmap: TrapezoidalMap, polyline: ArrayLike,
                 stops: Sequence[int] | None) -> list[list[Point]] | None:
    """The taut curve from the polyline's start to each stop (default its end), as points."""
    pts = _polyline(polyline)
    words = wall_crossings(tmap, pts, stops)
    if words is None:
        return None
    ends = [len(pts) - 1] if stops is None else stops
    start = tuple(pts[0])
    return [_funnel(start, tuple(pts[end]), _portals(tmap, word))
            for word, end in zip(words, ends, strict=True)]


def taut_path(tmap: TrapezoidalMap, polyline: ArrayLike) -> FloatArray | None:
    """The shortest curve homotopic to a free polyline (same ends, pulled taut round the obstacles).

    Parameters
    ----------
    tmap : TrapezoidalMap
        The map of the free space.
    polyline : (m, 2) array_like
        A curve with free straight pieces, scene units.

    Returns
    -------
    (k, 2) ndarray or None
        Its taut version: the ends of ``polyline`` and the obstacle corners
        (or border corners) it wraps round. ``None`` when ``polyline`` is not
        free.

    Examples
    --------
    >>> tmap = TrapezoidalMap((0, 0, 4, 3), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=0)
    >>> loop = [(0.5, 1.5), (0.5, 0.5), (3.5, 0.5), (3.5, 2.5), (2.5, 2.5)]
    >>> taut_path(tmap, loop).tolist()          # under the box and up its right side
    [[0.5, 1.5], [1.0, 1.0], [2.0, 1.0], [2.5, 2.5]]
    """
    paths = _taut_points(tmap, polyline, None)
    return None if paths is None else np.array(paths[0], dtype=float)


def taut_lengths(tmap: TrapezoidalMap, polyline: ArrayLike, stops: Sequence[int]) -> FloatArray | None:
    """Length of the taut curve from the polyline's start to each of its ``stops``.

    ``taut_lengths(tmap, p, [k])[0]`` is the length of ``taut_path(tmap,
    p[:k + 1])``: the least length any curve needs that can be deformed into
    the polyline's first ``k`` pieces without crossing an obstacle.

    Parameters
    ----------
    tmap : TrapezoidalMap
        The map of the free space.
    polyline : (m, 2) array_like
        A curve with free straight pieces, scene units.
    stops : sequence of int
        Increasing vertex indices.

    Returns
    -------
    (len(stops),) ndarray or None
        Scene units; ``None`` when the polyline is not free.

    Examples
    --------
    >>> tmap = TrapezoidalMap((0, 0, 4, 3), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=0)
    >>> arm_then_path = [(0, 0.5), (1.5, 0.5), (3.0, 0.5), (3.0, 2.5), (1.5, 2.5)]
    >>> taut_lengths(tmap, arm_then_path, [2, 4]).round(3).tolist()   # round the box's right side
    [3.0, 3.769]
    """
    paths = _taut_points(tmap, polyline, stops)
    if paths is None:
        return None
    return np.array([_length(p) for p in paths])


def first_taut_over(tmap: TrapezoidalMap, polyline: ArrayLike, stops: Sequence[int],
                    limit: float) -> tuple[int, float] | None:
    """The first of ``stops`` whose taut length (:func:`taut_lengths`) exceeds ``limit``.

    The same answer as scanning ``taut_lengths(tmap, polyline, stops)``, for
    less work: the taut curve to a stop is no longer than the taut curve to
    an earlier stop followed by the polyline between the two (that
    concatenation is one of the curves of the class), so a stop within
    ``limit`` by this bound needs no taut curve of its own.

    Parameters
    ----------
    tmap : TrapezoidalMap
        The map of the free space.
    polyline : (m, 2) array_like
        A curve with free straight pieces, scene units.
    stops : sequence of int
        Increasing vertex indices.
    limit : float
        Scene units.

    Returns
    -------
    (int, float) or None
        The stop's position in ``stops`` and its taut length; ``None`` when
        no stop exceeds ``limit``, or when the polyline is not free (then
        there is no class to measure).

    Examples
    --------
    >>> tmap = TrapezoidalMap((0, 0, 4, 3), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=0)
    >>> arm_then_path = [(0, 0.5), (1.5, 0.5), (3.0, 0.5), (3.0, 2.5), (1.5, 2.5)]
    >>> taut_lengths(tmap, arm_then_path, [2, 3, 4]).round(3).tolist()
    [3.0, 3.864, 3.769]
    >>> k, length = first_taut_over(tmap, arm_then_path, [2, 3, 4], 3.8)
    >>> k, round(length, 3)
    (1, 3.864)
    >>> print(first_taut_over(tmap, arm_then_path, [2, 3, 4], 4.0))
    None
    """
    pts = _polyline(polyline)
    ends = [int(k) for k in stops]
    words = wall_crossings(tmap, pts, ends)
    if words is None:
        return None
    piece = _piece_lengths(pts.tolist())
    start = tuple(pts[0])
    bound, last = math.inf, 0  # an upper bound on the taut length at vertex ``last``
    for i, (word, end) in enumerate(zip(words, ends, strict=True)):
        bound += sum(piece[last:end])
        last = end
        # (a margin far above rounding: the bound's sums are not the exact length's)
        if bound * (1.0 + 1e-12) <= limit:
            continue
        bound = _length(_funnel(start, tuple(pts[end]), _portals(tmap, word)))
        if bound > limit:
            return i, bound
    return None


def _piece_lengths(points: Sequence[Sequence[float]]) -> list[float]:
    """Lengths of a polyline's pieces, in Python floats (a few points: no numpy calls)."""
    return [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in itertools.pairwise(points)]


def _length(points: Sequence[Sequence[float]]) -> float:
    """Length of a polyline given as points."""
    return sum(_piece_lengths(points))
