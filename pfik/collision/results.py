"""Results of the collision queries: contacts, contact reports, motion checks."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

__all__ = ["Contact", "ContactReport", "MotionCheck"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class Contact:
    """One contact of a link.

    Attributes
    ----------
    link : int
        Index of the link (0 is the link at the base).
    kind : {"obstacle", "bounds", "self"}
        What the link touches: an obstacle, the border of ``B`` (the link leaves
        the environment) or another link of the chain.
    other : int
        The obstacle's index for ``"obstacle"``, the other link's index for
        ``"self"``, ``-1`` for ``"bounds"``.
    """

    link: int
    kind: Literal["obstacle", "bounds", "self"]
    other: int = -1

    def __str__(self) -> str:
        if self.kind == "obstacle":
            return f"link {self.link} touches obstacle {self.other}"
        if self.kind == "bounds":
            return f"link {self.link} leaves the environment bounds"
        return f"link {self.link} touches link {self.other}"


@dataclass(frozen=True)
class ContactReport:
    """Which link hit what, for a batch of configurations of shape ``(..., n)``.

    Attributes
    ----------
    colliding : (...) bool ndarray
        Whether each configuration is in collision (any of the below).
    obstacle : (..., n, M) bool ndarray
        ``obstacle[..., i, m]``: link ``i`` touches obstacle ``m``.
    bounds : (..., n) bool ndarray
        Link ``i`` leaves the environment ``B``.
    self : (..., n, n) bool ndarray
        Symmetric; links ``i`` and ``k`` (not adjacent) touch. All ``False``
        when self-collision checking is off.
    """

    colliding: BoolArray
    obstacle: BoolArray
    bounds: BoolArray
    self: BoolArray

    def contacts(self, index: int | tuple[int, ...] = ()) -> list[Contact]:
        """All contacts of one configuration of the batch, link by link.

        ``index`` selects the configuration (an int for a ``(N, n)`` batch,
        ``()`` for a single configuration).
        """
        idx = index if isinstance(index, tuple) else (index,)
        obst, bnd, slf = self.obstacle[idx], self.bounds[idx], self.self[idx]
        if obst.ndim != 2:
            raise ValueError(
                f"index: expected the index of one configuration in a batch of shape "
                f"{self.colliding.shape}, got {index!r}"
            )
        out: list[Contact] = []
        for i in range(bnd.shape[0]):
            if bnd[i]:
                out.append(Contact(i, "bounds"))
            out += [Contact(i, "obstacle", int(m)) for m in np.flatnonzero(obst[i])]
            out += [Contact(i, "self", int(k)) for k in np.flatnonzero(slf[i])]
        return out

    def first(self, index: int | tuple[int, ...] = ()) -> Contact | None:
        """The first contact (lowest link) of one configuration, or ``None`` if it is free."""
        found = self.contacts(index)
        return found[0] if found else None


@dataclass(frozen=True)
class MotionCheck:
    """Outcome of a swept-motion check (true when the motion is free).

    Attributes
    ----------
    free : bool
        Whether every configuration of the motion is free.
    fraction : float
        ``1.0`` for a free motion. Otherwise the first blocked fraction: the
        motion is certified free on ``[0, fraction)``, and at ``fraction`` the
        chain is within a few contact bands (``checker.contact_distance``, at
        most about 3.5 of them) of what blocks it.
    configuration : (n,) ndarray
        Joint angles (radians) at ``fraction``.
    contact : Contact or None
        What blocks the motion at ``fraction`` (the nearest thing at that point).
    iterations : int
        Conservative-advancement steps taken (summed over the segments of a path).
    reason : {"free", "contact", "start_in_collision", "iteration_limit"}
        ``"iteration_limit"`` means the check gave up before certifying the
        motion; it is then reported as not free (never as free).
    segment : int
        For a path: index of the blocked motion (between configurations
        ``segment`` and ``segment + 1``), or of the last one when free.
    """

    free: bool
    fraction: float
    configuration: FloatArray = field(repr=False)
    contact: Contact | None
    iterations: int
    reason: Literal["free", "contact", "start_in_collision", "iteration_limit"]
    segment: int = 0

    def __bool__(self) -> bool:
        return self.free
