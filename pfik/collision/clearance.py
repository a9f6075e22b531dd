"""A feasibility test with room to spare: poses that keep a clearance from everything.

The planner (:func:`pfik.planning.make_filters`) gives :class:`ClearanceChecker`
to the particle filters it tries before the exact one: their poses have room
around them, so the motions between them are free and the arm keeps out of
tight spots it could not leave. Scene units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import fcl
import numpy as np
from numpy.typing import ArrayLike, NDArray

from pfik.chain import Chain, forward_kinematics
from pfik.collision.batch import (
    PairSet,
    candidates,
    collides,
    configurations,
    narrow,
    out_of_bounds,
    self_hits,
)
from pfik.collision.checker import CollisionChecker
from pfik.collision.link_model import LinkModel
from pfik.scene import Scene

__all__ = ["ClearanceChecker"]


class ClearanceChecker:
    """Poses that keep ``clearance`` from the obstacles, ``B``'s border and the other links.

    Every link is thickened to a rectangle ``2 * clearance`` wider, except the
    last ``clearance`` of the last link, so that the end-effector itself may
    still approach a target near an obstacle. A pose passes when these thick
    links touch nothing (obstacles, ``B``'s border, the other links) *and* the
    real links touch nothing.

    Both tests run on one forward kinematics, and the second asks again only
    what the first cannot have settled (an engineering shortcut with the same
    answers bit for bit: :class:`_OnePass` says why). With an ``exact``
    checker of another contact band or frame the two checks run one after
    the other.

    Parameters
    ----------
    scene : Scene
        The scene.
    clearance : float
        Scene units, > 0.
    exact : CollisionChecker, optional
        The scene's checker (built when not given).

    Attributes
    ----------
    clearance : float
        The room kept, scene units.
    obstacles : list of (k, 2) ndarray
        The scene's obstacle polygons (the filter reads them to place its
        first particles).

    Examples
    --------
    >>> import pfik
    >>> scene = pfik.load_scene("gap")
    >>> poses = [[1.2, 0.0, 0.0], [1.45, 0.0, 0.0]]   # up through the gap; by its left edge
    >>> CollisionChecker.from_scene(scene).in_collision(poses).tolist()
    [False, False]
    >>> ClearanceChecker(scene, 0.1).in_collision(poses).tolist()
    [False, True]
    """

    def __init__(self, scene: Scene, clearance: float, exact: Any = None) -> None:
        if (isinstance(clearance, bool) or not isinstance(clearance, (int, float, np.number))
                or not math.isfinite(clearance) or clearance <= 0):
            raise ValueError(f"clearance: expected a finite distance > 0 (scene units), "
                             f"got {clearance!r}")
        chain = scene.chain
        c = float(clearance)
        lengths = np.array(chain.lengths, dtype=float)
        lengths[-1] -= min(c, 0.5 * lengths[-1])
        thick = Chain(lengths, base=chain.base, limits=chain.limits,
                      thickness=chain.thickness + 2 * c)
        self.clearance = c
        self.obstacles = scene.obstacles
        self._exact = exact if exact is not None else CollisionChecker.from_scene(scene)
        share = self._exact if isinstance(self._exact, CollisionChecker) else None
        self._thick = CollisionChecker(thick, scene.obstacles, scene.bounds, share=share)
        self._one_pass = _OnePass.build(self._thick, self._exact)

    def in_collision(self, thetas: ArrayLike) -> NDArray[np.bool_]:
        """True for each configuration of ``(N, n)`` (radians) without that room."""
        q = np.asarray(thetas, dtype=float)
        if self._one_pass is not None:
            return self._one_pass.in_collision(q)
        hit = np.array(self._thick.in_collision(q), dtype=bool)
        rest = ~hit
        if rest.any():
            hit[rest] = self._exact.in_collision(q[rest])
        return hit


@dataclass(eq=False)
class _OnePass:
    """The two checks of :class:`ClearanceChecker` on one forward kinematics.

    The answer is the thick checker's, then the exact checker's for the
    configurations the thick one passes, bit for bit, but cheaper: when both
    checkers share the working frame, the contact band, ``B`` and all link
    lengths but the last (checked in :meth:`build`), then

    * one forward kinematics serves both (a link's pose depends on the
      lengths before it only, see :meth:`LinkModel.poses`);
    * every exact link but the last lies inside its thick link, and the
      checks of ``B`` and of two links are monotone in the link width even in
      floating point (sums and products of the same non-negative numbers,
      one of them larger): a configuration the thick check passes has no
      exact link but the last outside ``B`` and no exact pair touching
      except pairs with the last link. Only those are asked again;
    * the obstacle test, whose fcl answers have no such guarantee where a
      link's end merely touches (the thick and the exact link share their
      ends), is run on the exact links exactly as
      :meth:`CollisionChecker.in_collision` runs it, on the same batch.
    """

    thick: LinkModel
    exact: LinkModel
    thick_boxes: list
    exact_boxes: list
    request: fcl.CollisionRequest
    last_pairs: PairSet

    @classmethod
    def build(cls, thick: CollisionChecker, exact: object) -> _OnePass | None:
        """The one-pass check, or ``None`` when the checkers differ in more than the links."""
        if not isinstance(exact, CollisionChecker):
            return None
        t, e = thick.link_model, exact.link_model
        n = t.n_links
        same = (
            e.n_links == n
            and e.frame.scale == t.frame.scale
            and np.array_equal(e.frame.origin, t.frame.origin)
            and e.eps == t.eps
            and e.base == t.base
            and np.array_equal(e.lengths[:-1], t.lengths[:-1])
            and e.width <= t.width
            and e.hw <= t.hw
            and ((e.bounds is None and t.bounds is None)
                 or (e.bounds is not None and t.bounds is not None
                     and np.array_equal(e.bounds, t.bounds)))
            # every exact pair but those with the last link is a thick pair
            and {(i, k) for i, k in e.pairs.tolist() if k < n - 1}
            <= {(i, k) for i, k in t.pairs.tolist()}
        )
        if not same:
            return None
        last = np.flatnonzero(e.pairs[:, 1] == n - 1)
        return cls(t, e, t.link_boxes(), e.link_boxes(), fcl.CollisionRequest(),
                   PairSet.of(e, last))

    def in_collision(self, q: NDArray[np.float64]) -> NDArray[np.bool_]:
        t, e = self.thick, self.exact
        th, batch = configurations(q, t.n_links)
        kin = forward_kinematics(th, t.lengths, t.base)
        hit = collides(t, self.thick_boxes, self.request, t.poses(th, kin))
        if np.count_nonzero(hit) < hit.size:
            # The exact check on the whole batch, skipping the rows the thick
            # one failed: the broad phase then finds the same pairs in the same
            # order as on the rows left alone, and fcl gives the same answers.
            poses = e.poses(None, kin)
            # B and self-collision: the exact last link only (see the class docstring).
            hit |= out_of_bounds(e, poses.of_links(slice(-1, None)))[:, 0]
            if self.last_pairs.pairs.size:
                hit |= self_hits(e, poses, self.last_pairs).any(axis=1)
            narrow(e, self.exact_boxes, self.request, candidates(e, poses, hit), poses, hit, None)
        return hit.reshape(batch)
