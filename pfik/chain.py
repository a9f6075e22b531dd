"""Planar kinematic chains of revolute links (section 2 of the paper).

Angle convention, used everywhere in pfik
-----------------------------------------
A configuration is the vector ``theta`` of ``n`` joint angles in **radians**
(Definition 1 of the paper). ``theta[0]`` is the angle of the first link
measured counter-clockwise from the +x axis at the base; every later
``theta[i]`` is *relative*: the angle of link ``i`` measured from the
direction of link ``i - 1``. The absolute heading of link ``i`` is therefore
``theta[0] + ... + theta[i]``. Angles are wrapped to ``[-pi, pi)`` by
:func:`wrap_angles`; the paper's ``[0, 2 pi)`` is the same set of rotations.
Lengths, positions and thickness are in scene units.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pfik._random import as_generator
from pfik._validate import as_finite_array, as_number

__all__ = ["COLLINEAR", "Chain", "Kinematics", "collinear", "collinear_one", "forward_kinematics",
           "joints_one", "wrap_angles"]

FloatArray = NDArray[np.float64]


def wrap_angles(theta: ArrayLike) -> FloatArray:
    """Wrap angles (radians) to ``[-pi, pi)``.

    Examples
    --------
    >>> import numpy as np
    >>> wrap_angles([np.pi, 3 * np.pi / 2]).round(6).tolist()
    [-3.141593, -1.570796]
    """
    theta = np.asarray(theta, dtype=float)
    return (theta + np.pi) % (2.0 * np.pi) - np.pi


class Kinematics(NamedTuple):
    r"""Where every link of a batch of configurations is, as complex numbers.

    A point ``(x, y)`` of the plane is ``x + iy``; ``.real`` and ``.imag``
    give the coordinates (scene units, or whatever unit the lengths were in).

    Attributes
    ----------
    phi : (..., n) ndarray
        Absolute heading of every link, radians (the running sum of the
        relative joint angles, not wrapped).
    heading : (..., n) complex ndarray
        :math:`e^{i\varphi}`: the unit vector along every link.
    joints : (..., n + 1) complex ndarray
        Joint positions from the base :math:`x_0` to the end-effector :math:`x_n`.
    """

    phi: FloatArray
    heading: NDArray[np.complex128]
    joints: NDArray[np.complex128]

    @property
    def end_effector(self) -> NDArray[np.complex128]:
        """``x_n``, shape ``(...,)``."""
        return self.joints[..., -1]

    def offsets(self) -> NDArray[np.complex128]:
        """Offsets ``x_n - x_j`` from every joint ``j < n`` to the end-effector, ``(..., n)``.

        Turning joint ``j`` by ``d`` radians moves the end-effector by
        ``i d (x_n - x_j)`` to first order: these are the Jacobian's columns.
        """
        return self.joints[..., -1:] - self.joints[..., :-1]


def forward_kinematics(
    theta: NDArray[np.float64], lengths: NDArray[np.float64], base: complex = 0j
) -> Kinematics:
    r"""The one vectorised forward-kinematics kernel of pfik (Definition 1 of the paper).

    With points of the plane as complex numbers,

    .. math::

        x_0 = \text{base}, \qquad x_{i+1} = x_i + L_i\, e^{i \varphi_i}, \qquad
        \varphi_i = \theta_0 + \dots + \theta_i.

    :class:`Chain`, the collision checker (in its working frame), the
    swept-motion test and the particle filter all call this function, so there
    is one definition of where a link is.

    Parameters
    ----------
    theta : (..., n) ndarray of float
        Relative joint angles, radians. Not validated (the callers are inner
        loops that validated once); see :meth:`Chain.check_configuration`.
    lengths : (n,) ndarray of float
        Link lengths.
    base : complex, optional
        Position of the base, ``x + iy``, in the unit of ``lengths``.

    Returns
    -------
    Kinematics

    Examples
    --------
    >>> import numpy as np
    >>> k = forward_kinematics(np.array([0.0, np.pi / 2]), np.array([1.0, 2.0]), base=1j)
    >>> np.round(k.joints, 12).tolist()
    [1j, (1+1j), (1+3j)]
    >>> np.round(k.offsets(), 12).tolist()
    [(1+2j), 2j]
    """
    # (np.add.accumulate is what cumsum calls, the same sums bit for bit, without
    # its wrapper: this kernel runs on a few angles thousands of times per plan.)
    phi = np.add.accumulate(theta, axis=-1)
    heading = np.exp(phi * 1j)
    joints = np.empty((*phi.shape[:-1], phi.shape[-1] + 1), dtype=np.complex128)
    joints[..., 0] = base
    np.add.accumulate(heading * lengths, axis=-1, out=joints[..., 1:])
    if base:
        joints[..., 1:] += base
    return Kinematics(phi, heading, joints)


def joints_one(theta: Sequence[float], lengths: Sequence[float], base: complex = 0j) -> list[complex]:
    """The joint positions of one configuration, base to end-effector, in Python scalars.

    :func:`forward_kinematics` for a single pose (angles in radians, lengths
    in scene units), for loops that step one pose at a time, where numpy's
    fixed cost per call is most of the work. The same sums in the same order,
    with the headings from :func:`math.cos` and :func:`math.sin`; tests check
    the two kernels agree.

    >>> points = joints_one([0.0, math.pi / 2], [1.0, 2.0], 1j)
    >>> [complex(round(p.real, 12), round(p.imag, 12)) for p in points]
    [1j, (1+1j), (1+3j)]
    """
    out = [base]
    phi, x = 0.0, 0j
    for t, length in zip(theta, lengths, strict=True):
        phi += t
        x += length * complex(math.cos(phi), math.sin(phi))
        out.append(x + base if base else x)
    return out


#: Links whose directions differ by at most this sine lie on one line (:func:`collinear`).
COLLINEAR = 1e-9


def collinear(joints: NDArray[np.complex128]) -> NDArray[np.bool_]:
    """Whether the links of each pose lie on one line (straight, or folded back on itself).

    There the position Jacobian has rank one: turning the joints moves the
    end-effector only across the line, never nearer the base or farther from
    it, to first order.

    Parameters
    ----------
    joints : (G, n + 1) complex ndarray
        Joint positions of ``G`` poses, e.g. ``forward_kinematics(...).joints``.

    Returns
    -------
    (G,) ndarray of bool

    Examples
    --------
    >>> import numpy as np
    >>> lengths = np.array([1.0, 0.8, 0.6])
    >>> poses = np.array([[0.3, 0.0, 0.0], [0.3, np.pi, 0.0], [0.3, 0.2, 0.0]])
    >>> collinear(forward_kinematics(poses, lengths).joints).tolist()
    [True, True, False]
    """
    v = np.diff(joints, axis=1)
    cross = (v[:, 1:] * v[:, :1].conj()).imag
    return np.all(np.abs(cross) <= COLLINEAR * np.abs(v[:, 1:]) * np.abs(v[:, :1]), axis=1)


def collinear_one(points: list[complex]) -> bool:
    """:func:`collinear` of one pose given as a list of joint positions, in Python scalars."""
    v0 = points[1] - points[0]
    for a, b in itertools.pairwise(points[1:]):
        v = b - a
        if abs((v * v0.conjugate()).imag) > COLLINEAR * abs(v) * abs(v0):
            return False
    return True


class Chain:
    """A planar chain of ``n`` revolute links with a fixed base.

    Parameters
    ----------
    lengths : sequence of float
        Link lengths in scene units, each finite and > 0. ``n = len(lengths) >= 1``.
    base : (2,) array_like, optional
        Position of the fixed base joint ``x_0`` in scene units. Default ``(0, 0)``.
    limits : (n, 2) array_like, optional
        Lower and upper limit of each joint angle in radians, in the relative
        convention of the module docstring, with ``-pi <= lower <= upper <= pi``.
        ``None`` (default) means every joint turns freely.
    thickness : float, optional
        Width of every link in scene units (links are rectangles of this width
        around the segment between joints, see :mod:`pfik.collision`). ``0`` means
        segments. Default ``0``.

    Examples
    --------
    >>> arm = Chain([1.0, 0.8, 0.6])
    >>> arm.end_effector([0.0, 0.0, 0.0]).tolist()
    [2.4, 0.0]
    >>> arm.joint_positions(np.zeros((5, 3))).shape
    (5, 4, 2)
    """

    lengths: FloatArray
    base: FloatArray
    limits: FloatArray | None
    thickness: float

    def __init__(
        self,
        lengths: ArrayLike,
        base: ArrayLike = (0.0, 0.0),
        limits: ArrayLike | None = None,
        thickness: float = 0.0,
    ) -> None:
        lengths = as_finite_array(lengths, "lengths", shape=(-1,))
        if lengths.size < 1:
            raise ValueError("lengths: expected at least one link length, got an empty sequence")
        if np.any(lengths <= 0):
            bad = float(lengths[lengths <= 0][0])
            raise ValueError(f"lengths: every link length must be > 0 (scene units), got {bad!r}")
        base = as_finite_array(base, "base", shape=(2,))
        if limits is not None:
            limits = as_finite_array(limits, "limits", shape=(lengths.size, 2))
            if np.any(limits[:, 0] > limits[:, 1]):
                i = int(np.flatnonzero(limits[:, 0] > limits[:, 1])[0])
                raise ValueError(
                    f"limits: joint {i} has lower {float(limits[i, 0])!r} > upper {float(limits[i, 1])!r}; "
                    "expected lower <= upper (radians)"
                )
            if np.any(limits < -np.pi - 1e-12) or np.any(limits > np.pi + 1e-12):
                raise ValueError(
                    f"limits: expected values in [-pi, pi] radians, got {limits.tolist()!r}"
                )
            limits.setflags(write=False)
        thickness = as_number(thickness, "thickness", "a finite value >= 0 (scene units)")
        if thickness < 0:
            raise ValueError(f"thickness: expected a finite value >= 0 (scene units), got {thickness!r}")
        lengths.setflags(write=False)
        base.setflags(write=False)
        self.lengths = lengths
        self.base = base
        self.limits = limits
        self.thickness = thickness

    # -- basic properties -------------------------------------------------
    @property
    def n_links(self) -> int:
        """Number of links ``n`` (and of joint angles)."""
        return int(self.lengths.size)

    @property
    def reach(self) -> float:
        """Largest distance from the base the end-effector can reach (scene units)."""
        return float(self.lengths.sum())

    @property
    def inner_reach(self) -> float:
        """Smallest distance from the base the end-effector can reach, ignoring limits.

        Non-zero when one link is longer than all the others together.
        """
        longest = float(self.lengths.max())
        return max(0.0, 2.0 * longest - self.reach)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Chain):
            return NotImplemented
        same_limits = (self.limits is None and other.limits is None) or (
            self.limits is not None
            and other.limits is not None
            and np.array_equal(self.limits, other.limits)
        )
        return (
            np.array_equal(self.lengths, other.lengths)
            and np.array_equal(self.base, other.base)
            and same_limits
            and self.thickness == other.thickness
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        parts = [f"lengths={self.lengths.tolist()}", f"base={self.base.tolist()}"]
        if self.limits is not None:
            parts.append(f"limits={self.limits.tolist()}")
        if self.thickness:
            parts.append(f"thickness={self.thickness}")
        return f"Chain({', '.join(parts)})"

    # -- configurations ---------------------------------------------------
    def check_configuration(self, theta: ArrayLike, name: str = "theta") -> FloatArray:
        """Return ``theta`` as a float array with last axis ``n``, or raise ``ValueError``.

        The error names the argument, the expected shape and what was wrong.
        """
        arr = np.asarray(theta, dtype=float)
        if arr.ndim == 0 or arr.shape[-1] != self.n_links:
            raise ValueError(
                f"{name}: expected joint angles of shape (..., {self.n_links}) in radians, "
                f"got shape {arr.shape}"
            )
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name}: joint angles must be finite, got non-finite values")
        return arr

    def within_limits(self, theta: ArrayLike) -> NDArray[np.bool_]:
        """Whether each configuration (last axis ``n``) respects the joint limits.

        Angles are rotations: ``theta`` is within ``[lower, upper]`` when one of
        ``theta + 2 pi k`` is, i.e. when ``(theta - lower) mod 2 pi <= upper - lower``.
        (Wrapping to ``[-pi, pi)`` first would put ``+pi`` at ``-pi`` and call a
        joint at its upper limit ``pi`` outside.)

        Examples
        --------
        >>> arm = Chain([1.0, 1.0], limits=[[-3.0, np.pi], [0.0, 1.0]])
        >>> arm.within_limits([[np.pi, 0.5], [np.pi + 2 * np.pi, 0.5], [-3.1, 0.5]]).tolist()
        [True, True, False]
        """
        theta = self.check_configuration(theta)
        if self.limits is None:
            return np.ones(theta.shape[:-1], dtype=bool)
        lower, upper = self.limits[:, 0], self.limits[:, 1]
        return np.all(np.mod(theta - lower, 2.0 * np.pi) <= upper - lower, axis=-1)

    def absolute_angles(self, theta: ArrayLike) -> FloatArray:
        """Heading of every link from the +x axis in radians (not wrapped).

        Shape ``(..., n)``, the running sum of the relative angles.
        """
        return np.cumsum(self.check_configuration(theta), axis=-1)

    # -- forward kinematics -------------------------------------------------
    def joint_positions(self, theta: ArrayLike) -> FloatArray:
        """Positions of the joints, from the base to the end-effector, in scene units.

        Shape ``(..., n + 1, 2)``.
        ``x_0`` is the base and ``x_n`` the end-effector. Vectorised over any
        batch shape of ``theta``.
        """
        joints = self.kinematics(theta).joints
        return np.stack((joints.real, joints.imag), axis=-1)

    def kinematics(self, theta: ArrayLike) -> Kinematics:
        """:func:`forward_kinematics` of validated ``theta`` (radians), in scene units."""
        return forward_kinematics(self.check_configuration(theta), self.lengths, self.base_point)

    @property
    def base_point(self) -> complex:
        """The base ``x_0`` as the complex number ``x + iy`` (scene units)."""
        return complex(self.base[0], self.base[1])

    def end_effector(self, theta: ArrayLike) -> FloatArray:
        """Position of the end-effector ``x_e`` in scene units, shape ``(..., 2)``."""
        ee = self.kinematics(theta).end_effector
        return np.stack((ee.real, ee.imag), axis=-1)

    def segments(self, theta: ArrayLike) -> FloatArray:
        """Links as segments from joint to joint.

        Shape ``(..., n, 2, 2)``: ``[..., i, 0]`` is the start of link ``i``, ``[..., i, 1]`` its end.
        """
        joints = self.joint_positions(theta)
        return np.stack((joints[..., :-1, :], joints[..., 1:, :]), axis=-2)

    def jacobian(self, theta: ArrayLike) -> FloatArray:
        """Jacobian of the end-effector position with respect to the joint angles.

        Shape ``(..., 2, n)``.

        Column ``j`` is the velocity of the end-effector (scene units per radian)
        when joint ``j`` turns: rotating joint ``j`` moves every link from ``j``
        on, so the column is the end-effector's offset from joint ``j`` turned
        by 90 degrees.
        """
        offset = self.kinematics(theta).offsets()  # (..., n), complex
        return np.stack((-offset.imag, offset.real), axis=-2)

    def link_lever_arms(self) -> FloatArray:
        r"""Upper bound on the distance from joint ``j`` to any point of link ``i``.

        Returns ``(n, n)`` with entry :math:`[j, i] = \sum_{k=j}^{i} l_k` for :math:`j \le i`
        and 0 otherwise. Turning joint ``j`` by ``d`` radians moves a point of link
        ``i`` by at most ``lever[j, i] * |d|`` scene units; the swept-motion check
        uses this bound.
        """
        csum = np.concatenate(([0.0], np.cumsum(self.lengths)))
        idx = np.arange(self.n_links)
        lever = csum[idx[None, :] + 1] - csum[idx[:, None]]
        return np.where(idx[:, None] <= idx[None, :], lever, 0.0)

    def sample(
        self, size: int | Sequence[int] = 1, rng: int | np.random.Generator | None = None
    ) -> FloatArray:
        """Uniformly random configurations within the limits, in radians.

        Shape ``(*size, n)``; ``rng`` is a seed or a ``numpy.random.Generator``.
        """
        gen = as_generator(rng)
        shape = ((size,) if isinstance(size, int) else tuple(size)) + (self.n_links,)
        if self.limits is None:
            return gen.uniform(-np.pi, np.pi, size=shape)
        # Generator.uniform's own formula, low + (high - low) * random(): the
        # same numbers from the same draws. Given arrays of bounds, uniform
        # took 17 us for 12 poses of 3 links, this 5 us (scalar bounds, above:
        # 3 us); the filter's mutations sample every few iterations.
        lo, hi = self.limits[:, 0], self.limits[:, 1]
        return lo + (hi - lo) * gen.random(shape)
