"""A rehearsal of each candidate path: try first the paths the arm can follow (issue 18).

The paper follows the candidate paths shortest first. Two paths of nearly the
same length can differ in what they ask of the arm's body, though: the way
the arm curls is settled by its first folds and then kept, since turning it
over would take the end-effector far out, and an obstacle the path passes on
the wrong side of that curl stops the arm. In :func:`pfik.passages.hairpin`
the shortest path runs under a bar with the body curled over it; the filter
follows it for 30 of its 40 targets, jams, and only then tries the path over
the bar, which the same curl follows to the goal.

:func:`rehearse` follows a path once, cheaply and deterministically, with no
collision test on the way: the closed-form fold of stage 0
(:func:`pfik.ik.direct.fold_start`) where the start is far from its target or
straight, then damped least-squares steps from the last pose, the moves that
do most of the guided filter's work. Its poses are checked :data:`CHECK_CHUNK`
at a time, in order, up to the first in collision: the answer is one batch's,
but the checker's arrays stay small (a rehearsal of all a path's targets at
once set a plan's peak memory) and a path that jams early is not rehearsed
further. :func:`rehearsed_order` puts the candidates whose rehearsal is
free first, each group in order of length; :class:`RehearsedOrder`, which
the planner uses, rehearses a candidate only when that order is read as far
as it. A rehearsal is only a forecast:
every candidate is still followed by the filter, with every pose and motion
checked, so the order changes the time a plan takes, never what it may return.
The planner rehearses with ``method="pfik"``; the paper's method keeps the
paper's order.

Units: scene units, radians.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator, Sequence
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from pfik.chain import joints_one
from pfik.ik.cloud import FilterSpec, FloatArray
from pfik.ik.direct import fold_start
from pfik.ik.feasibility import Feasibility
from pfik.planning.prepare import Candidate
from pfik.planning.result import timer

__all__ = ["CHECK_CHUNK", "DAMPING", "STEPS", "RehearsedOrder", "rehearse", "rehearsed_order"]

_TWO_PI = 2.0 * math.pi

#: Damped least-squares steps per target (the targets are ``spacing`` apart,
#: so two already land within a small fraction of it).
STEPS = 2

#: The steps' damping factor ``c`` in ``lambda^2 = c |e|^2`` (bold: the step is
#: the least-squares one, damped only near singular poses).
DAMPING = 1e-3

#: Poses stepped, then checked for collision in one call, at a time.
CHECK_CHUNK = 16


def rehearse(spec: FilterSpec, initial: ArrayLike, targets: ArrayLike, checker: Any) -> int:
    """How far a rehearsal of ``targets`` ``(m, 2)`` from pose ``initial`` gets free.

    Returns the index of its first pose that ``checker`` finds in collision,
    ``m`` when there is none. ``spec`` gives the chain and its joint limits
    (a filter's :attr:`~pfik.ik.ParticleFilterIK.spec`). Draws nothing: the first
    target is reached by stage 0's fold where it applies, every target by
    :data:`STEPS` damped least-squares steps.

    Examples
    --------
    >>> import numpy as np
    >>> import pfik
    >>> from pfik.collision import CollisionChecker
    >>> from pfik.ik import ParticleFilterIK
    >>> scene = pfik.load_scene("gap")
    >>> spec = ParticleFilterIK(scene.chain).spec
    >>> targets = pfik.planning.prepare(scene, rng=0).followable[0].targets
    >>> rehearse(spec, scene.initial, targets, CollisionChecker.from_scene(scene)) == len(targets)
    True
    """
    aims = np.asarray(targets, dtype=float)
    poses = _poses(spec, initial, aims)
    for lo in range(0, len(aims), CHECK_CHUNK):
        chunk = np.array(list(itertools.islice(poses, CHECK_CHUNK)))
        hit = np.asarray(checker.in_collision(chunk), dtype=bool)
        if hit.any():
            return lo + int(hit.argmax())
    return len(aims)


def _poses(spec: FilterSpec, initial: ArrayLike, aims: FloatArray) -> Iterator[list[float]]:
    """The rehearsal's pose at each of ``aims`` in turn (radians), computed as it is read."""
    chain = spec.chain
    theta = np.array(initial, dtype=float).reshape(1, chain.n_links)
    fold = fold_start(spec, Feasibility(chain), theta, aims[:1], tolerance=1e-9 * spec.reach)
    rest = aims
    if fold.found[0]:  # from a start straight or far from its target: fold
        theta = fold.theta
        rest = aims[1:]
        yield theta[0].tolist()
    arm = _Arm.of(spec)
    q = theta[0].tolist()  # the pose in Python scalars: numpy's cost per call would dominate
    for x, y in rest.tolist():
        goal = complex(x, y)
        for _ in range(STEPS):
            q = _least_squares_step(q, goal, arm)
        yield q


class _Arm(NamedTuple):
    """What a rehearsal step needs of the chain, as Python scalars."""

    lengths: list[float]
    base: complex
    floor: float  # keeps the 2 x 2 system invertible on the target (scene units squared)
    limits: list[tuple[float, float]] | None

    @classmethod
    def of(cls, spec: FilterSpec) -> _Arm:
        limits = None if spec.limits is None else [(lo, hi) for lo, hi in spec.limits.tolist()]
        return cls(spec.chain.lengths.tolist(), spec.base, 1e-18 * spec.reach**2, limits)


def _least_squares_step(q: list[float], aim: complex, arm: _Arm) -> list[float]:
    """Pose ``q`` (radians) after one damped least-squares step towards ``aim`` (``x + iy``).

    ``J^T (J J^T + lambda^2 I)^-1 e`` with ``lambda^2 = DAMPING |e|^2`` (the
    Jacobian's columns are ``i (x_n - x_j)``, :meth:`pfik.chain.Kinematics.offsets`):
    the step of :func:`pfik.ik.proposals.dls.dls_steps` (no swing) for one pose,
    with the 2 x 2 system solved in closed form, then wrapped to ``[-pi, pi)``
    and clipped into the joint limits as :func:`pfik.ik.cloud.project` does.
    All in Python scalars (:func:`pfik.chain.joints_one`), where numpy's cost
    per call is most of the work: a rehearsal of a ``clutter4`` path (46 targets
    on average, ``benchmarks/plan.py``) took 3.2 ms with numpy calls on one
    pose, and takes 1.3 ms so. ``tests/test_rehearsal.py`` checks the steps agree.
    """
    joints = joints_one(q, arm.lengths, arm.base)
    tip = joints[-1]
    e = aim - tip
    lam2 = DAMPING * (e.real * e.real + e.imag * e.imag) + arm.floor
    a = b = c = 0.0
    cols = []
    for x in joints[:-1]:
        r = tip - x
        jx, jy = -r.imag, r.real  # i r: the end-effector's velocity per joint
        a += jx * jx
        b += jx * jy
        c += jy * jy
        cols.append((jx, jy))
    a += lam2
    c += lam2
    det = a * c - b * b
    y0, y1 = (c * e.real - b * e.imag) / det, (a * e.imag - b * e.real) / det
    out = [(t + (jx * y0 + jy * y1) + math.pi) % _TWO_PI - math.pi for t, (jx, jy) in zip(q, cols)]
    if arm.limits is not None:
        out = [min(max(t, lo), hi) for t, (lo, hi) in zip(out, arm.limits)]
    return out


def rehearsed_order(candidates: Sequence[Candidate], spec: FilterSpec, initial: ArrayLike,
                    checker: Any) -> tuple[Candidate, ...]:
    """``candidates`` with those whose rehearsal (:func:`rehearse`) is free first.

    Both groups keep their order (shortest first). With fewer than two
    candidates nothing is rehearsed. :class:`RehearsedOrder` gives the same
    order, rehearsing only as far as it is read.
    """
    return tuple(RehearsedOrder(candidates, spec, initial, checker))


class RehearsedOrder:
    """The order of :func:`rehearsed_order`, each candidate rehearsed only when it is needed.

    Iterating gives the candidates in that order; the ``k``-th is known once the
    candidates before the ``k``-th free one are rehearsed (or all of them, for
    the candidates whose rehearsal collides, which come last). The planner
    stops at the first path it marks, so when the shortest path's rehearsal
    is free -- on most scenes -- the others are never rehearsed. Iterating
    again replays what is known.

    Parameters
    ----------
    candidates : sequence of Candidate
        Shortest first, as :func:`pfik.planning.prepare` gives them.
    spec, initial, checker
        As for :func:`rehearse`.
    timings : dict, optional
        Seconds spent rehearsing are added to its ``"rehearsal"`` entry.

    Examples
    --------
    >>> import pfik
    >>> from pfik.collision import CollisionChecker
    >>> from pfik.ik import ParticleFilterIK
    >>> scene = pfik.passages.hairpin(6)
    >>> followable = pfik.planning.prepare(scene, rng=0).followable
    >>> order = RehearsedOrder(followable, ParticleFilterIK(scene.chain).spec, scene.initial,
    ...                        CollisionChecker.from_scene(scene))
    >>> [c.index for c in order]  # under the bar (0) jams, over it (1) is free
    [1, 0]
    """

    def __init__(self, candidates: Sequence[Candidate], spec: FilterSpec, initial: ArrayLike,
                 checker: Any, timings: dict[str, float] | None = None) -> None:
        self.spec, self.initial, self.checker, self.timings = spec, initial, checker, timings
        self._todo = list(candidates)
        self._order: list[Candidate] = []  # the known places of the order
        self._blocked: list[Candidate] = []  # rehearsed and colliding, in order
        if len(self._todo) < 2:  # one candidate (or none): its place is known
            self._order, self._todo = self._todo, []

    def __iter__(self) -> Iterator[Candidate]:
        k = 0
        while k < len(self._order) or self._advance():
            if k < len(self._order):
                yield self._order[k]
                k += 1

    def _advance(self) -> bool:
        """Rehearse the next candidate (or close the order); False when the order is complete."""
        if self._todo:
            c = self._todo.pop(0)
            with timer(self.timings, "rehearsal"):
                free = rehearse(self.spec, self.initial, c.targets, self.checker) == len(c.targets)
            (self._order if free else self._blocked).append(c)
            return True
        if self._blocked:  # every candidate rehearsed: the colliding ones, last
            self._order += self._blocked
            self._blocked = []
            return True
        return False
