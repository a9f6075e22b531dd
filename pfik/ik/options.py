"""Checking what a particle filter is given: its options and a solve's arguments.

:func:`filter_spec` validates the options of :class:`pfik.ik.ParticleFilterIK`
and builds its :class:`~pfik.ik.cloud.FilterSpec`; :func:`as_vector` and
:func:`check_limits` check the arguments of a solve. Every error is a
``ValueError`` naming the argument, its value and what was expected.

Examples
--------
>>> import pfik
>>> from pfik.ik import ParticleFilterIK
>>> ParticleFilterIK(pfik.Chain([1.0, 1.0]), guided=0.0).spec.ess_threshold  # the paper's selection
0.5
>>> check_limits(1e-3, 50)
(0.001, 50)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pfik._validate import as_finite_array, as_number, is_integer
from pfik.chain import Chain
from pfik.ik.cloud import MAX_PARTICLES, FilterSpec, FloatArray
from pfik.ik.presets import compose
from pfik.ik.proposals import Fold, Proposal
from pfik.ik.resampling import check_scheme

__all__ = ["as_vector", "check_limits", "filter_spec", "fraction"]


def as_vector(value: ArrayLike, name: str, n: int) -> FloatArray:
    """``value`` as a new finite float array of shape ``(n,)``, or ``ValueError`` naming it.

    A float array of the right shape (what the planner and the benchmarks
    pass, thousands of times) skips the general validation: a finite dot
    product means finite entries (an overflow takes the general way).
    """
    if type(value) is np.ndarray and value.shape == (n,) and value.dtype == np.float64:
        arr = value.copy()
        if math.isfinite(arr.dot(arr)):
            return arr
    return as_finite_array(value, name, (n,))


def fraction(name: str, value: float) -> float:
    """``value`` as a float in ``[0, 1]``, or ``ValueError`` naming it."""
    number = float(value)
    if not (np.isfinite(number) and 0.0 <= number <= 1.0):
        raise ValueError(f"{name}: expected a number in [0, 1], got {value!r}")
    return number


def check_limits(tolerance: float, max_iterations: int) -> tuple[float, int]:
    """A solve's ``tolerance`` (scene units, > 0) and ``max_iterations`` (>= 0), checked."""
    tol = as_number(tolerance, "tolerance", "a distance > 0 in scene units")
    if not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"tolerance: expected a distance > 0 in scene units, got {tolerance!r}")
    if not is_integer(max_iterations) or max_iterations < 0:
        raise ValueError(f"max_iterations: expected an integer >= 0, got {max_iterations!r}")
    return tol, int(max_iterations)


def filter_spec(
    chain: Chain,
    *,
    n_particles: int,
    sigma: float,
    resampling: str,
    ess_threshold: float | None,
    guided: float,
    adaptive: bool,
    start_scale: float,
    damping: Any,
    patience: int | None,
    swing: bool,
    fold: float | None,
    proposals: Sequence[tuple[float, Proposal]] | None,
    direct: bool | None,
    self_motion: float | None,
    clutter: bool,
) -> FilterSpec:
    """The :class:`FilterSpec` of :class:`pfik.ik.ParticleFilterIK`'s options (see there).

    Every option is given: their defaults are declared once, in the
    signature of :class:`~pfik.ik.ParticleFilterIK`.
    """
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
    guided = fraction("guided", guided)
    if ess_threshold is None:
        ess_threshold = 0.0 if guided >= 0.75 else 0.5
    ess_threshold = fraction("ess_threshold", ess_threshold)
    if start_scale != np.inf:  # inf switches the preference off
        start_scale = as_number(start_scale, "start_scale", "a distance > 0 in radians")
    if not start_scale > 0:
        raise ValueError(f"start_scale: expected a distance > 0 in radians, got {start_scale!r}")
    if patience is not None and (not is_integer(patience) or patience < 1):
        raise ValueError(f"patience: expected an integer >= 1 or None, got {patience!r}")
    if direct is None:  # stage 0 goes with the composition that folds
        direct = proposals is None and fold is not None and bool(swing) and guided > 0
    elif not isinstance(direct, bool | np.bool_):
        raise ValueError(f"direct: expected True, False or None, got {direct!r}")
    if proposals is None:
        proposals = compose(sigma, guided, adaptive, damping, swing, fold, self_motion,
                            clutter=clutter)
    proposals = tuple((float(f), p) for f, p in proposals)
    total = sum(f for f, _ in proposals)
    if not proposals or any(not f > 0 for f, _ in proposals) or abs(total - 1.0) > 1e-9:
        raise ValueError(
            f"proposals: expected (fraction, proposal) pairs with fractions > 0 summing "
            f"to 1, got fractions {[f for f, _ in proposals]}"
        )
    return FilterSpec(
        chain=chain, n_particles=int(n_particles), sigma=sigma, proposals=proposals,
        resampling=resampling, ess_threshold=ess_threshold, start_scale=start_scale,
        patience=None if patience is None else int(patience),
        direct=(Fold().far if fold is None else float(fold)) if direct else None,
    )
