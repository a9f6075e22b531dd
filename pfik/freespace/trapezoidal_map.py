"""The trapezoidal map of the free space ``B \\ S`` (section 5.1 of the paper).

The paper covers the free configuration space of the end-effector,
``C_free = B - (P_1 u ... u P_M)``, by trapezoids and builds its roadmap on
them. Here that map is the *vertical decomposition* of de Berg et al.
(*Computational Geometry*, ch. 6), built by randomized incremental
construction with a search structure for point location
(:mod:`pfik.freespace.decomposition`):

1. the obstacles are merged (shapely ``unary_union``) and clipped to ``B``;
   ``B`` minus their union is the free space, a (multi)polygon whose
   boundary rings are cut into segments (shapely nodes them, so segments
   meet only at endpoints);
2. the segments are inserted in random order (``rng``) into a trapezoidal
   decomposition of a box slightly larger than ``B``;
3. a trapezoid is *free* when the free space lies just above its bottom
   segment. Every boundary ring is oriented with the free side on its left,
   so this is one comparison per trapezoid, no point-in-polygon test;
4. free trapezoids of positive width are kept and numbered in a canonical
   order (by left x, then height), which does not depend on ``rng``: the map
   is unique, only the search structure is random. Two trapezoids are
   neighbours when they share a piece of vertical wall of positive length;
   the free *components* are the connected groups of that relation.

Obstacles are closed sets, as everywhere in pfik: a point on an obstacle's
boundary is not free. Pockets of free space shut in by obstacles are free
space too, in a component of their own.
"""

from __future__ import annotations

import contextlib
import gc
import math
from collections.abc import Iterator, Sequence
from functools import cached_property
from itertools import pairwise
from typing import Any, overload

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from shapely.geometry import MultiPolygon, Polygon, box
from shapely.geometry.polygon import orient as orient_polygon
from shapely.validation import explain_validity

from pfik._random import RNGLike, as_generator
from pfik.freespace._common import FreeSpaceError, as_point, orient
from pfik.freespace.decomposition import TrapezoidalDecomposition

__all__ = ["Trapezoid", "TrapezoidalMap", "Wall"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class Wall:
    """A piece of vertical wall shared by two free trapezoids.

    Attributes
    ----------
    id : int
        Index in :attr:`TrapezoidalMap.walls`.
    x : float
        Its x-coordinate, scene units.
    y_low, y_high : float
        Its lower and upper end (``y_low < y_high``). The ends touch obstacles
        or ``B``'s border; the open segment between them is free.
    left, right : int
        Ids of the trapezoids on its left and right.
    """

    __slots__ = ("id", "left", "right", "x", "y_high", "y_low")

    def __init__(self, id: int, x: float, y_low: float, y_high: float, left: int, right: int):
        self.id = id
        self.x = x
        self.y_low = y_low
        self.y_high = y_high
        self.left = left
        self.right = right

    @property
    def midpoint(self) -> FloatArray:
        """The middle of the wall, where the roadmap puts its node (section 5.2)."""
        return np.array([self.x, 0.5 * (self.y_low + self.y_high)])

    @property
    def length(self) -> float:
        return self.y_high - self.y_low

    def __repr__(self) -> str:
        return (f"Wall({self.id}, x={self.x:.6g}, y=[{self.y_low:.6g}, {self.y_high:.6g}], "
                f"left={self.left}, right={self.right})")


class Trapezoid:
    """One free trapezoid of a :class:`TrapezoidalMap` (a light view into the map).

    Its left and right sides are vertical (at :attr:`left_x` < :attr:`right_x`);
    its top and bottom lie on obstacle edges or on ``B``'s border. The
    interior of a trapezoid is free, and so is any straight segment between
    two points of its closure that avoid the obstacles (it is convex).
    """

    __slots__ = ("_map", "id")

    def __init__(self, tmap: TrapezoidalMap, id: int) -> None:
        self._map = tmap
        self.id = id

    @property
    def left_x(self) -> float:
        return float(self._map._lx[self.id])

    @property
    def right_x(self) -> float:
        return float(self._map._rx[self.id])

    @property
    def top(self) -> FloatArray:
        """(2, 2) endpoints of the segment bounding it from above (may extend past it)."""
        return self._map._top[self.id].copy()

    @property
    def bottom(self) -> FloatArray:
        """(2, 2) endpoints of the segment bounding it from below (may extend past it)."""
        return self._map._bottom[self.id].copy()

    @property
    def corners(self) -> FloatArray:
        """(4, 2) corners: bottom-left, bottom-right, top-right, top-left.

        Two corners coincide when the trapezoid is a triangle.
        """
        return self._map._corners[self.id].copy()

    @property
    def polygon(self) -> Polygon:
        """The trapezoid as a shapely polygon."""
        return Polygon(self._map._corners[self.id])

    @property
    def centre(self) -> FloatArray:
        """Its centre: the middle of the vertical segment halfway between its sides."""
        return self._map._centre[self.id].copy()

    @property
    def area(self) -> float:
        c = self._map._corners[self.id]
        return float(0.5 * (c[1, 0] - c[0, 0]) * ((c[3, 1] - c[0, 1]) + (c[2, 1] - c[1, 1])))

    @property
    def left_neighbours(self) -> tuple[int, ...]:
        """Ids of the trapezoids across its left wall, bottom to top."""
        walls = self._map.walls
        return tuple(walls[w].left for w in self._map._left_walls[self.id])

    @property
    def right_neighbours(self) -> tuple[int, ...]:
        """Ids of the trapezoids across its right wall, bottom to top."""
        walls = self._map.walls
        return tuple(walls[w].right for w in self._map._right_walls[self.id])

    @property
    def neighbours(self) -> tuple[int, ...]:
        """Left neighbours, then right neighbours."""
        return self.left_neighbours + self.right_neighbours

    @property
    def walls(self) -> tuple[int, ...]:
        """Ids of its walls (left side bottom to top, then right side)."""
        return self._map._left_walls[self.id] + self._map._right_walls[self.id]

    @property
    def component(self) -> int:
        """Index of its connected component of free space (see :attr:`TrapezoidalMap.components`)."""
        return int(self._map._component[self.id])

    def y_limits(self, x: float) -> tuple[float, float]:
        """Lower and upper end of the trapezoid on the vertical line at ``x`` (within its sides)."""
        c = self._map._corners[self.id]
        x0, x1 = float(c[0, 0]), float(c[1, 0])
        if not (x0 <= x <= x1):
            raise FreeSpaceError("x", f"expected {x0!r} <= x <= {x1!r} (trapezoid {self.id}), got {x!r}")
        u = (x - x0) / (x1 - x0)
        lo = c[0, 1] + u * (c[1, 1] - c[0, 1]) if 0 < u < 1 else (c[0, 1] if u == 0 else c[1, 1])
        hi = c[3, 1] + u * (c[2, 1] - c[3, 1]) if 0 < u < 1 else (c[3, 1] if u == 0 else c[2, 1])
        return float(lo), float(hi)

    def contains(self, point: ArrayLike) -> bool:
        """Whether ``point`` lies in the closed trapezoid (exact test)."""
        x, y = (float(v) for v in as_point(point, "point"))
        return self.contains_xy(x, y)

    def contains_xy(self, x: float, y: float) -> bool:
        """:meth:`contains` for a point given as two floats (scene units), not validated.

        For inner loops that validated their points once (the walks of
        :mod:`pfik.freespace.homotopy`).
        """
        c = self._map._corners[self.id]
        if not (c[0, 0] <= x <= c[1, 0]):
            return False
        t, b = self._map._top[self.id], self._map._bottom[self.id]
        return (orient(*b[0], *b[1], x, y) >= 0.0) and (orient(*t[0], *t[1], x, y) <= 0.0)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Trapezoid):
            return NotImplemented
        return self._map is other._map and self.id == other.id

    def __hash__(self) -> int:
        return hash((id(self._map), self.id))

    def __repr__(self) -> str:
        return (f"Trapezoid({self.id}, x=[{self.left_x:.6g}, {self.right_x:.6g}], "
                f"component={self.component})")


def _as_obstacle_geometry(obstacles: Any) -> list[Polygon]:
    if isinstance(obstacles, (Polygon, MultiPolygon)):
        obstacles = [obstacles]
    try:
        items = list(obstacles)
    except TypeError:
        raise FreeSpaceError("obstacles", f"expected a sequence of (k, 2) vertex arrays, "
                             f"got {type(obstacles).__name__}") from None
    polys: list[Polygon] = []
    for i, ob in enumerate(items):
        name = f"obstacles[{i}]"
        if isinstance(ob, (Polygon, MultiPolygon)):
            poly = ob
        else:
            try:
                arr = np.array(ob, dtype=float)
            except (TypeError, ValueError):
                raise FreeSpaceError(name, f"expected a (k, 2) array of vertices, got {ob!r}") from None
            if arr.ndim != 2 or arr.shape[1] != 2:
                raise FreeSpaceError(name, f"expected a (k, 2) array of vertices, got shape {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise FreeSpaceError(name, f"expected finite vertices, got {arr.tolist()!r}")
            if len(arr) < 3:
                raise FreeSpaceError(name, f"a polygon needs at least 3 vertices, got {len(arr)}")
            poly = Polygon(arr)
        if not poly.is_valid:
            raise FreeSpaceError(name, f"expected a simple polygon, got an invalid one "
                                 f"({explain_validity(poly)})")
        if poly.area <= 0:
            raise FreeSpaceError(name, "expected a polygon of positive area, got zero area")
        polys.append(poly)
    return polys


@contextlib.contextmanager
def _gc_paused() -> Iterator[None]:
    """Pause Python's cyclic garbage collector for the block (then restore it).

    The construction allocates some 10^5 small objects and no reference
    cycles; full collections triggered by those allocations cost a quarter of
    the build time at 10,000 edges and grow with everything else alive in the
    process, for nothing to collect.
    """
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def _merge(polys: list[Polygon]) -> shapely.Geometry:
    """Union of the obstacles; only the groups that touch each other go through GEOS's union."""
    if not polys:
        return Polygon()
    tree = shapely.STRtree(polys)
    pairs = tree.query(polys, predicate="intersects")
    pairs = pairs[:, pairs[0] != pairs[1]]
    if pairs.size == 0:  # disjoint obstacles (common for generated scenes): nothing to merge
        return MultiPolygon(polys) if len(polys) > 1 else polys[0]
    return shapely.unary_union(polys)


def _boundary_segments(free: shapely.Geometry) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Edges of the free space's boundary rings, and whether free space lies left of each.

    Rings are oriented with the free side on the left (exterior
    counter-clockwise, holes clockwise), so every directed edge has the free
    space on its left.
    """
    parts = list(free.geoms) if isinstance(free, MultiPolygon) else (
        [free] if isinstance(free, Polygon) and not free.is_empty else [])
    chunks = []
    for part in parts:
        part = orient_polygon(part, sign=1.0)
        for ring in [part.exterior, *part.interiors]:
            xy = np.asarray(ring.coords, dtype=float)
            chunks.append(np.stack([xy[:-1], xy[1:]], axis=1))
    if not chunks:
        return np.zeros((0, 2, 2)), np.zeros(0, dtype=bool)
    seg = np.concatenate(chunks)
    seg = seg[np.any(seg[:, 0] != seg[:, 1], axis=1)]  # drop repeated vertices
    # Free space lies above a directed edge exactly when the edge runs
    # lexicographically forwards (left to right; upwards if vertical).
    (ax, ay), (bx, by) = seg[:, 0].T, seg[:, 1].T
    forward = (ax < bx) | ((ax == bx) & (ay < by))
    return seg, forward


def _number_points(seg: FloatArray) -> tuple[FloatArray, IntArray]:
    """The distinct endpoints of segments ``seg`` (k, 2, 2), and each segment's two point indices.

    Points are numbered in order of first appearance, each segment's
    lexicographically smaller endpoint first, and every segment's endpoints
    are put in that order: the numbering :meth:`TrapezoidalDecomposition.insert
    <pfik.freespace.TrapezoidalDecomposition.insert>` gives when the segments
    are inserted one by one.
    """
    (ax, ay), (bx, by) = seg[:, 0].T, seg[:, 1].T
    swap = (bx < ax) | ((bx == ax) & (by < ay))
    ends = np.where(swap[:, None, None], seg[:, ::-1], seg).reshape(-1, 2) + 0.0  # -0.0 -> 0.0
    # Group equal points (a stable sort keeps each group's first appearance first).
    o = np.lexsort((ends[:, 1], ends[:, 0]))
    srt = ends[o]
    starts = np.ones(len(o), dtype=bool)
    starts[1:] = np.any(srt[1:] != srt[:-1], axis=1)
    group = np.empty(len(o), dtype=np.int64)
    group[o] = np.cumsum(starts) - 1
    first = o[starts]  # first appearance of every group
    rank = np.empty(len(first), dtype=np.int64)
    rank[np.argsort(first)] = np.arange(len(first))
    return ends[np.sort(first)], rank[group].reshape(-1, 2)


def _heights(seg: FloatArray, x: FloatArray) -> FloatArray:
    """Heights of non-vertical segments ``seg`` (m, 2, 2) at ``x`` (m,), exact at endpoints."""
    (x0, y0), (x1, y1) = seg[:, 0].T, seg[:, 1].T
    with np.errstate(invalid="ignore", divide="ignore"):
        y = y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    return np.where(x == x0, y0, np.where(x == x1, y1, y))


class TrapezoidalMap:
    """The trapezoidal map of the free space ``B \\ S`` with point location.

    Parameters
    ----------
    bounds : (4,) array_like
        The environment ``B = (xmin, ymin, xmax, ymax)``, scene units.
    obstacles : sequence of (k, 2) array_like or shapely polygons
        The obstacle polygons ``S`` (vertices in either orientation). They may
        overlap, touch each other or ``B``'s border, and reach outside ``B``:
        they are merged and clipped to ``B`` first.
    rng : int, numpy.random.Generator or None
        Seed for the random insertion order (the map itself does not depend
        on it; the search structure and the build time do).

    Attributes
    ----------
    bounds : (4,) ndarray
    free_space : shapely geometry
        ``B`` minus the obstacles (a Polygon or MultiPolygon; empty when the
        obstacles cover ``B``).
    obstacle_region : shapely geometry
        The union of the obstacles, clipped to ``B``.
    segments : (n, 2, 2) ndarray
        The ``n`` boundary segments of the free space that were inserted.
    trapezoids : list of Trapezoid
        The free trapezoids, ``trapezoids[i].id == i``.
    walls : list of Wall
        The vertical walls between free trapezoids.
    components : list of tuple of int
        The connected components of the free space, as trapezoid ids; numbered
        in order of their smallest trapezoid id.
    decomposition : TrapezoidalDecomposition
        The underlying map of all segments (with its search structure),
        including the trapezoids inside obstacles and the zero-width ones.

    Raises
    ------
    FreeSpaceError
        For malformed bounds or obstacles; the message names the argument.

    Notes
    -----
    Boundary rule of :meth:`locate`: a point on an obstacle's boundary is
    inside the obstacle (obstacles are closed). Any other point of ``B``,
    including its border, is free; it is given the trapezoid that contains the
    points just to its right and above it, ``(x + d, y + d**2)`` for a tiny
    ``d > 0`` (just to its left on ``B``'s right edge, just below it on
    ``B``'s top edge). That trapezoid's closure contains the point, and the
    choice is the same however the map was built.

    Examples
    --------
    >>> tmap = TrapezoidalMap((0, 0, 4, 3), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=0)
    >>> len(tmap.trapezoids), len(tmap.components)
    (4, 1)
    >>> tmap.locate((1.5, 0.5)).id, tmap.locate((1.5, 1.5))
    (1, None)
    >>> tmap.locate([[0.5, 0.5], [1.5, 1.5]]).tolist()
    [0, -1]
    >>> tmap.connected((0.5, 0.5), (3.5, 2.5))
    True
    """

    def __init__(self, bounds: ArrayLike, obstacles: Sequence[ArrayLike] | Any,
                 rng: RNGLike = None) -> None:
        try:
            b = np.array(bounds, dtype=float)
        except (TypeError, ValueError):
            raise FreeSpaceError("bounds", f"expected (xmin, ymin, xmax, ymax), got {bounds!r}") from None
        if b.shape != (4,) or not np.all(np.isfinite(b)) or not (b[0] < b[2] and b[1] < b[3]):
            raise FreeSpaceError("bounds", "expected finite (xmin, ymin, xmax, ymax) with "
                                 f"xmin < xmax and ymin < ymax, got {b.tolist()!r}")
        gen = as_generator(rng)
        b.setflags(write=False)
        self.bounds: FloatArray = b
        self._box = tuple(float(v) for v in b)
        env = box(*b)
        polys = _as_obstacle_geometry(obstacles)
        union = _merge(polys)
        self.obstacle_region = union.intersection(env)
        # Kept (prepared) for points on B's border, which an obstacle outside
        # B may touch without leaving a vertex in the free space's boundary.
        self._union = self.obstacle_region
        shapely.prepare(self._union)
        self.free_space = env.difference(union)
        seg, forward = _boundary_segments(self.free_space)
        seg.setflags(write=False)
        self.segments: FloatArray = seg
        xmin, ymin, xmax, ymax = (float(v) for v in b)
        # Border edges (on B's border) separate free space from the outside,
        # not from an obstacle: points on them are free.
        on_border = (
            ((seg[:, 0, 0] == seg[:, 1, 0]) & ((seg[:, 0, 0] == xmin) | (seg[:, 0, 0] == xmax)))
            | ((seg[:, 0, 1] == seg[:, 1, 1]) & ((seg[:, 0, 1] == ymin) | (seg[:, 0, 1] == ymax)))
        )
        with _gc_paused():
            self._build(seg, forward, on_border, gen)

    def _build(self, seg: FloatArray, forward: NDArray[np.bool_], on_border: NDArray[np.bool_],
               gen: np.random.Generator) -> None:
        xmin, ymin, xmax, ymax = self._box
        pad = 0.25 * max(xmax - xmin, ymax - ymin)
        dec = TrapezoidalDecomposition((xmin - pad, ymin - pad, xmax + pad, ymax + pad))
        n = len(seg)
        order = gen.permutation(n)
        # Segment 2 + i is the i-th inserted (0 and 1 are the box's edges).
        above_free = np.zeros(n + 2, dtype=bool)
        border = np.zeros(n + 2, dtype=bool)
        above_free[2:] = forward[order]
        border[2:] = on_border[order]
        points, ends = _number_points(seg[order])
        dec.insert_all(points, ends)  # inside the padded box, distinct, not crossing
        self.decomposition = dec
        self._above_free = above_free
        self._border = border
        self._collect()
        self._connect()
        self._on_border_k = on_border

    # -- building -------------------------------------------------------------
    def _collect(self) -> None:
        """Keep the free trapezoids of positive width, in canonical order."""
        dec = self.decomposition
        pts = dec.points_array()
        seg_idx = dec.segments_array()
        table = dec.trapezoid_table()  # the trapezoids of the map
        raw, tl, tr, tt, tb = (table[k] for k in ("index", "left", "right", "top", "bottom"))
        keep = self._above_free[tb] & (tb >= 2) & (pts[tr, 0] > pts[tl, 0])
        raw, tl, tr, tt, tb = raw[keep], tl[keep], tr[keep], tt[keep], tb[keep]
        lp, rp = pts[tl], pts[tr]
        top, bot = pts[seg_idx[tt]], pts[seg_idx[tb]]
        arr = np.column_stack([
            lp[:, 0], _heights(bot, lp[:, 0]), rp[:, 0], _heights(bot, rp[:, 0]),
            _heights(top, rp[:, 0]), _heights(top, lp[:, 0]),
        ]).reshape(-1, 6)
        order = np.lexsort((arr[:, 5], arr[:, 1], arr[:, 0]))  # by left x, then height
        arr, raw, tt, tb = arr[order], raw[order], tt[order], tb[order]
        m = len(raw)
        corners = np.empty((m, 4, 2))
        corners[:, 0] = arr[:, 0:2]
        corners[:, 1] = arr[:, 2:4]
        corners[:, 2, 0], corners[:, 2, 1] = arr[:, 2], arr[:, 4]
        corners[:, 3, 0], corners[:, 3, 1] = arr[:, 0], arr[:, 5]
        self._corners = corners
        self._lx = corners[:, 0, 0].copy()
        self._rx = corners[:, 1, 0].copy()
        self._raw = raw
        self._raw_top = tt
        self._raw_bottom = tb
        self._top = pts[seg_idx[tt]]
        self._bottom = pts[seg_idx[tb]]
        self._centre = np.column_stack([0.5 * (self._lx + self._rx), corners[:, :, 1].mean(axis=1)])
        to_id = np.full(int(table["slots"]), -1, dtype=np.int64)
        to_id[raw] = np.arange(m)
        self._raw_to_id = to_id
        self.trapezoids: list[Trapezoid] = [Trapezoid(self, i) for i in range(m)]

    def _connect(self) -> None:
        """Walls between trapezoids whose sides overlap along a vertical line."""
        c = self._corners
        m = len(c)
        # A wall is a positive-length overlap of a trapezoid's right side
        # (x, y_low, y_high) with another's left side on the same vertical.
        # On one vertical the left sides are disjoint, so in the order of
        # (x, y_low, y_high) the left sides that overlap right side a form a
        # contiguous run: from the first with (x, y_high) > (x_a, y_low_a) to
        # the last with (x, y_low) < (x_a, y_high_a). Two binary searches per
        # right side find it. Coordinates are replaced by their ranks first,
        # so that a pair (x, y) sorts and compares exactly as one integer.
        rx, rlo, rhi = c[:, 1, 0], c[:, 1, 1], c[:, 2, 1]
        lx, llo, lhi = c[:, 0, 0], c[:, 0, 1], c[:, 3, 1]
        _, xrank = np.unique(np.concatenate([rx, lx]), return_inverse=True)
        ys, yrank = np.unique(np.concatenate([rlo, rhi, llo, lhi]), return_inverse=True)
        xrank, yrank = xrank.reshape(2, m), yrank.reshape(4, m)
        span = len(ys) + 1
        r_lo, r_hi = xrank[0] * span + yrank[0], xrank[0] * span + yrank[1]
        l_lo, l_hi = xrank[1] * span + yrank[2], xrank[1] * span + yrank[3]
        lorder = np.lexsort((l_hi, l_lo))
        start = np.searchsorted(l_hi[lorder], r_lo, side="right")
        stop = np.searchsorted(l_lo[lorder], r_hi, side="left")
        count = np.maximum(stop - start, 0)
        a = np.repeat(np.arange(m), count)
        offset = np.arange(len(a)) - np.repeat(np.cumsum(count) - count, count)
        b = lorder[np.repeat(start, count) + offset]
        lo, hi = np.maximum(rlo[a], llo[b]), np.minimum(rhi[a], lhi[b])
        keep = hi > lo  # sides that only touch (or have no length) make no wall
        a, b, wx, lo, hi = a[keep], b[keep], rx[a[keep]], lo[keep], hi[keep]
        order = np.lexsort((lo, wx))  # walls by x, then bottom to top
        a, b, wx, lo, hi = a[order], b[order], wx[order], lo[order], hi[order]
        self.walls: list[Wall] = list(map(
            Wall, range(len(a)), wx.tolist(), lo.tolist(), hi.tolist(), a.tolist(), b.tolist()))
        # Walls of every trapezoid, bottom to top, as index ranges of a stable
        # sort by trapezoid (see _left_walls and _right_walls).
        self._wall_index = {
            side: (np.argsort(t, kind="stable"), np.searchsorted(np.sort(t), np.arange(m + 1)))
            for side, t in (("left", b), ("right", a))
        }
        if len(a):
            adj = coo_matrix((np.ones(len(a)), (a, b)), shape=(m, m))
            _, labels = connected_components(adj, directed=False)
        else:
            labels = np.arange(m)
        # Relabel by smallest member so the numbering is canonical.
        _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
        rank = np.empty(len(first), dtype=np.int64)
        rank[np.argsort(first)] = np.arange(len(first))
        comp = rank[inverse].astype(np.int64)
        self._component = comp
        order = np.argsort(comp, kind="stable")
        cuts = np.flatnonzero(np.diff(comp[order])) + 1
        self.components: list[tuple[int, ...]] = [
            tuple(g) for g in np.split(order, cuts) if len(g)] if m else []

    @cached_property
    def _left_walls(self) -> list[tuple[int, ...]]:
        """Ids of every trapezoid's walls on its left side, bottom to top."""
        return self._walls_by_trapezoid("left")

    @cached_property
    def _right_walls(self) -> list[tuple[int, ...]]:
        """Ids of every trapezoid's walls on its right side, bottom to top."""
        return self._walls_by_trapezoid("right")

    def _walls_by_trapezoid(self, side: str) -> list[tuple[int, ...]]:
        ids, ptr = self._wall_index[side]
        flat, ptr = ids.tolist(), ptr.tolist()
        return [tuple(flat[i:j]) for i, j in pairwise(ptr)]

    @cached_property
    def _features(self) -> dict[float, list[tuple[float, float]]]:
        """Obstacle vertices and vertical obstacle edges, by x (for boundary points)."""
        feats: dict[float, list[tuple[float, float]]] = {}
        for (a, b), is_border in zip(self.segments.tolist(), self._on_border_k.tolist()):
            if is_border:
                continue
            for x, y in (a, b):
                feats.setdefault(x, []).append((y, y))
            if a[0] == b[0]:
                feats[a[0]].append((min(a[1], b[1]), max(a[1], b[1])))
        return feats

    # -- queries --------------------------------------------------------------
    @cached_property
    def _scalar_tables(self) -> tuple[list[int], list[float], list[float], list[tuple], list[bool]]:
        """Plain-Python copies of the arrays the one-point query reads (numpy
        scalars are slow to index and compare one at a time)."""
        sides = [(lo, hi) for lo, hi in zip(self._lx.tolist(), self._rx.tolist())]
        bounding = [
            (int(ts), tuple(t.ravel().tolist()), int(bs), tuple(b.ravel().tolist()))
            for ts, t, bs, b in zip(self._raw_top, self._top, self._raw_bottom, self._bottom)
        ]
        return (self._raw_to_id.tolist(), sides, bounding, self._border.tolist())

    def _on_obstacle(self, i: int, x: float, y: float) -> bool:
        """Whether point (x, y) of the closure of free trapezoid ``i`` touches an obstacle."""
        _, sides, bounding, border = self._scalar_tables
        lo, hi = sides[i]
        if x == lo or x == hi:
            for ylo, yhi in self._features.get(x, ()):
                if ylo <= y <= yhi:
                    return True
        ts, t, bs, b = bounding[i]
        if not border[ts] and orient(t[0], t[1], t[2], t[3], x, y) == 0.0:
            return True
        return not border[bs] and orient(b[0], b[1], b[2], b[3], x, y) == 0.0

    def _locate_one(self, x: float, y: float) -> int:
        xmin, ymin, xmax, ymax = self._box
        if not (xmin <= x <= xmax and ymin <= y <= ymax):
            return -1
        t = self.decomposition.locate_index(x, y, -1 if x == xmax else 1, -1 if y == ymax else 1)
        i = self._scalar_tables[0][t]
        if i < 0 or self._on_obstacle(i, x, y):
            return -1
        if (x == xmin or x == xmax or y == ymin or y == ymax) and self._union.intersects(
                shapely.Point(x, y)):
            return -1
        return i

    def _locate_many(self, pts: FloatArray) -> IntArray:
        xs, ys = pts[:, 0].copy(), pts[:, 1].copy()
        xmin, ymin, xmax, ymax = self.bounds
        inside = (xs >= xmin) & (xs <= xmax) & (ys >= ymin) & (ys <= ymax)
        out = np.full(len(pts), -1, dtype=np.int64)
        idx = np.flatnonzero(inside)
        if not idx.size:
            return out
        x, y = xs[idx], ys[idx]
        sx = np.where(x == xmax, -1, 1).astype(np.int64)
        sy = np.where(y == ymax, -1, 1).astype(np.int64)
        ids = self._raw_to_id[self.decomposition.locate_many(x, y, sx, sy)]
        # Points on an obstacle's boundary: exact check of the few candidates
        # (on a side of their trapezoid, or on/near its top or bottom line).
        ok = ids >= 0
        k = idx[ok]
        kid = ids[ok]
        check = ((xs[k] == self._lx[kid]) | (xs[k] == self._rx[kid])
                 | (ys[k] == ymin) | (ys[k] == ymax))
        for seg in (self._top[kid], self._bottom[kid]):
            det = ((seg[:, 1, 0] - seg[:, 0, 0]) * (ys[k] - seg[:, 0, 1])
                   - (seg[:, 1, 1] - seg[:, 0, 1]) * (xs[k] - seg[:, 0, 0]))
            scale = np.abs(seg[:, 1] - seg[:, 0]).sum(axis=1) * (
                np.abs(xs[k] - seg[:, 0, 0]) + np.abs(ys[k] - seg[:, 0, 1]))
            check |= np.abs(det) <= 1e-15 * scale
        where_ok = np.flatnonzero(ok)
        for n in np.flatnonzero(check):
            x1, y1 = float(xs[k[n]]), float(ys[k[n]])
            if self._on_obstacle(int(kid[n]), x1, y1) or (
                    (x1 in (xmin, xmax) or y1 in (ymin, ymax))
                    and self._union.intersects(shapely.Point(x1, y1))):
                ids[where_ok[n]] = -1
        out[idx] = ids
        return out

    @overload
    def locate(self, points: tuple[float, float]) -> Trapezoid | None: ...
    @overload
    def locate(self, points: ArrayLike) -> Trapezoid | IntArray | None: ...

    def locate(self, points: ArrayLike) -> Trapezoid | IntArray | None:
        """The free trapezoid containing a point, or the trapezoid ids of many points.

        Parameters
        ----------
        points : (2,) or (m, 2) array_like
            One point, or ``m`` points, scene units.

        Returns
        -------
        Trapezoid or None, or (m,) int ndarray
            For one point, its trapezoid, or ``None`` when the point lies in an
            obstacle (boundary included) or outside ``B``. For an array, the
            trapezoid ids, ``-1`` where there is none.

        Notes
        -----
        The search structure answers in expected ``O(log n)`` steps. Points on
        walls and on ``B``'s border follow the rule in the class notes.
        """
        if isinstance(points, tuple) and len(points) == 2:
            x, y = points
            if isinstance(x, (float, int)) and isinstance(y, (float, int)) and (
                    math.isfinite(x) and math.isfinite(y)):
                i = self._locate_one(float(x), float(y))  # the fast path for one point
                return self.trapezoids[i] if i >= 0 else None
        arr = np.asarray(points, dtype=float)
        if arr.shape == (2,):
            if not np.all(np.isfinite(arr)):
                raise FreeSpaceError("points", f"expected finite coordinates, got {arr.tolist()!r}")
            i = self._locate_one(float(arr[0]), float(arr[1]))
            return self.trapezoids[i] if i >= 0 else None
        if arr.ndim != 2 or arr.shape[1] != 2:
            raise FreeSpaceError("points", f"expected a point (2,) or points (m, 2), got shape {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise FreeSpaceError("points", "expected finite coordinates, got NaN or infinity")
        if len(arr) <= 16:  # the vectorised walk only pays off for larger batches
            return np.array([self._locate_one(float(x), float(y)) for x, y in arr], dtype=np.int64)
        return self._locate_many(arr)

    def is_free(self, points: ArrayLike) -> bool | NDArray[np.bool_]:
        """Whether points lie in the free space (``B`` minus the closed obstacles).

        Examples
        --------
        >>> tmap = TrapezoidalMap((0, 0, 4, 3), [[(1, 1), (2, 1), (2, 2), (1, 2)]])
        >>> tmap.is_free((2.0, 1.5)), tmap.is_free((0.0, 0.0))   # obstacle edge, B's corner
        (False, True)
        """
        res = self.locate(points)
        if isinstance(res, np.ndarray):
            return res >= 0
        return res is not None

    def component_of(self, point: ArrayLike) -> int:
        """Index of the free component containing ``point``; ``-1`` when it is not free."""
        t = self.locate(as_point(point, "point"))
        return -1 if t is None else t.component

    def connected(self, p: ArrayLike, q: ArrayLike) -> bool:
        """Whether a free path joins ``p`` and ``q`` (both free and in one component).

        Examples
        --------
        >>> ring = [[(1, 1), (3, 1), (3, 1.2), (1, 1.2)], [(1, 2.8), (3, 2.8), (3, 3), (1, 3)],
        ...         [(1, 1), (1.2, 1), (1.2, 3), (1, 3)], [(2.8, 1), (3, 1), (3, 3), (2.8, 3)]]
        >>> tmap = TrapezoidalMap((0, 0, 4, 4), ring)
        >>> tmap.connected((0.5, 0.5), (2, 2)), len(tmap.components)
        (False, 2)
        """
        a = self.component_of(as_point(p, "p"))
        b = self.component_of(as_point(q, "q"))
        return a >= 0 and a == b

    # -- conveniences ---------------------------------------------------------
    @property
    def corners(self) -> FloatArray:
        """(N, 4, 2) corners of all free trapezoids (see :attr:`Trapezoid.corners`)."""
        return self._corners.copy()

    @property
    def centres(self) -> FloatArray:
        """(N, 2) centres of all free trapezoids."""
        return self._centre.copy()

    @property
    def component_labels(self) -> IntArray:
        """(N,) component index of every free trapezoid."""
        return self._component.copy()

    @cached_property
    def area(self) -> float:
        """Total area of the free trapezoids (equals the free space's area)."""
        c = self._corners
        return float(np.sum(0.5 * (c[:, 1, 0] - c[:, 0, 0])
                            * ((c[:, 3, 1] - c[:, 0, 1]) + (c[:, 2, 1] - c[:, 1, 1]))))

    @property
    def n_segments(self) -> int:
        return len(self.segments)

    def __len__(self) -> int:
        return len(self.trapezoids)

    def __iter__(self) -> Iterator[Trapezoid]:
        return iter(self.trapezoids)

    def __repr__(self) -> str:
        return (f"TrapezoidalMap(bounds={self.bounds.tolist()}, {self.n_segments} segments, "
                f"{len(self.trapezoids)} free trapezoids, {len(self.components)} components)")
