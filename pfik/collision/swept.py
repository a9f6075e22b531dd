r"""Swept-motion checks: is a whole joint-space motion free, not only its samples?

The motion from ``theta_a`` to ``theta_b`` is the straight line in joint space,
``theta(s) = theta_a + s (theta_b - theta_a)`` for ``s`` in ``[0, 1]`` (angles
are not wrapped: the joints turn by exactly ``theta_b - theta_a``).

Checking samples along it can miss a thin obstacle or a corner that a link
sweeps past between two samples, and fcl's own continuous collision is built
for rigid bodies: with its default settings it misses a link rotating about its
joint through an obstacle, and a distal link does not move as one rigid screw
when joint angles interpolate.

Conservative advancement
------------------------
pfik certifies the motion piece by piece instead (conservative advancement,
Mirtich 1996, with motion bounds for chains in the spirit of Schwarzer, Saha
and Latombe 2005; see References). Along the motion every link heading turns
at a constant rate, ``Phi_i = delta_0 + ... + delta_i`` radians per unit of
``s``. A point of link ``i`` then moves at most ``V_i`` and accelerates at
most ``A_i`` (scene units per unit of ``s``, and per unit of ``s`` squared)::

    V_i = sum over m < i of L_m |Phi_m|    +  |Phi_i| r_i
    A_i = sum over m < i of L_m Phi_m ** 2 +  Phi_i ** 2 r_i

where ``r_i`` is the distance from joint ``i`` to the farthest point of link
``i``. This is the lever-arm bound: turning joint ``j`` by ``d`` moves a point
at most ``d`` times its distance from the joint
(:meth:`pfik.Chain.link_lever_arms`), summed here link by link. Each step of
the check asks how far the motion can go before anything *could* touch:

* **obstacles** -- ``fcl.distance`` gives the clearance ``d`` of each link to
  each nearby convex obstacle piece, and the nearest points. A link cannot
  reach the piece before :math:`d / V_i` (first order), nor before one of its
  corners crosses the line that separates it from the piece (second order):
  the line comes from the nearest points and is re-measured exactly in numpy,
  and a corner at gap :math:`g` from it, closing at rate :math:`r`, cannot cross while
  :math:`g - r h - A_i h^2 / 2 > 0`. The second bound matters when a link
  slides past a corner, where the first one creeps forward in ever smaller
  steps.
* **the border of B** -- the same corner-and-line bound, with the four walls.
* **other links** (non-adjacent) -- both bounds, with the segment distance
  and the line through the closest points of the two links. A cheaper lower
  bound comes first: the distance between the links' centres less their half
  lengths. Where it already certifies the rest of the motion, the segment
  distance is not computed; the answer is the same.

The largest step all constraints allow is taken, and the check ends when the
steps pass ``s = 1`` (free) or when a clearance falls to a few contact bands
(blocked there). fcl's distances are trusted only to within two bands (its
error stayed below one in 33,000 trials here); the separating lines are
re-measured exactly in numpy. Every bound errs on the safe side, so a motion
reported free is free; a motion that only grazes something within a few
contact bands is reported blocked.

References
----------
* B. Mirtich, "Impulse-based dynamic simulation of rigid body systems", PhD
  thesis, UC Berkeley, 1996 (conservative advancement).
* F. Schwarzer, M. Saha, J.-C. Latombe, "Adaptive dynamic collision checking
  for single and multiple articulated robots in complex environments", IEEE
  Transactions on Robotics 21(3), 2005.
* C. Ericson, *Real-Time Collision Detection*, Morgan Kaufmann, 2005
  (closest points of two segments).
"""

from __future__ import annotations

import fcl
import numpy as np
from numpy.typing import NDArray

from pfik.chain import Kinematics, forward_kinematics
from pfik.collision.link_model import LinkModel, LinkPoses
from pfik.collision.results import Contact, MotionCheck

__all__ = ["advance", "closest_points", "segment_distance", "time_to_reach"]

FloatArray = NDArray[np.float64]


def closest_points(
    p0: FloatArray, p1: FloatArray, q0: FloatArray, q1: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Closest points of segments ``p0 p1`` and ``q0 q1``, vectorised over leading axes.

    Clamps the parameters of the two lines (Ericson, *Real-Time Collision
    Detection*, section 5.1.9). Segments must have non-zero length.
    """
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    # (np.add.reduce is what np.sum calls, the same sums, without its wrapper.)
    add = np.add.reduce
    a = add(d1 * d1, axis=-1)
    e = add(d2 * d2, axis=-1)
    b = add(d1 * d2, axis=-1)
    c = add(d1 * r, axis=-1)
    f = add(d2 * r, axis=-1)
    denom = a * e - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(denom > 1e-300, np.clip((b * f - c * e) / denom, 0.0, 1.0), 0.0)
        t = (b * s + f) / e
        s = np.where(t < 0, np.clip(-c / a, 0.0, 1.0), np.where(t > 1, np.clip((b - c) / a, 0.0, 1.0), s))
    t = np.clip(t, 0.0, 1.0)
    return p0 + d1 * s[..., None], q0 + d2 * t[..., None]


def segment_distance(p0: FloatArray, p1: FloatArray, q0: FloatArray, q1: FloatArray) -> FloatArray:
    """Distance between segments ``p0 p1`` and ``q0 q1``, vectorised over leading axes.

    Examples
    --------
    >>> import numpy as np
    >>> a = np.array([[0.0, 0.0], [1.0, 0.0]])
    >>> b = np.array([[2.0, 1.0], [2.0, 3.0]])
    >>> float(segment_distance(a[0], a[1], b[0], b[1]))
    1.4142135623730951
    """
    pa, pb = closest_points(p0, p1, q0, q1)
    return np.sqrt(np.sum((pb - pa) ** 2, axis=-1))


def time_to_reach(gap: FloatArray, rate: FloatArray, accel: FloatArray | float) -> FloatArray:
    r"""Smallest :math:`h > 0` with :math:`g - r h - a h^2 / 2 = 0` (``inf`` if none).

    :math:`g` is ``gap``, :math:`r` ``rate`` and :math:`a` ``accel``.

    A quantity that is ``gap > 0`` now, shrinks at ``rate`` and whose rate
    changes by at most ``accel`` per unit time stays positive for ``h`` below
    this value.

    Examples
    --------
    >>> float(time_to_reach(1.0, 2.0, 0.0)), float(time_to_reach(2.0, 0.0, 4.0))
    (0.5, 1.0)
    """
    gap, rate, accel = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (gap, rate, accel)))
    return _time_to_reach(gap, rate, accel)


def _time_to_reach(gap: FloatArray, rate: FloatArray, accel: FloatArray) -> FloatArray:
    """:func:`time_to_reach` on float arrays whose broadcast shape is ``rate``'s or ``gap``'s."""
    root = np.sqrt(rate * rate + 2.0 * accel * gap)
    with np.errstate(divide="ignore", invalid="ignore"):
        # Two forms of the same root, each free of cancellation on its side.
        closing = 2.0 * gap / (rate + root)
        opening = (root - rate) / accel
    out = np.where(rate > 0, closing, opening)
    return np.where(np.isnan(out), np.inf, out)


class _Motion:
    """Geometry of one straight joint-space motion, in the model's working frame."""

    def __init__(
        self, model: LinkModel, a: FloatArray, b: FloatArray, boxes: list[fcl.CollisionObject] | None
    ) -> None:
        self.model = model
        # fcl boxes moved to each link's pose before every distance query: the
        # caller's (a checker's own set) or this motion's.
        self.boxes = model.link_boxes() if boxes is None else boxes
        self.request = fcl.DistanceRequest(enable_nearest_points=True)
        self.a, self.delta = a, b - a
        self.rate = rate = np.cumsum(self.delta)  # heading rates, radians per unit s
        lengths = model.lengths
        n = lengths.size
        # Farthest point of each grown link box from its joint.
        self.radius = lengths + model.eps + model.hw
        # Joint i moves with the links before it: partial sums from 0 (the
        # same sums as a cumsum of all n shifted by one, written in place).
        speed_rate, accel_rate = np.abs(rate), rate**2
        before = np.zeros(n)
        np.cumsum((lengths * speed_rate)[:-1], out=before[1:])
        self.speed = before + speed_rate * self.radius
        before2 = np.zeros(n)
        np.cumsum((lengths * accel_rate)[:-1], out=before2[1:])
        self.accel = before2 + accel_rate * self.radius
        self.moving = self.speed > 0
        # (np.count_nonzero: a fraction of the cost of .any() on a few flags)
        self.any_moving = bool(np.count_nonzero(self.moving))
        if model.pairs.size:
            self.pair_closing = self.speed[model.pairs[:, 0]] + self.speed[model.pairs[:, 1]]
            self.pair_moving = self.pair_closing > 0
            self.any_pair_moving = bool(np.count_nonzero(self.pair_moving))
        self._cache: dict[tuple[float, bool], tuple[FloatArray, FloatArray]] = {}
        self._poses: tuple[float, LinkPoses, Kinematics] | None = None

    def _at(self, s: float) -> tuple[LinkPoses, Kinematics]:
        if self._poses is None or self._poses[0] != s:
            kin = forward_kinematics((self.a + s * self.delta)[None], self.model.lengths, self.model.base)
            self._poses = (s, self.model.poses(None, kin), kin)
        return self._poses[1], self._poses[2]

    def poses(self, s: float) -> LinkPoses:
        """The link poses at ``s`` (one configuration), shared by the constraints."""
        return self._at(s)[0]

    def corners(self, s: float, grown: bool) -> tuple[FloatArray, FloatArray]:
        """Corner positions and velocities (per unit of s) of every link, each ``(n, 4, 2)``.

        ``grown``: the link boxes grown by the contact band (for obstacles), else
        the exact rectangles (for the border of B, which links may touch).
        """
        key = (s, grown)
        if key in self._cache:
            return self._cache[key]
        if len(self._cache) > 4:
            self._cache.clear()  # only the current step's are wanted again
        m = self.model
        lengths = m.lengths
        kin = self._at(s)[1]
        # A complex array viewed as floats is the (re, im) pairs: np.stack's result, no copy.
        u = kin.heading[0].view(np.float64).reshape(-1, 2)  # along each link
        w = u[:, ::-1] * (-1.0, 1.0)  # across it
        joints = kin.joints[0, :-1].view(np.float64).reshape(-1, 2)
        # Joint i moves with the links before it: sum of L_m Phi_m w_m for m < i.
        joint_vel = np.concatenate(
            (np.zeros((1, 2)), np.cumsum(w * (lengths * self.rate)[:, None], axis=0)[:-1])
        )
        pad, half = (m.eps, m.hw) if grown else (0.0, m.width / 2)
        along = np.empty((lengths.size, 4))  # corners 0 and 3 at the back, 1 and 2 at the front
        along[:, 0] = along[:, 3] = -pad
        along[:, 1] = along[:, 2] = lengths + pad
        across = np.array([-half, -half, half, half])
        pos = joints[:, None] + along[..., None] * u[:, None] + across[None, :, None] * w[:, None]
        # A point at (along, across) in link i's frame turns with heading rate Phi_i.
        vel = joint_vel[:, None] + self.rate[:, None, None] * (
            along[..., None] * w[:, None] - across[None, :, None] * u[:, None]
        )
        self._cache[key] = pos, vel
        return pos, vel


def _obstacle_step(motion: _Motion, s: float) -> tuple[float, Contact | None, bool]:
    """Largest safe step for the obstacles, the contact that limits it, and whether it is blocked.

    Blocked: a link is within the contact band of an obstacle.
    """
    m = motion.model
    g = m.geometry
    if g.n_pieces == 0 or not motion.any_moving:
        return np.inf, None, False
    eps = m.eps
    q = motion.poses(s)
    # Only pieces a link could reach in the rest of the motion are asked.
    reach = motion.speed * (1.0 - s) + eps
    lower = m.piece_gaps(q)[0]  # (n, P)
    links, pieces = np.nonzero((lower < reach[:, None]) & motion.moving[:, None])
    if links.size == 0:
        return np.inf, None, False
    quat, trans = LinkModel.transforms(q, np.zeros_like(links), links)
    dist = np.empty(links.size)
    normal = np.zeros((links.size, 2))
    request = motion.request
    nearest_contact: tuple[float, Contact | None] = (np.inf, None)
    for j, (i, p) in enumerate(zip(links.tolist(), pieces.tolist())):
        box = motion.boxes[i]
        box.setQuatRotation(quat[j])
        box.setTranslation(trans[j])
        res = fcl.DistanceResult()
        d = fcl.distance(box, g.objects[p], request, res)
        dist[j] = d
        if d <= eps:
            if d < nearest_contact[0]:
                nearest_contact = (d, Contact(i, "obstacle", int(g.owner[p])))
            continue
        near0, near1 = res.nearest_points
        gx, gy = float(near1[0]) - float(near0[0]), float(near1[1]) - float(near0[1])
        norm = float(np.hypot(gx, gy))
        if norm > 0:
            normal[j, 0], normal[j, 1] = gx / norm, gy / norm
    if nearest_contact[1] is not None:
        return 0.0, nearest_contact[1], True
    first = (dist - 2 * eps) / motion.speed[links]
    if first.min() >= 1.0 - s:
        # The first-order bound alone certifies the rest of the motion (the
        # usual case for the planner's short motions): skip the finer one.
        j = int(np.argmin(first))
        return float(first[j]), Contact(int(links[j]), "obstacle", int(g.owner[pieces[j]])), False
    # The separating line through fcl's nearest points, re-measured here
    # exactly: the piece lies beyond min over its vertices of normal . v, and
    # the link box's corners must stay short of it.
    beyond = np.einsum("pkd,pd->pk", g.vertices[pieces], normal).min(axis=1)
    pos, vel = motion.corners(s, grown=True)
    ahead = np.einsum("pcd,pd->pc", pos[links], normal)  # (pairs, 4 corners)
    closing = np.einsum("pcd,pd->pc", vel[links], normal)
    gap = beyond[:, None] - ahead
    ok = (gap > 0).all(axis=1) & (normal != 0).any(axis=1)
    # First order: nothing of link i moves faster than speed_i. The distance
    # is fcl's less two bands (its error was below one band in 33,000 trials
    # here), or the exact gap across the line, whichever is larger.
    clear = dist - 2 * eps
    clear[ok] = np.maximum(clear[ok], gap[ok].min(axis=1))
    step = np.maximum(clear, 0.0) / motion.speed[links]
    if ok.any():
        # Second order: a corner sliding along the line closes in slowly.
        second = _time_to_reach(gap[ok], closing[ok], motion.accel[links[ok], None]).min(axis=1)
        step[ok] = np.maximum(step[ok], second)
    j = int(np.argmin(step))
    return float(step[j]), Contact(int(links[j]), "obstacle", int(g.owner[pieces[j]])), False


def _first_order(gap: FloatArray, rate: FloatArray, moving: NDArray[np.bool_], eps: float,
                 s: float) -> tuple[FloatArray, int | None]:
    """First-order steps ``gap / rate`` (``inf`` where nothing moves), and the one to take
    when they certify the rest of the motion from ``s``: every gap above the band ``eps``
    and every step at least ``1 - s`` (then the index of the smallest; else ``None``).
    """
    # (np.divide's where=: the entries at rest stay inf, with no warning to silence.)
    step = np.divide(gap, rate, out=np.full(gap.shape, np.inf), where=moving)
    if np.count_nonzero(gap > eps) == gap.size and step.min() >= 1.0 - s:
        return step, int(np.argmin(step))
    return step, None


def _bounds_step(motion: _Motion, s: float) -> tuple[float, Contact | None, bool]:
    """Largest safe step for the border of ``B``, its link, and whether a link is at the border."""
    m = motion.model
    b = m.bounds
    if b is None or not motion.any_moving:
        return np.inf, None, False
    moving = motion.moving
    # First order, from each link's bounding box: no point of link i moves
    # faster than speed_i. Enough for the rest of most motions.
    q = motion.poses(s)
    x, y, ex, ey = q.x[0], q.y[0], q.ex[0], q.ey[0]
    # (x - ex is the box's first side; b[2] - x - ex is (b[2] - x) - ex, not its third.)
    box_gap = np.minimum(np.minimum(q.box[0, :, 0] - b[0], q.box[0, :, 1] - b[1]),
                         np.minimum(b[2] - x - ex, b[3] - y - ey))
    first, link = _first_order(box_gap, motion.speed, moving, m.eps, s)
    if link is not None:
        return float(first[link]), Contact(link, "bounds"), False
    pos, vel = motion.corners(s, grown=False)
    # Gap of every corner to each wall, and how fast it closes: (n, 4 corners, 4 walls).
    gap = np.stack((pos[..., 0] - b[0], pos[..., 1] - b[1], b[2] - pos[..., 0], b[3] - pos[..., 1]), -1)
    closing = np.stack((-vel[..., 0], -vel[..., 1], vel[..., 0], vel[..., 1]), -1)
    stuck = moving[:, None, None] & (gap <= m.eps) & (closing >= 0)
    if stuck.any():
        link = int(np.argwhere(stuck)[0, 0])
        return 0.0, Contact(link, "bounds"), True
    steps = _time_to_reach(np.maximum(gap, 0.0), closing, motion.accel[:, None, None])
    per_link = np.where(moving, steps.min(axis=(1, 2)), np.inf)
    link = int(np.argmin(per_link))
    return float(per_link[link]), Contact(link, "bounds"), False


def _self_step(motion: _Motion, s: float) -> tuple[float, Contact | None, bool]:
    """Largest safe step for pairs of non-adjacent links, the pair, and whether two links meet."""
    m = motion.model
    if not m.pairs.size:
        return np.inf, None, False
    if not motion.any_pair_moving:
        return np.inf, None, False
    i, k = m.pairs[:, 0], m.pairs[:, 1]
    closing, moving = motion.pair_closing, motion.pair_moving
    q = motion.poses(s)
    # Cheap first: a link's segment lies within half its length of its centre,
    # so the pair's distance below is at least the centres' distance less
    # pair_reach. When that already certifies the rest of the motion, so
    # would the exact distance, and the advance ends free whichever step is
    # returned (both are at least 1 - s): the answer is the same.
    c = q.centre[0]
    low_step, j = _first_order(np.abs(c[k] - c[i]) - m.pair_reach, closing, moving, m.eps, s)
    if j is not None:
        return float(low_step[j]), Contact(int(i[j]), "self", int(k[j])), False
    # (re, im) pairs of the complex arrays: what np.stack of their parts makes.
    half = q.heading[0].view(np.float64).reshape(-1, 2) * m.half_length[:, None]
    centre = q.centre[0].view(np.float64).reshape(-1, 2)
    start, end = centre - half, centre + half
    pa, pb = closest_points(start[i], end[i], start[k], end[k])
    gap_vec = pb - pa
    seg = np.hypot(gap_vec[:, 0], gap_vec[:, 1])
    # Each grown box lies within hw + eps of its segment: a lower bound on
    # their distance (exact side by side, low by up to the width end to end).
    dist = seg - 2 * (m.hw + m.eps)
    # First order: the two links close in at most speed_i + speed_k.
    step, j = _first_order(dist, closing, moving, m.eps, s)
    if j is not None:  # first order suffices for the rest of the motion
        return float(step[j]), Contact(int(i[j]), "self", int(k[j])), False
    with np.errstate(divide="ignore", invalid="ignore"):
        # Second order, across the line through the closest points: every
        # corner of link k must stay beyond every corner of link i.
        normal = gap_vec / seg[:, None]
    pos, vel = motion.corners(s, grown=True)
    gap = np.einsum("pbd,pd->pb", pos[k], normal)[:, None, :] - np.einsum(
        "pad,pd->pa", pos[i], normal
    )[:, :, None]  # (pairs, 4 corners of i, 4 corners of k)
    rate = np.einsum("pad,pd->pa", vel[i], normal)[:, :, None] - np.einsum(
        "pbd,pd->pb", vel[k], normal
    )[:, None, :]
    # Separated by more than twice the band (the steps below keep one band).
    apart = (gap > 2 * m.eps).all(axis=(1, 2))
    near = (dist <= m.eps) & moving & ~apart
    if near.any():
        j = int(np.flatnonzero(near)[0])
        return 0.0, Contact(int(i[j]), "self", int(k[j])), True
    ok = apart & moving
    if ok.any():
        accel = (motion.accel[i] + motion.accel[k])[ok, None, None]
        second = _time_to_reach(gap[ok] - m.eps, rate[ok], accel).min(axis=(1, 2))
        step[ok] = np.maximum(step[ok], second)
    j = int(np.argmin(step))
    return float(step[j]), Contact(int(i[j]), "self", int(k[j])), False


#: Steps (in s) below this make no progress: the motion is stopped there.
_STALL = 1e-12


def advance(
    model: LinkModel,
    theta_a: FloatArray,
    theta_b: FloatArray,
    *,
    max_iterations: int = 10_000,
    boxes: list[fcl.CollisionObject] | None = None,
) -> MotionCheck:
    """Conservative advancement along ``theta_a -> theta_b`` from a free start.

    The method of the module docstring. Most callers want
    :meth:`pfik.collision.CollisionChecker.motion_is_free`, which validates
    the configurations and first checks that the start is free.

    Parameters
    ----------
    model : LinkModel
        The frozen geometry (:attr:`pfik.collision.CollisionChecker.link_model`).
    theta_a, theta_b : (n,) ndarray
        Start (known free) and end configurations, radians.
    max_iterations : int, optional
        Advancement steps before giving up (reason ``"iteration_limit"``).
    boxes : list of fcl.CollisionObject, optional
        fcl link boxes of ``model`` (:meth:`LinkModel.link_boxes`) to move to
        each pose; a new set when not given. Every query sets a box's pose
        first, so a caller's set gives the same answers and saves building one.

    Returns
    -------
    MotionCheck
    """
    a, b = theta_a, theta_b
    motion = _Motion(model, a, b, boxes)
    s, iterations = 0.0, 0
    while True:
        iterations += 1
        step, limit = np.inf, None
        for constraint in (_bounds_step, _self_step, _obstacle_step):
            h, contact, blocked = constraint(motion, s)
            if blocked:
                return MotionCheck(False, s, a + s * motion.delta, contact, iterations, "contact")
            if h < step:
                step, limit = h, contact
        if s + step >= 1.0:
            return MotionCheck(True, 1.0, b, None, iterations, "free")
        if step < _STALL:
            # Closing in on a contact the bounds cannot resolve further.
            return MotionCheck(False, s, a + s * motion.delta, limit, iterations, "contact")
        if iterations >= max_iterations:
            return MotionCheck(False, s, a + s * motion.delta, limit, iterations, "iteration_limit")
        s += step
