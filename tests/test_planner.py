"""The planner of section 6: outcomes on the seven examples, free motions, parameters.

Every returned trajectory is re-checked with the shapely checker of
``tests/independent_checker.py`` (not pfik.collision): every pose, and every
motion sampled so that no joint moves more than 0.0005 rad between checks.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from independent_checker import DENSE_STEP, IndependentChecker
from shapely.geometry import LineString, Polygon

import pfik
from pfik import Chain, Goal, Scene, SceneError
from pfik.collision import CollisionChecker
from pfik.freespace import Roadmap, TrapezoidalMap
from pfik.planning import (
    PlanError,
    PlanParameters,
    PlanResult,
    follow,
    reach_interval,
    within_reach,
)
from pfik.scene import REASONS

REACHABLE = ["corridor", "gap", "cluttered"]
UNREACHABLE = ["far_goal", "inner_hole", "walled_goal", "blocked_arm"]


def assert_free(scene, configurations):
    """The independent re-check: zero colliding poses and motions."""
    found = IndependentChecker(scene).check_path(configurations, step=DENSE_STEP)
    assert found == [], f"{len(found)} collisions, first: {found[0]}"


def test_the_independent_checker_sees_collisions():
    # Without this the re-checks below could pass by never finding anything.
    wall = [(1.0, 0.5), (1.2, 0.5), (1.2, 3.0), (1.0, 3.0)]
    scene = Scene(bounds=(-3, -3, 3, 3), obstacles=[wall], goal=Goal(center=(0.0, 2.0), radius=0.05),
                  chain=Chain([2.0, 0.5]))
    check = IndependentChecker(scene)
    assert check.free([[0.0, 0.0], [np.pi / 2, 0.0]]).tolist() == [True, True]
    assert not check.free([[0.6, 0.0]])[0]  # through the wall
    assert not check.free([[np.arctan2(0.5, 1.0), 0.0]])[0]  # touching its corner counts
    long = Scene(bounds=(-3, -3, 3, 3), obstacles=[], goal=Goal(center=(0.0, 2.0), radius=0.05),
                 chain=Chain([2.0, 1.5]), initial=[np.pi / 4, 0.0])
    assert not IndependentChecker(long).free([[0.0, 0.0]])[0]  # the last link leaves B
    # Both ends free, the swing between them is not: found, with where.
    found = check.check_path([[0.0, 0.0], [np.pi / 2, 0.0]])
    assert len(found) == 1 and found[0].motion == 0
    # The long arm first meets the wall's far lower corner (1.2, 0.5).
    assert found[0].fraction == pytest.approx(np.arctan2(0.5, 1.2) / (np.pi / 2), abs=1e-3)
    # A sliver 0.0015 thick that the arm sweeps over between two free ends 0.02
    # rad apart: the endpoints alone would miss it, the 0.0005 rad samples do not.
    sliver = [(1.5, 0.002), (2.5, 0.002), (2.5, 0.0035), (1.5, 0.0035)]
    thin = Scene(bounds=(-3, -3, 3, 3), obstacles=[sliver], goal=Goal(center=(0.0, 2.0), radius=0.05),
                 chain=Chain([2.0]), initial=[-0.01])
    assert IndependentChecker(thin).check_path([[-0.01], [0.01]])
    three = Scene(bounds=(-3, -3, 3, 3), obstacles=[], goal=Goal(center=(0.0, 2.0), radius=0.05),
                  chain=Chain([1.0, 1.0, 1.0]))
    assert not IndependentChecker(three).free([[0.0, 2.8, 2.8]])[0]  # links 0 and 2 cross


# -- the seven examples ---------------------------------------------------------------
@pytest.fixture(scope="module")
def scenes():
    return {name: pfik.load_scene(name) for name in REACHABLE + UNREACHABLE}


@pytest.mark.parametrize("name", REACHABLE)
def test_reachable_examples_reached_for_ten_seeds(name, scenes):
    scene = scenes[name]
    checker = CollisionChecker.from_scene(scene)
    for seed in range(10):
        result = pfik.plan(scene, rng=seed, checker=checker)
        assert isinstance(result, PlanResult)
        assert (result.reached, result.reason) == (True, "reached"), f"seed {seed}: {result}"
        assert result.final_distance <= result.parameters.epsilon
        assert result.stuck is None
        chosen = result.trajectories[result.chosen]
        assert chosen.marked and result.best == result.chosen
        np.testing.assert_array_equal(result.configurations, chosen.configurations)
        np.testing.assert_array_equal(result.configurations[0], scene.initial)
        # Each stage's last pose sits on its target (within the stage tolerance,
        # or the attempt would have been given up long before the goal).
        assert chosen.stage_errors[-1] <= result.parameters.tolerance + scene.goal.radius
        assert_free(scene, result.configurations)


@pytest.mark.parametrize("name", UNREACHABLE)
def test_unreachable_examples_give_their_reason(name, scenes):
    scene = scenes[name]
    for seed in range(2):
        result = pfik.plan(scene, rng=seed)
        assert not result.reached
        assert result.reason == scene.expected.reason
        assert result.final_distance > result.parameters.epsilon
        assert result.best_distance <= result.final_distance
        assert_free(scene, result.configurations)


def test_beyond_reach_is_decided_without_a_map(scenes):
    result = pfik.plan(scenes["far_goal"], rng=0)
    assert result.trajectories == () and result.free_space is None
    assert result.n_poses == 1 and result.timings["map"] == 0.0
    assert result.message == ("the goal region lies 3.48 to 3.58 from the base; the arm reaches "
                              "from 0 to 2.4")
    inner = pfik.plan(scenes["inner_hole"], rng=0)
    assert inner.message.endswith("the arm reaches from 0.8 to 1.6")


def test_no_free_path_names_the_start(scenes):
    result = pfik.plan(scenes["walled_goal"], rng=0)
    assert result.trajectories == () and result.free_space is not None
    assert result.message == ("no free end-effector path leads from [2.4, 0.0] to the goal: they "
                              "lie in different parts of the free space")


def test_arm_could_not_follow_says_where_it_got_stuck(scenes):
    scene = scenes["blocked_arm"]
    result = pfik.plan(scene, rng=0)
    assert result.reason == "arm_could_not_follow" and result.chosen is None
    stuck = result.stuck
    assert stuck is not None
    best = result.trajectories[result.best]
    assert stuck is best.stuck
    assert 0 <= stuck.stage < len(best.targets)
    np.testing.assert_array_equal(stuck.target, best.targets[stuck.stage])
    np.testing.assert_allclose(stuck.end_effector,
                               scene.chain.end_effector(best.configurations[stuck.pose]))
    # The arm stopped at the slot (y 0.9-1.0): it is too short to thread it.
    assert stuck.end_effector[1] < 1.1
    assert stuck.distance_to_goal > 0.5
    assert "stuck from target" in result.message
    assert result.best_distance == min(t.best_distance for t in result.trajectories)
    # The taut-arm test knew: the one candidate path needs a longer arm from
    # some target on, and the filter never got past it. The path is followed
    # once, to show where the arm stops, not in every round.
    (ruled,) = result.ruled_out
    assert ruled.index == best.index == 0 and ruled.needed > scene.chain.reach
    assert stuck.stage <= ruled.stage
    assert [t.attempt for t in result.trajectories] == [0]
    assert result.message.startswith("the arm (length 2.4) is too short for the only candidate "
                                     "end-effector path: following it would stretch it round the "
                                     "obstacles to 2.42 or more; best distance")
    # Without the test every round follows it again, with fresh randomness.
    slow = pfik.plan(scene, rng=0, taut_check=False, attempts=2)
    assert slow.ruled_out == () and [t.attempt for t in slow.trajectories] == [0, 1]
    assert max(t.stuck.stage for t in slow.trajectories) <= ruled.stage


# -- the dictionary D and the result ------------------------------------------------
def test_dictionary_D_keeps_every_tried_trajectory(scenes):
    result = pfik.plan(scenes["corridor"], rng=1, try_all=True, attempts=2)
    assert result.reached
    d = result.D
    assert len(d) == len(result.trajectories)
    for (index, attempt), traj in d.items():
        assert (traj.index, traj.attempt) == (index, attempt)
        assert traj.configurations.shape[1] == 3
        assert len(traj.aims) == traj.n_poses and traj.aims[0] == -1
        assert np.all(np.diff(traj.aims) >= 0)  # stages in order
        assert traj.marked == (traj.final_distance <= result.parameters.epsilon)
        np.testing.assert_array_equal(traj.targets[-1], scenes["corridor"].goal.center)
        assert_free(scenes["corridor"], traj.configurations)
    # With try_all every candidate path is followed; each is marked at most once.
    marked = [t.index for t in result.trajectories if t.marked]
    assert len(marked) == len(set(marked))
    # Path 0 (right round the box) would wrap the arm round it: ruled out, not tried.
    assert [r.index for r in result.ruled_out] == [0]
    assert {t.index for t in result.trajectories} == {1}
    assert set(result.timings) == set(pfik.planning.STAGES)
    assert all(v >= 0 for v in result.timings.values())
    assert result.timings["total"] >= result.timings["ik"] + result.timings["motion"]


def _ee_trace(chain, q, step=0.01):
    """End-effector positions along the motions of ``q``, at most ``step`` rad apart."""
    pts = [chain.end_effector(q[0])]
    for a, b in itertools.pairwise(q):
        k = max(1, int(np.ceil(np.max(np.abs(b - a)) / step)))
        pts += list(chain.end_effector(a + np.linspace(0, 1, k + 1)[1:, None] * (b - a)))
    return np.array(pts)


@pytest.mark.parametrize("name", ["corridor", "gap"])
def test_the_arm_stays_in_the_class_the_taut_test_assumes(name, scenes):
    """The theorem behind ``taut_check``, checked on real motions (the test off).

    The loop "arm at R_0, end-effector's path, arm back down to the base" is
    contractible at every pose, so the arm's own curve is in the class of "R_0
    then the path"; its length bounds that class's taut length.
    """
    from pfik.freespace import taut_lengths, wall_crossings

    scene = scenes[name]
    chain = scene.chain
    result = pfik.plan(scene, rng=3, taut_check=False, try_all=True, attempts=1)
    tmap = result.free_space.tmap
    base_arm = chain.joint_positions(scene.initial)
    checked = 0
    for traj in result.trajectories:
        q = traj.configurations
        for k in range(1, len(q)):
            trace = _ee_trace(chain, q[:k + 1])
            loop = np.vstack([base_arm, trace[1:], chain.joint_positions(q[k])[::-1][1:]])
            word = wall_crossings(tmap, loop)
            if word is None:
                continue  # a sampled chord grazed an obstacle: no class to compare
            checked += 1
            assert word == [[]], (traj.index, k)
            curve = np.vstack([base_arm, trace[1:]])
            assert taut_lengths(tmap, curve, [len(curve) - 1])[0] <= chain.reach * (1 + 1e-9)
    assert checked >= 20


def test_optimal_paths_are_free_and_end_at_the_goal(scenes):
    from shapely.geometry import Polygon

    for name in REACHABLE:
        scene = scenes[name]
        result = pfik.plan(scene, rng=1)
        obstacles = [Polygon(p) for p in scene.obstacles]
        for traj in result.trajectories:
            line = LineString(traj.optimal_path)
            assert not any(line.intersects(p) for p in obstacles)
            np.testing.assert_allclose(traj.optimal_path[-1], scene.goal.center)
            steps = np.hypot(*np.diff(traj.targets, axis=0).T)
            assert steps.max() <= result.parameters.spacing + 1e-12


def test_end_effector_path_length_is_close_to_the_optimal_path(scenes):
    result = pfik.plan(scenes["gap"], rng=2)
    traj = result.trajectories[result.chosen]
    optimal = LineString(traj.optimal_path).length
    start = scenes["gap"].chain.end_effector(scenes["gap"].initial)
    assert result.path_length() >= np.hypot(*(start - scenes["gap"].goal.center)) - 1e-9
    assert result.path_length() == pytest.approx(optimal, rel=0.05)
    assert result.path_length(step=None) <= result.path_length() + 1e-9


def test_same_seed_same_plan_and_global_state_untouched(scenes):
    np.random.seed(123)  # noqa: NPY002 - the global state pfik must leave alone
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    a = pfik.plan(scenes["gap"], rng=7)
    b = pfik.plan(scenes["gap"], rng=7)
    after = np.random.get_state()[1]  # noqa: NPY002
    np.testing.assert_array_equal(before, after)
    np.testing.assert_array_equal(a.configurations, b.configurations)
    assert [t.marked for t in a.trajectories] == [t.marked for t in b.trajectories]
    assert a.seed == 7
    # Always a seed: a Generator or fresh entropy gives one, and it replays the plan.
    for rng in (np.random.default_rng(7), None):
        c = pfik.plan(scenes["gap"], rng=rng)
        assert isinstance(c.seed, int) and 0 <= c.seed < 2**63
        again = pfik.plan(scenes["gap"], rng=c.seed)
        np.testing.assert_array_equal(again.configurations, c.configurations)
        assert f"seed {c.seed}" in c.summary()


# -- parameters ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"particles": 0}, "particles: expected an integer >= 1, got 0"),
        ({"particles": 2.5}, "particles: expected an integer >= 1, got 2.5"),
        ({"sigma": -0.1}, "sigma: expected a finite width > 0 (radians), got -0.1"),
        ({"iterations": True}, "iterations: expected an integer >= 1, got True"),
        ({"tolerance": float("nan")}, "tolerance: expected a finite distance > 0 (scene units) or "
                                      "None (a fraction of the reach), got nan"),
        ({"spacing": 0}, "spacing: expected a finite distance > 0 (scene units) or None (a "
                         "fraction of the reach), got 0"),
        ({"epsilon": "1e-3"}, "epsilon: expected a finite distance >= 0 (scene units) or None "
                              "(a fraction of the reach), got '1e-3'"),
        ({"particles": 10**6}, "particles: expected an integer from 1 to 100000 (a larger value "
                               "would not fit in memory), got 1000000"),
        ({"time_limit": 0}, "time_limit: expected a finite time > 0 (seconds) or None (none), "
                            "got 0"),
        ({"try_all": 1}, "try_all: expected True or False, got 1"),
        ({"attempts": 0}, "attempts: expected an integer >= 1, got 0"),
        ({"max_step": 0.0}, "max_step: expected a finite angle > 0 (radians), got 0.0"),
        ({"particle": 5}, "particle: unknown parameter; expected one of particles, sigma, "
                          "iterations, tolerance, spacing, open_factor, epsilon, final_iterations, "
                          "max_trajectories, try_all, margin, clearance, attempts, lag, "
                          "patience, repair_attempts, max_step, motion_iterations, "
                          "taut_check, method, time_limit, fallback, fallback_time, "
                          "withdraw"),
    ({"method": "fast"}, "method: expected one of 'pfik', 'paper', got 'fast'"),
        ({"taut_check": "yes"}, "taut_check: expected True or False, got 'yes'"),
    ],
)
def test_bad_parameters_name_field_value_and_expectation(options, message, scenes):
    with pytest.raises(PlanError) as info:
        pfik.plan(scenes["gap"], **options)
    assert str(info.value) == message
    assert isinstance(info.value, ValueError)
    assert info.value.field == next(iter(options))


def test_bad_scene_and_parameters_object():
    with pytest.raises(PlanError, match=r"^scene: expected a pfik.Scene, got str$"):
        pfik.plan("gap")
    with pytest.raises(PlanError, match=r"^parameters: expected a pfik.PlanParameters, "
                                        r"got dict$"):
        pfik.plan(pfik.load_scene("gap"), {"particles": 3})


def test_relative_defaults_follow_the_reach():
    small = PlanParameters().resolve(Chain([1.0, 0.8, 0.6]))
    assert (small.spacing, small.margin, small.clearance) == (0.1, 0.05, 0.24)
    big = PlanParameters(margin=0.0).resolve(Chain([100.0, 80.0, 60.0]))
    assert (big.spacing, big.margin, big.clearance) == (10.0, 0.0, 24.0)
    assert PlanParameters(spacing=0.3).resolve(Chain([1.0])).spacing == 0.3


def test_a_scene_in_other_units_plans_the_same_way():
    # The gap example drawn in centimetres: same geometry, 100 times larger.
    gap = pfik.load_scene("gap")
    cm = Scene(bounds=gap.bounds * 100, obstacles=[p * 100 for p in gap.obstacles],
               goal=Goal(center=gap.goal.center * 100, radius=gap.goal.radius * 100),
               chain=Chain(gap.chain.lengths * 100), initial=gap.initial)
    result = pfik.plan(cm, rng=0, tolerance=0.1, epsilon=0.1)
    assert result.reached
    assert result.parameters.spacing == pytest.approx(10.0)
    assert_free(cm, result.configurations)


# -- reach --------------------------------------------------------------------------------
def test_reach_interval_of_discs_and_polygons():
    assert reach_interval(Goal(center=(3.0, 4.0), radius=1.0), (0, 0)) == (4.0, 6.0)
    assert reach_interval(Goal(center=(0.1, 0.0), radius=0.5), (0, 0)) == (0.0, 0.6)
    square = Goal(polygon=[(2, -1), (4, -1), (4, 1), (2, 1)])
    near, far = reach_interval(square, (0, 0))
    assert near == 2.0 and far == pytest.approx(np.hypot(4, 1))


@pytest.mark.parametrize(
    ("center", "radius", "epsilon", "expected"),
    [
        ((2.4, 0.0), 0.0, 0.0, True),  # exactly at full stretch
        ((2.45, 0.0), 0.0, 0.0, False),
        ((2.45, 0.0), 0.06, 0.0, True),  # the disc reaches back into range
        ((2.45, 0.0), 0.0, 0.06, True),  # so does epsilon
        ((0.0, 0.0), 0.0, 0.0, True),  # 1 + 0.8 + 0.6 folds back to the base
    ],
)
def test_within_reach(center, radius, epsilon, expected):
    chain = Chain([1.0, 0.8, 0.6])
    assert within_reach(chain, Goal(center=center, radius=radius), epsilon) is expected


def test_within_reach_inner_hole():
    chain = Chain([1.2, 0.4])  # cannot come closer than 0.8 to its base
    assert not within_reach(chain, Goal(center=(0.5, 0.0), radius=0.2))
    assert within_reach(chain, Goal(center=(0.5, 0.0), radius=0.3))


# -- the parts used alone -------------------------------------------------------------------
def test_optimal_paths_never_touch_an_obstacle_where_the_path_turns_back():
    """Regression: a path that turns back round an obstacle's tip must keep clear of the tip."""
    from pfik.freespace import optimal_path

    bar = [(1.0, 1.9), (4.0, 1.9), (4.0, 2.1), (1.0, 2.1)]
    tmap = TrapezoidalMap((0.0, 0.0, 4.0, 4.0), [bar], rng=0)
    paths = Roadmap(tmap).paths((2.5, 3.0), (2.5, 1.0), k=3)
    assert paths
    obstacle = Polygon(bar)
    for path in paths:
        opt = optimal_path(tmap, path, margin=0.01)
        assert LineString(opt.points).distance(obstacle) > 0.005
        assert opt.length <= path.length + 1e-12


def test_follow_alone_reaches_targets_on_a_line():
    scene = pfik.load_scene("gap")
    checker = CollisionChecker.from_scene(scene)
    ik = pfik.ParticleFilterIK(scene.chain, checker=checker)
    line = np.linspace((2.4, 0.0), (2.0, 0.5), 6)[1:]
    traj = follow(scene.chain, line, scene.initial, scene.goal, ik, checker, rng=0)
    ee = scene.chain.end_effector(traj.configurations)
    assert np.hypot(*(ee[-1] - line[-1])) <= 1e-3
    assert traj.stage_errors.max() <= 1e-3
    assert not traj.marked and traj.stuck is not None  # the goal is elsewhere
    assert_free(scene, traj.configurations)


class _RecordingChecker:
    """The scene's checker, recording the start_free flag of every motion check."""

    def __init__(self, checker):
        self.checker, self.flags = checker, []

    def motion_is_free(self, a, b, *, max_iterations, start_free=False):
        self.flags.append(start_free)
        return self.checker.motion_is_free(a, b, max_iterations=max_iterations,
                                           start_free=start_free)


def test_follow_checks_the_start_of_its_first_motion_only():
    scene = pfik.load_scene("gap")
    exact = CollisionChecker.from_scene(scene)
    ik = pfik.ParticleFilterIK(scene.chain, checker=exact)
    line = np.linspace((2.4, 0.0), (2.0, 0.5), 6)[1:]
    motions = _RecordingChecker(exact)
    traj = follow(scene.chain, line, scene.initial, scene.goal, ik, motions, rng=0)
    assert len(motions.flags) >= 5 and motions.flags[0] is False and all(motions.flags[1:])
    assert_free(scene, traj.configurations)
    # From a pose in collision every motion's start is checked, and none is taken.
    wall = np.array([(0.9, -0.3), (1.1, -0.3), (1.1, 0.3), (0.9, 0.3)])
    blocked = _RecordingChecker(CollisionChecker(scene.chain, [*scene.obstacles, wall],
                                                 scene.bounds))
    stuck = follow(scene.chain, line, scene.initial, scene.goal, ik, blocked, rng=0)
    assert blocked.flags and not any(blocked.flags)
    assert len(stuck.configurations) == 1


class _Teleport:
    """A fake IK that always answers the same far-away (free) pose."""

    def __init__(self, theta):
        self.theta = np.asarray(theta, dtype=float)
        self.calls = 0

    def solve(self, target, initial=None, tolerance=1e-3, max_iterations=5, rng=None):
        from types import SimpleNamespace

        self.calls += 1
        return SimpleNamespace(configuration=self.theta.copy(), error=0.0, iterations=1,
                               success=True)


def test_a_motion_through_an_obstacle_is_never_returned():
    # A one-link arm; a wall stands between the start (pointing right) and the
    # pose the fake solver answers (pointing up): both poses are free, the
    # motion between them is not.
    wall = [(1.0, 0.5), (1.2, 0.5), (1.2, 3.0), (1.0, 3.0)]
    scene = Scene(bounds=(-3, -3, 3, 3), obstacles=[wall], goal=Goal(center=(0.0, 2.0), radius=0.05),
                  chain=Chain([2.0]))
    checker = CollisionChecker.from_scene(scene)
    up = [np.pi / 2]
    assert not checker.in_collision(up)
    ik = _Teleport(up)
    params = PlanParameters(repair_attempts=3, max_step=4.0)
    traj = follow(scene.chain, [(0.0, 2.0)], scene.initial, scene.goal, ik, checker, params, rng=0)
    assert traj.repairs == 4 and ik.calls == 4
    assert not traj.marked
    # What was kept is the free part of the motion, never the pose behind the wall.
    assert np.all(traj.configurations[:, 0] < np.arctan2(0.5, 1.0))
    assert_free(scene, traj.configurations)


def test_a_jump_larger_than_max_step_is_not_taken():
    scene = Scene(bounds=(-3, -3, 3, 3), obstacles=[], goal=Goal(center=(0.0, 2.0), radius=0.05),
                  chain=Chain([2.0]))
    checker = CollisionChecker.from_scene(scene)
    traj = follow(scene.chain, [(0.0, 2.0)], scene.initial, scene.goal, _Teleport([np.pi / 2]),
                  checker, PlanParameters(max_step=1.0), rng=0)
    assert traj.n_poses == 1  # the arm stayed where it was
    traj = follow(scene.chain, [(0.0, 2.0)], scene.initial, scene.goal, _Teleport([np.pi / 2]),
                  checker, PlanParameters(max_step=2.0), rng=0)
    assert traj.marked and traj.n_poses == 2


def test_joint_limits_are_kept_along_every_motion():
    # Joint limits: the IK keeps every pose within them, and the planner must
    # write consecutive poses so that the motion between them does too.
    chain = Chain([1.0, 0.8], limits=[[-0.5, 2.5], [-2.5, 2.5]])
    scene = Scene(bounds=(-2, -2, 2, 2), obstacles=[[(1.0, -1.5), (1.4, -1.5), (1.4, -1.1)]],
                  goal=Goal(center=(-0.6, 1.3), radius=0.05), chain=chain, initial=[0.0, 0.0])
    result = pfik.plan(scene, rng=0)
    assert result.reached
    q = result.configurations
    for a, b in itertools.pairwise(q):
        s = np.linspace(0, 1, 50)[:, None]
        assert chain.within_limits(a + s * (b - a)).all()
    assert_free(scene, q)


# -- random scenes ----------------------------------------------------------------------------
@st.composite
def random_scenes(draw):
    n = draw(st.integers(2, 3))
    lengths = draw(st.lists(st.floats(0.4, 1.0), min_size=n, max_size=n))
    reach = sum(lengths)
    size = reach + 0.4
    boxes = []
    for _ in range(draw(st.integers(1, 4))):
        x = draw(st.floats(-size + 0.1, size - 0.5))
        y = draw(st.floats(-size + 0.1, size - 0.5))
        w = draw(st.floats(0.1, 0.6))
        h = draw(st.floats(0.1, 0.6))
        boxes.append([(x, y), (x + w, y), (x + w, y + h), (x, y + h)])
    angle = draw(st.floats(-np.pi, np.pi))
    dist = draw(st.floats(0.2, 1.0)) * reach
    goal = (dist * np.cos(angle), dist * np.sin(angle))
    initial = draw(st.lists(st.floats(-np.pi, np.pi), min_size=n, max_size=n))
    try:
        return Scene(bounds=(-size, -size, size, size), obstacles=boxes,
                     goal=Goal(center=goal, radius=0.05), chain=Chain(lengths), initial=initial)
    except SceneError:
        assume(False)


@settings(max_examples=25, suppress_health_check=[HealthCheck.too_slow,
                                                   HealthCheck.filter_too_much])
@given(random_scenes(), st.integers(0, 2**16))
def test_whatever_plan_returns_passes_the_independent_checker(scene, seed):
    result = pfik.plan(scene, rng=seed, attempts=1, max_trajectories=2)
    assert result.reason in REASONS
    assert result.reached == (result.reason == "reached")
    assert result.reached == (result.final_distance <= result.parameters.epsilon)
    np.testing.assert_array_equal(result.configurations[0], scene.initial)
    assert_free(scene, result.configurations)


def test_a_thick_arm_gets_a_margin_that_lets_it_through_and_is_told_when_not(scenes):
    """corridor with 0.1-thick links: the default margin (reach / 48 + thickness) reaches the
    goal; a margin thinner than the arm fails, and the reason says what the numbers are."""
    s = scenes["corridor"]
    thick = s.replace(chain=pfik.Chain(s.chain.lengths, base=s.chain.base, thickness=0.1))
    for seed in range(5):
        result = pfik.plan(thick, rng=seed)
        assert result.reached, (seed, result.message)
        assert result.parameters.margin == pytest.approx(s.chain.reach / 48 + 0.1)
    failed = pfik.plan(thick, rng=0, margin=0.05)
    assert failed.reason == "arm_could_not_follow"
    assert ("the arm is 0.1 thick and the end-effector path keeps 0.05 from the obstacle corners "
            "(margin): a larger margin may let it through") in failed.message


def test_progress_is_reported_on_stderr_and_changes_nothing(scenes, capsys):
    quiet = pfik.plan(scenes["gap"], rng=2)
    loud = pfik.plan(scenes["gap"], rng=2, progress=True)
    np.testing.assert_array_equal(loud.configurations, quiet.configurations)
    err = capsys.readouterr().err
    n = len(quiet.trajectories[0].targets)
    assert f"pfik: candidate path {quiet.trajectories[0].index}, round 1 of 6: target {n} of {n}" in err
    assert err.endswith("\n")


def test_time_limit_stops_every_stage_and_says_so(scenes):
    """100000 iterations a stage would run for minutes; the limit ends the plan, the filter
    runs included, and the result says why (poses so far are still free)."""
    from independent_checker import IndependentChecker

    scene = pfik.load_scene("blocked_arm")
    result = pfik.plan(scene, rng=0, iterations=100_000, time_limit=0.3)
    assert result.reason == "time_limit" and not result.reached
    assert "stopped at the time limit of 0.3 s" in result.message
    assert result.timings["total"] < 10.0  # generous: the limit is checked every iteration
    assert IndependentChecker(scene).check_path(result.configurations) == []
    # a plan that finishes in time is not affected by its limit
    quick = pfik.plan(scenes["gap"], rng=0, time_limit=60.0)
    np.testing.assert_array_equal(quick.configurations, pfik.plan(scenes["gap"], rng=0).configurations)


def test_a_filter_past_its_deadline_stops_with_the_reason():
    import time

    from pfik.ik import ParticleFilterIK

    res = ParticleFilterIK(pfik.Chain([1.0, 0.8, 0.6])).solve(
        (1.2, 0.9), tolerance=1e-12, max_iterations=10**6, rng=0, deadline=time.perf_counter())
    assert res.reason == "time_limit" and res.iterations == 0
