"""The batch kernels behind :meth:`pfik.collision.CollisionChecker.in_collision`.

Each kernel takes the frozen :class:`~pfik.collision.link_model.LinkModel` and
the :class:`~pfik.collision.link_model.LinkPoses` of ``N`` configurations
(working frame) and answers for all of them at once: the environment ``B``,
self-collision, the broad phase and python-fcl's narrow phase. The steps are
explained in :mod:`pfik.collision.checker`; they live here so that a
caller holding poses already (the clearance test of
:mod:`pfik.collision.clearance`, which checks two link models on one forward
kinematics) runs exactly the checker's arithmetic.

The particle filter asks about 1-30 configurations per call, so numpy's fixed
cost per call is what these kernels spend: they keep the count of numpy calls
down (array methods rather than the ``np.any`` wrappers, bounding boxes
computed once per batch).
"""

from __future__ import annotations

from typing import NamedTuple

import fcl
import numpy as np
from numpy.typing import ArrayLike, NDArray

from pfik.collision.link_model import LinkModel, LinkPoses

__all__ = ["PROJECT_ABOVE", "PairSet", "candidates", "collides", "configurations", "narrow",
           "out_of_bounds", "self_hits"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]

#: Broad phase: above this many bounding-box candidates, a projection test in
#: numpy prunes them before fcl (below it, fcl's ~1 us per pair is cheaper than
#: numpy's fixed overhead).
PROJECT_ABOVE = 32


def configurations(theta: ArrayLike, n: int, name: str = "theta") -> tuple[FloatArray, tuple]:
    """Validate ``theta`` of shape ``(*batch, n)``; return it as ``(N, n)`` and the batch shape.

    Examples
    --------
    >>> th, batch = configurations([0.0, 1.0], 2)
    >>> th.shape, batch
    ((1, 2), ())
    """
    try:
        arr = np.asarray(theta, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name}: expected joint angles (radians) of shape (N, {n}) or ({n},), "
            f"got {theta!r}"
        ) from None
    if arr.ndim == 0 or arr.shape[-1] != n:
        raise ValueError(
            f"{name}: expected joint angles (radians) of shape (N, {n}) or ({n},), "
            f"got shape {arr.shape}"
        )
    if not np.isfinite(arr).all():
        raise ValueError(
            f"{name}: expected finite joint angles (radians) of shape (N, {n}) or ({n},), "
            "got non-finite values"
        )
    return arr.reshape(-1, n), arr.shape[:-1]


def out_of_bounds(model: LinkModel, q: LinkPoses) -> BoolArray:
    """``(N, n)``: link leaves ``B`` (exact: its bounding box leaves ``B``)."""
    lim = model.bounds_lim
    if lim is None:
        return np.zeros(q.phi.shape, dtype=bool)
    # x - ex < xmin, y - ey < ymin, x + ex > xmax or y + ey > ymax (negated exactly).
    return (q.box < lim).any(axis=-1)


class PairSet(NamedTuple):
    """Some of a model's link pairs with what :func:`self_hits` needs of them, ``(P, ...)``."""

    pairs: IntArray  # (P, 2) link indices
    reach: FloatArray  # (P,) centre distance above which the pair cannot touch
    other_hl: FloatArray  # (P, 2) the other link's grown half length
    first: FloatArray  # (P, 2, 2) hl (along) and hw (across) of each link

    @classmethod
    def of(cls, model: LinkModel, select: IntArray | None = None) -> PairSet:
        """The model's pairs, or the rows ``select`` of them."""
        m = model
        if select is None:
            return cls(m.pairs, m.pair_reach, m.pair_hl, m.pair_first)
        return cls(m.pairs[select], m.pair_reach[select], m.pair_hl[select], m.pair_first[select])


def self_hits(model: LinkModel, q: LinkPoses, pairs: PairSet | None = None) -> BoolArray:
    """``(N, pairs)``: non-adjacent grown link rectangles overlap.

    ``pairs``: test these pairs only (default: all of the model's); each
    pair's answer does not depend on the others.
    """
    ps = PairSet.of(model) if pairs is None else pairs
    if not ps.pairs.size:
        return np.zeros((q.phi.shape[0], 0), dtype=bool)
    # Complex numbers keep the count of numpy calls down: a point is
    # x + iy, a heading e^{i phi}; multiplying by conj(e^{i phi}) turns a
    # vector into the frame of that link.
    centre = q.centre[:, ps.pairs]  # (N, pairs, 2)
    gap = centre[..., 1] - centre[..., 0]
    # Cheap first: two links whose bounding circles are apart cannot touch.
    near = np.abs(gap) <= ps.reach
    if not np.count_nonzero(near):
        return near
    raw = q.heading[:, ps.pairs]
    heading = np.conj(raw)
    # (order="C": the float views below need contiguous complex arrays.)
    local = np.multiply(gap[..., None], heading, order="C")  # the gap in the frame of link i, then of k
    turn = np.multiply(heading[..., 0], raw[..., 1], order="C")  # e^{i (phi_k - phi_i)}
    # Separating-axis theorem on the two rectangles: apart when the gap
    # between centres exceeds the summed half-extents along one of the
    # four edge normals (along and across link i, along and across link k):
    #   along_j  = hl_j + hl_other_j |cos d| + hw |sin d|
    #   across_j = hw   + hl_other_j |sin d| + hw |cos d|
    # built as (N, pairs, link j, [along, across]) with the float views of
    # the complex arrays, which hold (re, im) = (along, across) side by side.
    n_conf, n_pairs = turn.shape
    cs = np.abs(turn.view(np.float64).reshape(n_conf, n_pairs, 1, 2))  # |cos d|, |sin d|
    limit = ps.first + ps.other_hl[:, :, None] * cs
    limit += model.hw * cs[..., ::-1]
    inside = np.abs(local.view(np.float64).reshape(n_conf, n_pairs, 2, 2)) <= limit
    return near & inside.all(axis=(2, 3))


def candidates(model: LinkModel, q: LinkPoses, skip: BoolArray | None) -> tuple[IntArray, ...]:
    """Broad phase: ``(config, link, piece)`` index triples that may touch.

    Only pairs that are provably apart are dropped, so the narrow phase
    sees every pair that touches. Configurations marked in ``skip`` are
    left out.
    """
    m = model
    g = m.geometry
    if g.n_pieces == 0:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, empty
    # Bounding boxes; the pieces' boxes are grown by 2 eps to cover the grown links.
    # x + ex >= xmin, x - ex <= xmax, y + ey >= ymin and y - ey <= ymax, one side
    # at a time: one comparison of (N, n, 1, 4) with (pieces, 4) and .all(axis=-1)
    # costs more, and numpy buffers that broadcast (about 50 KB for 26 poses of
    # 4 links and 8 pieces, which set a plan's peak memory).
    box, lim = q.box, m.piece_lim
    overlap = box[:, :, 0, None] <= lim[:, 0]
    for side in (1, 2, 3):
        overlap &= box[:, :, side, None] <= lim[:, side]
    if skip is not None:
        overlap &= ~skip[:, None, None]
    r, i, p = np.nonzero(overlap)
    if r.size <= PROJECT_ABOVE:
        return r, i, p
    # Many pairs left: project each candidate piece on the link's own axes
    # (along it, across it). A gap on either axis proves the pair apart,
    # and costs less than asking fcl.
    vx = g.vertices[p, :, 0] - q.x[r, i][:, None]
    vy = g.vertices[p, :, 1] - q.y[r, i][:, None]
    c, s = q.c[r, i][:, None], q.s[r, i][:, None]
    along = vx * c + vy * s
    across = vy * c - vx * s
    hl = m.hl[i]
    keep = (along.min(axis=1) <= hl) & (along.max(axis=1) >= -hl)
    keep &= (across.min(axis=1) <= m.hw) & (across.max(axis=1) >= -m.hw)
    return r[keep], i[keep], p[keep]


def narrow(
    model: LinkModel,
    boxes: list[fcl.CollisionObject],
    request: fcl.CollisionRequest,
    cand: tuple[IntArray, ...],
    q: LinkPoses,
    hit: BoolArray,
    report: BoolArray | None,
) -> None:
    """fcl narrow phase on candidate pairs; marks ``hit`` (and ``report[k, i, m]``).

    ``boxes`` are fcl link boxes of ``model`` (:meth:`LinkModel.link_boxes`),
    moved here to each pose asked.
    """
    rows, links, pieces = cand
    if rows.size == 0:
        return
    quat, trans = LinkModel.transforms(q, rows, links)
    owner = model.geometry.owner.tolist()
    objs = model.geometry.objects
    # One result object for the batch: fcl.collide's answer comes from a
    # fresh C++ result every call (the Python one only collects contacts).
    collide, result = fcl.collide, fcl.CollisionResult()
    last = (-1, -1)
    for j, (k, i, p) in enumerate(zip(rows.tolist(), links.tolist(), pieces.tolist())):
        if report is None:
            if hit[k]:
                continue  # this configuration already collides
        elif report[k, i, owner[p]]:
            continue  # another piece of this obstacle already touches this link
        box = boxes[i]
        if (k, i) != last:
            box.setQuatRotation(quat[j])
            box.setTranslation(trans[j])
            last = (k, i)
        if collide(box, objs[p], request, result):
            hit[k] = True
            if report is not None:
                report[k, i, owner[p]] = True


def collides(
    model: LinkModel,
    boxes: list[fcl.CollisionObject],
    request: fcl.CollisionRequest,
    q: LinkPoses,
) -> BoolArray:
    """``(N,)``: the configurations of ``q`` in collision (``B``, self, obstacles, in that order)."""
    hit = out_of_bounds(model, q).any(axis=1)
    if model.pairs.size:
        hit |= self_hits(model, q).any(axis=1)
    # Obstacles last, and only for configurations not already known to collide.
    narrow(model, boxes, request, candidates(model, q, hit), q, hit, None)
    return hit
