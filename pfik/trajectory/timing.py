r"""Time-stamped trajectories along a planned path, within joint velocity and acceleration limits.

A plan is a sequence of poses joined by straight joint-space motions, each
certified free by the swept-motion test (:meth:`pfik.CollisionChecker.motion_is_free`).
This module only decides *when* the arm is where: every sample it returns lies
on that certified path, so the collision-free guarantee carries over unchanged.

Why the arm stops at every pose
-------------------------------
Consecutive motions meet at corners: the direction of the joint velocity turns
there by a finite angle. Passing a corner at non-zero speed needs an infinite
acceleration, and rounding it off (a spline or a blend through the poses)
leaves the certified path. So each motion is timed rest to rest, as a
one-dimensional motion of its path parameter ``s`` from 0 to 1 with
``q(s) = a + s (b - a)``: the limits of joint ``j`` become
``vmax[j] / |b_j - a_j|`` and so on for ``s``, and the whole arm moves along
the straight line. To stop less often, :func:`~pfik.trajectory.path.shortcut` first replaces runs of
poses by single straight motions, each re-certified with the swept-motion test
(it changes the path, so it must be checked again).

Every pose of the path is also a sample (column ``waypoint`` of the export), so
consecutive samples always lie on one certified motion: a player that
interpolates linearly between samples stays on the path. Samples are computed as
``a + s (b - a)`` with ``0 <= s <= 1``, the checker's own formula (rounding
error about 1e-16 radians); the path's poses are copied exactly.

Profiles
--------
``"time_optimal"``: the fastest rest-to-rest motion of ``s`` within the
velocity, acceleration and (optional) jerk limits, computed by Ruckig
(Berscheid & Kröger, "Jerk-limited real-time trajectory generation with
arbitrary target states", RSS 2021). Without ``jmax`` it is the
trapezoidal (bang-coast-bang) profile.

``"minimum_jerk"``: :math:`s(\tau) = 10\tau^3 - 15\tau^4 + 6\tau^5`, the profile
that minimises the integral of squared jerk between rest states (Flash &
Hogan, "The coordination of arm movements: an experimentally confirmed
mathematical model", J. Neurosci. 5(7), 1985), which matches the bell-shaped
speed of human reaching. Its peak speed is :math:`15/8` of the mean, its peak
acceleration :math:`10/\sqrt{3}` and peak jerk :math:`60` times :math:`|b - a| / T^k`; each
motion's duration ``T`` is the shortest that keeps every joint within the limits.

Why Ruckig rather than TOPP-RA
------------------------------
Both are MIT-licensed, on PyPI with wheels and maintained (Ruckig 0.19, 2026;
toppra 0.6, 2026). toppra (Pham & Pham, 2018) parameterises one smooth
geometric path; through the poses it builds a cubic spline, which leaves the
certified piecewise-linear path (by 0.013 radians on the benchmark's 100-pose
path, ``benchmarks/results/timing.md``), so its motion would have to be
certified again, and it took 39-55 ms (two runs on a loaded machine); timing
each straight motion separately with toppra took 6-8 ms per motion (0.55-0.78 s
for the path). Ruckig solves the rest-to-rest motion of ``s`` in closed form in
microseconds (the whole 100-pose path, sampled at 60 Hz, in 10-21 ms), adds
jerk limits, and has no dependencies. Its community version does not pass
through intermediate waypoints without stopping, which this module would not
do anyway (see above). Ruckig is the optional dependency ``pfik[timing]``; the
minimum-jerk profile needs nothing extra.

Units: seconds, radians, radians per second (``vmax``), per second squared
(``amax``), per second cubed (``jmax``); positions in scene units.

Examples
--------
>>> import numpy as np
>>> from pfik import Chain
>>> arm = Chain([1.0, 0.5])
>>> traj = time_parameterise(arm, [[0.0, 0.0], [1.0, 0.5]], vmax=1.0, amax=2.0,
...                          profile="minimum_jerk", rate=10)
>>> round(traj.duration, 4)  # 15/8 rad / (1 rad/s): limited by the velocity
1.875
>>> traj.q[-1].tolist()
[1.0, 0.5]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pfik.chain import Chain
from pfik.planning import PlanError
from pfik.trajectory.path import limit_violation, shortcut

__all__ = [
    "DEFAULT_AMAX",
    "DEFAULT_VMAX",
    "PROFILES",
    "TimedTrajectory",
    "check_timing",
    "time_parameterise",
    "timed_plan",
]

FloatArray = NDArray[np.float64]

PROFILES = ("time_optimal", "minimum_jerk")

#: Defaults of :meth:`pfik.PlanResult.timed` and ``pfik plan --timed``: a calm
#: exercise pace, radians per second and per second squared (not a clinical value).
DEFAULT_VMAX = 1.0
DEFAULT_AMAX = 2.0

# Peaks of the minimum-jerk profile of a unit move in unit time (Flash & Hogan 1985).
_MJ_PEAK_VELOCITY = 15.0 / 8.0
_MJ_PEAK_ACCELERATION = 10.0 / math.sqrt(3.0)
_MJ_PEAK_JERK = 60.0


@dataclass(frozen=True, eq=False)
class TimedTrajectory:
    """A time-stamped motion of a chain along a certified path.

    Attributes
    ----------
    times : (m,) ndarray
        Sample times in seconds, from 0, increasing.
    q, qd, qdd : (m, n) ndarray
        Joint angles (radians), velocities (rad/s) and accelerations (rad/s^2).
    joints : (m, n + 1, 2) ndarray
        Joint positions from the base to the end-effector, scene units.
    ee_velocity : (m, 2) ndarray
        End-effector velocity, scene units per second.
    waypoint : (m,) int ndarray
        Index into :attr:`path` of the pose at that sample, or -1 between poses.
    path : (k, n) ndarray
        The poses of the path followed, radians (consecutive motions are straight).
    profile : str
        One of :data:`PROFILES`.
    rate : float
        Samples per second of the regular grid (poses of the path are added to it).
    vmax, amax : (n,) ndarray
        The limits used, per joint.
    jmax : (n,) ndarray or None
        The jerk limit, when one was used.
    """

    times: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    joints: FloatArray
    ee_velocity: FloatArray
    waypoint: NDArray[np.int64]
    path: FloatArray
    profile: str
    rate: float
    vmax: FloatArray
    amax: FloatArray
    jmax: FloatArray | None = None

    @property
    def duration(self) -> float:
        """Seconds from the first sample to the last."""
        return float(self.times[-1])

    @property
    def n_samples(self) -> int:
        return len(self.times)

    @property
    def end_effector(self) -> FloatArray:
        """End-effector positions ``(m, 2)``, scene units (the last joint position)."""
        return self.joints[:, -1]

    def path_times(self) -> FloatArray:
        """When the arm is at each pose of :attr:`path`, seconds."""
        return self.times[self.waypoint >= 0]

    def within_motion_limits(self, rtol: float = 1e-9) -> bool:
        """Whether every sample's joint velocity and acceleration is within :attr:`vmax` and :attr:`amax`."""
        return bool(np.all(np.abs(self.qd) <= self.vmax * (1 + rtol))
                    and np.all(np.abs(self.qdd) <= self.amax * (1 + rtol)))

    def __repr__(self) -> str:
        return (f"TimedTrajectory(profile={self.profile!r}, duration={self.duration:.3f} s, "
                f"samples={self.n_samples}, poses={len(self.path)})")


# -- validation -------------------------------------------------------------------
def _per_joint(name: str, value: Any, n: int, unit: str) -> FloatArray:
    want = f"a finite value > 0 ({unit}) for every joint"
    if isinstance(value, bool):
        raise PlanError(name, f"expected {want}, got {value!r}")
    try:
        arr = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
    except (TypeError, ValueError):
        raise PlanError(name, f"expected {want}, got {value!r}") from None
    if not np.all(np.isfinite(arr) & (arr > 0)):
        raise PlanError(name, f"expected {want}, got {value!r}")
    return arr


def _rate(rate: Any) -> float:
    if isinstance(rate, bool) or not isinstance(rate, (int, float, np.integer, np.floating)) \
            or not (math.isfinite(rate) and rate > 0):
        raise PlanError("rate", f"expected a finite number of samples per second > 0, got {rate!r}")
    return float(rate)


def check_timing(n: int, vmax: Any, amax: Any, jmax: Any = None, rate: Any = 60.0,
                 profile: Any = "time_optimal") -> tuple[FloatArray, FloatArray, FloatArray | None, float]:
    """Validated timing options for ``n`` joints: ``(vmax, amax, jmax, rate)``, limits per joint.

    Raises
    ------
    PlanError
        Naming ``vmax``, ``amax``, ``jmax``, ``rate`` or ``profile``, with the
        value and what was expected.

    Examples
    --------
    >>> check_timing(2, vmax=1.0, amax=[2.0, 3.0])[1].tolist()
    [2.0, 3.0]
    >>> try:
    ...     check_timing(2, vmax=0.0, amax=1.0)
    ... except ValueError as err:
    ...     print(err)
    vmax: expected a finite value > 0 (radians per second) for every joint, got 0.0
    """
    v = _per_joint("vmax", vmax, n, "radians per second")
    a = _per_joint("amax", amax, n, "radians per second squared")
    j = None if jmax is None else _per_joint("jmax", jmax, n, "radians per second cubed")
    if profile not in PROFILES:
        raise PlanError("profile", f"expected one of {PROFILES}, got {profile!r}")
    return v, a, j, _rate(rate)


# -- profiles of the path parameter ------------------------------------------------
def _ruckig() -> Any:
    from pfik.extras import require

    return require("ruckig", "timing", "the time-optimal profile")


class _RuckigMotion:
    """Rest-to-rest motion of ``p`` from 0 to ``D`` within limits ``v, a, j`` (Ruckig); ``s = p / D``."""

    def __init__(self, D: float, v: float, a: float, j: float) -> None:
        rk = _ruckig()
        inp = rk.InputParameter(1)
        inp.current_position, inp.current_velocity, inp.current_acceleration = [0.0], [0.0], [0.0]
        inp.target_position, inp.target_velocity, inp.target_acceleration = [D], [0.0], [0.0]
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
        self._trajectory = rk.Trajectory(1)
        status = rk.Ruckig(1).calculate(inp, self._trajectory)
        if status != rk.Result.Working:
            raise RuntimeError(f"ruckig could not time a motion of {D} rad (limits {v}, {a}, {j}): "
                               f"{status}")
        self.distance = D
        self.duration = float(self._trajectory.duration)

    def __call__(self, tau: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        out = np.array([[v[0] for v in self._trajectory.at_time(float(t))] for t in tau])
        out /= self.distance
        return out[:, 0], out[:, 1], out[:, 2]


class _MinimumJerkMotion:
    r""":math:`s = 10 u^3 - 15 u^4 + 6 u^5`, :math:`u = t / T`, with :math:`T` the shortest within limits."""

    def __init__(self, D: float, v: float, a: float, j: float) -> None:
        self.duration = max(_MJ_PEAK_VELOCITY * D / v, math.sqrt(_MJ_PEAK_ACCELERATION * D / a),
                            (_MJ_PEAK_JERK * D / j) ** (1.0 / 3.0))

    def __call__(self, tau: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        T = self.duration
        u = np.clip(tau / T, 0.0, 1.0)
        s = u**3 * (10 - 15 * u + 6 * u**2)
        sd = 30 * u**2 * (1 - u) ** 2 / T
        sdd = 60 * u * (1 - u) * (1 - 2 * u) / T**2
        return s, sd, sdd


_MOTIONS = {"time_optimal": _RuckigMotion, "minimum_jerk": _MinimumJerkMotion}


# -- the trajectory -------------------------------------------------------------------
def time_parameterise(
    chain: Chain,
    path: ArrayLike,
    *,
    vmax: ArrayLike,
    amax: ArrayLike,
    jmax: ArrayLike | None = None,
    rate: float = 60.0,
    profile: str = "time_optimal",
) -> TimedTrajectory:
    """Time a path of poses, rest to rest at every pose, within the joint limits.

    Parameters
    ----------
    chain : Chain
        The arm; its joint limits must hold along the path.
    path : (k, n) array_like
        Poses in radians, consecutive ones joined by straight joint-space
        motions (a plan's ``configurations``). Repeated poses are skipped.
    vmax, amax : float or (n,) array_like
        Largest joint speed (rad/s) and acceleration (rad/s^2), finite and > 0.
    jmax : float or (n,) array_like, optional
        Largest joint jerk (rad/s^3); ``None``: not limited.
    rate : float
        Samples per second (> 0) of the regular grid; every pose of the path
        is added as a sample as well.
    profile : {"time_optimal", "minimum_jerk"}
        See the module docstring.

    Returns
    -------
    TimedTrajectory

    Raises
    ------
    PlanError
        Naming ``vmax``, ``amax``, ``jmax``, ``rate``, ``profile`` or
        ``configurations`` (a pose or motion outside ``chain.limits``).
    ImportError
        For ``"time_optimal"`` without ruckig installed (one line saying how).

    Examples
    --------
    >>> arm = Chain([1.0, 1.0])
    >>> traj = time_parameterise(arm, [[0, 0], [1, 0], [1, 1]], vmax=1.0, amax=1.0, rate=20)
    >>> round(traj.duration, 6)  # two triangular profiles of 2 s each
    4.0
    >>> traj.waypoint[traj.waypoint >= 0].tolist()
    [0, 1, 2]
    """
    if not isinstance(chain, Chain):
        raise PlanError("chain", f"expected a pfik.Chain, got {type(chain).__name__}")
    n = chain.n_links
    v, a, j, rate = check_timing(n, vmax, amax, jmax, rate, profile)
    q = np.atleast_2d(chain.check_configuration(path, "configurations")).astype(float)
    if q.ndim != 2:
        raise PlanError("configurations", f"expected a path of shape (k, {n}), got {q.shape}")
    why = limit_violation(chain, q)
    if why is not None:
        raise PlanError("configurations", why)

    keep = np.concatenate(([True], np.any(q[1:] != q[:-1], axis=1)))
    poses = q[keep]
    deltas = np.diff(poses, axis=0)  # (K, n)
    motions = []
    # Each motion in units of its largest joint change D: the limits of p = s D are those of the
    # joint that binds, never larger than that joint's own (no overflow for tiny steps).
    with np.errstate(divide="ignore", over="ignore"):
        for d in np.abs(deltas):
            moving = d > 0
            D = float(d.max())
            scale = D / d[moving]
            motions.append(_MOTIONS[profile](
                D, float(np.min(v[moving] * scale)), float(np.min(a[moving] * scale)),
                math.inf if j is None else float(np.min(j[moving] * scale))))
    starts = np.concatenate(([0.0], np.cumsum([m.duration for m in motions])))
    total = float(starts[-1])

    grid = np.arange(0.0, total, 1.0 / rate)
    # Grid points within a microsecond of a pose's time are replaced by it.
    after = np.clip(np.searchsorted(starts, grid), 0, len(starts) - 1)
    before = np.clip(after - 1, 0, len(starts) - 1)
    near = np.minimum(np.abs(grid - starts[after]), np.abs(grid - starts[before])) < 1e-6
    times = np.concatenate((grid[~near], starts))
    is_pose = np.concatenate((np.zeros(int((~near).sum()), dtype=bool), np.ones(len(starts), dtype=bool)))
    order = np.argsort(times, kind="stable")
    times, is_pose = times[order], is_pose[order]

    m = len(times)
    out_q = np.empty((m, n))
    out_qd = np.zeros((m, n))
    out_qdd = np.zeros((m, n))
    seg = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, max(len(motions) - 1, 0))
    for k, motion in enumerate(motions):
        rows = np.flatnonzero((seg == k) & ~is_pose)
        if len(rows):
            s, sd, sdd = motion(times[rows] - starts[k])
            s = np.clip(s, 0.0, 1.0)
            out_q[rows] = poses[k] + s[:, None] * deltas[k]
            out_qd[rows] = sd[:, None] * deltas[k]
            out_qdd[rows] = sdd[:, None] * deltas[k]
        # At rest at each pose; the acceleration is the one the next motion starts with.
        start_row = np.flatnonzero(is_pose & (seg == k))[0]
        out_qdd[start_row] = motion(np.zeros(1))[2][0] * deltas[k]
    out_q[is_pose] = poses
    out_qd += 0.0  # no negative zeros (0 * a negative step) in the exports
    out_qdd += 0.0
    waypoint = np.full(m, -1, dtype=np.int64)
    waypoint[is_pose] = np.arange(len(poses))
    joints = chain.joint_positions(out_q)
    ee_velocity = np.einsum("mij,mj->mi", chain.jacobian(out_q), out_qd)
    return TimedTrajectory(times=times, q=out_q, qd=out_qd, qdd=out_qdd, joints=joints,
                           ee_velocity=ee_velocity, waypoint=waypoint, path=poses, profile=profile,
                           rate=rate, vmax=v, amax=a, jmax=j)


def timed_plan(
    result: Any,
    rate: float = 60.0,
    vmax: ArrayLike | None = None,
    amax: ArrayLike | None = None,
    *,
    jmax: ArrayLike | None = None,
    profile: str = "time_optimal",
    shorten: bool = True,
    checker: Any = None,
) -> TimedTrajectory:
    """The timed trajectory of a plan's returned motion (what :meth:`pfik.PlanResult.timed` does).

    With ``shorten`` the poses are first merged by :func:`~pfik.trajectory.path.shortcut` (fewer
    stops), re-certified with ``checker`` (the scene's, built when not given).
    ``vmax`` and ``amax`` default (``None``) to :data:`DEFAULT_VMAX` and
    :data:`DEFAULT_AMAX`. Other parameters as for :func:`time_parameterise`.

    Examples
    --------
    >>> import pfik
    >>> result = pfik.plan(pfik.load_scene("reach_window"), rng=0)
    >>> traj = timed_plan(result, profile="minimum_jerk")
    >>> len(traj.path) < result.n_poses
    True
    """
    scene = result.scene
    vmax = DEFAULT_VMAX if vmax is None else vmax
    amax = DEFAULT_AMAX if amax is None else amax
    check_timing(scene.chain.n_links, vmax, amax, jmax, rate, profile)  # fail before the shortcut
    path = result.configurations
    if shorten and len(path) > 2:
        if checker is None:
            from pfik.collision import CollisionChecker

            checker = CollisionChecker.from_scene(scene)
        path = shortcut(checker, path)
    return time_parameterise(scene.chain, path, vmax=vmax, amax=amax, jmax=jmax, rate=rate,
                             profile=profile)
