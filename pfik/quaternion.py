r"""Unit quaternions for composing the rotations of a planar chain (section 3).

The paper represents link rotations with unit quaternions: a rotation by
:math:`\theta` radians about the unit axis :math:`n` is
:math:`q = (\cos(\theta/2), \sin(\theta/2)\, n)` and turns a vector :math:`v` into
:math:`q v q^{-1}`. In the plane every axis is ``z``,
so composing the joint rotations of a chain is quaternion multiplication, and
the heading of link :math:`i` comes from the product :math:`q_0 q_1 \cdots q_i`.

This module keeps that formulation visible and testable. The fast closed form
in :class:`pfik.Chain` (cumulative sums of angles) is what pfik uses; the
tests check that the two agree to 1e-12.

Quaternions are arrays ``(..., 4)`` ordered ``(w, x, y, z)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pfik.chain import Chain

__all__ = ["conjugate", "forward_kinematics", "from_axis_angle", "multiply", "rotate"]

FloatArray = NDArray[np.float64]
Z_AXIS = np.array([0.0, 0.0, 1.0])


def from_axis_angle(angle: ArrayLike, axis: ArrayLike = Z_AXIS) -> FloatArray:
    """Unit quaternion of a rotation by ``angle`` radians about unit ``axis``.

    Examples
    --------
    >>> from_axis_angle(np.pi).round(12).tolist()
    [0.0, 0.0, 0.0, 1.0]
    """
    angle = np.asarray(angle, dtype=float)[..., None]
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    return np.concatenate((np.cos(angle / 2), np.sin(angle / 2) * axis), axis=-1)


def multiply(p: ArrayLike, q: ArrayLike) -> FloatArray:
    """Hamilton product ``p q`` of quaternions ``(..., 4)``: apply ``q`` first, then ``p``."""
    p = np.asarray(p, dtype=float)
    q = np.asarray(q, dtype=float)
    pw, px, py, pz = np.moveaxis(p, -1, 0)
    qw, qx, qy, qz = np.moveaxis(q, -1, 0)
    return np.stack(
        (
            pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw,
        ),
        axis=-1,
    )


def conjugate(q: ArrayLike) -> FloatArray:
    """Conjugate ``(w, -x, -y, -z)``; the inverse of a unit quaternion."""
    q = np.asarray(q, dtype=float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def rotate(q: ArrayLike, v: ArrayLike) -> FloatArray:
    r"""Rotate 3-vectors ``v`` (``(..., 3)``) by unit quaternions ``q``: :math:`q v q^{-1}`.

    Examples
    --------
    >>> rotate(from_axis_angle(np.pi / 2), [1.0, 0.0, 0.0]).round(12).tolist()
    [0.0, 1.0, 0.0]
    """
    v = np.asarray(v, dtype=float)
    pure = np.concatenate((np.zeros((*v.shape[:-1], 1)), v), axis=-1)
    return multiply(multiply(q, pure), conjugate(q))[..., 1:]


def forward_kinematics(chain: Chain, theta: ArrayLike) -> FloatArray:
    """Joint positions ``(..., n + 1, 2)`` computed by composing quaternions.

    Link ``i`` points along ``x`` rotated by ``q_0 q_1 ... q_i`` where ``q_j``
    turns by ``theta[j]`` about ``z``. Same result as
    :meth:`pfik.Chain.joint_positions`, computed the paper's way.

    Examples
    --------
    >>> arm = Chain([1.0, 1.0])
    >>> forward_kinematics(arm, [np.pi / 2, -np.pi / 2])[-1].round(12).tolist()
    [1.0, 1.0]
    """
    theta = chain.check_configuration(theta)
    q = from_axis_angle(theta)  # (..., n, 4)
    total = from_axis_angle(np.zeros(theta.shape[:-1]))
    joints = [np.broadcast_to(chain.base, (*theta.shape[:-1], 2))]
    x_axis = np.array([1.0, 0.0, 0.0])
    for i in range(chain.n_links):
        total = multiply(total, q[..., i, :])
        step = rotate(total, x_axis)[..., :2] * chain.lengths[i]
        joints.append(joints[-1] + step)
    return np.stack(joints, axis=-2)
