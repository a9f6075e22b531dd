r"""Self-motion: poses spread over the whole family of exact solutions of the target.

A planar arm of :math:`n \ge 3` links has, for a reachable target, not one
IK solution but a family of them: with the relative joints
:math:`\theta_1 .. \theta_{n-3}` held, the first :math:`n - 2` links are one
rigid piece from the base to the *wrist* (joint :math:`n - 2`) and turning the
base by :math:`\Delta` moves the wrist on a circle,
:math:`W = P e^{i\Delta}` (points are complex numbers seen from the base,
:mod:`pfik.ik.proposals.base`). The last two links, of lengths :math:`a` and
:math:`b`, reach the target :math:`t` from :math:`W` when
:math:`|a - b| \le |t - W| \le a + b`; by the law of cosines,

.. math::

    |t - W|^2 = |t|^2 + |P|^2 - 2\,|t|\,|P| \cos\alpha, \qquad
    \alpha = \Delta + \arg P - \arg t,

so the wrist is in range exactly for :math:`\pm\alpha \in [A_{lo}, A_{hi}]`
with :math:`A_{lo} = \arccos\min(1, c_+)`, :math:`A_{hi} = \arccos\max(-1, c_-)`
and :math:`c_\pm = (|t|^2 + |P|^2 - (a \mp b)^2) / (2 |t| |P|)`. For every such
:math:`\alpha` the last two joints reach :math:`t` in two ways (elbow up and
down): the elbow turns to put the end-effector at distance :math:`|t - W|`
from the wrist (:func:`pfik.ik.proposals.fold.turn_to`, the fold's law of
cosines about the wrist instead of the base) and the wrist joint then swings
the end-effector onto :math:`t` (:mod:`pfik.ik.proposals.swing`, about the
wrist). For three links :math:`P = L_0` and this is the whole family,
measured in the base heading; for more links it is the family's slice
through the particle's own shape.

Why: in clutter the folds of :mod:`pfik.ik.proposals.fold` from a start pose
give the few solutions next to that start (one joint folds, the base swings),
and when those collide -- a target at the end of a narrow slot, say -- the
filter keeps proposing them. These samples cover the family instead: each
cloud's rows get *stratified* values :math:`u_k = (k + U_k) / K` (``K`` rows,
``U_k`` uniform), mapped onto the two arcs of :math:`\alpha` times the two
elbows (:math:`u < 1/2`: last joint at :math:`+\arccos`, elbow up; else
down), so one batch of particles is spread evenly, in the base heading, over
all the exact solutions, and one collision-checker call tests them together.
A free stretch of measure ``f`` of the whole family is hit by each batch with
probability about ``min(1, K f)``. Joint limits are not part of the family:
the predict stage clips a sampled pose into them, and it may then miss the
target. This is an engineering addition to the paper's filter, not part of
it; the ``"pfik"`` preset uses it in clutter only, while a cloud is far from
its target (:func:`pfik.ik.presets.compose`).

Examples
--------
>>> import numpy as np
>>> from pfik import Chain
>>> from pfik.ik.proposals import SelfMotion, view_of
>>> arm = Chain([1.0, 0.8, 0.6])
>>> theta = np.zeros((8, 3))
>>> view = view_of(theta, arm.kinematics(theta), 0j, 1.2 + 0.9j, arm.reach)
>>> move = SelfMotion()(view, np.arange(8), np.random.default_rng(0))
>>> poses = theta + move.steps
>>> bool(np.abs(arm.kinematics(poses).end_effector - (1.2 + 0.9j)).max() < 1e-12)
True
>>> np.unique(np.round(poses[:, 0], 3)).size  # eight different base headings
8
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from pfik.ik.proposals.base import FloatArray, IntArray, Move, Proposal, View
from pfik.ik.proposals.fold import turn_to

__all__ = ["SelfMotion", "self_motion_steps", "stratified", "sweep_levels"]


def stratified(view: View, rows: IntArray, jitter: FloatArray) -> FloatArray:
    """Values in ``[0, 1)`` spread evenly over the rows of each cloud: ``(rank + jitter) / count``.

    ``jitter`` ``(k,)`` is uniform in ``[0, 1)``; ``rows`` are sorted (as the
    predict stage hands them over), so a cloud's rows are contiguous.
    """
    k = rows.size
    if view.group is None:
        return (np.arange(k) + jitter) / max(k, 1)
    group = view.group[rows]
    counts = np.bincount(group)
    first = np.cumsum(counts) - counts
    return (np.arange(k) - first[group] + jitter) / counts[group]


def self_motion_steps(view: View, rows: IntArray, u: FloatArray) -> tuple[NDArray[np.bool_], FloatArray]:
    """Steps ``(k, n)`` putting particles ``rows`` at the points ``u`` ``(k,)`` of their family.

    ``u`` in ``[0, 1)`` runs over the two arcs of the base turn times the two
    elbows (module docstring). Returns where the wrist can be brought in
    range (False: the target is out of reach of the particle's shape, zero
    step) and the steps, radians.
    """
    k, m = rows.size, view.theta.shape[1]
    steps = np.zeros((k, m))
    if m < 2:
        return np.zeros(k, dtype=bool), steps
    r = view.r[rows]
    t = view.to_target[rows]
    a_vec = r[:, m - 2] - r[:, m - 1]  # link n-2, wrist to elbow
    v = r[:, m - 1]  # link n-1, elbow to end-effector
    a, b = np.abs(a_vec), np.abs(v)
    p = view.rel[rows] - r[:, m - 2]  # the wrist seen from the base (0 for two links)
    at, ap = np.abs(t), np.abs(p)
    denom = 2.0 * at * ap
    s2 = at * at + ap * ap
    near, far = s2 - (a - b) ** 2, s2 - (a + b) ** 2  # c_+ and c_- times denom
    flat = denom <= 1e-12 * view.reach**2
    if flat.any():  # wrist on the base (two links) or target on it: any alpha, if any
        ok = np.where(flat, (near >= 0.0) & (far <= 0.0), (far <= denom) & (near >= -denom))
        safe = np.where(flat, 1.0, denom)
        c_plus, c_minus = np.where(flat, 1.0, near / safe), np.where(flat, -1.0, far / safe)
        direction = np.where(flat, 1.0, t * p.conj())
    else:
        ok = (far <= denom) & (near >= -denom)
        c_plus, c_minus = near / denom, far / denom
        direction = t * p.conj()
    a_lo = np.arccos(np.maximum(np.minimum(c_plus, 1.0), -1.0))  # (np.clip costs more)
    a_hi = np.arccos(np.maximum(np.minimum(c_minus, 1.0), -1.0))
    piece = np.minimum((4.0 * u).astype(np.intp), 3)  # which arc (+-alpha), which elbow
    alpha = a_lo + (4.0 * u - piece) * (a_hi - a_lo)
    alpha[piece % 2 == 1] *= -1.0
    turn = np.exp(1j * alpha) * direction / np.abs(direction)  # e^{i Delta}
    d = t - p * turn  # from the wrist after the base turn to the target
    # The elbow: the fold's law of cosines about the wrist (turn_to clips its
    # cosine: at the ends of the arcs |d| is a + b or |a - b| up to rounding,
    # and the clipped turn is the exact one). turn_to's ``other`` picks the
    # smaller or the larger turn from the present elbow angle psi, so the new
    # elbow angle is sign(psi) * other * acos(k): ``other = branch * sign(psi)``
    # gives the elbow ``branch * acos(k)``, the same for every particle
    # (sign(psi) is that of pv.imag, computed as turn_to does: arctan2 keeps
    # the sign of its y, and a straight elbow's psi is +-0 by rounding).
    x, vt = r[:, m - 2] * turn, v * turn
    pv = (x - vt).conj() * vt
    other = np.copysign(1.0, pv.imag)
    other[piece >= 2] *= -1.0
    elbow, _, x2 = turn_to(x, vt, (d * d.conj()).real, other)
    wrist = d * x2.conj()  # then the wrist joint's swing onto the target
    steps[:, 0] = np.arctan2(turn.imag, turn.real)  # (two links: the swing below undoes it)
    steps[:, m - 2] += np.arctan2(wrist.imag, wrist.real)
    steps[:, m - 1] += elbow
    if not ok.all():
        steps[~ok] = 0.0
    return ok, steps


_LEVELS: dict[tuple[int, int], list[IntArray]] = {}


def sweep_levels(n: int, first: int) -> list[IntArray]:
    """The points ``0`` to ``n - 1`` of an even sweep of the family in nested levels, coarse to fine.

    Level 0 is every ``n / first``-th point (a power of two) from the middle
    of the first ``n / first``, level 1 the points halfway between those, and
    each later level the points halfway between all before it: levels
    ``0 .. L`` are an even grid of ``first * 2^L`` points, so a free stretch
    of a fraction ``f`` of the family is hit by then once
    ``f >= 1 / (first * 2^L)``. Stage 0 checks its sweep in this order
    (:mod:`pfik.ik.direct`). Read-only arrays, computed once per ``(n, first)``.

    >>> [level.tolist() for level in sweep_levels(8, 2)]
    [[2, 6], [0, 4], [1, 3, 5, 7]]
    """
    if (n, first) not in _LEVELS:
        step = n // first
        k = np.arange(n)
        levels = [k[step // 2::step], k[::step]] if step > 1 else [k]
        s = step // 2
        while s >= 2:
            levels.append(k[s // 2::s])
            s //= 2
        for level in levels:
            level.setflags(write=False)
        _LEVELS[n, first] = levels
    return _LEVELS[n, first]


@dataclass(frozen=True)
class SelfMotion:
    """Stratified samples of the self-motion family, as a proposal (see the module docstring).

    Parameters
    ----------
    otherwise : Proposal or None
        ``None``: every row samples the family (a zero step where the target
        is out of reach of its shape). Otherwise the rows that do not sample
        -- those of clouds near the target (``far``), the ``1 - share`` of
        the others left to it, and the ones out of reach -- take this
        proposal (in pfik's preset the :class:`~pfik.ik.proposals.Guided` move).
    share : float
        Fraction in ``(0, 1]`` of the far rows that sample the family. Default 1.
    far : float
        Rows of a cloud whose particles are all farther than ``far * reach``
        from the target may sample; in a cloud with a particle nearer, every
        row is left to ``otherwise``, so that a cloud on its way to the
        target (the planner's small stages, from a pose next to it) keeps the
        motion that stays near its start. Default 0: all rows.

    Examples
    --------
    >>> import numpy as np
    >>> from pfik import Chain
    >>> from pfik.ik.proposals import Guided, SelfMotion, view_of
    >>> arm = Chain([1.0, 0.8, 0.6])
    >>> theta = np.zeros((4, 3))
    >>> view = view_of(theta, arm.kinematics(theta), 0j, 1.0 + 1.0j, arm.reach)
    >>> mixed = SelfMotion(otherwise=Guided(), share=0.5, far=0.2)
    >>> move = mixed(view, np.arange(4), np.random.default_rng(1))
    >>> bool(np.abs(arm.kinematics(theta + move.steps).end_effector - (1 + 1j)).max() < 1e-9)
    True
    """

    otherwise: Proposal | None = None
    share: float = 1.0
    far: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.share) and 0.0 < self.share <= 1.0):
            raise ValueError(f"self_motion: expected a share in (0, 1], got {self.share!r}")
        if not (np.isfinite(self.far) and self.far >= 0):
            raise ValueError(f"far: expected a fraction of the reach >= 0, got {self.far!r}")

    def __call__(self, view: View, rows: IntArray, rng: np.random.Generator) -> Move:
        if self.otherwise is None:
            ok, steps = self_motion_steps(view, rows, stratified(view, rows, rng.random(rows.size)))
            return Move(rows, steps)
        limit = self.far * view.reach
        if view.group is None:
            if view.e.min() <= limit:  # a particle is near: the cloud is on its way
                return self.otherwise(view, rows, rng)
            pick = np.ones(rows.size, dtype=bool)
        else:
            # (a batch's clouds are contiguous blocks of equal size)
            pick = (view.e.reshape(-1, view.theta.shape[0] // (view.group[-1] + 1)).min(axis=1)
                    > limit)[view.group[rows]]
        if self.share < 1.0:
            pick &= rng.random(rows.size) < self.share
        if not np.count_nonzero(pick):
            return self.otherwise(view, rows, rng)
        mine = rows[pick]
        ok, steps = self_motion_steps(view, mine, stratified(view, mine, rng.random(mine.size)))
        if mine.size == rows.size and ok.all():  # a far cloud of three links: every row
            return Move(rows, steps)
        out = np.zeros((rows.size, view.theta.shape[1]))
        sigma = None
        chosen = pick.nonzero()[0][ok]
        out[chosen] = steps[ok]
        if chosen.size < rows.size:
            left = np.ones(rows.size, dtype=bool)
            left[chosen] = False
            rest = self.otherwise(view, rows[left], rng)
            out[left] = rest.steps
            if rest.sigma is not None:
                sigma = np.zeros(rows.size)
                sigma[left] = rest.sigma
        return Move(rows, out, sigma)
