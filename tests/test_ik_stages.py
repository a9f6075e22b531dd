"""The filter as pure stages: stepping by hand equals solve(), proposals, presets, threads."""

# ruff: noqa: NPY002 (the global state is read on purpose: pfik must leave it alone)

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pfik
from pfik import Chain
from pfik.collision import CollisionChecker
from pfik.ik import ParticleFilterIK, solve_ik, stages
from pfik.ik.presets import METHODS, preset_options
from pfik.ik.proposals import DampedLeastSquares, Fold, Guided, RandomWalk, Swing, view_of

ARM = Chain([1.0, 0.8, 0.6])
LIMITED = Chain([1.0, 0.8, 0.6], limits=[(-2.5, 2.5), (-2.0, 2.0), (-2.0, 2.0)])
BOX = [(1.2, 0.5), (1.9, 0.5), (1.9, 1.1), (1.2, 1.1)]
BOUNDS = (-1.0, -1.0, 3.0, 3.0)


def by_hand(pf: ParticleFilterIK, target, initial, tolerance, max_iterations, seed):
    """The loop of ParticleFilterIK.solve, written out from the stage functions."""
    spec, fac = pf.spec, pf.feasibility
    target = np.asarray(target, dtype=float)[None]  # one cloud: a leading axis of 1
    start = np.asarray(initial, dtype=float)[None]
    if spec.direct is not None and max_iterations > 0:  # stage 0 ("pfik"): draws nothing
        hit = stages.fold_start(spec, fac, start, target, tolerance, spec.direct)
        if hit.found[0]:
            return stages.wrap_exact(hit.theta[0]), hit.error[0], 0
    rng = np.random.default_rng(seed)
    cloud = stages.initialise(spec, fac, start, target, tolerance, rng, defer=max_iterations > 0)
    iterations = 0
    while cloud.best_error > tolerance and iterations < max_iterations:
        iterations += 1
        cloud = stages.predict(cloud, spec, target, rng)
        cloud = stages.weights(cloud, spec, fac, target, tolerance)
        if cloud.best_error <= tolerance:
            break  # the early stop solve() makes too
        cloud = stages.resample(cloud, spec, rng)
        cloud = stages.mutate(cloud, spec, rng)
    theta, error = stages.estimate(cloud)
    return theta[0], error[0], iterations


CASES = [
    ("free", dict(), (1.2, 0.9), 1e-6, 50),
    ("clutter", dict(obstacles=[BOX], bounds=BOUNDS), (0.5, 1.5), 1e-5, 50),
    ("clutter-short", dict(obstacles=[BOX], bounds=BOUNDS), (2.0, 1.4), 1e-5, 3),
    ("limits", dict(), (-0.8, 1.4), 1e-5, 50),
    ("zero-iterations", dict(obstacles=[BOX], bounds=BOUNDS), (0.5, 1.5), 1e-5, 0),
]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(("name", "kw", "target", "tol", "iters"), CASES, ids=[c[0] for c in CASES])
def test_stepping_the_stages_by_hand_equals_solve_bit_for_bit(method, name, kw, target, tol, iters):
    chain = LIMITED if name == "limits" else ARM
    pf = ParticleFilterIK.from_preset(method, chain, **kw)
    for seed in range(4):
        res = pf.solve(target, initial=[0.3, 0.2, 0.1], tolerance=tol, max_iterations=iters,
                       rng=seed)
        theta, error, iterations = by_hand(pf, target, [0.3, 0.2, 0.1], tol, iters, seed)
        np.testing.assert_array_equal(res.configuration, theta)
        assert (res.error, res.iterations) == (error, iterations)


def test_the_paper_preset_resamples_while_stepping():
    """The bit-for-bit test above covers resampling: the paper's filter does resample."""
    pf = ParticleFilterIK.from_preset("paper", ARM, obstacles=[BOX], bounds=BOUNDS)
    res = pf.solve((2.0, 1.4), initial=[0.3, 0.2, 0.1], tolerance=1e-5, max_iterations=10,
                   rng=0, history=True)
    assert any(rec.resampled for rec in res.history)


def test_no_state_carries_from_one_solve_to_the_next():
    pf = ParticleFilterIK(ARM, obstacles=[BOX], bounds=BOUNDS)
    first = pf.solve((0.5, 1.5), initial=np.zeros(3), tolerance=1e-5, rng=4)
    for t in [(1.0, 1.0), (2.0, 0.3), (0.5, 1.5)]:
        pf.solve(t, initial=first.configuration, tolerance=1e-5, rng=9)
    again = pf.solve((0.5, 1.5), initial=np.zeros(3), tolerance=1e-5, rng=4)
    np.testing.assert_array_equal(first.configuration, again.configuration)
    assert (first.error, first.iterations) == (again.error, again.iterations)


def test_threads_solving_at_once_give_what_one_thread_gives():
    targets = ARM.end_effector(ARM.sample(24, rng=5))

    def solve(i: int, pf: ParticleFilterIK | None = None):
        pf = pf or ParticleFilterIK.from_preset(
            "paper" if i % 2 else "pfik", ARM,
            checker=CollisionChecker(ARM, [BOX], BOUNDS), bounds=BOUNDS, obstacles=[BOX])
        res = pf.solve(targets[i], tolerance=1e-4, max_iterations=20, rng=i)
        return res.configuration, res.error, res.iterations

    alone = [solve(i) for i in range(len(targets))]
    with ThreadPoolExecutor(4) as pool:
        together = list(pool.map(solve, range(len(targets))))
    for (qa, ea, ia), (qb, eb, ib) in zip(alone, together):
        np.testing.assert_array_equal(qa, qb)
        assert (ea, ia) == (eb, ib)


def test_paper_preset_leaves_the_global_random_state_alone():
    np.random.seed(5)
    solve_ik(ARM, (1.5, 1.5), obstacles=[BOX], method="paper", max_iterations=20, rng=0)
    assert np.random.random() == np.random.RandomState(5).random_sample()


def test_presets_and_bad_method():
    assert preset_options("paper")["guided"] == 0.0
    paper = ParticleFilterIK.from_preset("paper", ARM, sigma=0.02)
    assert paper.spec.proposals == ((1.0, RandomWalk(0.02, adaptive=False)),)
    assert paper.ess_threshold == 0.5 and paper.spec.patience is None
    pf = ParticleFilterIK.from_preset("pfik", ARM)
    assert [type(p) for _, p in pf.spec.proposals] == [Guided, RandomWalk]
    with pytest.raises(ValueError) as err:
        solve_ik(ARM, (1.0, 1.0), method="fast")
    assert str(err.value) == "method: expected one of ['paper', 'pfik'], got 'fast'"
    with pytest.raises(ValueError, match="fractions > 0 summing to 1"):
        ParticleFilterIK(ARM, proposals=[(0.5, Swing())])


def test_a_filter_from_a_list_of_proposals():
    pf = ParticleFilterIK(ARM, proposals=[(0.5, Guided(fold=None)), (0.5, RandomWalk(0.03))])
    res = pf.solve((1.2, 0.9), tolerance=1e-6, rng=0)
    assert res.success


# -- the proposals ----------------------------------------------------------------------
def _view(theta, target):
    theta = np.atleast_2d(np.asarray(theta, dtype=float))
    return theta, view_of(theta, ARM.kinematics(theta), 0j, complex(*target), ARM.reach)


reachable = st.tuples(st.floats(-np.pi, np.pi), st.floats(-2.5, 2.5), st.floats(-2.5, 2.5))


@settings(max_examples=60, deadline=None)
@given(reachable, reachable)
def test_fold_puts_the_end_effector_on_the_target_when_it_folds(start, pose):
    target = ARM.end_effector(pose)
    theta, view = _view(start, target)
    move = Fold()(view, np.arange(1), np.random.default_rng(0))
    moved = ARM.end_effector(theta + move.steps)[0]
    if np.any(move.steps):
        assert np.hypot(*(moved - target)) < 1e-9


@settings(max_examples=60, deadline=None)
@given(reachable, st.floats(0.3, 2.3), st.floats(-np.pi, np.pi))
def test_swing_never_moves_the_end_effector_away_and_keeps_its_distance(start, rho, phi):
    target = (rho * np.cos(phi), rho * np.sin(phi))
    theta, view = _view(start, target)
    move = Swing()(view, np.arange(1), np.random.default_rng(0))
    before, after = ARM.end_effector(theta)[0], ARM.end_effector(theta + move.steps)[0]
    assert np.hypot(*(after - target)) <= np.hypot(*(before - target)) + 1e-12
    assert np.hypot(*after) == pytest.approx(np.hypot(*before), abs=1e-12)
    assert np.all(move.steps[:, 1:] == 0)


def test_damped_least_squares_converges_quadratically_near_the_target():
    target = ARM.end_effector([0.4, 0.5, 0.6])
    theta = np.array([[0.42, 0.48, 0.61]])
    errors = []
    for _ in range(4):
        _, view = _view(theta, target)
        errors.append(float(view.e[0]))
        move = DampedLeastSquares((1e-6, 1e-6), swing=False)(view, np.arange(1),
                                                             np.random.default_rng(0))
        theta = theta + move.steps
    assert errors[1] < errors[0] ** 2 * 10 and errors[2] < errors[1] ** 2 * 10


def test_random_walk_widths():
    _, view = _view(np.zeros((4000, 3)), (1.0, 1.0))
    move = RandomWalk(0.02, adaptive=False)(view, np.arange(4000), np.random.default_rng(1))
    np.testing.assert_allclose(move.steps.std(axis=0), 0.02, rtol=0.05)
    near = ARM.end_effector([0.4, 0.5, 0.6]) + 1e-4
    _, view = _view(np.tile([0.4, 0.5, 0.6], (5, 1)), near)
    adaptive = RandomWalk(0.02)(view, np.arange(5), np.random.default_rng(1))
    assert np.all(adaptive.sigma < 1e-3)  # walks at the scale of its own error


def test_guided_reaches_far_free_space_targets_in_one_iteration():
    targets = ARM.end_effector(ARM.sample(50, rng=2))
    batch = pfik.solve_ik(ARM, targets, tolerance=1e-5, rng=0)
    assert batch.success.all() and np.all(batch.iterations <= 2)


def test_batch_progress_is_reported_when_asked():
    import io

    from pfik.ik import solve_batch

    out = io.StringIO()
    targets = ARM.end_effector(ARM.sample(30, rng=1))
    batch = solve_batch(ParticleFilterIK(ARM), targets, tolerance=1e-5, rng=0, progress=out)
    assert batch.success.all()
    assert out.getvalue().splitlines()[-1].startswith("solve_ik: 30/30 targets (100 %)")
    with pytest.raises(ValueError, match="history: kept for a single target only"):
        solve_batch(ParticleFilterIK(ARM), targets, history=True)


def test_batch_errors_are_those_of_its_configurations():
    """The arrays of a batch agree with each other: error = |FK(configuration) - target|."""
    targets = ARM.end_effector(ARM.sample(5, rng=3))
    for direct in (False, True):
        batch = solve_ik(ARM, targets, tolerance=1e-5, rng=0, direct=direct)
        assert batch.success.all() and (batch.iterations == (0 if direct else 1)).all()
        errors = np.hypot(*(ARM.end_effector(batch.configurations) - targets).T)
        np.testing.assert_allclose(errors, batch.error, atol=1e-12)
