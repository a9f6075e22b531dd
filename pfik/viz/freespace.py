"""Drawing the free space: trapezoids, walls, the search structure, the roadmap and paths.

Each function takes a matplotlib ``Axes`` and returns the artists it added,
so the notebooks, the planner's figures and the explorer can compose them.
The colours are those of :data:`pfik.viz.scene.COLORS`.

Examples
--------
>>> import matplotlib.pyplot as plt
>>> from pfik.freespace import Roadmap, TrapezoidalMap
>>> tmap = TrapezoidalMap((0, 0, 4, 4), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=0)
>>> fig, ax = plt.subplots()
>>> artists = draw_free_space(ax, tmap) + draw_roadmap(ax, Roadmap(tmap))
>>> len(artists) > 0
True
>>> plt.close(fig)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.figure import Figure
from matplotlib.patches import PathPatch, Rectangle
from matplotlib.path import Path as MplPath
from numpy.typing import ArrayLike
from shapely.geometry.polygon import orient as orient_polygon

from pfik.freespace import FreePath, Roadmap, TrapezoidalDecomposition, TrapezoidalMap
from pfik.freespace.decomposition import LEAF, XNODE
from pfik.viz.scene import COLORS

__all__ = [
    "draw_decomposition",
    "draw_free_space",
    "draw_path",
    "draw_roadmap",
    "draw_search_structure",
    "draw_targets",
    "draw_trapezoids",
    "draw_walls",
    "free_space_figure",
]

#: A colour cycle for free components (light, so paths drawn on top stay visible).
COMPONENT_COLORS = ("#cfe3f3", "#f9dcc4", "#d8efd3", "#eadcf2", "#f6eec1", "#d5e9ea")


def _frame(ax: Axes, bounds: ArrayLike) -> None:
    xmin, ymin, xmax, ymax = np.asarray(bounds, dtype=float)
    pad = 0.03 * max(xmax - xmin, ymax - ymin)
    ax.set_xlim(xmin - pad, xmax + pad)
    ax.set_ylim(ymin - pad, ymax + pad)
    ax.set_aspect("equal")


def draw_free_space(ax: Axes, tmap: TrapezoidalMap, frame: bool = True) -> list[Artist]:
    """Draw ``B`` and the merged, clipped obstacles of a map.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    tmap : TrapezoidalMap
    frame : bool
        Set the axes limits to ``B`` (with a small pad) and equal aspect.
    """
    xmin, ymin, xmax, ymax = tmap.bounds
    out: list[Artist] = [ax.add_patch(Rectangle(
        (xmin, ymin), xmax - xmin, ymax - ymin, facecolor=COLORS["environment"],
        edgecolor=COLORS["border"], lw=1.5, zorder=0))]
    region = tmap.obstacle_region
    polys = [g for g in getattr(region, "geoms", [region]) if g.geom_type == "Polygon"]
    for poly in polys:
        # one compound path per obstacle, so a hole in it (a shut-in pocket of
        # free space) stays transparent and shows what is drawn beneath
        poly = orient_polygon(poly, sign=1.0)
        rings = [np.asarray(poly.exterior.coords)] + [np.asarray(r.coords) for r in poly.interiors]
        path = MplPath.make_compound_path(*[MplPath(r, closed=True) for r in rings])
        out.append(ax.add_patch(PathPatch(path, facecolor=COLORS["obstacle"],
                                          edgecolor=COLORS["obstacle_edge"], lw=1, zorder=2)))
    if frame:
        _frame(ax, tmap.bounds)
    return out


def draw_trapezoids(
    ax: Axes,
    tmap: TrapezoidalMap,
    color_by: str = "component",
    labels: bool = False,
    edgecolor: str = "#5b84b1",
    alpha: float = 0.9,
) -> list[Artist]:
    """Draw the free trapezoids of a map.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    tmap : TrapezoidalMap
    color_by : {"component", "trapezoid", "none"}
        Fill by free component, with a different colour per trapezoid, or not at all.
    labels : bool
        Write each trapezoid's id at its centre.
    edgecolor : str
    alpha : float
    """
    if color_by not in ("component", "trapezoid", "none"):
        raise ValueError(f"color_by: expected 'component', 'trapezoid' or 'none', got {color_by!r}")
    corners = tmap.corners
    if color_by == "component":
        faces = [COMPONENT_COLORS[c % len(COMPONENT_COLORS)] for c in tmap.component_labels]
    elif color_by == "trapezoid":
        cmap = plt.get_cmap("tab20")
        faces = [cmap(i % 20) for i in range(len(corners))]
    else:
        faces = ["none"] * len(corners)
    coll = PolyCollection(list(corners), facecolors=faces, edgecolors=edgecolor, lw=0.8,
                          alpha=alpha, zorder=1.5)
    out: list[Artist] = [ax.add_collection(coll)]
    if labels:
        for t in tmap.trapezoids:
            c = t.centre
            out.append(ax.text(c[0], c[1], str(t.id), ha="center", va="center", fontsize=7,
                               color="#1b3b5a", zorder=6))
    return out


def draw_walls(ax: Axes, tmap: TrapezoidalMap, color: str = "#1f6fb2", lw: float = 1.5) -> list[Artist]:
    """Draw the vertical walls between free trapezoids (the roadmap crosses these)."""
    segs = [[(w.x, w.y_low), (w.x, w.y_high)] for w in tmap.walls]
    return [ax.add_collection(LineCollection(segs, colors=color, lw=lw, zorder=1.8))]


def draw_roadmap(
    ax: Axes,
    roadmap: Roadmap,
    color: str = "#4a6f94",
    labels: bool = False,
) -> list[Artist]:
    """Draw the roadmap of section 5.2: centre nodes (dots), wall nodes (ticks) and edges."""
    g = roadmap.graph
    pos = {n: d["pos"] for n, d in g.nodes(data=True) if "pos" in d}
    segs = [[pos[u], pos[v]] for u, v in g.edges() if u in pos and v in pos]
    out: list[Artist] = [ax.add_collection(LineCollection(segs, colors=color, lw=0.8, alpha=0.8,
                                                          zorder=3))]
    centres = np.array([pos[n] for n, d in g.nodes(data=True) if d.get("kind") == "centre"])
    walls = np.array([pos[n] for n, d in g.nodes(data=True) if d.get("kind") == "wall"])
    if len(centres):
        out.append(ax.scatter(centres[:, 0], centres[:, 1], s=14, color=color, zorder=3.1,
                              label="trapezoid centre"))
    if len(walls):
        out.append(ax.scatter(walls[:, 0], walls[:, 1], s=22, marker="_", linewidths=1.6,
                              color=color, zorder=3.1, label="wall midpoint"))
    if labels:
        for n, d in g.nodes(data=True):
            if "pos" in d:
                out.append(ax.annotate(str(n), d["pos"], xytext=(3, 3), textcoords="offset points",
                                       fontsize=6, color=color, zorder=6))
    return out


def draw_path(
    ax: Axes,
    path: FreePath | ArrayLike,
    color: str | None = None,
    lw: float = 2.0,
    markers: bool = True,
    label: str | None = None,
    **kwargs: Any,
) -> list[Artist]:
    """Draw an end-effector path (a :class:`~pfik.freespace.FreePath` or an (m, 2) array)."""
    pts = np.asarray(path.points if isinstance(path, FreePath) else path, dtype=float)
    color = color or COLORS["path"]
    (line,) = ax.plot(pts[:, 0], pts[:, 1], "-", color=color, lw=lw, zorder=4, label=label,
                      solid_capstyle="round", **kwargs)
    out: list[Artist] = [line]
    if markers:
        out.append(ax.scatter(pts[1:-1, 0], pts[1:-1, 1], s=12, color=color, zorder=4.1))
        out.append(ax.scatter(pts[[0, -1], 0], pts[[0, -1], 1], s=40, marker="o", facecolor="white",
                              edgecolor=color, lw=1.5, zorder=4.2))
    return out


def draw_targets(ax: Axes, targets: ArrayLike, color: str | None = None, size: float = 10) -> list[Artist]:
    """Draw intermediate targets (a partition of a path) as small crosses."""
    pts = np.asarray(targets, dtype=float)
    return [ax.scatter(pts[:, 0], pts[:, 1], s=size, marker="x", color=color or COLORS["targets"],
                       zorder=4.5, label="targets")]


# -- the general algorithm -----------------------------------------------------------------
def draw_decomposition(
    ax: Axes,
    dec: TrapezoidalDecomposition,
    highlight: int | None = None,
    labels: bool = True,
    frame: bool = True,
) -> list[Artist]:
    """Draw a :class:`~pfik.freespace.TrapezoidalDecomposition` as it stands.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    dec : TrapezoidalDecomposition
    highlight : int, optional
        A segment index (e.g. the one just inserted) drawn in red, with the
        trapezoids it created shaded.
    labels : bool
        Write segment indices ``s2, s3, ...`` and trapezoid indices.
    frame : bool
        Set the limits to the bounding box.
    """
    out: list[Artist] = []
    traps = [t for t in dec.trapezoids() if t.right_x > t.left_x]
    faces = []
    for t in traps:
        new = highlight is not None and highlight in (t.top_index, t.bottom_index)
        faces.append("#fde2c8" if new else "#eef3f8")
    out.append(ax.add_collection(PolyCollection([t.corners for t in traps], facecolors=faces,
                                                edgecolors="#5b84b1", lw=0.8, zorder=1)))
    segs = dec.segments_array()[2:]
    pts = dec.points_array()
    for k, (a, b) in enumerate(segs, start=2):
        red = k == highlight
        (ln,) = ax.plot(*pts[[a, b]].T, "-", color="#c0392b" if red else "#222222",
                        lw=2.4 if red else 1.8, zorder=3)
        out.append(ln)
        if labels:
            m = pts[[a, b]].mean(axis=0)
            out.append(ax.text(m[0], m[1], f"s{k}", fontsize=7, color=ln.get_color(),
                               ha="left", va="bottom", zorder=5))
    if len(segs):
        used = np.unique(segs)
        out.append(ax.scatter(pts[used, 0], pts[used, 1], s=10, color="#222222", zorder=3.5))
    if labels:
        for t in traps:
            c = t.corners.mean(axis=0)
            out.append(ax.text(c[0], c[1], f"T{t.index}", fontsize=6, color="#1b3b5a",
                               ha="center", va="center", zorder=4))
    if frame:
        xmin, ymin, xmax, ymax = dec.box
        ax.set_xlim(xmin, xmax)
        ax.set_ylim(ymin, ymax)
        ax.set_aspect("equal")
    return out


def draw_search_structure(ax: Axes, dec: TrapezoidalDecomposition, max_nodes: int = 300) -> list[Artist]:
    """Draw the search structure (DAG) of a decomposition, root at the top.

    x-nodes (circles) hold an endpoint ``p<i>`` (left branch: left of it),
    y-nodes (squares) a segment ``s<i>`` (left branch: above it), leaves
    (light boxes) a trapezoid ``T<i>``. Layers are longest distances from
    the root, so every edge points down.
    """
    st = dec.search_structure()
    kind, key, c0, c1 = st["kind"], st["key"], st["child0"], st["child1"]
    n = len(kind)
    if n > max_nodes:
        raise ValueError(f"dec: the search structure has {n} nodes; at most {max_nodes} are drawn "
                         f"(raise max_nodes)")
    # longest-path layering (children after parents), via a topological order
    indeg = np.zeros(n, dtype=int)
    for v in range(n):
        if kind[v] != LEAF:
            indeg[c0[v]] += 1
            indeg[c1[v]] += 1
    layer = np.zeros(n, dtype=int)
    order, stack = [], [0]
    while stack:
        v = stack.pop()
        order.append(v)
        if kind[v] != LEAF:
            for c in (c0[v], c1[v]):
                layer[c] = max(layer[c], layer[v] + 1)
                indeg[c] -= 1
                if indeg[c] == 0:
                    stack.append(c)
    # x: in-order position of a depth-first walk (left child first), then spread per layer
    xpos = {}
    seen = set()

    def walk(v: int) -> None:
        if v in seen:
            return
        seen.add(v)
        if kind[v] != LEAF:
            walk(int(c0[v]))
        xpos[v] = len(xpos)
        if kind[v] != LEAF:
            walk(int(c1[v]))

    walk(0)
    out: list[Artist] = []
    xy = {v: (xpos[v], -layer[v]) for v in order}
    segs, styles = [], []
    for v in order:
        if kind[v] != LEAF:
            for c, style in ((c0[v], "-"), (c1[v], "--")):
                segs.append([xy[v], xy[int(c)]])
                styles.append(style)
    out.append(ax.add_collection(LineCollection(segs, colors="#777777", lw=0.8,
                                                linestyles=styles, zorder=1)))
    for v in order:
        x, y = xy[v]
        if kind[v] == LEAF:
            text, box = f"T{key[v]}", dict(boxstyle="round,pad=0.25", fc="#eef3f8", ec="#5b84b1")
        elif kind[v] == XNODE:
            text, box = f"p{key[v]}", dict(boxstyle="circle,pad=0.25", fc="white", ec="#333333")
        else:
            text, box = f"s{key[v]}", dict(boxstyle="square,pad=0.25", fc="#fbe3e0", ec="#c0392b")
        out.append(ax.text(x, y, text, ha="center", va="center", fontsize=6, bbox=box, zorder=2))
    ax.set_xlim(-1, max(xpos.values()) + 1)
    ax.set_ylim(-max(layer) - 0.7, 0.7)
    ax.set_axis_off()
    return out


def free_space_figure(
    tmap: TrapezoidalMap,
    roadmap: Roadmap | None = None,
    paths: Sequence[FreePath | ArrayLike] = (),
    targets: ArrayLike | None = None,
    size: float = 5.0,
    title: str | None = None,
) -> Figure:
    """A new figure with the map, optionally its roadmap, paths and targets.

    Examples
    --------
    >>> from pfik.freespace import TrapezoidalMap
    >>> fig = free_space_figure(TrapezoidalMap((0, 0, 2, 1), []))
    >>> len(fig.axes)
    1
    """
    fig, ax = plt.subplots(figsize=(size, size))
    draw_free_space(ax, tmap)
    draw_trapezoids(ax, tmap)
    if roadmap is not None:
        draw_roadmap(ax, roadmap)
    colors = (COLORS["path"], COLORS["optimal"], "#7b4fa0", "#2f8f83")
    for i, p in enumerate(paths):
        draw_path(ax, p, color=colors[i % len(colors)])
    if targets is not None:
        draw_targets(ax, targets)
    if title:
        ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return fig
