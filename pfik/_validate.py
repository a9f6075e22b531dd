"""Small validation helpers shared by the public constructors.

Every error names the argument, the expected shape or range (with units where
they apply) and the value that was given, so that a user can fix the call.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def as_finite_array(value: ArrayLike, name: str, shape: tuple[int, ...]) -> NDArray[np.float64]:
    """Return ``value`` as a new float array of ``shape`` (``-1`` = any length) or raise.

    Examples
    --------
    >>> as_finite_array([1, 2], "base", (2,)).tolist()
    [1.0, 2.0]
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name}: expected numbers of shape {_fmt(shape)}, got {value!r}"
        ) from None
    if arr.ndim != len(shape) or any(s not in (-1, a) for s, a in zip(shape, arr.shape, strict=True)):
        raise ValueError(f"{name}: expected shape {_fmt(shape)}, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: expected finite numbers, got {arr.tolist()!r}")
    return arr


def is_integer(value: object) -> bool:
    """Whether ``value`` is an integer: a Python or numpy integer, but not a bool.

    Python counts ``True`` as the integer 1; an argument that takes a count or
    a seed should not, so a flag passed in the wrong place is an error.

    Examples
    --------
    >>> [is_integer(v) for v in (3, np.int64(3), True, 3.0, "3")]
    [True, True, False, False, False]
    """
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _fmt(shape: tuple[int, ...]) -> str:
    parts = ["n" if s == -1 else str(s) for s in shape]
    return "(" + ", ".join(parts) + ("," if len(parts) == 1 else "") + ")"
