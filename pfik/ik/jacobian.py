r"""The Jacobian baseline of section 2.1: pseudo-inverse plus a null-space task.

Resolved motion rate control moves the joints by

.. math::

    \Delta\theta = J^{+} \Delta X + \alpha \left(I - J^{+} J\right) \Delta z

where :math:`J` is the :math:`2 \times n` position Jacobian, :math:`J^{+}` its
Moore-Penrose pseudo-inverse (the minimum-norm joint motion achieving the
*main task* :math:`\Delta X`, a small move of the end-effector towards the
target), :math:`I - J^{+} J` the projector onto the null space of :math:`J`
(joint motions that leave the end-effector where it is) and :math:`\Delta z` a
*secondary task* in joint space, weighted by the gain :math:`\alpha`. Because
the secondary task is projected onto the null space, it only uses the
redundancy the main task leaves over.

pfik keeps this method to compare the particle filter with. Its failure
modes are the point of notebook 03:

* **Singularities.** At the straight pose (all angles zero) every column of
  ``J`` is perpendicular to the arm, so a target along the arm is in the null
  space of :math:`J^{T}` and :math:`J^{+} \Delta X = 0`: the arm cannot move (``"singular"``).
* **Local minima.** The end-effector heads straight for the target; an
  obstacle in the way stops it (``"collision"`` -- the next step would touch
  it) or a secondary task balances the main one (``"stalled"``).

Secondary tasks are functions ``dz(theta) -> (n,)`` (radians); two are
provided: :func:`joint_centring` and :func:`obstacle_clearance`.

References
----------
A. Liégeois, "Automatic supervisory control of the configuration and behavior
of multibody mechanisms", IEEE Trans. SMC 7(12), 1977 (the null-space term).

Y. Nakamura, *Advanced Robotics: Redundancy and Optimization*, Addison-Wesley
1991.

Examples
--------
>>> import pfik
>>> arm = pfik.Chain([1.0, 0.8, 0.6])
>>> res = solve_jacobian(arm, (1.2, 0.9), initial=[0.3, 0.3, 0.3], tolerance=1e-6)
>>> res.success
True
>>> solve_jacobian(arm, (1.5, 0.0), initial=[0.0, 0.0, 0.0]).reason
'singular'
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pfik._validate import as_finite_array
from pfik.chain import Chain, wrap_angles
from pfik.ik.feasibility import Checker
from pfik.ik.result import IKResult, IterationRecord

__all__ = [
    "joint_centring",
    "null_space_projector",
    "obstacle_clearance",
    "solve_jacobian",
    "step",
]

FloatArray = NDArray[np.float64]
SecondaryTask = Callable[[FloatArray], ArrayLike]


def null_space_projector(jacobian: ArrayLike, rcond: float = 1e-10) -> FloatArray:
    r"""The projector :math:`I - J^{+} J` for a ``(2, n)`` Jacobian: motions the end-effector does not see.

    Examples
    --------
    >>> import pfik
    >>> J = pfik.Chain([1.0, 1.0, 1.0]).jacobian([0.3, 0.4, 0.5])
    >>> P = null_space_projector(J)
    >>> bool(np.allclose(J @ P, 0.0))
    True
    """
    J = np.asarray(jacobian, dtype=float)
    return np.eye(J.shape[1]) - np.linalg.pinv(J, rcond=rcond) @ J


def step(
    chain: Chain,
    theta: ArrayLike,
    dx: ArrayLike,
    alpha: float = 0.0,
    secondary: SecondaryTask | None = None,
    rcond: float = 1e-6,
) -> FloatArray:
    r"""One step :math:`J^{+} \Delta X + \alpha (I - J^{+} J) \Delta z` of section 2.1 (radians).

    Parameters
    ----------
    chain : Chain
        The arm.
    theta : (n,) array_like
        Current configuration, radians.
    dx : (2,) array_like
        Desired end-effector displacement (the main task), scene units.
    alpha : float
        Gain of the secondary task.
    secondary : callable, optional
        ``dz(theta) -> (n,)``, the secondary task in joint space.
    rcond : float
        Singular values below ``rcond`` times the largest are treated as zero
        by the pseudo-inverse (see :func:`numpy.linalg.pinv`).

    Examples
    --------
    >>> import pfik
    >>> arm = pfik.Chain([1.0, 1.0])
    >>> step(arm, [0.0, np.pi / 2], [0.0, 0.1]).round(6).tolist()  # up 0.1 from (1, 1)
    [0.1, -0.1]
    """
    theta = np.asarray(theta, dtype=float)
    J = chain.jacobian(theta)
    J_pinv = np.linalg.pinv(J, rcond=rcond)
    d = J_pinv @ np.asarray(dx, dtype=float)
    if secondary is not None and alpha != 0.0:
        dz = np.asarray(secondary(theta), dtype=float).reshape(chain.n_links)
        d = d + alpha * (dz - J_pinv @ (J @ dz))
    return d


def joint_centring(chain: Chain, centre: ArrayLike | None = None) -> SecondaryTask:
    """Secondary task pulling every joint towards ``centre`` (radians).

    The default centre is the middle of each joint's limits, or 0 (a straight
    joint) for a chain without limits. ``dz = -(theta - centre)``, wrapped.
    """
    if centre is None:
        c = (
            np.zeros(chain.n_links)
            if chain.limits is None
            else chain.limits.mean(axis=1)
        )
    else:
        c = as_finite_array(centre, "centre", (chain.n_links,))

    def dz(theta: FloatArray) -> FloatArray:
        return -wrap_angles(np.asarray(theta, dtype=float) - c)

    return dz


def obstacle_clearance(checker: object, delta: float = 1e-4) -> SecondaryTask:
    """Secondary task climbing the clearance gradient (away from obstacles).

    ``dz`` is the central finite-difference gradient of
    ``checker.clearance(theta)`` (scene units per radian), e.g. of a
    :class:`pfik.collision.CollisionChecker`; the ``2 n`` configurations go to
    the checker in one batch.
    """
    clearance = getattr(checker, "clearance", None)
    if not callable(clearance):
        raise ValueError(
            f"checker: expected an object with a clearance(thetas) method, "
            f"got {type(checker).__name__}"
        )

    def dz(theta: FloatArray) -> FloatArray:
        theta = np.asarray(theta, dtype=float)
        n = theta.size
        offsets = np.concatenate((np.eye(n), -np.eye(n))) * delta
        values = np.asarray(clearance(theta + offsets), dtype=float)
        return (values[:n] - values[n:]) / (2 * delta)

    return dz


def solve_jacobian(
    chain: Chain,
    target: ArrayLike,
    initial: ArrayLike | None = None,
    *,
    alpha: float = 0.0,
    secondary: SecondaryTask | None = None,
    checker: Checker | None = None,
    gain: float = 1.0,
    max_step: float = 0.2,
    max_joint_step: float | None = 0.3,
    tolerance: float = 1e-3,
    max_iterations: int = 200,
    rcond: float = 1e-6,
    history: bool = False,
) -> IKResult:
    """Resolved motion rate control towards ``target`` (section 2.1), for comparison.

    Each iteration asks the end-effector to move by ``dX = gain * (target -
    x_e)``, shortened to at most ``max_step`` scene units, and applies
    :func:`step`. It stops when the end-effector is within ``tolerance``, when
    it cannot move any more, when the next pose would collide, or after
    ``max_iterations``.

    Parameters
    ----------
    chain : Chain
        The arm.
    target : (2,) array_like
        Target of the end-effector, scene units.
    initial : (n,) array_like, optional
        Start configuration, radians; default all zeros.
    alpha : float
        Gain of the secondary task (0: pure pseudo-inverse).
    secondary : callable, optional
        ``dz(theta) -> (n,)``, e.g. :func:`joint_centring` or
        :func:`obstacle_clearance`.
    checker : object with ``in_collision``, optional
        When given, a step that would put the arm in collision ends the solve
        (reason ``"collision"``) at the last free pose.
    gain : float
        Fraction of the remaining error asked for per iteration, in ``(0, 1]``.
    max_step : float
        Longest end-effector move asked for per iteration, scene units.
    max_joint_step : float or None
        Largest joint motion per iteration, radians: a longer step is scaled
        down (near a singularity :math:`J^{+}` asks for huge joint velocities).
        ``None`` applies the step as it is.
    tolerance : float
        Success distance, scene units.
    max_iterations : int
        Iteration limit.
    rcond : float
        Cut-off of the pseudo-inverse (relative singular value).
    history : bool
        Keep one :class:`~pfik.ik.result.IterationRecord` (a one-particle
        "cloud") per iteration, to draw the path.

    Returns
    -------
    IKResult
        ``reason`` is ``None`` on success, else ``"beyond_reach"``,
        ``"singular"`` (no joint motion moves the end-effector towards the
        target), ``"stalled"`` (the step vanished or stopped helping: a local
        minimum), ``"collision"`` or ``"max_iterations"``.
    """
    t0 = time.perf_counter()
    tgt = as_finite_array(target, "target", (2,))
    theta = (
        np.zeros(chain.n_links)
        if initial is None
        else as_finite_array(initial, "initial", (chain.n_links,))
    )
    if not 0.0 < gain <= 1.0:
        raise ValueError(f"gain: expected a fraction in (0, 1], got {gain!r}")
    if not max_step > 0:
        raise ValueError(f"max_step: expected a distance > 0 in scene units, got {max_step!r}")
    if not tolerance > 0:
        raise ValueError(f"tolerance: expected a distance > 0 in scene units, got {tolerance!r}")
    records: list[IterationRecord] | None = [] if history else None

    def err_of(th: FloatArray) -> float:
        return float(np.hypot(*(chain.end_effector(th) - tgt)))

    def record(k: int, th: FloatArray, e: float) -> None:
        if records is not None:
            records.append(
                IterationRecord(
                    iteration=k, particles=th[None].copy(), weights=np.ones(1),
                    errors=np.array([e]), feasible=np.ones(1, dtype=bool),
                    guided=np.ones(1, dtype=bool), sigma=np.zeros(1), ess=1.0,
                    resampled=False, indexes=None, mutated=0, best=th.copy(), best_error=e,
                )
            )

    e = err_of(theta)
    record(0, theta, e)
    reason: str | None = None
    k = 0
    best_e, since_best = e, 0
    while e > tolerance:
        if k >= max_iterations:
            reason = "max_iterations"
            break
        dx = gain * (tgt - chain.end_effector(theta))
        norm = float(np.hypot(*dx))
        if norm > max_step:
            dx *= max_step / norm
        J = chain.jacobian(theta)
        toward = np.linalg.pinv(J, rcond=rcond) @ dx
        if np.max(np.abs(toward)) < 1e-12:
            # dX lies in the null space of J^T: no joint motion helps.
            reason = "singular"
            break
        d = step(chain, theta, dx, alpha, secondary, rcond)
        biggest = float(np.max(np.abs(d)))
        if max_joint_step is not None and biggest > max_joint_step:
            d *= max_joint_step / biggest
        nxt = theta + d
        if checker is not None and bool(np.asarray(checker.in_collision(nxt[None]))[0]):
            reason = "collision"
            break
        theta, e = nxt, err_of(nxt)
        k += 1
        record(k, theta, e)
        if e < best_e * (1 - 1e-9):
            best_e, since_best = e, 0
        else:
            since_best += 1
            if since_best >= 20:  # twenty steps without progress: a local minimum
                reason = "stalled"
                break
    if reason is not None:
        r = float(np.hypot(*(tgt - chain.base)))
        if r > chain.reach + tolerance or r < chain.inner_reach - tolerance:
            reason = "beyond_reach"
    theta = wrap_angles(theta)
    return IKResult(
        configuration=theta,
        end_effector=chain.end_effector(theta),
        error=e,
        iterations=k,
        success=reason is None,
        reason=reason,
        elapsed=time.perf_counter() - t0,
        target=tgt,
        history=records,
    )
