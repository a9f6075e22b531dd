"""Random-number handling: every random entry point of pfik takes ``rng``.

``rng`` may be ``None`` (fresh entropy), an ``int`` seed or a
:class:`numpy.random.Generator`. pfik never reads or advances numpy's global
random state except inside :func:`global_state_from`, which restores it.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

import numpy as np

from pfik._validate import is_integer

RNGLike = int | np.random.Generator | None


def as_generator(rng: RNGLike) -> np.random.Generator:
    """Return a :class:`numpy.random.Generator` for ``rng``.

    A Generator is used as it is (so the caller's stream advances); an ``int``
    or ``None`` seeds a new one.

    Examples
    --------
    >>> bool(as_generator(3).integers(10) == as_generator(3).integers(10))
    True
    """
    if isinstance(rng, np.random.Generator):
        return rng
    if rng is None or is_integer(rng):
        if rng is not None and rng < 0:
            raise ValueError(f"rng: expected a seed >= 0, got {rng!r}")
        return np.random.default_rng(rng)
    raise TypeError(f"rng: expected None, an int seed or a numpy.random.Generator, got {rng!r}")


@contextlib.contextmanager
def global_state_from(gen: np.random.Generator) -> Iterator[None]:
    """Seed numpy's *global* state from ``gen`` for the block, then restore it.

    Some libraries (filterpy's resampling) draw from ``numpy.random``'s global
    state. Inside this block those draws are determined by ``gen``; afterwards
    the caller's global state is exactly as it was.
    """
    saved = np.random.get_state()  # noqa: NPY002 - the point is to save the global state
    np.random.seed(int(gen.integers(2**32)))  # noqa: NPY002
    try:
        yield
    finally:
        np.random.set_state(saved)  # noqa: NPY002
