"""What every proposal sees, and what it returns.

A *proposal* is the exploration move of the predict stage (stage 2 of
section 4): given the particles, where their end-effectors are and the
target, it returns a joint-angle step for each particle it is given. The
filter mixes proposals with fixed fractions (:class:`pfik.ik.cloud.FilterSpec`).

Points of the plane are complex numbers ``x + iy`` here: a link of length
``L`` at heading ``phi`` is ``L e^{i phi}``, and the Jacobian column of joint
``j`` is ``i r_j``, with ``r_j`` the offset from joint ``j`` to the
end-effector (:meth:`pfik.chain.Kinematics.offsets`).
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from pfik.chain import Kinematics

__all__ = ["Move", "Proposal", "View", "view_of"]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]
IntArray = NDArray[np.intp]


class View(NamedTuple):
    """The cloud as the proposals see it: every array has one row per particle.

    Attributes
    ----------
    theta : (N, n) ndarray
        Joint angles, radians.
    rel : (N,) complex ndarray
        End-effector seen from the base (scene units).
    r : (N, n) complex ndarray
        Offsets from each joint to the end-effector (scene units).
    err : (N,) complex ndarray
        ``to_target - rel``: from the end-effector to the target.
    e : (N,) ndarray
        ``|err|``, the end-effector error (scene units).
    s1 : (N,) ndarray
        ``||J||_F^2 = sum_j |r_j|^2``, the Jacobian's squared Frobenius norm.
    to_target : (N,) complex ndarray
        Each particle's target seen from the base (a batch solves many
        targets at once, one group of particles each).
    reach : float
        The arm's reach (scene units).
    group : (N,) ndarray of int or None
        Which cloud each particle belongs to (a batch steps one cloud per
        target); ``None``: all in one cloud.
    aim : complex or None
        The one target seen from the base, when every row has it (``None``
        otherwise): the same numbers as ``to_target``, as a Python scalar.
    """

    theta: FloatArray
    rel: ComplexArray
    r: ComplexArray
    err: ComplexArray
    e: FloatArray
    s1: FloatArray
    to_target: ComplexArray
    reach: float
    group: IntArray | None = None
    aim: complex | None = None


def view_of(
    theta: FloatArray, kin: Kinematics, base: complex, target: complex | ComplexArray,
    reach: float, group: IntArray | None = None,
) -> View:
    """The :class:`View` of particles ``theta`` ``(N, n)`` with kinematics ``kin``.

    ``target`` (``x + iy``, scene units) is one for all, or one per particle ``(N,)``.
    """
    r = kin.offsets()  # a new, contiguous array
    rel = kin.end_effector - base if base else kin.end_effector
    aim = None
    if isinstance(target, np.ndarray):
        to_target = target - base
        err = to_target - rel
    else:
        aim = complex(target) - base
        to_target = np.empty(rel.shape, dtype=np.complex128)
        to_target.fill(aim)  # (np.full's Python wrapper costs more than the fill)
        err = aim - rel
    rv = r.view(np.float64)
    s1 = np.einsum("ij,ij->i", rv, rv)
    return View(theta, rel, r, err, np.abs(err), s1, to_target, reach, group, aim)


class Move(NamedTuple):
    """Steps of some particles: ``steps[k]`` is added to particle ``rows[k]`` (radians)."""

    rows: IntArray
    steps: FloatArray
    sigma: FloatArray | None = None  # random-walk width of each row, radians (None: not a walk)


class Proposal(Protocol):
    """A move of the predict stage: ``proposal(view, rows, rng) -> Move``.

    It must draw its randomness from ``rng`` only, and return a step for
    every row of ``rows`` (a proposal that cannot help a particle returns a
    zero step for it).
    """

    def __call__(self, view: View, rows: IntArray, rng: np.random.Generator) -> Move: ...
