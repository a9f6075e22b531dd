"""Exact shortest free paths among polygons: the visibility graph (de Berg et al., ch. 15).

The roadmap of section 5.2 gives *a* free path and section 5.3 straightens
it inside one corridor of trapezoids; neither is the shortest path overall.
That one is known exactly: a shortest path among polygonal obstacles is a
polyline that bends only at obstacle vertices, so it runs along the
*visibility graph* -- the start, the goal and the vertices, joined when the
segment between them stays in the free space -- and Dijkstra's algorithm
(networkx) finds it. pfik uses it as the lower bound of its benchmarks and as
a test oracle, independent of the trapezoidal map.

The length is the infimum over free paths: the shortest path touches obstacle
corners, which free paths (obstacles are closed) approach as closely as they
like. It never slips *between* two obstacles that touch at a single point,
because no free path can.

The construction tests all vertex pairs, ``O(n^2)`` segments for ``n``
vertices (vectorised with shapely); it is meant for scenes of up to a few
hundred vertices.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import networkx as nx
import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import Polygon, box
from shapely.geometry.polygon import orient as orient_polygon

from pfik.freespace._common import FreeSpaceError, as_point, orient
from pfik.freespace.trapezoidal_map import _as_obstacle_geometry

__all__ = ["VisibilityGraph", "shortest_path", "shortest_path_length"]

FloatArray = NDArray[np.float64]


def _in_wedge(v: tuple, nxt: tuple, prv: tuple, target: tuple) -> bool:
    """Whether the direction ``v -> target`` lies in the closed free wedge at ``v``.

    The free side is left of the ring edges ``prv -> v -> nxt``: the wedge turns
    counter-clockwise from the direction of ``nxt`` to that of ``prv``.
    """
    turn = orient(*v, *nxt, *prv)  # > 0: the wedge is convex (under 180 degrees)
    a = orient(*v, *nxt, *target)  # > 0: target is counter-clockwise of nxt
    b = orient(*v, *prv, *target)  # < 0: target is clockwise of prv
    if turn > 0:
        return a >= 0 and b <= 0
    if turn < 0:  # reflex: outside only if strictly inside the complementary wedge
        return not (b > 0 and a < 0)
    return a >= 0  # a straight angle: the half-plane left of the edges


def _free_sectors(pos: tuple, visits: list[tuple]) -> list[tuple]:
    """The free sectors at a point the boundary visits several times.

    Each visit bounds a wedge of free space (left of its ring edges); the
    edges of all visits cut the directions round the point into sectors, and
    a sector is free when it lies in every visit's wedge. Returned as
    ``(start, end)`` points: the sector turns counter-clockwise from the
    direction of ``start`` to that of ``end``.
    """
    ends = sorted({pt for v in visits for pt in v},
                  key=lambda pt: math.atan2(pt[1] - pos[1], pt[0] - pos[0]))
    out = []
    for a, b in zip(ends, ends[1:] + ends[:1]):
        ta = math.atan2(a[1] - pos[1], a[0] - pos[0])
        tb = math.atan2(b[1] - pos[1], b[0] - pos[0])
        mid = ta + ((tb - ta) % (2 * math.pi)) / 2
        probe = (pos[0] + math.cos(mid), pos[1] + math.sin(mid))
        if all(_in_wedge(pos, nxt, prv, probe) for nxt, prv in visits):
            out.append((a, b))
    return out


class VisibilityGraph:
    """Visibility graph of the free space ``B \\ S``, for exact shortest paths.

    Parameters
    ----------
    bounds : (4,) array_like
        The environment ``B = (xmin, ymin, xmax, ymax)``, scene units.
    obstacles : sequence of (k, 2) array_like or shapely polygons
        The obstacles ``S`` (merged and clipped to ``B``, as for
        :class:`~pfik.freespace.TrapezoidalMap`).

    Attributes
    ----------
    free_space : shapely geometry
        ``B`` minus the obstacles.
    graph : networkx.Graph
        Vertex-to-vertex visibility edges (``length`` attribute); node keys are
        ``(part, (x, y))``, or ``(part, (x, y), sector)`` at a point where the
        free space's boundary touches itself; nodes carry ``pos``.

    Examples
    --------
    >>> vg = VisibilityGraph((0, 0, 4, 4), [[(1, 1), (3, 1), (3, 3), (1, 3)]])
    >>> d = vg.shortest_path_length((0.5, 2.5), (3.5, 2.5))   # over the top corners
    >>> round(d, 6), round(float(2 * np.hypot(0.5, 0.5) + 2), 6)
    (3.414214, 3.414214)
    """

    def __init__(self, bounds: ArrayLike, obstacles: Sequence[ArrayLike] | Any) -> None:
        try:
            b = np.array(bounds, dtype=float)
        except (TypeError, ValueError):
            raise FreeSpaceError("bounds", f"expected (xmin, ymin, xmax, ymax), got {bounds!r}") from None
        if b.shape != (4,) or not np.all(np.isfinite(b)) or not (b[0] < b[2] and b[1] < b[3]):
            raise FreeSpaceError("bounds", "expected finite (xmin, ymin, xmax, ymax) with "
                                 f"xmin < xmax and ymin < ymax, got {b.tolist()!r}")
        self.bounds = b
        polys = _as_obstacle_geometry(obstacles)
        self._union = shapely.unary_union(polys) if polys else Polygon()
        shapely.prepare(self._union)
        free = box(*b).difference(self._union)
        self.free_space = free
        parts = [p for p in getattr(free, "geoms", [free]) if isinstance(p, Polygon) and not p.is_empty]
        self._parts = [orient_polygon(p, sign=1.0) for p in parts]
        for p in self._parts:
            shapely.prepare(p)
        self.graph = nx.Graph()
        self._nodes: list[list[tuple]] = []  # per part: (key, pos, wedge or None)
        self._pinch: list[dict[tuple, list[tuple]]] = []  # per part: point -> its free sectors
        for k, part in enumerate(self._parts):
            around: dict[tuple, list[tuple]] = {}  # point -> (next, previous) per ring visit
            for ring in [part.exterior, *part.interiors]:
                xy = [tuple(map(float, c)) for c in ring.coords[:-1]]
                n = len(xy)
                for i in range(n):
                    around.setdefault(xy[i], []).append((xy[(i + 1) % n], xy[(i - 1) % n]))
            nodes: list[tuple] = []
            pinch: dict[tuple, list[tuple]] = {}
            for pos, visits in around.items():
                if len(visits) == 1:
                    nodes.append(((k, pos), pos, None))
                    continue
                # Where the boundary touches itself, the free space near the
                # point falls into separate sectors; a path may not switch
                # sectors there, so each sector is a node of its own.
                pinch[pos] = _free_sectors(pos, visits)
                nodes += [((k, pos, j), pos, w) for j, w in enumerate(pinch[pos])]
            self._pinch.append(pinch)
            self._nodes.append(nodes)
            for key, pos, _ in nodes:
                self.graph.add_node(key, pos=pos)
            self._connect_all(k, nodes)

    # -- visibility -------------------------------------------------------------
    def _visible(self, k: int, a: list[tuple], b: list[tuple]) -> NDArray[np.bool_]:
        """Which segments ``a[i] -> b[i]`` (point tuples) may be part of a free path in part ``k``."""
        if not a:
            return np.zeros(0, dtype=bool)
        lines = shapely.linestrings(np.stack([np.array(a), np.array(b)], axis=1))
        ok = shapely.covers(self._parts[k], lines)
        pinch = self._pinch[k]
        if pinch:
            for i in np.flatnonzero(ok):
                ok[i] = self._respects_pinches(k, a[i], b[i])
        return ok

    def _respects_pinches(self, k: int, p: tuple, q: tuple) -> bool:
        """No switch between the free sectors of a pinch point on the open segment ``p q``."""
        for pos, sectors in self._pinch[k].items():
            if pos in (p, q) or orient(*p, *q, *pos) != 0.0:
                continue
            if not (min(p[0], q[0]) <= pos[0] <= max(p[0], q[0])
                    and min(p[1], q[1]) <= pos[1] <= max(p[1], q[1])):
                continue
            # Passing through: both directions must lie in one sector.
            if not any(_in_wedge(pos, a, b, p) and _in_wedge(pos, a, b, q) for a, b in sectors):
                return False
        return True

    @staticmethod
    def _end_ok(node: tuple, target: tuple) -> bool:
        """At a pinch point, the segment must leave through this node's sector."""
        _, pos, wedge = node
        return wedge is None or _in_wedge(pos, wedge[0], wedge[1], target)

    def _connect_all(self, k: int, nodes: list[tuple]) -> None:
        n = len(nodes)
        if n < 2:
            return
        ii, jj = np.triu_indices(n, 1)
        pos = [nd[1] for nd in nodes]
        a = [pos[i] for i in ii]
        b = [pos[j] for j in jj]
        same = np.array([p == q for p, q in zip(a, b)], dtype=bool)
        ok = self._visible(k, a, b) & ~same
        for i, j in zip(ii[ok].tolist(), jj[ok].tolist()):
            if self._end_ok(nodes[i], pos[j]) and self._end_ok(nodes[j], pos[i]):
                (x0, y0), (x1, y1) = pos[i], pos[j]
                self.graph.add_edge(nodes[i][0], nodes[j][0], length=math.hypot(x1 - x0, y1 - y0))

    # -- queries ----------------------------------------------------------------
    def _part_of(self, p: FloatArray, name: str) -> int:
        xmin, ymin, xmax, ymax = self.bounds
        pt = shapely.Point(*p)
        if not (xmin <= p[0] <= xmax and ymin <= p[1] <= ymax):
            raise FreeSpaceError(name, f"point {p.tolist()} is outside the environment bounds "
                                 f"{self.bounds.tolist()}")
        if self._union.intersects(pt):
            raise FreeSpaceError(name, f"point {p.tolist()} lies inside an obstacle (or on its boundary)")
        for k, part in enumerate(self._parts):
            if part.covers(pt):
                return k
        raise FreeSpaceError(name, f"point {p.tolist()} is not in the free space")  # pragma: no cover

    def shortest_path(self, start: ArrayLike, goal: ArrayLike) -> FloatArray | None:
        """The shortest free path as an (m, 2) array of vertices, or ``None`` when there is none.

        Raises
        ------
        FreeSpaceError
            When ``start`` or ``goal`` is outside ``B`` or inside an obstacle.
        """
        s, g = as_point(start, "start"), as_point(goal, "goal")
        ks, kg = self._part_of(s, "start"), self._part_of(g, "goal")
        if ks != kg:
            return None
        st, gt = (float(s[0]), float(s[1])), (float(g[0]), float(g[1]))
        if st == gt:
            return np.array([s, g])
        nodes = self._nodes[ks]
        graph = self.graph
        ends = {"start": st, "goal": gt}
        graph.add_nodes_from(ends)
        try:
            # The direct segment, then each end to every vertex it sees.
            if self._visible(ks, [st], [gt])[0]:
                graph.add_edge("start", "goal", length=math.hypot(gt[0] - st[0], gt[1] - st[1]))
            for name, p in ends.items():
                cand = [nd for nd in nodes if nd[1] != p]
                ok = self._visible(ks, [p] * len(cand), [nd[1] for nd in cand])
                for nd, vis in zip(cand, ok.tolist()):
                    if vis and self._end_ok(nd, p):
                        graph.add_edge(name, nd[0], length=math.hypot(nd[1][0] - p[0], nd[1][1] - p[1]))
            try:
                keys = nx.dijkstra_path(graph, "start", "goal", weight="length")
            except nx.NetworkXNoPath:
                return None
        finally:
            graph.remove_nodes_from(ends)
        pos = {**{nd[0]: nd[1] for nd in nodes}, **ends}
        return np.array([pos[key] for key in keys], dtype=float)

    def shortest_path_length(self, start: ArrayLike, goal: ArrayLike) -> float:
        """Length of the shortest free path, scene units; ``math.inf`` when there is none."""
        path = self.shortest_path(start, goal)
        if path is None:
            return math.inf
        d = np.diff(path, axis=0)
        return float(np.hypot(d[:, 0], d[:, 1]).sum())


def shortest_path(bounds: ArrayLike, obstacles: Sequence[ArrayLike] | Any, start: ArrayLike,
                  goal: ArrayLike) -> FloatArray | None:
    """The exact shortest free path from ``start`` to ``goal`` (``None`` when there is none).

    See :class:`VisibilityGraph`; build one yourself to answer many queries in one scene.

    Examples
    --------
    >>> shortest_path((0, 0, 4, 4), [[(1, 1), (3, 1), (3, 3), (1, 3)]], (0.5, 2.5), (3.5, 2.5)).tolist()
    [[0.5, 2.5], [1.0, 3.0], [3.0, 3.0], [3.5, 2.5]]
    """
    return VisibilityGraph(bounds, obstacles).shortest_path(start, goal)


def shortest_path_length(bounds: ArrayLike, obstacles: Sequence[ArrayLike] | Any,
                         start: ArrayLike, goal: ArrayLike) -> float:
    """Length of the exact shortest free path (scene units), ``math.inf`` when there is none.

    Examples
    --------
    >>> ring = [[(1, 1), (3, 1), (3, 1.2), (1, 1.2)], [(1, 2.8), (3, 2.8), (3, 3), (1, 3)],
    ...         [(1, 1), (1.2, 1), (1.2, 3), (1, 3)], [(2.8, 1), (3, 1), (3, 3), (2.8, 3)]]
    >>> shortest_path_length((0, 0, 4, 4), ring, (0.5, 0.5), (2, 2))   # (2, 2) is walled in
    inf
    """
    return VisibilityGraph(bounds, obstacles).shortest_path_length(start, goal)
