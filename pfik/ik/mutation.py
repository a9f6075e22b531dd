"""The two moves of the mutation stage on one cloud of many (:func:`pfik.ik.stages.mutate`).

Both work on ``c``, a dict of copies of the cloud's arrays (by field name,
each copied when first asked for) that :func:`~pfik.ik.stages.mutate` hands
over and then makes the new cloud from, and on cloud ``k`` of them only; they
draw from ``rng`` in a fixed order.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from pfik.ik.cloud import Cloud, FilterSpec, project

__all__ = ["replace_zero_weights", "respread"]


def replace_zero_weights(c: dict[str, Any], k: int, zero: NDArray[np.bool_], cloud: Cloud, spec: FilterSpec,
                          rng: np.random.Generator) -> int:
    """Clones of heavy particles for the zero-weight ones of cloud ``k`` (or a new cloud).

    Returns how many particles were replaced.
    """
    n, m = cloud.particles.shape[1:]
    count = np.count_nonzero(zero)
    noise = rng.standard_normal((count, m))
    if count == n:
        c["failures"][k] += 1
        if cloud.has_best[k]:
            fresh = cloud.best[k] + spec.sigma * noise
            fresh[0] = cloud.best[k]
        else:
            width = min(spec.sigma * 2.0 ** c["failures"][k], np.pi)
            fresh = cloud.start[k] + width * noise
            half = n // 2
            fresh[half:] = spec.chain.sample(n - half, rng=rng)
        c["particles"][k] = project(fresh, spec)
        c["weights"][k] = 1.0 / n
        c["errors"][k] = np.nan
        c["feasible"][k] = True
        return n
    if cloud.failures[k]:
        c["failures"][k] = 0
    w = cloud.weights[k]
    heavy = np.argsort(-w, kind="stable")[: n - count]
    parents = heavy[np.arange(count) % heavy.size]
    c["particles"][k, zero] = project(cloud.particles[k, parents] + spec.sigma * noise, spec)
    new_w = w.copy()
    new_w[zero] = w[parents]
    c["weights"][k] = new_w / new_w.sum()
    c["errors"][k, zero] = np.nan
    c["feasible"][k, zero] = False  # not yet verified
    return count


def respread(c: dict[str, Any], k: int, cloud: Cloud, spec: FilterSpec, rng: np.random.Generator) -> int:
    """Re-spread the lighter half of cloud ``k``; returns how many particles moved."""
    n, m = cloud.particles.shape[1:]
    idx = np.argsort(c["weights"][k], kind="stable")[: n // 2]
    if idx.size == 0:
        return 0
    c["respreads"][k] += 1
    width = np.pi if cloud.blocked[k] else min(spec.sigma * 4.0 ** c["respreads"][k], np.pi)
    centre = cloud.best[k] if cloud.has_best[k] else cloud.start[k]
    half = idx.size // 2
    fresh = np.empty((idx.size, m))
    fresh[:half] = centre + width * rng.standard_normal((half, m))
    fresh[half:] = spec.chain.sample(idx.size - half, rng=rng)
    c["particles"][k, idx] = project(fresh, spec)
    w = c["weights"][k]
    w[idx] = 1.0 / n
    c["weights"][k] = w / w.sum()
    c["errors"][k, idx] = np.nan
    c["feasible"][k, idx] = False  # not yet verified
    c["stall"][k] = 0
    c["blocked"][k] = False
    return int(idx.size)
