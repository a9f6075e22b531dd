"""Withdrawing the arm from a passage along its own body (follow the leader, backwards).

An arm that starts lying in a narrow passage closed on its sides, its base at
the mouth, can only leave through the mouth: every point of it must pass the
mouth, so the end-effector retraces the passage while the links near the base
gather in the free space outside. (Leaving through the far end would need the
arm to advance along the passage by about its own length, which a fixed base
cannot give.) The paper's planner leaves this to the filter, which rarely
finds it: following an end-effector path only constrains the end-effector,
and the body, pulled by random particles, jams in the passage.

:func:`withdrawal` builds the motion explicitly. For a depth ``h >= 0`` the
arm lies, joint after joint, on one curve ``K_h`` (a *chord walk*: each joint
is the first point of the curve beyond the previous joint at its link's
length from it)::

    K_h = base -> out h along a direction away from the passage -> back to
          the mouth (a thin V) -> the arm's own body at R_0

so the links inside the passage stay on the arm's body at ``R_0`` (the
passage's centre line, "follow the leader": each joint slides along the path
the end-effector retraces), and the links outside lie on the V, which grows
as ``h`` does. ``K_0`` is the arm at ``R_0`` itself, and the chord walk moves
continuously with ``h`` (where it moves fast, as a joint passes a corner of
the curve, the depth step is halved). ``h`` grows until the whole arm lies on
the V's first strand: straight, pointing away from the passage; the paper's
planner takes over from there (:func:`pfik.plan` with ``withdraw=True``).
V's on both sides, at a few angles (:data:`ANGLES`), are tried in turn;
every pose is checked free and every motion between consecutive poses is
certified free by the swept-motion test, or the withdrawal is not returned.
Deterministic: no randomness.

The mouth is the far end of link 0 (as in OMPL's horn: the walls start there)
and "away from the passage" is the direction of link 0 reversed; nothing
depends on the frame, so turning the scene about the base turns the motion.

This is an engineering addition beyond the paper (issue 18). Units: scene
units, radians.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pfik.chain import Chain, wrap_angles
from pfik.scene import Scene

__all__ = ["ANGLES", "Withdrawal", "chord_walk", "in_passage", "wedge_curve", "withdrawal"]

FloatArray = NDArray[np.float64]

#: Angles between the V's first strand and the direction away from the passage, radians.
ANGLES = (0.5, -0.5, 0.3, -0.3, 0.8, -0.8)


@dataclass(frozen=True, eq=False)
class Withdrawal:
    """The arm drawn out of its passage, or why not.

    Attributes
    ----------
    configurations : (p, n) ndarray or None
        Poses from ``R_0`` (first) to the arm out of the passage, radians;
        every one free and every motion between consecutive ones certified
        free. ``None`` when no withdrawal was found.
    message : str
        One sentence: what was found or why not.
    """

    configurations: FloatArray | None
    message: str


def chord_walk(curve: ArrayLike, lengths: ArrayLike) -> FloatArray | None:
    """Joints on a polyline: each the first point beyond the last at its link's length.

    Starting at the curve's first point, joint ``k + 1`` is the first point of
    the curve, past joint ``k`` along it, whose distance from joint ``k`` is
    ``lengths[k]`` (a circle-polyline intersection).

    Parameters
    ----------
    curve : (m, 2) array_like
        The polyline, scene units.
    lengths : (n,) array_like
        Link lengths, scene units.

    Returns
    -------
    (n + 1, 2) ndarray or None
        The joints, base first; ``None`` when the curve ends first.

    Examples
    --------
    >>> chord_walk([(0, 0), (3, 0), (3, 3)], [1.0, 2.0, 5 ** 0.5]).round(6).tolist()
    [[0.0, 0.0], [1.0, 0.0], [3.0, 0.0], [3.0, 2.236068]]
    >>> chord_walk([(0, 0), (3, 0), (3, 3)], [2.5, 5 ** 0.5 / 2]).round(6).tolist()
    [[0.0, 0.0], [2.5, 0.0], [3.0, 1.0]]
    >>> chord_walk([(0, 0), (1, 0)], [2.0]) is None
    True
    """
    pts = np.asarray(curve, dtype=float)
    joints = [pts[0]]
    seg, t = 0, 0.0  # the current joint's place: segment seg, fraction t
    for r in np.asarray(lengths, dtype=float):
        c = joints[-1]
        found = None
        while seg < len(pts) - 1:
            a, b = pts[seg], pts[seg + 1]
            d = b - a
            dd = float(d @ d)
            if dd > 0:
                # |a + s d - c| = r: the first root in [t, 1] (on the joint's own
                # segment the smaller root lies behind it).
                f = a - c
                bq, cq = float(f @ d), float(f @ f) - r * r
                disc = bq * bq - dd * cq
                if disc >= 0:
                    roots = [(-bq - np.sqrt(disc)) / dd, (-bq + np.sqrt(disc)) / dd]
                    ahead = [s for s in roots if t - 1e-12 <= s <= 1.0 + 1e-9]
                    if ahead:
                        t = min(float(min(ahead)), 1.0)
                        found = a + t * d
                        break
            seg, t = seg + 1, 0.0
        if found is None:
            return None
        joints.append(found)
    return np.array(joints)


def wedge_curve(chain: Chain, initial: ArrayLike, depth: float, angle: float) -> FloatArray:
    """The curve ``K_h`` of the module notes: base, out and back (a V), mouth, the body at ``R_0``.

    The V's tip is ``depth`` (scene units) from the base in the direction
    away from the passage (link 0 at ``initial`` reversed) turned by ``angle``
    (radians); the curve runs straight out to it and straight back to the
    mouth. ``depth = 0`` gives the arm at ``initial``.
    """
    joints = chain.joint_positions(initial)
    base, mouth = joints[0], joints[1]
    along = mouth - base
    away = -along / np.hypot(*along)
    c, s = np.cos(angle), np.sin(angle)
    tip = base + depth * np.array([c * away[0] - s * away[1], s * away[0] + c * away[1]])
    return np.vstack((base, tip, joints[1:]))


def in_passage(scene: Scene, initial: ArrayLike | None = None) -> bool:
    """Whether most links beyond link 0 have a wall beside them, within half the arm's reach.

    For each link after the first at ``initial`` (default ``R_0``): one of the
    two segments from its midpoint along its normals, each half the arm's
    reach long, meets an obstacle. A withdrawal is only tried for an arm in a
    passage: for an arm in the open the V would only move it elsewhere first.

    Examples
    --------
    >>> from pfik import passages
    >>> in_passage(passages.horn(8)), in_passage(passages.hairpin(8))
    (True, False)
    """
    import shapely

    if not len(scene.obstacles):
        return False
    chain = scene.chain
    q = scene.initial if initial is None else np.asarray(initial, dtype=float)
    walls = shapely.union_all([shapely.Polygon(o) for o in scene.obstacles])
    joints = chain.joint_positions(q)
    d = np.diff(joints, axis=0)[1:]
    mid = 0.5 * (joints[1:-1] + joints[2:])
    normal = np.stack((-d[:, 1], d[:, 0]), axis=1) / np.hypot(d[:, 0], d[:, 1])[:, None]
    rays = [shapely.LineString([m, m + side * 0.5 * chain.reach * v])
            for m, v in zip(mid, normal, strict=True) for side in (1.0, -1.0)]
    hits = np.asarray(shapely.intersects(walls, rays)).reshape(-1, 2).any(axis=1)
    return bool(hits.mean() >= 0.5) if len(hits) else False


def _angles(joints: FloatArray) -> FloatArray:
    """Relative joint angles of a chain through ``joints`` (radians, wrapped)."""
    d = np.diff(joints, axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    return wrap_angles(np.diff(heading, prepend=0.0))


def withdrawal(scene: Scene, checker: Any, *, motion_iterations: int = 2000,
               step: float | None = None) -> Withdrawal:
    """Draw the arm out of the passage it starts in (see the module notes).

    Parameters
    ----------
    scene : Scene
        The problem; ``scene.initial`` is the arm in the passage.
    checker : CollisionChecker
        For the poses (``in_collision``) and the motions (``motion_is_free``).
    motion_iterations : int
        Step limit of one swept-motion check.
    step : float, optional
        Growth of the V's depth between poses, scene units; default a
        quarter of the shortest link.

    Returns
    -------
    Withdrawal

    Examples
    --------
    >>> from pfik import passages
    >>> from pfik.collision import CollisionChecker
    >>> scene = passages.horn(6)
    >>> out = withdrawal(scene, CollisionChecker.from_scene(scene))
    >>> bool(np.array_equal(out.configurations[0], scene.initial))
    True
    >>> bool(scene.chain.end_effector(out.configurations[-1])[0] < -0.5)
    True
    """
    chain = scene.chain
    if not in_passage(scene):
        return Withdrawal(None, "could not withdraw the arm along its own body: it does not "
                          "start in a passage (no wall beside most of its links)")
    q0 = np.asarray(scene.initial, dtype=float)
    lengths = chain.lengths
    dh = float(lengths.min()) / 4 if step is None else float(step)
    depths = np.arange(dh, chain.reach + 2 * dh, dh)
    straight = chain.reach * (1 - 1e-9)
    why = "every V outside the mouth was blocked"
    for angle in ANGLES:
        def pose(h: float, angle: float = angle) -> tuple[FloatArray | None, bool]:
            curve = wedge_curve(chain, q0, h, angle)
            joints = chord_walk(curve, lengths)
            if joints is None:
                return None, False
            # Out when the whole arm lies on the V's first strand: straight.
            return _angles(joints), bool(np.hypot(*(joints[-1] - joints[0])) >= straight)

        path = _withdraw(q0, depths, pose, checker, motion_iterations)
        if path is None:
            continue
        if isinstance(path, str):
            why = path
            continue
        return Withdrawal(path, f"withdrew the arm from its passage along its own body in "
                          f"{len(path)} poses (a V {angle:+.2g} rad off the direction away "
                          "from the mouth)")
    return Withdrawal(None, f"could not withdraw the arm along its own body: {why}")


def _withdraw(q0: FloatArray, depths: FloatArray, pose: Any, checker: Any,
              motion_iterations: int, refine: int = 3) -> FloatArray | str | None:
    """The poses of one V, every motion certified free; None (blocked) or why not.

    Where the straight motion between the poses of two depths is blocked, the
    pose half-way in depth is put between them, up to ``refine`` times: the
    chord walk changes fast where a joint passes a corner of the curve.
    """
    poses, h_prev = [q0], 0.0
    for h in depths:
        q, out = pose(float(h))
        if q is None:
            continue
        q = poses[-1] + wrap_angles(q - poses[-1])
        pieces = _bridge(poses[-1], h_prev, q, float(h), pose, checker, motion_iterations,
                         refine)
        if pieces is None:
            return None
        poses += pieces
        h_prev = float(h)
        if out:
            return np.array(poses)
    return "the V outside the mouth is too short for the arm"


def _bridge(a: FloatArray, ha: float, b: FloatArray, hb: float, pose: Any, checker: Any,
            motion_iterations: int, refine: int) -> list[FloatArray] | None:
    """Poses after ``a`` up to ``b``, every motion free (None when blocked)."""
    if checker.in_collision(b):
        return None
    if checker.motion_is_free(a, b, max_iterations=motion_iterations).free:
        return [b]
    if refine == 0:
        return None
    hm = 0.5 * (ha + hb)
    m, _ = pose(hm)
    if m is None:
        return None
    m = a + wrap_angles(m - a)
    first = _bridge(a, ha, m, hm, pose, checker, motion_iterations, refine - 1)
    if first is None:
        return None
    second = _bridge(m, hm, b, hb, pose, checker, motion_iterations, refine - 1)
    return None if second is None else first + second
