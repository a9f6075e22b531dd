"""Inverse kinematics as state estimation: a particle filter over joint angles.

Sections 3 and 4 of the paper, after Courty & Arnaud (2008). The *state* is
the joint-angle vector ``theta`` (radians, relative convention of
:mod:`pfik.chain`); the *observation* is "the end-effector is at the target
and no link touches an obstacle". A cloud of ``N`` particles -- candidate
configurations -- goes through the paper's five stages, one method each, so
a notebook can step through them like a filterpy filter:

1. :meth:`ParticleFilterIK.initialise` -- ``N`` particles drawn around the
   initial configuration (Gaussian of width ``sigma``), equal weights. The
   first particle is the initial configuration itself, so a solve never
   ends farther from the target than where it started.
2. :meth:`~ParticleFilterIK.predict` (exploration) -- every particle moves.
   A fraction ``guided`` of them, chosen at random, uses the paper's
   "proximity to the target": far from it, a particle folds one joint so that
   the end-effector is as far from the base as the target, then swings its
   base joint towards it; nearer, it swings and takes a damped least-squares
   step. The others take a Gaussian random-walk step. Angles are wrapped to
   ``[-pi, pi)`` and clipped to the joint limits.
3. :meth:`~ParticleFilterIK.update` (weight calculation) -- the weight is
   the proximity of the end-effector to the target times the feasibility
   factor ``fac()`` of section 4.1 (0 in collision, outside ``B`` or beyond
   the joint limits), times a mild preference for poses near the start.
4. :meth:`~ParticleFilterIK.resample` (selection) -- when the effective
   sample size falls below ``ess_threshold * N``, filterpy's resampling
   scheme clones heavy particles and drops light ones (by default only when
   fewer than three particles in four are guided; see ``ess_threshold``).
5. :meth:`~ParticleFilterIK.mutate` -- zero-weight particles (infeasible,
   or negligible) are replaced by perturbed clones of heavy ones; when every
   particle is infeasible the cloud is regenerated, and a stuck cloud is
   partly re-spread.

:meth:`~ParticleFilterIK.estimate` returns the best *feasible* particle seen
so far -- never a weighted mean of angles, which could itself collide.
:meth:`~ParticleFilterIK.solve` runs stages 2-5 until the end-effector is
within ``tolerance`` of the target or ``max_iterations`` is reached; it stops
right after the update that finds a feasible particle within ``tolerance``,
since selecting and mutating a cloud that is not used again would be wasted.

How the filter reaches tight tolerances
---------------------------------------
A pure random walk of fixed width moves the end-effector by about
``sigma * reach`` per step and cannot settle closer than that, so the
exploration adapts to the error in four ways (``guided=0, adaptive=False``
switches them all off and leaves the plain filter of the paper and of
Courty & Arnaud):

* **Guided particles.** Each predict, every particle is guided with
  probability ``guided`` (default 0.75): it moves by the damped least-squares
  step ``J^T (J J^T + lambda^2 I)^-1 e`` with the error-dependent damping
  ``lambda^2 = c |e|^2`` of Sugihara (2011). The step is well defined at
  singular poses (all angles zero), moves the joints by at most
  ``1 / (2 sqrt(c))`` radians (in norm), and converges quadratically near the
  target.
  Each guided particle draws its own ``c`` log-uniformly from ``damping``, so
  clones of one particle try bold and cautious steps, and selection keeps
  whichever worked: a line search done by the particle cloud.
* **Swing.** Before that step a guided particle turns its base joint so
  that the end-effector points at the target. Turning the base keeps the
  end-effector's distance from the base, and of all such poses this one is
  the closest to the target, so the swing never makes a particle worse; it
  fixes the direction at once and leaves the damped least-squares step only
  the distance to correct. It is cheap because turning the base turns every
  joint-to-end-effector offset alike (one complex multiplication), and it
  cuts the iterations from the straight start from about five to three.
* **Fold.** Where the linear model behind the damped least-squares step is
  poor -- the end-effector more than ``fold * reach`` from the target, or a
  step longer than 0.3 rad (near a singular pose, such as the straight
  start) -- a guided particle instead turns one joint ``j``, drawn at random
  from ``1 .. n-1``, so that the end-effector ends up exactly as far from the
  base as the target, then swings, which puts it *on* the target. With the
  joint ``j`` at ``p`` (seen from the base) and the end-effector at ``p + v``,
  turning joint ``j`` by ``delta`` moves the end-effector to ``p + v e^{i
  delta}``, and the law of cosines gives ``delta`` in closed form (two
  solutions, elbow up and elbow down: the particle takes the smaller turn,
  one particle in four the other, for variety). When the target's distance
  is out of every folding particle's range (a target near the base, from the
  straight arm), each folds two joints: a later one first sets the distance
  from joint ``j`` to the end-effector so that joint ``j`` can reach. A
  particle that cannot fold takes the damped least-squares step. Random
  joints give the cloud many different exact solutions at once -- in
  clutter, many chances that one of them is free, all checked in one batched
  call. From the straight start every free-space target of
  ``benchmarks/ik.py`` is reached in one iteration (three or four before).
* **Adaptive width.** A random-walk particle with end-effector error ``e``
  uses width ``min(sigma, e / (2 ||J||_F))`` radians: the walk explores at
  the scale of its own error, so it keeps improving as the error shrinks.

The weights are a fitness recomputed every iteration (as in the paper),
``exp(-e^2 / (2 s^2))`` with ``s`` the smallest error among the feasible
particles: the likelihood's width follows the error too, and a particle
twice as far from the target as the best weighs ``exp(-3/2)`` times as much.
Because the proposal is not the random walk alone, the weights are not
corrected by the proposal density: the filter is used, as in the paper, as a
stochastic search for a good pose, not to estimate a posterior.

Cheap collision checks
----------------------
The collision check is the dearest part of an iteration in clutter (about
0.1-0.15 ms for one batched python-fcl call over 25 particles of a 3-link
arm, much of it fixed cost), so the filter asks for it as little as it can:

* a particle that already fails the joint limits or leaves ``B`` is not sent
  to the checker (and ``B`` is left to a
  :class:`pfik.collision.CollisionChecker` built with it, which tests it
  exactly);
* the start is checked in the same batch as the first iteration's particles;
* inside :meth:`~ParticleFilterIK.solve` (without ``history``) the particles
  within ``tolerance`` of the target are checked first: when one of them is
  free the solve ends with this iteration, and the others, whose feasibility
  can no longer change the answer, are not checked (they are marked
  infeasible in ``feasible``).

The answers are exactly those of checking every particle (with ``history``,
every particle is checked, for the record).

Preferring poses near the start
-------------------------------
The planner chains solves, each starting from the previous pose, and needs
each answer close to its start. Three things see to that: the damped
least-squares step is the minimum-norm joint motion; the weights carry a
von Mises factor ``exp(kappa sum_j cos(theta_j - theta0_j))`` with
``kappa = 1 / start_scale^2``, about ``exp(-(d / start_scale)^2 / 2)`` for a
joint-space distance ``d`` (radians) from the start; and among particles
within ``tolerance`` the estimate is the one nearest the start.

References
----------
N. Courty, E. Arnaud, "Inverse kinematics using sequential Monte Carlo
methods", Articulated Motion and Deformable Objects (AMDO 2008), LNCS 5098.

T. Sugihara, "Solvability-unconcerned inverse kinematics by the
Levenberg-Marquardt method", IEEE Trans. Robotics 27(5), 2011.

R. Labbe, *FilterPy* (``filterpy.monte_carlo`` resampling).
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Iterator, Sequence
from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import Point, Polygon

from pfik._random import RNGLike, as_generator
from pfik._validate import as_finite_array, is_integer
from pfik.chain import Chain, wrap_angles
from pfik.ik._feasibility import Checker, make_checker, polygons_of
from pfik.ik.resampling import SCHEMES, Resampler, effective_sample_size
from pfik.ik.result import IKResult, IterationRecord

__all__ = ["ParticleFilterIK"]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

_TWO_PI = 2.0 * np.pi
# Fraction of the folding particles that take the larger of the two turns
# (the other elbow): 1 in 4 gave the most solves within 2 ms in the cluttered
# scene of benchmarks/ik.py (0 and 1/2 did slightly worse).
_OTHER_ELBOW = 0.25
# A damped least-squares step longer than this (radians, in norm) leaves the
# range where its linear model holds (the second-order error of a step d is
# about reach * d^2 / 2): such a particle folds instead, when it can. 0.3 and
# 0.5 did alike in benchmarks/ik.py and in plans of the bundled scenes.
_FOLD_STEP = 0.3


def _as_vector(value: ArrayLike, name: str, n: int) -> FloatArray:
    """``value`` as a new finite float array of shape ``(n,)``, or ``ValueError`` naming it.

    A float array of the right shape (what the planner and the benchmarks
    pass, thousands of times) skips the general validation: a finite sum
    means finite entries (an overflowing sum of finite ones falls through to
    :func:`pfik._validate.as_finite_array`, which accepts them).
    """
    if type(value) is np.ndarray and value.shape == (n,) and value.dtype == np.float64:
        arr = value.copy()
        if math.isfinite(float(arr.sum())):
            return arr
    return as_finite_array(value, name, (n,))


def _check_target(target: ArrayLike, name: str = "target") -> FloatArray:
    return _as_vector(target, name, 2)


class ParticleFilterIK:
    """Particle-filter inverse kinematics for a planar chain (sections 3-4).

    Parameters
    ----------
    chain : Chain
        The arm. Its joint limits, when set, bound every particle.
    checker : object with ``in_collision(thetas)``, optional
        Collision checker for the feasibility factor, e.g.
        :class:`pfik.collision.CollisionChecker`. Built from ``obstacles``
        when not given; ``None`` and no obstacles means free space.
    bounds : (4,) array_like, optional
        Environment ``B`` as ``(xmin, ymin, xmax, ymax)`` in scene units:
        particles with a joint outside it are infeasible. Usually the checker
        knows ``B`` already; give it here for a free-space solve inside a box.
    obstacles : sequence of (k, 2) array_like, optional
        Obstacle polygons (scene units), used to build a checker when
        ``checker`` is None and to tell when a target lies inside one.
    n_particles : int
        Number of particles ``N``; the paper uses 5-30 (25 in its
        experiments). Default 25.
    sigma : float
        Width (radians) of the Gaussian used to spread the initial cloud and,
        at most, of the random-walk steps; the paper's range is 0.01-0.035.
        Default 0.03.
    resampling : {"systematic", "stratified", "residual", "multinomial"}
        filterpy scheme of the resample stage. Default ``"systematic"``.
    ess_threshold : float or None
        Resample when the effective sample size falls below
        ``ess_threshold * N``; in ``[0, 1]``: 1 resamples every iteration, 0
        never. ``None`` (default) picks 0.5, the textbook value, when fewer
        than three particles in four are guided (the random walk needs the
        selection: without it the paper's filter fails far more often), and
        0 from ``guided=0.75`` (the default) up. There the weights are so
        peaked that the ESS is nearly always below any threshold, the
        mutation stage already replaces every negligible particle by a clone
        of a heavy one, and over 600 random targets resampling on top of that
        gave no fewer iterations (more in clutter) while costing about a third
        of a free-space solve (filterpy draws from numpy's global random
        state, which must be saved and restored around it).
    guided : float
        Probability, per particle and iteration, of a damped least-squares
        step instead of a random-walk step; in ``[0, 1]``. 0 gives the pure
        random-walk filter. Default 0.75.
    adaptive : bool
        Shrink the random-walk width with each particle's error (see the
        module docstring). Default True.
    start_scale : float
        Joint-space distance (radians) over which the weights' preference for
        poses near the start decays; ``inf`` switches it off. Default ``pi``.
    patience : int or None
        Iterations without a 1 % improvement of the best error after which
        :meth:`mutate` re-spreads the lighter half of the cloud (a way out of
        a local minimum against an obstacle); it also does so at once after an
        iteration that put particles on the target, every one of them
        infeasible. ``None`` never re-spreads. Default 3.
    swing : bool
        Before its damped least-squares step, a guided particle turns its
        base joint so that the end-effector points at the target (see the
        module docstring). Default True.
    fold : float or None
        A guided particle whose end-effector is farther than ``fold * reach``
        (scene units) from the target folds one random joint to the target's
        distance from the base and swings onto it, instead of the damped
        least-squares step (see the module docstring); ``None`` never folds,
        nor does a filter with ``swing=False`` (the fold ends with the swing).
        0.2 leaves the planner's stages (targets ``reach / 24`` apart, and
        stages that lag a few targets behind) to the minimum-norm damped
        least-squares motion: folding there (0.05) made plans in the ``gap``
        scene stall early more often. Default 0.2.
    damping : (float, float)
        Range ``(low, high)`` of the factor ``c`` in the guided step's
        damping ``lambda^2 = c |e|^2``; each guided particle draws ``c``
        log-uniformly from it. Smaller is bolder (0.5 is Sugihara's choice).
        Default ``(0.002, 0.2)``.
    self_collision : bool
        When a checker is built from ``obstacles``: also reject poses where
        non-adjacent links touch. Default True.

    Attributes
    ----------
    particles : (N, n) ndarray
        Current joint angles of the particles, radians.
    weights : (N,) ndarray
        Current normalised weights.
    errors : (N,) ndarray
        End-effector distance to the target of each particle at the last
        update, scene units (NaN before the first update).
    feasible : (N,) ndarray of bool
        ``fac()`` of each particle at the last update (after the last update
        of a :meth:`solve` without ``history``, particles that were not
        checked because the solve ended there are False).

    Examples
    --------
    Solve in one call:

    >>> import pfik
    >>> arm = pfik.Chain([1.0, 0.8, 0.6])
    >>> pf = ParticleFilterIK(arm)
    >>> res = pf.solve((1.2, 0.9), initial=[0.0, 0.0, 0.0], tolerance=1e-6, rng=0)
    >>> res.success, bool(res.error <= 1e-6)
    (True, True)

    Or step through the stages, as in notebook 04:

    >>> pf.initialise([0.0, 0.0, 0.0], rng=1)
    >>> pf.update((1.2, 0.9))
    >>> pf.predict()
    >>> pf.update((1.2, 0.9))
    >>> resampled = pf.resample()
    >>> replaced = pf.mutate()
    >>> theta, error = pf.estimate()
    >>> theta.shape
    (3,)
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
    ) -> None:
        if not isinstance(chain, Chain):
            raise ValueError(f"chain: expected a pfik.Chain, got {type(chain).__name__}")
        if not is_integer(n_particles) or n_particles < 1:
            raise ValueError(f"n_particles: expected an integer >= 1, got {n_particles!r}")
        sigma = float(sigma)
        if not (np.isfinite(sigma) and sigma > 0):
            raise ValueError(f"sigma: expected a finite width > 0 in radians, got {sigma!r}")
        if resampling not in SCHEMES:
            raise ValueError(f"resampling: expected one of {sorted(SCHEMES)}, got {resampling!r}")
        if ess_threshold is None:
            # Measured (notebook 04, benchmarks/ik.py): the random-walk filter
            # needs selection; with guided particles, the mutation stage's
            # cloning is selection enough, and resampling only costs time.
            ess_threshold = 0.0 if guided >= 0.75 else 0.5
        for name, value in (("ess_threshold", ess_threshold), ("guided", guided)):
            if not (np.isfinite(value) and 0.0 <= value <= 1.0):
                raise ValueError(f"{name}: expected a number in [0, 1], got {value!r}")
        start_scale = float(start_scale)
        if not start_scale > 0:
            raise ValueError(f"start_scale: expected a distance > 0 in radians, got {start_scale!r}")
        damp = np.asarray(damping, dtype=float) if np.ndim(damping) == 1 else np.zeros(0)
        if damp.shape != (2,) or not (0 < damp[0] <= damp[1] < np.inf):
            raise ValueError(f"damping: expected a pair (low, high) with 0 < low <= high, "
                             f"got {damping!r}")
        damping = (float(damp[0]), float(damp[1]))
        if fold is not None and not (np.isfinite(fold) and fold >= 0):
            raise ValueError(f"fold: expected a fraction of the reach >= 0, or None, got {fold!r}")
        if patience is not None and (not is_integer(patience) or patience < 1):
            raise ValueError(f"patience: expected an integer >= 1 or None, got {patience!r}")

        self.chain = chain
        self.n_particles = int(n_particles)
        self.sigma = sigma
        self.resampling = resampling
        self.ess_threshold = float(ess_threshold)
        self.guided = float(guided)
        self.adaptive = bool(adaptive)
        self.start_scale = start_scale
        self.patience = None if patience is None else int(patience)
        self.swing = bool(swing)
        self.fold = None if fold is None else float(fold)
        self.bounds = None if bounds is None else as_finite_array(bounds, "bounds", (4,))
        if self.bounds is not None and not (
            self.bounds[0] < self.bounds[2] and self.bounds[1] < self.bounds[3]
        ):
            raise ValueError(
                f"bounds: expected (xmin, ymin, xmax, ymax) with xmin < xmax and ymin < ymax, "
                f"got {self.bounds.tolist()}"
            )
        polys = None
        if obstacles is not None:
            polys = [
                as_finite_array(p, f"obstacles[{i}]", (-1, 2)) for i, p in enumerate(obstacles)
            ]
        if checker is None and polys:
            checker = make_checker(chain, polys, self.bounds, self_collision)
        if checker is not None and not callable(getattr(checker, "in_collision", None)):
            raise ValueError(
                f"checker: expected an object with an in_collision(thetas) method, "
                f"got {type(checker).__name__}"
            )
        self.checker = checker
        self.obstacles = polys if polys is not None else polygons_of(checker)
        # pfik's own checker tests B exactly (each link's bounding box), so
        # when it was built with these bounds the filter need not test them again.
        self._checker_has_bounds = self.bounds is not None and _tests_bounds(checker, self.bounds)
        self._resampler = Resampler(resampling)

        # Fixed pieces of the forward kinematics, kept here to skip validation
        # in the inner loop (the filter's particles are always well formed).
        self._lengths = np.asarray(chain.lengths, dtype=float)
        self._base = np.asarray(chain.base, dtype=float)
        self._limits = None if chain.limits is None else np.asarray(chain.limits, dtype=float)
        self._reach = chain.reach
        self._base_c = complex(self._base[0], self._base[1])
        self._damping = damping
        self._damping_ratio = damping[1] / damping[0]
        # Keeps the 2x2 system invertible when a particle sits on the target.
        self._lambda_floor = 1e-18 * self._reach**2
        # Floor of the likelihood's squared width (scene units^2), far below
        # rounding: keeps -e^2 / 2s^2 finite when a particle sits exactly on
        # the target (which folding particles do).
        self._s2_floor = (1e-30 * self._reach) ** 2
        self._kappa = 0.0 if np.isinf(start_scale) else 1.0 / start_scale**2

        # State (filterpy style: public arrays a notebook can look at).
        n, m = self.n_particles, chain.n_links
        self.particles: FloatArray = np.zeros((n, m))
        self.weights: FloatArray = np.full(n, 1.0 / n)
        self.errors: FloatArray = np.full(n, np.nan)
        self.feasible: NDArray[np.bool_] = np.ones(n, dtype=bool)
        self.guided_mask: NDArray[np.bool_] = np.zeros(n, dtype=bool)
        self.step_sigma: FloatArray = np.full(n, sigma)
        self.target: FloatArray | None = None
        self.initial: FloatArray = np.zeros(m)
        self.tolerance = 1e-3
        self.rng: np.random.Generator = as_generator(0)
        self.last_indexes: NDArray[np.intp] | None = None
        self._target_c = 0j
        self._kin: tuple[ComplexArray, ComplexArray] | None = None
        self._best: FloatArray | None = None
        self._best_error = np.inf
        self._best_distance = np.inf
        self._failures = 0
        self._stall = 0
        self._blocked = False
        self._respreads = 0
        self._last_free: FloatArray | None = None
        # The start, while it waits to be checked with the first batch (solve only).
        self._pending_start: tuple[FloatArray, complex] | None = None
        # Inside solve: the start may join the first batch of checks, and
        # without history the particles within tolerance are checked first.
        self._in_solve = False
        self._stop_early = False
        self._row0_is_start = False
        self._best_ee = complex("nan")
        self._fresh = self._fresh_state()

    def _fresh_state(self) -> tuple[FloatArray, FloatArray, NDArray[np.bool_],
                                    NDArray[np.bool_], FloatArray]:
        """Weights, errors, feasibility, guided mask and widths of a new cloud (read-only)."""
        n = self.n_particles
        fresh = (np.full(n, 1.0 / n), np.full(n, np.nan), np.ones(n, dtype=bool),
                 np.zeros(n, dtype=bool), np.full(n, self.sigma))
        for arr in fresh:
            arr.setflags(write=False)
        self._all_feasible = fresh[2]
        return fresh

    def __repr__(self) -> str:
        return (
            f"ParticleFilterIK({self.chain!r}, n_particles={self.n_particles}, "
            f"sigma={self.sigma}, resampling={self.resampling!r}, guided={self.guided}, "
            f"checker={type(self.checker).__name__ if self.checker is not None else None})"
        )

    # -- kinematics of the whole cloud ---------------------------------------
    # Points of the plane are complex numbers here: a link of length L at
    # heading phi is L exp(i phi), so the forward kinematics of the whole cloud
    # is one cumulative sum, and the Jacobian column of joint j is i r_j, with
    # r_j the offset from joint j to the end-effector. Fewer, larger numpy
    # calls keep an iteration of 25 particles in tens of microseconds.
    def _forward(self, theta: FloatArray) -> tuple[ComplexArray, ComplexArray]:
        """End-effectors ``(N,)`` and offsets ``r`` ``(N, n)`` from each joint to them."""
        z = np.exp(theta.cumsum(axis=1) * 1j)
        z *= self._lengths
        cz = z.cumsum(axis=1)
        r = cz[:, -1:] - cz
        r += z  # r_j = sum of z_k for k >= j, kept contiguous
        ee = cz[:, -1]
        return (ee + self._base_c if self._base_c else ee), r

    def _kinematics(self) -> tuple[ComplexArray, ComplexArray]:
        if self._kin is None:
            self._kin = self._forward(self.particles)
        return self._kin

    def _project(self, theta: FloatArray) -> FloatArray:
        """Wrap to [-pi, pi) and clip into the joint limits (in place)."""
        theta += np.pi
        theta %= _TWO_PI
        theta -= np.pi
        if self._limits is not None:
            np.clip(theta, self._limits[:, 0], self._limits[:, 1], out=theta)
        return theta

    def _within(self, theta: FloatArray, ee: ComplexArray, r: ComplexArray) -> NDArray[np.bool_]:
        """The cheap factors of ``fac()``: within the joint limits, and inside ``B``."""
        ok = np.ones(theta.shape[0], dtype=bool)
        if self._limits is not None:
            w = (theta + np.pi) % _TWO_PI - np.pi
            ok &= np.all((w >= self._limits[:, 0]) & (w <= self._limits[:, 1]), axis=1)
        if self.bounds is not None and not self._checker_has_bounds:
            # Links are convex (segments or rectangles): they stay in the box B
            # when all their corners do, and a corner is at most thickness / 2
            # from a joint. Joint j sits at ee - r_j.
            joints = np.concatenate((ee[:, None] - r, ee[:, None]), axis=1)
            h = self.chain.thickness / 2
            b = self.bounds
            ok &= np.all(
                (joints.real >= b[0] + h) & (joints.real <= b[2] - h)
                & (joints.imag >= b[1] + h) & (joints.imag <= b[3] - h),
                axis=1,
            )
        return ok

    def _collides(self, theta: FloatArray) -> NDArray[np.bool_]:
        return np.asarray(self.checker.in_collision(theta), dtype=bool)  # type: ignore[union-attr]

    @property
    def _free_space(self) -> bool:
        """No limits, no ``B``, no checker: every particle is feasible (``fac() = 1``)."""
        return self._limits is None and self.bounds is None and self.checker is None

    def _fac(self, theta: FloatArray, ee: ComplexArray, r: ComplexArray) -> NDArray[np.bool_] | None:
        """Feasibility factor of section 4.1 for every particle; None means all 1."""
        if self._free_space:
            return None
        ok = self._within(theta, ee, r)
        if self.checker is not None and ok.any():
            # Only the poses that passed the cheap tests go to the checker.
            idx = np.flatnonzero(ok)
            ok[idx] = ~self._collides(theta[idx])
        return ok

    def _fac_in_solve(self, ee: ComplexArray, r: ComplexArray, err: FloatArray) -> NDArray[np.bool_]:
        """``fac()`` of the cloud inside :meth:`solve`, with as few checker calls as possible.

        The start, when it waits to be checked, goes in the same batch as the
        particles. With ``_stop_early`` the particles within tolerance go
        first: if one of them is free, this iteration ends the solve and the
        other particles cannot change the answer (the estimate is then the
        free one within tolerance nearest the start), so they are not checked
        and stay marked infeasible. Otherwise the rest are checked, in one
        more call.
        """
        theta = self.particles
        ok = self._within(theta, ee, r)
        start, self._pending_start = self._pending_start, None
        if self.checker is None:
            return ok
        if self._stop_early:
            first = ok & (err <= self.tolerance)
            if first.any():
                idx = np.flatnonzero(first)
                free = ~self._collides(theta[idx])
                if free.any():
                    # A free pose within tolerance beats the start (which is
                    # not within tolerance, or it would not be pending).
                    ok[:] = False
                    ok[idx] = free
                    return ok
                ok[idx] = False  # checked: in collision
        idx = np.flatnonzero(ok)
        if start is None:
            if idx.size:
                ok[idx] = ~self._collides(theta[idx])
            return ok
        hit = self._collides(np.concatenate((start[0][None, :], theta[idx])))
        ok[idx] = ~hit[1:]
        if not hit[0]:
            self._set_start_best(*start)
        return ok

    # -- stage 1 --------------------------------------------------------------
    def initialise(self, initial: ArrayLike, rng: RNGLike = None) -> None:
        """Stage 1: ``N`` particles around ``initial``, equal weights.

        Particle 0 is ``initial`` itself; the others are ``initial`` plus
        Gaussian noise of width ``sigma`` radians in every joint (wrapped,
        clipped to the limits). Resets the estimate.

        Parameters
        ----------
        initial : (n,) array_like
            Start configuration, radians.
        rng : int, numpy.random.Generator or None
            Source of every random draw until the next ``initialise``.
        """
        theta0 = as_finite_array(initial, "initial", (self.chain.n_links,))
        self._initialise(theta0, as_generator(rng))

    def _initialise(self, theta0: FloatArray, gen: np.random.Generator) -> None:
        self.rng = gen
        self.initial = theta0
        cloud = theta0 + self.sigma * gen.standard_normal((self.n_particles, theta0.size))
        self.particles = self._project(cloud)
        inside = bool(((theta0 >= -np.pi) & (theta0 < np.pi)).all())
        first = theta0 if inside else _wrap_exact(theta0)
        if self._limits is not None:
            first = np.clip(first, self._limits[:, 0], self._limits[:, 1])
        self.particles[0] = first  # the start itself, bit for bit when in range
        # Then the cloud's kinematics give the start's too (_consider_initial).
        self._row0_is_start = first is theta0 or bool(np.array_equal(first, theta0))
        # The fresh state, shared read-only arrays (the stages replace them,
        # never write into them).
        if self._fresh[0].size != self.n_particles or self._fresh[4][0] != self.sigma:
            self._fresh = self._fresh_state()
        self.weights, self.errors, self.feasible, self.guided_mask, self.step_sigma = self._fresh
        self.last_indexes = None
        self._kin = None
        self._best = None
        self._best_error = np.inf
        self._best_distance = np.inf
        self._failures = 0
        self._stall = 0
        self._blocked = False
        self._respreads = 0

    # -- stage 2 --------------------------------------------------------------
    def predict(self, target: ArrayLike | None = None) -> None:
        """Stage 2 (exploration): move every particle.

        A particle is *guided* with probability ``guided``. When its
        end-effector is farther than ``fold * reach`` from ``target``, it turns
        a random joint (not the base) so that the end-effector is as far from
        the base as the target and then turns the base onto the target, when
        that joint's range allows. Otherwise it turns its base joint to point
        the end-effector at ``target`` (when ``swing``), then takes the damped
        least-squares step ``J^T (J J^T + lambda^2 I)^-1 e`` towards ``target``,
        with ``lambda^2 = c |e|^2`` and ``c`` drawn per particle log-uniformly
        in ``damping`` (so clones of one particle try different step
        lengths). The others take a Gaussian random-walk step of width
        ``min(sigma, |e| / (2 ||J||_F))`` radians when ``adaptive``
        (``sigma`` otherwise). Angles are wrapped to ``[-pi, pi)`` and clipped
        into the joint limits.

        Parameters
        ----------
        target : (2,) array_like, optional
            Where the guided particles head, scene units. Default: the target
            of the last :meth:`update`; with neither, every particle walks.
        """
        if target is not None:
            self._set_target(_check_target(target))
        self._predict()

    def _set_target(self, target: FloatArray) -> None:
        self.target = target
        self._target_c = complex(target[0], target[1])

    def _predict(self) -> None:
        theta = self.particles
        n = theta.shape[0]
        rng = self.rng
        noise = rng.standard_normal(theta.shape)
        if self.target is None:
            self.guided_mask = np.zeros(n, dtype=bool)
            self.step_sigma = np.full(n, self.sigma)
            self.particles = self._project(theta + self.sigma * noise)
            self._kin = None
            return
        ee, r = self._kinematics()
        to_target = self._target_c - self._base_c  # target seen from the base
        rel = ee - self._base_c if self._base_c else ee
        err = to_target - rel
        e = np.abs(err)
        rv = r.view(np.float64)
        s1 = np.einsum("ij,ij->i", rv, rv)  # ||J||_F^2 = trace(J J^T)
        if self.adaptive:
            # Walk at the scale of the particle's own error (|J d| ~ ||J||_F |d|).
            sig = np.minimum(self.sigma, e / np.sqrt(4.0 * s1 + 1e-300))
        else:
            sig = np.full(n, self.sigma)
        step = noise * sig[:, None]
        # One draw for the four per-particle choices: guided or not, the
        # damping factor c, and the joint and elbow of a folding particle.
        u = rng.random((4, n))
        guided = u[0] < self.guided
        if guided.any():
            # Fold where the linear model behind the damped least-squares step
            # is poor: far from the target, or where the step itself is long
            # (near a singular pose). Folding needs a joint after the base, and
            # the swing that completes it.
            folds = self.fold is not None and self.swing and theta.shape[1] > 1
            rest = guided  # the guided particles still without a step
            tried = None  # the ones that tried to fold (with a joint that could not)
            if folds:
                far = guided & (e > self.fold * self._reach)  # type: ignore[operator]
                if far.any():
                    rows, folded = self._fold(np.flatnonzero(far), u[2], u[3], rel, r, to_target)
                    step[rows] = folded
                    rest = guided.copy()
                    rest[rows] = False
                    tried = far
            if rest.any():
                dls, size2 = self._dls(rel, r, err, e, s1, u[1], to_target)
                step[rest] = dls[rest]
                if folds:
                    long = rest & (size2 > _FOLD_STEP**2)
                    if tried is not None:
                        long &= ~tried
                    if long.any():
                        rows, folded = self._fold(
                            np.flatnonzero(long), u[2], u[3], rel, r, to_target)
                        step[rows] = folded
            sig[guided] = 0.0
        self.guided_mask = guided
        self.step_sigma = sig
        theta = theta + step
        self.particles = self._project(theta)
        self._kin = None

    def _fold(
        self,
        rows: NDArray[np.intp],
        u: FloatArray,
        u_elbow: FloatArray,
        rel: ComplexArray,
        r: ComplexArray,
        to_target: complex,
    ) -> tuple[NDArray[np.intp], FloatArray]:
        """Fold-and-swing steps of the particles ``rows`` (those whose distance allows it).

        Particle ``i`` turns joint ``j = 1 + floor(u_i (n - 1))`` so that the
        end-effector is as far from the base as the target (:func:`_turn_to`),
        then the base turns the end-effector onto the target. When the target's
        distance is out of range for every particle's joint (typically a
        target near the base, from the straight arm), each uses two joints:
        a later joint ``j2`` first sets the distance from joint ``j`` to the
        end-effector to the middle of the range that makes the target's
        distance possible, then joint ``j`` folds as before. One particle in
        four takes the other elbow (the larger turn) at each fold. Particles
        neither can help are left out.

        Returns
        -------
        rows : (k,) ndarray of int
            The particles that fold.
        steps : (k, n) ndarray
            Their joint-angle steps, radians.
        """
        m = r.shape[1]
        k = np.arange(rows.size)
        rho2 = abs(to_target) ** 2
        pos = u[rows] * (m - 1)
        j = 1 + pos.astype(np.intp)
        other = np.where(u_elbow[rows] < _OTHER_ELBOW, -1.0, 1.0)  # -1: the other elbow
        x0 = rel[rows]  # base -> end-effector
        steps = np.zeros((rows.size, m))
        delta, ok, x = _turn_to(x0, r[rows, j], rho2, other)
        if m > 2 and not ok.any():
            # Two joints: the pivot j1 and a later j2 that first sets the
            # pivot's distance d to the end-effector. The pivot can then give
            # any distance in [| |p| - d |, |p| + d] (p: base -> pivot), and
            # j2 any d in [| |y - w| - |w| |, |y - w| + |w|] (y: pivot ->
            # end-effector, w: joint j2 -> end-effector): d is the middle of
            # the overlap of what is needed and what j2 can give.
            j = np.minimum(j, m - 2)
            j2 = j + 1 + ((pos % 1.0) * (m - 1 - j)).astype(np.intp)
            y, w = r[rows, j], r[rows, j2]
            ap, aw, ayw = np.abs(x0 - y), np.abs(w), np.abs(y - w)
            rho = math.sqrt(rho2)
            lo = np.maximum(np.abs(ap - rho), np.abs(ayw - aw))
            hi = np.minimum(ap + rho, ayw + aw)
            d = 0.5 * (lo + hi)
            delta2, ok2, y2 = _turn_to(y, w, d * d, other)
            steps[k, j2] = delta2
            delta, ok, x = _turn_to(x0 - y + y2, y2, rho2, other)
            ok &= ok2 & (lo <= hi)
        steps[k, j] = delta
        # The swing onto the target.
        turn = to_target * x.conj()
        steps[:, 0] += np.arctan2(turn.imag, turn.real)
        return rows[ok], steps[ok]

    def _dls(
        self,
        rel: ComplexArray,
        r: ComplexArray,
        err: ComplexArray,
        e: FloatArray,
        s1: FloatArray,
        u: FloatArray,
        to_target: complex,
    ) -> tuple[FloatArray, FloatArray]:
        """Swing and damped least-squares steps ``(N, n)`` of every particle, radians.

        Also returns the squared norm ``(N,)`` of each damped least-squares
        part (the swing left out: it is exact, not linearised), radians^2.
        """
        reach_to_target = abs(to_target)
        turn = None
        if self.swing and reach_to_target > 1e-12 * self._reach:
            # Turn the base so the end-effector points at the target: the
            # closest pose at the same distance from the base. Turning the
            # base turns every offset r_j alike, a complex rotation.
            w = to_target * rel.conj()
            rot = w / (np.abs(w) + 1e-300)
            turn = np.arctan2(w.imag, w.real)
            r = r * rot[:, None]
            radius = np.abs(rel)
            err = to_target * (1.0 - radius / reach_to_target)
            e2 = (reach_to_target - radius) ** 2
        else:
            e2 = e * e
        # Damped least squares, lambda^2 = c |e|^2. With complex e,
        # J J^T e = (s1 / 2) e - (s2 / 2) conj(e), so solving
        # (J J^T + lambda^2) y = e means alpha y - beta conj(y) = e:
        c = self._damping[0] * self._damping_ratio**u
        alpha = 0.5 * s1 + c * e2 + self._lambda_floor
        beta = 0.5 * np.einsum("ij,ij->i", r, r)
        y = (alpha * err + beta * err.conj()) / (alpha * alpha - np.abs(beta) ** 2)
        dls = (r.conj() * y[:, None]).imag  # J^T y
        size2 = np.einsum("ij,ij->i", dls, dls)
        if turn is not None:
            dls[:, 0] += turn
        return dls, size2

    # -- stage 3 --------------------------------------------------------------
    def update(self, target: ArrayLike) -> None:
        """Stage 3 (weight calculation): proximity to ``target`` times ``fac()``.

        ``w_i = fac(theta_i) exp(-e_i^2 / (2 s^2)) exp(kappa sum_j cos(theta_ij - theta0_j))``,
        normalised, where ``e_i`` is the end-effector's distance to the target
        (scene units), ``s`` the smallest ``e`` among the feasible particles,
        and the last factor a von Mises preference for the start ``theta0``
        with ``kappa = 1 / start_scale^2`` (for small differences it is
        ``exp(-(d / start_scale)^2 / 2)`` with ``d`` the joint-space distance).
        When no particle is feasible all weights are zero (see :meth:`mutate`).
        Also records the best feasible particle for :meth:`estimate`.

        Parameters
        ----------
        target : (2,) array_like
            Target position of the end-effector, scene units.
        """
        self._set_target(_check_target(target))
        self._update()

    def _update(self) -> None:
        ee, r = self._kinematics()
        err = np.abs(ee - self._target_c)
        self.errors = err
        if self._free_space:
            ok = None
            self.feasible = self._all_feasible  # shared, never written in place
            s = float(err.min())
        else:
            ok = (
                self._fac_in_solve(ee, r, err) if self._in_solve
                else self._fac(self.particles, ee, r)
            )
            self.feasible = ok
            if not ok.any():
                self.weights = np.zeros(err.shape)
                self._stall += 1
                return
            s = float(err[ok].min())
        # Width of the likelihood: the best feasible particle's error. Strong
        # selection, and it shrinks as the cloud closes in on the target.
        logw = (err * err) * (-0.5 / max(s * s, self._s2_floor))
        if self._kappa > 0:
            logw += self._kappa * np.cos(self.particles - self.initial).sum(axis=1)
        if ok is not None:
            logw[~ok] = -np.inf
        w = np.exp(logw - logw.max())
        w /= w.sum()
        self.weights = w
        before = self._best_error
        self._remember_best(err, ee, ok)
        self._stall = 0 if self._best_error < 0.99 * before else self._stall + 1
        if ok is not None:
            # Particles on the target, every one of them in collision: the
            # target is reachable, but not from this part of the joint space.
            tol = self.tolerance
            self._blocked = self._best_error > tol and bool((err <= tol).any())

    def _remember_best(self, err: FloatArray, ee: ComplexArray, ok: NDArray[np.bool_] | None) -> None:
        # Within tolerance, the candidate nearest the start wins; otherwise the
        # smallest error does. A pose within tolerance beats any that is not.
        cand = err if ok is None else np.where(ok, err, np.inf)
        i = int(cand.argmin())
        best = float(cand[i])
        tol = self.tolerance
        if best <= tol:
            inside = np.flatnonzero(cand <= tol)
            delta = (self.particles[inside] - self.initial + np.pi) % _TWO_PI - np.pi
            dist = np.sqrt(np.einsum("ij,ij->i", delta, delta))
            k = int(np.argmin(dist))
            if self._best_error > tol or dist[k] < self._best_distance:
                j = int(inside[k])
                self._set_best(self.particles[j], float(err[j]), complex(ee[j]), float(dist[k]))
        elif best < self._best_error:
            self._set_best(self.particles[i], best, complex(ee[i]), np.inf)

    def _set_best(self, theta: FloatArray, err: float, ee: complex, dist: float) -> None:
        self._best = theta.copy()
        self._best_error = err
        self._best_ee = ee
        self._best_distance = dist

    def _set_start_best(self, theta0: FloatArray, ee: complex) -> None:
        self._set_best(theta0, abs(ee - self._target_c), ee, 0.0)

    def _consider_initial(self, defer: bool = False) -> None:
        """Make the start a candidate estimate, if it is feasible (solve only).

        With ``defer``, a start that is not within tolerance and needs the
        checker is checked with the first iteration's particles instead, in
        the same batch (see :meth:`_fac_in_solve`).
        """
        theta0 = self.initial
        if self._row0_is_start:
            ee_all, r_all = self._kinematics()  # the first predict needs them too
            ee, r = ee_all[:1], r_all[:1]
        else:
            ee, r = self._forward(theta0[None])
        ee0 = complex(ee[0])
        if self._free_space or (self._last_free is not None and np.all(
            np.abs((theta0 - self._last_free + np.pi) % _TWO_PI - np.pi) <= 1e-12
        )):
            # The planner starts each stage where the last one ended: a pose
            # this filter returned (up to rounding, 1e-12 rad, far inside the
            # checkers' contact band) is known to be free: skip the checker.
            self._set_start_best(theta0, ee0)
            return
        if not self._within(theta0[None], ee, r)[0]:
            return
        if self.checker is None:
            self._set_start_best(theta0, ee0)
        elif defer and abs(ee0 - self._target_c) > self.tolerance:
            self._pending_start = (theta0, ee0)
        elif not self._collides(theta0[None])[0]:
            self._set_start_best(theta0, ee0)

    # -- stage 4 --------------------------------------------------------------
    def resample(self) -> bool:
        """Stage 4 (selection): filterpy resampling when the ESS is low.

        Runs the ``resampling`` scheme when the effective sample size
        ``1 / sum(w^2)`` of the weights falls below ``ess_threshold * N``;
        afterwards the weights are equal. Never runs on all-zero weights
        (there is nothing to select; :meth:`mutate` regenerates the cloud).
        The indexes filterpy chose are kept in ``last_indexes``.

        Returns
        -------
        bool
            Whether the cloud was resampled.
        """
        self.last_indexes = None
        w = self.weights
        n = self.n_particles
        total = w.sum()
        if not total > 0 or total * total >= self.ess_threshold * n * np.dot(w, w):
            return False
        if self._resampler._session is not None:
            idx = self._resampler(w)
        else:
            idx = self._resampler(w, rng=self.rng)
        self.particles = self.particles[idx]
        self.errors = self.errors[idx]
        self.feasible = self.feasible[idx]
        self.step_sigma = self.step_sigma[idx]
        if self._kin is not None:
            self._kin = (self._kin[0][idx], self._kin[1][idx])
        self.weights = np.full(n, 1.0 / n)
        self.last_indexes = idx
        return True

    # -- stage 5 --------------------------------------------------------------
    def mutate(self) -> int:
        """Stage 5 (mutation): replace zero-weight particles.

        Each particle of weight zero (infeasible, or negligibly light) is
        replaced by a clone of a heavy particle -- the heaviest first, in turn
        -- perturbed by Gaussian noise of width ``sigma`` radians. The clones
        are checked at the next :meth:`update`, as section 4.1 says. When
        every particle is infeasible the whole cloud is regenerated: around
        the best feasible pose seen, or, if there is none, half around the
        start with a width that doubles at each failure and half uniformly
        over the joint ranges.

        When the best error has not improved by 1 % for ``patience``
        iterations (the cloud is stuck, typically against an obstacle), or
        when the last update found particles on the target but every one of
        them infeasible (the target is reachable, just not from this part of
        the joint space), the lighter half of the cloud is re-spread: half of
        it around the best pose with a width that grows fourfold at each
        re-spread (pi at once after such a blocked iteration), half uniformly
        over the joint ranges, so the guided steps can descend -- and the far
        ones fold -- from new starting points.

        Returns
        -------
        int
            How many particles were replaced.
        """
        replaced = self._replace_zero_weights()
        if self.patience is not None and (self._stall >= self.patience or self._blocked) and (
            replaced < self.n_particles
        ):
            replaced += self._respread()
        return replaced

    def _replace_zero_weights(self) -> int:
        zero = self.weights <= 0
        if not zero.any():
            return 0
        k = int(zero.sum())
        n, m = self.particles.shape
        noise = self.rng.standard_normal((k, m))
        if k == n:
            self._failures += 1
            if self._best is not None:
                cloud = self._best + self.sigma * noise
                cloud[0] = self._best
            else:
                width = min(self.sigma * 2.0**self._failures, np.pi)
                cloud = self.initial + width * noise
                half = n // 2
                cloud[half:] = self.chain.sample(n - half, rng=self.rng)
            self.particles = self._project(cloud)
            self.weights = np.full(n, 1.0 / n)
            self.errors = np.full(n, np.nan)
            self.feasible = np.ones(n, dtype=bool)
            self._kin = None
            return n
        self._failures = 0
        heavy = np.argsort(-self.weights, kind="stable")[: n - k]
        parents = heavy[np.arange(k) % heavy.size]
        theta = self.particles.copy()
        theta[zero] = self._project(self.particles[parents] + self.sigma * noise)
        self.particles = theta
        w = self.weights.copy()
        w[zero] = w[parents]
        self.weights = w / w.sum()
        self.errors = self.errors.copy()
        self.errors[zero] = np.nan
        self.feasible = self.feasible.copy()
        self.feasible[zero] = False  # not yet verified
        self._kin = None
        return k

    def _respread(self) -> int:
        """Replace the lighter half of the cloud: wide clones of the best, and fresh poses."""
        n, m = self.particles.shape
        idx = np.argsort(self.weights, kind="stable")[: n // 2]
        if idx.size == 0:
            return 0
        self._respreads += 1
        # Blocked: the poses near the cloud just reached the target in
        # collision, so the clones spread over the whole circle at once.
        width = np.pi if self._blocked else min(self.sigma * 4.0**self._respreads, np.pi)
        centre = self._best if self._best is not None else self.initial
        half = idx.size // 2
        fresh = np.empty((idx.size, m))
        fresh[:half] = centre + width * self.rng.standard_normal((half, m))
        fresh[half:] = self.chain.sample(idx.size - half, rng=self.rng)
        theta = self.particles.copy()
        theta[idx] = self._project(fresh)
        self.particles = theta
        w = self.weights.copy()
        w[idx] = 1.0 / n
        self.weights = w / w.sum()
        self.errors = self.errors.copy()
        self.errors[idx] = np.nan
        self.feasible = self.feasible.copy()
        self.feasible[idx] = False  # not yet verified
        self._kin = None
        self._stall = 0
        self._blocked = False
        return int(idx.size)

    # -- estimate ---------------------------------------------------------------
    def estimate(self) -> tuple[FloatArray, float]:
        """The best feasible particle seen since :meth:`initialise`.

        Returns
        -------
        theta : (n,) ndarray
            Joint angles (radians, wrapped), checked free and within the
            limits; NaN when no feasible particle has been seen.
        error : float
            Its end-effector distance to the target (scene units); ``inf`` when
            there is none.
        """
        if self._best is None:
            return np.full(self.chain.n_links, np.nan), float("inf")
        return _wrap_exact(self._best), self._best_error

    # -- the loop -----------------------------------------------------------------
    def solve(
        self,
        target: ArrayLike,
        initial: ArrayLike | None = None,
        tolerance: float = 1e-3,
        max_iterations: int = 50,
        rng: RNGLike = None,
        history: bool = False,
    ) -> IKResult:
        """Run the filter until the end-effector is within ``tolerance`` of ``target``.

        Parameters
        ----------
        target : (2,) array_like
            Target of the end-effector, scene units.
        initial : (n,) array_like, optional
            Start configuration (radians); default all zeros, a singular pose
            the filter handles.
        tolerance : float
            Success when the end-effector is within this Euclidean distance of
            the target, scene units (> 0). The paper uses 1e-1 to 1e-6.
            Default 1e-3.
        max_iterations : int
            Predict/update cycles at most (>= 0); the paper uses 5 per
            intermediate target and 50 for the final one. Default 50.
        rng : int, numpy.random.Generator or None
            Source of randomness; the same seed gives the same result, and
            numpy's global random state is left as it was.
        history : bool
            Keep an :class:`~pfik.ik.result.IterationRecord` per iteration.

        Returns
        -------
        IKResult
            Never raises for an unreachable target: ``success`` is False and
            ``reason`` says why (see :data:`pfik.ik.result.REASONS`).

        Examples
        --------
        >>> import pfik
        >>> pf = ParticleFilterIK(pfik.Chain([1.0, 0.8, 0.6]))
        >>> pf.solve((5.0, 0.0), rng=0).reason
        'beyond_reach'
        """
        t0 = time.perf_counter()
        tgt = _check_target(target)
        tolerance = float(tolerance)
        if not (math.isfinite(tolerance) and tolerance > 0):
            raise ValueError(f"tolerance: expected a distance > 0 in scene units, got {tolerance!r}")
        if not is_integer(max_iterations) or max_iterations < 0:
            raise ValueError(f"max_iterations: expected an integer >= 0, got {max_iterations!r}")
        theta0 = (
            np.zeros(self.chain.n_links)
            if initial is None
            else _as_vector(initial, "initial", self.chain.n_links)
        )
        gen = as_generator(rng)
        self.tolerance = tolerance
        records: list[IterationRecord] | None = [] if history else None
        iterations = 0
        with contextlib.ExitStack() as stack:
            if self.ess_threshold > 0:
                # filterpy draws from numpy's global state: seed it from gen
                # (the session saves and restores it only if filterpy is called).
                if self._resampler._session is None:
                    stack.enter_context(self._resampler.session(gen))
                else:  # a batch shares one session; this solve seeds it afresh
                    self._resampler.reseed(gen)
            self._in_solve = True
            self._stop_early = records is None
            stack.callback(self._leave_solve)
            self._set_target(tgt)
            self._initialise(theta0, gen)
            self._consider_initial(defer=records is None and max_iterations > 0)
            if records is not None:
                records.append(self._record(0))
            while self._best_error > tolerance and iterations < max_iterations:
                iterations += 1
                self._predict()
                self._update()
                # Record the weighted cloud, before selection changes it.
                rec = self._record(iterations) if records is not None else None
                if self._best_error <= tolerance:
                    # Done: selecting and mutating a cloud that is not used
                    # again would be wasted work.
                    if rec is not None and records is not None:
                        records.append(rec)
                    break
                resampled = self.resample()
                mutated = self.mutate()
                if rec is not None and records is not None:
                    records.append(
                        replace(rec, resampled=resampled, indexes=self.last_indexes,
                                mutated=mutated)
                    )
        best, err = self.estimate()
        success = err <= tolerance
        if self._best is not None:
            self._last_free = best.copy()
            ee = np.array([self._best_ee.real, self._best_ee.imag])
        else:
            self._last_free = None
            ee = np.full(2, np.nan)
        return IKResult(
            configuration=best,
            end_effector=ee,
            error=err,
            iterations=iterations,
            success=bool(success),
            reason=None if success else self._reason(tgt),
            elapsed=time.perf_counter() - t0,
            target=tgt,
            history=records,
        )

    def _leave_solve(self) -> None:
        self._in_solve = False
        self._stop_early = False
        self._pending_start = None

    @contextlib.contextmanager
    def session(self) -> Iterator[ParticleFilterIK]:
        """Block in which many solves share one save/restore of numpy's global state.

        filterpy's resampling draws from numpy's global random state, which
        every solve saves, seeds from its own ``rng`` and restores -- about 70
        microseconds. Inside this block it is saved once and restored at the
        end; each solve still seeds it from its own ``rng``, so results are
        exactly those of separate calls. :func:`pfik.ik.solve_ik` uses it for
        batches.

        Examples
        --------
        >>> import pfik
        >>> pf = ParticleFilterIK(pfik.Chain([1.0, 0.8, 0.6]))
        >>> with pf.session():
        ...     results = [pf.solve(t, rng=0) for t in [(1.0, 1.0), (0.5, 1.5)]]
        >>> [r.success for r in results]
        [True, True]
        """
        with self._resampler.session(None):
            yield self

    def solve_many(
        self,
        targets: ArrayLike,
        initial: ArrayLike | None = None,
        tolerance: float = 1e-3,
        max_iterations: int = 50,
        rng: RNGLike = None,
        history: bool = False,
    ) -> list[IKResult]:
        """:meth:`solve` for each row of ``targets`` ``(M, 2)``.

        Each target gets its own random stream, derived from the seed *and*
        the target's coordinates (:func:`target_stream`), so the targets of a
        batch are independent, and ``solve_many(T, rng=s)[i]`` is exactly
        ``solve_many(T[i:i+1], rng=s)[0]`` whatever else is in the batch. A
        Generator (or None) first yields one int seed.
        """
        pts = as_finite_array(targets, "targets", (-1, 2))
        seed = _shared_seed(rng)
        with self.session():
            return [
                self.solve(t, initial, tolerance, max_iterations, rng=target_stream(seed, t),
                           history=history)
                for t in pts
            ]

    def _record(self, iteration: int) -> IterationRecord:
        best, err = self.estimate()
        errors, feasible = self.errors, self.feasible
        if iteration == 0:
            # The initial cloud has equal weights and was not scored; show
            # its errors and feasibility all the same.
            ee, r = self._kinematics()
            errors = np.abs(ee - self._target_c)
            ok = self._fac(self.particles, ee, r)
            feasible = np.ones(errors.shape, dtype=bool) if ok is None else ok
        return IterationRecord(
            iteration=iteration,
            particles=self.particles.copy(),
            weights=self.weights.copy(),
            errors=errors.copy(),
            feasible=feasible.copy(),
            guided=self.guided_mask.copy(),
            sigma=self.step_sigma.copy(),
            ess=effective_sample_size(self.weights),
            resampled=False,
            indexes=None,
            mutated=0,
            best=best,
            best_error=err,
        )

    def _reason(self, target: FloatArray) -> str:
        if self._best is None:
            return "no_feasible_pose"
        r = float(np.hypot(*(target - self._base)))
        tol = self.tolerance
        if r > self._reach + tol or r < self.chain.inner_reach - tol:
            return "beyond_reach"
        bounds = self.bounds if self.bounds is not None else _bounds_of(self.checker)
        if bounds is not None and not (
            bounds[0] <= target[0] <= bounds[2] and bounds[1] <= target[1] <= bounds[3]
        ):
            return "target_outside_bounds"
        if self.obstacles:
            p = Point(target)
            if any(Polygon(poly).intersects(p) for poly in self.obstacles):
                return "target_in_obstacle"
        return "max_iterations"



def _turn_to(
    x: ComplexArray, v: ComplexArray, d2: float | FloatArray, other: FloatArray
) -> tuple[FloatArray, NDArray[np.bool_], ComplexArray]:
    """Turn a joint so that a point lies at distance ``sqrt(d2)`` from a pivot (law of cosines).

    The point is ``x`` from the pivot and ``v`` from the joint, so the joint
    is at ``p = x - v``; turning the joint by ``delta`` moves the point to
    ``p + v e^{i delta}``, whose squared distance is ``|p|^2 + |v|^2 + 2 |p v|
    cos(psi + delta)`` with ``psi = arg(conj(p) v)``. Since ``|x|^2 = |p|^2 +
    |v|^2 + 2 Re(conj(p) v)``, it equals ``d2`` when ``cos(psi + delta) = k``,
    ``k = (Re(conj(p) v) + (d2 - |x|^2) / 2) / |p v|``. Of the two turns
    ``+-acos(k) - psi`` the smaller is ``copysign(acos(k), psi) - psi``, within
    ``[-pi, pi]``; where ``other`` is -1 (not 1), the other one, within
    ``[-2 pi, 2 pi]`` (the filter wraps the angles it steps to).

    Returns
    -------
    delta : ndarray
        The turns, radians.
    ok : ndarray of bool
        Where ``|k| <= 1``: the distance is within the joint's range.
    x : ndarray
        The point after the turn, seen from the pivot.
    """
    pv = (x - v).conj() * v
    ax = np.abs(x)
    k = (pv.real + 0.5 * (d2 - ax * ax)) / (np.abs(pv) + 1e-300)
    ok = np.abs(k) <= 1.0
    psi = np.arctan2(pv.imag, pv.real)
    delta = np.copysign(np.arccos(np.maximum(np.minimum(k, 1.0), -1.0)), psi) * other - psi
    return delta, ok, x + v * (np.exp(1j * delta) - 1.0)

def _tests_bounds(checker: object, bounds: FloatArray) -> bool:
    """Whether ``checker`` is a :class:`pfik.collision.CollisionChecker` that tests ``bounds``."""
    from pfik.collision import CollisionChecker

    b = _bounds_of(checker) if isinstance(checker, CollisionChecker) else None
    return b is not None and bool(np.array_equal(b, bounds))


def _bounds_of(checker: object) -> FloatArray | None:
    """The environment B a checker was built with, when it tells."""
    b = getattr(checker, "bounds", None)
    if b is None:
        return None
    try:
        arr = np.asarray(b, dtype=float).reshape(4)
    except (TypeError, ValueError):
        return None
    return arr if np.all(np.isfinite(arr)) else None


def _wrap_exact(theta: FloatArray) -> FloatArray:
    """Wrap to [-pi, pi), leaving angles already in range bit for bit as they are.

    The planner hands poses back in as the next start, and compares them.
    Always a new array.
    """
    inside = (theta >= -np.pi) & (theta < np.pi)
    if inside.all():
        return theta.copy()
    return np.where(inside, theta, wrap_angles(theta))


def target_stream(seed: int, target: ArrayLike) -> np.random.Generator:
    """The random stream of one target in a batch: seeded by ``seed`` and the target.

    Examples
    --------
    >>> a = target_stream(7, (1.0, 2.0)).random()
    >>> a == target_stream(7, (1.0, 2.0)).random(), a == target_stream(7, (1.0, 2.5)).random()
    (True, False)
    """
    words = np.frombuffer(np.asarray(target, dtype=np.float64).tobytes(), dtype=np.uint32)
    return np.random.default_rng([int(seed), *words.tolist()])


def _shared_seed(rng: RNGLike) -> int:
    """One int seed that every target of a batch uses."""
    if isinstance(rng, np.random.Generator) or rng is None:
        return int(as_generator(rng).integers(2**63))
    as_generator(rng)  # validates the seed
    return int(rng)

