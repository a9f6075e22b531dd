"""Forward kinematics, quaternions, the Jacobian and input validation of Chain."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pfik import Chain, wrap_angles
from pfik.quaternion import forward_kinematics, from_axis_angle, multiply, rotate

angles = st.floats(-10.0, 10.0, allow_nan=False)
lengths = st.lists(st.floats(0.05, 3.0), min_size=1, max_size=12)


def test_zero_pose_is_stretched_along_x_from_the_base():
    arm = Chain([1.0, 0.8, 0.6], base=(0.5, -2.0))
    np.testing.assert_allclose(arm.end_effector([0, 0, 0]), [0.5 + 2.4, -2.0])
    np.testing.assert_allclose(
        arm.joint_positions([0, 0, 0]), [[0.5, -2.0], [1.5, -2.0], [2.3, -2.0], [2.9, -2.0]]
    )


def test_known_poses():
    arm = Chain([1.0, 1.0])
    np.testing.assert_allclose(arm.end_effector([np.pi / 2, 0]), [0, 2], atol=1e-15)
    np.testing.assert_allclose(arm.end_effector([np.pi / 2, -np.pi / 2]), [1, 1], atol=1e-15)
    np.testing.assert_allclose(arm.end_effector([0, np.pi]), [0, 0], atol=1e-15)
    # relative angles: the second joint turns from the direction of the first link
    np.testing.assert_allclose(arm.absolute_angles([0.3, 0.4]), [0.3, 0.7])


@pytest.mark.parametrize("batch", [(), (7,), (3, 5), (2, 1, 4)])
def test_batch_shapes(batch):
    arm = Chain([1.0, 0.5, 0.25, 0.125])
    theta = np.random.default_rng(0).uniform(-np.pi, np.pi, (*batch, 4))
    assert arm.joint_positions(theta).shape == (*batch, 5, 2)
    assert arm.end_effector(theta).shape == (*batch, 2)
    assert arm.jacobian(theta).shape == (*batch, 2, 4)
    assert arm.segments(theta).shape == (*batch, 4, 2, 2)
    flat = theta.reshape(-1, 4)
    np.testing.assert_allclose(
        arm.end_effector(theta).reshape(-1, 2), [arm.end_effector(t) for t in flat]
    )


@given(lengths, st.data())
def test_end_effector_is_last_joint_and_links_keep_their_length(ls, data):
    arm = Chain(ls)
    theta = np.array(data.draw(st.lists(angles, min_size=len(ls), max_size=len(ls))))
    joints = arm.joint_positions(theta)
    np.testing.assert_allclose(joints[-1], arm.end_effector(theta), atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(np.diff(joints, axis=0), axis=1), ls, rtol=1e-12)
    assert np.linalg.norm(joints[-1] - arm.base) <= arm.reach + 1e-12


def test_quaternion_fk_agrees_with_closed_form():
    rng = np.random.default_rng(1)
    for n in (1, 3, 10):
        arm = Chain(rng.uniform(0.1, 2.0, n), base=rng.uniform(-1, 1, 2))
        theta = rng.uniform(-4 * np.pi, 4 * np.pi, (500, n))
        np.testing.assert_allclose(
            forward_kinematics(arm, theta), arm.joint_positions(theta), rtol=0, atol=1e-12
        )


def test_quaternion_algebra():
    a, b = 0.7, -1.9
    # composing rotations about z multiplies quaternions: angles add
    np.testing.assert_allclose(multiply(from_axis_angle(a), from_axis_angle(b)),
                               from_axis_angle(a + b), atol=1e-15)
    # rotation by angle a turns x into (cos a, sin a)
    np.testing.assert_allclose(rotate(from_axis_angle(a), [1.0, 0, 0]),
                               [np.cos(a), np.sin(a), 0], atol=1e-15)
    # unit norm
    assert np.isclose(np.linalg.norm(from_axis_angle(a, axis=[1.0, 2.0, 2.0])), 1.0)


@given(lengths, st.data())
def test_jacobian_matches_central_differences(ls, data):
    arm = Chain(ls)
    theta = np.array(data.draw(st.lists(angles, min_size=len(ls), max_size=len(ls))))
    h = 1e-6
    numeric = np.empty((2, len(ls)))
    for j in range(len(ls)):
        step = np.zeros(len(ls))
        step[j] = h
        numeric[:, j] = (arm.end_effector(theta + step) - arm.end_effector(theta - step)) / (2 * h)
    np.testing.assert_allclose(arm.jacobian(theta), numeric, atol=1e-7 * max(1.0, sum(ls)))


def test_jacobian_is_singular_at_the_stretched_pose():
    # At the all-zero pose every joint moves the end-effector across the arm: rank 1
    assert np.linalg.matrix_rank(Chain([1.0, 0.8, 0.6]).jacobian([0, 0, 0])) == 1


def test_lever_arms_bound_point_motion():
    arm = Chain([1.0, 0.8, 0.6])
    lever = arm.link_lever_arms()
    np.testing.assert_allclose(lever, [[1.0, 1.8, 2.4], [0, 0.8, 1.4], [0, 0, 0.6]])


def test_wrap_angles_range_and_equivalence():
    x = np.linspace(-20, 20, 1001)
    w = wrap_angles(x)
    assert np.all((w >= -np.pi) & (w < np.pi))
    np.testing.assert_allclose(np.cos(w), np.cos(x), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(x), atol=1e-12)


def test_limits_and_sampling():
    arm = Chain([1, 1], limits=[[-1, 1], [0, 2]])
    assert arm.within_limits([[0, 1], [1.5, 1], [0, -0.1]]).tolist() == [True, False, False]
    s = arm.sample(1000, rng=3)
    assert arm.within_limits(s).all()
    np.testing.assert_array_equal(s, arm.sample(1000, rng=3))
    assert arm.inner_reach == 0.0 and Chain([1.2, 0.4]).inner_reach == pytest.approx(0.8)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(lengths=[]), r"lengths: expected at least one link length"),
        (dict(lengths=[1.0, 0.0]), r"lengths: every link length must be > 0 \(scene units\), got 0.0"),
        (dict(lengths=[1.0, -2.0]), r"lengths: every link length must be > 0"),
        (dict(lengths=[1.0, float("nan")]), r"lengths: expected finite numbers"),
        (dict(lengths=[[1.0]]), r"lengths: expected shape \(n,\), got shape \(1, 1\)"),
        (dict(lengths=["a"]), r"lengths: expected numbers"),
        (dict(lengths=[1.0], base=(0, 0, 0)), r"base: expected shape \(2,\), got shape \(3,\)"),
        (dict(lengths=[1.0], base=(0, float("inf"))), r"base: expected finite numbers"),
        (dict(lengths=[1.0], limits=[[1.0, -1.0]]), r"limits: joint 0 has lower 1.0 > upper -1.0"),
        (dict(lengths=[1.0, 1.0], limits=[[0, 1]]), r"limits: expected shape \(2, 2\), got shape \(1, 2\)"),
        (dict(lengths=[1.0], limits=[[-4.0, 1.0]]), r"limits: expected values in \[-pi, pi\]"),
        (dict(lengths=[1.0], thickness=-0.1), r"thickness: expected a finite value >= 0"),
    ],
)
def test_invalid_chains_name_the_argument(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Chain(**kwargs)


def test_configuration_errors_name_the_expected_shape():
    arm = Chain([1.0, 1.0, 1.0])
    with pytest.raises(ValueError, match=r"theta: expected joint angles of shape \(\.\.\., 3\)"):
        arm.end_effector([0.0, 0.0])
    with pytest.raises(ValueError, match=r"theta: joint angles must be finite"):
        arm.joint_positions([0.0, np.nan, 0.0])


@given(arrays(float, st.integers(1, 6), elements=angles))
def test_fk_is_periodic_in_every_joint(theta):
    arm = Chain(np.linspace(0.3, 1.0, theta.size))
    np.testing.assert_allclose(arm.end_effector(theta), arm.end_effector(theta + 2 * np.pi),
                               atol=1e-9)
    np.testing.assert_allclose(arm.end_effector(theta), arm.end_effector(wrap_angles(theta)),
                               atol=1e-9)


# -- the one forward-kinematics kernel ------------------------------------------------
@given(lengths, st.data())
def test_kernel_agrees_with_a_link_by_link_loop(ls, data):
    """pfik.chain.forward_kinematics against the definition x_{i+1} = x_i + L_i e^{i phi_i}."""
    from pfik.chain import forward_kinematics as kernel

    n = len(ls)
    theta = data.draw(arrays(np.float64, (3, n), elements=angles))
    base = complex(data.draw(angles), data.draw(angles))
    kin = kernel(theta, np.array(ls), base)
    for row in range(3):
        point, phi = base, 0.0
        for i in range(n):
            phi += theta[row, i]
            assert kin.phi[row, i] == pytest.approx(phi, abs=1e-12)
            assert abs(kin.joints[row, i] - point) < 1e-9
            point += ls[i] * complex(np.cos(phi), np.sin(phi))
        assert abs(kin.end_effector[row] - point) < 1e-9
        np.testing.assert_allclose(kin.offsets()[row], point - kin.joints[row, :-1], atol=1e-9)


@given(lengths, st.data())
def test_the_scalar_twin_gives_the_kernels_joints_bit_for_bit(ls, data):
    """pfik.chain.joints_one (one pose, Python scalars) against forward_kinematics."""
    from pfik.chain import forward_kinematics as kernel
    from pfik.chain import joints_one

    n = len(ls)
    theta = data.draw(arrays(np.float64, (n,), elements=angles))
    base = data.draw(st.sampled_from([0j, complex(data.draw(angles), data.draw(angles))]))
    expected = kernel(theta, np.array(ls), base).joints
    np.testing.assert_array_equal(np.array(joints_one(theta.tolist(), ls, base)), expected)


def test_chain_and_checker_place_links_with_the_same_kernel():
    """The checker's link midpoints (working frame) map back onto Chain's joints."""
    from pfik.collision import CollisionChecker

    arm = Chain([1.0, 0.8, 0.6], base=(0.3, -0.2), thickness=0.05)
    checker = CollisionChecker(arm, [[(2, 2), (3, 2), (3, 3)]], bounds=(-3, -3, 4, 4))
    theta = arm.sample(20, rng=3)
    model = checker.link_model
    poses = model.poses(theta)
    mid = np.stack((poses.x, poses.y), axis=-1) * model.frame.scale + model.frame.origin
    joints = arm.joint_positions(theta)
    np.testing.assert_allclose(mid, (joints[:, :-1] + joints[:, 1:]) / 2, atol=1e-12)


@given(
    n=st.integers(2, 8),
    base=st.floats(-np.pi, np.pi),
    # Each relative joint angle is 0, pi (folded back) or a general angle.
    kinds=st.lists(st.sampled_from([0.0, np.pi, None]), min_size=7, max_size=7),
    other=st.floats(0.05, np.pi - 0.05),
)
def test_collinear_and_its_scalar_twin_agree_and_find_straight_and_folded_poses(
        n, base, kinds, other):
    from pfik.chain import collinear, collinear_one
    from pfik.chain import forward_kinematics as fk

    theta = np.array([base] + [other if k is None else k for k in kinds[: n - 1]])
    lengths = np.linspace(1.0, 0.5, n)
    joints = fk(theta[None], lengths).joints
    expected = all(k is not None for k in kinds[: n - 1])
    assert bool(collinear(joints)[0]) is expected
    assert collinear_one(joints[0].tolist()) is expected
