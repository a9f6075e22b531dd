"""What the planner returns: trajectories (the paper's dictionary ``D``), their record, the result.

* :class:`Trajectory` -- one entry of ``D``: a tried path and the poses along it;
  :class:`Stuck` says where the arm stopped following it.
* :class:`RuledOut` -- a candidate path the arm is too short to follow.
* :class:`FreeSpace` -- ``Trap(S)`` and ``Traj(T)``, kept for figures.
* :class:`StageRecord` -- one filter run of a stage (its particles, weights
  and pose), kept when :func:`pfik.plan` is called with ``record=True``.
* :class:`PlanResult` -- all of it, reached or not.

Units: scene units for lengths and distances, radians for angles, seconds for
times.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from pfik.chain import Chain
from pfik.planning.parameters import PlanParameters
from pfik.scene import Scene

if TYPE_CHECKING:  # pragma: no cover
    from pfik.freespace import Roadmap, TrapezoidalMap

__all__ = [
    "LATER_STAGES",
    "STAGES",
    "FreeSpace",
    "PlanResult",
    "RuledOut",
    "StageRecord",
    "Stuck",
    "Trajectory",
    "as_plan_result",
    "count",
    "polyline_length",
    "timer",
]

FloatArray = NDArray[np.float64]

#: The timed stages of a plan, in order (seconds in :attr:`PlanResult.timings`):
#: the map ``Trap(S)``, the roadmap and its paths ``Traj(T)``, the optimal paths,
#: their partition, the taut-arm test, building the collision checkers and
#: filters, the rehearsals that order the candidates (:mod:`pfik.planning.rehearsal`),
#: the filter stages, the swept-motion checks, the repairs of blocked
#: motions (their checks and re-solves), the rest of following (bookkeeping),
#: the joint-space fallback search (``fallback="ompl"``), and the total, which the others add up to.
STAGES = ("map", "graph", "optimisation", "partition", "taut", "checker", "rehearsal", "ik",
          "motion", "repair", "follow", "search", "total")

#: The stages of :data:`STAGES` timed apart only after the first plans were
#: saved and swept: files written before them lack their entries (readers
#: take 0 seconds, or NaN where "not timed" must stay visible).
LATER_STAGES = ("taut", "checker", "rehearsal", "repair", "follow", "search")


@contextmanager
def timer(timings: dict[str, float] | None, stage: str) -> Iterator[None]:
    """Add the seconds the ``with`` block takes to ``timings[stage]`` (nothing when ``None``)."""
    t0 = time.perf_counter()
    try:
        yield
    finally:
        if timings is not None:
            timings[stage] = timings.get(stage, 0.0) + time.perf_counter() - t0


@dataclass(frozen=True)
class Stuck:
    """Where the arm stopped following its end-effector path.

    Attributes
    ----------
    stage : int
        Index of the intermediate target from which on the arm never again got
        within ``spacing`` of its target (the last stage it worked on when it
        stayed close but missed the goal).
    target : (2,) ndarray
        That target, scene units.
    end_effector : (2,) ndarray
        Where the end-effector was at the end of that stage, scene units.
    pose : int
        Index of that pose in the trajectory's configurations.
    distance_to_goal : float
        Distance from that end-effector position to ``G``, scene units.
    """

    stage: int
    target: FloatArray
    end_effector: FloatArray
    pose: int
    distance_to_goal: float


@dataclass(frozen=True)
class RuledOut:
    """A candidate path that the arm cannot follow, known before trying it.

    The base is fixed and no link ever crosses an obstacle, so while the
    end-effector moves along a path, the arm -- seen as a curve from the base
    to the end-effector -- can only be deformed within the class of "the arm
    at ``R_0``, then the path so far" (its homotopy class, the ends held). The
    shortest curve of that class (:func:`pfik.freespace.taut_lengths`) is a
    lower bound on the arm's length; where it exceeds the arm's length the
    arm cannot be there. Typically such a path would wrap the arm round an
    obstacle. The test ignores the links' thickness and the joint limits, so
    it never rules out a path the arm could follow closely.

    Attributes
    ----------
    index : int
        Rank of the roadmap path among the candidates (0 = shortest).
    stage : int
        The first intermediate target the arm cannot reach along it.
    needed : float
        The length the arm would need to reach that target along the path,
        scene units (more than the arm's length).
    optimal_path : (k, 2) ndarray
        ``Opt(t, T)`` of the path, scene units.
    """

    index: int
    stage: int
    needed: float
    optimal_path: FloatArray


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One entry of the paper's dictionary ``D``: a tried path and the poses along it.

    Attributes
    ----------
    index : int
        Rank of the roadmap path among the candidates (0 = shortest).
    graph_path : (k, 2) ndarray or None
        The roadmap path ``t`` (section 5.2), scene units.
    optimal_path : (k, 2) ndarray or None
        ``Opt(t, T)`` (section 5.3), scene units.
    targets : (m, 2) ndarray
        The intermediate targets (partition of the optimal path); the last one
        is the centre of ``G``.
    configurations : (p, n) ndarray
        The poses ``add(D, Theta, t)`` added, radians, starting with ``R_0``.
        Consecutive poses are joined by free straight joint-space motions.
    aims : (p,) int ndarray
        For every pose, the index of the target its stage aimed at (-1 for
        ``R_0``). Poses inserted by the motion repair share their stage's index.
    stage_errors : (m,) ndarray
        Distance from the end-effector to each target when its stage ended
        (``inf`` for stages not reached because the attempt was given up).
    marked : bool
        ``mark(t)``: the last end-effector position is within ``epsilon`` of G.
    final_distance : float
        Distance from the last end-effector position to ``G``, scene units.
    best_distance : float
        Smallest distance to ``G`` of any pose of this trajectory.
    stuck : Stuck or None
        Where the arm stopped following, when not marked.
    iterations : int
        Filter iterations spent on this trajectory.
    repairs : int
        Motions found not free and repaired.
    attempt : int
        Which round of attempts it was (0 for the first).
    """

    index: int
    graph_path: FloatArray | None
    optimal_path: FloatArray | None
    targets: FloatArray
    configurations: FloatArray
    aims: NDArray[np.int64]
    stage_errors: FloatArray
    marked: bool
    final_distance: float
    best_distance: float
    stuck: Stuck | None
    iterations: int
    repairs: int
    attempt: int = 0

    @property
    def n_poses(self) -> int:
        """Number of poses, ``R_0`` included."""
        return len(self.configurations)


@dataclass(frozen=True, eq=False)
class StageRecord:
    """One filter run of a stage, as the planner ran it (``plan(..., record=True)``).

    A stage may run several filters -- the clearance filters, then the exact
    one -- and is solved again after a blocked motion; each run is one
    record, in the order run.

    Attributes
    ----------
    trajectory : int
        Position in :attr:`PlanResult.trajectories` of the trajectory it belongs to.
    index, attempt : int
        The candidate path's rank and the round of attempts.
    target_index : int
        Index of the stage's target in the trajectory's ``targets``
        (``Trajectory.aims`` maps each pose to it).
    target : (2,) ndarray
        The stage's end-effector target, scene units.
    start : (n,) ndarray
        The pose the filter started from, radians.
    solver : int
        Position of the filter in the list :func:`pfik.planning.make_filters` built.
    clearance : float
        The room its feasibility test kept, scene units (0 for the exact checker).
    particles : (N, n) ndarray
        The filter's cloud when it stopped, radians.
    weights : (N,) ndarray
        Their weights.
    configuration : (n,) ndarray
        The pose the filter returned, radians (NaN when it found none).
    error : float
        Its end-effector distance to the target, scene units.
    success : bool
        Whether it was within ``tolerance`` of the target.
    taken : bool
        Whether the stage took this run's pose.
    repair : int
        0 for the stage's first solve, ``r`` for the solve after its ``r``-th
        blocked motion.
    """

    trajectory: int
    index: int
    attempt: int
    target_index: int
    target: FloatArray
    start: FloatArray
    solver: int
    clearance: float
    particles: FloatArray
    weights: FloatArray
    configuration: FloatArray
    error: float
    success: bool
    taken: bool
    repair: int


@dataclass(frozen=True, eq=False)
class FreeSpace:
    """The pre-processing of a plan, kept for figures: ``Trap(S)`` and ``Traj(T)``.

    Attributes
    ----------
    tmap : pfik.freespace.TrapezoidalMap
    roadmap : pfik.freespace.Roadmap
    start, goal : (2,) ndarray
        The end-effector at ``R_0`` and the centre of ``G``, scene units.
    """

    tmap: TrapezoidalMap
    roadmap: Roadmap
    start: FloatArray
    goal: FloatArray


@dataclass(frozen=True, eq=False)
class PlanResult:
    """What :func:`plan` returns, reached or not.

    Attributes
    ----------
    scene : Scene
        The scene that was planned.
    reached : bool
        Whether a trajectory was marked: the end-effector ends within
        ``epsilon`` of ``G``.
    reason : str
        ``"reached"``, or why not: ``"beyond_reach"`` (no point of ``G`` within
        the arm's reach, decided before planning), ``"no_free_path"`` (the free
        space has no end-effector path from the start to ``G``) or
        ``"arm_could_not_follow"`` (paths exist, the arm could not follow any to
        the goal; see :attr:`stuck` and :attr:`best_distance`).
    configurations : (p, n) ndarray
        The returned pose sequence, radians: the chosen trajectory's, or when
        not reached the tried one that ended closest (just ``R_0`` when nothing
        was tried). Every pose and every straight joint-space motion between
        consecutive poses is free.
    trajectories : tuple of Trajectory
        Every trajectory tried, in the order tried (see also :attr:`D`).
    chosen : int or None
        Position in :attr:`trajectories` of the marked trajectory returned.
    best : int or None
        Position in :attr:`trajectories` of the trajectory returned (the chosen
        one, or the closest attempt).
    final_distance : float
        Distance from the last returned end-effector position to ``G``.
    best_distance : float
        Smallest distance to ``G`` of any pose of any tried trajectory.
    stuck : Stuck or None
        Where the arm got stuck on the returned trajectory, when not reached.
    timings : dict of str to float
        Seconds spent in each of :data:`STAGES`.
    parameters : PlanParameters
        The parameters used.
    message : str
        One sentence saying what happened.
    seed : int or None
        The seed the plan used: the ``rng`` given when it was an ``int``, else one
        drawn from it or from fresh entropy (:func:`pfik._random.seed_of`), so
        ``plan(scene, parameters, rng=result.seed)`` repeats the plan. ``None``
        only for plan files written before seeds were always recorded.
    free_space : FreeSpace or None
        The trapezoidal map and roadmap, for figures (``None`` for a result
        loaded from a file or decided before the map was built).
    ruled_out : tuple of RuledOut
        The candidate paths not followed because the arm is too short to
        follow them (with ``taut_check``). When every candidate is ruled out,
        each is still followed once, to show where the arm stops.
    record : tuple of StageRecord or None
        Every filter run, in order, with its particles, weights and pose
        (``plan(..., record=True)``; ``None`` otherwise).
    found_by : str or None
        Which method found the returned path: ``"particle_filter"`` (the
        paper's method) or ``"ompl:RRTConnect"`` (the joint-space fallback),
        prefixed by ``"withdraw+"`` when the arm was first drawn out of a
        passage along its own body (``plan(..., withdraw=True)``,
        :mod:`pfik.planning.withdraw`); ``None`` when not reached.
    """

    scene: Scene
    reached: bool
    reason: str
    configurations: FloatArray
    trajectories: tuple[Trajectory, ...]
    chosen: int | None
    best: int | None
    final_distance: float
    best_distance: float
    stuck: Stuck | None
    timings: dict[str, float]
    parameters: PlanParameters
    message: str
    seed: int | None = None
    free_space: FreeSpace | None = field(default=None, repr=False)
    ruled_out: tuple[RuledOut, ...] = ()
    record: tuple[StageRecord, ...] | None = field(default=None, repr=False)
    found_by: str | None = None

    def stages_of(self, trajectory: int) -> tuple[StageRecord, ...]:
        """The recorded filter runs of ``trajectories[trajectory]`` (needs ``record=True``)."""
        if self.record is None:
            raise ValueError("record: this plan was not recorded; call plan(..., record=True)")
        return tuple(r for r in self.record if r.trajectory == trajectory)

    @property
    def D(self) -> dict[tuple[int, int], Trajectory]:
        """The paper's dictionary ``D``: ``(path rank, attempt)`` -> tried :class:`Trajectory`.

        Each value holds the list of configurations added along that path and
        its mark.
        """
        return {(t.index, t.attempt): t for t in self.trajectories}

    @property
    def n_poses(self) -> int:
        """Number of returned poses, ``R_0`` included."""
        return len(self.configurations)

    @property
    def end_effector_path(self) -> FloatArray:
        """End-effector position at each returned pose, ``(p, 2)``, scene units."""
        return self.scene.chain.end_effector(self.configurations)

    def path_length(self, step: float | None = 0.001) -> float:
        """Length of the end-effector's path through the returned motions, scene units.

        With ``step`` (radians), every motion is sampled so that no joint moves
        more than ``step`` between samples, so the length follows the curved
        path the end-effector really takes; ``None`` gives the polyline through
        the poses.
        """
        q = self.configurations
        if len(q) < 2:
            return 0.0
        if step is None:
            return polyline_length(self.scene.chain, q)
        total = 0.0
        for a, b in itertools.pairwise(q):
            k = max(1, math.ceil(float(np.max(np.abs(b - a))) / step))
            s = np.linspace(0.0, 1.0, k + 1)[:, None]
            pts = self.scene.chain.end_effector(a + s * (b - a))
            total += float(np.hypot(*np.diff(pts, axis=0).T).sum())
        return total

    def timed(self, rate: float = 60.0, vmax: Any = None, amax: Any = None, **options: Any) -> Any:
        """The returned motion as a :class:`pfik.trajectory.TimedTrajectory` (seconds, radians).

        Delegates to :func:`pfik.trajectory.timed_plan` (``None`` limits: its defaults;
        ``options``: ``jmax``, ``profile``, ``shorten``, ``checker``); the path stays the
        certified one.
        """
        from pfik.trajectory import timed_plan

        return timed_plan(self, rate, vmax, amax, **options)

    def summary(self) -> str:
        """A few lines for people: outcome, distance, poses, time."""
        name = self.scene.name or "scene"
        head = "reached the goal" if self.reached else f"not reached ({self.reason})"
        return "\n".join([
            f"{name}: {head}",
            f"  final distance to G {self.final_distance:.3g}, best {self.best_distance:.3g} "
            f"(epsilon {self.parameters.epsilon:g})",
            f"  {count(self.n_poses, 'pose')}, {count(len(self.trajectories), 'trajectory')} tried"
            + (f" ({count(len(self.ruled_out), 'candidate path')} ruled out: the arm is too "
               "short)" if self.ruled_out else "")
            + f", {self.timings['total'] * 1e3:.0f} ms, seed {self.seed}",
            f"  {self.message}",
        ])

    def __repr__(self) -> str:
        return (
            f"PlanResult({self.scene.name or 'scene'!r}, reached={self.reached}, "
            f"reason={self.reason!r}, poses={self.n_poses}, "
            f"final_distance={self.final_distance:.3g}, "
            f"trajectories={len(self.trajectories)}, "
            f"time={self.timings['total'] * 1e3:.0f} ms)"
        )




def as_plan_result(result: Any, name: str = "result") -> PlanResult:
    """``result`` itself when it is a :class:`PlanResult`, else a ``TypeError`` naming ``name``."""
    if not isinstance(result, PlanResult):
        raise TypeError(f"{name}: expected a pfik.PlanResult, got {type(result).__name__}")
    return result


def count(n: int, noun: str) -> str:
    """``"1 path"``, ``"2 paths"``, ``"2 trajectories"``: ``n`` and the noun, plural when needed.

    Examples
    --------
    >>> count(1, "trajectory"), count(2, "trajectory"), count(0, "candidate path")
    ('1 trajectory', '2 trajectories', '0 candidate paths')
    """
    if n == 1:
        return f"{n} {noun}"
    if noun.endswith("y") and noun[-2:-1] not in "aeiou":
        return f"{n} {noun[:-1]}ies"
    return f"{n} {noun}s"


def polyline_length(chain: Chain, q: FloatArray) -> float:
    """Length of the polyline through the end-effector positions of poses ``q``, scene units."""
    pts = chain.end_effector(q)
    return float(np.hypot(*np.diff(pts, axis=0).T).sum())
