"""Stage 0 of the "pfik" preset (pfik.ik.direct): the closed-form fold of the start pose."""

from __future__ import annotations

import cmath
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from independent_checker import IndependentChecker

from pfik import Chain
from pfik.collision import CollisionChecker
from pfik.ik import ParticleFilterIK, solve_ik, stages
from pfik.ik.direct import BENDS, fold_start
from pfik.ik.proposals import RandomWalk
from pfik.ik.proposals.fold import turn_to, turn_to_one

ARM = Chain([1.0, 0.8, 0.6])
BOX = [(1.2, 0.5), (1.9, 0.5), (1.9, 1.1), (1.2, 1.1)]
BOUNDS = (-1.0, -1.0, 3.0, 3.0)
LIMITED = Chain([1.0, 0.8, 0.6], limits=[(-2.5, 2.5), (-2.0, 2.0), (-2.0, 2.0)])


def test_which_filters_have_stage_0():
    assert ParticleFilterIK.from_preset("paper", ARM).spec.direct is None
    assert ParticleFilterIK.from_preset("pfik", ARM).spec.direct == 0.2
    assert ParticleFilterIK(ARM).spec.direct == 0.2  # the constructor's defaults are "pfik"'s
    assert ParticleFilterIK(ARM, fold=None).spec.direct is None
    assert ParticleFilterIK(ARM, fold=0.3).spec.direct == 0.3
    assert ParticleFilterIK.from_preset("pfik", ARM, fold=None).spec.direct is None
    walk = [(1.0, RandomWalk(0.03))]
    assert ParticleFilterIK(ARM, proposals=walk).spec.direct is None  # explicit proposals: off
    assert ParticleFilterIK(ARM, proposals=walk, direct=True).spec.direct == 0.2
    with pytest.raises(ValueError) as err:
        ParticleFilterIK(ARM, direct="yes")
    assert str(err.value) == "direct: expected True, False or None, got 'yes'"


@settings(max_examples=80, deadline=None)
@given(st.complex_numbers(max_magnitude=3.0), st.complex_numbers(max_magnitude=3.0),
       st.floats(0.0, 9.0))
def test_the_scalar_law_of_cosines_is_the_array_one(x, v, d2):
    pv = (x - v).conjugate() * v
    k = (pv.real + 0.5 * (d2 - abs(x) ** 2)) / (abs(pv) + 1e-300)
    assume(abs(abs(k) - 1.0) > 1e-6 and abs(pv) > 1e-6)  # rounding decides at the boundary
    # The two elbows, as a set: on a straight (or folded) pose the sign of a
    # zero decides which one is "the smaller turn", and numpy and Python may
    # sign their zeros differently.
    one = [turn_to_one(x, v, d2, other) for other in (1.0, -1.0)]
    d, ok, after = turn_to(np.array([x, x]), np.array([v, v]), d2, np.array([1.0, -1.0]))
    assert [o[1] for o in one] == ok.tolist()
    for delta, _, point in one:
        assert min(abs(point - complex(p)) for p in after) < 1e-9
        assert min(abs(cmath.exp(1j * delta) - cmath.exp(1j * t)) for t in d) < 1e-9
        if ok[0]:  # on the circle of radius sqrt(d2) (law of cosines)
            assert abs(abs(point) - np.sqrt(d2)) < 1e-9
            assert abs(point - (x - v + v * cmath.exp(1j * delta))) < 1e-12


@pytest.mark.parametrize("target", [(1.2, 0.9), (0.3, 1.5), (-1.0, -1.5), (0.15, -0.1)])
def test_stage_0_folds_the_start_onto_far_targets_and_draws_nothing(target):
    pf = ParticleFilterIK(ARM)
    hit = fold_start(pf.spec, pf.feasibility, np.zeros((1, 3)), np.array([target]), 1e-9)
    assert hit.found[0] and hit.error[0] < 1e-12
    assert hit.candidates.shape == (1, 4, 3)
    np.testing.assert_array_equal(hit.theta[0], hit.candidates[0, hit.chosen[0]])
    assert abs(ARM.kinematics(hit.theta).end_effector[0] - complex(*target)) < 1e-12
    gen = np.random.default_rng(3)
    state = gen.bit_generator.state
    res = pf.solve(target, tolerance=1e-9, rng=gen)
    assert gen.bit_generator.state == state  # no draw: no generator was advanced
    assert res.success and res.iterations == 0
    np.testing.assert_array_equal(res.configuration, stages.wrap_exact(hit.theta[0]))


def test_near_targets_are_left_to_the_cloud():
    # The planner's steps (reach / 24) from a bent pose never take stage 0: they stay the filter's.
    pf = ParticleFilterIK(ARM)
    start = np.array([0.3, 0.4, 0.2])
    near = ARM.end_effector(start) + ARM.reach / 24 * np.array([0.6, 0.8])
    hit = fold_start(pf.spec, pf.feasibility, start[None], near[None], 1e-3, pf.spec.direct)
    assert not hit.found[0]
    for seed in range(3):
        a = pf.solve(near, initial=start, tolerance=1e-3, max_iterations=5, rng=seed)
        b = ParticleFilterIK(ARM, direct=False).solve(near, initial=start, tolerance=1e-3,
                                                      max_iterations=5, rng=seed)
        np.testing.assert_array_equal(a.configuration, b.configuration)
        assert (a.error, a.iterations) == (b.error, b.iterations)


@pytest.mark.parametrize("start", [[0.0, 0.0, 0.0], [0.7, 0.0, 0.0], [0.4, np.pi, -np.pi]])
@pytest.mark.parametrize("direction", [1.0, 0.8 + 0.6j, 0.8 - 0.6j])
def test_near_targets_of_a_straight_start_are_folded(start, direction):
    # Links on one line: the Jacobian has rank one, no damped least-squares step
    # changes the distance to the base, so stage 0 folds near targets there too,
    # in one batch as in one solve.
    pf = ParticleFilterIK(ARM)
    start = np.array(start)
    tip = complex(*ARM.end_effector(start))
    target = tip - 0.05 * ARM.reach * direction * tip / abs(tip)  # towards the base
    t = np.array([[target.real, target.imag]])
    one = fold_start(pf.spec, pf.feasibility, start[None], t, 1e-9, pf.spec.direct)
    assert one.found[0] and one.error[0] < 1e-9
    two = fold_start(pf.spec, pf.feasibility, np.repeat(start[None], 2, axis=0),
                     np.repeat(t, 2, axis=0), 1e-9, pf.spec.direct)
    assert two.found.all() and (two.error < 1e-9).all()
    # (on a line the two elbows tie: a batch may take the mirror image, as far from the start)
    step = [np.linalg.norm(stages.wrap_exact(q - start)) for q in (one.theta[0], two.theta[0])]
    assert step[0] == pytest.approx(step[1], abs=1e-9)
    bent = start + np.array([0.0, 1e-3, 0.0])  # off the line: the cloud's again
    assert not fold_start(pf.spec, pf.feasibility, bent[None], t, 1e-9, pf.spec.direct).found[0]


def test_where_stage_0_fails_the_solve_is_the_filter_s_bit_for_bit():
    # Every fold of the start collides (the target is behind the box): the
    # cloud takes over with an untouched rng, as if there were no stage 0.
    kw = dict(obstacles=[BOX], bounds=BOUNDS)
    failed = 0
    for i, target in enumerate(ARM.end_effector(ARM.sample(40, rng=8))):
        pf = ParticleFilterIK(ARM, **kw)
        hit = fold_start(pf.spec, pf.feasibility, np.zeros((1, 3)), target[None], 1e-5)
        if hit.found[0]:
            continue
        failed += 1
        a = pf.solve(target, tolerance=1e-5, rng=i)
        b = ParticleFilterIK(ARM, direct=False, **kw).solve(target, tolerance=1e-5, rng=i)
        np.testing.assert_array_equal(a.configuration, b.configuration)
        assert (a.error, a.iterations, a.reason) == (b.error, b.iterations, b.reason)
    assert failed > 0


def test_stepping_stage_0_by_hand_equals_solve():
    for chain, kw in [(ARM, {}), (ARM, dict(obstacles=[BOX], bounds=BOUNDS)), (LIMITED, {})]:
        pf = ParticleFilterIK(chain, **kw)
        for i, target in enumerate(chain.end_effector(chain.sample(12, rng=2))):
            res = pf.solve(target, initial=[0.3, 0.2, 0.1], tolerance=1e-5, rng=i)
            pf.tolerance = 1e-5
            pf.initialise([0.3, 0.2, 0.1], rng=i)
            if pf.direct(target):
                theta, error = pf.estimate()
                np.testing.assert_array_equal(res.configuration, theta)
                assert (res.error, res.iterations) == (error, 0)
            else:
                assert res.iterations > 0 or not res.success
    paper = ParticleFilterIK.from_preset("paper", ARM)
    paper.initialise(np.zeros(3), rng=0)
    assert paper.direct((1.2, 0.9)) is False  # the paper's filter has no stage 0


def test_stage_0_answers_are_free_and_within_the_limits():
    s = ARM.reach / 2.4
    boxes = [(0.8, 0.45, 1.2, 1.2), (-1.2, 0.6, -0.6, 1.0), (0.4, -1.3, 1.0, -0.7),
             (1.6, -0.6, 2.0, -0.12), (1.5, 0.15, 1.9, 0.5)]
    obstacles = [np.array([(a, b), (c, b), (c, d), (a, d)]) * s for a, b, c, d in boxes]
    bounds = (-3 * s, -3 * s, 3 * s, 3 * s)
    referee = IndependentChecker(SimpleNamespace(chain=LIMITED, bounds=bounds, obstacles=obstacles))
    checker = CollisionChecker(LIMITED, obstacles, bounds)
    pf = ParticleFilterIK(LIMITED, checker=checker, bounds=bounds, obstacles=obstacles)
    poses = LIMITED.sample(300, rng=6)
    targets = LIMITED.end_effector(poses[checker.is_free(poses)][:60])
    answered = 0
    for i, t in enumerate(targets):
        res = pf.solve(t, tolerance=1e-5, rng=i)
        if res.iterations == 0 and res.success:
            answered += 1
            assert referee.free(res.configuration[None])[0]
            assert np.all(LIMITED.within_limits(res.configuration))
    assert answered > 10


def test_a_batch_takes_stage_0_like_single_solves():
    targets = ARM.end_effector(ARM.sample(50, rng=4))
    targets[7] = (5.0, 0.0)  # beyond reach: the cloud, then a reason
    batch = solve_ik(ARM, targets, tolerance=1e-5, rng=0)
    pf = ParticleFilterIK(ARM)
    for i, t in enumerate(targets):
        one = pf.solve(t, tolerance=1e-5, rng=0)
        assert batch.success[i] == one.success
        if one.iterations == 0:
            assert batch.iterations[i] == 0
            np.testing.assert_allclose(batch.configurations[i], one.configuration, atol=1e-12)
    assert batch.reasons[7] == "beyond_reach"
    first = solve_ik(ARM, targets[:1], tolerance=1e-5, rng=5)[0]  # a batch of one is a solve
    np.testing.assert_array_equal(first.configuration,
                                  pf.solve(targets[0], tolerance=1e-5, rng=5).configuration)


def test_the_history_of_a_stage_0_answer_is_its_candidates():
    res = ParticleFilterIK(ARM).solve((1.0, 1.5), rng=0, history=True, tolerance=1e-6)
    assert res.iterations == 0 and len(res.history) == 1
    rec = res.history[0]
    assert rec.particles.shape == (4, 3) and rec.weights.sum() == 1.0
    np.testing.assert_array_equal(rec.best, res.configuration)
    assert res.particles.shape == (1, 3) and res.weights.tolist() == [1.0]


def _wrapped(theta):
    return (theta + np.pi) % (2 * np.pi) - np.pi


def test_round_2_never_checks_round_1_s_poses_again():
    # A copy bent at joint j and folded at j is round 1's fold again (the fold
    # sets joint j afresh): round 2 leaves those out, and so checks only new poses.
    kw = dict(obstacles=[BOX], bounds=BOUNDS)
    seen = 0
    for target in ARM.end_effector(ARM.sample(40, rng=8)):
        pf = ParticleFilterIK(ARM, **kw)
        hit = fold_start(pf.spec, pf.feasibility, np.zeros((1, 3)), target[None], 1e-5)
        if hit.candidates.shape[1] <= 4:
            continue  # a near target (no stage 0), or answered in round 1
        seen += 1
        assert hit.candidates.shape[1] >= 4 + 2 * len(BENDS) * 2  # 7 bends x 2 joints x 2 elbows
        first, second = _wrapped(hit.candidates[0, :4]), _wrapped(hit.candidates[0, 4:32])
        gap = np.abs(_wrapped(second[:, None, :] - first[None, :, :])).max(axis=2)
        assert gap.min() > 1e-9
    assert seen > 0
