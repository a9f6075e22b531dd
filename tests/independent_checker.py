"""An independent collision checker for the planner's tests.

Written for the tests with shapely only: it shares no code with
:mod:`pfik.collision` (python-fcl) and does not use
:func:`pfik.scene.link_geometries`, so a bug in either cannot hide itself.

* A pose is free when every link (a segment, or a flat-ended rectangle of the
  chain's thickness) stays inside the closed environment ``B`` and does not
  touch any obstacle (closed sets: contact counts as collision), and, when
  ``self_collision`` is on, no two non-adjacent links touch.
* A motion between two configurations is the straight line in joint space,
  ``theta_a + s (theta_b - theta_a)`` for ``s`` in ``[0, 1]``, exactly as the
  planner defines it. It is checked densely: consecutive checked
  configurations differ by at most ``step`` radians in every joint (0.0005 by
  default, as the planner issue asks).

Forward kinematics is written out again here (relative angles, cumulative
headings) rather than calling :class:`pfik.Chain`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon, box

DENSE_STEP = 0.0005  # radians between checked configurations of a motion


def joints(lengths, base, thetas):
    """Joint positions ``(N, n + 1, 2)`` of configurations ``(N, n)`` (own FK)."""
    thetas = np.atleast_2d(np.asarray(thetas, dtype=float))
    lengths = np.asarray(lengths, dtype=float)
    heading = np.cumsum(thetas, axis=1)
    steps = np.stack((np.cos(heading), np.sin(heading)), axis=-1) * lengths[None, :, None]
    pts = np.concatenate((np.zeros((len(thetas), 1, 2)), np.cumsum(steps, axis=1)), axis=1)
    return pts + np.asarray(base, dtype=float)


@dataclass
class Collision:
    """One colliding configuration found by the checker."""

    motion: int | None  # index i of the motion i -> i + 1, None for a pose check
    fraction: float  # where along the motion (0 for a pose)
    theta: np.ndarray
    what: str


class IndependentChecker:
    """Shapely re-check of poses and dense motions for one scene.

    Parameters
    ----------
    scene : pfik.Scene
        The scene (only its bounds, obstacles and chain are read).
    self_collision : bool
        Also require non-adjacent links not to touch.
    """

    def __init__(self, scene, self_collision: bool = True) -> None:
        self.lengths = np.array(scene.chain.lengths, dtype=float)
        self.base = np.array(scene.chain.base, dtype=float)
        self.thickness = float(scene.chain.thickness)
        self.n = len(self.lengths)
        self.env = box(*[float(v) for v in scene.bounds])
        self.obstacles = [Polygon(np.asarray(p, dtype=float)) for p in scene.obstacles]
        self.union = shapely.union_all(self.obstacles) if self.obstacles else None
        if self.union is not None:
            shapely.prepare(self.union)
        shapely.prepare(self.env)
        self.self_collision = self_collision

    # -- poses ---------------------------------------------------------------
    def _links(self, thetas):
        pts = joints(self.lengths, self.base, thetas)  # (N, n+1, 2)
        segs = np.stack((pts[:, :-1], pts[:, 1:]), axis=2)  # (N, n, 2, 2)
        lines = shapely.linestrings(segs.reshape(-1, 2, 2))
        if self.thickness > 0:
            lines = shapely.buffer(lines, self.thickness / 2, cap_style="flat")
        return lines.reshape(len(pts), self.n)

    def free(self, thetas) -> np.ndarray:
        """Whether each configuration of ``(N, n)`` is free, ``(N,)`` bool."""
        thetas = np.atleast_2d(np.asarray(thetas, dtype=float))
        links = self._links(thetas)
        flat = links.ravel()
        bad = ~shapely.covers(self.env, flat)
        if self.union is not None:
            bad |= shapely.intersects(self.union, flat)
        bad = bad.reshape(links.shape).any(axis=1)
        if self.self_collision and self.n > 2:
            for i in range(self.n):
                for j in range(i + 2, self.n):
                    bad |= shapely.intersects(links[:, i], links[:, j])
        return ~bad

    def why(self, theta) -> str:
        """A short description of what a configuration touches."""
        links = self._links(theta)[0]
        for i, ln in enumerate(links):
            if not self.env.covers(ln):
                return f"link {i} leaves B"
            for k, ob in enumerate(self.obstacles):
                if ob.intersects(ln):
                    return f"link {i} touches obstacle {k}"
        for i in range(self.n):
            for j in range(i + 2, self.n):
                if links[i].intersects(links[j]):
                    return f"link {i} touches link {j}"
        return "free"

    # -- motions -------------------------------------------------------------
    @staticmethod
    def dense(theta_a, theta_b, step: float = DENSE_STEP) -> tuple[np.ndarray, np.ndarray]:
        """Fractions and configurations sampled along a->b, every joint moving <= step."""
        a = np.asarray(theta_a, dtype=float)
        b = np.asarray(theta_b, dtype=float)
        k = max(1, int(np.ceil(np.max(np.abs(b - a)) / step)))
        s = np.linspace(0.0, 1.0, k + 1)
        return s, a + s[:, None] * (b - a)

    def check_path(self, configurations, step: float = DENSE_STEP,
                   chunk: int = 20000) -> list[Collision]:
        """Every pose and every motion between consecutive poses; the collisions found."""
        q = np.atleast_2d(np.asarray(configurations, dtype=float))
        found: list[Collision] = []
        ok = self.free(q)
        for i in np.flatnonzero(~ok):
            found.append(Collision(None, 0.0, q[i], self.why(q[i])))
        for i in range(len(q) - 1):
            s, samples = self.dense(q[i], q[i + 1], step)
            for lo in range(0, len(samples), chunk):
                part = self.free(samples[lo:lo + chunk])
                if not part.all():
                    j = lo + int(np.flatnonzero(~part)[0])
                    found.append(Collision(i, float(s[j]), samples[j], self.why(samples[j])))
                    break
        return found

    def samples_checked(self, configurations, step: float = DENSE_STEP) -> int:
        """How many configurations :meth:`check_path` examines (for reports)."""
        q = np.atleast_2d(np.asarray(configurations, dtype=float))
        steps = np.abs(np.diff(q, axis=0)).max(axis=1) if len(q) > 1 else np.zeros(0)
        return int(len(q) + np.maximum(1, np.ceil(steps / step)).sum() + len(steps))
