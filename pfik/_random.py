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
    return np.random.default_rng(check_rng(rng))


def check_rng(rng: RNGLike) -> RNGLike:
    """``rng`` when it is ``None``, a seed ``>= 0`` or a Generator; else the error naming it.

    For entry points that make a Generator only when they need one (making
    it costs tens of microseconds).

    Examples
    --------
    >>> check_rng(3)
    3
    """
    if rng is None or isinstance(rng, np.random.Generator):
        return rng
    if is_integer(rng):
        if rng < 0:
            raise ValueError(f"rng: expected a seed >= 0, got {rng!r}")
        return rng
    raise TypeError(f"rng: expected None, an int seed or a numpy.random.Generator, got {rng!r}")


def seed_of(rng: RNGLike) -> int:
    """The integer seed a run given ``rng`` uses, so that the run can be replayed.

    An ``int`` is its own seed; ``None`` draws a fresh 63-bit seed from the
    operating system's entropy (not from numpy's global state); a Generator
    gives one draw from its stream (so the caller's stream advances, and the
    same Generator state gives the same seed). Seeding
    ``numpy.random.default_rng`` with the result and recording it makes every
    run reproducible, whatever ``rng`` was.

    Examples
    --------
    >>> seed_of(7)
    7
    >>> seed_of(np.random.default_rng(1)) == seed_of(np.random.default_rng(1))
    True
    >>> 0 <= seed_of(None) < 2**63
    True
    """
    if is_integer(rng):
        as_generator(rng)  # the same check of the seed
        return int(rng)  # type: ignore[arg-type]
    if rng is None:
        return int(np.random.SeedSequence().entropy) % 2**63
    return int(as_generator(rng).integers(2**63))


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
