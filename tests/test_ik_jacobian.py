"""The Jacobian baseline of section 2.1 and its failure modes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import pfik
from pfik import Chain
from pfik.collision import CollisionChecker, minkowski
from pfik.ik import solve_ik
from pfik.ik.jacobian import (
    joint_centring,
    null_space_projector,
    obstacle_clearance,
    solve_jacobian,
    step,
)

ARM = Chain([1.0, 0.8, 0.6])
angles = st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3)


@given(angles)
def test_null_space_projector_is_an_orthogonal_projector_onto_ker_j(theta):
    J = ARM.jacobian(theta)
    P = null_space_projector(J)
    np.testing.assert_allclose(J @ P, 0.0, atol=1e-9)
    np.testing.assert_allclose(P @ P, P, atol=1e-9)
    np.testing.assert_allclose(P, P.T, atol=1e-9)  # pinv rounding grows near singular poses


@given(angles, st.floats(-0.05, 0.05), st.floats(-0.05, 0.05), st.floats(0.0, 2.0))
def test_secondary_task_does_not_change_the_first_order_end_effector_motion(theta, dx, dy, alpha):
    s = np.linalg.svd(ARM.jacobian(theta), compute_uv=False)
    if s[-1] < 1e-3:  # away from singular poses the pseudo-inverse is well conditioned
        return
    J = ARM.jacobian(theta)
    task = joint_centring(ARM, centre=[1.0, -1.0, 0.5])
    plain = step(ARM, theta, (dx, dy))
    mixed = step(ARM, theta, (dx, dy), alpha=alpha, secondary=task)
    np.testing.assert_allclose(J @ mixed, J @ plain, atol=1e-9)
    np.testing.assert_allclose(J @ plain, (dx, dy), atol=1e-9)


def test_known_step_of_a_square_jacobian():
    # Two unit links at (0, pi/2): the end-effector is at (1, 1); moving it up
    # by 0.1 turns the base by +0.1 and the elbow by -0.1 (J is invertible).
    np.testing.assert_allclose(step(Chain([1.0, 1.0]), [0.0, np.pi / 2], [0.0, 0.1]),
                               [0.1, -0.1], atol=1e-12)


def test_reaches_a_target_from_a_regular_start():
    res = solve_jacobian(ARM, (1.2, 0.9), initial=[0.3, 0.3, 0.3], tolerance=1e-6)
    assert res.success and res.reason is None
    assert np.hypot(*(ARM.end_effector(res.configuration) - (1.2, 0.9))) <= 1e-6


def test_singular_start_fails_where_the_particle_filter_does_not():
    jac = solve_jacobian(ARM, (1.5, 0.0), initial=[0.0, 0.0, 0.0])
    assert not jac.success and jac.reason == "singular" and jac.iterations == 0
    pf = solve_ik(ARM, (1.5, 0.0), initial=[0.0, 0.0, 0.0], tolerance=1e-6, rng=0)
    assert pf.success


def test_obstacle_in_the_way_stops_the_jacobian_but_not_the_filter():
    scene = pfik.load_scene("corridor")
    checker = CollisionChecker.from_scene(scene)
    jac = solve_jacobian(scene.chain, scene.goal.center, scene.initial, checker=checker)
    assert not jac.success and jac.reason == "collision"
    assert not minkowski.in_collision(scene.chain, scene.obstacles, jac.configuration)
    pf = solve_ik(scene, scene.goal.center, rng=0)
    assert pf.success
    assert not minkowski.in_collision(scene.chain, scene.obstacles, pf.configuration)


def test_joint_centring_uses_the_redundancy():
    start = [0.6, 0.9, 0.9]
    plain = solve_jacobian(ARM, (1.0, 1.2), initial=start, tolerance=1e-8)
    centred = solve_jacobian(ARM, (1.0, 1.2), initial=start, tolerance=1e-8, alpha=0.5,
                             secondary=joint_centring(ARM), max_iterations=400)
    assert plain.success and centred.success
    assert np.linalg.norm(centred.configuration) < np.linalg.norm(plain.configuration)


def test_clearance_gradient_points_away_from_obstacles():
    box = [(1.2, 0.5), (1.9, 0.5), (1.9, 1.1), (1.2, 1.1)]
    checker = CollisionChecker(ARM, [box])
    theta = np.array([0.0, 0.3, 0.3])  # passes just under the box
    before = float(checker.clearance(theta))
    assert 0.0 < before < 0.3
    dz = obstacle_clearance(checker)(theta)
    after = float(checker.clearance(theta + 1e-3 * dz / np.linalg.norm(dz)))
    assert after > before


def test_history_is_the_path():
    res = solve_jacobian(ARM, (1.2, 0.9), initial=[0.3, 0.3, 0.3], history=True)
    assert len(res.history) == res.iterations + 1
    errs = [rec.best_error for rec in res.history]
    assert errs[-1] == res.error and errs[0] > errs[-1]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(target=(np.nan, 0.0)), "target: expected finite numbers, got [nan, 0.0]"),
        (dict(target=(1.0, 1.0), initial=[0.0]), "initial: expected shape (3,), got shape (1,)"),
        (dict(target=(1.0, 1.0), gain=0.0), "gain: expected a fraction in (0, 1], got 0.0"),
        (dict(target=(1.0, 1.0), max_step=-1.0),
         "max_step: expected a distance > 0 in scene units, got -1.0"),
        (dict(target=(1.0, 1.0), tolerance=0.0),
         "tolerance: expected a distance > 0 in scene units, got 0.0"),
    ],
)
def test_bad_input(kwargs, message):
    with pytest.raises(ValueError) as err:
        solve_jacobian(ARM, **kwargs)
    assert str(err.value) == message


def test_clearance_task_needs_a_clearance_method():
    with pytest.raises(ValueError) as err:
        obstacle_clearance(object())
    assert str(err.value) == (
        "checker: expected an object with a clearance(thetas) method, got object"
    )
