"""Particle-filter IK (sections 3-4): known targets, invariants, reasons, errors."""

# These tests read and set numpy's global random state on purpose: they check
# that pfik leaves it alone.
# ruff: noqa: NPY002

from __future__ import annotations

import itertools
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st
from independent_checker import IndependentChecker

import pfik
from pfik import Chain
from pfik.collision import CollisionChecker, minkowski
from pfik.ik import BatchResult, IKResult, ParticleFilterIK, solve_ik

ARM = Chain([1.0, 0.8, 0.6])
SNAKE = Chain([0.3] * 10)
BOX = [(1.2, 0.5), (1.9, 0.5), (1.9, 1.1), (1.2, 1.1)]
BOUNDS = (-1.0, -1.0, 3.0, 3.0)


def reachable_targets(chain: Chain, k: int, seed: int) -> np.ndarray:
    return chain.end_effector(chain.sample(k, rng=seed))


def assert_free(chain, obstacles, bounds, theta):
    """Independent re-check: Minkowski sums for obstacles, shapely for B and links."""
    theta = np.asarray(theta, dtype=float)
    assert not minkowski.in_collision(chain, obstacles, theta), "pose touches an obstacle"
    if bounds is not None:
        scene = SimpleNamespace(chain=chain, bounds=bounds, obstacles=obstacles)
        assert IndependentChecker(scene).free(theta[None])[0], "pose leaves B or self-collides"


# -- known targets ------------------------------------------------------------------


def test_issue_example_reaches_the_target_to_1e6_from_the_singular_start():
    res = pfik.solve_ik([1.0, 0.8, 0.6], (1.2, 0.9), tolerance=1e-6, rng=0)
    assert isinstance(res, IKResult)
    assert res.success and res.reason is None
    assert res.error <= 1e-6
    # cross-check with the chain's own forward kinematics
    ee = ARM.end_effector(res.configuration)
    assert np.hypot(*(ee - [1.2, 0.9])) <= 1e-6
    np.testing.assert_allclose(res.end_effector, ee, atol=1e-12)
    assert np.all(res.configuration >= -np.pi) and np.all(res.configuration < np.pi)


@pytest.mark.parametrize("chain", [ARM, SNAKE], ids=["3 links", "10 links"])
def test_random_reachable_targets_from_zero_to_1e6(chain):
    pf = ParticleFilterIK(chain)
    targets = reachable_targets(chain, 25, seed=1)
    for t in targets:
        res = pf.solve(t, initial=np.zeros(chain.n_links), tolerance=1e-6, rng=2)
        assert res.success, (t, res)
        assert np.hypot(*(chain.end_effector(res.configuration) - t)) <= 1e-6


def test_target_on_the_singular_direction():
    # From the straight arm, a target on the x axis is in the null space of
    # J^T: a Jacobian method cannot move; the cloud can.
    res = solve_ik(ARM, (1.5, 0.0), initial=[0.0, 0.0, 0.0], tolerance=1e-6, rng=0)
    assert res.success and res.error <= 1e-6


def test_known_two_link_solution_nearest_the_start_is_chosen():
    # Two links of length 1 reach (1, 1) with (0, pi/2) (elbow up) or
    # (pi/2, -pi/2) (elbow down); each start leads to the solution near it.
    arm = Chain([1.0, 1.0])
    up = solve_ik(arm, (1.0, 1.0), initial=(0.1, 1.4), tolerance=1e-9, rng=0)
    down = solve_ik(arm, (1.0, 1.0), initial=(1.4, -1.3), tolerance=1e-9, rng=0)
    np.testing.assert_allclose(up.configuration, [0.0, np.pi / 2], atol=1e-6)
    np.testing.assert_allclose(down.configuration, [np.pi / 2, -np.pi / 2], atol=1e-6)


def test_start_already_on_target_returns_the_start_unmoved():
    start = np.array([0.3, -0.4, 0.5])
    res = solve_ik(ARM, ARM.end_effector(start), initial=start, tolerance=1e-9, rng=0)
    assert res.success and res.iterations == 0
    np.testing.assert_array_equal(res.configuration, start)


def test_planner_stage_small_step_stays_close_to_the_start():
    # The planner's use: start at the last pose, next target a few hundredths
    # away, 5 iterations; the answer must move the joints only a little.
    start = np.array([1.2, 0.3, -0.3])
    ee = ARM.end_effector(start)
    pf = ParticleFilterIK(ARM, obstacles=[BOX], bounds=BOUNDS)
    assert_free(ARM, [BOX], BOUNDS, start)
    res = pf.solve(ee + np.array([0.02, -0.01]), initial=start, tolerance=1e-3, max_iterations=5, rng=0)
    assert res.success
    assert np.linalg.norm(res.configuration - start) < 0.05


def test_joint_limits_are_respected():
    limited = Chain([1.0, 0.8, 0.6], limits=[(-0.5, 0.5), (0.0, 2.0), (0.0, 2.0)])
    pf = ParticleFilterIK(limited)
    for t in reachable_targets(limited, 10, seed=4):
        res = pf.solve(t, tolerance=1e-6, rng=0)
        assert res.success
        assert limited.within_limits(res.configuration)


def test_paper_filter_pure_random_walk_reaches_a_nearby_target():
    # guided=0, adaptive=False is the filter of the paper (and of Courty &
    # Arnaud): a Gaussian random walk of width sigma, nothing else.
    start = np.array([0.5, 0.5, 0.5])
    target = ARM.end_effector(start) + np.array([0.03, 0.02])
    res = solve_ik(ARM, target, initial=start, tolerance=1e-2, rng=0, guided=0.0, adaptive=False)
    assert res.success
    assert np.all(~res.history[1].guided) if res.history else True


# -- reproducibility ----------------------------------------------------------------


def _global_state():
    s = np.random.get_state()
    return s[0], s[1].copy(), s[2], s[3], s[4]


def _same_state(a, b):
    return a[0] == b[0] and np.array_equal(a[1], b[1]) and a[2:] == b[2:]


@pytest.mark.parametrize("scheme", ["systematic", "stratified", "residual", "multinomial"])
def test_same_seed_same_answer_global_state_untouched_every_scheme(scheme):
    # ess_threshold=1 resamples every iteration, so filterpy is called; without
    # the fold the solve takes a few iterations, so it is called more than once.
    np.random.seed(2024)
    before = _global_state()
    runs = [
        solve_ik(ARM, (0.4, 1.6), obstacles=[BOX], tolerance=1e-6, rng=7, resampling=scheme,
                 ess_threshold=1.0, fold=None, history=True)
        for _ in range(2)
    ]
    assert _same_state(before, _global_state())
    a, b = runs
    assert a.success and b.success
    np.testing.assert_array_equal(a.configuration, b.configuration)
    assert a.iterations == b.iterations and a.error == b.error
    assert any(rec.resampled for rec in a.history)
    for rec in a.history[1:]:
        if rec.resampled:
            assert rec.indexes is not None and np.all(rec.weights[rec.indexes] > 0)


def test_generator_and_int_seed():
    gen_a = np.random.default_rng(5)
    gen_b = np.random.default_rng(5)
    a = solve_ik(ARM, (1.0, 1.2), rng=gen_a)
    b = solve_ik(ARM, (1.0, 1.2), rng=gen_b)
    np.testing.assert_array_equal(a.configuration, b.configuration)
    # the caller's generator advanced
    assert gen_a.random() == gen_b.random()


def test_batch_results_are_arrays_reproducible_and_free():
    targets = np.array([(0.5, 1.5), (1.5, 0.8), (4.0, 0.0), (-1.0, 1.2), (1.0, -1.5)])
    kw = dict(obstacles=[BOX], bounds=BOUNDS, tolerance=1e-5, rng=3, ess_threshold=0.9)
    batch = solve_ik(ARM, targets, **kw)
    assert isinstance(batch, BatchResult) and len(batch) == len(targets)
    assert batch.configurations.shape == (5, 3) and batch.success.shape == (5,)
    assert batch.reasons == [None, "target_in_obstacle", "beyond_reach", None,
                             "target_outside_bounds"]
    again = solve_ik(ARM, targets, **kw)
    np.testing.assert_array_equal(batch.configurations, again.configurations)
    np.testing.assert_array_equal(batch.iterations, again.iterations)
    for i in np.flatnonzero(batch.success):
        ee = ARM.end_effector(batch.configurations[i])
        np.testing.assert_allclose(batch.end_effectors[i], ee, atol=1e-12)
        assert np.hypot(*(ee - targets[i])) == pytest.approx(batch.error[i], abs=1e-12)
        assert_free(ARM, [BOX], BOUNDS, batch.configurations[i])
    # a single target is a batch of one
    one = solve_ik(ARM, targets[0], **kw)
    first = solve_ik(ARM, targets[:1], **kw)[0]
    np.testing.assert_array_equal(one.configuration, first.configuration)


# -- obstacles ------------------------------------------------------------------------


def test_every_initial_particle_collides_yet_a_feasible_pose_is_returned():
    # The straight start runs through the block, and so does every particle
    # of the sigma-wide cloud around it.
    block = [(1.2, -0.3), (1.5, -0.3), (1.5, 0.3), (1.2, 0.3)]
    pf = ParticleFilterIK(ARM, obstacles=[block], bounds=BOUNDS)
    pf.initialise(np.zeros(3), rng=0)
    pf.update((0.5, 1.5))
    assert not pf.feasible.any() and not pf.weights.any()
    assert pf.resample() is False  # nothing to select from
    assert pf.mutate() == pf.n_particles  # the cloud is regenerated
    res = pf.solve((0.5, 1.5), initial=np.zeros(3), tolerance=1e-6, rng=0)
    assert res.success
    assert_free(ARM, [block], BOUNDS, res.configuration)


def test_reasons_for_unreachable_targets():
    pf = ParticleFilterIK(ARM, obstacles=[BOX], bounds=BOUNDS)
    far = pf.solve((5.0, 0.0), rng=0, max_iterations=20)
    inside = pf.solve((1.5, 0.8), rng=0, max_iterations=20)
    outside = pf.solve((-1.5, 0.5), rng=0, max_iterations=20)
    assert (far.success, far.reason) == (False, "beyond_reach")
    assert (inside.success, inside.reason) == (False, "target_in_obstacle")
    assert (outside.success, outside.reason) == (False, "target_outside_bounds")
    for res in (far, inside, outside):
        assert np.isfinite(res.error)
        assert_free(ARM, [BOX], BOUNDS, res.configuration)
    # stretched towards an out-of-reach target: error = distance - reach
    free = solve_ik(ARM, (0.0, 5.0), rng=0)
    assert free.reason == "beyond_reach"
    assert 5.0 - 2.4 <= free.error <= 5.0 - 2.4 + 1e-2
    # a long first link cannot fold back to a point near the base; the closest
    # pose is fully folded, a singular pose where every step vanishes, so it is
    # only approached slowly (within about 10 % here)
    hole = solve_ik([1.2, 0.4], (0.3, 0.2), rng=0)
    assert hole.reason == "beyond_reach"
    assert 0.8 - np.hypot(0.3, 0.2) <= hole.error <= 0.8 - np.hypot(0.3, 0.2) + 0.05


def test_blocked_target_is_a_failure_not_an_exception():
    scene = pfik.load_scene("walled_goal")
    res = solve_ik(scene, scene.goal.center, rng=0, max_iterations=15)
    assert not res.success and res.reason == "max_iterations"
    assert_free(scene.chain, scene.obstacles, scene.bounds, res.configuration)


def test_no_feasible_pose_at_all():
    # The base sits inside the obstacle: every pose touches it.
    around_base = [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)]
    res = solve_ik(ARM, (1.0, 1.0), obstacles=[around_base], rng=0, max_iterations=5)
    assert not res.success and res.reason == "no_feasible_pose"
    assert np.all(np.isnan(res.configuration)) and res.error == np.inf


def test_scene_argument_supplies_obstacles_bounds_and_start():
    scene = pfik.load_scene("corridor")
    res = solve_ik(scene, scene.goal.center, tolerance=1e-6, rng=1)
    assert res.success
    assert_free(scene.chain, scene.obstacles, scene.bounds, res.configuration)


@settings(max_examples=60)
@given(
    boxes=st.lists(
        st.tuples(
            st.floats(-0.9, 2.4), st.floats(-0.9, 2.4), st.floats(0.1, 0.6), st.floats(0.1, 0.6)
        ),
        min_size=1,
        max_size=3,
    ),
    target=st.tuples(st.floats(-1.2, 3.0), st.floats(-1.2, 3.0)),
    start=st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3),
    seed=st.integers(0, 2**31),
)
def test_no_returned_pose_is_ever_in_collision(boxes, target, start, seed):
    obstacles = [[(x, y), (x + w, y), (x + w, y + h), (x, y + h)] for x, y, w, h in boxes]
    res = solve_ik(ARM, target, obstacles=obstacles, initial=start, bounds=BOUNDS,
                   rng=seed, max_iterations=8)
    event(res.reason or "success")
    if res.reason == "no_feasible_pose":
        assert np.all(np.isnan(res.configuration))
        return
    assert np.all(np.isfinite(res.configuration))
    assert_free(ARM, obstacles, BOUNDS, res.configuration)
    np.testing.assert_allclose(res.end_effector, ARM.end_effector(res.configuration), atol=1e-12)
    assert res.error == pytest.approx(np.hypot(*(res.end_effector - target)), abs=1e-12)
    assert res.success == (res.error <= 1e-3)


# -- the stages one by one -----------------------------------------------------------------


def test_initialise_spreads_a_gaussian_cloud_around_the_start():
    pf = ParticleFilterIK(ARM, n_particles=4000, sigma=0.03)
    start = np.array([0.2, -0.1, 0.4])
    pf.initialise(start, rng=0)
    np.testing.assert_array_equal(pf.particles[0], start)
    np.testing.assert_allclose(pf.particles.mean(axis=0), start, atol=3e-3)
    np.testing.assert_allclose(pf.particles.std(axis=0), 0.03, rtol=0.05)
    np.testing.assert_allclose(pf.weights, 1 / 4000)


def test_predict_wraps_angles_and_update_normalises():
    pf = ParticleFilterIK(ARM, n_particles=50, sigma=0.03)
    pf.initialise([np.pi - 0.01, 0.0, -np.pi + 0.01], rng=1)
    pf.update((1.0, 1.0))
    for _ in range(3):
        pf.predict()
        assert np.all(pf.particles >= -np.pi) and np.all(pf.particles < np.pi)
        pf.update((1.0, 1.0))
        assert pf.weights.sum() == pytest.approx(1.0)
        np.testing.assert_allclose(
            pf.errors, np.hypot(*(ARM.end_effector(pf.particles) - (1.0, 1.0)).T), atol=1e-12
        )
    # the better particle weighs more (no obstacles, same distance to the start)
    order = np.argsort(pf.errors)
    assert pf.weights[order[0]] > pf.weights[order[-1]]


def test_the_paper_preset_is_a_pure_random_walk_of_width_sigma():
    pf = ParticleFilterIK.from_preset("paper", ARM, n_particles=3000, sigma=0.02)
    pf.initialise(np.zeros(3), rng=3)
    before = pf.particles.copy()
    pf.predict((1.0, 1.0))
    assert not pf.guided_mask.any()
    np.testing.assert_allclose(pf.step_sigma, 0.02)
    np.testing.assert_allclose((pf.particles - before).std(axis=0), 0.02, rtol=0.05)
    with pytest.raises(ValueError, match="target: expected a point"):
        ParticleFilterIK(ARM).predict()


def test_update_zeroes_infeasible_particles_and_mutate_replaces_them():
    pf = ParticleFilterIK(ARM, n_particles=200, sigma=0.3, obstacles=[BOX], bounds=BOUNDS)
    pf.initialise([0.5, 0.2, 0.0], rng=2)
    pf.update((0.5, 1.5))
    assert pf.feasible.any() and (~pf.feasible).any()
    assert np.all(pf.weights[~pf.feasible] == 0)
    free = CollisionChecker(ARM, [BOX], BOUNDS).is_free(pf.particles)
    np.testing.assert_array_equal(pf.feasible, free)
    zero = int((pf.weights == 0).sum())
    kept = pf.particles[pf.weights > 0].copy()
    assert pf.mutate() == zero
    assert pf.weights.sum() == pytest.approx(1.0) and np.all(pf.weights > 0)
    np.testing.assert_array_equal(pf.particles[pf.feasible], kept)


def test_resample_runs_below_the_threshold_and_equalises_weights():
    pf = ParticleFilterIK(ARM, n_particles=30, sigma=0.5, ess_threshold=1.0)
    pf.initialise(np.zeros(3), rng=4)
    pf.update((0.0, 2.0))
    heavy = pf.weights.argmax()
    assert pf.resample() is True
    np.testing.assert_allclose(pf.weights, 1 / 30)
    assert heavy in pf.last_indexes
    pf2 = ParticleFilterIK(ARM, n_particles=30, sigma=0.5, ess_threshold=0.0)
    pf2.initialise(np.zeros(3), rng=4)
    pf2.update((0.0, 2.0))
    assert pf2.resample() is False


def test_estimate_is_a_checked_particle_never_a_mean():
    pf = ParticleFilterIK(ARM, n_particles=40, sigma=0.4, obstacles=[BOX], bounds=BOUNDS)
    res = pf.solve((0.3, 1.7), tolerance=1e-4, rng=5, history=True)
    clouds = np.concatenate([rec.particles[rec.feasible] for rec in res.history])
    wrapped = (clouds + np.pi) % (2 * np.pi) - np.pi
    assert np.any(np.all(np.isclose(wrapped, res.configuration, atol=1e-12), axis=1))


def test_history_records_each_iteration():
    res = solve_ik(ARM, (1.0, 1.5), rng=0, history=True, n_particles=12, tolerance=1e-6,
                   direct=False)
    assert len(res.history) == res.iterations + 1
    assert res.history[0].iteration == 0
    for k, rec in enumerate(res.history):
        assert rec.iteration == k
        assert rec.particles.shape == (12, 3) and rec.weights.shape == (12,)
        assert rec.weights.sum() == pytest.approx(1.0)
    errs = [rec.best_error for rec in res.history]
    assert all(a >= b for a, b in itertools.pairwise(errs))  # the estimate never gets worse
    assert solve_ik(ARM, (1.0, 1.5), rng=0).history is None


# -- bad input -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: solve_ik(ARM, (np.nan, 1.0)), "target: expected finite coordinates, got [nan, 1.0]"),
        (lambda: solve_ik(ARM, [(0.0, 1.0), (np.inf, 0.0)]),
         "target: expected finite coordinates, got [inf, 0.0] at row 1"),
        (lambda: solve_ik(ARM, (1.0, 2.0, 3.0)),
         "target: expected shape (2,) or (M, 2) in scene units, got shape (3,)"),
        (lambda: solve_ik(ARM, "here"),
         "target: expected a point (x, y) or points of shape (M, 2), scene units, got 'here' (a str)"),
        (lambda: solve_ik(ARM, (1.0, 1.0), initial=[0.0, 0.0]),
         "initial: expected shape (3,), got shape (2,)"),
        (lambda: solve_ik(ARM, (1.0, 1.0), tolerance=0.0),
         "tolerance: expected a distance > 0 in scene units, got 0.0"),
        (lambda: solve_ik(ARM, (1.0, 1.0), max_iterations=-1),
         "max_iterations: expected an integer >= 0, got -1"),
        (lambda: solve_ik([1.0, -0.5], (1.0, 1.0)),
         "chain_or_lengths: expected a pfik.Chain, a pfik.Scene or link lengths; "
         "lengths: every link length must be > 0 (scene units), got -0.5"),
        (lambda: solve_ik(ARM, (1.0, 1.0), obstacles=42),
         "obstacles: expected a sequence of polygons of shape (k, 2), a pfik.Scene or a "
         "collision checker, got int"),
        (lambda: ParticleFilterIK(ARM, n_particles=0),
         "n_particles: expected an integer >= 1, got 0"),
        (lambda: ParticleFilterIK(ARM, sigma=-0.1),
         "sigma: expected a finite width > 0 in radians, got -0.1"),
        (lambda: ParticleFilterIK(ARM, resampling="best"),
         "resampling: expected one of ['multinomial', 'residual', 'stratified', 'systematic'], "
         "got 'best'"),
        (lambda: ParticleFilterIK(ARM, ess_threshold=1.5),
         "ess_threshold: expected a number in [0, 1], got 1.5"),
        (lambda: ParticleFilterIK(ARM, guided=-1),
         "guided: expected a number in [0, 1], got -1"),
        (lambda: ParticleFilterIK(ARM, fold=-0.1),
         "fold: expected a fraction of the reach >= 0, or None, got -0.1"),
        (lambda: ParticleFilterIK(ARM, damping=(0.5, 0.1)),
         "damping: expected a pair (low, high) with 0 < low <= high, got (0.5, 0.1)"),
        (lambda: ParticleFilterIK(ARM, checker=object()),
         "checker: expected an object with an in_collision(thetas) method, got object"),
        (lambda: ParticleFilterIK(ARM, bounds=(0, 0, -1, 1)),
         "bounds: expected (xmin, ymin, xmax, ymax) with xmin < xmax and ymin < ymax, "
         "got [0.0, 0.0, -1.0, 1.0]"),
        (lambda: ParticleFilterIK(ARM).update((1.0,)), "target: expected shape (2,), got shape (1,)"),
    ],
)
def test_bad_input_names_the_argument(call, message):
    with pytest.raises(ValueError) as err:
        call()
    assert str(err.value) == message


@pytest.mark.parametrize("patience", [None, 3])
def test_patience_re_spreads_a_stuck_cloud(patience):
    # Updating again and again without moving the cloud is the limit of a
    # stuck cloud: the best error cannot improve. After `patience` such
    # iterations, mutate re-spreads the lighter half of the cloud.
    pf = ParticleFilterIK(ARM, patience=patience, obstacles=[BOX], bounds=BOUNDS)
    pf.initialise([1.2, 0.3, -0.3], rng=0)
    for _ in range(4):  # the first finds a best, three more do not improve it
        pf.update((0.4, 1.6))
    zero = int((pf.weights == 0).sum())
    before = pf.particles.copy()
    replaced = pf.mutate()
    moved = int(np.any(pf.particles != before, axis=1).sum())
    if patience is None:
        assert replaced == zero == moved
    else:
        assert replaced >= zero + pf.n_particles // 2 - 1  # re-spread (overlaps the zeros)
        assert moved >= pf.n_particles // 2
        assert np.all(pf.particles >= -np.pi) and np.all(pf.particles < np.pi)
    res = pf.solve((0.4, 1.6), initial=[1.2, 0.3, -0.3], tolerance=1e-6, rng=0)
    assert res.success
    assert_free(ARM, [BOX], BOUNDS, res.configuration)


class CountingChecker:
    """Records every configuration it is asked about, batch by batch."""

    def __init__(self, inner):
        self.inner, self.batches = inner, []
        self.bounds, self.obstacles = inner.bounds, inner.obstacles

    def in_collision(self, thetas):
        self.batches.append(np.atleast_2d(np.array(thetas, dtype=float)))
        return self.inner.in_collision(thetas)

    def asked(self, theta):
        return any(np.any(np.all(b == np.asarray(theta), axis=1)) for b in self.batches)


def test_a_returned_pose_is_not_checked_again_as_the_next_start():
    checker = CountingChecker(CollisionChecker(ARM, [BOX], BOUNDS))
    pf = ParticleFilterIK(ARM, checker=checker, n_particles=20)
    start = np.array([1.2, 0.3, -0.3])
    first = pf.solve((0.4, 1.6), initial=start, rng=0)
    checker.batches.clear()
    # as the planner passes it back: the same pose, up to rounding
    again = first.configuration + (first.configuration * 0.0 + 1e-15)
    second = pf.solve((0.45, 1.6), initial=again, max_iterations=5, rng=0)
    assert second.success
    assert not checker.asked(again)
    checker.batches.clear()
    pf.solve((0.45, 1.6), initial=start, max_iterations=0, rng=0)  # a new start is checked
    assert checker.asked(start)


def test_the_start_is_checked_with_the_first_batch():
    # Without the fold no particle gets within 1e-9 in one iteration, so the
    # whole first batch is checked, the start with it, in one call.
    checker = CountingChecker(CollisionChecker(ARM, [BOX], BOUNDS))
    pf = ParticleFilterIK(ARM, checker=checker, fold=None)
    start = np.array([1.2, 0.3, -0.3])
    res = pf.solve((0.4, 1.6), initial=start, tolerance=1e-9, max_iterations=1, rng=0)
    assert not res.success and res.iterations == 1
    assert len(checker.batches) == 1
    np.testing.assert_array_equal(checker.batches[0][0], start)
    assert len(checker.batches[0]) > 1


def test_start_within_tolerance_is_checked_before_any_iteration():
    checker = CountingChecker(CollisionChecker(ARM, [BOX], BOUNDS))
    pf = ParticleFilterIK(ARM, checker=checker)
    start = np.array([1.2, 0.3, -0.3])
    res = pf.solve(ARM.end_effector(start), initial=start, tolerance=1e-9, rng=0)
    assert res.success and res.iterations == 0
    assert len(checker.batches) == 1 and checker.batches[0].shape == (1, 3)


def test_a_colliding_start_is_never_returned():
    # The straight start runs through the block; the answer must not be it,
    # whether the start is checked with the first batch or on its own.
    block = [(1.2, -0.3), (1.5, -0.3), (1.5, 0.3), (1.2, 0.3)]
    for history in (False, True):
        res = solve_ik(ARM, (2.3, 0.5), obstacles=[block], bounds=BOUNDS, initial=np.zeros(3),
                       rng=0, max_iterations=1, history=history)
        if np.all(np.isfinite(res.configuration)):
            assert np.any(res.configuration != 0.0)
            assert_free(ARM, [block], BOUNDS, res.configuration)


@pytest.mark.parametrize("chain", [ARM, SNAKE], ids=["3 links", "10 links"])
def test_checking_fewer_particles_does_not_change_the_answer(chain):
    # Without history, a solve checks the start with the first batch and the
    # particles within tolerance first; with history it checks every particle.
    # Both give the same answer.
    s = chain.reach / 2.4
    boxes = [(0.8, 0.45, 1.2, 1.2), (-1.2, 0.6, -0.6, 1.0), (0.4, -1.3, 1.0, -0.7),
             (1.6, -0.6, 2.0, -0.12), (1.5, 0.15, 1.9, 0.5)]
    obstacles = [np.array([(a, b), (c, b), (c, d), (a, d)]) * s for a, b, c, d in boxes]
    bounds = (-3 * s, -3 * s, 3 * s, 3 * s)
    checker = CollisionChecker(chain, obstacles, bounds)
    poses = chain.sample(200, rng=6)
    targets = chain.end_effector(poses[checker.is_free(poses)][:12])
    pf = ParticleFilterIK(chain, checker=checker)
    for i, t in enumerate(targets):
        quick = pf.solve(t, tolerance=1e-5, rng=i)
        full = pf.solve(t, tolerance=1e-5, rng=i, history=True)
        np.testing.assert_array_equal(quick.configuration, full.configuration)
        assert (quick.error, quick.iterations, quick.success) == (
            full.error, full.iterations, full.success)
        if quick.success:
            assert_free(chain, obstacles, bounds, quick.configuration)


def test_far_particles_fold_onto_the_target():
    # From the straight (singular) start, one predict puts the folding
    # particles exactly on a far target; damped least squares alone cannot.
    target = (0.3, 1.5)
    errors = {}
    for fold in (0.2, None):
        pf = ParticleFilterIK(ARM, guided=1.0, fold=fold)
        pf.initialise(np.zeros(3), rng=0)
        pf.predict(target)
        pf.update(target)
        errors[fold] = pf.errors.min()
    assert errors[0.2] < 1e-12
    assert errors[None] > 1e-3
    res = solve_ik(ARM, target, tolerance=1e-9, rng=0, direct=False)
    assert res.success and res.iterations == 1
    # With stage 0 (the default) the start itself folds: no iteration at all.
    res = solve_ik(ARM, target, tolerance=1e-9, rng=0)
    assert res.success and res.iterations == 0


@pytest.mark.parametrize("target", [(0.15, -0.1), (0.0, 0.3), (-0.35, 0.05)])
def test_targets_near_the_base_fold_two_joints(target):
    # From the straight arm no single joint brings the end-effector within
    # 0.4 of the base (1.0 against 0.8 + 0.6): two joints fold at once.
    pf = ParticleFilterIK(ARM, guided=1.0)
    pf.initialise(np.zeros(3), rng=1)
    pf.predict(target)
    pf.update(target)
    assert pf.errors.min() < 1e-12
    np.testing.assert_allclose(ARM.end_effector(pf.particles[np.argmin(pf.errors)]), target,
                               atol=1e-12)
    res = solve_ik(ARM, target, tolerance=1e-9, rng=0, direct=False)
    assert res.success and res.iterations == 1
    res = solve_ik(ARM, target, tolerance=1e-9, rng=0)  # stage 0 folds two joints of the start
    assert res.success and res.iterations == 0


def test_default_resampling_threshold_depends_on_the_proposal():
    assert ParticleFilterIK(ARM).ess_threshold == 0.0  # guided=0.75
    assert ParticleFilterIK(ARM, guided=0.5).ess_threshold == 0.5
    assert ParticleFilterIK(ARM, guided=0.0).ess_threshold == 0.5
    assert ParticleFilterIK(ARM, ess_threshold=0.3).ess_threshold == 0.3
