"""The feasibility factor ``fac()`` of section 4.1, for batches of particles.

A particle is feasible when its pose is within the joint limits, every link
stays in the environment ``B`` and no link touches an obstacle (nor, with
self-collision on, a non-adjacent link). :class:`Feasibility` holds the
three tests and asks them cheapest first:

* the joint limits and ``B`` are tested in numpy, and only the particles that
  pass go to the collision checker (``B`` is left to a
  :class:`pfik.collision.CollisionChecker` built with it, which tests it
  exactly);
* with ``near_target_first``, the particles within ``tolerance`` of the
  target are checked first: when one of them is free the solve ends with
  this iteration, and the others, whose feasibility can no longer change the
  answer, are not checked (they come back infeasible). Otherwise the rest
  are checked in one more call;
* the start configuration may join the same batch.

The collision test is delegated to any object with an
``in_collision(thetas) -> (N,) bool`` method (:class:`Checker`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import Point, Polygon

from pfik._validate import as_finite_array
from pfik.chain import Chain, Kinematics

__all__ = ["Checker", "Feasibility"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
_TWO_PI = 2.0 * np.pi


class Checker(Protocol):
    """What the particle filter needs from a collision checker."""

    def in_collision(self, thetas: ArrayLike) -> NDArray[np.bool_]:
        """True for each configuration of ``(N, n)`` whose pose is not free."""
        ...  # pragma: no cover


def _bounds_of(checker: object) -> FloatArray | None:
    """The environment B a checker was built with, when it tells."""
    b = getattr(checker, "bounds", None)
    if b is None:
        return None
    try:
        arr = np.asarray(b, dtype=float).reshape(4)
    except (TypeError, ValueError):
        return None
    return arr if np.all(np.isfinite(arr)) else None


def _polygons_of(checker: object) -> list[FloatArray] | None:
    """The obstacle polygons a checker was built from, when it tells."""
    obstacles = getattr(checker, "obstacles", None)
    if obstacles is None:
        return None
    try:
        return [np.asarray(p, dtype=float).reshape(-1, 2) for p in obstacles]
    except (TypeError, ValueError):
        return None


class Feasibility:
    """``fac()`` of section 4.1: joint limits, the environment ``B`` and collisions.

    Parameters
    ----------
    chain : Chain
        The arm; its limits (radians) bound the particles.
    checker : Checker, optional
        Collision checker; built from ``obstacles`` (python-fcl) when not given.
    bounds : (4,) array_like, optional
        ``B`` as ``(xmin, ymin, xmax, ymax)``, scene units.
    obstacles : sequence of (k, 2) array_like, optional
        Obstacle polygons, scene units.
    self_collision : bool
        For a checker built here: also reject non-adjacent links touching.

    Examples
    --------
    >>> import numpy as np
    >>> from pfik import Chain
    >>> box = [(1.5, -0.5), (2.5, -0.5), (2.5, 0.5), (1.5, 0.5)]
    >>> arm = Chain([1.0, 1.0])
    >>> fac = Feasibility(arm, obstacles=[box])
    >>> theta = np.array([[0.0, 0.0], [np.pi / 2, 0.0]])
    >>> fac(theta, arm.kinematics(theta)).tolist()
    [False, True]
    """

    def __init__(
        self,
        chain: Chain,
        checker: Checker | None = None,
        bounds: ArrayLike | None = None,
        obstacles: Sequence[ArrayLike] | None = None,
        self_collision: bool = True,
    ) -> None:
        b = None if bounds is None else as_finite_array(bounds, "bounds", (4,))
        if b is not None and not (b[0] < b[2] and b[1] < b[3]):
            raise ValueError(
                f"bounds: expected (xmin, ymin, xmax, ymax) with xmin < xmax and ymin < ymax, "
                f"got {b.tolist()}"
            )
        polys = None
        if obstacles is not None:
            polys = [as_finite_array(p, f"obstacles[{i}]", (-1, 2)) for i, p in enumerate(obstacles)]
        if checker is None and polys:
            from pfik.collision import CollisionChecker

            checker = CollisionChecker(chain, polys, b, self_collision=self_collision)
        if checker is not None and not callable(getattr(checker, "in_collision", None)):
            raise ValueError(
                f"checker: expected an object with an in_collision(thetas) method, "
                f"got {type(checker).__name__}"
            )
        self.chain = chain
        self.checker = checker
        self.bounds = b
        self.obstacles = polys if polys is not None else _polygons_of(checker)
        checker_bounds = _bounds_of(checker)
        # pfik's checker tests B exactly (each link's bounding box): when it
        # was built with these bounds they need not be tested again here.
        self._bounds_left = b is not None and not (
            checker_bounds is not None and np.array_equal(checker_bounds, b)
            and _is_pfik_checker(checker)
        )
        self.free_space = chain.limits is None and b is None and checker is None

    def __repr__(self) -> str:
        name = None if self.checker is None else type(self.checker).__name__
        return f"Feasibility(checker={name}, bounds={None if self.bounds is None else self.bounds.tolist()})"

    def cheap(self, theta: FloatArray, kin: Kinematics) -> BoolArray:
        """The factors tested in numpy: within the joint limits, and inside ``B``.

        ``theta`` has any batch shape before its last axis (``n`` angles).
        """
        ok = np.ones(theta.shape[:-1], dtype=bool)
        limits = self.chain.limits
        if limits is not None:
            w = (theta + np.pi) % _TWO_PI - np.pi
            ok &= np.all((w >= limits[:, 0]) & (w <= limits[:, 1]), axis=-1)
        if self._bounds_left:
            # Links are convex (segments or rectangles): they stay in the box B
            # when all their corners do, and a corner is at most thickness / 2
            # from a joint.
            joints = kin.joints
            h = self.chain.thickness / 2
            b = self.bounds
            assert b is not None
            ok &= np.all(
                (joints.real >= b[0] + h) & (joints.real <= b[2] - h)
                & (joints.imag >= b[1] + h) & (joints.imag <= b[3] - h),
                axis=-1,
            )
        return ok

    def collides(self, theta: FloatArray) -> BoolArray:
        """The checker's answer for ``theta`` ``(k, n)`` (all False without a checker)."""
        if self.checker is None or theta.shape[0] == 0:
            return np.zeros(theta.shape[0], dtype=bool)
        return np.asarray(self.checker.in_collision(theta), dtype=bool)

    def __call__(self, theta: FloatArray, kin: Kinematics) -> BoolArray:
        """``fac()`` of every configuration (any batch shape before the last axis)."""
        ok = self.cheap(theta, kin)
        if self.checker is not None and np.count_nonzero(ok):
            idx = np.nonzero(ok)
            ok[idx] = ~self.collides(theta[idx])
        return ok

    def near_target_first(
        self,
        theta: FloatArray,
        kin: Kinematics,
        errors: FloatArray,
        tolerance: float,
        start: FloatArray,
        pending: BoolArray,
    ) -> tuple[BoolArray, BoolArray]:
        """``fac()`` of ``G`` clouds ``(G, N, n)``, the particles within ``tolerance`` first.

        In a cloud where a particle within tolerance (``errors`` ``(G, N)``,
        scene units) is free, the others are not checked and come back
        False: they cannot change that cloud's answer. The other clouds'
        particles, and the starts ``(G, n)`` marked ``pending`` (already
        known to pass :meth:`cheap`) of the clouds still going, are checked
        together in one more call. Returns the factors ``(G, N)`` and which
        starts are free ``(G,)`` (False: in collision or not checked).
        """
        ok = self.cheap(theta, kin)
        if self.checker is None:
            return ok, pending.copy()
        first = ok & (errors <= tolerance)
        start_free = np.zeros(pending.shape, dtype=bool)
        if np.count_nonzero(first):
            idx = np.nonzero(first)
            free = ~self.collides(theta[idx])
            ok[idx] = free
            done = np.zeros(ok.shape[0], dtype=bool)
            done[idx[0][free]] = True
            if np.count_nonzero(done):
                rest = ok & ~first & ~done[:, None]
                ok[done] &= first[done]  # unchecked in the clouds that are done
                starts = pending & ~done
            else:
                rest, starts = ok & ~first, pending
        else:  # nothing within tolerance (most iterations): every feasible-so-far particle
            rest, starts = ok, pending
        idx = np.nonzero(rest)
        k = np.count_nonzero(starts)
        if k:
            hit = self.collides(np.concatenate((start[starts], theta[idx])))
            start_free[starts] = ~hit[:k]
            ok[idx] = ~hit[k:]
        elif idx[0].size:
            ok[idx] = ~self.collides(theta[idx])
        return ok, start_free

    def unreachable_reason(self, target: FloatArray, tolerance: float) -> str:
        """Why a solve that found a feasible pose still missed ``target`` (a key of ``REASONS``)."""
        chain = self.chain
        r = float(np.hypot(*(target - chain.base)))
        if r > chain.reach + tolerance or r < chain.inner_reach - tolerance:
            return "beyond_reach"
        bounds = self.bounds if self.bounds is not None else _bounds_of(self.checker)
        if bounds is not None and not (
            bounds[0] <= target[0] <= bounds[2] and bounds[1] <= target[1] <= bounds[3]
        ):
            return "target_outside_bounds"
        if self.obstacles:
            p = Point(target)
            if any(Polygon(poly).intersects(p) for poly in self.obstacles):
                return "target_in_obstacle"
        return "max_iterations"


def _is_pfik_checker(checker: object) -> bool:
    from pfik.collision import CollisionChecker

    return isinstance(checker, CollisionChecker)
