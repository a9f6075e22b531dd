r"""Swing: turn the base joint so that the end-effector points at the target.

Turning the base joint by :math:`\delta` turns the whole arm about the base, so
the end-effector :math:`x` (seen from the base, as a complex number) goes to
:math:`x e^{i\delta}`: its distance :math:`|x|` from the base stays. Of all those
poses the closest to the target :math:`t` is the one with :math:`x` pointing at
:math:`t`, reached by

.. math::

    \delta = \arg(t\,\bar x),

in closed form, and never worse than before. The error left,
:math:`t\,(1 - |x|/|t|)`, lies along the line to the base: only the distance is still to fix,
which is what a damped least-squares step (:mod:`pfik.ik.proposals.dls`) or a
fold (:mod:`pfik.ik.proposals.fold`) then does. Turning the base turns every
joint-to-end-effector offset :math:`r_j` alike, so the swung pose's Jacobian is
:math:`r_j e^{i\delta}`: one complex multiplication.

Examples
--------
>>> import numpy as np
>>> from pfik import Chain
>>> from pfik.ik.proposals import Swing, view_of
>>> arm = Chain([1.0, 1.0])
>>> theta = np.zeros((1, 2))
>>> view = view_of(theta, arm.kinematics(theta), 0j, 2j, arm.reach)
>>> float(Swing()(view, np.arange(1), np.random.default_rng(0)).steps[0, 0]) == np.pi / 2
True
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from pfik.ik.proposals.base import ComplexArray, FloatArray, IntArray, Move, View

__all__ = ["Swing", "Swung", "swing"]


class Swung(NamedTuple):
    """The rows of a view after the swing."""

    turn: FloatArray  # (k,) the base turn, radians
    r: ComplexArray  # (k, n) offsets from each joint to the end-effector, turned
    err: ComplexArray  # (k,) from the swung end-effector to the target
    e2: FloatArray  # (k,) |err|^2


def swing(view: View, rows: IntArray) -> Swung:
    """The swing of particles ``rows`` (no turn where the target sits on the base)."""
    rel = view.rel[rows]
    radius = np.abs(rel)
    on_base = None  # rows whose target sits on the base (None: none can)
    # (np.abs, not abs: Python's complex abs may differ from numpy's in the last bit)
    if view.aim is not None and (d := float(np.abs(view.aim))) > 1e-12 * view.reach:
        # One target off the base for every row (one cloud): the same
        # arithmetic with a Python scalar for it, a few numpy calls fewer.
        to_target, dist = view.aim, d
    else:
        to_target = view.to_target[rows]
        dist = np.abs(to_target)
        on_base = ~(dist > 1e-12 * view.reach)
    w = to_target * rel.conj()
    if on_base is not None and np.count_nonzero(on_base):  # no direction to turn to: no swing
        w[on_base] = 1.0
        safe = np.where(on_base, 1.0, dist)
        err = np.where(on_base, view.err[rows], to_target * (1.0 - radius / safe))
        e2 = np.where(on_base, view.e[rows] ** 2, (dist - radius) ** 2)
    else:
        err = to_target * (1.0 - radius / dist)
        e2 = (dist - radius) ** 2
    rot = w / (np.abs(w) + 1e-300)
    return Swung(turn=np.arctan2(w.imag, w.real), r=view.r[rows] * rot[:, None], err=err, e2=e2)


@dataclass(frozen=True)
class Swing:
    """The swing alone, as a proposal: a base turn for every row (zero if the target is on the base)."""

    def __call__(self, view: View, rows: IntArray, rng: np.random.Generator) -> Move:
        steps = np.zeros((rows.size, view.theta.shape[1]))
        steps[:, 0] = swing(view, rows).turn
        return Move(rows, steps)
