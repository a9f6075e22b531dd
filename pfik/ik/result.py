"""What an inverse-kinematics solve returns.

:class:`IKResult` is deliberately small, in the spirit of robotics-toolbox's
``IKSolution``: the configuration found, where it puts the end-effector, how
far that is from the target, and -- when the target was not reached -- a
reason. :class:`IterationRecord` is one entry of the optional history, kept
for teaching: it lets a notebook replay the particle cloud iteration by
iteration.

Units: lengths and distances in scene units, angles in radians, times in
seconds.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from pfik.chain import Kinematics, forward_kinematics
from pfik.ik import stages
from pfik.ik.cloud import Cloud
from pfik.ik.direct import Direct

__all__ = [
    "REASONS",
    "REASON_CODES",
    "BatchResult",
    "IKResult",
    "IterationRecord",
    "Outcome",
    "direct_record",
    "direct_result",
    "iteration_record",
    "miss_reason",
    "outcome_result",
]

FloatArray = NDArray[np.float64]

#: Why a solve can end without reaching the target.
REASONS = {
    "beyond_reach": "the target is farther from the base than the arm reaches, or closer "
    "than it can fold back",
    "target_outside_bounds": "the target lies outside the environment B",
    "target_in_obstacle": "the target lies inside (or on) an obstacle, where no link may be",
    "no_feasible_pose": "no particle was ever free of collision and within the joint limits",
    "max_iterations": "the iteration limit came before the tolerance (the target may be "
    "blocked by obstacles, or need more iterations)",
    "joint_limits": "no pose within the joint limits was found, but the same solve without the "
    "limits found one: the limits are what keep the target out of reach",
    "time_limit": "the time limit (a plan's time_limit) came before the tolerance",
}


@dataclass(frozen=True)
class IterationRecord:
    """The particle cloud after one iteration of the filter (for teaching).

    Attributes
    ----------
    iteration : int
        1 for the first predict/update cycle; 0 is the initial cloud.
    particles : (N, n) ndarray
        Joint angles (radians) of every particle after the update stage, that
        is the cloud the weights refer to.
    weights : (N,) ndarray
        Normalised weights after the update stage (zero for infeasible
        particles).
    errors : (N,) ndarray
        Distance of each particle's end-effector from the target, scene units.
    feasible : (N,) ndarray of bool
        The feasibility factor ``fac()`` of section 4.1 for each particle.
    guided : (N,) ndarray of bool
        Which particles took a damped-least-squares step in the predict stage
        (the others took a Gaussian random-walk step).
    sigma : (N,) ndarray
        Width (radians) of the random-walk step each particle used.
    ess : float
        Effective sample size ``1 / sum(w**2)`` of the weights.
    resampled : bool
        Whether the resample stage ran (the ESS fell below the threshold).
    indexes : (N,) ndarray of int or None
        The indexes filterpy's resampling chose, when it ran.
    mutated : int
        How many zero-weight particles the mutate stage replaced.
    best : (n,) ndarray
        The estimate so far (best feasible particle seen).
    best_error : float
        Its end-effector error, scene units.
    """

    iteration: int
    particles: FloatArray
    weights: FloatArray
    errors: FloatArray
    feasible: NDArray[np.bool_]
    guided: NDArray[np.bool_]
    sigma: FloatArray
    ess: float
    resampled: bool
    indexes: NDArray[np.intp] | None
    mutated: int
    best: FloatArray
    best_error: float


@dataclass(frozen=True)
class IKResult:
    """The outcome of one inverse-kinematics solve.

    Attributes
    ----------
    configuration : (n,) ndarray
        Joint angles in radians (relative convention of :mod:`pfik.chain`,
        wrapped to ``[-pi, pi)``). Always a pose that was checked to be free of
        collision and within the joint limits -- also when ``success`` is
        False, in which case it is the closest such pose found. Only when no
        feasible pose was found at all (``reason == "no_feasible_pose"``) is it
        filled with NaN.
    end_effector : (2,) ndarray
        Where ``configuration`` puts the end-effector, scene units.
    error : float
        Euclidean distance from ``end_effector`` to the target, scene units
        (``inf`` when no feasible pose was found).
    iterations : int
        Predict/update cycles used.
    success : bool
        ``error <= tolerance``.
    reason : str or None
        ``None`` on success, otherwise a key of :data:`REASONS`.
    elapsed : float
        Wall-clock time of the solve, seconds.
    target : (2,) ndarray
        The target asked for, scene units.
    history : list of IterationRecord or None
        The per-iteration particle clouds, when the solve was asked to keep them.
    particles : (N, n) ndarray or None
        The cloud as the solve left it (radians): after the update that ended
        it, or after the last selection and mutation. ``None`` from a batch.
    weights : (N,) ndarray or None
        The weights of ``particles``.

    Examples
    --------
    >>> import pfik
    >>> res = pfik.solve_ik([1.0, 0.8, 0.6], (1.2, 0.9), rng=0)
    >>> res.success, res.reason, bool(res.error <= 1e-3)
    (True, None, True)
    """

    configuration: FloatArray
    end_effector: FloatArray
    error: float
    iterations: int
    success: bool
    reason: str | None
    elapsed: float
    target: FloatArray
    history: list[IterationRecord] | None = field(default=None, repr=False)
    particles: FloatArray | None = field(default=None, repr=False)
    weights: FloatArray | None = field(default=None, repr=False)

    def __repr__(self) -> str:
        cfg = np.array2string(np.asarray(self.configuration), precision=4, separator=", ")
        status = "success" if self.success else f"failed: {self.reason}"
        return (
            f"IKResult({status}, configuration={cfg}, error={self.error:.3g}, "
            f"iterations={self.iterations}, elapsed={self.elapsed * 1e3:.3g} ms)"
        )


#: Reason codes of a :class:`BatchResult`: ``reason_code[i]`` indexes this
#: tuple (0, ``None``, is a success).
REASON_CODES: tuple[str | None, ...] = (None, *REASONS)


@dataclass(frozen=True)
class BatchResult:
    """The outcome of solving ``M`` targets at once, as arrays.

    Attributes
    ----------
    configurations : (M, n) ndarray
        Joint angles (radians), as :attr:`IKResult.configuration` per target.
    end_effectors : (M, 2) ndarray
        Where each configuration puts the end-effector, scene units.
    error : (M,) ndarray
        Distance to each target, scene units.
    success : (M,) ndarray of bool
    iterations : (M,) ndarray of int
    reason_code : (M,) ndarray of int8
        Index into :data:`REASON_CODES` (0 on success).
    targets : (M, 2) ndarray
        The targets, scene units.
    elapsed : float
        Wall-clock time of the whole batch, seconds.
    histories : list of (list of IterationRecord) or None
        Per target, when the solve was asked to keep them.

    Examples
    --------
    >>> import pfik
    >>> batch = pfik.solve_ik([1.0, 0.8, 0.6], [(1.2, 0.9), (5.0, 0.0)], rng=0)
    >>> batch.success.tolist(), batch.reasons
    ([True, False], [None, 'beyond_reach'])
    >>> batch[1].reason
    'beyond_reach'
    """

    configurations: FloatArray
    end_effectors: FloatArray
    error: FloatArray
    success: NDArray[np.bool_]
    iterations: NDArray[np.int64]
    reason_code: NDArray[np.int8]
    targets: FloatArray
    elapsed: float
    histories: list[list[IterationRecord] | None] | None = field(default=None, repr=False)

    def __len__(self) -> int:
        return int(self.success.size)

    @property
    def reasons(self) -> list[str | None]:
        """The reason of every target, as in :attr:`IKResult.reason`."""
        return [REASON_CODES[c] for c in self.reason_code.tolist()]

    def __getitem__(self, i: int) -> IKResult:
        """Target ``i`` as an :class:`IKResult` (``elapsed`` is the batch's mean)."""
        return IKResult(
            configuration=self.configurations[i].copy(),
            end_effector=self.end_effectors[i].copy(),
            error=float(self.error[i]),
            iterations=int(self.iterations[i]),
            success=bool(self.success[i]),
            reason=REASON_CODES[int(self.reason_code[i])],
            elapsed=self.elapsed / max(len(self), 1),
            target=self.targets[i].copy(),
            history=None if self.histories is None else self.histories[i],
        )

    def __repr__(self) -> str:
        return (
            f"BatchResult({len(self)} targets, {int(self.success.sum())} solved, "
            f"median error {float(np.median(self.error)) if len(self) else float('nan'):.3g}, "
            f"elapsed={self.elapsed:.3g} s)"
        )


@dataclasses.dataclass
class Outcome:
    """What :meth:`ParticleFilterIK.run` leaves of ``G`` clouds: each one's best."""

    best: FloatArray  # (G, n) radians, NaN where none
    has_best: NDArray[np.bool_]  # (G,)
    best_error: FloatArray  # (G,) scene units
    best_end_effector: NDArray[np.complex128]  # (G,)
    iterations: NDArray[np.int64]  # (G,)
    particles: FloatArray  # (G, N, n) radians: each cloud as it left the loop
    weights: FloatArray  # (G, N)
    answered: NDArray[np.bool_] | None = None  # (G,) by stage 0, without a cloud (None: none)

    @classmethod
    def answered_by(cls, hit: Direct, n_particles: int) -> Outcome:
        """The outcome of stage 0 (:func:`pfik.ik.direct.fold_start`) for ``G`` targets.

        The rows it did not answer are to be filled by :meth:`put`; their
        ``particles`` and ``weights`` are left unset (no cloud was built).
        """
        g, m = hit.theta.shape
        return cls(hit.theta, hit.found.copy(), hit.error, hit.end_effector,
                   np.zeros(g, dtype=np.int64), np.empty((g, n_particles, m)),
                   np.empty((g, n_particles)), hit.found)

    def put(self, rows: NDArray[np.intp], other: Outcome) -> None:
        """Rows ``rows`` from ``other``, the outcome of those targets' clouds."""
        for name in ("best", "has_best", "best_error", "best_end_effector", "iterations",
                     "particles", "weights"):
            getattr(self, name)[rows] = getattr(other, name)

    def store(self, rows: NDArray[np.intp], cloud: Cloud) -> None:
        """Keep the bests of ``cloud`` (one per row of ``rows``) and the cloud itself."""
        self.best[rows] = cloud.best
        self.has_best[rows] = cloud.has_best
        self.best_error[rows] = cloud.best_error
        self.best_end_effector[rows] = cloud.best_end_effector
        self.particles[rows] = cloud.particles
        self.weights[rows] = cloud.weights


def direct_result(hit: Direct, target: FloatArray, elapsed: float,
                  records: list[IterationRecord] | None = None) -> IKResult:
    """The :class:`IKResult` of a solve that stage 0 answered (``hit.found[0]``): no cloud,
    so ``particles`` is the one pose and ``weights`` is ``[1]``."""
    best = stages.wrap_exact(hit.theta[0])
    ee = hit.end_effector[0]
    return IKResult(configuration=best, end_effector=np.array([ee.real, ee.imag]),
                    error=float(hit.error[0]), iterations=0, success=True, reason=None,
                    elapsed=elapsed, target=target, history=records, particles=best[None].copy(),
                    weights=np.ones(1))


def direct_record(hit: Direct, target: FloatArray, feasibility: Any,
                  spec: Any) -> IterationRecord:
    """The record of stage 0's answer (``G = 1``): its candidates, all weight on the answer."""
    cand = hit.candidates[0]
    kin = forward_kinematics(cand, spec.chain.lengths, spec.base)
    weights = np.zeros(len(cand))
    weights[hit.chosen[0]] = 1.0
    return IterationRecord(
        iteration=0, particles=cand.copy(), weights=weights,
        errors=np.abs(kin.end_effector - complex(target[0], target[1])),
        feasible=feasibility(cand, kin), guided=np.ones(len(cand), dtype=bool),
        sigma=np.zeros(len(cand)), ess=1.0, resampled=False, indexes=None, mutated=0,
        best=stages.wrap_exact(hit.theta[0]), best_error=float(hit.error[0]),
    )


def iteration_record(cloud: Cloud, iteration: int, target: FloatArray, feasibility: Any,
                     after: Cloud | None = None) -> IterationRecord:
    """The record of one cloud (``G = 1``) after the weighting of ``iteration``.

    ``after`` is the cloud after selection and mutation (what they did goes
    in the record). For iteration 0, the initial cloud, the errors and
    ``fac()`` (``feasibility``, a :class:`pfik.ik.feasibility.Feasibility`)
    are computed for the record.
    """
    errors, feasible = cloud.errors[0], cloud.feasible[0]
    if iteration == 0:
        kin = cloud.kinematics
        assert kin is not None
        errors = np.abs(kin.end_effector[0] - complex(target[0], target[1]))
        feasible = feasibility(cloud.particles[0], Kinematics(*(a[0] for a in kin)))
    best, err = stages.estimate(cloud)
    return IterationRecord(
        iteration=iteration, particles=cloud.particles[0].copy(),
        weights=cloud.weights[0].copy(), errors=errors.copy(), feasible=feasible.copy(),
        guided=cloud.guided[0].copy(), sigma=cloud.step_sigma[0].copy(),
        ess=float(cloud.ess()[0]),
        resampled=False if after is None else bool(after.resampled[0]),
        indexes=None if after is None or not after.resampled[0] else after.indexes[0].copy(),
        mutated=0 if after is None else int(after.mutated[0]), best=best[0],
        best_error=float(err[0]),
    )


def miss_reason(out: Outcome, i: int, target: FloatArray, tolerance: float,
                feasibility: Any) -> str | None:
    """Why cloud ``i`` of an outcome missed ``target`` (``None``: it did not).

    A key of :data:`REASONS`; ``feasibility`` (a :class:`pfik.ik.feasibility.Feasibility`)
    tells an unreachable target from one the iterations did not reach.
    """
    if not out.has_best[i]:
        return "no_feasible_pose"
    if out.best_error[i] <= tolerance:
        return None
    return feasibility.unreachable_reason(target, tolerance)


def outcome_result(out: Outcome, i: int, target: FloatArray, tolerance: float, elapsed: float,
                   feasibility: Any, records: list[IterationRecord] | None = None) -> IKResult:
    """Cloud ``i`` of an outcome (:meth:`pfik.ik.ParticleFilterIK.run`) as an :class:`IKResult`."""
    err = float(out.best_error[i])
    ee = out.best_end_effector[i]
    best = stages.wrap_exact(out.best[i])
    if out.answered is not None and out.answered[i]:  # stage 0: no cloud, the one pose
        particles, weights = best[None].copy(), np.ones(1)
    else:
        particles, weights = out.particles[i].copy(), out.weights[i].copy()
    return IKResult(configuration=best, end_effector=np.array([ee.real, ee.imag]), error=err,
                    iterations=int(out.iterations[i]), success=bool(err <= tolerance),
                    reason=miss_reason(out, i, target, tolerance, feasibility), elapsed=elapsed,
                    target=target, history=records, particles=particles, weights=weights)
