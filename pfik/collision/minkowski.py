"""The paper's Minkowski-sum collision test (section 4.1.1), the teaching version.

Idea
----
Pick a *reference point* ``r`` on a link -- pfik uses the joint the link turns
about, ``x_i``. Describe the link by the offsets of its points from ``r``:
``A = {a - r : a in link}``. The link touches obstacle ``P`` exactly when some
point is in both, ``r + a = p``, that is when

    r  in  P (+) (-A) = {p - a : p in P, a in A},

the obstacle *grown by the reflected link*: the Minkowski sum ``(+)`` of the
obstacle and the link turned through 180 degrees about its reference point.
So a segment (or rectangle) against polygon question becomes the question "is
this point inside this polygon?", as the paper says.

For two convex polygons the Minkowski sum is the convex hull of all pairwise
vertex sums, which is what :func:`minkowski_sum` computes (simple rather than
fast: the linear-time edge merge of de Berg et al., chapter 13, is not needed
here). A non-convex obstacle is cut into triangles (shapely's constrained
Delaunay triangulation) and grown piece by piece; the grown obstacle is the
union.

The fast checker, :class:`pfik.collision.CollisionChecker`, shares no code with
this module (it triangulates with mapbox-earcut and tests with fcl), so the two
make an independent cross-check.

References
----------
* M. de Berg, O. Cheong, M. van Kreveld, M. Overmars, *Computational
  Geometry: Algorithms and Applications*, 3rd ed., Springer 2008, chapter 13
  (Minkowski sums and configuration-space obstacles).

Examples
--------
>>> from pfik import Chain
>>> arm = Chain([1.0, 1.0])
>>> square = [(1.5, -0.5), (2.5, -0.5), (2.5, 0.5), (1.5, 0.5)]
>>> in_collision(arm, [square], [[0.0, 0.0], [1.5, 0.0]]).tolist()
[True, False]
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import MultiPoint, Point, Polygon

from pfik.chain import Chain

__all__ = [
    "contacts",
    "convex_parts",
    "grown_obstacle",
    "in_collision",
    "link_shape",
    "minkowski_sum",
]

FloatArray = NDArray[np.float64]


def minkowski_sum(a: ArrayLike, b: ArrayLike) -> shapely.Geometry:
    """Minkowski sum of two convex point sets given by their vertices.

    Parameters
    ----------
    a : (k, 2) array_like
    b : (m, 2) array_like
        Vertices of convex polygons (or of a segment, or a single point).

    Returns
    -------
    shapely geometry
        The convex hull of all sums ``a_i + b_j``: a Polygon, or a LineString
        or Point when the sum is degenerate.

    Examples
    --------
    >>> minkowski_sum([(0, 0), (1, 0), (0, 1)], [(0, 0), (2, 0)]).area
    2.5
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    sums = (a[:, None, :] + b[None, :, :]).reshape(-1, 2)
    return MultiPoint(sums).convex_hull


def convex_parts(obstacle: ArrayLike) -> list[FloatArray]:
    """A convex obstacle as itself; a non-convex one as the triangles covering it."""
    poly = Polygon(np.asarray(obstacle, dtype=float))
    if poly.equals(poly.convex_hull):
        return [np.asarray(poly.exterior.coords)[:-1]]
    triangles = shapely.constrained_delaunay_triangles(poly)
    return [np.asarray(t.exterior.coords)[:-1] for t in triangles.geoms]


def link_shape(chain: Chain, theta: ArrayLike, link: int) -> tuple[FloatArray, FloatArray]:
    """Link ``link`` at configuration ``theta``: its reference point and outline.

    Returns
    -------
    reference : (2,) ndarray
        The joint the link turns about, scene units.
    outline : (k, 2) ndarray
        The link's vertices: the segment's two ends for thickness 0, else the
        four corners of the rectangle of width ``chain.thickness`` (flat ends).
    """
    start, end = chain.segments(np.asarray(theta, dtype=float))[link]
    if chain.thickness == 0:
        return start, np.array([start, end])
    direction = (end - start) / np.hypot(*(end - start))
    side = np.array([-direction[1], direction[0]]) * chain.thickness / 2
    return start, np.array([start - side, end - side, end + side, start + side])


def grown_obstacle(obstacle: ArrayLike, outline: ArrayLike, reference: ArrayLike) -> shapely.Geometry:
    """The obstacle grown by the link reflected about its reference point.

    The reference point lies in (or on) the result exactly when the link
    touches the obstacle.

    Examples
    --------
    >>> square = [(0, 0), (1, 0), (1, 1), (0, 1)]
    >>> link = [(2.0, 0.5), (3.0, 0.5)]        # a segment, reference at its start
    >>> grown = grown_obstacle(square, link, link[0])
    >>> grown.bounds                           # the square stretched 1 unit to the left
    (-1.0, 0.0, 1.0, 1.0)
    >>> grown.intersects(Point(link[0]))       # the reference point is outside: free
    False
    """
    reflected = np.asarray(reference, dtype=float) - np.asarray(outline, dtype=float)
    pieces = [minkowski_sum(part, reflected) for part in convex_parts(obstacle)]
    return shapely.union_all(pieces)


def contacts(
    chain: Chain,
    obstacles: Sequence[ArrayLike],
    theta: ArrayLike,
    *,
    tolerance: float = 0.0,
) -> NDArray[np.bool_]:
    """Which link touches which obstacle, by the Minkowski-sum test.

    Parameters
    ----------
    chain : Chain
    obstacles : sequence of (k, 2) array_like
        Obstacle polygons, scene units.
    theta : (..., n) array_like
        Configurations, radians.
    tolerance : float, optional
        A reference point within this distance (scene units) of the grown
        obstacle counts as inside. Default ``0``: exact closed-set contact, up to
        floating-point rounding.

    Returns
    -------
    (..., n, M) bool ndarray
        ``[..., i, m]`` is true when link ``i`` touches obstacle ``m``.
    """
    theta = chain.check_configuration(theta)
    batch = theta.shape[:-1]
    flat = theta.reshape(-1, chain.n_links)
    parts = [convex_parts(obstacle) for obstacle in obstacles]  # cut each obstacle once
    out = np.zeros((len(flat), chain.n_links, len(obstacles)), dtype=bool)
    for k, th in enumerate(flat):
        for i in range(chain.n_links):
            reference, outline = link_shape(chain, th, i)
            reflected = reference - outline
            r = Point(reference)
            for m, pieces in enumerate(parts):
                # Inside the union of the grown pieces = inside one of them.
                out[k, i, m] = any(
                    shapely.dwithin(minkowski_sum(piece, reflected), r, tolerance)
                    for piece in pieces
                )
    return out.reshape(*batch, chain.n_links, len(obstacles))


def in_collision(
    chain: Chain, obstacles: Sequence[ArrayLike], theta: ArrayLike, *, tolerance: float = 0.0
) -> NDArray[np.bool_]:
    """Whether any link touches any obstacle (the paper's ``fac() == 0``), shape ``(...)``.

    Only obstacles are tested; the environment ``B`` and self-collision are
    the business of :class:`pfik.collision.CollisionChecker`.
    """
    return contacts(chain, obstacles, theta, tolerance=tolerance).any(axis=(-1, -2))
