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
do most of the guided filter's work. Its poses are then checked
in one batch. :func:`rehearsed_order` puts the candidates whose rehearsal is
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

from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pfik.chain import forward_kinematics
from pfik.ik.cloud import FilterSpec, project
from pfik.ik.direct import fold_start
from pfik.ik.feasibility import Feasibility
from pfik.planning.prepare import Candidate
from pfik.planning.result import timer

__all__ = ["DAMPING", "STEPS", "RehearsedOrder", "rehearse", "rehearsed_order"]

FloatArray = NDArray[np.float64]

#: Damped least-squares steps per target (the targets are ``spacing`` apart,
#: so two already land within a small fraction of it).
STEPS = 2

#: The steps' damping factor ``c`` in ``lambda^2 = c |e|^2`` (bold: the step is
#: the least-squares one, damped only near singular poses).
DAMPING = 1e-3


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
    chain = spec.chain
    theta = np.array(initial, dtype=float).reshape(1, chain.n_links)
    aims = np.asarray(targets, dtype=float)
    poses = np.empty((len(aims), chain.n_links))
    for k, aim in enumerate(aims):
        if k == 0:  # from the start, which may be straight or far from its target: fold
            fold = fold_start(spec, Feasibility(chain), theta, aim[None],
                              tolerance=1e-9 * spec.reach)
            if fold.found[0]:
                theta = fold.theta.copy()
                poses[k] = theta[0]
                continue
        for _ in range(STEPS):
            theta = project(theta + _least_squares_step(theta, aim, spec), spec)
        poses[k] = theta[0]
    hit = np.asarray(checker.in_collision(poses), dtype=bool)
    return int(hit.argmax()) if hit.any() else len(aims)


def _least_squares_step(theta: FloatArray, aim: FloatArray, spec: FilterSpec) -> FloatArray:
    """One damped least-squares step ``(1, n)`` of pose ``theta`` ``(1, n)`` towards ``aim``.

    ``J^T (J J^T + lambda^2 I)^-1 e`` with ``lambda^2 = DAMPING |e|^2`` (the
    Jacobian's columns are ``i (x_n - x_j)``, :meth:`pfik.chain.Kinematics.offsets`):
    the step of :func:`pfik.ik.proposals.dls.dls_steps` (no swing) for one pose,
    with the 2 x 2 system solved in Python scalars. Through ``view_of`` and
    ``dls_steps`` a rehearsal took 5.5 ms instead of 2.9 ms (the 120 of
    ``benchmarks/hard.py``'s and ``plan.py``'s scenes that have one), with the
    same orderings; ``tests/test_rehearsal.py`` checks the two steps agree.
    """
    kin = forward_kinematics(theta, spec.chain.lengths, spec.base)
    r = kin.offsets()[0]
    jx, jy = -r.imag, r.real  # i r: the end-effector's velocity per joint
    e = complex(aim[0], aim[1]) - complex(kin.joints[0, -1])
    # The 2 x 2 system in closed form; the floor keeps it invertible on the target.
    lam2 = DAMPING * (e.real * e.real + e.imag * e.imag) + 1e-18 * spec.reach**2
    a, b, c = float(jx @ jx) + lam2, float(jx @ jy), float(jy @ jy) + lam2
    det = a * c - b * b
    y0, y1 = (c * e.real - b * e.imag) / det, (a * e.imag - b * e.real) / det
    return (jx * y0 + jy * y1)[None]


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
