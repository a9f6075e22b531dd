"""Inverse kinematics as state estimation: the particle filter, a short loop over its stages.

Sections 3 and 4 of the paper, after Courty & Arnaud (2008). The *state* is
the joint-angle vector ``theta`` (radians, relative convention of
:mod:`pfik.chain`); the *observation* is "the end-effector is at the target
and no link touches an obstacle". :class:`ParticleFilterIK` holds the
filter's settings (:class:`~pfik.ik.cloud.FilterSpec`) and its feasibility
test (:class:`~pfik.ik.feasibility.Feasibility`); :meth:`~ParticleFilterIK.solve`
is the loop over the pure stage functions of :mod:`pfik.ik.stages`::

    cloud = initialise(...)
    while cloud.best_error > tolerance and iterations < max_iterations:
        cloud = predict(cloud, ...)   # the proposals of pfik.ik.proposals
        cloud = weights(cloud, ...)   # proximity times fac()
        if cloud.best_error <= tolerance: break
        cloud = resample(cloud, ...)  # filterpy, when the ESS is low
        cloud = mutate(cloud, ...)

Nothing carries from one solve to the next, so one filter may serve many
threads at once (given a checker that may, such as pfik's own: see
:class:`pfik.collision.CollisionChecker`). The methods
:meth:`~ParticleFilterIK.initialise`, :meth:`~ParticleFilterIK.predict`,
:meth:`~ParticleFilterIK.update`, :meth:`~ParticleFilterIK.resample`,
:meth:`~ParticleFilterIK.mutate` and :meth:`~ParticleFilterIK.estimate`
step the same stages one at a time on a cloud the filter keeps for
inspection (``particles``, ``weights``, ...), like a filterpy filter.

References
----------
N. Courty, E. Arnaud, "Inverse kinematics using sequential Monte Carlo
methods", Articulated Motion and Deformable Objects (AMDO 2008), LNCS 5098.

R. Labbe, *FilterPy* (``filterpy.monte_carlo`` resampling).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pfik._random import RNGLike, as_generator
from pfik._validate import as_finite_array, as_number, is_integer
from pfik.chain import Chain
from pfik.ik import stages
from pfik.ik.cloud import MAX_PARTICLES, Cloud, FilterSpec, FloatArray
from pfik.ik.feasibility import Checker, Feasibility
from pfik.ik.presets import compose, preset_options
from pfik.ik.proposals import Proposal
from pfik.ik.resampling import check_scheme
from pfik.ik.result import IKResult, IterationRecord, Outcome, iteration_record
from pfik.ik.stepping import Stepping

__all__ = ["ParticleFilterIK", "as_vector", "check_limits"]


def as_vector(value: ArrayLike, name: str, n: int) -> FloatArray:
    """``value`` as a new finite float array of shape ``(n,)``, or ``ValueError`` naming it.

    A float array of the right shape (what the planner and the benchmarks
    pass, thousands of times) skips the general validation: a finite sum
    means finite entries.
    """
    if type(value) is np.ndarray and value.shape == (n,) and value.dtype == np.float64:
        arr = value.copy()
        if math.isfinite(float(arr.sum())):
            return arr
    return as_finite_array(value, name, (n,))


def _fraction(name: str, value: float) -> float:
    number = float(value)
    if not (np.isfinite(number) and 0.0 <= number <= 1.0):
        raise ValueError(f"{name}: expected a number in [0, 1], got {value!r}")
    return number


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
        self_motion: float | None = 1.0,
    ) -> None:
        if not isinstance(chain, Chain):
            raise ValueError(f"chain: expected a pfik.Chain, got {type(chain).__name__}")
        if not is_integer(n_particles) or n_particles < 1:
            raise ValueError(f"n_particles: expected an integer >= 1, got {n_particles!r}")
        if n_particles > MAX_PARTICLES:
            raise ValueError(f"n_particles: expected at most {MAX_PARTICLES} (a larger cloud would not "
                             f"fit in memory), got {n_particles!r}")
        sigma = as_number(sigma, "sigma", "a finite width > 0 in radians")
        if not sigma > 0:
            raise ValueError(f"sigma: expected a finite width > 0 in radians, got {sigma!r}")
        check_scheme(resampling)
        guided = _fraction("guided", guided)
        if ess_threshold is None:
            ess_threshold = 0.0 if guided >= 0.75 else 0.5
        ess_threshold = _fraction("ess_threshold", ess_threshold)
        if start_scale != np.inf:  # inf switches the preference off
            start_scale = as_number(start_scale, "start_scale", "a distance > 0 in radians")
        if not start_scale > 0:
            raise ValueError(f"start_scale: expected a distance > 0 in radians, got {start_scale!r}")
        if patience is not None and (not is_integer(patience) or patience < 1):
            raise ValueError(f"patience: expected an integer >= 1 or None, got {patience!r}")
        feasibility = Feasibility(chain, checker, bounds, obstacles, self_collision)
        if proposals is None:
            proposals = compose(sigma, guided, adaptive, damping, swing, fold, self_motion,
                                clutter=feasibility.checker is not None)
        proposals = tuple((float(f), p) for f, p in proposals)
        total = sum(f for f, _ in proposals)
        if not proposals or any(not f > 0 for f, _ in proposals) or abs(total - 1.0) > 1e-9:
            raise ValueError(
                f"proposals: expected (fraction, proposal) pairs with fractions > 0 summing "
                f"to 1, got fractions {[f for f, _ in proposals]}"
            )
        self.spec = FilterSpec(
            chain=chain, n_particles=int(n_particles), sigma=sigma, proposals=proposals,
            resampling=resampling, ess_threshold=ess_threshold, start_scale=start_scale,
            patience=None if patience is None else int(patience),
        )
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
        self.spec = dataclasses.replace(self.spec, ess_threshold=_fraction("ess_threshold", value))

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
        out = self.run(tgt[None], theta0[None], tolerance, max_iterations, as_generator(rng),
                       records, deadline)
        result = self.result_of(out, 0, tgt, tolerance, time.perf_counter() - t0, records)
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
        rng: np.random.Generator,
        records: list[IterationRecord] | None = None,
        deadline: float | None = None,
    ) -> Outcome:
        """The loop of :meth:`solve` over ``G`` clouds at once, one per target.

        ``targets`` ``(G, 2)`` (scene units) and ``starts`` ``(G, n)``
        (radians) are validated already. A cloud leaves the loop as soon as
        its best is within ``tolerance``; the others go on, so the stages of
        one iteration see only the clouds still going. ``records`` (``G = 1``
        only) collects an :class:`IterationRecord` per iteration, and then
        every particle is checked.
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
            if not going.any():  # all done: nothing to select or mutate
                out.store(active, cloud)
                if records is not None:
                    records.append(iteration_record(cloud, iteration, targets[0], fac))
                active = active[:0]
                break
            if not going.all():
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

    def result_of(self, out: Outcome, i: int, target: FloatArray, tolerance: float,
                  elapsed: float, records: list[IterationRecord] | None = None) -> IKResult:
        """Cloud ``i`` of a :meth:`run` as an :class:`IKResult`."""
        err = float(out.best_error[i])
        success = err <= tolerance
        ee = out.best_end_effector[i]
        return IKResult(configuration=stages.wrap_exact(out.best[i]),
                        end_effector=np.array([ee.real, ee.imag]), error=err,
                        iterations=int(out.iterations[i]), success=bool(success),
                        reason=self.reason(out, i, target, tolerance), elapsed=elapsed,
                        target=target, history=records, particles=out.particles[i].copy(),
                        weights=out.weights[i].copy())

    def reason(self, out: Outcome, i: int, target: FloatArray, tolerance: float) -> str | None:
        """Why cloud ``i`` of a :meth:`run` missed ``target`` (``None``: it did not)."""
        if not out.has_best[i]:
            return "no_feasible_pose"
        if out.best_error[i] <= tolerance:
            return None
        return self.feasibility.unreachable_reason(target, tolerance)


def check_limits(tolerance: float, max_iterations: int) -> tuple[float, int]:
    tol = as_number(tolerance, "tolerance", "a distance > 0 in scene units")
    if not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"tolerance: expected a distance > 0 in scene units, got {tolerance!r}")
    if not is_integer(max_iterations) or max_iterations < 0:
        raise ValueError(f"max_iterations: expected an integer >= 0, got {max_iterations!r}")
    return tol, int(max_iterations)

