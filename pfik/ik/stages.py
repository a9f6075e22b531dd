"""The five stages of the paper's particle filter (section 4), as pure functions.

Each stage takes a :class:`~pfik.ik.cloud.Cloud`, the filter's fixed
:class:`~pfik.ik.cloud.FilterSpec` and, when it draws, an explicit ``rng``
(a :class:`numpy.random.Generator`), and returns a new cloud; nothing is
changed in place and nothing is remembered between calls. So

>>> import numpy as np
>>> import pfik
>>> from pfik.ik import ParticleFilterIK, stages
>>> pf = ParticleFilterIK(pfik.Chain([1.0, 0.8, 0.6]), direct=False)
>>> spec, fac, target = pf.spec, pf.feasibility, np.array([1.2, 0.9])
>>> rng = np.random.default_rng(0)
>>> cloud = stages.initialise(spec, fac, np.zeros((1, 3)), target[None], 1e-6, rng)
>>> cloud = stages.predict(cloud, spec, target[None], rng)
>>> cloud = stages.weights(cloud, spec, fac, target[None], 1e-6)
>>> cloud.best_error <= 1e-6  # done: the fold put a particle on the target
array([ True])

is exactly what ``pf.solve(target, tolerance=1e-6, rng=0)`` does (its loop,
:meth:`pfik.ik.ParticleFilterIK.solve`, is these calls). The ``"pfik"``
preset (``direct`` on) first calls stage 0, :func:`fold_start`, which draws
nothing, and would have answered this far target by itself:

>>> hit = stages.fold_start(spec, fac, np.zeros((1, 3)), target[None], 1e-6)
>>> hit.found
array([ True])

Every stage works on ``G`` clouds at once, one per target (``G = 1`` for
one solve), so a batch of targets costs a few numpy calls per stage, not a
few per target: arrays have a leading axis ``G`` (see :class:`~pfik.ik.cloud.Cloud`),
targets are ``(G, 2)`` (scene units) and starts ``(G, n)`` (radians).

0. :func:`fold_start` (pfik's preset only, :mod:`pfik.ik.direct`) -- the
   closed-form folds of the start pose itself, no draw; a query it answers
   ends there, before any cloud;
1. :func:`initialise` -- ``N`` particles around the start ``R_0``;
2. :func:`predict` (exploration) -- every particle moves by one of the
   filter's proposals (:mod:`pfik.ik.proposals`);
3. :func:`weights` (weight calculation) -- proximity to the target times
   ``fac()``, and the best feasible particle so far;
4. :func:`resample` (position estimation / selection) -- filterpy's scheme
   when the effective sample size is low;
5. :func:`mutate` -- zero-weight particles replaced by perturbed clones of
   heavy ones; a wholly infeasible cloud regenerated, a stuck one re-spread.

:func:`estimate` reads the answer: the best *feasible* particle seen, never
a weighted mean of angles, which could itself collide.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from pfik.chain import Kinematics, forward_kinematics
from pfik.ik.best import ONE_FALSE, ONE_TRUE, all_true, remember_best, set_best
from pfik.ik.cloud import Cloud, FilterSpec, FloatArray, project, wrap_exact
from pfik.ik.direct import fold_start
from pfik.ik.feasibility import Feasibility
from pfik.ik.mutation import replace_zero_weights, respread
from pfik.ik.proposals import view_of
from pfik.ik.resampling import resample as filterpy_resample

__all__ = ["estimate", "fold_start", "initialise", "mutate", "predict", "resample", "weights"]

BoolArray = NDArray[np.bool_]


def _points(target: FloatArray) -> NDArray[np.complex128]:
    """Targets ``(G, 2)`` as complex numbers ``(G,)``."""
    if target.dtype == np.float64 and target.flags.c_contiguous:
        return target.view(np.complex128)[:, 0]  # (x, y) pairs are x + iy already: no copy
    return target[:, 0] + 1j * target[:, 1]


def _fk(theta: FloatArray, spec: FilterSpec) -> Kinematics:
    return forward_kinematics(theta, spec.chain.lengths, spec.base)


def _kinematics(cloud: Cloud, spec: FilterSpec) -> Kinematics:
    return cloud.kinematics if cloud.kinematics is not None else _fk(cloud.particles, spec)


# -- stage 1 ------------------------------------------------------------------------
def initialise(
    spec: FilterSpec,
    feasibility: Feasibility,
    start: FloatArray,
    target: FloatArray | None,
    tolerance: float,
    rng: np.random.Generator,
    *,
    defer: bool = True,
) -> Cloud:
    """Stage 1: ``N`` particles around each start, equal weights; the start as a first estimate.

    Particle 0 is the start itself (wrapped, clipped to the limits); the
    others are the start plus Gaussian noise of width ``sigma`` radians in
    every joint. A feasible start is the estimate to beat, so a solve never
    ends farther from the target than where it began. Only the joint limits
    and ``B`` are tested here; a start that also needs the collision checker
    is checked with the first batch of particles (``defer``), unless it is
    already within ``tolerance`` of its target (scene units). Without a
    ``target`` (stepping by hand, before the first weighting), a start that
    passes the limits and ``B`` waits for the first :func:`weights`.
    """
    g, m = start.shape
    n = spec.n_particles
    cloud = project(start[:, None, :] + spec.sigma * rng.standard_normal((g, n, m)), spec)
    inside = bool(((start >= -np.pi) & (start < np.pi)).all())
    first = start if inside else wrap_exact(start)
    if spec.limits is not None:
        first = np.clip(first, spec.limits[:, 0], spec.limits[:, 1])
    cloud[:, 0] = first
    kin = _fk(cloud, spec)
    if first is start or np.array_equal(first, start):
        start_kin = Kinematics(kin.phi[:, 0], kin.heading[:, 0], kin.joints[:, 0])  # row 0
    else:
        start_kin = _fk(start, spec)
    ee0 = start_kin.end_effector
    state = Cloud(particles=cloud, kinematics=kin, start=start, start_end_effector=ee0,
                  **spec.fresh_arrays(g))
    passes = all_true(g) if feasibility.free_space else feasibility.cheap(start, start_kin)
    if target is None:
        return state._replace(start_pending=passes)
    err0 = np.abs(ee0 - _points(target))
    if feasibility.checker is None:
        free = passes
    else:
        now = passes & ((err0 <= tolerance) | (not defer))
        free = now.copy()
        if np.count_nonzero(now):
            free[now] = ~feasibility.collides(start[now])
        state = state._replace(start_pending=passes & ~now)
    if np.count_nonzero(free) == free.size:  # every start (one solve, mostly): no rows to pick
        state = set_best(state, free, start, ee0, err0, np.zeros(g))
    elif np.count_nonzero(free):
        state = set_best(state, free, start[free], ee0[free], err0[free],
                          np.zeros(int(free.sum())))
    return state


# -- stage 2 ------------------------------------------------------------------------
def predict(cloud: Cloud, spec: FilterSpec, target: FloatArray, rng: np.random.Generator) -> Cloud:
    """Stage 2 (exploration): every particle moves by one of the filter's proposals.

    With more than one proposal, each particle draws which one (by the
    mixing fractions of ``spec.proposals``), then each proposal, in order,
    moves its particles with draws of its own from ``rng``. Angles are
    wrapped to ``[-pi, pi)`` and clipped into the joint limits.
    """
    g, n, m = cloud.particles.shape
    rows = g * n
    theta = cloud.particles.reshape(rows, m)
    k = _kinematics(cloud, spec)
    kin = Kinematics(k.phi.reshape(rows, m), k.heading.reshape(rows, m),
                     k.joints.reshape(rows, m + 1))
    aims = _points(target)
    if g == 1:
        view = view_of(theta, kin, spec.base, aims[0], spec.reach)
    else:
        view = view_of(theta, kin, spec.base, np.repeat(aims, n), spec.reach,
                       np.repeat(np.arange(g), n))
    step = np.zeros(theta.shape)
    sigma = np.zeros(rows)
    guided = np.ones(rows, dtype=bool)
    proposals = spec.proposals
    # (``mask.nonzero()[0]`` is ``np.flatnonzero(mask)`` for 1-d masks, at a
    # quarter of the cost: these few calls run thousands of times per plan.)
    if len(proposals) == 1:
        groups = [np.arange(rows)]
    elif len(proposals) == 2:  # the usual mix: one edge splits the draws
        second = rng.random(rows) >= spec.edges[0]
        groups = [(~second).nonzero()[0], second.nonzero()[0]]
    else:
        u = rng.random(rows)
        pick = np.searchsorted(spec.edges, u, side="right")
        groups = [(pick == k).nonzero()[0] for k in range(len(proposals))]
    for idx, (_, proposal) in zip(groups, proposals):
        if idx.size == 0:
            continue
        move = proposal(view, idx, rng)
        step[move.rows] = move.steps
        if move.sigma is not None:
            sigma[move.rows] = move.sigma
            guided[move.rows] = False
    particles = project(theta + step, spec).reshape(g, n, m)
    return cloud._replace(particles=particles, kinematics=_fk(particles, spec),
                          guided=guided.reshape(g, n), step_sigma=sigma.reshape(g, n))


# -- stage 3 ------------------------------------------------------------------------
def weights(
    cloud: Cloud,
    spec: FilterSpec,
    feasibility: Feasibility,
    target: FloatArray,
    tolerance: float,
    *,
    near_target_first: bool = True,
) -> Cloud:
    r"""Stage 3 (weight calculation): proximity to the target times ``fac()``.

    .. math::

        w_i \propto \operatorname{fac}(\theta_i)\,
        \exp\!\left(-\frac{e_i^2}{2 s^2}\right)
        \exp\!\left(\kappa \sum_j \cos(\theta_{ij} - \theta_{0j})\right),

    normalised per cloud, with :math:`e_i` the end-effector's distance to the
    target (scene units), :math:`s` the smallest :math:`e` among the cloud's
    feasible particles (the likelihood's width follows the cloud in), and a von
    Mises preference for the start :math:`\theta_0` with
    :math:`\kappa = 1 / \text{start\_scale}^2`.
    All weights are zero when no particle is feasible (see :func:`mutate`).
    The best feasible particle is kept: within ``tolerance`` the one nearest
    the start, otherwise the one with the smallest error.

    With ``near_target_first`` the particles within tolerance are checked
    first (:meth:`Feasibility.near_target_first`); the answer is the same,
    but particles left unchecked come back infeasible. A pending start is
    checked in the same batch.
    """
    kin = _kinematics(cloud, spec)
    tc = _points(target)
    err = np.abs(kin.end_effector - tc[:, None])
    theta = cloud.particles
    pending = cloud.start_pending
    if feasibility.free_space:
        ok, start_free = None, pending
    elif near_target_first:
        ok, start_free = feasibility.near_target_first(
            theta, kin, err, tolerance, cloud.start, pending)
    else:
        ok = feasibility(theta, kin)
        start_free = pending.copy()
        if np.count_nonzero(pending):
            start_free[pending] = ~feasibility.collides(cloud.start[pending])
    if np.count_nonzero(pending):
        cloud = cloud._replace(start_pending=np.zeros_like(pending))
    if np.count_nonzero(start_free):
        # A pending start passed the limits and B already (initialise).
        ee0 = cloud.start_end_effector[start_free]
        cloud = set_best(cloud, start_free, cloud.start[start_free], ee0,
                          np.abs(ee0 - tc[start_free]), np.zeros(ee0.size))
    if len(err) == 1:
        # One solve (the planner's inner loop): the same arithmetic, with
        # Python scalars for the cloud's values.
        if ok is None:
            feasible, cand = spec.fresh_arrays(1)["feasible"], err
        else:
            feasible, cand = ok, np.where(ok, err, np.inf)
        smallest = float(cand.min())
        every = smallest < np.inf  # a feasible particle
        some = ONE_TRUE if every else ONE_FALSE
        scale: float | FloatArray = -0.5 / max(smallest * smallest, spec.s2_floor)
    else:
        if ok is None:
            feasible, cand = np.ones(err.shape, dtype=bool), err
        else:
            feasible, cand = ok, np.where(ok, err, np.inf)
        s = cand.min(axis=1)
        some = np.isfinite(s)  # clouds with a feasible particle
        every = np.count_nonzero(some) == some.size
        # (a cloud with no feasible particle has s = inf: its factor is -0, no warning)
        scale = (-0.5 / np.maximum(s * s, spec.s2_floor))[:, None]
    logw = (err * err) * scale
    if spec.kappa > 0:
        logw += spec.kappa * np.cos(theta - cloud.start[:, None, :]).sum(axis=2)
    if ok is not None:
        logw[~ok] = -np.inf
    if every:  # the usual case: every cloud has a feasible particle
        w = np.exp(logw - logw.max(axis=1)[:, None])
        w /= w.sum(axis=1)[:, None]
    else:
        top = np.where(some, logw.max(axis=1), 0.0)
        w = np.exp(logw - top[:, None])
        w[~some] = 0.0
        w /= np.where(some, w.sum(axis=1), 1.0)[:, None]
    before = cloud.best_error
    cloud = remember_best(cloud, cand, kin.end_effector, tolerance)
    if len(before) == 1:  # one solve: Python scalars are cheaper than (1,) arrays
        improved1 = bool(cloud.best_error[0] < 0.99 * before[0]) and bool(some[0])
        stall = spec.fresh_arrays(1)["stall"] if improved1 else cloud.stall + 1
    else:
        improved = cloud.best_error < 0.99 * before
        stall = np.where(improved if every else some & improved, 0, cloud.stall + 1)
    # Particles on the target, every one of them in collision: the target
    # is reachable, but not from this part of the joint space.
    if ok is None:
        blocked = spec.fresh_arrays(1)["blocked"] if len(some) == 1 else np.zeros_like(some)
    else:
        blocked = (cloud.best_error > tolerance) & (err <= tolerance).any(axis=1)
        if not every:
            blocked = np.where(some, blocked, cloud.blocked)
    return cloud._replace(kinematics=kin, errors=err, feasible=feasible, weights=w,
                          stall=stall, blocked=blocked)


# -- stage 4 ------------------------------------------------------------------------
def resample(cloud: Cloud, spec: FilterSpec, rng: np.random.Generator) -> Cloud:
    """Stage 4 (selection): filterpy's ``spec.resampling`` scheme where the ESS is low.

    A cloud is resampled when its effective sample size ``1 / sum(w^2)``
    falls below ``spec.ess_threshold * N``; its weights are then equal. Never
    on all-zero weights (there is nothing to select; :func:`mutate`
    regenerates the cloud). The indexes filterpy chose are kept in ``indexes``.
    """
    w = cloud.weights
    g, n = w.shape
    if spec.ess_threshold > 0:
        total = w.sum(axis=1)
        need = (total > 0) & (total * total < spec.ess_threshold * n * np.einsum("gi,gi->g", w, w))
    else:  # never (pfik's preset): no sums to compute
        need = spec.fresh_arrays(1)["resampled"] if g == 1 else np.zeros(g, dtype=bool)
    if not np.count_nonzero(need):
        same = spec.fresh_arrays(1)["indexes"] if g == 1 else np.broadcast_to(np.arange(n), (g, n))
        return cloud._replace(resampled=need, indexes=same)
    idx = np.tile(np.arange(n), (g, 1))
    for k in np.flatnonzero(need).tolist():
        idx[k] = filterpy_resample(w[k], spec.resampling, rng)
    rows = np.arange(g)[:, None]
    kin = cloud.kinematics
    new_w = w.copy()
    new_w[need] = 1.0 / n
    return cloud._replace(
        particles=cloud.particles[rows, idx], errors=cloud.errors[rows, idx],
        feasible=cloud.feasible[rows, idx], step_sigma=cloud.step_sigma[rows, idx],
        guided=cloud.guided[rows, idx],
        kinematics=None if kin is None else Kinematics(*(a[rows, idx] for a in kin)),
        weights=new_w, resampled=need, indexes=idx,
    )


# -- stage 5 ------------------------------------------------------------------------
def mutate(cloud: Cloud, spec: FilterSpec, rng: np.random.Generator) -> Cloud:
    """Stage 5 (mutation): replace zero-weight particles; re-spread a stuck cloud.

    In each cloud, each particle of weight zero (infeasible, or negligibly
    light) becomes a clone of a heavy particle -- the heaviest first, in turn
    -- perturbed by Gaussian noise of width ``sigma`` radians; the clones are
    checked at the next weighting, as section 4.1 says. When every particle
    is infeasible the whole cloud is regenerated: around the best feasible
    pose seen, or, if there is none, half around the start with a width that
    doubles at each failure and half uniformly over the joint ranges.

    With ``spec.patience``: when the best error has not improved by 1 % for
    ``patience`` iterations, or the last weighting found particles on the
    target but every one infeasible, the lighter half of the cloud is
    re-spread -- half around the best pose with a width that grows fourfold
    at each re-spread (pi at once after such a blocked iteration), half
    uniformly -- so the guided steps can start again from new poses.
    The number replaced is kept in ``mutated``. Clouds are mutated in order,
    each drawing from ``rng`` in turn.
    """
    zero = cloud.weights <= 0
    n = spec.n_particles
    counts = zero.sum(axis=1)
    if spec.patience is None:
        stuck = np.zeros_like(cloud.blocked)
    else:
        stuck = ((cloud.stall >= spec.patience) | cloud.blocked) & (counts < n)
    todo = ((counts > 0) | stuck).nonzero()[0]
    if todo.size == 0:
        return cloud._replace(mutated=np.zeros_like(counts))
    c = _Copies(cloud)
    mutated = np.zeros(counts.shape, dtype=np.int64)
    for k in todo.tolist():
        if counts[k]:
            mutated[k] = replace_zero_weights(c, k, zero[k], cloud, spec, rng)
        if stuck[k]:
            mutated[k] += respread(c, k, cloud, spec, rng)
    return cloud._replace(kinematics=None, mutated=mutated, **c)


class _Copies(dict[str, NDArray]):
    """Copies of a cloud's arrays, each made when a mutation first asks for it (by field name)."""

    def __init__(self, cloud: Cloud) -> None:
        super().__init__()
        self.cloud = cloud

    def __missing__(self, name: str) -> NDArray:
        self[name] = copy = getattr(self.cloud, name).copy()
        return copy


# -- the answer ---------------------------------------------------------------------
def estimate(cloud: Cloud) -> tuple[FloatArray, FloatArray]:
    """The best feasible particle of each cloud: joint angles ``(G, n)`` (radians, wrapped)
    and errors ``(G,)`` (scene units); NaN angles and ``inf`` where none was seen.
    """
    return wrap_exact(cloud.best), cloud.best_error.copy()
