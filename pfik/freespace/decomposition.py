"""The trapezoidal map of a set of segments and its search structure (de Berg et al., ch. 6).

This is the general algorithm, before any notion of obstacles: a set of
non-crossing segments inside a bounding box ``R`` is inserted one at a time,
and after every insertion the box is cut into *trapezoids* by the vertical
extensions ("walls") drawn up and down from every segment endpoint until they
meet a segment. A directed acyclic graph (the *search structure*, or DAG)
records how trapezoids were split, so a point is located by walking from its
root to a leaf:

* an **x-node** holds an endpoint ``q`` and asks "is the point left or right
  of ``q``?";
* a **y-node** holds a segment ``s`` and asks "is the point above or below
  ``s``?";
* a **leaf** is a trapezoid of the current map.

Inserting the segments in random order gives expected ``O(n log n)`` time for
the whole construction, at most ``3n + 1`` trapezoids and expected
``O(log n)`` query time (de Berg, Cheong, van Kreveld and Overmars,
*Computational Geometry: Algorithms and Applications*, 3rd ed., theorem 6.3).
:class:`pfik.freespace.TrapezoidalMap` builds on this class for the free
space of section 5.1 of the paper.

Degenerate input
----------------
Segments may share endpoints, be vertical, and any number of endpoints may
share an x-coordinate. As in de Berg et al. section 6.3, points are compared
*lexicographically* (by x, then by y), which is the same as applying an
infinitesimal shear ``(x, y) -> (x + eps * y, y)``: no two distinct points
then share an x-coordinate and a vertical segment becomes a very steep one.
The input is never perturbed; only the comparisons change. The trapezoids of
the sheared map that lie between two points with the same real x-coordinate
have zero width in real coordinates; :meth:`TrapezoidalDecomposition.trapezoids`
reports them with ``left_x == right_x``.

Orientation tests are exact (a floating-point filter with a rational-arithmetic
fallback), so collinear and nearly collinear input is decided correctly.

Segments must not cross and no endpoint may lie in the interior of another
segment; :class:`SegmentCrossingError` is raised when an insertion meets such
a case (the free-space map first nodes its input with shapely, so this does
not happen there).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pfik.freespace._common import FreeSpaceError, orient

__all__ = ["RawTrapezoid", "SegmentCrossingError", "TrapezoidalDecomposition"]

FloatArray = NDArray[np.float64]

# Node kinds of the search structure.
LEAF, XNODE, YNODE = 0, 1, 2


class SegmentCrossingError(FreeSpaceError):
    """A segment crosses another one, or passes through another's endpoint."""


@dataclass(frozen=True)
class RawTrapezoid:
    """One trapezoid of a :class:`TrapezoidalDecomposition` (sheared model).

    Attributes
    ----------
    index : int
        Its index in the decomposition (stable while it exists).
    leftp, rightp : (2,) ndarray
        The endpoints defining its left and right walls.
    top, bottom : (2, 2) ndarray
        The segments bounding it from above and below (their endpoints, which
        may lie beyond the trapezoid). The box's own edges for the outermost.
    top_index, bottom_index : int
        Segment indices of ``top`` and ``bottom`` (``0`` and ``1`` are the
        box's bottom and top edges; inserted segments are numbered from 2).
    """

    index: int
    leftp: FloatArray
    rightp: FloatArray
    top: FloatArray
    bottom: FloatArray
    top_index: int
    bottom_index: int

    @property
    def left_x(self) -> float:
        return float(self.leftp[0])

    @property
    def right_x(self) -> float:
        return float(self.rightp[0])

    @property
    def corners(self) -> FloatArray:
        """(4, 2) corners in real coordinates: bottom-left, bottom-right, top-right, top-left.

        Two corners coincide where the top and bottom segments meet; all four x
        are equal for a zero-width trapezoid (see the module docstring).
        """
        return np.array([
            [self.leftp[0], y_on(self.bottom, self.leftp)],
            [self.rightp[0], y_on(self.bottom, self.rightp)],
            [self.rightp[0], y_on(self.top, self.rightp)],
            [self.leftp[0], y_on(self.top, self.leftp)],
        ])


def y_on(seg: FloatArray, wall: FloatArray) -> float:
    """Height where segment ``seg`` meets the (sheared) vertical wall through ``wall``.

    For a non-vertical segment this is its height at ``wall[0]``, exact at its
    endpoints; a vertical segment meets the sheared wall at the wall point's
    own height, clamped to the segment.
    """
    (x0, y0), (x1, y1) = seg
    x = wall[0]
    if x0 == x1:
        return float(min(max(wall[1], min(y0, y1)), max(y0, y1)))
    if x == x0:
        return float(y0)
    if x == x1:
        return float(y1)
    return float(y0 + (y1 - y0) * (x - x0) / (x1 - x0))


class TrapezoidalDecomposition:
    """Trapezoidal map of non-crossing segments in a box, built incrementally.

    Parameters
    ----------
    box : (4,) array_like
        The bounding rectangle ``R = (xmin, ymin, xmax, ymax)``, scene units.
        Every segment must lie strictly inside it.

    Attributes
    ----------
    box : (4,) ndarray
    n_segments : int
        Number of segments inserted so far.

    Notes
    -----
    Segments are inserted in the order :meth:`insert` is called; randomise the
    order yourself (as :class:`~pfik.freespace.TrapezoidalMap` does with its
    ``rng``) for the expected bounds to hold.

    Examples
    --------
    >>> d = TrapezoidalDecomposition((0, 0, 10, 10))
    >>> d.insert((2, 5), (8, 6))
    2
    >>> len(d.trapezoids())   # left of, above, below and right of the segment
    4
    >>> t = d.locate((5, 2))
    >>> t.bottom_index, t.top_index   # the box's bottom edge, the segment
    (0, 2)
    """

    def __init__(self, box: ArrayLike) -> None:
        b = np.array(box, dtype=float)
        if b.shape != (4,) or not np.all(np.isfinite(b)) or not (b[0] < b[2] and b[1] < b[3]):
            raise FreeSpaceError("box", f"expected finite (xmin, ymin, xmax, ymax) with "
                                 f"xmin < xmax and ymin < ymax, got {np.asarray(box).tolist()!r}")
        self.box = b
        xmin, ymin, xmax, ymax = (float(v) for v in b)
        # Points: the box corners first (never inserted, never equal to an endpoint).
        self._px: list[float] = [xmin, xmax, xmin, xmax]
        self._py: list[float] = [ymin, ymin, ymax, ymax]
        self._pid: dict[tuple[float, float], int] = {}
        # Segments, endpoints ordered lexicographically (a < b). 0, 1: box bottom, top.
        self._sa: list[int] = [0, 2]
        self._sb: list[int] = [1, 3]
        # Trapezoids as parallel lists (fast in CPython): walls, bounding segments, leaf node.
        self._tl: list[int] = [0]
        self._tr: list[int] = [3]
        self._tt: list[int] = [1]
        self._tb: list[int] = [0]
        self._tn: list[int] = [0]
        self._alive: list[bool] = [True]
        # Alive trapezoids by left wall point, to step along a segment in O(1).
        self._starting: dict[int, list[int]] = {0: [0]}
        # Search structure: kind, key (point, segment or trapezoid), two children:
        # c0 = left / above, c1 = right / below.
        self._kind: list[int] = [LEAF]
        self._key: list[int] = [0]
        self._c0: list[int] = [-1]
        self._c1: list[int] = [-1]
        self.n_segments = 0
        self._cache: dict[str, NDArray] | None = None

    # -- construction -------------------------------------------------------
    def _point(self, x: float, y: float) -> int:
        key = (x, y)
        i = self._pid.get(key)
        if i is None:
            i = len(self._px)
            self._px.append(x)
            self._py.append(y)
            self._pid[key] = i
        return i

    def insert(self, p: ArrayLike, q: ArrayLike) -> int:
        """Insert the segment ``p q`` and return its index (from 2 on).

        Raises
        ------
        FreeSpaceError
            If an endpoint is not finite or not strictly inside the box, or
            ``p == q``.
        SegmentCrossingError
            If the segment crosses an inserted one or touches one anywhere but
            at a shared endpoint. The map is left unchanged.
        """
        px, py = (float(v) for v in np.asarray(p, dtype=float).reshape(2))
        qx, qy = (float(v) for v in np.asarray(q, dtype=float).reshape(2))
        xmin, ymin, xmax, ymax = (float(v) for v in self.box)
        for name, (x, y) in (("p", (px, py)), ("q", (qx, qy))):
            if not (xmin < x < xmax and ymin < y < ymax):
                raise FreeSpaceError(name, f"expected a point strictly inside the box "
                                     f"{self.box.tolist()}, got {[x, y]!r}")
        if (px, py) == (qx, qy):
            raise FreeSpaceError("q", f"a segment needs two distinct endpoints, got {[px, py]!r} twice")
        return self._insert(px, py, qx, qy)

    def _insert(self, px: float, py: float, qx: float, qy: float) -> int:
        """:meth:`insert` without the argument checks (endpoints distinct, inside the box)."""
        if (qx, qy) < (px, py):
            px, py, qx, qy = qx, qy, px, py
        n_points = len(self._px)
        a = self._point(px, py)
        b = self._point(qx, qy)
        s = len(self._sa)
        self._sa.append(a)
        self._sb.append(b)
        try:
            crossed = self._crossed(s)
        except SegmentCrossingError:
            self._sa.pop()
            self._sb.pop()
            for _ in range(len(self._px) - n_points):
                x, y = self._px.pop(), self._py.pop()
                del self._pid[(x, y)]
            raise
        self._split(s, crossed)
        self.n_segments += 1
        self._cache = None
        return s

    def _above(self, s: int, j: int) -> bool:
        """Whether segment ``s`` lies above segment ``j`` where both span the same x."""
        px, py, sa, sb = self._px, self._py, self._sa, self._sb
        a, b, ja, jb = sa[s], sb[s], sa[j], sb[j]
        if a == ja:  # shared left endpoint: compare slopes (de Berg, section 6.2)
            d = orient(px[ja], py[ja], px[jb], py[jb], px[b], py[b])
        elif px[ja] < px[a] or (px[ja] == px[a] and py[ja] < py[a]):
            d = orient(px[ja], py[ja], px[jb], py[jb], px[a], py[a])  # j starts first
        else:
            d = -orient(px[a], py[a], px[b], py[b], px[ja], py[ja])  # s starts first
        if d == 0.0:
            raise SegmentCrossingError(
                "segments", f"segment {self._seg_text(s)} overlaps or touches "
                f"segment {self._seg_text(j)} away from a shared endpoint")
        return d > 0.0

    def _seg_text(self, s: int) -> str:
        a, b = self._sa[s], self._sb[s]
        return f"[({self._px[a]!r}, {self._py[a]!r}), ({self._px[b]!r}, {self._py[b]!r})]"

    def _find(self, s: int, rx: float, ry: float) -> int:
        """Trapezoid containing segment ``s`` just to the right of the point ``r`` on it."""
        kind, key, c0, c1 = self._kind, self._key, self._c0, self._c1
        px, py, sa, sb = self._px, self._py, self._sa, self._sb
        a = sa[s]
        ax, ay = px[a], py[a]
        node = 0
        while True:
            k = kind[node]
            if k == LEAF:
                return key[node]
            if k == XNODE:
                q = key[node]
                qx = px[q]
                # "just right of r" is right of q exactly when q <= r (lexicographic).
                node = c1[node] if (qx < rx or (qx == rx and py[q] <= ry)) else c0[node]
                continue
            # y-node: is s above segment j? (the float test of orient() inlined:
            # this loop is most of the construction time)
            j = key[node]
            ja = sa[j]
            jx, jy = px[ja], py[ja]
            if ja != a and (jx < ax or (jx == ax and jy < ay)):
                jb = sb[j]  # j starts first: which side of j is s's left endpoint?
                detl = (px[jb] - jx) * (ay - jy)
                detr = (py[jb] - jy) * (ax - jx)
                d = detl - detr
                if abs(d) <= 3.3306690738754716e-16 * (abs(detl) + abs(detr)):
                    d = orient(jx, jy, px[jb], py[jb], ax, ay)
                if d == 0.0:
                    self._above(s, j)  # raises SegmentCrossingError
                node = c0[node] if d > 0.0 else c1[node]
            elif ja != a:
                b = sb[s]  # s starts first: which side of s is j's left endpoint?
                bx, by = px[b], py[b]
                detl = (bx - ax) * (jy - ay)
                detr = (by - ay) * (jx - ax)
                d = detl - detr
                if abs(d) <= 3.3306690738754716e-16 * (abs(detl) + abs(detr)):
                    d = orient(ax, ay, bx, by, jx, jy)
                if d == 0.0:
                    self._above(s, j)  # raises SegmentCrossingError
                node = c1[node] if d > 0.0 else c0[node]
            else:
                node = c0[node] if self._above(s, j) else c1[node]

    def _crossed(self, s: int) -> list[int]:
        """The trapezoids segment ``s`` passes through, left to right."""
        px, py, tr = self._px, self._py, self._tr
        a, b = self._sa[s], self._sb[s]
        ax, ay, bx, by = px[a], py[a], px[b], py[b]
        t = self._find(s, ax, ay)
        out = [t]
        while True:
            r = tr[t]
            rx, ry = px[r], py[r]
            if not (rx < bx or (rx == bx and ry < by)):
                return out
            if orient(ax, ay, bx, by, rx, ry) == 0.0:
                raise SegmentCrossingError(
                    "segments", f"segment {self._seg_text(s)} passes through the endpoint "
                    f"({rx!r}, {ry!r}) of another segment")
            t = self._next(s, r)
            out.append(t)

    def _next(self, s: int, r: int) -> int:
        """The trapezoid segment ``s`` enters when it crosses the wall through point ``r``.

        Its left wall is the one through ``r`` (only ``r`` defines a wall on
        that vertical line, in the sheared order), so it is one of the few
        trapezoids starting at ``r``: the one whose top and bottom enclose ``s``.
        This replaces a walk down the search structure by O(1) work (de Berg
        et al. follow neighbour pointers to the same effect).
        """
        cands = self._starting[r]
        if len(cands) == 1:
            return cands[0]
        tt, tb = self._tt, self._tb
        for t in cands:
            if (tb[t] == 0 or self._above(s, tb[t])) and (tt[t] == 1 or not self._above(s, tt[t])):
                return t
        return self._find(s, self._px[r], self._py[r])  # pragma: no cover - unreachable

    def _new_trap(self, left: int, right: int, top: int, bottom: int) -> int:
        """A new trapezoid, with its leaf in the search structure."""
        t = len(self._tl)
        self._tl.append(left)
        self._tr.append(right)
        self._tt.append(top)
        self._tb.append(bottom)
        self._tn.append(self._new_node(LEAF, t, -1, -1))
        self._alive.append(True)
        starting = self._starting.get(left)
        if starting is None:
            self._starting[left] = [t]
        else:
            starting.append(t)
        return t

    def _new_node(self, kind: int, key: int, c0: int, c1: int) -> int:
        n = len(self._kind)
        self._kind.append(kind)
        self._key.append(key)
        self._c0.append(c0)
        self._c1.append(c1)
        return n

    def _split(self, s: int, crossed: list[int]) -> None:
        """Replace the crossed trapezoids by the new ones and update the DAG."""
        px, py = self._px, self._py
        tl, tr, tt, tb, tn = self._tl, self._tr, self._tt, self._tb, self._tn
        new_trap, new_node = self._new_trap, self._new_node
        a, b = self._sa[s], self._sb[s]
        ax, ay, bx, by = px[a], py[a], px[b], py[b]
        first, last = crossed[0], crossed[-1]
        left = new_trap(tl[first], a, tt[first], tb[first]) if tl[first] != a else -1
        right = new_trap(b, tr[last], tt[last], tb[last]) if tr[last] != b else -1
        up = new_trap(a, b, tt[first], s)
        lo = new_trap(a, b, s, tb[first])
        ups, los = [up], [lo]
        for j in range(1, len(crossed)):
            r = tr[crossed[j - 1]]
            # The wall through r survives on r's side of s and is cut on the
            # other, where the two pieces merge into one trapezoid.
            if orient(ax, ay, bx, by, px[r], py[r]) > 0.0:
                tr[up] = r
                up = new_trap(r, b, tt[crossed[j]], s)
            else:
                tr[lo] = r
                lo = new_trap(r, b, s, tb[crossed[j]])
            ups.append(up)
            los.append(lo)
        # Each crossed trapezoid's leaf becomes, in place, the small tree that
        # tells its pieces apart (so its parents need no update).
        kind, key, c0, c1 = self._kind, self._key, self._c0, self._c1
        alive, starting = self._alive, self._starting
        n = len(crossed)
        for j, t in enumerate(crossed):
            alive[t] = False
            starting[tl[t]].remove(t)
            node = tn[t]
            root = (YNODE, s, tn[ups[j]], tn[los[j]])
            if j == n - 1 and right >= 0:
                root = (XNODE, b, new_node(*root), tn[right])
            if j == 0 and left >= 0:
                root = (XNODE, a, tn[left], new_node(*root))
            kind[node], key[node], c0[node], c1[node] = root

    # -- queries ------------------------------------------------------------
    def locate_index(self, x: float, y: float, sx: int = 1, sy: int = 1) -> int:
        """Index of the trapezoid containing ``(x + sx*d, y + sy*d**2)`` for a tiny ``d > 0``.

        The nudge (right and up by default) moves a point off every wall and
        segment, so the answer is unique and has positive width; see
        :meth:`pfik.freespace.TrapezoidalMap.locate` for why.
        """
        kind, key, c0, c1 = self._kind, self._key, self._c0, self._c1
        px, py, sa, sb = self._px, self._py, self._sa, self._sb
        node = 0
        while True:
            k = kind[node]
            if k == LEAF:
                return key[node]
            if k == XNODE:
                qx = px[key[node]]
                node = c1[node] if (x > qx or (x == qx and sx > 0)) else c0[node]
                continue
            j = key[node]
            a, b = sa[j], sb[j]
            ax, ay, bx, by = px[a], py[a], px[b], py[b]
            detl = (bx - ax) * (y - ay)
            detr = (by - ay) * (x - ax)
            d = detl - detr
            if abs(d) <= 3.3306690738754716e-16 * (abs(detl) + abs(detr)):
                d = orient(ax, ay, bx, by, x, y)
            if d == 0.0:  # on the segment's line: the nudge decides
                if ax == bx:
                    above = sx < 0
                elif by == ay:
                    above = sy > 0
                else:
                    above = (by > ay) != (sx > 0)
            else:
                above = d > 0.0
            node = c0[node] if above else c1[node]

    def locate_many(
        self, xs: FloatArray, ys: FloatArray, sx: NDArray[np.int64], sy: NDArray[np.int64]
    ) -> NDArray[np.int64]:
        """:meth:`locate_index` for arrays of points (vectorised, same answers)."""
        if self._cache is None:
            self._cache = self.search_structure()
            self._cache["points"] = self.points_array()
            self._cache["segments"] = self.segments_array()
        out, unsure = _descend_many(self._cache, xs, ys, sx, sy)
        for i in np.flatnonzero(unsure):
            out[i] = self.locate_index(float(xs[i]), float(ys[i]), int(sx[i]), int(sy[i]))
        return out

    def locate(self, point: ArrayLike) -> RawTrapezoid:
        """The trapezoid containing ``point`` (nudged right and up, see :meth:`locate_index`)."""
        x, y = (float(v) for v in np.asarray(point, dtype=float).reshape(2))
        return self.raw(self.locate_index(x, y))

    def raw(self, t: int) -> RawTrapezoid:
        """The trapezoid with index ``t`` as a :class:`RawTrapezoid`."""
        return RawTrapezoid(
            index=t, leftp=self.point(self._tl[t]), rightp=self.point(self._tr[t]),
            top=self.segment(self._tt[t]), bottom=self.segment(self._tb[t]),
            top_index=self._tt[t], bottom_index=self._tb[t],
        )

    def point(self, i: int) -> FloatArray:
        return np.array([self._px[i], self._py[i]])

    def segment(self, s: int) -> FloatArray:
        """(2, 2) endpoints of segment ``s``, left (lexicographically smaller) first."""
        a, b = self._sa[s], self._sb[s]
        return np.array([[self._px[a], self._py[a]], [self._px[b], self._py[b]]])

    def trapezoids(self) -> list[RawTrapezoid]:
        """The current trapezoids (zero-width ones included), in creation order."""
        return [self.raw(t) for t, alive in enumerate(self._alive) if alive]

    def alive_indices(self) -> list[int]:
        return [t for t, alive in enumerate(self._alive) if alive]

    @property
    def n_trapezoids(self) -> int:
        """Number of trapezoids of the current map (at most ``3 n + 1``)."""
        return sum(self._alive)

    @property
    def n_nodes(self) -> int:
        """Number of nodes of the search structure (expected ``O(n)``)."""
        return len(self._kind)

    def depth(self) -> int:
        """Length of the longest root-to-leaf path of the search structure (expected ``O(log n)``)."""
        kind, c0, c1 = self._kind, self._c0, self._c1
        depth = [0] * len(kind)
        # Children are always created before the node that points to them is
        # rewritten, but a rewritten leaf keeps its old (smaller) index, so
        # order the nodes topologically by a DFS instead of by index.
        order: list[int] = []
        seen = [False] * len(kind)
        stack = [(0, False)]
        while stack:
            node, done = stack.pop()
            if done:
                order.append(node)
                continue
            if seen[node]:
                continue
            seen[node] = True
            stack.append((node, True))
            if kind[node] != LEAF:
                stack.append((c0[node], False))
                stack.append((c1[node], False))
        for node in order:  # children before parents
            if kind[node] != LEAF:
                depth[node] = 1 + max(depth[c0[node]], depth[c1[node]])
        return depth[0]

    def search_structure(self) -> dict[str, NDArray[np.int64]]:
        """The DAG as arrays: ``kind`` (0 leaf, 1 x-node, 2 y-node), ``key``, ``child0``, ``child1``.

        ``key`` is a point index for x-nodes, a segment index for y-nodes and a
        trapezoid index for leaves; ``child0`` is the left/above child and
        ``child1`` the right/below one (``-1`` for leaves). Node 0 is the root.
        """
        return {
            "kind": np.array(self._kind, dtype=np.int64),
            "key": np.array(self._key, dtype=np.int64),
            "child0": np.array(self._c0, dtype=np.int64),
            "child1": np.array(self._c1, dtype=np.int64),
        }

    def points_array(self) -> FloatArray:
        return np.column_stack([self._px, self._py]).astype(float)

    def segments_array(self) -> NDArray[np.int64]:
        """(k, 2) point indices of every segment (the two box edges first)."""
        return np.column_stack([self._sa, self._sb]).astype(np.int64)


def _descend_many(
    arrays: dict[str, NDArray], xs: FloatArray, ys: FloatArray,
    sx: NDArray[np.int64], sy: NDArray[np.int64],
) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
    """Vectorised :meth:`TrapezoidalDecomposition.locate_index` (float predicates).

    Returns the leaf trapezoid of every point and a mask of the points for
    which some orientation test was too close to call in floating point; the
    caller decides those again with the exact scalar walk.
    """
    kind, key, c0, c1 = arrays["kind"], arrays["key"], arrays["child0"], arrays["child1"]
    pts, seg = arrays["points"], arrays["segments"]
    m = xs.shape[0]
    node = np.zeros(m, dtype=np.int64)
    result = np.full(m, -1, dtype=np.int64)
    unsure = np.zeros(m, dtype=bool)
    idx = np.arange(m)
    while idx.size:
        nd = node[idx]
        k = kind[nd]
        leaf = k == LEAF
        if leaf.any():
            result[idx[leaf]] = key[nd[leaf]]
            keep = ~leaf
            idx, nd, k = idx[keep], nd[keep], k[keep]
            if not idx.size:
                break
        x, y = xs[idx], ys[idx]
        go1 = np.empty(idx.size, dtype=bool)
        xm = k == XNODE
        if xm.any():
            qx = pts[key[nd[xm]], 0]
            xx = x[xm]
            go1[xm] = (xx > qx) | ((xx == qx) & (sx[idx[xm]] > 0))
        ym = ~xm
        if ym.any():
            j = key[nd[ym]]
            a, b = pts[seg[j, 0]], pts[seg[j, 1]]
            c = np.column_stack([x[ym], y[ym]])
            detl = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1])
            detr = (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
            det = detl - detr
            unsure[idx[ym][np.abs(det) <= 3.3306690738754716e-16 * (np.abs(detl) + np.abs(detr))]] = True
            go1[ym] = det < 0.0
        node[idx] = np.where(go1, c1[nd], c0[nd])
    return result, unsure
