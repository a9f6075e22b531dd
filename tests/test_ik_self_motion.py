"""The self-motion proposal: exact solutions spread over the family, and the narrow slots."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))

import _narrow_slots as slots
from independent_checker import IndependentChecker

from pfik import Chain, Goal, Scene
from pfik.collision import CollisionChecker
from pfik.ik import ParticleFilterIK, solve_ik, stages
from pfik.ik.proposals import Guided, RandomWalk, SelfMotion, view_of
from pfik.ik.proposals.self_motion import self_motion_steps, stratified, sweep_levels

ARM = Chain([1.0, 0.8, 0.6])
angles = st.floats(-np.pi, np.pi, allow_nan=False)


def _view(arm, theta, target, group=None):
    return view_of(theta, arm.kinematics(theta), 0j, target, arm.reach, group)


def _reachable(arm, rng):
    return complex(*arm.end_effector(arm.sample(1, rng=rng))[0])


@settings(max_examples=80, deadline=None)
@given(st.lists(angles, min_size=12, max_size=12), st.integers(0, 2**32 - 1))
def test_three_links_every_proposed_pose_is_on_a_reachable_target(flat, seed):
    rng = np.random.default_rng(seed)
    theta = np.array(flat).reshape(4, 3)
    target = _reachable(ARM, rng)
    view = _view(ARM, theta, target)
    ok, steps = self_motion_steps(view, np.arange(4), rng.random(4))
    assert ok.all()  # three links: the whole family, never out of reach
    err = np.abs(ARM.kinematics(theta + steps).end_effector - target)
    assert err.max() < 1e-9


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.2, 1.5), min_size=2, max_size=7), st.integers(0, 2**32 - 1))
def test_any_arm_every_pose_it_moves_is_on_the_target(lengths, seed):
    arm = Chain(lengths)
    rng = np.random.default_rng(seed)
    theta = rng.uniform(-np.pi, np.pi, (8, arm.n_links))
    target = _reachable(arm, rng)
    ok, steps = self_motion_steps(_view(arm, theta, target), np.arange(8), rng.random(8))
    err = np.abs(arm.kinematics(theta + steps).end_effector - target)
    assert err[ok].max(initial=0.0) < 1e-9
    assert not steps[~ok].any()  # rows it cannot place keep a zero step
    if arm.n_links <= 3:
        assert ok.all()


def test_the_samples_cover_the_family_evenly_on_both_elbows():
    theta = np.zeros((400, 3))
    target = 1.1 + 0.9j
    view = _view(ARM, theta, target)
    u = stratified(view, np.arange(400), np.random.default_rng(0).random(400))
    assert np.array_equal(np.floor(u * 400), np.arange(400))  # one value per stratum
    ok, steps = self_motion_steps(view, np.arange(400), u)
    poses = (theta + steps + np.pi) % (2 * np.pi) - np.pi
    assert ok.all()
    # u < 1/2: elbow up (last joint > 0), else elbow down, as the oracle counts them
    assert np.array_equal(poses[:, 2] > 0, u < 0.5)
    # base headings spread over the two arcs, not bunched near the start
    for half in (poses[u < 0.5, 0], poses[u >= 0.5, 0]):
        gaps = np.diff(np.sort(half))
        assert gaps.max() < 0.1 and half.max() - half.min() > 2.0


def test_each_cloud_of_a_batch_is_stratified_on_its_own():
    group = np.repeat(np.arange(3), 5)
    theta = np.zeros((15, 3))
    view = _view(ARM, theta, np.full(15, 1.2 + 0.5j), group)
    rows = np.array([0, 1, 2, 5, 6, 10, 11, 12, 13, 14])
    u = stratified(view, rows, np.full(rows.size, 0.5))
    np.testing.assert_allclose(u, [1 / 6, 3 / 6, 5 / 6, 1 / 4, 3 / 4, 0.1, 0.3, 0.5, 0.7, 0.9])


def test_the_same_seed_gives_the_same_samples():
    theta = np.random.default_rng(3).normal(0, 0.03, (25, 3))
    view = _view(ARM, theta, 0.9 + 1.3j)
    prop = SelfMotion(otherwise=Guided(), far=0.2)
    a = prop(view, np.arange(25), np.random.default_rng(11))
    b = prop(view, np.arange(25), np.random.default_rng(11))
    c = prop(view, np.arange(25), np.random.default_rng(12))
    np.testing.assert_array_equal(a.steps, b.steps)
    assert not np.array_equal(a.steps, c.steps)


def test_a_cloud_near_the_target_is_left_to_the_other_proposal():
    theta = np.zeros((6, 3))
    near = complex(*ARM.end_effector(np.zeros(3))) - 0.05  # 0.05 < 0.2 * reach
    view = _view(ARM, theta, near)
    mixed = SelfMotion(otherwise=RandomWalk(0.03), far=0.2)
    a = mixed(view, np.arange(6), np.random.default_rng(1))
    b = RandomWalk(0.03)(view, np.arange(6), np.random.default_rng(1))
    np.testing.assert_array_equal(a.steps, b.steps)
    np.testing.assert_array_equal(a.sigma, b.sigma)


def test_bad_share_and_far_are_named():
    with pytest.raises(ValueError) as err:
        SelfMotion(share=0.0)
    assert str(err.value) == "self_motion: expected a share in (0, 1], got 0.0"
    with pytest.raises(ValueError) as err:
        SelfMotion(far=-1.0)
    assert str(err.value) == "far: expected a fraction of the reach >= 0, got -1.0"
    with pytest.raises(ValueError, match="self_motion: expected a share"):
        ParticleFilterIK(ARM, self_motion=2.0)


def test_the_filter_uses_it_in_clutter_only_and_the_paper_never():
    box = [(1.2, 0.5), (1.9, 0.5), (1.9, 1.1), (1.2, 1.1)]
    free = ParticleFilterIK.from_preset("pfik", ARM)
    clutter = ParticleFilterIK.from_preset("pfik", ARM, obstacles=[box])
    paper = ParticleFilterIK.from_preset("paper", ARM, obstacles=[box])
    assert [type(p) for _, p in free.spec.proposals] == [Guided, RandomWalk]
    assert [type(p) for _, p in clutter.spec.proposals] == [SelfMotion, SelfMotion]
    assert [type(p) for _, p in paper.spec.proposals] == [RandomWalk]
    no_fold = ParticleFilterIK.from_preset("pfik", ARM, obstacles=[box], fold=None)
    assert [type(p) for _, p in no_fold.spec.proposals] == [Guided, RandomWalk]


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 5), st.integers(0, 4))
def test_the_sweep_s_levels_are_nested_even_grids(log_first, log_more):
    first, n = 2**log_first, 2 ** (log_first + log_more)
    levels = sweep_levels(n, first)
    assert sorted(np.concatenate(levels).tolist()) == list(range(n))  # each point once
    assert levels[0].size == first
    for depth in range(1, len(levels) + 1):
        grid = np.sort(np.concatenate(levels[:depth]))
        assert len(set(np.diff(grid).tolist())) <= 1  # evenly spaced
        assert grid.size == first * 2 ** max(depth - 1, 0)


# -- the narrow slots ----------------------------------------------------------------------
@pytest.fixture(scope="module")
def slot_cases():
    return slots.cases(k=3, seed=7)


def test_pfik_finds_a_free_solution_deep_in_narrow_slots(slot_cases):
    for case in slot_cases:
        checker = CollisionChecker(ARM, case.obstacles, slots.BOUNDS)
        scene = Scene(bounds=slots.BOUNDS, obstacles=case.obstacles, chain=ARM,
                      goal=Goal(center=case.target))
        referee = IndependentChecker(scene)
        pf = ParticleFilterIK.from_preset("pfik", ARM, checker=checker, bounds=slots.BOUNDS,
                                          obstacles=case.obstacles)
        for seed in range(3):
            res = pf.solve(case.target, initial=np.zeros(3), tolerance=1e-3,
                           max_iterations=100, rng=seed)
            assert res.success, (case.free_fraction, seed, res.reason)
            assert referee.free(res.configuration[None])[0]


def test_stepping_by_hand_equals_solve_in_a_slot(slot_cases):
    # The self-motion path of the predict stage, stepped by hand, bit for bit
    # (stage 0 off: its sweep would answer these targets before any cloud).
    case = slot_cases[1]
    pf = ParticleFilterIK.from_preset("pfik", ARM, obstacles=case.obstacles, bounds=slots.BOUNDS,
                                      direct=False)
    spec, fac, target = pf.spec, pf.feasibility, case.target[None]
    for seed in range(4):
        res = pf.solve(case.target, initial=np.zeros(3), tolerance=1e-3, max_iterations=50,
                       rng=seed)
        rng = np.random.default_rng(seed)
        cloud = stages.initialise(spec, fac, np.zeros((1, 3)), target, 1e-3, rng)
        iterations = 0
        while cloud.best_error[0] > 1e-3 and iterations < 50:
            iterations += 1
            cloud = stages.predict(cloud, spec, target, rng)
            cloud = stages.weights(cloud, spec, fac, target, 1e-3)
            if cloud.best_error[0] <= 1e-3:
                break
            cloud = stages.mutate(stages.resample(cloud, spec, rng), spec, rng)
        theta, error = stages.estimate(cloud)
        np.testing.assert_array_equal(res.configuration, theta[0])
        assert (res.error, res.iterations) == (error[0], iterations)


def test_a_batch_in_a_slot_gives_free_answers_cloud_by_cloud(slot_cases):
    # Many clouds at once: each is stratified on its own (the group path).
    case = slot_cases[0]
    targets = np.repeat(case.target[None], 6, axis=0)
    result = solve_ik(ARM, targets, obstacles=case.obstacles, bounds=slots.BOUNDS,
                      tolerance=1e-3, max_iterations=100, rng=4, progress=False,
                      direct=False)
    checker = CollisionChecker(ARM, case.obstacles, slots.BOUNDS)
    assert result.success.all()
    assert not checker.in_collision(result.configurations).any()
    assert len({tuple(np.round(q, 6)) for q in result.configurations}) > 1


# Slots (radius and heading of the goal, heading of the opening, width, depth) where
# every fold of rounds 1 and 2 of stage 0 collides.
DEEP = [(1.21, 2.13, 2.84, 0.2, 0.49), (1.41, -0.63, 1.01, 0.16, 0.54),
        (1.52, -2.63, -4.01, 0.13, 0.55)]


def _deep_slot(r, at, opening, width, depth):
    goal = r * np.array([np.cos(at), np.sin(at)])
    return slots.slot(goal, opening, width, depth), goal + 0.06 * np.array([np.cos(opening),
                                                                              np.sin(opening)])


def test_stage_0_sweeps_the_family_where_every_fold_collides():
    # Round 3 of stage 0, in a batch: answered before any cloud, with no
    # iteration and no draw, by the free solution nearest the start -- the same one
    # for every copy of the target -- and the referee agrees it is free.
    obstacles, target = _deep_slot(*DEEP[0])
    targets = np.repeat(target[None], 3, axis=0)
    result = solve_ik(ARM, targets, obstacles=obstacles, bounds=slots.BOUNDS,
                      tolerance=1e-3, max_iterations=100, rng=4, progress=False)
    referee = IndependentChecker(Scene(bounds=slots.BOUNDS, obstacles=obstacles, chain=ARM,
                                       goal=Goal(center=target)))
    assert result.success.all() and (result.iterations == 0).all()
    assert referee.free(result.configurations).all()
    assert len({tuple(np.round(q, 9)) for q in result.configurations}) == 1
    one = ParticleFilterIK(ARM, obstacles=obstacles, bounds=slots.BOUNDS).solve(
        target, tolerance=1e-3, rng=0)
    np.testing.assert_allclose(result.configurations[0], one.configuration, atol=1e-12)


class _Counted:
    """A checker that records the poses it is asked about."""

    def __init__(self, checker):
        self.checker, self.poses = checker, []

    def in_collision(self, thetas):
        self.poses.append(np.array(thetas))
        return self.checker.in_collision(thetas)


@pytest.mark.parametrize("r, at, opening, width, depth", DEEP)
def test_stage_0_s_sweep_is_checked_coarse_to_fine(r, at, opening, width, depth):
    # Round 3 checks its levels in turn and stops at the first with a free
    # pose, whose nearest (to the start) is the answer; the poses it gave the
    # checker are those levels' at most, and the answer is free for the referee.
    from pfik.ik.direct import SWEEP, SWEEP_FIRST, fold_start

    obstacles, target = _deep_slot(r, at, opening, width, depth)
    checker = CollisionChecker(ARM, obstacles, slots.BOUNDS)
    counted = _Counted(checker)
    pf = ParticleFilterIK.from_preset("pfik", ARM, checker=counted, bounds=slots.BOUNDS)
    hit = fold_start(pf.spec, pf.feasibility, np.zeros((1, 3)), target[None], 1e-3)
    before = hit.candidates.shape[1] - SWEEP  # rounds 1 and 2's candidates
    assert before > 0 and hit.found[0] and hit.chosen[0] >= before  # round 3 answers
    sweep = hit.candidates[0, before:]
    free = checker.is_free(sweep)
    free &= np.abs(ARM.kinematics(sweep).end_effector - complex(*target)) <= 1e-3
    levels = sweep_levels(SWEEP, SWEEP_FIRST)
    first_free = next(i for i, level in enumerate(levels) if free[level].any())
    level = levels[first_free][free[levels[first_free]]]
    step = (sweep[level] + np.pi) % (2 * np.pi) - np.pi
    nearest = level[np.argmin((step**2).sum(axis=1))]
    np.testing.assert_array_equal(hit.theta[0], sweep[nearest])
    checked = np.concatenate(counted.poses)
    swept = (checked[:, None, :] == sweep[None]).all(axis=2).any(axis=1).sum()
    assert 0 < swept <= sum(lv.size for lv in levels[:first_free + 1])
    referee = IndependentChecker(Scene(bounds=slots.BOUNDS, obstacles=obstacles, chain=ARM,
                                       goal=Goal(center=target)))
    assert referee.free(hit.theta)[0]
