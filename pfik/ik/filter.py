"""Inverse kinematics as state estimation: the particle filter, a short loop over its stages.

Sections 3 and 4 of the paper, after Courty & Arnaud (2008). The *state* is
the joint-angle vector ``theta`` (radians, relative convention of
:mod:`pfik.chain`); the *observation* is "the end-effector is at the target
and no link touches an obstacle". :class:`ParticleFilterIK` holds the
filter's settings (:class:`~pfik.ik.cloud.FilterSpec`) and its feasibility
test (:class:`~pfik.ik.feasibility.Feasibility`); :meth:`~ParticleFilterIK.solve`
is the loop over the pure stage functions of :mod:`pfik.ik.stages`::

    answer = fold_start(...)     # stage 0, "pfik" preset only: the start folded, no draw
    if answer.found: return it   # (in free space, from a far start: most queries)
    cloud = initialise(...)
    while cloud.best_error > tolerance and iterations < max_iterations:
        cloud = predict(cloud, ...)   # the proposals of pfik.ik.proposals
        cloud = weights(cloud, ...)   # proximity times fac()
        if cloud.best_error <= tolerance: break
        cloud = resample(cloud, ...)  # filterpy, when the ESS is low
        cloud = mutate(cloud, ...)

Nothing carries from one solve to the next, so one filter may serve many
threads at once (given a checker that may, such as pfik's own: see
:class:`pfik.collision.CollisionChecker`). The methods of
:class:`~pfik.ik.stepping.Stepping` (``initialise``, ``direct``, ``predict``,
``update``, ...) step the same stages one at a time, like a filterpy filter.

References
----------
N. Courty, E. Arnaud, "Inverse kinematics using sequential Monte Carlo
methods", Articulated Motion and Deformable Objects (AMDO 2008), LNCS 5098.

R. Labbe, *FilterPy* (``filterpy.monte_carlo`` resampling).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pfik._random import RNGLike, as_generator, check_rng
from pfik.chain import Chain
from pfik.ik import stages
from pfik.ik.cloud import Cloud, FloatArray
from pfik.ik.direct import Direct
from pfik.ik.feasibility import Checker, Feasibility
from pfik.ik.options import as_vector, check_limits, filter_spec, fraction
from pfik.ik.presets import preset_options
from pfik.ik.proposals import Proposal
from pfik.ik.result import (
    IKResult,
    IterationRecord,
    Outcome,
    direct_record,
    direct_result,
    iteration_record,
    outcome_result,
)
from pfik.ik.stepping import Stepping

__all__ = ["ParticleFilterIK", "as_vector", "check_limits"]


class ParticleFilterIK(Stepping):
    """Particle-filter inverse kinematics for a planar chain (sections 3-4).

    Parameters
    ----------
    chain : Chain
        The arm. Its joint limits, when set, bound every particle.
    checker : object with ``in_collision(thetas)``, optional
        Collision checker for ``fac()``, e.g. :class:`pfik.collision.CollisionChecker`.
        Built from ``obstacles`` when not given; none means free space.
    bounds : (4,) array_like, optional
        Environment ``B`` as ``(xmin, ymin, xmax, ymax)``, scene units.
    obstacles : sequence of (k, 2) array_like, optional
        Obstacle polygons (scene units): to build a checker when ``checker``
        is None, and to tell when a target lies inside one.
    n_particles : int
        ``N``; the paper uses 5-30 (25 in its experiments). Default 25.
    sigma : float
        Width (radians) of the initial cloud, of the mutation's clones and, at
        most, of the random-walk steps; the paper's range is 0.01-0.035.
        Default 0.03.
    resampling : {"systematic", "stratified", "residual", "multinomial"}
        filterpy scheme of the resample stage. Default ``"systematic"``.
    ess_threshold : float or None
        Resample when the effective sample size falls below
        ``ess_threshold * N``, in ``[0, 1]`` (0 never). ``None``: 0.5 when
        fewer than three particles in four are guided (the random walk needs
        the selection), else 0 (see :mod:`pfik.ik.presets`).
    guided : float
        Fraction of the particles, per iteration, that take the guided move
        (:class:`~pfik.ik.proposals.Guided`); the others take the random
        walk. 0 gives the paper's filter. Default 0.75.
    adaptive : bool
        Shrink the random walk's width with each particle's error. Default True.
    start_scale : float
        Joint-space distance (radians) over which the weights' preference for
        poses near the start decays; ``inf`` switches it off. Default ``pi``.
    damping : (float, float)
        Range of the damped least-squares factor ``c`` (:mod:`~pfik.ik.proposals.dls`).
    patience : int or None
        Iterations without a 1 % improvement after which :meth:`mutate`
        re-spreads the lighter half of the cloud; ``None`` never. Default 3.
    swing : bool
        Swing the base before the damped least-squares step (and allow the
        fold, which ends with a swing). Default True.
    fold : float or None
        Guided particles farther than ``fold * reach`` from the target fold
        (:mod:`~pfik.ik.proposals.fold`); ``None`` never. Default 0.2.
    self_collision : bool
        For a checker built from ``obstacles``: reject non-adjacent links touching.
    self_motion : float or None
        With a collision checker and the fold: while all particles are
        farther than ``fold * reach`` from the target, this share of them
        samples its whole family of exact solutions
        (:class:`~pfik.ik.proposals.SelfMotion`); ``None`` never. Default 1.
    proposals : sequence of (float, Proposal), optional
        The predict stage's moves with their mixing fractions (summing to 1),
        instead of the ones ``guided``, ``adaptive``, ``damping``, ``swing``
        and ``fold`` describe.
    direct : bool or None
        Before any cloud, fold the start pose itself in closed form
        (:mod:`pfik.ik.direct`, stage 0: no random draw) and stop there when
        a fold is within tolerance and feasible. ``None``: on when the
        proposals are the ones the options compose and they fold (``fold``
        not None, ``swing``, ``guided > 0``), off for explicit ``proposals``.
        In free space, from a far start, this stage answers most queries.

    Examples
    --------
    >>> import pfik
    >>> arm = pfik.Chain([1.0, 0.8, 0.6])
    >>> res = ParticleFilterIK(arm).solve((1.2, 0.9), tolerance=1e-6, rng=0)
    >>> res.success, bool(res.error <= 1e-6)
    (True, True)
    >>> ParticleFilterIK.from_preset("paper", arm).spec.proposals
    ((1.0, RandomWalk(sigma=0.03, adaptive=False)),)
    """

    def __init__(
        self,
        chain: Chain,
        checker: Checker | None = None,
        bounds: ArrayLike | None = None,
        *,
        obstacles: Sequence[ArrayLike] | None = None,
        n_particles: int = 25,
        sigma: float = 0.03,
        resampling: str = "systematic",
        ess_threshold: float | None = None,
        guided: float = 0.75,
        adaptive: bool = True,
        start_scale: float = np.pi,
        damping: tuple[float, float] = (0.002, 0.2),
        patience: int | None = 3,
        swing: bool = True,
        fold: float | None = 0.2,
        self_collision: bool = True,
        proposals: Sequence[tuple[float, Proposal]] | None = None,
        direct: bool | None = None,
        self_motion: float | None = 1.0,
    ) -> None:
        feasibility = Feasibility(chain, checker, bounds, obstacles, self_collision)
        self.spec = filter_spec(
            chain, n_particles=n_particles, sigma=sigma, resampling=resampling,
            ess_threshold=ess_threshold, guided=guided, adaptive=adaptive,
            start_scale=start_scale, damping=damping, patience=patience, swing=swing,
            fold=fold, proposals=proposals, direct=direct, self_motion=self_motion,
            clutter=feasibility.checker is not None)
        self.feasibility = feasibility
        # The stepping methods' cloud (never read by solve()).
        self.cloud: Cloud | None = None
        self.target: FloatArray | None = None
        self.tolerance = 1e-3
        self.rng = as_generator(0)

    @classmethod
    def from_preset(
        cls, method: str, chain: Chain, checker: Checker | None = None,
        bounds: ArrayLike | None = None, **options: Any,
    ) -> ParticleFilterIK:
        """The filter of preset ``method`` (``"paper"`` or ``"pfik"``, :mod:`pfik.ik.presets`).

        ``options`` (``n_particles``, ``sigma``, ``obstacles``, ...) override
        the preset's.
        """
        return cls(chain, checker, bounds, **{**preset_options(method), **options})

    # -- what the filter is -----------------------------------------------------
    chain = property(lambda self: self.spec.chain)
    n_particles = property(lambda self: self.spec.n_particles)
    sigma = property(lambda self: self.spec.sigma)
    resampling = property(lambda self: self.spec.resampling)
    checker = property(lambda self: self.feasibility.checker)
    bounds = property(lambda self: self.feasibility.bounds)
    obstacles = property(lambda self: self.feasibility.obstacles)

    @property
    def ess_threshold(self) -> float:
        """Resampling threshold, a fraction of ``N`` (settable)."""
        return self.spec.ess_threshold

    @ess_threshold.setter
    def ess_threshold(self, value: float) -> None:
        self.spec = dataclasses.replace(self.spec, ess_threshold=fraction("ess_threshold", value))

    def __repr__(self) -> str:
        kinds = ", ".join(f"{f:g} {type(p).__name__}" for f, p in self.spec.proposals)
        return (
            f"ParticleFilterIK({self.chain!r}, n_particles={self.n_particles}, "
            f"sigma={self.sigma}, proposals=[{kinds}], resampling={self.resampling!r}, "
            f"checker={type(self.checker).__name__ if self.checker is not None else None})"
        )

    # -- the loop ---------------------------------------------------------------
    def solve(
        self,
        target: ArrayLike,
        initial: ArrayLike | None = None,
        tolerance: float = 1e-3,
        max_iterations: int = 50,
        rng: RNGLike = None,
        history: bool = False,
        deadline: float | None = None,
    ) -> IKResult:
        """Run the stages until the end-effector is within ``tolerance`` of ``target``.

        Parameters
        ----------
        target : (2,) array_like
            Target of the end-effector, scene units.
        initial : (n,) array_like, optional
            Start configuration (radians); default all zeros, a singular pose.
        tolerance : float
            Success when the end-effector is within this Euclidean distance of
            the target, scene units (> 0). The paper uses 1e-1 to 1e-6.
        max_iterations : int
            Predict/weight cycles at most (>= 0); the paper uses 5 per
            intermediate target and 50 for the final one. Default 50.
        rng : int, numpy.random.Generator or None
            Source of randomness; the same seed gives the same result, and
            numpy's global random state is left as it was.
        history : bool
            Keep an :class:`~pfik.ik.result.IterationRecord` per iteration
            (then every particle is checked, for the record).
        deadline : float, optional
            A :func:`time.perf_counter` time after which no further iteration
            starts (a plan's ``time_limit``); the result then has the reason
            ``"time_limit"`` unless it succeeded.

        Returns
        -------
        IKResult
            Never raises for an unreachable target: ``success`` is False and
            ``reason`` says why (see :data:`pfik.ik.result.REASONS`).

        Examples
        --------
        >>> import pfik
        >>> ParticleFilterIK(pfik.Chain([1.0, 0.8, 0.6])).solve((5.0, 0.0), rng=0).reason
        'beyond_reach'
        """
        t0 = time.perf_counter()
        tgt = as_vector(target, "target", 2)
        tolerance, max_iterations = check_limits(tolerance, max_iterations)
        n = self.chain.n_links
        theta0 = np.zeros(n) if initial is None else as_vector(initial, "initial", n)
        records: list[IterationRecord] | None = [] if history else None
        check_rng(rng)  # a generator is made only when a cloud needs one
        aims, starts = tgt[None], theta0[None]
        hit = self._stage_zero(starts, aims, tolerance, max_iterations, deadline)
        if hit is not None and hit.found[0]:  # answered before any cloud: straight to a result
            if records is not None:
                records.append(direct_record(hit, tgt, self.feasibility, self.spec))
            return direct_result(hit, tgt, time.perf_counter() - t0, records)
        out = self.iterate(aims, starts, tolerance, max_iterations, as_generator(rng), records,
                           deadline)
        result = outcome_result(out, 0, tgt, tolerance, time.perf_counter() - t0,
                                self.feasibility, records)
        if (deadline is not None and not result.success and result.iterations < max_iterations
                and time.perf_counter() > deadline):
            result = dataclasses.replace(result, reason="time_limit")
        return result

    def run(
        self,
        targets: FloatArray,
        starts: FloatArray,
        tolerance: float,
        max_iterations: int,
        rng: RNGLike,
        records: list[IterationRecord] | None = None,
        deadline: float | None = None,
    ) -> Outcome:
        """The loop of :meth:`solve` over ``G`` clouds at once, one per target.

        ``targets`` ``(G, 2)`` (scene units) and ``starts`` ``(G, n)``
        (radians) are validated already. With ``spec.direct``, stage 0
        (:func:`pfik.ik.direct.fold_start`, no random draw) answers what it
        can first; the other targets go through :meth:`iterate`, and
        ``rng`` becomes a generator only then. ``records`` (``G = 1`` only)
        collects an :class:`IterationRecord` per iteration.
        """
        hit = self._stage_zero(starts, targets, tolerance, max_iterations, deadline)
        if hit is None or not np.count_nonzero(hit.found):  # (cheaper than .any() on one flag)
            return self.iterate(targets, starts, tolerance, max_iterations, as_generator(rng),
                                records, deadline)
        if records is not None:
            records.append(direct_record(hit, targets[0], self.feasibility, self.spec))
        out = Outcome.answered_by(hit, self.spec.n_particles)
        rest = (~hit.found).nonzero()[0] if len(hit.found) > 1 else ()
        if len(rest):
            out.put(rest, self.iterate(targets[rest], starts[rest], tolerance, max_iterations,
                                       as_generator(rng), records, deadline))
        return out

    def _stage_zero(self, starts: FloatArray, targets: FloatArray, tolerance: float,
                    max_iterations: int, deadline: float | None) -> Direct | None:
        """Stage 0's answers, or None where the filter has none or may not run it now."""
        if self.spec.direct is None or max_iterations == 0 or (
                deadline is not None and time.perf_counter() > deadline):
            return None
        return stages.fold_start(self.spec, self.feasibility, starts, targets, tolerance,
                                 self.spec.direct)

    def iterate(
        self,
        targets: FloatArray,
        starts: FloatArray,
        tolerance: float,
        max_iterations: int,
        rng: np.random.Generator,
        records: list[IterationRecord] | None = None,
        deadline: float | None = None,
    ) -> Outcome:
        """Stages 1-5 on ``G`` clouds: a cloud leaves as soon as its best is within ``tolerance``.

        The others go on, so the stages of one iteration see only the
        clouds still going. With ``records`` (``G = 1``) every particle is checked.
        """
        spec, fac = self.spec, self.feasibility
        lazy = records is None
        cloud = stages.initialise(spec, fac, starts, targets, tolerance, rng,
                                  defer=lazy and max_iterations > 0)
        if records is not None:
            records.append(iteration_record(cloud, 0, targets[0], fac))
        out = Outcome(cloud.best.copy(), cloud.has_best.copy(), cloud.best_error.copy(),
                      cloud.best_end_effector.copy(), np.zeros(len(targets), dtype=np.int64),
                      cloud.particles.copy(), cloud.weights.copy())
        active = (cloud.best_error > tolerance).nonzero()[0]
        aims = targets  # the targets of the clouds still going
        if active.size < len(targets):
            cloud, aims = cloud.take(active), targets[active]
        iteration = 0
        while active.size and iteration < max_iterations:
            if deadline is not None and time.perf_counter() > deadline:
                break
            iteration += 1
            cloud = stages.predict(cloud, spec, aims, rng)
            cloud = stages.weights(cloud, spec, fac, aims, tolerance, near_target_first=lazy)
            out.iterations[active] = iteration
            going = cloud.best_error > tolerance
            n_going = np.count_nonzero(going)  # (cheaper than .any() and .all())
            if not n_going:  # all done: nothing to select or mutate
                out.store(active, cloud)
                if records is not None:
                    records.append(iteration_record(cloud, iteration, targets[0], fac))
                active = active[:0]
                break
            if n_going < going.size:
                out.store(active[~going], cloud.take((~going).nonzero()[0]))
                if records is not None:
                    records.append(iteration_record(cloud, iteration, targets[0], fac))
                # Selecting and mutating a cloud that is not used again would be wasted.
                active = active[going]
                if not active.size:
                    break
                cloud = cloud.take(going.nonzero()[0])
                aims = targets[active]
            weighed = cloud
            cloud = stages.resample(cloud, spec, rng)
            cloud = stages.mutate(cloud, spec, rng)
            if records is not None:
                records.append(iteration_record(weighed, iteration, targets[0], fac, after=cloud))
        if active.size:
            out.store(active, cloud)
        return out
