"""Hard scenes (pfik.passages) and the joint-space fallback (plan(fallback="ompl")).

The horn is checked against OMPL's construction written out again here from
``demos/KinematicChainBenchmark.cpp`` (``createHornEnvironment``); every path
the planner returns is re-checked with the independent shapely checker.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from independent_checker import IndependentChecker

import pfik
from pfik import passages
from pfik.planning import PlanError
from pfik.planning.fallback import seed_poses

HAVE_OMPL = True
try:
    import ompl  # noqa: F401
except ImportError:  # pragma: no cover - the extra is not installed
    HAVE_OMPL = False
needs_ompl = pytest.mark.skipif(not HAVE_OMPL, reason="needs the extra pfik[ompl]")


def ompl_horn_vertices(d: int) -> list[tuple[float, float]]:
    """The horn's wall vertices as OMPL's createHornEnvironment computes them."""
    eps = math.log(d) / d
    w = 1.0 / d
    out = []
    for y0, scale in ((-eps, w * (1 + math.pi * eps)), (eps, w * (1 - math.pi * eps))):
        x, y, theta = w, y0, 0.0
        out.append((x, y))
        for _ in range(d - 1):
            theta += math.pi / d
            x, y = x + math.cos(theta) * scale, y + math.sin(theta) * scale
            out.append((x, y))
    return out


@pytest.mark.parametrize("n", [4, 7, 12, 20])
def test_the_horn_is_ompls(n):
    scene = passages.horn(n)
    walls = shapely.union_all([shapely.Polygon(p) for p in scene.obstacles])
    vertices = ompl_horn_vertices(n)
    assert len(vertices) == 2 * n  # 2 (n - 1) segments, n - 1 per wall
    # Each of OMPL's wall vertices lies on a wall strip's border (the passage side).
    assert max(walls.boundary.distance(shapely.Point(v)) for v in vertices) < 1e-9
    assert np.allclose(scene.chain.lengths, 1 / n)
    assert scene.initial.tolist() == [0.0] + [math.pi / n] * (n - 1)
    goal_pose = np.r_[math.pi - 0.001, np.zeros(n - 1)]
    assert scene.goal.distance(scene.chain.end_effector(goal_pose)) == 0.0
    checker = IndependentChecker(scene)
    assert checker.free(np.vstack((scene.initial, goal_pose))).all()


@pytest.mark.parametrize("name", sorted(passages.FAMILIES))
@pytest.mark.parametrize("n", [4, 10])
def test_every_family_starts_free_with_the_goal_within_reach(name, n):
    scene = passages.family(name)(n)
    assert IndependentChecker(scene).free(scene.initial[None]).all()
    assert np.hypot(*scene.goal.center) <= scene.chain.reach + 1e-12


@given(turn=st.floats(-math.pi, math.pi), n=st.integers(3, 12))
@settings(max_examples=20, deadline=None)
def test_turning_the_horn_turns_walls_start_and_goal(turn, n):
    plain, turned = passages.horn(n), passages.horn(n, turn=turn)
    c, s = math.cos(turn), math.sin(turn)
    rot = np.array([[c, -s], [s, c]])
    for a, b in zip(plain.obstacles, turned.obstacles, strict=True):
        assert np.allclose(a @ rot.T, b, atol=1e-12)
    assert np.allclose(plain.chain.joint_positions(plain.initial) @ rot.T,
                       turned.chain.joint_positions(turned.initial), atol=1e-12)
    assert np.allclose(rot @ plain.goal.center, turned.goal.center, atol=1e-12)


@needs_ompl
@given(turn=st.floats(-math.pi, math.pi))
@settings(max_examples=3, deadline=None)
def test_a_turned_horn_is_solved_without_collisions(turn):
    scene = passages.horn(4, turn=turn)
    result = pfik.plan(scene, rng=0, fallback="ompl", fallback_time=30.0)
    assert result.reached, result.message
    assert result.found_by in ("particle_filter", "ompl:RRTConnect")
    assert result.configurations[0].tolist() == scene.initial.tolist()
    assert scene.goal.distance(scene.chain.end_effector(result.configurations[-1])) <= 1e-3
    assert IndependentChecker(scene).check_path(result.configurations) == []


@needs_ompl
def test_the_fallback_finds_a_path_where_a_starved_filter_gives_up():
    scene = pfik.load_scene("gap")
    # The paper's filter (no stage 0) with one particle and one iteration a stage.
    starved = dict(method="paper", particles=1, iterations=1, final_iterations=1, attempts=1,
                   rng=0)
    paper = pfik.plan(scene, **starved)
    assert not paper.reached and paper.reason == "arm_could_not_follow"
    result = pfik.plan(scene, fallback="ompl", fallback_time=30.0, **starved)
    assert result.reached and result.reason == "reached"
    assert result.found_by == "ompl:RRTConnect"
    assert "OMPL's RRTConnect" in result.message
    q = result.configurations
    assert q[0].tolist() == scene.initial.tolist()
    assert scene.goal.distance(scene.chain.end_effector(q[-1])) <= result.parameters.epsilon
    assert IndependentChecker(scene).check_path(q) == []
    assert set(result.timings) == set(pfik.planning.STAGES)
    assert result.timings["search"] > 0


@needs_ompl
def test_a_fallback_out_of_time_claims_nothing():
    starved = dict(particles=1, iterations=1, final_iterations=1, attempts=1, rng=0)
    result = pfik.plan(passages.horn(8), fallback="ompl", fallback_time=0.01, **starved)
    assert not result.reached and result.found_by is None
    assert result.reason == "arm_could_not_follow"
    assert "which proves nothing" in result.message


def test_the_paper_method_is_unchanged_by_default():
    scene = pfik.load_scene("gap")
    default = pfik.plan(scene, rng=0)
    none = pfik.plan(scene, rng=0, fallback="none")
    assert default.parameters.fallback == "none"
    assert np.array_equal(default.configurations, none.configurations)
    assert default.found_by == "particle_filter"
    assert pfik.plan(pfik.load_scene("far_goal"), rng=0).found_by is None


def test_targets_thinned_in_the_open_follow_the_same_passage_without_collisions():
    # The hairpin of 6 links crosses open space before its narrow end: with
    # open_factor 2 the planner needs fewer poses there and none collides.
    scene = passages.hairpin(6)
    even = pfik.plan(scene, rng=0)
    thinned = pfik.plan(scene, rng=0, open_factor=2.0)
    assert even.reached and thinned.reached
    assert thinned.n_poses < even.n_poses
    spacing = thinned.parameters.spacing
    targets = thinned.trajectories[thinned.chosen].targets
    steps = np.hypot(*np.diff(targets, axis=0).T)
    assert steps.max() > 1.5 * spacing and steps.max() <= 2 * spacing * (1 + 1e-9)
    assert IndependentChecker(scene).check_path(thinned.configurations) == []
    assert pfik.plan(scene, rng=0, open_factor=1.0).configurations.tolist() == (
        even.configurations.tolist())  # 1, the default, is the paper's even partition
    with pytest.raises(PlanError, match=r"^open_factor: expected a finite factor >= 1, got 0.5"):
        pfik.plan(scene, open_factor=0.5)


def test_fallback_parameters_are_checked():
    with pytest.raises(PlanError, match=r"^fallback: expected one of 'none', 'ompl', got 'rrt'$"):
        pfik.plan(pfik.load_scene("gap"), fallback="rrt")
    with pytest.raises(PlanError, match=r"^fallback_time: expected a finite time > 0 \(seconds\)"):
        pfik.PlanParameters(fallback_time=0.0)


def test_without_ompl_the_fallback_names_the_extra(monkeypatch):
    from pfik.planning import joint_search

    for name in ("ompl", "ompl.base", "ompl.geometric", "ompl.util"):
        monkeypatch.setitem(sys.modules, name, None)  # importing them now raises ImportError
    with pytest.raises(ImportError, match=r"^the joint-space fallback needs ompl.base, from the "
                                          r"'ompl' extra: pip install 'pfik\[ompl\]'$"):
        joint_search.require_ompl()


def test_cli_without_ompl_says_which_extra_in_one_line(monkeypatch, capsys):
    from pfik.cli import main

    for name in ("ompl", "ompl.base", "ompl.geometric", "ompl.util"):
        monkeypatch.setitem(sys.modules, name, None)
    assert main(["plan", "blocked_arm", "--rng", "0", "--fallback", "ompl", "--attempts", "1"]) == 2
    err = capsys.readouterr().err
    assert err == ("pfik: the joint-space fallback needs ompl.base, from the 'ompl' extra: "
                   "pip install 'pfik[ompl]'\n")


def test_seed_poses_start_at_r0_and_each_comes_with_its_free_prefix():
    scene = passages.horn(5)
    result = pfik.plan(scene, rng=1, attempts=1)
    poses, prefixes = seed_poses(scene.initial, result.trajectories)
    assert poses[0].tolist() == scene.initial.tolist()
    assert len(poses) == len(prefixes) <= 200
    for pose, prefix in zip(poses, prefixes, strict=True):
        assert prefix[0].tolist() == scene.initial.tolist()
        assert prefix[-1].tolist() == pose.tolist()
    assert len({tuple(p) for p in poses}) == len(poses)


@needs_ompl
def test_joint_search_refuses_an_unknown_planner():
    from pfik.collision import CollisionChecker
    from pfik.planning.joint_search import joint_search

    scene = passages.horn(4)
    with pytest.raises(ValueError, match=r"^planner: expected one of RRTConnect, .*got 'A\*'$"):
        joint_search(scene, CollisionChecker.from_scene(scene), scene.initial[None], planner="A*")


@needs_ompl
def test_a_plan_file_keeps_which_method_found_the_path(tmp_path):
    starved = dict(method="paper", particles=1, iterations=1, final_iterations=1, attempts=1,
                   rng=0)
    result = pfik.plan(pfik.load_scene("gap"), fallback="ompl", fallback_time=30.0, **starved)
    back = pfik.load_plan(pfik.save_plan(result, tmp_path / "gap.json"))
    assert back.found_by == result.found_by == "ompl:RRTConnect"
    assert np.array_equal(back.configurations, result.configurations)
    assert back.parameters.fallback == "ompl"
