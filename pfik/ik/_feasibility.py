"""The feasibility factor ``fac()`` of section 4.1, for batches of particles.

A particle is feasible when its pose is inside the joint limits, every link
stays in the environment ``B`` and no link touches an obstacle (or, with
self-collision on, a non-adjacent link). The obstacle test is delegated to a
collision checker, :class:`pfik.collision.CollisionChecker` by default; any
object with an ``in_collision(thetas) -> (N,) bool`` method can be given
instead.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pfik.chain import Chain

__all__ = ["Checker", "make_checker", "polygons_of"]


class Checker(Protocol):
    """What the particle filter needs from a collision checker."""

    def in_collision(self, thetas: ArrayLike) -> NDArray[np.bool_]:
        """True for each configuration of ``(N, n)`` whose pose is not free."""
        ...  # pragma: no cover


def make_checker(
    chain: Chain,
    obstacles: Sequence[ArrayLike],
    bounds: ArrayLike | None = None,
    self_collision: bool = True,
) -> Checker:
    """The python-fcl checker of :mod:`pfik.collision` for ``obstacles``."""
    from pfik.collision import CollisionChecker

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
