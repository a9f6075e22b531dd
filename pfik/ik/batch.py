"""Many targets at once: :func:`solve_batch` returns one :class:`~pfik.ik.result.BatchResult`.

The targets go through the filter's stages together, in chunks of
``CHUNK`` targets: one cloud per target, all stepped by the same vectorised
stage functions (:meth:`pfik.ik.ParticleFilterIK.run`), so a stage costs a
few numpy calls per chunk, not per target, and a target leaves the loop as
soon as it is solved. The results go straight into preallocated arrays.

Randomness: one generator, from ``rng``, serves the whole batch in order,
so the same seed and targets give the same results; a target's draws depend
on the others of its chunk, so ``solve_batch(pf, T, rng=s)[i]`` equals a
single solve only for a batch of one (``solve_batch(pf, T[:1], rng=s)[0]``
is ``pf.solve(T[0], rng=s)``).
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

import numpy as np
from numpy.typing import ArrayLike

from pfik._random import RNGLike, as_generator
from pfik._validate import as_finite_array
from pfik.ik.filter import ParticleFilterIK
from pfik.ik.options import as_vector, check_limits
from pfik.ik.result import REASON_CODES, BatchResult, IterationRecord, miss_reason
from pfik.ik.stages import wrap_exact

__all__ = ["CHUNK", "PROGRESS_FROM", "solve_batch"]

#: Batches of at least this many targets report progress by default.
PROGRESS_FROM = 10_000

#: Targets solved together (with 25 particles and 10 links, about 20 MB of arrays).
CHUNK = 2048

_CODE = {reason: np.int8(i) for i, reason in enumerate(REASON_CODES)}


def solve_batch(
    pf: ParticleFilterIK,
    targets: ArrayLike,
    initial: ArrayLike | None = None,
    tolerance: float = 1e-3,
    max_iterations: int = 50,
    rng: RNGLike = None,
    history: bool = False,
    progress: bool | TextIO | None = None,
) -> BatchResult:
    """:meth:`ParticleFilterIK.solve` for every row of ``targets`` ``(M, 2)``, as arrays.

    Parameters
    ----------
    progress : bool, file or None
        Report progress (about once a second) on ``sys.stderr``, or on the
        file given. ``None``: only for ``M >= PROGRESS_FROM``.

    Examples
    --------
    >>> import pfik
    >>> from pfik.ik import ParticleFilterIK
    >>> pf = ParticleFilterIK(pfik.Chain([1.0, 0.8, 0.6]))
    >>> solve_batch(pf, [(1.0, 1.0), (0.5, 1.5)], rng=0).success.tolist()
    [True, True]
    >>> one = solve_batch(pf, [(1.0, 1.0)], rng=3)[0]
    >>> bool((one.configuration == pf.solve((1.0, 1.0), rng=3).configuration).all())
    True
    """
    t0 = time.perf_counter()
    pts = as_finite_array(targets, "targets", (-1, 2))
    tolerance, max_iterations = check_limits(tolerance, max_iterations)
    m, n = pts.shape[0], pf.chain.n_links
    theta0 = np.zeros(n) if initial is None else as_vector(initial, "initial", n)
    if history and m != 1:
        raise ValueError(f"history: kept for a single target only, got {m} targets")
    gen = as_generator(rng)
    out = sys.stderr if progress is None or progress is True else progress
    report = bool(progress) if progress is not None else m >= PROGRESS_FROM
    configurations = np.empty((m, n))
    end_effectors = np.empty((m, 2))
    error = np.empty(m)
    iterations = np.empty(m, dtype=np.int64)
    code = np.zeros(m, dtype=np.int8)
    records: list[IterationRecord] | None = [] if history else None
    next_report = t0 + 1.0
    for lo in range(0, m, CHUNK):
        hi = min(lo + CHUNK, m)
        chunk = pts[lo:hi]
        res = pf.run(chunk, np.broadcast_to(theta0, (hi - lo, n)).copy(), tolerance,
                     max_iterations, gen, records)
        configurations[lo:hi] = wrap_exact(res.best)
        end_effectors[lo:hi, 0] = res.best_end_effector.real
        end_effectors[lo:hi, 1] = res.best_end_effector.imag
        error[lo:hi] = res.best_error
        iterations[lo:hi] = res.iterations
        for i in np.flatnonzero(~(res.best_error <= tolerance)).tolist():
            code[lo + i] = _CODE[miss_reason(res, i, chunk[i], tolerance, pf.feasibility)]
        if report and (time.perf_counter() >= next_report or hi == m):
            next_report = time.perf_counter() + 1.0
            print(f"solve_ik: {hi}/{m} targets ({100 * hi / m:.0f} %), "
                  f"{time.perf_counter() - t0:.1f} s", file=out, flush=True)  # type: ignore[arg-type]
    success = error <= tolerance
    return BatchResult(configurations, end_effectors, error, success, iterations, code, pts,
                       time.perf_counter() - t0, None if records is None else [records])
