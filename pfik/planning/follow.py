"""Following an end-effector path (the inner loop of section 6): one filter stage per target.

:func:`follow` makes the arm follow a sequence of end-effector targets, each
stage starting from the previous pose, every motion between consecutive poses
certified free by the swept-motion test; :func:`make_filters` builds the
particle filters it uses, the one place the planner creates them.

Units: scene units for lengths, radians for angles, seconds for times.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pfik._random import RNGLike, as_generator
from pfik.chain import Chain, wrap_angles
from pfik.planning.parameters import CLEARANCE_LEVELS, PlanParameters
from pfik.planning.result import StageRecord, Stuck, Trajectory, timer
from pfik.scene import Goal, Scene

__all__ = ["StageFilter", "clearance_levels", "follow", "make_filters"]

FloatArray = NDArray[np.float64]

#: The timings a stage adds itself (the rest of :func:`follow` is ``"follow"``).
_INNER = ("ik", "motion", "repair")

#: Called with every filter run of a stage (see :class:`StageRecord`).
Observer = Callable[[StageRecord], None]


@dataclass(frozen=True, eq=False)
class StageFilter:
    """A particle filter of the planner and the clearance its feasibility test keeps.

    Attributes
    ----------
    filter : ParticleFilterIK
        The filter (its ``particles`` and ``weights`` hold its last cloud).
    clearance : float
        Scene units; 0 for the filter that only avoids contact.
    """

    filter: Any
    clearance: float = 0.0

    def solve(self, target: FloatArray, **kwargs: Any) -> Any:
        """``filter.solve(target, **kwargs)``."""
        return self.filter.solve(target, **kwargs)


def clearance_levels(clearance: float) -> list[float]:
    """The clearances of a stage's cautious filters, in turn (none when ``clearance`` is 0)."""
    return [clearance * f for f in CLEARANCE_LEVELS] if clearance > 0 else []


def make_filters(scene: Scene, checker: Any, parameters: PlanParameters) -> list[StageFilter]:
    """The particle filters of every stage, in the order a stage tries them.

    One per level of :func:`clearance_levels` (its feasibility test a
    :class:`pfik.collision.clearance.ClearanceChecker`), then one with the exact
    ``checker``. ``parameters.method`` chooses the filter, a preset of
    :mod:`pfik.ik.presets`: ``"pfik"`` (pfik's guided filter) or ``"paper"``
    (the paper's filter: random walk of fixed width, proximity weights times
    ``fac()``, filterpy's resampling at half the sample size, mutation).

    Examples
    --------
    >>> import pfik
    >>> from pfik.collision import CollisionChecker
    >>> scene = pfik.load_scene("gap")
    >>> params = PlanParameters().resolve(scene.chain)
    >>> [f.clearance for f in make_filters(scene, CollisionChecker.from_scene(scene), params)]
    [0.24, 0.096, 0.0288, 0.0]
    """
    from pfik.collision.clearance import ClearanceChecker
    from pfik.ik import ParticleFilterIK

    levels = clearance_levels(parameters.clearance)
    tests = [ClearanceChecker(scene, c, checker) for c in levels] + [checker]
    return [StageFilter(ParticleFilterIK.from_preset(parameters.method, scene.chain, checker=test,
                                                     n_particles=parameters.particles,
                                                     sigma=parameters.sigma), c)
            for test, c in zip(tests, [*levels, 0.0], strict=True)]


@dataclass(eq=False)
class _Stages:
    """One filter stage after another, each joined to the last pose by a free motion."""

    chain: Chain
    solvers: list[Any]
    checker: Any
    params: PlanParameters
    gen: np.random.Generator
    timings: dict[str, float]
    observer: Observer | None
    index: int
    deadline: float | None = None  # perf_counter time: the plan's time_limit
    level: int = 0  # the filter that last reached its target
    iterations: int = 0
    repairs: int = 0
    stage: int = 0  # the target being worked on, for the records
    start_checked: bool = False  # a motion check has passed R_0 (see motion())

    def _run(self, i: int, target: FloatArray, start: FloatArray, limit: int,
             clock: str) -> Any:
        # Only a plan with a time limit passes a deadline, so any solver with
        # solve(target, initial=, tolerance=, max_iterations=, rng=) still works.
        late = {} if self.deadline is None else {"deadline": self.deadline}
        with timer(self.timings, clock):
            res = self.solvers[i].solve(target, initial=start, tolerance=self.params.tolerance,
                                        max_iterations=limit, rng=self.gen, **late)
        self.iterations += int(res.iterations)
        return res

    def solve(self, target: FloatArray, start: FloatArray, limit: int,
              repair: int = 0) -> FloatArray:
        """IK(Theta, nod, S): a free pose near ``start`` with the end-effector at ``target``.

        NaN when no acceptable pose was found (none free, or every one more than
        ``max_step`` radians from ``start`` in some joint: the filter regenerates
        its cloud when it is stuck, and such a jump is not a step along a path).
        """
        best, best_error, taken = np.full(start.shape, np.nan), np.inf, -1
        runs: list[tuple[int, Any]] = []
        # Start one level more cautious than the last stage managed: levels that
        # failed a stage ago usually fail again, and the arm may regain room.
        first = max(0, self.level - 1)
        for i in range(first, len(self.solvers)):
            res = self._run(i, target, start, limit, "repair" if repair else "ik")
            if self.observer is not None:
                runs.append((i, res))
            theta = np.asarray(res.configuration, dtype=float)
            if not np.all(np.isfinite(theta)):
                continue
            if np.max(np.abs(self.same_branch(start, theta) - start)) > self.params.max_step:
                continue
            if res.error < best_error:
                best, best_error, taken = theta, float(res.error), i
            if res.success:
                self.level = i
                break  # the most cautious solver that gets there
        else:
            self.level = len(self.solvers) - 1
        for i, res in runs:
            self._record(i, res, target, start, i == taken, repair)
        return best

    def _record(self, i: int, res: Any, target: FloatArray, start: FloatArray,
                taken: bool, repair: int) -> None:
        solver = self.solvers[i]
        assert self.observer is not None
        self.observer(StageRecord(
            trajectory=0, index=self.index, attempt=0, target_index=self.stage,
            target=np.array(target, dtype=float), start=np.array(start, dtype=float),
            solver=i, clearance=solver.clearance if isinstance(solver, StageFilter) else 0.0,
            particles=np.array(res.particles, dtype=float),
            weights=np.array(res.weights, dtype=float),
            configuration=np.array(res.configuration, dtype=float), error=float(res.error),
            success=bool(res.success), taken=taken, repair=repair))

    def same_branch(self, a: FloatArray, b: FloatArray) -> FloatArray:
        """``b`` written so that the straight motion from ``a`` is the one meant.

        The filter wraps its angles. Without joint limits each joint then turns
        the short way round; with limits both ends are taken in the branch where
        the limits interval is one piece, so the motion stays within the limits.
        """
        if self.chain.limits is None:
            return a + wrap_angles(b - a)
        return wrap_angles(b) + (a - wrap_angles(a))

    def motion(self, a: FloatArray, b: FloatArray, clock: str = "motion") -> Any:
        # Every motion starts at R_0 or on a pose a motion check certified, so
        # once one check has passed R_0 the starts need no check of their own.
        with timer(self.timings, clock):
            check = self.checker.motion_is_free(
                a, b, max_iterations=self.params.motion_iterations,
                start_free=self.start_checked)
        self.start_checked = getattr(check, "reason", "") != "start_in_collision"
        return check

    def advance(self, start: FloatArray, target: FloatArray, limit: int) -> list[FloatArray]:
        """The new poses of one stage towards ``target`` (none when the arm cannot move).

        Every motion, from ``start`` through the poses returned, is free. The
        checks and solves after a blocked motion are timed as ``"repair"``.
        """
        poses: list[FloatArray] = []
        a = start
        b = self.solve(target, a, limit)
        for attempt in range(self.params.repair_attempts + 1):
            if np.all(np.isfinite(b)):
                b = self.same_branch(a, b)
                if np.array_equal(a, b):
                    return poses
                check = self.motion(a, b, "repair" if attempt else "motion")
                if check.free:
                    poses.append(b)
                    return poses
                self.repairs += 1
                # Keep half of the part certified free (so the new pose has room
                # around it), then solve the stage again from there.
                s = float(check.fraction)
                if s > 1e-6:
                    p = a + 0.5 * s * (b - a)
                    if self.motion(a, p, "repair").free:
                        poses.append(p)
                        a = p
            if attempt < self.params.repair_attempts:
                b = self.solve(target, a, self.params.iterations, repair=attempt + 1)
        return poses


def follow(
    chain: Chain,
    targets: ArrayLike,
    initial: ArrayLike,
    goal: Goal,
    ik: Any,
    checker: Any,
    parameters: PlanParameters | None = None,
    rng: RNGLike = None,
    *,
    index: int = 0,
    timings: dict[str, float] | None = None,
    observer: Observer | None = None,
    deadline: float | None = None,
) -> Trajectory:
    """Make the arm follow a sequence of end-effector targets (the inner loop of section 6).

    From ``initial``, one filter stage per target, each starting from the
    previous pose: at most ``parameters.iterations`` iterations, or
    ``parameters.final_iterations`` for the last target, ending early within
    ``parameters.tolerance``. Each new pose is joined to the previous one by a
    motion checked with ``checker.motion_is_free``; a blocked motion is
    repaired (its free part kept, the stage solved again) and never returned.
    The attempt is given up when the arm stays more than ``lag * spacing``
    behind its targets for ``patience`` stages.

    Parameters
    ----------
    chain : Chain
        The arm.
    targets : (m, 2) array_like
        End-effector targets in order, scene units; the last should lie in ``G``.
    initial : (n,) array_like
        Starting pose ``R_0``, radians; must be free.
    goal : Goal
        The goal region, for ``mark`` and the distances reported.
    ik : StageFilter, ParticleFilterIK or a sequence of them
        The solver (anything with ``solve(target, initial=, tolerance=,
        max_iterations=, rng=)`` returning an IK result with ``configuration``,
        ``error``, ``iterations`` and ``success``). Several solvers are tried in
        order at every stage until one reaches the target (the planner puts
        filters that keep a clearance from the obstacles first); otherwise the
        closest acceptable pose any of them found is taken.
    checker : CollisionChecker
        Anything with ``motion_is_free(theta_a, theta_b, max_iterations=,
        start_free=)`` (``start_free``: ``theta_a`` is known to be free).
    parameters : PlanParameters, optional
        Stage limits, tolerances and repairs; default ``PlanParameters()``.
    rng : int, numpy.random.Generator or None
        Randomness for the filter.
    index : int
        The path's rank, recorded in the result.
    timings : dict, optional
        Seconds are added to its ``"ik"``, ``"motion"``, ``"repair"`` (the
        checks and solves after a blocked motion) and ``"follow"`` (the rest)
        entries.
    observer : callable, optional
        Called with a :class:`StageRecord` after every filter run (its
        ``trajectory`` and ``attempt`` are left 0 for the caller to set).
    deadline : float, optional
        A :func:`time.perf_counter` time after which no further stage starts
        (the plan's ``time_limit``); the trajectory then ends where the arm is.

    Returns
    -------
    Trajectory
        With ``graph_path`` and ``optimal_path`` left ``None``.

    Examples
    --------
    >>> import pfik
    >>> from pfik.collision import CollisionChecker
    >>> from pfik.ik import ParticleFilterIK
    >>> scene = pfik.load_scene("gap")
    >>> checker = CollisionChecker.from_scene(scene)
    >>> ik = ParticleFilterIK(scene.chain, checker=checker)
    >>> line = np.linspace((2.4, 0.0), (2.0, 0.5), 6)[1:]
    >>> traj = follow(scene.chain, line, scene.initial, scene.goal, ik, checker, rng=0)
    >>> bool(np.hypot(*(scene.chain.end_effector(traj.configurations[-1]) - (2.0, 0.5))) < 1e-3)
    True
    """
    t0 = time.perf_counter()
    timings = timings if timings is not None else {}
    inner = sum(timings.get(k, 0.0) for k in _INNER)
    params = (parameters or PlanParameters()).resolve(chain)
    gen = as_generator(rng)
    pts = np.asarray(targets, dtype=float).reshape(-1, 2)
    theta0 = chain.check_configuration(initial, "initial").astype(float)
    solvers = list(ik) if isinstance(ik, (list, tuple)) else [ik]
    stages = _Stages(chain, solvers, checker, params, gen, timings, observer, index, deadline)
    poses = [theta0]
    aims = [-1]
    errors = np.full(len(pts), np.inf)
    stage_pose = np.zeros(len(pts), dtype=np.int64)
    behind = 0
    for k, target in enumerate(pts):
        if deadline is not None and time.perf_counter() > deadline:
            break
        limit = params.final_iterations if k == len(pts) - 1 else params.iterations
        stages.stage = k
        new = stages.advance(poses[-1], target, limit)
        poses += new
        aims += [k] * len(new)
        stage_pose[k:] = len(poses) - 1
        errors[k] = float(np.hypot(*(chain.end_effector(poses[-1]) - target)))
        # An arm well behind its targets for several stages is stuck: give up
        # this attempt rather than spend the remaining stages.
        behind = behind + 1 if errors[k] > params.lag * params.spacing else 0
        if params.patience and behind >= params.patience:
            break
    q = np.array(poses)
    ee = chain.end_effector(q)
    dist = np.array([goal.distance(p) for p in ee])
    marked = bool(dist[-1] <= params.epsilon)
    stuck = None
    if not marked and len(pts):
        # The first stage after which the arm never again got near its target.
        stage = int(np.flatnonzero(np.isfinite(errors))[-1])
        while stage > 0 and errors[stage - 1] > params.spacing:
            stage -= 1
        pose = int(stage_pose[stage])
        stuck = Stuck(stage=stage, target=pts[stage].copy(), end_effector=ee[pose].copy(),
                      pose=pose, distance_to_goal=float(dist[pose]))
    traj = Trajectory(
        index=index, graph_path=None, optimal_path=None, targets=pts, configurations=q,
        aims=np.array(aims, dtype=np.int64), stage_errors=errors, marked=marked,
        final_distance=float(dist[-1]), best_distance=float(dist.min()), stuck=stuck,
        iterations=stages.iterations, repairs=stages.repairs,
    )
    # What the stages did not time themselves: the bookkeeping of following.
    spent = sum(timings.get(k, 0.0) for k in _INNER) - inner
    timings["follow"] = timings.get("follow", 0.0) + time.perf_counter() - t0 - spent
    return traj

