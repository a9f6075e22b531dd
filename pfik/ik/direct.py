r"""Stage 0 of pfik's preset: fold the start pose itself, in closed form, before any cloud.

The ``"pfik"`` preset's guided particles fold when far from the target
(:mod:`pfik.ik.proposals.fold`): turn one joint so that the end-effector is
as far from the base as the target, then swing the base onto it. This stage
does that to the start pose alone when it is farther than ``far * reach``
from its target (scene units), or when its links lie on one line
(:func:`pfik.chain.collinear`: there no damped least-squares step can change
the end-effector's distance to the base). Round 1 folds each joint
``j = 1 .. n-1``, both elbows (two joints at once for a target nearer the
base than one joint can fold), with no random draw; the candidates within
``tolerance`` that pass ``fac()`` are answers, and the one nearest the start
in joint space wins, as in :func:`pfik.ik.best.remember_best`. With a
checker, when all of them fail, round 2 folds bent copies of the start
(joint 1 and the last joint turned by each of :data:`BENDS`; a copy bent at
``j`` is not folded at ``j``, which would repeat round 1), and round 3 sweeps
the start's self-motion family at :data:`SWEEP` evenly spaced points
(:func:`pfik.ik.proposals.self_motion.self_motion_steps`; for three links
every exact solution, one in each ``1 / SWEEP`` of the family).

The checker's cost grows with the poses it is given (about 0.1 ms a call
plus 10 us a pose in the slots of ``benchmarks/_narrow_slots.py``), so the
rounds check in steps: round 2 the nearest first, :data:`CHECK_CHUNK` a call;
round 3 coarse to fine (:func:`~pfik.ik.proposals.self_motion.sweep_levels`:
:data:`SWEEP_FIRST` points, then those halfway between, ..., at most
:data:`SWEEP_CHUNK` a call), up to the first call or level with a free pose,
whose nearest feasible candidate is the answer. In a batch each round and
level is one call for the starts still unanswered. An answered query ends
here with ``iterations = 0`` and no cloud; the others go on to
:func:`pfik.ik.stages.initialise` with ``rng`` untouched, exactly the
filter's. For one start the fold's few numbers are Python scalars
(:func:`~pfik.ik.proposals.fold.turn_to_one`): on a handful of numbers
numpy's overhead per call would be the cost.

Honest accounting: from the zero pose of ``benchmarks/ik.py`` this
closed-form stage -- not the particle filter -- answers nearly every query,
in free space and in clutter (``mean_iterations`` close to 0). The cloud
works where every fold collides or breaks a limit, and on near targets: of
the planner's steps (``reach / 24`` apart) only the first, from a straight
``R_0``, takes this stage. The paper's preset has none (``spec.direct`` is None).

Examples
--------
>>> import numpy as np
>>> import pfik
>>> from pfik.ik import ParticleFilterIK
>>> pf = ParticleFilterIK(pfik.Chain([1.0, 0.8, 0.6]))
>>> hit = fold_start(pf.spec, pf.feasibility, np.zeros((1, 3)), np.array([[1.2, 0.9]]), 1e-6)
>>> bool(hit.found[0]), bool(hit.error[0] < 1e-12), hit.candidates.shape
(True, True, (1, 4, 3))
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from pfik.chain import collinear, collinear_one, forward_kinematics, joints_one
from pfik.ik.cloud import FilterSpec, FloatArray, project
from pfik.ik.feasibility import Feasibility
from pfik.ik.proposals import view_of
from pfik.ik.proposals.fold import OTHER_ELBOW, fold_steps, turn_to, turn_to_one
from pfik.ik.proposals.self_motion import self_motion_steps, sweep_levels

__all__ = ["BENDS", "CHECK_CHUNK", "SWEEP", "SWEEP_CHUNK", "SWEEP_FIRST", "Direct", "fold_start"]

_TWO_PI = 2.0 * np.pi


class Direct(NamedTuple):
    """What :func:`fold_start` found for ``G`` starts (``K = 2 (n - 1)`` candidates each).

    Attributes
    ----------
    found : (G,) ndarray of bool
        A candidate within tolerance passed ``fac()``: the query is answered.
    theta : (G, n) ndarray
        The answer (radians), where found.
    end_effector : (G,) complex ndarray
        Where it puts the end-effector, ``x + iy`` (scene units).
    error : (G,) ndarray
        Its distance to the target, scene units (``inf`` where not found).
    candidates : (G, K, n) ndarray
        Every pose tried (radians), wrapped and clipped into the limits:
        candidate ``c`` folds joint ``j = 1 + c // 2``, the other elbow for odd ``c``.
    chosen : (G,) ndarray of int
        Which candidate is the answer (-1 where none).
    """

    found: NDArray[np.bool_]
    theta: FloatArray
    end_effector: NDArray[np.complex128]
    error: FloatArray
    candidates: FloatArray
    chosen: NDArray[np.intp]


#: Round 2 (when every fold of the start collides): joint 1, and the last
#: joint, of a copy of the start turned by each of these (radians) before folding.
BENDS = np.array([-3.0, -2.0, -1.0, 1.0, 2.0, 3.0, 4.0]) * np.pi / 4

#: Candidates checked for collision per call when one start has many (rounds 1 and 2).
CHECK_CHUNK = 12

#: Round 3 (when the bent copies' folds collide too): exact solutions of the
#: target evenly spread over the start's self-motion family, checked coarse to fine.
SWEEP = 128

#: Round 3's first level: this many of its points, evenly spaced, checked first.
SWEEP_FIRST = 16

#: Round 3: a level of more poses than this is checked this many per call, the nearest first.
SWEEP_CHUNK = 32

_PLAN: dict[int, tuple[NDArray[np.intp], FloatArray, NDArray[np.intp]]] = {}


def _plan(m: int) -> tuple[NDArray[np.intp], FloatArray, NDArray[np.intp]]:
    """For ``m`` joints: the joint ``j`` of each candidate, its elbow (1 the smaller turn,
    -1 the other) and ``arange(K)`` (computed once per ``m``, read-only)."""
    if m not in _PLAN:
        joint = np.repeat(np.arange(1, m), 2)
        plan = (joint, np.tile([1.0, -1.0], m - 1), np.arange(joint.size))
        for a in plan:
            a.setflags(write=False)
        _PLAN[m] = plan
    return _PLAN[m]


_NONE: dict[int, Direct] = {}


def _none(g: int, m: int, candidates: FloatArray | None = None) -> Direct:
    """No answer for ``g`` starts of ``m`` joints (one solve's: shared and read-only)."""
    if g == 1 and candidates is None and m in _NONE:
        return _NONE[m]
    out = Direct(np.zeros(g, dtype=bool), np.full((g, m), np.nan), np.full(g, complex("nan")),
                 np.full(g, np.inf), np.empty((g, 0, m)) if candidates is None else candidates,
                 np.full(g, -1))
    if g == 1 and candidates is None:  # (most solves start near their target: made once)
        for a in out:
            a.setflags(write=False)
        _NONE[m] = out
    return out


def _two_joints(spec: FilterSpec, start: FloatArray, aims: NDArray[np.complex128],
                k: int) -> tuple[NDArray[np.bool_], FloatArray]:
    """Fold steps ``(G K, n)`` with two joints (:func:`~pfik.ik.proposals.fold.fold_steps`),
    for starts where no single joint reaches the target's distance (a target near the base)."""
    g, m = start.shape
    theta = np.repeat(start, k, axis=0)
    kin = forward_kinematics(theta, spec.chain.lengths, spec.base)
    group = None if g == 1 else np.repeat(np.arange(g), k)
    view = view_of(theta, kin, spec.base, np.repeat(aims, k), spec.reach, group)
    u_joint = np.tile(np.repeat((np.arange(m - 1) + 0.5) / (m - 1), 2), g)
    u_elbow = np.tile([0.5 * (1.0 + OTHER_ELBOW), 0.5 * OTHER_ELBOW], g * (m - 1))
    ok, steps = fold_steps(view, np.arange(g * k), u_joint, u_elbow)
    return ok, steps + theta


def _fold_one(start: FloatArray, joints: list[complex], aim: complex, base: complex,
              joint: NDArray[np.intp], cols: NDArray[np.intp]
              ) -> tuple[FloatArray, NDArray[np.bool_], FloatArray] | None:
    """The ``K`` one-joint folds ``(1, K, n)`` of one start (``joints``: its joint positions),
    where they fold ``(1, K)`` and their squared joint-space steps ``(1, K)`` (radians^2);
    ``None`` when no joint can fold."""
    x, to_target = joints[-1] - base, aim - base
    d2 = to_target.real**2 + to_target.imag**2
    deltas, swings, oks, dists = [], [], [], []
    for j in range(1, len(joints) - 1):
        v = joints[-1] - joints[j]
        for other in (1.0, -1.0):
            delta, ok, after = turn_to_one(x, v, d2, other)
            turn = to_target * after.conjugate()
            swing = math.atan2(turn.imag, turn.real)
            wrapped = (delta + math.pi) % _TWO_PI - math.pi
            deltas.append(delta)
            swings.append(swing)
            oks.append(ok)
            dists.append(wrapped * wrapped + swing * swing)
    if not any(oks):
        return None
    cand = start.repeat(joint.size, axis=0)
    cand[cols, joint] += deltas
    cand[:, 0] += swings
    return cand[None], np.array([oks]), np.array([dists])


def _fold_many(start: FloatArray, joints: NDArray[np.complex128], aims: NDArray[np.complex128],
               base: complex, joint: NDArray[np.intp], elbow: FloatArray,
               cols: NDArray[np.intp]) -> tuple[FloatArray, NDArray[np.bool_]]:
    """:func:`_fold_one` of ``G`` starts at once, in numpy."""
    ee0 = joints[:, -1:]
    to_target = aims[:, None] - base
    delta, ok, x = turn_to(ee0 - base, ee0 - joints[:, joint],
                           to_target.real**2 + to_target.imag**2, elbow)
    turn = to_target * x.conj()
    cand = np.repeat(start[:, None, :], joint.size, axis=1)  # (G, K, n)
    cand[:, cols, joint] += delta
    cand[:, :, 0] += np.arctan2(turn.imag, turn.real)
    return cand, ok


def _answer(spec: FilterSpec, feasibility: Feasibility, start: FloatArray, cand: FloatArray,
            ok: NDArray[np.bool_], aims: complex | NDArray[np.complex128], tolerance: float,
            dist: FloatArray | None = None, levels: list[NDArray[np.intp]] | None = None,
            chunk: int = CHECK_CHUNK) -> Direct:
    """Of candidates ``(G, K, n)`` (``ok``: where they fold), the feasible one within
    ``tolerance`` nearest each start (``dist``: squared joint-space steps, when known).

    ``levels`` (column indices, None: all in one): the candidates are checked
    for collision level by level, each start's until a level holds a free one,
    whose nearest is the answer (see :func:`_free`).
    """
    g, _, m = cand.shape
    lengths, base = spec.chain.lengths, spec.base
    cand = project(cand, spec)
    kin = forward_kinematics(cand, lengths, base)
    ee = kin.joints[..., -1]
    err = np.abs(ee - aims)
    good = err <= tolerance
    good &= ok
    # (np.count_nonzero: a fraction of the cost of .any() on these tiny arrays)
    if not np.count_nonzero(good):
        return _none(g, m, cand)
    if dist is None:
        delta = cand - start[:, None, :]
        delta += np.pi
        delta %= _TWO_PI
        delta -= np.pi
        delta *= delta
        dist = np.add.reduce(delta, axis=2)
    if not feasibility.free_space:
        good &= feasibility.cheap(cand, kin)
        if feasibility.checker is not None and np.count_nonzero(good):
            good = _free(feasibility, cand, good, dist, levels, chunk)
    dist[~good] = np.inf
    chosen = dist.argmin(axis=1)
    if g == 1:
        c = int(chosen[0])
        if not good[0, c]:
            return _none(g, m, cand)
        return Direct(good[:, c], cand[:, c], ee[:, c], err[:, c], cand, chosen)
    rows = np.arange(g)
    found = good[rows, chosen]
    return Direct(found, np.where(found[:, None], cand[rows, chosen], np.nan),
                  np.where(found, ee[rows, chosen], complex("nan")),
                  np.where(found, err[rows, chosen], np.inf), cand, np.where(found, chosen, -1))


def _free(feasibility: Feasibility, cand: FloatArray, good: NDArray[np.bool_], dist: FloatArray,
          levels: list[NDArray[np.intp]] | None, chunk: int) -> NDArray[np.bool_]:
    """Which of the candidates ``good`` ``(G, K)`` are checked and free of collision.

    Level by level (``levels``: column indices; None: one level of all), each
    start's until a level holds a free candidate: the later ones cannot give
    the answer. For one start, a level of more than ``chunk`` is checked the
    nearest first, ``chunk`` per call, up to the first call with a free one
    (those after it cannot be nearer). Unchecked candidates come back False.
    """
    free = np.zeros_like(good)
    if good.shape[0] == 1:  # one start (a solve): the nearest first, up to the first free one
        for cols in (None,) if levels is None else levels:
            at = good[0].nonzero()[0] if cols is None else cols[good[0, cols]]
            if at.size > chunk:
                at = at[np.argsort(dist[0, at], kind="stable")]
            for lo in range(0, at.size, chunk):
                part = at[lo:lo + chunk]
                ok = ~feasibility.collides(cand[0, part])
                free[0, part] = ok
                if np.count_nonzero(ok):
                    return free
        return free
    pending = np.ones(good.shape[0], dtype=bool)
    for cols in (None,) if levels is None else levels:  # a batch: each level in one call
        rows, at = (good if cols is None else good[:, cols] & pending[:, None]).nonzero()
        if cols is not None:
            at = cols[at]
        free[rows, at] = ~feasibility.collides(cand[rows, at])
        pending &= ~np.logical_or.reduce(free, axis=1)
        if not np.count_nonzero(pending):
            break
    return free


def _bent(spec: FilterSpec, feasibility: Feasibility, start: FloatArray,
          aims: NDArray[np.complex128], tolerance: float) -> Direct:
    """Round 2: the folds of bent copies of each start (joint 1 or the last turned by each
    of ``BENDS``), for starts whose own folds all failed (collided, mostly).

    A copy bent at joint ``j`` is not folded at ``j`` again: that fold sets
    joint ``j`` afresh and gives round 1's pose (both elbows), known to fail.
    """
    g, m = start.shape
    joint, elbow, cols = _plan(m)
    bend = [1, m - 1] if m > 2 else [1]
    b = len(bend) * len(BENDS)
    copies = np.repeat(start, b, axis=0).reshape(g, b, m)
    for i, j in enumerate(bend):
        copies[:, i * len(BENDS):(i + 1) * len(BENDS), j] += BENDS
    copies = copies.reshape(g * b, m)
    joints = forward_kinematics(copies, spec.chain.lengths, spec.base).joints
    aim = np.repeat(aims, b)
    cand, ok = _fold_many(copies, joints, aim, spec.base, joint, elbow, cols)
    k = joint.size
    lost = np.logical_not(np.logical_or.reduce(ok, axis=1))
    if m > 2 and np.count_nonzero(lost):  # a target near the base: two joints
        ok2, steps = _two_joints(spec, copies[lost], aim[lost], k)
        cand[lost], ok[lost] = steps.reshape(-1, k, m), ok2.reshape(-1, k)
    keep = joint[None, :] != np.repeat(bend, len(BENDS))[:, None]  # (B, K): the new folds
    cand, ok = cand.reshape(g, b, k, m)[:, keep], ok.reshape(g, b, k)[:, keep]
    return _answer(spec, feasibility, start, cand, ok, aims[:, None], tolerance)


def _swept(spec: FilterSpec, feasibility: Feasibility, start: FloatArray,
           aims: NDArray[np.complex128], tolerance: float) -> Direct:
    """Round 3: :data:`SWEEP` exact solutions spread evenly over each start's family.

    The self-motion family of :mod:`pfik.ik.proposals.self_motion` at the
    midpoints ``u = (k + 1/2) / SWEEP`` (no random draw), checked coarse to
    fine (:func:`~pfik.ik.proposals.self_motion.sweep_levels`; module docstring).
    """
    g, m = start.shape
    # Every point of a family starts from the same pose: one view row per
    # start, read SWEEP times (the same numbers as SWEEP copies, at a
    # fraction of the arrays).
    kin = forward_kinematics(start, spec.chain.lengths, spec.base)
    view = view_of(start, kin, spec.base, aims, spec.reach)
    u = np.tile((np.arange(SWEEP) + 0.5) / SWEEP, g)
    ok, steps = self_motion_steps(view, np.repeat(np.arange(g), SWEEP), u)
    cand = (np.repeat(start, SWEEP, axis=0) + steps).reshape(g, SWEEP, m)
    return _answer(spec, feasibility, start, cand, ok.reshape(g, SWEEP), aims[:, None],
                   tolerance, levels=sweep_levels(SWEEP, SWEEP_FIRST), chunk=SWEEP_CHUNK)


def fold_start(
    spec: FilterSpec,
    feasibility: Feasibility,
    start: FloatArray,
    target: FloatArray,
    tolerance: float,
    far: float = 0.2,
) -> Direct:
    """Stage 0: the closed-form folds of each start ``(G, n)`` towards its target ``(G, 2)``.

    Only starts farther than ``tolerance`` from their target, and farther
    than ``far * reach`` or with their links on one line, are folded (the
    others get ``found = False``). Draws nothing. See the module docstring.
    """
    g, m = start.shape
    if m < 2:
        return _none(g, m)
    joint, elbow, cols = _plan(m)
    k = joint.size
    lengths, base = spec.chain.lengths, spec.base
    reach = max(far * spec.reach, tolerance)
    dist = None
    if g == 1:  # one solve: Python scalars for the fold's few numbers
        aim = complex(target[0, 0], target[0, 1])
        points = joints_one(start[0].tolist(), lengths.tolist(), base)  # (the kernel's bits)
        gap = abs(aim - points[-1])
        if not (gap > reach or (gap > tolerance and collinear_one(points))):
            return _none(g, m)
        aims = np.array([aim])
        one = _fold_one(start, points, aim, base, joint, cols)
        if one is None:
            cand, ok = _fold_many(start, np.array([points]), aims, base, joint, elbow, cols)
        else:
            cand, ok, dist = one
        far_clouds = None
    else:
        joints = forward_kinematics(start, lengths, base).joints
        aims = target[:, 0] + 1j * target[:, 1]
        gap = np.abs(aims - joints[:, -1])
        far_clouds = (gap > reach) | ((gap > tolerance) & collinear(joints))
        if not np.count_nonzero(far_clouds):
            return _none(g, m)
        cand, ok = _fold_many(start, joints, aims, base, joint, elbow, cols)
        ok &= far_clouds[:, None]
    if dist is None:
        lost = np.logical_not(np.logical_or.reduce(ok, axis=1))
        if m > 2 and np.count_nonzero(lost):  # no single joint reaches the target's distance
            ok2, steps = _two_joints(spec, start[lost], aims[lost], k)
            cand[lost], ok[lost] = steps.reshape(-1, k, m), ok2.reshape(-1, k)
    hit = _answer(spec, feasibility, start, cand, ok, aims[:, None], tolerance, dist)
    if feasibility.checker is None:
        return hit
    again = ~hit.found if far_clouds is None else far_clouds & ~hit.found
    if not np.count_nonzero(again):
        return hit
    # Every fold of the start collides: try bent copies of it before any cloud.
    rows = again.nonzero()[0]
    hit = _merge(hit, rows, _bent(spec, feasibility, start[rows], aims[rows], tolerance))
    again &= ~hit.found
    if m >= 3 and np.count_nonzero(again):
        # The bent copies' folds collide too: sweep the family itself before any cloud.
        rows = again.nonzero()[0]
        hit = _merge(hit, rows, _swept(spec, feasibility, start[rows], aims[rows], tolerance))
    return hit


def _merge(hit: Direct, rows: NDArray[np.intp], more: Direct) -> Direct:
    """``hit`` with the answers of a later round ``more`` for its starts ``rows``.

    The later round's candidates are appended after ``hit``'s (so ``chosen``
    still indexes ``candidates``).
    """
    g, k, m = hit.candidates.shape
    chosen = np.where(more.found, more.chosen + k, -1)
    if g == 1:  # one solve (rows is [0]): the later round's answer as it is
        return more._replace(candidates=np.concatenate((hit.candidates, more.candidates), axis=1),
                             chosen=chosen)
    cand = np.concatenate((hit.candidates, np.full((g, more.candidates.shape[1], m), np.nan)),
                          axis=1)
    cand[rows, k:] = more.candidates
    found, theta, ee, error, picked = (hit.found.copy(), hit.theta.copy(),
                                       hit.end_effector.copy(), hit.error.copy(),
                                       hit.chosen.copy())
    found[rows], theta[rows], ee[rows], error[rows] = (more.found, more.theta, more.end_effector,
                                                       more.error)
    picked[rows] = chosen
    return Direct(found, theta, ee, error, cand, picked)
