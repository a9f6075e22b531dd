"""The feasibility factor ``fac()`` of section 4.1, for batches of particles.

A particle is feasible when its pose is inside the joint limits, every link
stays in the environment ``B`` and no link touches an obstacle (or, with
self-collision on, a non-adjacent link). The obstacle test is delegated to a
collision checker: :class:`pfik.collision.CollisionChecker` when that package
is available, otherwise :class:`ShapelyChecker` below, an exact but slower
check with shapely's vectorised predicates. Any object with an
``in_collision(thetas) -> (N,) bool`` method can be given instead.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import Polygon, box

from pfik._validate import as_finite_array
from pfik.chain import Chain

__all__ = ["Checker", "ShapelyChecker", "make_checker", "polygons_of"]


class Checker(Protocol):
    """What the particle filter needs from a collision checker."""

    def in_collision(self, thetas: ArrayLike) -> NDArray[np.bool_]:
        """True for each configuration of ``(N, n)`` whose pose is not free."""
        ...  # pragma: no cover


class ShapelyChecker:
    """Exact collision test of many configurations with shapely (fallback).

    Links are segments, or flat-ended rectangles of the chain's thickness;
    contact counts as collision, as everywhere in pfik.

    Parameters
    ----------
    chain : Chain
        The arm.
    obstacles : sequence of (k, 2) array_like
        Obstacle polygons, scene units.
    bounds : (4,) array_like, optional
        Environment ``B`` as ``(xmin, ymin, xmax, ymax)``; links must stay inside.
    self_collision : bool
        Also reject poses where two non-adjacent links touch.
    """

    def __init__(
        self,
        chain: Chain,
        obstacles: Sequence[ArrayLike] = (),
        bounds: ArrayLike | None = None,
        self_collision: bool = True,
    ) -> None:
        self.chain = chain
        self.obstacles = [np.asarray(p, dtype=float) for p in obstacles]
        polys = [Polygon(p) for p in self.obstacles]
        self._union = shapely.union_all(polys) if polys else None
        if self._union is not None:
            shapely.prepare(self._union)
        self.bounds = None if bounds is None else as_finite_array(bounds, "bounds", (4,))
        self._env = None if self.bounds is None else box(*self.bounds)
        if self._env is not None:
            shapely.prepare(self._env)
        self.self_collision = bool(self_collision)

    def _links(self, thetas: NDArray[np.float64]) -> NDArray[np.object_]:
        segs = self.chain.segments(thetas)  # (N, n, 2, 2)
        lines = shapely.linestrings(segs.reshape(-1, 2, 2))
        if self.chain.thickness > 0:
            lines = shapely.buffer(lines, self.chain.thickness / 2, cap_style="flat")
        return lines.reshape(segs.shape[:2])

    def in_collision(self, thetas: ArrayLike) -> NDArray[np.bool_]:
        """True where a link touches an obstacle, leaves ``B`` or meets another link."""
        thetas = self.chain.check_configuration(np.atleast_2d(thetas), "thetas")
        links = self._links(thetas)
        flat = links.ravel()
        bad = np.zeros(flat.shape, dtype=bool)
        if self._union is not None:
            bad |= shapely.intersects(self._union, flat)
        if self._env is not None:
            bad |= ~shapely.covers(self._env, flat)
        hit = bad.reshape(links.shape).any(axis=1)
        n = self.chain.n_links
        if self.self_collision and n > 2:
            for i in range(n):
                for j in range(i + 2, n):
                    hit |= shapely.intersects(links[:, i], links[:, j])
        return hit


def make_checker(
    chain: Chain,
    obstacles: Sequence[ArrayLike],
    bounds: ArrayLike | None = None,
    self_collision: bool = True,
) -> Checker:
    """The best available checker for ``obstacles`` (python-fcl, else shapely)."""
    try:
        from pfik.collision import CollisionChecker
    except ImportError:  # the fcl checker is optional at this layer
        return ShapelyChecker(chain, obstacles, bounds, self_collision)
    return CollisionChecker(chain, obstacles, bounds, self_collision=self_collision)


def polygons_of(checker: object) -> list[NDArray[np.float64]] | None:
    """The obstacle polygons a checker was built from, when it tells."""
    obstacles = getattr(checker, "obstacles", None)
    if obstacles is None:
        return None
    try:
        return [np.asarray(p, dtype=float).reshape(-1, 2) for p in obstacles]
    except (TypeError, ValueError):
        return None
