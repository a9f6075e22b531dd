"""Hard scenes: the whole arm inside a narrow, winding passage.

* :func:`horn` -- the horn of OMPL's ``demos/KinematicChainBenchmark.cpp``
  (Gipson, Moll and Kavraki, "Resolution independent density estimation for
  motion planning in high-dimensional spaces", ICRA 2013): an ``n``-link arm,
  links ``1/n`` long, curled inside a horn of ``2 (n - 1)`` wall segments,
  ``eps = log(n) / n`` either side of its centre line; it must come out and
  lie straight along the base's ``-x`` axis.
* :func:`passage` -- the same construction for any centre line given as the
  arm's start pose: the families :func:`turning_slot`, :func:`zigzag` and
  :func:`hairpin` (a passage that first leads away from the goal, entered
  from outside).

A passage is built round a pose of the arm: link ``k`` (``k >= 1``) runs
along the passage's centre line and the walls follow it at ``width / 2``
either side, the outer wall of each bend stretched and the inner one shrunk by
the bend, exactly as OMPL builds the horn. So every passage is one the arm
can lie in, with its base at the mouth.

The goal. OMPL's goal is a joint-space pose; a pfik goal ``G`` is a region for
the end-effector. For the horn's goal ``(pi - 0.001, 0, ..., 0)`` the arm is
straight, so its end-effector is at the full reach 1: ``G`` is a disc of
radius ``goal_radius`` round that point, and any pose with the end-effector
in ``G`` is the straight arm up to joint angles of order
``sqrt(goal_radius)`` -- the joint-space goal in the limit of a small disc,
not the same goal. (Scaled by the reach for the other families.)

The walls. OMPL's walls are segments; pfik's obstacles are polygons, so each
wall is a strip ``wall`` thick on the side away from the passage, which keeps
the free width of the passage OMPL's. ``B`` is a square well beyond the
arm's reach, so it never constrains the arm (OMPL has no ``B``).

What a fixed base can do. An arm lying in a passage closed on its sides
must leave through one of its ends. Leaving through the far end would need
it to advance along the passage by about its own length, which a fixed base
cannot give: for :func:`horn`, :func:`turning_slot` and :func:`zigzag` the
planner's taut-arm test rules those candidate end-effector paths out (the
arm, pulled taut, would need 1.003 to 1.04 times its length for n = 6 to 20),
leaving the path that retraces the passage to its mouth, which
:mod:`pfik.planning.withdraw` follows with the whole body. In
:func:`hairpin` the arm starts outside and ``G`` lies just past the end of
the short inner wall, where the arm reaches it from the open side: no
threading is needed.

All lengths in scene units, angles in radians.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

from pfik.chain import Chain
from pfik.scene import Goal, Scene, SceneError

__all__ = ["FAMILIES", "family", "hairpin", "horn", "passage", "turning_slot", "zigzag"]

FloatArray = NDArray[np.float64]


def _walls(lengths: FloatArray, heading0: float, turns: FloatArray, half: float,
           origin: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The two wall polylines of a passage: right (outer for left turns) and left.

    As OMPL's ``createHornEnvironment``: each wall starts at the far end of
    the first link, ``half`` either side, and turns with the centre line; a
    wall segment is as long as its link times ``1 + turn * half / length`` on
    the outside of a bend (``1 - ...`` inside), which keeps it ``half`` from
    the centre line of a steady bend.
    """
    walls = []
    for side in (-1.0, 1.0):  # -1: right of the centre line, +1: left
        normal = np.array([-math.sin(heading0), math.cos(heading0)])
        p = origin + lengths[0] * np.array([math.cos(heading0), math.sin(heading0)])
        p = p + side * half * normal
        pts = [p]
        heading = heading0
        for length, turn in zip(lengths[1:], turns, strict=True):
            heading += turn
            # OMPL: scale = w (1 + pi eps) for the outer wall of a bend of pi / n per link.
            scale = length - side * turn * half
            p = p + scale * np.array([math.cos(heading), math.sin(heading)])
            pts.append(p)
        walls.append(np.array(pts))
    return walls[0], walls[1]


def _strip(line: FloatArray, side: float, thickness: float) -> FloatArray:
    """The polygon ``thickness`` wide on one side of a polyline (-1 right, +1 left)."""
    geom = shapely.LineString(line).buffer(side * thickness, single_sided=True,
                                           join_style="mitre", mitre_limit=10.0)
    geom = geom.simplify(0.0)
    if geom.geom_type != "Polygon":  # pragma: no cover - a wall folding on itself
        raise SceneError("walls", "expected each wall to be one simple polygon")
    return np.array(geom.exterior.coords)[:-1]


def passage(
    pose: ArrayLike,
    width: float,
    goal: ArrayLike,
    *,
    lengths: ArrayLike | None = None,
    goal_radius: float = 0.01,
    wall: float | None = None,
    turn: float = 0.0,
    name: str = "",
    description: str = "",
    ompl_walls: bool = False,
) -> Scene:
    """A passage ``width`` wide round the arm at ``pose``, the base at its mouth.

    Parameters
    ----------
    pose : (n,) array_like
        Relative joint angles of the arm lying along the passage, radians; the
        passage follows links 2 to ``n``.
    width : float
        Free width of the passage, scene units (OMPL's ``2 eps``).
    goal : (2,) array_like
        Centre of the goal disc, scene units (before ``turn``).
    lengths : (n,) array_like, optional
        Link lengths; default ``1 / n`` each (an arm of length 1).
    goal_radius : float
        Radius of ``G``, scene units.
    wall : float, optional
        Thickness of the wall strips; default ``width / 20``.
    turn : float
        The whole scene -- walls, start pose, goal -- turned by this angle
        about the base, radians.
    name, description : str
        For reports.
    ompl_walls : bool
        Build the walls as OMPL builds the horn (each wall segment its link's
        length plus or minus the turn times ``width / 2``: exact for a steady
        bend) rather than as the exact offsets of the centre line.

    Returns
    -------
    Scene
        Start ``pose`` (turned), ``G`` the disc, ``B`` a square of side
        ``2.4`` times the arm's reach round the base.
    """
    q = np.array(pose, dtype=float)
    n = len(q)
    ls = np.full(n, 1.0 / n) if lengths is None else np.array(lengths, dtype=float)
    wall = width / 20 if wall is None else float(wall)
    if ompl_walls:
        right, left = _walls(ls, float(q[0]), q[1:], width / 2, np.zeros(2))
    else:
        centre = shapely.LineString(Chain(ls).joint_positions(q)[1:])
        right, left = (np.array(centre.offset_curve(side * width / 2, join_style="mitre",
                                                    mitre_limit=10.0).coords)
                       for side in (-1.0, 1.0))
        if min(len(right), len(left)) < 2:
            raise SceneError("width", f"expected a passage narrower than its bends; at width "
                             f"{width:.3g} one wall vanishes")
    obstacles = [_strip(right, -1.0, wall), _strip(left, 1.0, wall)]
    c, s = math.cos(turn), math.sin(turn)
    rot = np.array([[c, -s], [s, c]])
    obstacles = [o @ rot.T for o in obstacles]
    start = q.copy()
    start[0] += turn
    reach = float(ls.sum())
    half = 1.2 * reach
    return Scene(
        bounds=(-half, -half, half, half), obstacles=obstacles,
        goal=Goal(center=rot @ np.asarray(goal, dtype=float), radius=goal_radius),
        chain=Chain(ls), initial=start, name=name, description=description,
        obstacle_names=["right wall", "left wall"],
    )


def horn(n: int, *, turn: float = 0.0, goal_radius: float = 0.01) -> Scene:
    """The horn of OMPL's KinematicChainBenchmark for ``n`` links.

    Start ``(0, pi/n, ..., pi/n)``; OMPL's goal pose ``(pi - 0.001, 0, ..., 0)``
    becomes the disc ``G`` round its end-effector (see the module notes).

    Examples
    --------
    >>> scene = horn(6)
    >>> scene.chain.n_links, round(scene.chain.reach, 12), len(scene.obstacles)
    (6, 1.0, 2)
    >>> [round(float(v), 4) for v in scene.goal.center]
    [-1.0, 0.001]
    """
    if not isinstance(n, int) or n < 2:
        raise SceneError("n", f"expected an integer number of links >= 2, got {n!r}")
    eps = math.log(n) / n
    pose = np.full(n, math.pi / n)
    pose[0] = 0.0
    goal_angle = math.pi - 0.001
    return passage(pose, 2 * eps, (math.cos(goal_angle), math.sin(goal_angle)), turn=turn,
                   goal_radius=goal_radius, ompl_walls=True, name=f"horn-{n}",
                   description=f"OMPL's KinematicChainBenchmark horn, {n} links")


def _straight_goal(angle: float) -> tuple[float, float]:
    return (math.cos(angle), math.sin(angle))


def turning_slot(n: int, *, turn: float = 0.0, goal_radius: float = 0.01) -> Scene:
    """A slot that goes straight, turns by a right angle over two joints, goes straight.

    The arm starts lying in it and must come out to point along ``-y``.
    Width ``2 log(n) / n``, as the horn.
    """
    pose = np.zeros(n)
    k = n // 2
    pose[k] = pose[k + 1] = math.pi / 4
    return passage(pose, 2 * math.log(n) / n, _straight_goal(-math.pi / 2), turn=turn,
                   goal_radius=goal_radius, name=f"turning-slot-{n}",
                   description=f"a slot turning by a right angle, {n} links")


def zigzag(n: int, *, turn: float = 0.0, goal_radius: float = 0.01) -> Scene:
    """A zig-zag between staggered walls: the centre line's heading alternates +-0.5 rad.

    The arm starts lying in it and must come out to point along ``-x``.
    Width ``2 log(n) / n``, as the horn.
    """
    pose = np.array([0.0, 0.5] + [1.0 * (-1) ** (k + 1) for k in range(2, n)])
    return passage(pose, 2 * math.log(n) / n, _straight_goal(math.pi - 0.001), turn=turn,
                   goal_radius=goal_radius, name=f"zigzag-{n}",
                   description=f"a zig-zag between staggered walls, {n} links")


def hairpin(n: int, *, turn: float = 0.0, goal_radius: float = 0.01) -> Scene:
    """A passage that first leads away from the goal, entered from outside.

    The centre line runs out along ``+x`` and turns back by ``pi`` over the
    arm's second half, so its far end is closer to the base than its middle.
    The arm starts straight along ``-x``; ``G`` is at the passage's far end:
    the end-effector must first move away from ``G`` and the arm must thread
    in (the reverse of coming out). Width ``2 log(n) / n`` as the horn's.
    For ``n = 5`` that width is more than the bend allows (one wall vanishes:
    :class:`~pfik.scene.SceneError`).
    """
    inside = np.zeros(n)
    k = n // 2
    inside[k:] = math.pi / (n - k)
    inside[k] = math.pi / (n - k) / 2
    inside[-1] = math.pi / (n - k) / 2
    lengths = np.full(n, 1.0 / n)
    tip = Chain(lengths).end_effector(inside)
    scene = passage(inside, 2 * math.log(n) / n, tip, turn=turn, goal_radius=goal_radius,
                    name=f"hairpin-{n}",
                    description=f"a hairpin passage entered from outside, {n} links")
    start = np.zeros(n)
    start[0] = math.pi - 0.001 + turn
    return scene.replace(initial=start)


#: The hard families by name: ``family(name)(n, turn=...)`` builds one instance.
FAMILIES = {"horn": horn, "turning_slot": turning_slot, "zigzag": zigzag, "hairpin": hairpin}


def family(name: str) -> Callable[..., Scene]:
    """The builder of family ``name`` (a key of :data:`FAMILIES`)."""
    try:
        return FAMILIES[name]
    except KeyError:
        raise SceneError("family", f"expected one of {', '.join(FAMILIES)}, got {name!r}") from None
