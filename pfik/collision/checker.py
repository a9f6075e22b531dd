"""Batch collision checking of chain configurations with python-fcl (section 4.1).

A configuration is *feasible* when no link touches an obstacle, no link leaves
the environment ``B`` and (optionally) no two non-adjacent links touch. The
particle filter asks this for a whole particle set at once, so
:class:`CollisionChecker` takes configurations of shape ``(N, n)`` and answers
with ``(N,)`` booleans.

How a batch is checked
----------------------
1. Forward kinematics for all ``N`` configurations at once (numpy).
2. ``B`` and self-collision: exact, vectorised in numpy. A link is a rectangle,
   so it lies in the axis-aligned ``B`` exactly when its bounding box does; two
   rectangles meet exactly when none of their four edge normals separates them
   (separating-axis theorem).
3. Obstacles, broad phase (numpy): bounding boxes of every link against those
   of every convex obstacle piece and, when many pairs are left, a projection
   test on the link's own two axes. Both only discard pairs that are provably
   apart. Configurations already known to collide are skipped.
4. Obstacles, narrow phase: python-fcl (GJK on a box against a convex prism)
   for the surviving pairs only, stopping at a configuration's first contact
   unless a full report is asked for. Each fcl call costs about a microsecond
   of Python overhead, so the broad phase is what makes batches cheap.

Steps 2-4 are the kernels of :mod:`pfik.collision.batch`.

Link shape and contact
----------------------
Links are fcl **boxes**: rectangles of the chain's ``thickness`` around the
segment between joints, with flat ends (the same shape as
:func:`pfik.scene.link_geometries`). Contact counts as collision, as the paper
asks ``P_k cap l_j = {}``. Exact touching is a knife edge for floating point,
so every link is grown by ``tolerance`` times the scene size on each side
before it is checked: a link within that distance of an obstacle is reported
in collision. This is also what makes a link of thickness 0 a proper (thin)
box for fcl. Answers can differ from exact arithmetic only for links whose
distance to an obstacle is below twice this band (the corners of a grown box
lie up to sqrt(2) bands out). The tests check this against the Minkowski-sum
test of :mod:`pfik.collision.minkowski`.
"""

from __future__ import annotations

from collections.abc import Sequence

import fcl
import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import Polygon

from pfik.chain import Chain
from pfik.collision._geometry import WORKING_SIZE
from pfik.collision.batch import candidates, collides, configurations, narrow, out_of_bounds, self_hits
from pfik.collision.link_model import LinkModel, LinkPoses
from pfik.collision.results import Contact, ContactReport, MotionCheck
from pfik.collision.swept import advance

__all__ = ["CollisionChecker", "Contact", "ContactReport", "check_motion", "check_path"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Default contact band, as a fraction of the scene size.
DEFAULT_TOLERANCE = 1e-9


class CollisionChecker:
    """Exact, batched collision checks of a chain among polygon obstacles.

    The obstacle geometry is built once (convex pieces, extruded to prisms and
    handed to python-fcl), then any number of configurations can be checked.

    Parameters
    ----------
    chain : Chain
        The kinematic chain; its ``thickness`` (scene units) is the width of the
        link boxes.
    obstacles : sequence of (k, 2) array_like, optional
        Obstacle polygons in scene units, simple, convex or not, vertices in
        either orientation. Obstacles may overlap.
    bounds : (4,) array_like or None, optional
        The environment ``B`` as ``(xmin, ymin, xmax, ymax)``; a link that leaves
        it is in collision. ``None`` means no environment check.
    self_collision : bool, optional
        Also report two non-adjacent links that touch (default ``True``).
        Adjacent links share a joint and always touch there, so they are never
        tested against each other; folding a link back onto its neighbour is a
        matter for joint limits.
    tolerance : float, optional
        Contact band as a fraction of the scene size (default ``1e-9``): links
        closer than ``tolerance * size`` to an obstacle or to a non-adjacent
        link count as touching (up to 1.4 times that near a link's corner).
        Must be in ``[0, 1e-3]``; with 0, exact touching may go unseen. The scene size is
        the larger side of ``B`` (or of the box around the obstacles and the
        arm's reach when there is no ``B``). The test against ``B`` is exact:
        a link may lie on ``B``'s border but not cross it.
    share : CollisionChecker, optional
        A checker of the same obstacles and bounds (another arm, such as the
        thick arm of :class:`~pfik.collision.clearance.ClearanceChecker`): its
        convex pieces and fcl prisms, which no check moves, are reused when
        the working frames agree, rather than built again. The answers are
        the same either way.

    Attributes
    ----------
    chain : Chain
    obstacles : tuple of (k, 2) ndarray
    bounds : (4,) ndarray or None
    self_collision : bool
    tolerance : float
    link_model : LinkModel
        The frozen geometry every check works on (built once, read-only).
    size : float
        Scene size used for the working frame and the tolerance (scene units).
    contact_distance : float
        ``tolerance * size``: the contact band in scene units.

    Notes
    -----
    Joint limits are not checked here (see :meth:`pfik.Chain.within_limits`).

    A checker moves its fcl link boxes while it works, so one checker should
    not be shared between threads; it pickles (the geometry is rebuilt), so
    process pools can each have their own.

    Examples
    --------
    >>> import numpy as np
    >>> from pfik import Chain
    >>> arm = Chain([1.0, 1.0])
    >>> box = [(1.5, -0.5), (2.5, -0.5), (2.5, 0.5), (1.5, 0.5)]
    >>> checker = CollisionChecker(arm, [box], bounds=(-3, -3, 3, 3))
    >>> checker.in_collision([[0.0, 0.0], [np.pi / 2, 0.0]]).tolist()
    [True, False]
    >>> checker.contacts([0.0, 0.0]).first()
    Contact(link=1, kind='obstacle', other=0)
    >>> round(float(checker.clearance([np.pi / 2, 0.0])), 6)
    1.5
    """

    def __init__(
        self,
        chain: Chain,
        obstacles: Sequence[ArrayLike] = (),
        bounds: ArrayLike | None = None,
        *,
        self_collision: bool = True,
        tolerance: float = DEFAULT_TOLERANCE,
        share: CollisionChecker | None = None,
    ) -> None:
        if not isinstance(chain, Chain):
            raise TypeError(f"chain: expected a pfik.Chain, got {type(chain).__name__}")
        tol = float(tolerance)
        if not (np.isfinite(tol) and 0.0 <= tol <= 1e-3):
            raise ValueError(
                f"tolerance: expected a fraction of the scene size in [0, 1e-3], got {tolerance!r}"
            )
        polys = tuple(_check_polygon(p, f"obstacles[{i}]") for i, p in enumerate(obstacles))
        if bounds is not None:
            want = (
                "bounds: expected finite (xmin, ymin, xmax, ymax) with xmin < xmax and "
                "ymin < ymax (scene units), got "
            )
            try:
                b = np.array(bounds, dtype=float)
            except (TypeError, ValueError):
                raise ValueError(want + repr(bounds)) from None
            if b.shape != (4,) or not np.all(np.isfinite(b)) or not (b[0] < b[2] and b[1] < b[3]):
                raise ValueError(want + repr(b.tolist()))
            b.setflags(write=False)
        else:
            b = None
        self.chain = chain
        self.obstacles: tuple[FloatArray, ...] = polys
        self.bounds: FloatArray | None = b
        self.self_collision = bool(self_collision)
        self.tolerance = tol
        same = share is not None and _same_obstacles(share, polys, b)
        model = LinkModel.build(chain, polys, b, self_collision=self.self_collision, tolerance=tol,
                                share=share.link_model if same else None)
        self.link_model = model
        self.size = model.frame.scale * WORKING_SIZE
        self.contact_distance = tol * self.size
        # The fcl link boxes are moved to every pose checked: this checker's own.
        self._boxes = model.link_boxes()
        self._request = fcl.CollisionRequest()
        self._dist_request = fcl.DistanceRequest()

    @classmethod
    def from_scene(
        cls,
        scene: object,
        *,
        self_collision: bool = True,
        tolerance: float = DEFAULT_TOLERANCE,
    ) -> CollisionChecker:
        """The checker for a :class:`pfik.Scene`: its chain, obstacles and bounds.

        Examples
        --------
        >>> from pfik import load_scene
        >>> scene = load_scene("cluttered")
        >>> checker = CollisionChecker.from_scene(scene)
        >>> bool(checker.in_collision(scene.initial))
        False
        """
        from pfik.scene import Scene

        if not isinstance(scene, Scene):
            raise TypeError(f"scene: expected a pfik.Scene, got {type(scene).__name__}")
        return cls(
            scene.chain,
            scene.obstacles,
            scene.bounds,
            self_collision=self_collision,
            tolerance=tolerance,
        )

    def __reduce__(self) -> tuple:
        # fcl objects do not pickle: rebuild the geometry from the inputs
        # (for process pools such as joblib's or Dask's).
        return (
            _rebuild,
            (self.chain, self.obstacles, self.bounds, self.self_collision, self.tolerance),
        )

    def __repr__(self) -> str:
        return (
            f"CollisionChecker({self.chain.n_links} links, {len(self.obstacles)} obstacles in "
            f"{self.n_pieces} convex pieces, bounds={None if self.bounds is None else self.bounds.tolist()}, "
            f"self_collision={self.self_collision})"
        )

    @property
    def n_pieces(self) -> int:
        """Number of convex obstacle pieces handed to fcl."""
        return self.link_model.n_pieces

    # -- input --------------------------------------------------------------
    def _configurations(self, theta: ArrayLike, name: str = "theta") -> tuple[FloatArray, tuple]:
        """Validate ``theta`` of shape ``(*batch, n)``; return it as ``(N, n)`` and the batch shape."""
        return configurations(theta, self.chain.n_links, name)

    # -- public queries ---------------------------------------------------------
    def in_collision(self, theta: ArrayLike) -> BoolArray:
        """Whether each configuration is in collision.

        Parameters
        ----------
        theta : (N, n) or (n,) array_like
            Joint angles in radians (any leading batch shape works).

        Returns
        -------
        bool ndarray of the batch shape
            ``True`` where a link touches an obstacle, leaves ``B`` or (when
            ``self_collision``) touches a non-adjacent link.

        Raises
        ------
        ValueError
            When ``theta`` does not have ``n`` angles last or is not finite; the
            message names the expected shape.

        Examples
        --------
        >>> from pfik import Chain
        >>> checker = CollisionChecker(Chain([1.0]), [[(2, -1), (3, -1), (3, 1), (2, 1)]])
        >>> checker.in_collision([[0.0], [3.0]]).tolist()
        [False, False]
        """
        th, batch = self._configurations(theta)
        poses = self.link_model.poses(th)
        return collides(self.link_model, self._boxes, self._request, poses).reshape(batch)

    def is_free(self, theta: ArrayLike) -> BoolArray:
        """Whether each configuration is free: the negation of :meth:`in_collision`."""
        return ~self.in_collision(theta)

    def contacts(self, theta: ArrayLike) -> ContactReport:
        """Every contact of every configuration: which link hit which obstacle.

        Slower than :meth:`in_collision`, which stops at a configuration's first
        contact.

        Parameters
        ----------
        theta : (N, n) or (n,) array_like
            Joint angles in radians.

        Returns
        -------
        ContactReport

        Examples
        --------
        >>> from pfik import Chain
        >>> wall = [(0.5, -2), (0.7, -2), (0.7, 2), (0.5, 2)]
        >>> checker = CollisionChecker(Chain([1.0, 1.0]), [wall])
        >>> [str(c) for c in checker.contacts([0.0, 0.0]).contacts()]
        ['link 0 touches obstacle 0']
        """
        th, batch = self._configurations(theta)
        n_conf, n = th.shape
        poses = self.link_model.poses(th)
        model = self.link_model
        bounds = out_of_bounds(model, poses)
        slf = np.zeros((n_conf, n, n), dtype=bool)
        pairs = self.link_model.pairs
        if pairs.size:
            pair_hit = self_hits(model, poses)
            slf[:, pairs[:, 0], pairs[:, 1]] = pair_hit
            slf[:, pairs[:, 1], pairs[:, 0]] = pair_hit
        obst = np.zeros((n_conf, n, len(self.obstacles)), dtype=bool)
        hit = np.zeros(n_conf, dtype=bool)
        narrow(model, self._boxes, self._request, candidates(model, poses, None), poses, hit, obst)
        colliding = hit | bounds.any(axis=1) | slf.any(axis=(1, 2))
        return ContactReport(
            colliding=colliding.reshape(batch),
            obstacle=obst.reshape(*batch, n, len(self.obstacles)),
            bounds=bounds.reshape(*batch, n),
            self=slf.reshape(*batch, n, n),
        )

    def clearance(self, theta: ArrayLike, *, per_link: bool = False) -> FloatArray:
        """Distance (scene units) from each configuration to the nearest obstacle.

        Computed by ``fcl.distance`` between the link boxes (grown by the contact
        band) and the obstacle prisms: it is below the true distance by one to
        1.4 bands, more than fcl's own error (under one band in every trial
        here), so it does not over-estimate; ``0`` for a configuration
        touching an obstacle. Obstacle pieces that cannot be nearer than the
        best distance found so far (by their bounding boxes) are skipped.
        ``B`` and the other links are not counted; ``inf`` when there are no
        obstacles.

        Parameters
        ----------
        theta : (N, n) or (n,) array_like
            Joint angles in radians.
        per_link : bool, optional
            Return the clearance of every link, shape ``(*batch, n)``, instead of
            the minimum over links, shape ``(*batch,)``.

        Examples
        --------
        >>> from pfik import Chain
        >>> checker = CollisionChecker(Chain([1.0, 1.0]), [[(3, -1), (4, -1), (4, 1), (3, 1)]])
        >>> checker.clearance([[0.0, 0.0]], per_link=True).round(6).tolist()
        [[2.0, 1.0]]
        """
        th, batch = self._configurations(theta)
        poses = self.link_model.poses(th)
        d, _ = self._link_clearance(poses, np.full(th.shape, np.inf))
        d = np.maximum(d, 0.0) * self.link_model.frame.scale
        return d.reshape(*batch, -1) if per_link else d.min(axis=1).reshape(batch)

    def _link_clearance(self, poses: LinkPoses, cap: FloatArray) -> tuple[FloatArray, NDArray[np.int64]]:
        """Working-frame fcl distance of every link to the obstacles, ``(N, n)``.

        Also returns the obstacle (not piece) index nearest each link, ``-1``
        where none is nearer than ``cap``. Values at or above ``cap`` are only
        known to be ``>= cap``: pieces whose bounding box is farther than
        ``cap`` are not asked. Negative means the grown link box touches an
        obstacle.
        """
        q = poses
        out = np.array(np.broadcast_to(cap, q.phi.shape), dtype=float)
        nearest = np.full(q.phi.shape, -1, dtype=np.int64)
        g = self.link_model.geometry
        if g.n_pieces == 0:
            return out, nearest
        # (N, n, P): distance between bounding boxes, a lower bound on fcl's answer
        lower = self.link_model.piece_gaps(q)
        order = np.argsort(lower, axis=2)
        rows, links = np.nonzero(lower.min(axis=2) < out)
        quat, trans = LinkModel.transforms(poses, rows, links)
        req = self._dist_request
        for j, (k, i) in enumerate(zip(rows.tolist(), links.tolist())):
            box = self._boxes[i]
            box.setQuatRotation(quat[j])
            box.setTranslation(trans[j])
            best, who = out[k, i], -1
            for p in order[k, i].tolist():
                if lower[k, i, p] >= best:
                    break  # every remaining piece is farther still
                d = fcl.distance(box, g.objects[p], req, fcl.DistanceResult())
                if d < best:
                    best, who = d, p
                    if best <= 0:
                        break
            out[k, i] = best
            nearest[k, i] = -1 if who < 0 else g.owner[who]
        return out, nearest

    # -- swept motion -------------------------------------------------------------
    def motion_is_free(
        self,
        theta_a: ArrayLike,
        theta_b: ArrayLike,
        *,
        max_iterations: int = 10_000,
        start_free: bool = False,
    ) -> MotionCheck:
        """Whether the straight joint-space motion ``theta_a -> theta_b`` is free throughout.

        Every configuration ``theta_a + s (theta_b - theta_a)``, ``0 <= s <= 1``,
        is covered, not only samples (angles are not wrapped: each joint turns
        by exactly ``theta_b[j] - theta_a[j]`` radians). The check is
        conservative: a motion reported free is free; one that grazes an
        obstacle, the border of ``B`` or (with self-collision) another link
        within the contact band is reported blocked. The method is explained
        in :mod:`pfik.collision.swept`.

        Parameters
        ----------
        theta_a, theta_b : (n,) array_like
            Start and end configurations, radians.
        max_iterations : int, optional
            Advancement steps before giving up; the motion is then reported
            blocked with reason ``"iteration_limit"``.
        start_free : bool, optional
            The caller knows ``theta_a`` is free (a pose this checker passed,
            or the end of a motion it certified): its check is skipped. The
            test is sound only from a free start, so leave this False for
            any other.

        Returns
        -------
        MotionCheck
            True when free. Otherwise ``fraction`` is the first blocked
            fraction ``s`` (the motion is certified free before it),
            ``configuration`` the pose there and ``contact`` what blocks it.

        Examples
        --------
        >>> import numpy as np
        >>> from pfik import Chain
        >>> post = [(0.9, 0.9), (1.1, 0.9), (1.1, 1.1), (0.9, 1.1)]
        >>> checker = CollisionChecker(Chain([2.0]), [post])
        >>> result = checker.motion_is_free([0.0], [np.pi / 2])
        >>> bool(result), round(result.fraction, 3)  # first touch at atan2(0.9, 1.1) / (pi / 2)
        (False, 0.437)
        """
        return check_motion(self, theta_a, theta_b, max_iterations=max_iterations,
                            start_free=start_free)

    def path_is_free(
        self, configurations: ArrayLike, *, max_iterations: int = 10_000
    ) -> MotionCheck:
        """Check every motion between consecutive configurations of a path.

        Parameters
        ----------
        configurations : (m, n) array_like
            The poses of the path in order, radians.
        max_iterations : int, optional
            As for :meth:`motion_is_free`, per motion.

        Returns
        -------
        MotionCheck
            The result of the first blocked motion (its ``segment`` says which:
            the motion from pose ``segment`` to ``segment + 1``), or a free
            result for the whole path.
        """
        return check_path(self, configurations, max_iterations=max_iterations)


def _rebuild(
    chain: Chain,
    obstacles: tuple[FloatArray, ...],
    bounds: FloatArray | None,
    self_collision: bool,
    tolerance: float,
) -> CollisionChecker:
    return CollisionChecker(chain, obstacles, bounds, self_collision=self_collision, tolerance=tolerance)


def _same_obstacles(other: CollisionChecker, polys: tuple[FloatArray, ...],
                    bounds: FloatArray | None) -> bool:
    """Whether ``other`` has exactly these obstacles and bounds (scene units)."""
    if (other.bounds is None) != (bounds is None) or len(other.obstacles) != len(polys):
        return False
    if bounds is not None and not np.array_equal(other.bounds, bounds):
        return False
    return all(np.array_equal(a, p) for a, p in zip(other.obstacles, polys, strict=True))


def _check_polygon(vertices: ArrayLike, name: str) -> FloatArray:
    try:
        arr = np.array(vertices, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected polygon vertices of shape (k, 2), got {vertices!r}") from None
    if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 3:
        raise ValueError(
            f"{name}: expected polygon vertices of shape (k, 2) with k >= 3, got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: expected finite vertex coordinates, got {arr.tolist()!r}")
    poly = Polygon(arr)
    if not poly.is_valid or poly.area <= 0:
        why = shapely.is_valid_reason(poly) if not poly.is_valid else "zero area"
        raise ValueError(f"{name}: expected a simple polygon, got an invalid one ({why})")
    arr.setflags(write=False)
    return arr


def _single(checker: CollisionChecker, theta: ArrayLike, name: str) -> FloatArray:
    th, batch = checker._configurations(theta, name)
    if batch != ():
        n = checker.chain.n_links
        raise ValueError(f"{name}: expected one configuration of shape ({n},), got shape {(*batch, n)}")
    return th[0]


def check_motion(
    checker: CollisionChecker,
    theta_a: ArrayLike,
    theta_b: ArrayLike,
    *,
    max_iterations: int = 10_000,
    start_free: bool = False,
) -> MotionCheck:
    """Whether the straight joint-space motion ``theta_a -> theta_b`` is free throughout.

    Parameters
    ----------
    checker : CollisionChecker
        Obstacles, environment and self-collision setting to check against.
    theta_a, theta_b : (n,) array_like
        Start and end configurations, radians.
    max_iterations : int, optional
        Give up (and report the motion as not free, reason
        ``"iteration_limit"``) after this many advancement steps.
    start_free : bool, optional
        ``theta_a`` is known to be free: skip its check (see
        :meth:`CollisionChecker.motion_is_free`).

    Returns
    -------
    MotionCheck
        True when free; otherwise ``fraction`` is the first blocked fraction of
        the motion and ``contact`` says what blocks it.

    Examples
    --------
    >>> import numpy as np
    >>> from pfik import Chain
    >>> from pfik.collision import CollisionChecker
    >>> wall = [(1.0, 0.5), (1.2, 0.5), (1.2, 3.0), (1.0, 3.0)]
    >>> checker = CollisionChecker(Chain([2.0]), [wall])
    >>> bool(checker.is_free([0.0])), bool(checker.is_free([np.pi / 2]))
    (True, True)
    >>> result = check_motion(checker, [0.0], [np.pi / 2])
    >>> result.free, result.contact
    (False, Contact(link=0, kind='obstacle', other=0))
    """
    if int(max_iterations) < 1:
        raise ValueError(f"max_iterations: expected an integer >= 1, got {max_iterations!r}")
    a = _single(checker, theta_a, "theta_a")
    b = _single(checker, theta_b, "theta_b")
    # in_collision gives contacts' verdict (the same broad and narrow phase,
    # stopping at the first contact): the full report only for a blocked start.
    if not start_free and checker.in_collision(a):
        return MotionCheck(False, 0.0, a, checker.contacts(a).first(), 0, "start_in_collision")
    return advance(checker.link_model, a, b, max_iterations=int(max_iterations), boxes=checker._boxes)


def check_path(
    checker: CollisionChecker, configurations: ArrayLike, *, max_iterations: int = 10_000
) -> MotionCheck:
    """Check the motions between consecutive configurations of a path.

    Parameters
    ----------
    configurations : (m, n) array_like
        The path, radians, ``m >= 1``.

    Returns
    -------
    MotionCheck
        The first blocked motion's result (``segment`` says which), else a free
        result whose ``iterations`` is the total.
    """
    path, batch = checker._configurations(configurations, "configurations")
    n = checker.chain.n_links
    if len(batch) != 1:
        raise ValueError(
            f"configurations: expected a path of shape (m, {n}), got shape {(*batch, n)}"
        )
    if len(path) == 1:
        report = checker.contacts(path[0])
        if report.colliding:
            return MotionCheck(False, 0.0, path[0], report.first(), 0, "start_in_collision")
        return MotionCheck(True, 1.0, path[0], None, 0, "free")
    total = 0
    for seg in range(len(path) - 1):
        # A motion certified free ends on a free pose: the next one starts there.
        res = check_motion(checker, path[seg], path[seg + 1], max_iterations=max_iterations,
                           start_free=seg > 0)
        total += res.iterations
        if not res.free:
            return MotionCheck(
                False, res.fraction, res.configuration, res.contact, total, res.reason, seg
            )
    return MotionCheck(True, 1.0, path[-1], None, total, "free", len(path) - 2)
