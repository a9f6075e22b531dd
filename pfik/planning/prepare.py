"""Pre-processing (section 5): the map, the roadmap and the candidate paths, before any IK.

:func:`prepare` is everything :func:`pfik.plan` does before its first filter
stage, public so that figures, the explorer, benchmarks and sweeps show and
measure exactly what the planner uses::

    T  = Trap(S)                      # trapezoidal map of the free space
    TM = Traj(T)                      # roadmap; candidate paths, shortest first
    for t in TM:
        t_opt = Opt(t, T)             # optimal path in the corridor of t
        targets = partition(t_opt)    # intermediate targets, the last one in G
        taut-arm test                 # can an arm this long follow t at all?

Each step is a public part of :mod:`pfik.freespace`:
:class:`~pfik.freespace.TrapezoidalMap`, :class:`~pfik.freespace.Roadmap`,
:func:`~pfik.freespace.optimal_path`, :func:`~pfik.freespace.partition` and
:func:`~pfik.freespace.taut_lengths`. Goals no arm position can reach are
decided first (:func:`within_reach`), without a map.

Units: scene units.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pfik._random import RNGLike, as_generator
from pfik.chain import Chain
from pfik.planning.parameters import PlanError, PlanParameters, check_parameters
from pfik.planning.result import FreeSpace, RuledOut, timer
from pfik.scene import Goal, Scene

__all__ = ["PREPARE_PARAMETERS", "Candidate", "Preparation", "prepare", "reach_interval",
           "taut_ruling", "within_reach"]

FloatArray = NDArray[np.float64]

#: The fields of :class:`~pfik.planning.PlanParameters` that :func:`prepare`
#: reads; the others (the filter's, the motion checks', ...) do not change
#: its answer, so a front end need not prepare again when only they change.
PREPARE_PARAMETERS = frozenset({"epsilon", "max_trajectories", "margin", "open_factor",
                                "spacing", "taut_check"})


def reach_interval(goal: Goal, base: ArrayLike) -> tuple[float, float]:
    """Smallest and largest distance from ``base`` to a point of the goal region.

    The region is connected, so the distances of its points from the base fill
    this interval. Scene units.

    Examples
    --------
    >>> reach_interval(Goal(center=(3.0, 4.0), radius=1.0), (0.0, 0.0))
    (4.0, 6.0)
    """
    b = np.asarray(base, dtype=float)
    if goal.polygon is not None:
        from shapely.geometry import Point, Polygon

        near = float(Polygon(goal.polygon).distance(Point(b)))
        far = float(np.max(np.hypot(*(goal.polygon - b).T)))
        return near, far
    d = float(np.hypot(*(goal.center - b)))
    return max(0.0, d - goal.radius), d + goal.radius


def within_reach(chain: Chain, goal: Goal, epsilon: float = 0.0) -> bool:
    """Whether some point within ``epsilon`` of ``G`` is at a distance the arm can reach.

    The end-effector reaches exactly the ring ``inner_reach <= |p - base| <=
    reach`` around the base (obstacles and joint limits aside), so a goal
    outside that ring, by more than ``epsilon``, is ``beyond_reach``.

    Examples
    --------
    >>> import pfik
    >>> within_reach(pfik.Chain([1.0, 0.8, 0.6]), Goal(center=(3.2, 1.5), radius=0.05))
    False
    """
    near, far = reach_interval(goal, chain.base)
    return near - epsilon <= chain.reach and far + epsilon >= chain.inner_reach



@dataclass(frozen=True, eq=False)
class Candidate:
    """One candidate end-effector path, ready to follow.

    Attributes
    ----------
    index : int
        The path's place in the roadmap's list, shortest first (0); it
        becomes :attr:`Trajectory.index` when followed.
    graph_path : (k, 2) ndarray
        The roadmap path ``t`` (section 5.2), scene units.
    optimal_path : (k, 2) ndarray
        ``Opt(t, T)`` (section 5.3), scene units.
    targets : (m, 2) ndarray
        Its partition at ``spacing`` (the first point dropped when it is where
        the end-effector starts); the last target is the centre of ``G``.
    ruled_out : RuledOut or None
        Why the arm cannot follow it (the taut-arm test), or ``None`` when it may.
    """

    index: int
    graph_path: FloatArray
    optimal_path: FloatArray
    targets: FloatArray
    ruled_out: RuledOut | None = None


@dataclass(frozen=True, eq=False)
class Preparation:
    """What :func:`prepare` found: the free space and the candidate paths.

    Attributes
    ----------
    scene : Scene
    parameters : PlanParameters
        Resolved for the scene's chain (no ``None`` left).
    reason : str or None
        ``None`` when there are candidate paths; otherwise why there is
        nothing to follow: ``"beyond_reach"`` or ``"no_free_path"``.
    message : str
        One sentence about ``reason`` (empty when ``reason`` is ``None``).
    free_space : FreeSpace or None
        ``Trap(S)`` and ``Traj(T)`` (``None`` for ``beyond_reach``: no map is built).
    candidates : tuple of Candidate
        The distinct candidate paths, shortest first.
    """

    scene: Scene
    parameters: PlanParameters
    reason: str | None
    message: str
    free_space: FreeSpace | None
    candidates: tuple[Candidate, ...] = ()

    @property
    def followable(self) -> tuple[Candidate, ...]:
        """The candidates the taut-arm test did not rule out, shortest first."""
        return tuple(c for c in self.candidates if c.ruled_out is None)

    @property
    def ruled_out(self) -> tuple[RuledOut, ...]:
        """The rulings of the candidates the arm is too short for."""
        return tuple(c.ruled_out for c in self.candidates if c.ruled_out is not None)


def prepare(
    scene: Scene,
    parameters: PlanParameters | None = None,
    rng: RNGLike = None,
    *,
    timings: dict[str, float] | None = None,
    reach_check: bool = True,
) -> Preparation:
    """The pre-processing of :func:`pfik.plan`: map, roadmap, candidate paths and targets.

    Parameters
    ----------
    scene : Scene
        The problem ``{B, S, G, R_0}``.
    parameters : PlanParameters, optional
        Used: ``epsilon`` (reach), ``max_trajectories``, ``margin``,
        ``spacing`` and ``taut_check`` (:data:`PREPARE_PARAMETERS`). Default
        ``PlanParameters()``.
    rng : int, numpy.random.Generator or None
        Randomness of the map's construction. ``prepare(scene, p, rng=s)``
        gives the map and candidates ``plan(scene, p, rng=s)`` follows.
    timings : dict, optional
        Seconds are added to its ``"map"``, ``"graph"``, ``"optimisation"``,
        ``"partition"`` and ``"taut"`` entries.
    reach_check : bool
        Decide ``beyond_reach`` first, without a map (as :func:`pfik.plan`
        does). ``False`` builds the map and paths anyway, for figures.

    Returns
    -------
    Preparation
        Unreachable goals are a ``reason``, not an exception.

    Examples
    --------
    >>> import pfik
    >>> prep = prepare(pfik.load_scene("gap"), rng=0)
    >>> prep.reason is None, len(prep.candidates) >= 1
    (True, True)
    >>> bool(prep.scene.goal.distance(prep.candidates[0].targets[-1]) == 0.0)
    True
    >>> prepare(pfik.load_scene("far_goal")).reason
    'beyond_reach'
    """
    from pfik.freespace import Roadmap, TrapezoidalMap

    if not isinstance(scene, Scene):
        raise PlanError("scene", f"expected a pfik.Scene, got {type(scene).__name__}")
    params = check_parameters(parameters, {}).resolve(scene.chain)
    chain, goal = scene.chain, scene.goal
    # beyond_reach needs no map: the goal lies outside the ring the arm sweeps.
    if reach_check and not within_reach(chain, goal, params.epsilon):
        near, far = reach_interval(goal, chain.base)
        return Preparation(scene, params, "beyond_reach", (
            f"the goal region lies {near:.3g} to {far:.3g} from the base; the arm reaches "
            f"from {chain.inner_reach:.3g} to {chain.reach:.3g}"), None)
    start = chain.end_effector(scene.initial)
    with timer(timings, "map"):
        tmap = TrapezoidalMap(scene.bounds, scene.obstacles, rng=as_generator(rng))  # Trap(S)
    with timer(timings, "graph"):
        roadmap = Roadmap(tmap)  # Traj(T)
        paths = roadmap.paths(start, goal.center, k=params.max_trajectories, distinct=True)
    free_space = FreeSpace(tmap=tmap, roadmap=roadmap, start=start, goal=goal.center.copy())
    if not paths:
        return Preparation(scene, params, "no_free_path", (
            f"no free end-effector path leads from {np.round(start, 3).tolist()} to the goal: "
            "they lie in different parts of the free space"), free_space)
    candidates = _candidates(free_space, paths, scene, params, timings)
    return Preparation(scene, params, None, "", free_space, tuple(candidates))


def taut_ruling(tmap: Any, chain: Chain, initial: ArrayLike, index: int,
                optimal: FloatArray, targets: FloatArray) -> RuledOut | None:
    """Why the arm, starting at pose ``initial``, cannot follow ``targets`` (None when it may).

    The arm at ``R_0`` as a curve from the base, then the targets (consecutive
    targets lie on the optimal path, whose pieces are free): when the shortest
    curve of that homotopy class (:func:`pfik.freespace.taut_lengths`) is longer
    than the arm at some target, the arm cannot get there. See :class:`RuledOut`.
    """
    from pfik.freespace import first_taut_over

    joints = chain.joint_positions(initial)
    curve = np.vstack([joints, targets])
    # None also when a link of R_0 touches the map's boundary: no class to speak of.
    over = first_taut_over(tmap, curve, range(len(joints), len(curve)), chain.reach * (1 + 1e-9))
    if over is None:
        return None
    k, needed = over
    return RuledOut(index=index, stage=k, needed=needed, optimal_path=optimal)


def _candidates(free_space: FreeSpace, paths: Sequence[Any], scene: Scene,
                params: PlanParameters, timings: dict[str, float] | None) -> list[Candidate]:
    """``Opt(t, T)``, the partition and the taut-arm test of every distinct candidate path."""
    from shapely.geometry import LineString

    from pfik.freespace import free_clearance, optimal_path, partition

    tmap, start = free_space.tmap, free_space.start
    out: list[Candidate] = []
    size = float(np.ptp(np.reshape(tmap.bounds, (2, 2)), axis=0).max())
    room = None if params.open_factor == 1.0 else free_clearance(tmap.free_space)
    for index, path in enumerate(paths):
        with timer(timings, "optimisation"):
            opt = np.asarray(optimal_path(tmap, path, margin=params.margin).points, dtype=float)
            # Roadmap paths through the same corridor share one optimal path;
            # following it again would only repeat an attempt.
            line = LineString(opt)
            same = any(line.hausdorff_distance(LineString(c.optimal_path)) <= 1e-6 * size
                       for c in out)
        if same:
            continue
        with timer(timings, "partition"):
            targets = np.asarray(partition(opt, params.spacing, open_factor=params.open_factor,
                                           clearance=room), dtype=float)
        if len(targets) > 1 and np.allclose(targets[0], start):
            targets = targets[1:]  # where the end-effector already is
        ruled_out = None
        if params.taut_check:
            with timer(timings, "taut"):
                ruled_out = taut_ruling(tmap, scene.chain, scene.initial, index, opt, targets)
        out.append(Candidate(index, np.asarray(path.points, dtype=float), opt, targets,
                             ruled_out))
    return out
