"""The planner of section 6: the end-effector path of section 5, followed by particle-filter IK.

The algorithm of the paper, for a scene ``{B, S, G, R_0}``::

    T  = Trap(S)                      # trapezoidal map of the free space
    TM = Traj(T)                      # roadmap; candidate paths, shortest first
    for t in TM:
        t_opt = Opt(t, T)             # optimal path in the corridor of t
        Theta = R_0; add(D, Theta, t)
        for nod in partition(t_opt):  # intermediate targets, the last one in G
            Theta = IK(Theta, nod, S); add(D, Theta, t)
        mark(t, |ee(Theta) - G| < epsilon)

:func:`plan` is that loop over two public parts: :func:`pfik.planning.prepare`
(``Trap``, ``Traj``, ``Opt`` and ``partition`` of every candidate path, see
:mod:`pfik.planning.prepare`) and :func:`pfik.planning.follow` (the inner
loop: the arm following one end-effector path, see
:mod:`pfik.planning.follow`). Each is usable alone.

As in the three steps of section 7, every intermediate target gets one filter
stage of at most ``iterations`` iterations, starting from the previous pose
and ending early once the end-effector is within ``tolerance``; the last
target (the centre of ``G``) gets up to ``final_iterations`` (50 in the
paper). A trajectory is *marked* when its last end-effector position is within
``epsilon`` of the goal region.

What pfik adds to the paper
---------------------------
* **Free motions, not only free poses.** The paper checks each pose. pfik also
  checks every *motion* between consecutive poses -- the straight joint-space
  motion ``theta_a + s (theta_b - theta_a)``, ``0 <= s <= 1`` -- with the
  swept-motion test :meth:`pfik.collision.CollisionChecker.motion_is_free`,
  which is conservative for chain motion (no gaps between samples). Where a
  motion is not free, the free part of it becomes an intermediate pose and the
  stage is solved again from there; a motion that cannot be certified free is
  never returned (the arm stays at its last free pose instead). Every pose of
  a result, reached or not, is free, and so is every motion between them.
* **Paths the arm is too short for are not tried.** With its base fixed and
  its links never crossing an obstacle, the arm can only be deformed within
  the homotopy class of "the arm at ``R_0``, then the end-effector's path so
  far". When the shortest curve of that class
  (:func:`pfik.freespace.taut_lengths`) is longer than the arm at some target,
  the arm cannot get there, whatever the filter does: typically the path
  would wrap the arm round an obstacle. Such candidates are recorded in
  :attr:`~pfik.planning.PlanResult.ruled_out` and skipped (``taut_check``); the paper would
  follow them until the arm got stuck.
* **Room to spare first.** Each stage first asks filters whose feasibility
  test keeps a clearance from the obstacles, ``B``'s border and the other links
  (:class:`pfik.collision.clearance.ClearanceChecker`: ``clearance`` times
  1, 0.4 and 0.12 in turn, starting one level above the last one that
  worked), and only when none of them reaches the target the filter that
  merely avoids contact. Poses with room around them
  make motions that are free, and keep the arm out of tight spots it could not
  leave.
* **Rounds of attempts.** The filter's early, random choices (which way an
  elbow bends, which side of an obstacle a link passes) decide whether the arm
  gets through. When no path is marked, the candidate paths are followed again,
  in order of length, with fresh randomness, up to ``attempts`` rounds; an arm
  that falls behind its targets by more than ``lag * spacing`` for
  ``patience`` stages in a row is given up early.
* **The paths the arm can follow first** (``method="pfik"``). Each followable
  candidate is rehearsed once, deterministically and without collision tests
  on the way (:mod:`pfik.planning.rehearsal`), and the candidates whose
  rehearsal is free are followed first, each group shortest first. A
  candidate is rehearsed only when the loop needs its place in that order:
  when the shortest path's rehearsal is free and the arm reaches ``G`` along
  it, no other is rehearsed. The paper's method keeps the paper's order.
* **Withdrawing from a passage** (``withdraw=True``, off by default). An arm
  that starts in a narrow passage closed on its sides can only leave through
  the mouth, the end-effector retracing the passage; the filter, which only
  pulls the end-effector, jams the body there. :func:`pfik.planning.withdraw.withdrawal`
  draws the arm out along its own body first and the loop above plans from
  there; ``found_by`` is then ``"withdraw+particle_filter"`` (or
  ``"withdraw+ompl:RRTConnect"`` after the fallback).
* **The optimal path through the corridor.** :func:`pfik.freespace.optimal_path`
  drops the trapezoid-centre vertices a roadmap path does not need (it keeps
  the one where a path turns back round an obstacle's tip, where dropping it
  would run the path along the obstacle), so the optimised path is the
  shortest one through the corridor of trapezoids, kept ``margin`` away from
  the corners.

Units: scene units for lengths and distances, radians for angles, seconds for
times.
"""

from __future__ import annotations

import sys
import time
from dataclasses import replace
from typing import Any

import numpy as np

from pfik._random import RNGLike, seed_of
from pfik.planning.follow import follow, make_filters
from pfik.planning.parameters import PlanError, PlanParameters, check_parameters
from pfik.planning.prepare import Preparation, prepare
from pfik.planning.rehearsal import RehearsedOrder
from pfik.planning.result import (
    STAGES,
    PlanResult,
    StageRecord,
    Trajectory,
    count,
    polyline_length,
    timer,
)
from pfik.scene import Scene

__all__ = ["plan"]


def plan(
    scene: Scene,
    parameters: PlanParameters | None = None,
    *,
    rng: RNGLike = None,
    checker: Any = None,
    record: bool = False,
    progress: bool = False,
    **options: Any,
) -> PlanResult:
    """Plan a collision-free motion of the arm to the goal (the algorithm of section 6).

    The loop, beside the paper's pseudo-code::

        T, TM = Trap(S), Traj(T)          prep = prepare(scene, params, gen)
        for t in TM:                      for round in attempts: for c in prep.followable:
            t_opt = Opt(t, T)                 (c.optimal_path, c.targets: in prepare)
            Theta = R_0; add(D, Theta, t)     traj = follow(chain, c.targets, R_0, ...)
            for nod in partition(t_opt):          (one filter stage per target, in follow)
                Theta = IK(Theta, nod, S)
            mark(t, |ee(Theta) - G| < eps)    traj.marked: stop (unless try_all)

    Paths that the arm is provably too short to follow are skipped
    (:class:`~pfik.planning.RuledOut`); the candidates are followed again with
    fresh randomness, up to ``attempts`` rounds, until one is marked.

    Parameters
    ----------
    scene : Scene
        The problem ``{B, S, G, R_0}`` and its chain.
    parameters : PlanParameters, optional
        All parameters at once; default ``PlanParameters()``.
    rng : int, numpy.random.Generator or None
        Seed or generator for the map's randomized construction and the
        particle filter. The same seed gives the same plan; numpy's global
        random state is left as it was.
    checker : CollisionChecker, optional
        A prepared checker for ``scene`` (built when not given).
    record : bool
        Keep every filter run -- its particles, weights and pose -- in
        :attr:`PlanResult.record`.
    progress : bool
        Report on stderr which candidate path, round and target the arm is at
        (a line rewritten at most five times a second; ``pfik plan`` turns it on
        when stderr is a terminal).
    **options
        Any field of :class:`PlanParameters` (see :data:`pfik.planning.SCHEMA`),
        overriding ``parameters``. Scene units and radians.

    Returns
    -------
    PlanResult
        Reached or not, with the reason, the poses, every tried trajectory (the
        dictionary ``D``), distances and the time of each stage
        (:data:`~pfik.planning.STAGES`, adding up to the total). Unreachable
        goals are results, not exceptions.

    Raises
    ------
    PlanError
        For an invalid or unknown parameter (naming it, the value and what was
        expected).

    Examples
    --------
    >>> import pfik
    >>> result = pfik.plan(pfik.load_scene("gap"), rng=0)
    >>> result.reached, result.reason
    (True, 'reached')
    >>> pfik.plan(pfik.load_scene("far_goal"), rng=0).reason
    'beyond_reach'
    >>> pfik.plan(pfik.load_scene("gap"), particles=0)
    Traceback (most recent call last):
    ...
    pfik.planning.parameters.PlanError: particles: expected an integer >= 1, got 0
    """
    if not isinstance(scene, Scene):
        raise PlanError("scene", f"expected a pfik.Scene, got {type(scene).__name__}")
    params = check_parameters(parameters, options).resolve(scene.chain)
    # Imported here, before the clock starts: the first plan of a process
    # should not count loading the modules.
    import pfik.collision.clearance
    import pfik.freespace
    import pfik.ik  # noqa: F401
    from pfik.collision import CollisionChecker

    # Always a seed, recorded in the result: plan(scene, rng=result.seed) replays any plan.
    seed = seed_of(rng)
    # -- issue 18: draw the arm out of its passage first, then plan from there --
    if params.withdraw:
        return _withdraw_then_plan(scene, params, seed, checker, record, progress)
    gen = np.random.default_rng(seed)
    timings = dict.fromkeys(STAGES, 0.0)
    t_start = time.perf_counter()
    deadline = None if params.time_limit is None else t_start + params.time_limit
    prep = prepare(scene, params, gen, timings=timings)
    records: list[StageRecord] | None = [] if record else None
    tried: list[Trajectory] = []
    if prep.reason is None:
        with timer(timings, "checker"):
            checker = checker if checker is not None else CollisionChecker.from_scene(scene)
            filters = make_filters(scene, checker, params)
        # When the arm is too short for every candidate, follow each once anyway:
        # the result then shows where it stops.
        followable = prep.followable or prep.candidates
        if params.method == "pfik" and len(prep.followable) > 1:
            # The paths the arm can follow first, each rehearsed when the loop gets to it.
            followable = RehearsedOrder(followable, filters[-1].filter.spec, scene.initial,
                                        checker, timings)
        rounds = params.attempts if prep.followable else 1
        marked: set[int] = set()
        for attempt in range(rounds):
            for c in followable:
                if c.index in marked or _expired(deadline):
                    continue
                observer = None if records is None else _observer(records, len(tried), attempt)
                if progress:
                    observer = _progress(observer, c.index, attempt, rounds, len(c.targets))
                traj = follow(scene.chain, c.targets, scene.initial, scene.goal, filters,
                              checker, params, gen, index=c.index, timings=timings,
                              observer=observer, deadline=deadline)
                tried.append(replace(traj, graph_path=c.graph_path,
                                     optimal_path=c.optimal_path, attempt=attempt))
                if traj.marked:
                    marked.add(c.index)
                    if not params.try_all:
                        break
            if (marked and not params.try_all) or _expired(deadline):
                break
    if progress and tried:
        sys.stderr.write("\n")
    reason, message = _outcome(prep, tried, params, timed_out=_expired(deadline))
    # -- issue 18: the joint-space fallback, only after the paper's method gave up --
    found = None
    if reason == "arm_could_not_follow" and params.fallback == "ompl":
        from pfik.planning.fallback import search_after_filter

        with timer(timings, "search"):
            budget = params.fallback_time
            if deadline is not None:  # the plan's time_limit bounds the search too
                budget = max(min(budget, deadline - time.perf_counter()), 1e-3)
            found = search_after_filter(scene, checker, tried, time_limit=budget,
                                        motion_iterations=params.motion_iterations, rng=gen)
        if found.configurations is None:
            message += found.message
    timings["total"] = time.perf_counter() - t_start
    result = _result(prep, reason, message, tried, timings, seed, records)
    if found is not None and found.configurations is not None:
        q = found.configurations
        final = float(scene.goal.distance(scene.chain.end_effector(q[-1])))
        result = replace(result, reached=True, reason="reached", configurations=q, chosen=None,
                         stuck=None, message=found.message, found_by=found.method,
                         final_distance=final, best_distance=min(result.best_distance, final))
    return result


def _withdraw_then_plan(scene: Scene, params: PlanParameters, seed: int, checker: Any,
                        record: bool, progress: bool) -> PlanResult:
    """``withdraw=True``: :func:`pfik.planning.withdraw.withdrawal`, then :func:`plan` from there.

    The result's path is the withdrawal, then the plan from its last pose;
    its trajectories are those of that plan (starting where the withdrawal
    ends). When no withdrawal is found, the plan starts from ``R_0`` as
    without ``withdraw`` and its message says why.
    """
    from pfik.collision import CollisionChecker
    from pfik.planning.withdraw import withdrawal

    t0 = time.perf_counter()
    checker = checker if checker is not None else CollisionChecker.from_scene(scene)
    lead = withdrawal(scene, checker, motion_iterations=params.motion_iterations)
    spent = time.perf_counter() - t0
    rest = replace(params, withdraw=False)
    if params.time_limit is not None:
        rest = replace(rest, time_limit=max(params.time_limit - spent, 1e-3))
    start = scene if lead.configurations is None else scene.replace(
        initial=lead.configurations[-1])
    inner = plan(start, rest, rng=seed, checker=checker, record=record, progress=progress)
    timings = dict(inner.timings)
    timings["follow"] += spent
    timings["total"] += spent
    if lead.configurations is None:
        return replace(inner, parameters=params, timings=timings,
                       message=f"{inner.message}; {lead.message}")
    q = np.vstack((lead.configurations, inner.configurations[1:]))
    found_by = None if inner.found_by is None else f"withdraw+{inner.found_by}"
    return replace(inner, scene=scene, parameters=params, timings=timings, configurations=q,
                   found_by=found_by, message=f"{lead.message}; then {inner.message}")


def _observer(records: list[StageRecord], trajectory: int, attempt: int) -> Any:
    def keep(r: StageRecord) -> None:
        records.append(replace(r, trajectory=trajectory, attempt=attempt))
    return keep


def _progress(inner: Any, index: int, attempt: int, rounds: int, n_targets: int) -> Any:
    """An observer that shows where the arm is, then passes the record on to ``inner``."""
    last = [0.0]

    def report(r: StageRecord) -> None:
        now = time.perf_counter()
        if now - last[0] >= 0.2 or r.target_index == n_targets - 1:
            last[0] = now
            sys.stderr.write(f"\rpfik: candidate path {index}, round {attempt + 1} of {rounds}: "
                             f"target {r.target_index + 1} of {n_targets}   ")
            sys.stderr.flush()
        if inner is not None:
            inner(r)
    return report


def _expired(deadline: float | None) -> bool:
    return deadline is not None and time.perf_counter() > deadline


def _outcome(prep: Preparation, tried: list[Trajectory], params: PlanParameters,
             timed_out: bool = False) -> tuple[str, str]:
    """The reason and message of a plan (before the stuck point is added)."""
    if prep.reason is not None:
        return prep.reason, prep.message
    marked = [t.index for t in tried if t.marked]
    if marked:
        return "reached", f"reached the goal along candidate path {min(marked)}"
    if timed_out:
        return "time_limit", (
            f"stopped at the time limit of {params.time_limit:g} s after "
            f"{count(len(tried), 'attempt')} at following a candidate path; none reached the goal")
    candidates, ruled_out = prep.candidates, prep.ruled_out
    reach = prep.scene.chain.reach
    if len(ruled_out) == len(candidates):
        least = min(ruled_out, key=lambda r: r.needed)
        which = ("the only candidate end-effector path" if len(candidates) == 1 else
                 f"all {len(candidates)} candidate end-effector paths")
        return "arm_could_not_follow", (
            f"the arm (length {reach:.3g}) is too short for {which}: following "
            f"{'it' if len(candidates) == 1 else 'them'} would stretch it round the "
            f"obstacles to {least.needed:.3g} or more")
    rounds = params.attempts
    left = len(candidates) - len(ruled_out)
    which = ("the only candidate end-effector path" if left == 1 else
             f"any of the {left} candidate end-effector paths")
    message = f"the arm could not follow {which} it is long enough for in {count(rounds, 'round')}"
    thickness = prep.scene.chain.thickness
    if thickness > 0:
        # Say what the numbers are: a thick arm needs the path far from the corners.
        message += (f"; the arm is {thickness:.3g} thick and the end-effector path keeps "
                    f"{params.margin:.3g} from the obstacle corners (margin): a larger margin may "
                    "let it through")
    return "arm_could_not_follow", message


def _result(prep: Preparation, reason: str, message: str, tried: list[Trajectory],
            timings: dict[str, float], seed: int | None,
            records: list[StageRecord] | None) -> PlanResult:
    """Assemble the result: the chosen trajectory, or the attempt that ended closest."""
    scene = prep.scene
    chain, goal = scene.chain, scene.goal
    marked = [i for i, t in enumerate(tried) if t.marked]
    # Among marked trajectories (several only with try_all) the shortest motion wins.
    chosen = min(marked, key=lambda i: (polyline_length(chain, tried[i].configurations), i),
                 default=None)
    best = chosen
    if best is None and tried:
        best = min(range(len(tried)), key=lambda i: (tried[i].final_distance, i))
    q = tried[best].configurations if best is not None else scene.initial[None, :].copy()
    # The trajectory's own figure: recomputing it for one pose can differ in the last bit.
    final = (tried[best].final_distance if best is not None
             else float(goal.distance(chain.end_effector(q[-1]))))
    best_distance = min([final] + [t.best_distance for t in tried])
    stuck = tried[best].stuck if best is not None and chosen is None else None
    if stuck is not None:
        message += (f"; best distance {best_distance:.3g}; stuck from target {stuck.stage} at "
                    f"{np.round(stuck.target, 3).tolist()} (end-effector at "
                    f"{np.round(stuck.end_effector, 3).tolist()})")
    elif chosen is not None:
        message += f" in {len(q)} poses"
    return PlanResult(
        scene=scene, reached=chosen is not None, reason=reason, configurations=q,
        trajectories=tuple(tried), chosen=chosen, best=best, final_distance=final,
        best_distance=best_distance, stuck=stuck, timings=dict(timings),
        parameters=prep.parameters, message=message, seed=seed, free_space=prep.free_space,
        ruled_out=prep.ruled_out, record=None if records is None else tuple(records),
        found_by="particle_filter" if chosen is not None else None,
    )
