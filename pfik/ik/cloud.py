"""The two things a particle filter's stages work on: its settings and its cloud.

* :class:`FilterSpec` -- what stays fixed over a solve: the arm's arrays, the
  number of particles, the width ``sigma``, the proposals and their mixing
  fractions, the resampling scheme and threshold, and the mutation settings;
* :class:`Cloud` -- the state after a stage: the particles (joint angles,
  radians), their weights, errors and feasibility, and the best feasible
  pose seen so far. It is a ``NamedTuple``: the stages of
  :mod:`pfik.ik.stages` never change a cloud, they return a new one, so
  stepping them by hand gives exactly what :meth:`pfik.ik.ParticleFilterIK.solve`
  gives, and nothing carries from one solve to the next.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from pfik.chain import Chain, Kinematics, wrap_angles
from pfik.ik.proposals import Proposal
from pfik.ik.resampling import effective_sample_size

__all__ = ["MAX_PARTICLES", "Cloud", "FilterSpec", "project", "wrap_exact"]

#: Most particles a filter may have. A cloud of ``N`` particles of an
#: ``n``-link arm holds a few dozen ``(N, n)`` arrays (angles, joints, weights,
#: proposals), so 1e5 particles of a 20-link arm take about 1 GB: more would
#: exhaust the machine before the first iteration.
MAX_PARTICLES = 100_000

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True, eq=False)
class FilterSpec:
    """The fixed settings of a particle filter (see :class:`pfik.ik.ParticleFilterIK`).

    Attributes
    ----------
    chain : Chain
        The arm (lengths and base in scene units, limits in radians).
    n_particles : int
        ``N``.
    sigma : float
        Width (radians) of the initial cloud around the start and of the
        mutation's clones.
    proposals : tuple of (float, Proposal)
        The predict stage's moves with their mixing fractions (summing to 1).
    resampling : str
        filterpy scheme of the resample stage.
    ess_threshold : float
        Resample when the effective sample size is below ``ess_threshold * N``.
    start_scale : float
        Joint-space distance (radians) over which the weights' preference for
        poses near the start decays; ``inf``: no preference.
    patience : int or None
        Iterations without a 1 % improvement after which mutation re-spreads
        the lighter half of the cloud; ``None`` never.
    direct : float or None
        Stage 0 (:mod:`pfik.ik.direct`): fold the start itself when it is
        farther than ``direct * reach`` from the target; ``None``: no stage 0.

    Derived, read-only: ``reach``, ``base`` (``x + iy``) and ``limits`` of
    the chain, ``kappa``, the concentration ``1 / start_scale^2`` of the
    weights' preference for the start, and ``s2_floor``, the floor of the
    likelihood's squared width (scene units squared).
    """

    chain: Chain
    n_particles: int
    sigma: float
    proposals: tuple[tuple[float, Proposal], ...]
    resampling: str = "systematic"
    ess_threshold: float = 0.0
    start_scale: float = np.pi
    patience: int | None = 3
    direct: float | None = None
    reach: float = field(init=False, repr=False)
    base: complex = field(init=False, repr=False)
    limits: FloatArray | None = field(init=False, repr=False)
    kappa: float = field(init=False, repr=False)
    s2_floor: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        # Where each particle's draw in [0, 1) picks the next proposal.
        edges = np.cumsum([f for f, _ in self.proposals])[:-1]
        object.__setattr__(self, "edges", edges)
        object.__setattr__(self, "_fresh", self.fresh_arrays(1))
        # Constants the stages read at every iteration, computed once (the
        # chain's reach, for one, is a sum).
        reach = self.chain.reach
        object.__setattr__(self, "reach", reach)
        object.__setattr__(self, "base", self.chain.base_point)
        object.__setattr__(self, "limits", self.chain.limits)
        object.__setattr__(self, "kappa", 0.0 if np.isinf(self.start_scale) else 1.0 / self.start_scale**2)
        # A floor far below rounding keeps -e^2 / 2 s^2 finite when a particle
        # sits exactly on the target (folding particles do).
        object.__setattr__(self, "s2_floor", (1e-30 * reach) ** 2)

    def fresh_arrays(self, g: int) -> dict[str, NDArray]:
        """The arrays of ``g`` new clouds that do not depend on the start (read-only).

        The stages never write into a cloud's arrays (they replace them), so
        the fields that start out alike can share one array, and one solve
        (``g = 1``) can take them from the spec ready-made.
        """
        if g == 1 and hasattr(self, "_fresh"):
            return self._fresh
        n, m = self.n_particles, self.chain.n_links
        no, zero, inf = np.zeros(g, dtype=bool), np.zeros(g, dtype=np.int64), np.full(g, np.inf)
        out = dict(
            weights=np.full((g, n), 1.0 / n), errors=np.full((g, n), np.nan),
            feasible=np.ones((g, n), dtype=bool), guided=np.zeros((g, n), dtype=bool),
            step_sigma=np.full((g, n), self.sigma), start_pending=no,
            best=np.full((g, m), np.nan), has_best=no, best_error=inf,
            best_end_effector=np.full(g, complex("nan")), best_distance=inf, stall=zero,
            failures=zero, blocked=no, respreads=zero, resampled=no,
            indexes=np.tile(np.arange(n), (g, 1)), mutated=zero,
        )
        for arr in out.values():
            arr.setflags(write=False)
        return out



class Cloud(NamedTuple):
    """``G`` particle clouds between two stages (never changed in place).

    One solve is one cloud (``G = 1``); a batch of targets is one cloud per
    target, all stepped by the same vectorised stages. Below, ``N`` is the
    number of particles and ``n`` of joints.

    Attributes
    ----------
    particles : (G, N, n) ndarray
        Joint angles, radians, wrapped to ``[-pi, pi)`` and within the limits.
    kinematics : Kinematics or None
        Forward kinematics of ``particles`` (scene units), when known.
    weights : (G, N) ndarray
        Normalised weights of each cloud (all zero when none is feasible).
    errors : (G, N) ndarray
        End-effector distance to the target, scene units (NaN: not scored).
    feasible : (G, N) ndarray of bool
        ``fac()`` at the last weighting (False: infeasible, or not checked).
    guided : (G, N) ndarray of bool
        Which particles took another proposal than the random walk in the last predict.
    step_sigma : (G, N) ndarray
        Random-walk width each particle used in the last predict (0 for others).
    start : (G, n) ndarray
        The start configuration ``R_0`` of each cloud, radians.
    start_end_effector : (G,) complex ndarray
        Where the start puts the end-effector, ``x + iy`` (scene units).
    start_pending : (G,) ndarray of bool
        The start waits to be checked with the next batch of particles.
    best : (G, n) ndarray
        Best feasible pose seen (within tolerance: the one nearest the start);
        NaN where ``has_best`` is False.
    has_best : (G,) ndarray of bool
    best_error : (G,) ndarray
        Its end-effector error, scene units (``inf`` when none).
    best_end_effector : (G,) complex ndarray
        Where it puts the end-effector, ``x + iy``.
    best_distance : (G,) ndarray
        Its joint-space distance from the start, radians (``inf`` unless within tolerance).
    stall : (G,) ndarray of int
        Iterations since the best error last improved by 1 %.
    failures : (G,) ndarray of int
        Consecutive regenerations of a wholly infeasible cloud.
    blocked : (G,) ndarray of bool
        The last weighting found particles on the target, every one infeasible.
    respreads : (G,) ndarray of int
    resampled : (G,) ndarray of bool
        Whether the last resample stage resampled each cloud.
    indexes : (G, N) ndarray of int
        filterpy's indexes of that resample (``arange(N)`` where it did not).
    mutated : (G,) ndarray of int
        Particles the last mutate stage replaced.
    """

    particles: FloatArray
    kinematics: Kinematics | None
    weights: FloatArray
    errors: FloatArray
    feasible: BoolArray
    guided: BoolArray
    step_sigma: FloatArray
    start: FloatArray
    start_end_effector: NDArray[np.complex128]
    start_pending: BoolArray
    best: FloatArray
    has_best: BoolArray
    best_error: FloatArray
    best_end_effector: NDArray[np.complex128]
    best_distance: FloatArray
    stall: NDArray[np.int64]
    failures: NDArray[np.int64]
    blocked: BoolArray
    respreads: NDArray[np.int64]
    resampled: BoolArray
    indexes: NDArray[np.intp]
    mutated: NDArray[np.int64]

    @property
    def n_clouds(self) -> int:
        return int(self.particles.shape[0])

    def take(self, groups: NDArray[np.intp]) -> Cloud:
        """The clouds ``groups`` only (a new Cloud; the kinematics follow)."""
        kin = self.kinematics
        fields = [v[groups] if isinstance(v, np.ndarray) else v for v in self]
        cloud = Cloud(*fields)
        if kin is not None:
            cloud = cloud._replace(kinematics=type(kin)(*(a[groups] for a in kin)))
        return cloud

    def ess(self) -> FloatArray:
        """Effective sample size ``1 / sum(w^2)`` of each cloud's weights (0 when all zero)."""
        return np.array([effective_sample_size(w) for w in self.weights])


def project(theta: FloatArray, spec: FilterSpec) -> FloatArray:
    """Wrap to ``[-pi, pi)`` and clip into the joint limits (in place, returned)."""
    theta += np.pi
    theta %= 2.0 * np.pi
    theta -= np.pi
    if spec.limits is not None:
        # (np.clip's answer for angles, without its Python wrapper's cost)
        np.minimum(np.maximum(theta, spec.limits[:, 0], out=theta), spec.limits[:, 1], out=theta)
    return theta


def wrap_exact(theta: FloatArray) -> FloatArray:
    """A copy wrapped to ``[-pi, pi)``, angles already in range left bit for bit.

    The planner hands poses back in as the next start, and compares them.
    """
    inside = (theta >= -np.pi) & (theta < np.pi)
    if np.count_nonzero(inside) == inside.size:  # (cheaper than .all() on a few angles)
        return theta.copy()
    return np.where(inside, theta, wrap_angles(theta))
