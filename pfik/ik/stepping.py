"""Stepping the filter's stages one at a time, like a filterpy filter (notebook 04).

:class:`Stepping` gives :class:`pfik.ik.ParticleFilterIK` the methods
``initialise``, ``direct`` (stage 0, pfik's preset), ``predict``,
``update``, ``resample``, ``mutate`` and ``estimate``. Each runs one pure
stage function of :mod:`pfik.ik.stages` on a cloud the filter keeps for
inspection (``cloud``, and ``particles``,
``weights``, ... of its one cloud). :meth:`~pfik.ik.ParticleFilterIK.solve`
never reads that cloud: it is for looking at, nothing carries into a solve.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pfik._random import RNGLike, as_generator
from pfik._validate import as_finite_array
from pfik.chain import wrap_angles
from pfik.ik import stages
from pfik.ik.best import set_best
from pfik.ik.cloud import Cloud, FilterSpec, FloatArray
from pfik.ik.feasibility import Feasibility

__all__ = ["Stepping"]


class Stepping:
    """The stage-by-stage methods of a filter with ``spec`` and ``feasibility``.

    Examples
    --------
    >>> import pfik
    >>> from pfik.ik import ParticleFilterIK
    >>> pf = ParticleFilterIK(pfik.Chain([1.0, 0.8, 0.6]))
    >>> pf.initialise([0.0, 0.0, 0.0], rng=1)
    >>> pf.update((1.2, 0.9))
    >>> pf.predict()
    >>> pf.update((1.2, 0.9))
    >>> resampled, replaced = pf.resample(), pf.mutate()
    >>> theta, error = pf.estimate()
    >>> theta.shape, pf.particles.shape
    ((3,), (25, 3))
    """

    spec: FilterSpec
    feasibility: Feasibility
    cloud: Cloud | None = None
    target: FloatArray | None = None
    tolerance: float = 1e-3
    rng: np.random.Generator

    def initialise(self, initial: ArrayLike, rng: RNGLike = None) -> None:
        """Stage 1 on the kept cloud: ``N`` particles around ``initial`` (radians).

        ``rng`` is the source of every draw until the next ``initialise``.
        """
        self.rng = as_generator(rng)
        theta0 = as_finite_array(initial, "initial", (self.spec.chain.n_links,))
        self.cloud = stages.initialise(self.spec, self.feasibility, theta0[None], None,
                                       self.tolerance, self.rng)

    def _cloud(self) -> Cloud:
        if self.cloud is None:
            raise RuntimeError("ParticleFilterIK: call initialise() before the other stages")
        return self.cloud

    def _aim(self, target: ArrayLike | None) -> FloatArray:
        if target is not None:
            self.target = as_finite_array(target, "target", (2,))
        if self.target is None:
            raise ValueError("target: expected a point (x, y) in scene units, got None "
                             "and no earlier update() to take one from")
        return self.target

    def direct(self, target: ArrayLike) -> bool:
        """Stage 0 on the kept cloud's start: whether a closed-form fold answers ``target``.

        :func:`pfik.ik.direct.fold_start` (filters with ``spec.direct``, the
        ``"pfik"`` preset; always False for the others). An answer becomes
        the kept cloud's best, so :meth:`estimate` returns what
        :meth:`~pfik.ik.ParticleFilterIK.solve` returns (which stops there,
        without a cloud). Nothing is drawn: the stages after it see the same
        ``rng`` as without it.
        """
        aim = self._aim(target)
        cloud = self._cloud()
        if self.spec.direct is None:
            return False
        hit = stages.fold_start(self.spec, self.feasibility, cloud.start, aim[None],
                                self.tolerance, self.spec.direct)
        if hit.found[0]:
            delta = wrap_angles(hit.theta - cloud.start)
            self.cloud = set_best(cloud, hit.found, hit.theta, hit.end_effector, hit.error,
                                  np.sqrt(np.einsum("ij,ij->i", delta, delta)))
        return bool(hit.found[0])

    def predict(self, target: ArrayLike | None = None) -> None:
        """Stage 2 on the kept cloud (``target``: default the last update's)."""
        aim = self._aim(target)
        self.cloud = stages.predict(self._cloud(), self.spec, aim[None], self.rng)

    def update(self, target: ArrayLike) -> None:
        """Stage 3 on the kept cloud: weights from ``target`` (scene units), every particle checked."""
        aim = self._aim(target)
        self.cloud = stages.weights(self._cloud(), self.spec, self.feasibility, aim[None],
                                    self.tolerance, near_target_first=False)

    def resample(self) -> bool:
        """Stage 4 on the kept cloud; whether it resampled (indexes in ``last_indexes``)."""
        self.cloud = stages.resample(self._cloud(), self.spec, self.rng)
        return bool(self.cloud.resampled[0])

    def mutate(self) -> int:
        """Stage 5 on the kept cloud; how many particles were replaced."""
        self.cloud = stages.mutate(self._cloud(), self.spec, self.rng)
        return int(self.cloud.mutated[0])

    def estimate(self) -> tuple[FloatArray, float]:
        """The best feasible particle of the kept cloud and its error (scene units)."""
        best, err = stages.estimate(self._cloud())
        return best[0], float(err[0])

    # The kept cloud's arrays, one row per particle.
    particles = property(lambda self: self._cloud().particles[0])
    weights = property(lambda self: self._cloud().weights[0])
    errors = property(lambda self: self._cloud().errors[0])
    feasible = property(lambda self: self._cloud().feasible[0])
    guided_mask = property(lambda self: self._cloud().guided[0])
    step_sigma = property(lambda self: self._cloud().step_sigma[0])

    @property
    def last_indexes(self) -> NDArray[np.intp] | None:
        """filterpy's indexes of the last :meth:`resample`, or None if it did not resample."""
        cloud = self._cloud()
        return cloud.indexes[0] if cloud.resampled[0] else None
