"""Guided moves: fold when far, otherwise swing and a damped least-squares step.

The composition pfik uses for its guided particles, each part optional (so
notebook 04 can add them one at a time):

1. a particle farther than ``fold.far * reach`` from the target folds
   (:mod:`~pfik.ik.proposals.fold`), when its joints allow;
2. the others swing (:mod:`~pfik.ik.proposals.swing`) and take a damped
   least-squares step (:mod:`~pfik.ik.proposals.dls`);
3. a damped least-squares step longer than ``FOLD_STEP`` radians leaves the
   range where its linear model holds (the second-order error of a step
   ``d`` is about ``reach d^2 / 2``), so such a particle folds instead, when
   it can (and did not already try).

Without ``dls`` the particles that do not fold only swing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pfik.ik.proposals.base import IntArray, Move, View
from pfik.ik.proposals.dls import DampedLeastSquares, dls_steps
from pfik.ik.proposals.fold import Fold, fold_steps
from pfik.ik.proposals.swing import Swing

__all__ = ["FOLD_STEP", "Guided"]

#: Damped least-squares steps longer than this (radians, in norm) fold
#: instead. 0.3 and 0.5 did alike in benchmarks/ik.py and in plans of the
#: bundled scenes.
FOLD_STEP = 0.3

# Frozen, so one instance can be every Guided's default.
_DEFAULT_DLS = DampedLeastSquares()
_DEFAULT_FOLD = Fold()


@dataclass(frozen=True)
class Guided:
    """Fold when far, else swing and damped least squares (see the module docstring).

    Parameters
    ----------
    dls : DampedLeastSquares or None
        The damped least-squares step (its ``swing`` says whether the base
        swings first); ``None``: the particles that do not fold only swing.
    fold : Fold or None
        Folding far (and long-step) particles; ``None`` never folds.

    Examples
    --------
    >>> import numpy as np
    >>> from pfik import Chain
    >>> from pfik.ik.proposals import view_of
    >>> arm = Chain([1.0, 0.8, 0.6])
    >>> theta = np.zeros((3, 3))
    >>> view = view_of(theta, arm.kinematics(theta), 0j, 1.2 + 0.9j, arm.reach)
    >>> move = Guided()(view, np.arange(3), np.random.default_rng(0))
    >>> np.abs(arm.kinematics(theta + move.steps).end_effector - (1.2 + 0.9j)).max() < 1e-9
    np.True_
    """

    dls: DampedLeastSquares | None = _DEFAULT_DLS
    fold: Fold | None = _DEFAULT_FOLD

    def __call__(self, view: View, rows: IntArray, rng: np.random.Generator) -> Move:
        k = rows.size
        u = rng.random((3, k))  # damping factor, fold joint, elbow
        if self.dls is None and self.fold is None:
            return Swing()(view, rows, rng)
        steps = np.zeros((k, view.theta.shape[1]))
        rest = None  # rows still without a step (None: all)
        tried = None  # rows that tried to fold
        all_tried = False  # every row did (then no step is a long one to fold)
        if self.fold is not None:
            far = view.e[rows] > self.fold.far * view.reach
            # (np.count_nonzero: a third of the cost of .all() and .any() on a few flags)
            n_far = np.count_nonzero(far)
            if n_far == k:  # from the straight arm, mostly: no indexing needed
                ok, steps = fold_steps(view, rows, u[1], u[2])
                rest, tried, all_tried = ~ok, far, True
            elif n_far:
                ok, st = fold_steps(view, rows[far], u[1][far], u[2][far])
                idx = far.nonzero()[0]
                steps[idx[ok]] = st[ok]
                rest = np.ones(k, dtype=bool)
                rest[idx[ok]] = False
                tried = far
        if rest is not None and not np.count_nonzero(rest):
            return Move(rows, steps)
        if self.dls is None:
            idx = np.arange(k) if rest is None else rest.nonzero()[0]
            steps[idx] = Swing()(view, rows[idx], rng).steps
            return Move(rows, steps)
        if rest is None:  # no row folded (near the target, mostly): no indexing needed
            idx = None
            steps, size2 = dls_steps(view, rows, u[0], self.dls.damping, self.dls.swing)
        else:
            idx = rest.nonzero()[0]
            st, size2 = dls_steps(view, rows[idx], u[0][idx], self.dls.damping, self.dls.swing)
            steps[idx] = st
        if self.fold is not None and not all_tried:
            long = size2 > FOLD_STEP**2
            if np.count_nonzero(long):
                li = long.nonzero()[0] if idx is None else idx[long & ~tried[idx]]
                if li.size:
                    ok, st = fold_steps(view, rows[li], u[1][li], u[2][li])
                    steps[li[ok]] = st[ok]
        return Move(rows, steps)
