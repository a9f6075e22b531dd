"""filterpy's resampling schemes, guarded and seeded for use inside pfik.

The particle filter's selection stage (section 4, steps 4-5 of the paper)
resamples with the schemes of :mod:`filterpy.monte_carlo` -- systematic,
stratified, residual and multinomial -- chosen by name. They are called, not
rewritten. This module only protects them:

* **Weights.** filterpy's ``systematic_resample`` and ``stratified_resample``
  walk the cumulative sum of the weights until it passes ``N`` evenly spaced
  positions; when the weights sum to a rounding error below 1 (or are all
  zero) the walk runs past the end and raises ``IndexError``. :func:`safe_weights`
  rejects NaN, negative and all-zero weights with a ``ValueError`` and
  normalises the rest so that the cumulative sum ends just *above* 1, the
  margin going to the last positive weight (so a zero-weight particle can
  never be picked).
* **Randomness.** filterpy draws from numpy's *global* random state. pfik
  seeds that state from the caller's :class:`numpy.random.Generator` for the
  duration of the call and restores it afterwards
  (:func:`pfik._random.global_state_from`), so the same seed gives the same
  indexes and the caller's ``numpy.random`` stream is left untouched.
* **Threads.** The global state is one per process, so the seed, filterpy's
  draws and the restore happen under one module lock, held for that call
  only (tens of microseconds, never over a solve or a plan): two threads
  resampling at once each get exactly the indexes they would get alone.
  Code outside pfik that draws from ``numpy.random``'s global state in
  another thread at that very moment is not protected by the lock.
* **Output.** the returned indexes are checked to lie in ``[0, N)`` and to
  point at particles of positive weight.

A known filterpy issue: its ``residual_resample`` draws the remainder from
``weights - floor(N * weights)`` instead of ``N * weights - floor(N * weights)``
(filterpy issue #290), which biases the random part towards the heavy
particles. pfik keeps filterpy's behaviour (the deterministic copies are
right, the indexes are valid and zero-weight particles are never chosen) and
notebook 04 shows the effect; prefer ``"systematic"`` (the default) or
``"stratified"``.

References
----------
R. Labbe, *FilterPy*, ``filterpy.monte_carlo`` (MIT licence),
https://github.com/rlabbe/filterpy.

R. Douc, O. Cappé, E. Moulines, "Comparison of resampling schemes for particle
filtering", ISPA 2005.
"""

from __future__ import annotations

import importlib
import threading
from collections.abc import Callable, Iterator, MutableMapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pfik._random import RNGLike, as_generator, global_state_from

__all__ = [
    "SCHEMES",
    "SCHEME_NAMES",
    "check_scheme",
    "effective_sample_size",
    "resample",
    "safe_weights",
]

Scheme = Callable[[NDArray[np.float64]], NDArray[np.integer]]

#: The names of filterpy's schemes, in :data:`SCHEMES`'s order.
SCHEME_NAMES = ("systematic", "stratified", "residual", "multinomial")


class _Schemes(MutableMapping[str, Scheme]):
    """filterpy's resampling functions by name, imported on first use.

    ``import filterpy`` loads its Kalman filters and, through them, scipy.stats
    (about a second on a cold start); the names are known without it, so a
    command-line ``--help`` or ``pfik scene list`` never pays for it.
    """

    def __init__(self) -> None:
        self._functions: dict[str, Scheme] | None = None

    def _loaded(self) -> dict[str, Scheme]:
        if self._functions is None:
            monte_carlo = importlib.import_module("filterpy.monte_carlo")
            self._functions = {n: getattr(monte_carlo, f"{n}_resample") for n in SCHEME_NAMES}
        return self._functions

    def __getitem__(self, name: str) -> Scheme:
        return self._loaded()[name]

    def __setitem__(self, name: str, function: Scheme) -> None:
        self._loaded()[name] = function

    def __delitem__(self, name: str) -> None:
        del self._loaded()[name]

    def _names(self) -> dict[str, Scheme] | tuple[str, ...]:
        return SCHEME_NAMES if self._functions is None else self._functions

    def __iter__(self) -> Iterator[str]:
        return iter(self._names())

    def __len__(self) -> int:
        return len(self._names())

    def __contains__(self, name: object) -> bool:
        return name in self._names()


#: filterpy's resampling functions by name (filterpy is imported on first lookup).
SCHEMES: MutableMapping[str, Scheme] = _Schemes()

# Margin by which the cumulative sum is made to exceed 1 (see safe_weights).
_MARGIN = 1e-12


def safe_weights(weights: ArrayLike, name: str = "weights") -> NDArray[np.float64]:
    """Normalised copy of ``weights`` that filterpy's schemes cannot index past.

    Parameters
    ----------
    weights : (N,) array_like
        Non-negative, finite weights, at least one positive. They need not sum
        to one.
    name : str
        Argument name used in error messages.

    Returns
    -------
    (N,) ndarray
        Weights proportional to the input whose cumulative sum ends slightly
        above 1 (by ``1e-12``, added to the last positive weight).

    Raises
    ------
    ValueError
        For a wrong shape, NaN/inf, negative values, or all-zero weights.

    Examples
    --------
    >>> w = safe_weights([0.2, 0.3, 0.499])
    >>> bool(np.cumsum(w)[-1] > 1.0)
    True
    """
    w = np.array(weights, dtype=float)
    if w.ndim != 1 or w.size == 0:
        raise ValueError(f"{name}: expected shape (N,) with N >= 1, got shape {w.shape}")
    if not np.all(np.isfinite(w)):
        i = int(np.flatnonzero(~np.isfinite(w))[0])
        raise ValueError(f"{name}: expected finite weights, got {float(w[i])!r} at index {i}")
    if np.any(w < 0):
        i = int(np.flatnonzero(w < 0)[0])
        raise ValueError(f"{name}: expected weights >= 0, got {float(w[i])!r} at index {i}")
    total = w.sum()
    if not total > 0:
        raise ValueError(
            f"{name}: every one of the {w.size} weights is zero; at least one must be positive"
        )
    w /= total
    last = int(np.flatnonzero(w > 0)[-1])
    # Rounding can leave the cumulative sum a few ulps below 1; push it over.
    while np.cumsum(w)[-1] <= 1.0:
        w[last] += 1.0 - np.cumsum(w)[-1] + _MARGIN
    return w


def effective_sample_size(weights: ArrayLike) -> float:
    r"""Effective sample size :math:`1 / \sum_i w_i^2` of normalised weights :math:`w_i`.

    ``N`` for equal weights, 1 when one particle carries all the weight, 0 when
    every weight is zero.

    Examples
    --------
    >>> effective_sample_size([0.25, 0.25, 0.25, 0.25])
    4.0
    >>> effective_sample_size([1.0, 0.0, 0.0])
    1.0
    """
    w = np.asarray(weights, dtype=float)
    total = w.sum()
    if not total > 0:
        return 0.0
    w = w / total
    return float(1.0 / np.dot(w, w))


def check_scheme(scheme: str) -> str:
    """``scheme`` when it names one of :data:`SCHEMES`, else ``ValueError`` naming it."""
    if not isinstance(scheme, str) or scheme not in SCHEMES:
        raise ValueError(f"resampling: expected one of {sorted(SCHEMES)}, got {scheme!r}")
    return scheme


# numpy's global random state is one per process: seeding it, filterpy's
# draws and the restore must not interleave between threads.
_GLOBAL_STATE = threading.Lock()


def _checked(indexes: NDArray[np.integer], w: NDArray[np.float64]) -> NDArray[np.intp]:
    idx = np.asarray(indexes, dtype=np.intp)
    n = w.size
    if idx.shape != (n,) or np.any(idx < 0) or np.any(idx >= n):
        raise RuntimeError(f"filterpy returned invalid resampling indexes {idx.tolist()}")
    bad = w[idx] <= 0
    if np.any(bad):
        # Only reachable through a draw of exactly 0.0 in filterpy's residual
        # scheme (probability 2**-53): keep the invariant that infeasible
        # particles are never cloned.
        idx = idx.copy()
        idx[bad] = int(np.argmax(w))
    return idx


def resample(
    weights: ArrayLike, scheme: str = "systematic", rng: RNGLike = None
) -> NDArray[np.intp]:
    """Resample with filterpy's ``scheme``: indexes of the particles to keep.

    Parameters
    ----------
    weights : (N,) array_like
        Non-negative weights, at least one positive (normalised here).
    scheme : {"systematic", "stratified", "residual", "multinomial"}
        Which of :mod:`filterpy.monte_carlo`'s functions to call.
    rng : int, numpy.random.Generator or None
        Seeds filterpy's draws; numpy's global random state is restored
        afterwards.

    Returns
    -------
    (N,) ndarray of int
        ``particles[indexes]`` is the resampled cloud. Zero-weight particles
        are never chosen.

    Examples
    --------
    >>> resample([0.4, 0.0, 0.35, 0.25], "stratified", rng=0).tolist()
    [0, 0, 2, 3]
    """
    fn = SCHEMES[check_scheme(scheme)]
    w = safe_weights(weights)
    gen = as_generator(rng)
    with _GLOBAL_STATE, global_state_from(gen), np.errstate(divide="ignore", invalid="ignore"):
        # filterpy's residual scheme divides by a residual sum that can be
        # zero when the copies use up every slot; nothing is drawn then.
        indexes = fn(w)
    return _checked(indexes, w)
