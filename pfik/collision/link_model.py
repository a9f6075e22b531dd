"""The frozen link model: the arm and the obstacles as the checks see them.

:class:`LinkModel` is built once per scene (by
:class:`pfik.collision.CollisionChecker`) and never changes afterwards. It
holds everything the batch checks and the swept-motion test of
:mod:`pfik.collision.swept` need about the geometry, in the *working frame*
of :mod:`pfik.collision._geometry` (the scene shifted to its centre and
scaled so that it measures ``WORKING_SIZE`` units, which keeps fcl's
absolute tolerances far inside pfik's contact band):

* the link lengths, the base and the link width, scaled into that frame;
* the contact band ``eps`` by which every link box is grown, and the grown
  half sizes ``hl`` (along each link) and ``hw`` (across);
* the pairs of non-adjacent links tested for self-collision;
* the convex obstacle pieces (python-fcl prisms), their bounding boxes grown
  by ``2 eps`` and the environment ``B``.

:meth:`LinkModel.poses` places every link of a batch of configurations with
the one forward-kinematics kernel :func:`pfik.forward_kinematics`.

The fcl link boxes are the only mutable part of a check (they are moved to
each pose before fcl is asked), so they are not part of the model:
:meth:`LinkModel.link_boxes` makes a fresh set for whoever needs one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import fcl
import numpy as np
from numpy.typing import NDArray

from pfik.chain import Chain, Kinematics, forward_kinematics
from pfik.collision._geometry import LINK_DEPTH, WORKING_SIZE, Frame, ObstacleGeometry

__all__ = ["LinkModel", "LinkPoses", "working_frame"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


class LinkPoses(NamedTuple):
    r"""Links of ``N`` configurations in the working frame, each array ``(N, n)``.

    Points are complex numbers :math:`x + iy` and headings :math:`e^{i\varphi}`; ``x``,
    ``y``, ``c``, ``s`` are their real and imaginary parts. For the small
    batches of a particle filter numpy's per-call overhead is what costs, and
    complex arithmetic does the work of two real arrays in one call.
    """

    centre: NDArray[np.complex128]  # midpoint of each link
    heading: NDArray[np.complex128]  # e^{i phi}: the unit vector along each link
    phi: FloatArray  # heading angle, radians
    x: FloatArray  # the midpoint's coordinates again (views of ``centre``)
    y: FloatArray
    ex: FloatArray  # half sides of each exact link rectangle's bounding box
    ey: FloatArray
    #: ``(N, n, 4)``: that bounding box as ``(x - ex, y - ey, -(x + ex), -(y + ey))``.
    #: With the upper sides negated (exactly), every test of a box against ``B``
    #: or against the pieces' boxes compares this array, side by side, with the
    #: limits arranged the same way (:attr:`LinkModel.bounds_lim`,
    #: :attr:`LinkModel.piece_lim`).
    box: FloatArray

    @property
    def c(self) -> FloatArray:
        return self.heading.real

    @property
    def s(self) -> FloatArray:
        return self.heading.imag

    def of_links(self, links: slice) -> LinkPoses:
        """These poses for some links only (a slice of the link axis, views)."""
        return LinkPoses(*(a[:, links] for a in self))


def _frozen(arr: FloatArray | IntArray) -> FloatArray | IntArray:
    arr = np.ascontiguousarray(arr)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class LinkModel:
    """The chain's links and the obstacle pieces in the working frame (read-only).

    Build one with :meth:`build`; every array is read-only.

    Attributes
    ----------
    frame : Frame
        The working frame: ``working = (scene - origin) / scale``.
    lengths : (n,) ndarray
        Link lengths, working units.
    base : complex
        The base joint, working frame.
    width : float
        Link width (the chain's thickness), working units.
    eps : float
        Contact band, working units: every link box is grown by it on each side.
    half_length : (n,) ndarray
        Half lengths of the exact link rectangles.
    hl : (n,) ndarray
        Half lengths of the grown link boxes (``half_length + eps``).
    hw : float
        Half width of the grown link boxes (``width / 2 + eps``).
    pairs : (P, 2) ndarray of int
        Non-adjacent link pairs ``(i, k)``, ``k >= i + 2``, tested for
        self-collision (empty when self-collision is off).
    pair_reach : (P,) ndarray
        Above this centre distance the two grown boxes of a pair cannot touch.
    geometry : ObstacleGeometry
        Convex obstacle pieces: vertices, bounding boxes, fcl prisms and the
        obstacle each piece belongs to.
    piece_lo, piece_hi : (2, pieces) ndarray
        Piece bounding boxes grown by ``2 eps``: they contain every grown link
        box that touches the piece.
    bounds : (4,) ndarray or None
        ``B`` in the working frame, ``(xmin, ymin, xmax, ymax)``.
    pair_hl : (P, 2) ndarray
        ``hl`` of the two links of each pair, in the pair's order reversed
        (the other link's half length, for the separating-axis test).
    pair_first : (P, 2, 2) ndarray
        The first term of that test's four limits: ``hl`` of each link of a
        pair (along it) and ``hw`` (across it).
    piece_lim : (pieces, 4) ndarray
        The grown piece boxes as ``(xmax, ymax, -xmin, -ymin)``: a link box
        overlaps one where ``LinkPoses.box <= piece_lim`` on all four.
    bounds_lim : (4,) ndarray or None
        ``B`` as ``(xmin, ymin, -xmax, -ymax)``: a link box leaves it where
        ``LinkPoses.box < bounds_lim`` on one of the four.
    """

    frame: Frame
    lengths: FloatArray
    base: complex
    width: float
    eps: float
    half_length: FloatArray
    hl: FloatArray
    hw: float
    pairs: IntArray
    pair_reach: FloatArray
    geometry: ObstacleGeometry
    piece_lo: FloatArray
    piece_hi: FloatArray
    bounds: FloatArray | None
    pair_hl: FloatArray
    pair_first: FloatArray
    piece_lim: FloatArray
    bounds_lim: FloatArray | None

    @classmethod
    def build(
        cls,
        chain: Chain,
        obstacles: tuple[FloatArray, ...],
        bounds: FloatArray | None,
        *,
        self_collision: bool,
        tolerance: float,
        share: LinkModel | None = None,
    ) -> LinkModel:
        """The model of ``chain`` among ``obstacles`` in ``bounds`` (scene units, validated).

        ``tolerance`` is the contact band as a fraction of the scene size.
        ``share``: a model of the same ``obstacles``; its convex pieces and
        fcl prisms (read-only) are reused when its working frame is this
        model's (as it is whenever ``bounds`` is given), instead of being
        built again.
        """
        frame = working_frame(chain, obstacles, bounds)
        s = frame.scale
        if (share is not None and share.frame.scale == frame.scale
                and np.array_equal(share.frame.origin, frame.origin)):
            geometry = share.geometry
        else:
            geometry = ObstacleGeometry.build(list(obstacles), frame)
        eps = tolerance * WORKING_SIZE
        base = frame.to_working(chain.base)
        lengths = chain.lengths / s
        width = chain.thickness / s
        half_length = lengths / 2
        hl = half_length + eps
        hw = width / 2 + eps
        n = chain.n_links
        pairs = [(i, k) for i in range(n) for k in range(i + 2, n)] if self_collision else []
        pair_arr = np.array(pairs, dtype=np.int64).reshape(-1, 2)
        piece_lo = (geometry.aabb[:, :2] - 2 * eps).T
        piece_hi = (geometry.aabb[:, 2:] + 2 * eps).T
        wbounds = None if bounds is None else np.concatenate(
            (frame.to_working(bounds[:2]), frame.to_working(bounds[2:])))
        first = np.empty((len(pair_arr), 2, 2))
        first[:, :, 0], first[:, :, 1] = hl[pair_arr], hw
        return cls(
            frame=frame,
            lengths=_frozen(lengths),
            base=complex(base[0], base[1]),
            width=float(width),
            eps=float(eps),
            half_length=_frozen(half_length),
            hl=_frozen(hl),
            hw=float(hw),
            pairs=_frozen(pair_arr),
            pair_reach=_frozen(hl[pair_arr[:, 0]] + hl[pair_arr[:, 1]] + 2 * hw),
            geometry=geometry,
            piece_lo=_frozen(piece_lo),
            piece_hi=_frozen(piece_hi),
            bounds=None if wbounds is None else _frozen(wbounds),
            pair_hl=_frozen(hl[pair_arr][:, ::-1]),
            pair_first=_frozen(first),
            piece_lim=_frozen(np.concatenate((piece_hi, -piece_lo)).T),
            bounds_lim=None if wbounds is None else _frozen(
                np.concatenate((wbounds[:2], -wbounds[2:]))),
        )

    @property
    def n_links(self) -> int:
        return int(self.lengths.size)

    @property
    def n_pieces(self) -> int:
        """Number of convex obstacle pieces."""
        return self.geometry.n_pieces

    def poses(self, theta: FloatArray | None, kin: Kinematics | None = None) -> LinkPoses:
        """Where every link of the configurations ``theta`` ``(N, n)`` (radians) is.

        ``kin``: their forward kinematics when already computed (then ``theta``
        is not read). Only the headings and the joints before the last are
        used, so the kinematics of a chain differing from this one in its last
        length only serve as well, bit for bit.
        """
        if kin is None:
            kin = forward_kinematics(theta, self.lengths, self.base)
        heading = kin.heading
        centre = np.add(kin.joints[:, :-1], heading * self.half_length, order="C")
        # Complex arrays viewed as (re, im) float pairs: x and y (or |cos|
        # and |sin|) side by side, so that each step below is one numpy call
        # for both coordinates.
        pair = (*centre.shape, 2)
        xy = centre.view(np.float64).reshape(pair)
        acs = np.abs(np.ascontiguousarray(heading).view(np.float64).reshape(pair))  # |cos|, |sin|
        half = self.half_length[:, None]
        if self.width:
            # ex = |cos| half + |sin| w / 2 and ey = |sin| half + |cos| w / 2
            exy = acs * half + acs[..., ::-1] * (self.width / 2)
        else:
            exy = acs * half
        # -x - ex is -(x + ex) exactly: rounding to nearest is symmetric about 0.
        box = np.concatenate((xy - exy, -xy - exy), axis=-1)
        return LinkPoses(centre, heading, kin.phi, xy[..., 0], xy[..., 1], exy[..., 0], exy[..., 1], box)

    def piece_gaps(self, poses: LinkPoses) -> FloatArray:
        """``(N, n, pieces)``: distance between the bounding boxes of each link and each piece.

        A lower bound on the distance between the grown link box and the piece.
        """
        q = poses
        lo, hi = self.piece_lo, self.piece_hi
        b = q.box[..., None, :]
        # lo - (x + ex) is lo + box[2] exactly (a - c = a + (-c) in floating point).
        gx = np.maximum(lo[0] + b[..., 2], b[..., 0] - hi[0])
        gy = np.maximum(lo[1] + b[..., 3], b[..., 1] - hi[1])
        return np.hypot(np.maximum(gx, 0.0), np.maximum(gy, 0.0))

    @staticmethod
    def transforms(
        poses: LinkPoses, rows: IntArray, links: IntArray
    ) -> tuple[FloatArray, FloatArray]:
        """fcl rotations (unit quaternions about z) and translations of some links."""
        half = poses.phi[rows, links] / 2
        quat = np.zeros((len(rows), 4))
        quat[:, 0], quat[:, 3] = np.cos(half), np.sin(half)
        trans = np.zeros((len(rows), 3))
        trans[:, 0], trans[:, 1] = poses.x[rows, links], poses.y[rows, links]
        return quat, trans

    def link_boxes(self) -> list[fcl.CollisionObject]:
        """A new fcl box per link (grown by the band), to be moved to each pose checked."""
        return [
            fcl.CollisionObject(fcl.Box(2 * self.hl[i], 2 * self.hw, LINK_DEPTH), fcl.Transform())
            for i in range(self.n_links)
        ]


def working_frame(
    chain: Chain, obstacles: tuple[FloatArray, ...], bounds: FloatArray | None
) -> Frame:
    """Centre and size of the scene: ``B`` if given, else everything the arm could meet."""
    if bounds is not None:
        lo, hi = bounds[:2], bounds[2:]
    else:
        pts = [chain.base - chain.reach, chain.base + chain.reach, *obstacles]
        allp = np.vstack([np.atleast_2d(p) for p in pts])
        lo, hi = allp.min(axis=0), allp.max(axis=0)
    return Frame(origin=(lo + hi) / 2, scale=float(np.max(hi - lo)) / WORKING_SIZE)
