"""The best feasible pose each cloud has seen: what :func:`pfik.ik.stages.estimate` reads.

The weights stage (and, for the start, the initialise stage) of
:mod:`pfik.ik.stages` offers candidates; a cloud keeps the best one. Within
``tolerance`` of the target the candidate nearest the start wins, otherwise
the one with the smallest end-effector error, and a pose within tolerance
beats any that is not. Like the stages, these functions return a new
:class:`~pfik.ik.cloud.Cloud` and change nothing in place.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from pfik.ik.cloud import Cloud, FloatArray

__all__ = ["ONE_FALSE", "ONE_TRUE", "all_true", "remember_best", "set_best"]

_TWO_PI = 2.0 * np.pi
BoolArray = NDArray[np.bool_]

#: One solve is one cloud: its all-true (and all-false) flags can be shared read-only
#: arrays (the stages replace a cloud's arrays, never write into them).
ONE_TRUE = np.ones(1, dtype=bool)
ONE_TRUE.setflags(write=False)
ONE_FALSE = np.zeros(1, dtype=bool)
ONE_FALSE.setflags(write=False)


def all_true(g: int) -> BoolArray:
    """``g`` True flags (read-only, shared, when ``g = 1``)."""
    return ONE_TRUE if g == 1 else np.ones(g, dtype=bool)


def set_best(cloud: Cloud, where: BoolArray, theta: FloatArray, ee: NDArray[np.complex128],
             error: FloatArray, dist: FloatArray) -> Cloud:
    """``cloud`` with the best pose of the clouds ``where`` replaced.

    ``theta``, ``ee``, ``error`` and ``dist`` are new arrays, one row per
    cloud of ``where``.
    """
    if np.count_nonzero(where) == where.size:  # every cloud (one solve, mostly): the new arrays are the bests
        return cloud._replace(best=theta, has_best=where, best_error=error,
                              best_end_effector=ee, best_distance=dist)
    best, has = cloud.best.copy(), cloud.has_best.copy()
    best_error, best_ee = cloud.best_error.copy(), cloud.best_end_effector.copy()
    best_distance = cloud.best_distance.copy()
    best[where], has[where] = theta, True
    best_error[where], best_ee[where], best_distance[where] = error, ee, dist
    return cloud._replace(best=best, has_best=has, best_error=best_error,
                          best_end_effector=best_ee, best_distance=best_distance)


def remember_best(cloud: Cloud, cand: FloatArray, ee: NDArray[np.complex128],
                  tolerance: float) -> Cloud:
    """Update each cloud's best from the errors ``cand`` (``inf`` where infeasible).

    Within tolerance the candidate nearest the start wins, otherwise the
    smallest error does; a pose within tolerance beats any that is not.
    """
    if cand.shape[0] == 1:
        return _remember_one(cloud, cand, ee, tolerance)
    g = np.arange(cand.shape[0])
    i = cand.argmin(axis=1)
    best = cand[g, i]
    inside = cand <= tolerance
    within = best <= tolerance
    if np.count_nonzero(within):
        delta = (cloud.particles - cloud.start[:, None, :] + np.pi) % _TWO_PI - np.pi
        dist = np.where(inside, np.sqrt(np.einsum("gij,gij->gi", delta, delta)), np.inf)
        k = dist.argmin(axis=1)
        nearest = dist[g, k]
        i = np.where(within, k, i)
        take = within & ((cloud.best_error > tolerance) | (nearest < cloud.best_distance))
        dist_taken = np.where(within, nearest, np.inf)
    else:
        take = np.zeros(cand.shape[0], dtype=bool)
        dist_taken = np.full(cand.shape[0], np.inf)
    take |= ~within & (best < cloud.best_error)
    if not np.count_nonzero(take):
        return cloud
    rows, cols = g[take], i[take]
    return set_best(cloud, take, cloud.particles[rows, cols], ee[rows, cols],
                    cand[rows, cols], dist_taken[take])


def _remember_one(cloud: Cloud, cand: FloatArray, ee: NDArray[np.complex128],
                  tolerance: float) -> Cloud:
    """:func:`remember_best` of one cloud, in Python scalars (the same choice, bit for bit)."""
    c = cand[0]
    i = int(c.argmin())
    if c[i] <= tolerance:
        delta = (cloud.particles[0] - cloud.start[0] + np.pi) % _TWO_PI - np.pi
        dist = np.where(c <= tolerance, np.sqrt(np.einsum("ij,ij->i", delta, delta)), np.inf)
        i = int(dist.argmin())
        nearest = dist[i]
        if not (cloud.best_error[0] > tolerance or nearest < cloud.best_distance[0]):
            return cloud
    elif c[i] < cloud.best_error[0]:
        nearest = np.inf
    else:
        return cloud
    return set_best(cloud, ONE_TRUE, cloud.particles[:, i], ee[:, i], cand[:, i],
                    np.array([nearest]))
