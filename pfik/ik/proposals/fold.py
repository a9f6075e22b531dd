r"""Fold: turn one joint so the end-effector is as far from the base as the target, then swing.

Where the linear model behind a damped least-squares step is poor -- far
from the target, or near a singular pose such as the straight arm -- the
target can still be reached in closed form. Turn joint :math:`j` (not the
base): with the joint at :math:`p` (seen from the base, as a complex number)
and the end-effector at :math:`x = p + v`, turning joint :math:`j` by
:math:`\delta` moves the end-effector to :math:`p + v e^{i\delta}`, whose
squared distance from the base is

.. math::

    |p|^2 + |v|^2 + 2\,|p\,v| \cos(\psi + \delta), \qquad \psi = \arg(\bar p\, v).

It equals the target's squared distance :math:`\rho^2` when
:math:`\cos(\psi + \delta) = k` with

.. math::

    k = \frac{\operatorname{Re}(\bar p\, v) + (\rho^2 - |x|^2)/2}{|p\,v|}

(the law of cosines; possible when :math:`|k| \le 1`). Of the two turns
:math:`\pm\arccos k - \psi` (elbow up and elbow down) the smaller is
``copysign(acos(k), psi) - psi``; one particle in four takes the other, for
variety. A swing of the base (:mod:`pfik.ik.proposals.swing`) then puts the
end-effector *on* the target.

When the target's distance is out of range of joint ``j`` (a target near the
base, from the straight arm), a later joint ``j2`` first sets the distance
``d`` from joint ``j`` to the end-effector: joint ``j`` can give any distance
in ``[||p| - d|, |p| + d]`` and ``j2`` any ``d`` in ``[||y - w| - |w||,
|y - w| + |w|]`` (``y``: joint ``j`` to the end-effector, ``w``: joint ``j2``
to it); ``d`` is the middle of the overlap of what is needed and what ``j2``
can give. Drawing ``j`` at random gives the cloud many different exact
solutions at once -- in clutter, many chances that one of them is free.

Examples
--------
>>> import numpy as np
>>> from pfik import Chain
>>> from pfik.ik.proposals import Fold, view_of
>>> arm = Chain([1.0, 0.8, 0.6])
>>> theta = np.zeros((1, 3))
>>> view = view_of(theta, arm.kinematics(theta), 0j, 1.2 + 0.9j, arm.reach)
>>> move = Fold()(view, np.arange(1), np.random.default_rng(0))
>>> round(float(abs(arm.kinematics(theta + move.steps).end_effector[0] - (1.2 + 0.9j))), 9)
0.0
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pfik.ik.proposals.base import ComplexArray, FloatArray, IntArray, Move, View

__all__ = ["OTHER_ELBOW", "Fold", "fold_steps", "turn_to", "turn_to_one"]

#: Fraction of folding particles that take the larger of the two turns (the
#: other elbow): 1 in 4 gave the most solves within 2 ms in the cluttered
#: scene of benchmarks/ik.py (0 and 1/2 did slightly worse).
OTHER_ELBOW = 0.25


def turn_to(
    x: ComplexArray, v: ComplexArray, d2: float | FloatArray, other: FloatArray
) -> tuple[FloatArray, NDArray[np.bool_], ComplexArray]:
    """Turn a joint so that a point lies at distance ``sqrt(d2)`` from a pivot (law of cosines).

    The point is ``x`` from the pivot and ``v`` from the joint. ``other`` is
    1 for the smaller turn, -1 for the other one. Returns the turns
    (radians), where ``|k| <= 1`` (the distance is within the joint's range),
    and the point after the turn, seen from the pivot.
    """
    pv = (x - v).conj() * v
    ax = np.abs(x)
    k = (pv.real + 0.5 * (d2 - ax * ax)) / (np.abs(pv) + 1e-300)
    ok = np.abs(k) <= 1.0
    psi = np.arctan2(pv.imag, pv.real)
    delta = np.copysign(np.arccos(np.maximum(np.minimum(k, 1.0), -1.0)), psi) * other - psi
    return delta, ok, x + v * (np.exp(1j * delta) - 1.0)


def turn_to_one(x: complex, v: complex, d2: float, other: float) -> tuple[float, bool, complex]:
    """:func:`turn_to` of one point, in Python scalars (stage 0 folds one pose, :mod:`pfik.ik.direct`).

    The same formulas, term for term: on a handful of numbers, numpy's
    per-call overhead (about a microsecond a call) would cost more than the
    arithmetic. A test checks that the two agree.
    """
    pv = (x - v).conjugate() * v
    ax = abs(x)
    k = (pv.real + 0.5 * (d2 - ax * ax)) / (abs(pv) + 1e-300)
    psi = math.atan2(pv.imag, pv.real)
    delta = math.copysign(math.acos(max(min(k, 1.0), -1.0)), psi) * other - psi
    return delta, abs(k) <= 1.0, x + v * (cmath.exp(1j * delta) - 1.0)


def _two_joint_rows(view: View, rows: IntArray, ok: NDArray[np.bool_]) -> IntArray | None:
    """Rows (positions in ``rows``) of the clouds where no particle could fold with one joint."""
    if ok.all():
        return None
    if view.group is None:
        return None if ok.any() else np.arange(rows.size)
    group = view.group[rows]
    can = np.zeros(int(group.max()) + 1, dtype=bool)
    can[group[ok]] = True
    b = np.flatnonzero(~can[group])
    return b if b.size else None


def fold_steps(
    view: View, rows: IntArray, u_joint: FloatArray, u_elbow: FloatArray
) -> tuple[NDArray[np.bool_], FloatArray]:
    """Fold-and-swing steps ``(k, n)`` of particles ``rows`` and where they fold.

    ``u_joint`` and ``u_elbow`` (k,) in [0, 1) pick each row's joint
    ``j = 1 + floor(u (n - 1))`` (and ``j2``) and its elbow. Rows that
    cannot fold get a zero step and ``False``.
    """
    r, x0 = view.r[rows], view.rel[rows]
    m = r.shape[1]
    k = np.arange(rows.size)
    steps = np.zeros((rows.size, m))
    if m < 2:
        return np.zeros(rows.size, dtype=bool), steps
    to_target = view.to_target[rows]
    rho2 = np.abs(to_target) ** 2
    pos = u_joint * (m - 1)
    j = 1 + pos.astype(np.intp)
    other = np.where(u_elbow < OTHER_ELBOW, -1.0, 1.0)
    delta, ok, x = turn_to(x0, r[k, j], rho2, other)
    steps[k, j] = delta
    b = _two_joint_rows(view, rows, ok) if m > 2 else None
    if b is not None:
        # No particle of these clouds could fold with one joint (typically a
        # target near the base, from the straight arm): two joints, j and a later j2.
        jb = np.minimum(j[b], m - 2)
        j2 = jb + 1 + ((pos[b] % 1.0) * (m - 1 - jb)).astype(np.intp)
        y, w = r[b, jb], r[b, j2]
        ap, aw, ayw = np.abs(x0[b] - y), np.abs(w), np.abs(y - w)
        rho = np.sqrt(rho2[b])
        lo = np.maximum(np.abs(ap - rho), np.abs(ayw - aw))
        hi = np.minimum(ap + rho, ayw + aw)
        d = 0.5 * (lo + hi)
        delta2, ok2, y2 = turn_to(y, w, d * d, other[b])
        delta, okb, xb = turn_to(x0[b] - y + y2, y2, rho2[b], other[b])
        steps[b, j[b]] = 0.0
        steps[b, j2] = delta2
        steps[b, jb] = delta
        ok[b] = okb & ok2 & (lo <= hi)
        x[b] = xb
    turn = to_target * x.conj()  # the swing onto the target
    steps[:, 0] += np.arctan2(turn.imag, turn.real)
    if not ok.all():
        steps[~ok] = 0.0
    return ok, steps


@dataclass(frozen=True)
class Fold:
    """Fold-and-swing steps, as a proposal (a zero step where a particle cannot fold).

    Parameters
    ----------
    far : float
        Inside :class:`pfik.ik.proposals.Guided`: a particle whose end-effector
        is farther than ``far * reach`` from the target folds instead of a
        damped least-squares step. 0.2 leaves the planner's stages (targets
        ``reach / 24`` apart) to the minimum-norm damped least-squares motion:
        folding there (0.05) made plans in the ``gap`` scene stall early more often.
    """

    far: float = 0.2

    def __post_init__(self) -> None:
        if not (np.isfinite(self.far) and self.far >= 0):
            raise ValueError(f"fold: expected a fraction of the reach >= 0, or None, got {self.far!r}")

    def __call__(self, view: View, rows: IntArray, rng: np.random.Generator) -> Move:
        u = rng.random((2, rows.size))
        _, steps = fold_steps(view, rows, u[0], u[1])
        return Move(rows, steps)
