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
  indexes and the caller's ``numpy.random`` stream is left untouched. Saving
  and restoring the global state costs about 70 microseconds; a
  :meth:`Resampler.session` pays it once for many calls (one solve).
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

import contextlib
from collections.abc import Callable, Iterator

import numpy as np
from filterpy.monte_carlo import (
    multinomial_resample,
    residual_resample,
    stratified_resample,
    systematic_resample,
)
from numpy.typing import ArrayLike, NDArray

from pfik._random import RNGLike, as_generator, global_state_from

__all__ = [
    "SCHEMES",
    "Resampler",
    "effective_sample_size",
    "resample",
    "safe_weights",
]

#: filterpy's resampling functions by name.
SCHEMES: dict[str, Callable[[NDArray[np.float64]], NDArray[np.integer]]] = {
    "systematic": systematic_resample,
    "stratified": stratified_resample,
    "residual": residual_resample,
    "multinomial": multinomial_resample,
}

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
    """Effective sample size ``1 / sum(w_i**2)`` of normalised weights.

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


def _scheme(scheme: str) -> Callable[[NDArray[np.float64]], NDArray[np.integer]]:
    try:
        return SCHEMES[scheme]
    except (KeyError, TypeError):
        raise ValueError(
            f"resampling: expected one of {sorted(SCHEMES)}, got {scheme!r}"
        ) from None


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


class Resampler:
    """One of filterpy's resampling schemes, chosen by name, seeded and guarded.

    Parameters
    ----------
    scheme : {"systematic", "stratified", "residual", "multinomial"}
        The filterpy function to call. Default ``"systematic"``.

    Examples
    --------
    >>> r = Resampler("systematic")
    >>> r([0.0, 0.5, 0.5, 0.0], rng=1).tolist()
    [1, 1, 2, 2]
    >>> import numpy as np
    >>> gen = np.random.default_rng(0)
    >>> with r.session(gen):  # one save/restore of numpy's global state for many calls
    ...     a = r([0.1, 0.2, 0.7])
    ...     b = r([0.7, 0.2, 0.1])
    """

    def __init__(self, scheme: str = "systematic") -> None:
        self._fn = _scheme(scheme)
        self.scheme = scheme
        self._session: tuple[np.random.Generator, contextlib.ExitStack] | None = None
        self._borrowed = False
        self._pending = False

    def __repr__(self) -> str:
        return f"Resampler({self.scheme!r})"

    def __call__(self, weights: ArrayLike, rng: RNGLike = None) -> NDArray[np.intp]:
        """Indexes of the particles to keep, shape ``(N,)``.

        Inside :meth:`session` the session's generator is used and ``rng`` must
        be ``None``; outside one, ``rng`` seeds this call alone.
        """
        w = safe_weights(weights)
        with np.errstate(divide="ignore", invalid="ignore"):
            # filterpy's residual scheme divides by a residual sum that can be
            # zero when the copies use up every slot; nothing is drawn then.
            if self._session is None:
                with global_state_from(as_generator(rng)):
                    return _checked(self._fn(w), w)
            if rng is not None:
                raise ValueError("rng: a Resampler session already fixes the generator")
            gen, stack = self._session
            if not self._borrowed:
                stack.enter_context(global_state_from(gen))
                self._borrowed = True
                self._pending = False
            elif self._pending:
                # The state is already saved; seed it as global_state_from
                # does, so a solve inside a shared session draws exactly what
                # it would draw alone.
                np.random.seed(int(gen.integers(2**32)))  # noqa: NPY002 (filterpy's state)
                self._pending = False
            return _checked(self._fn(w), w)

    def reseed(self, rng: RNGLike) -> None:
        """Inside a session: draw from ``rng`` from the next call on.

        The next call seeds numpy's global state from ``rng`` (as a fresh
        session would) without saving it again, so one session can serve many
        independent solves -- a batch -- at the cost of one save and restore.
        """
        if self._session is None:
            raise RuntimeError("Resampler.reseed: no session is open")
        self._session = (as_generator(rng), self._session[1])
        self._pending = True

    @contextlib.contextmanager
    def session(self, rng: RNGLike = None) -> Iterator[Resampler]:
        """Block in which many calls share one save/restore of numpy's global state.

        The global state is seeded from ``rng`` at the first call inside the
        block (not at all if nothing is resampled) and restored when the block
        ends, also on error.
        """
        if self._session is not None:
            raise RuntimeError("Resampler.session: a session is already open")
        stack = contextlib.ExitStack()
        self._session = (as_generator(rng), stack)
        self._borrowed = False
        self._pending = False
        try:
            with stack:
                yield self
        finally:
            self._session = None
            self._borrowed = False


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
    return Resampler(scheme)(weights, rng=rng)
