"""Withdrawing the arm from its passage along its own body (pfik.planning.withdraw).

Every path is re-checked with the independent shapely checker of ``tests/``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from independent_checker import IndependentChecker

import pfik
from pfik import passages
from pfik.chain import wrap_angles
from pfik.collision import CollisionChecker
from pfik.planning.withdraw import chord_walk, in_passage, wedge_curve, withdrawal


def test_a_chord_walk_puts_every_joint_on_the_curve_at_its_links_length():
    curve = np.array([(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)])
    lengths = np.array([0.5, 0.6, 0.5, 0.4])
    joints = chord_walk(curve, lengths)
    assert joints is not None
    assert np.allclose(np.hypot(*np.diff(joints, axis=0).T), lengths)
    import shapely

    line = shapely.LineString(curve)
    assert max(line.distance(shapely.Point(p)) for p in joints) < 1e-12
    # Along the curve, in order.
    along = [line.project(shapely.Point(p)) for p in joints]
    assert along == sorted(along)


def test_the_curve_of_depth_zero_is_the_arm_at_its_start():
    scene = passages.horn(7)
    curve = wedge_curve(scene.chain, scene.initial, 0.0, 0.5)
    joints = chord_walk(curve, scene.chain.lengths)
    assert np.allclose(joints, scene.chain.joint_positions(scene.initial), atol=1e-12)


@pytest.mark.parametrize("name", ["horn", "turning_slot", "zigzag"])
@pytest.mark.parametrize("n", [5, 12])
def test_the_arm_withdraws_from_a_passage_it_starts_in(name, n):
    scene = passages.family(name)(n)
    out = withdrawal(scene, CollisionChecker.from_scene(scene))
    q = out.configurations
    assert q is not None, out.message
    assert q[0].tolist() == scene.initial.tolist()
    # Out of the passage: every joint on the side of the base away from the mouth.
    joints = scene.chain.joint_positions(q[-1])
    mouth = joints[0] - scene.chain.joint_positions(scene.initial)[1]
    assert (joints[2:] @ mouth > 0).all()
    assert IndependentChecker(scene).check_path(q, step=0.002) == []


def test_no_withdrawal_when_the_space_behind_the_base_is_walled_off():
    scene = passages.horn(8)
    # A wall right behind the base, across the direction away from the mouth.
    behind = np.array([(-0.08, -0.6), (-0.04, -0.6), (-0.04, 0.6), (-0.08, 0.6)])
    scene = scene.replace(obstacles=[*scene.obstacles, behind],
                          obstacle_names=[*scene.obstacle_names, "behind"])
    out = withdrawal(scene, CollisionChecker.from_scene(scene))
    assert out.configurations is None
    assert out.message == ("could not withdraw the arm along its own body: every V outside "
                           "the mouth was blocked")
    # The plan then starts from R_0 as without withdraw, and says so; it claims no proof.
    result = pfik.plan(scene, rng=0, withdraw=True, attempts=1)
    assert not result.reached and result.reason == "arm_could_not_follow"
    assert result.message.endswith(out.message)


@pytest.mark.parametrize("n", [6, 16])
def test_plan_with_withdraw_solves_the_horn(n):
    scene = passages.horn(n)
    result = pfik.plan(scene, rng=0, withdraw=True, attempts=2)
    assert result.reached, result.message
    assert result.found_by == "withdraw+particle_filter"
    assert result.message.startswith("withdrew the arm from its passage")
    q = result.configurations
    assert q[0].tolist() == scene.initial.tolist()
    assert scene.goal.distance(scene.chain.end_effector(q[-1])) <= result.parameters.epsilon
    assert IndependentChecker(scene).check_path(q) == []
    assert result.scene is scene and result.parameters.withdraw
    assert set(result.timings) == set(pfik.planning.STAGES)


def test_plan_with_withdraw_is_seeded():
    scene = passages.zigzag(8)
    a = pfik.plan(scene, rng=3, withdraw=True, attempts=2)
    b = pfik.plan(scene, rng=3, withdraw=True, attempts=2)
    assert np.array_equal(a.configurations, b.configurations)


def test_withdraw_is_off_by_default():
    assert pfik.PlanParameters().withdraw is False
    scene = pfik.load_scene("gap")
    assert np.array_equal(pfik.plan(scene, rng=0).configurations,
                          pfik.plan(scene, rng=0, withdraw=False).configurations)


@given(turn=st.floats(-math.pi, math.pi), n=st.integers(4, 20))
@settings(max_examples=8, deadline=None)
def test_turning_the_horn_about_the_base_turns_the_withdrawal(turn, n):
    plain, turned = passages.horn(n), passages.horn(n, turn=turn)
    a = withdrawal(plain, CollisionChecker.from_scene(plain)).configurations
    b = withdrawal(turned, CollisionChecker.from_scene(turned)).configurations
    assert a is not None and b is not None
    # The same last pose, turned (the poses between may differ where a motion check's
    # rounding decides whether a depth step is halved).
    assert abs(wrap_angles(b[-1, 0] - a[-1, 0] - turn)) < 1e-6
    assert np.allclose(wrap_angles(b[-1, 1:] - a[-1, 1:]), 0.0, atol=1e-6)
    assert IndependentChecker(turned).check_path(b, step=0.005) == []


@given(turn=st.floats(-math.pi, math.pi), n=st.sampled_from([4, 9, 14, 20]))
@settings(max_examples=6, deadline=None)
def test_a_turned_horn_is_planned_through_without_collisions(turn, n):
    scene = passages.horn(n, turn=turn)
    result = pfik.plan(scene, rng=0, withdraw=True, attempts=2)
    assert result.reached, result.message
    assert result.found_by == "withdraw+particle_filter"
    assert IndependentChecker(scene).check_path(result.configurations, step=0.002) == []


def test_an_arm_in_the_open_is_not_withdrawn():
    # The hairpin family starts straight outside its passage: nothing to withdraw from.
    scene = passages.hairpin(8)
    out = withdrawal(scene, CollisionChecker.from_scene(scene))
    assert out.configurations is None
    assert out.message == ("could not withdraw the arm along its own body: it does not start "
                           "in a passage (no wall beside most of its links)")


@pytest.mark.parametrize("name", sorted(passages.FAMILIES))
def test_the_arm_starts_in_a_passage_in_every_family_but_the_hairpin(name):
    for n in (6, 9, 20):
        for turn in (0.0, 2.5):
            assert in_passage(passages.family(name)(n, turn=turn)) is (name != "hairpin")


def test_a_passage_wider_than_its_bend_is_refused():
    with pytest.raises(pfik.SceneError, match=r"^width: expected a passage narrower than its "
                                              r"bends; at width 0\.644 one wall vanishes$"):
        passages.hairpin(5)


def test_a_withdrawn_plan_survives_its_plan_file(tmp_path):
    result = pfik.plan(passages.horn(6), rng=0, withdraw=True)
    back = pfik.load_plan(pfik.save_plan(result, tmp_path / "horn.json"))
    assert back.found_by == "withdraw+particle_filter" and back.parameters.withdraw
    assert np.array_equal(back.configurations, result.configurations)
