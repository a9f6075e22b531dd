"""The explorer's model alone: no figure, no matplotlib; the planner's own pre-processing and clouds."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pfik
from pfik.planning import SCHEMA, PlanParameters, plan, prepare
from pfik.viz.explorer.edits import apply_edit, goal_edit
from pfik.viz.explorer.model import PARAMETERS, ExplorerModel
from pfik.viz.explorer.outcome import stage_clouds, tried_summary
from pfik.viz.explorer.sliders import slider_specs


@pytest.fixture
def model():
    return ExplorerModel("corridor", rng=0)


@pytest.fixture(scope="module")
def planned():
    """A model after one run, shared by the read-only tests."""
    m = ExplorerModel("corridor", rng=3)
    ok, message = m.run()
    assert ok, message
    return m


def test_the_model_imports_and_runs_without_matplotlib():
    # In a fresh interpreter: this one has matplotlib loaded by other tests.
    code = textwrap.dedent("""
        import sys
        from pfik.viz.explorer.model import ExplorerModel
        m = ExplorerModel("gap", rng=0)
        assert m.move_goal((2.0, 0.5))[0] and m.run()[0] and m.result.reached
        m.stage_clouds(1)
        print(sorted(name for name in sys.modules if name.split(".")[0] == "matplotlib"))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


# -- pre-processing: prepare's, for the same seed ---------------------------------------
def test_the_preprocessing_is_prepare_for_the_same_seed(model):
    own = prepare(model.scene, model.parameters, rng=model.seed)
    prep = model.preprocessing.preparation
    assert len(prep.candidates) == len(own.candidates) == 2
    for a, b in zip(prep.candidates, own.candidates, strict=True):
        assert a.index == b.index
        assert np.array_equal(a.targets, b.targets)
        assert (a.ruled_out is None) == (b.ruled_out is None)
    # the taut-arm test rules the shortest path out; the explorer shows the path the planner follows
    assert own.candidates[0].ruled_out is not None
    assert np.array_equal(model.preprocessing.targets, own.followable[0].targets)


def test_a_new_seed_is_the_next_runs(model):
    assert model.set_seed("7") == (True, "seed = 7; press Run to plan with it.")
    assert model.run()[0] and model.result.seed == 7
    own = plan(model.scene, model.parameters, rng=7)
    assert np.array_equal(model.result.configurations, own.configurations)
    assert model.set_seed("-1") == (False, "Seed not changed: expected an integer >= 0, got '-1'.")
    assert model.set_seed(2.5)[0] is False and model.seed == 7


def test_the_outcome_names_the_candidates_and_the_ruled_out_path(model):
    head, lines, reached = model.outcome()
    assert head == "No run yet: press Run." and reached is None
    assert "2 candidate paths (1 ruled out: the arm is too short), 28 targets" in lines[0]


def test_a_goal_beyond_reach_gives_the_planners_reason(model):
    assert model.move_goal((2.5, 2.5))[0]
    assert model.preprocessing.preparation.reason == "beyond_reach"
    assert model.preprocessing.tmap is None and model.preprocessing.targets is None
    assert model.outcome()[1] == [
        "Pre-processing: the goal region lies 3.49 to 3.59 from the base; the arm reaches from 0 "
        "to 2.4."]


# -- parameters: the schema's ----------------------------------------------------------------
@pytest.mark.parametrize("name", ["corridor", "gap", "cluttered"])
def test_the_defaults_are_the_planners_for_the_arm(name):
    m = ExplorerModel(name, rng=0)
    chain = m.scene.chain
    assert m.parameters == PlanParameters().resolve(chain)
    assert m.parameters.spacing == pytest.approx(chain.reach / 24)


def test_the_sliders_are_made_from_the_schema(model):
    specs = slider_specs(model.parameters, PARAMETERS)
    assert [s.name for s in specs] == list(PARAMETERS)
    defaults = PlanParameters.defaults(model.scene.chain)
    for spec in specs:
        schema = SCHEMA[spec.name]
        assert spec.value == defaults[spec.name]
        assert spec.log == schema.log and spec.integer == (schema.kind is int)
        assert (spec.value_at(spec.low), spec.value_at(spec.high)) == pytest.approx(schema.typical)
        assert spec.value_at(spec.position(spec.value)) == pytest.approx(spec.value)


def test_a_parameter_is_validated_by_the_schema(model):
    assert model.set_parameter("sigma", -1.0) == (
        False, "sigma not changed: expected a finite width > 0 (radians), got -1.0.")
    assert model.set_parameter("particles", 12.0) == (True, "particles = 12; press Run to plan with it.")
    assert model.parameters.particles == 12 and isinstance(model.parameters.particles, int)
    assert model.set_parameter("try_all", True) == (True, "try_all = True; press Run to plan with it.")
    ok, message = model.set_parameter("nope", 1)
    assert not ok and message.startswith("Unknown parameter 'nope': expected one of particles, ")


def test_parameters_and_options_combine_as_in_plan():
    m = ExplorerModel("gap", PlanParameters(particles=10, spacing=0.2), sigma=0.02, rng=1)
    assert (m.parameters.particles, m.parameters.sigma, m.parameters.spacing) == (10, 0.02, 0.2)
    assert m.parameters.margin == pytest.approx(m.scene.chain.reach / 48)  # filled in for the arm
    with pytest.raises(pfik.PlanError, match=r"^parameters: expected a pfik.PlanParameters, got dict"):
        ExplorerModel("gap", {"particles": 10})


def test_unknown_or_bad_options_fail_at_construction():
    with pytest.raises(pfik.PlanError, match=r"^particles: expected an integer >= 1, got 0$"):
        ExplorerModel("corridor", particles=0)
    with pytest.raises(pfik.PlanError, match=r"^nope: unknown parameter"):
        ExplorerModel("corridor", nope=1)
    with pytest.raises(pfik.PlanError, match=r"^rng: expected a seed"):
        ExplorerModel("corridor", rng=-2)


def test_a_new_spacing_recomputes_the_targets_and_drops_the_run(model):
    assert model.run()[0] and model.result is not None
    assert model.set_parameter("spacing", 0.05)[0]
    assert model.result is None
    targets = model.preprocessing.targets
    assert np.max(np.hypot(*np.diff(targets, axis=0).T)) <= 0.05 + 1e-9


def test_other_parameters_keep_the_run_but_mark_it_stale(model):
    assert model.run()[0]
    assert not model.stale
    before = model.preprocessing
    model.set_parameter("particles", 10)
    assert model.result is not None and model.stale
    assert model.preprocessing is before  # the filter's parameters leave the paths as they were
    assert model.outcome()[1][-1] == "(parameters changed since this run: press Run again)"


# -- runs and the planner's own clouds ----------------------------------------------------------
def test_the_run_is_the_plan_for_the_same_seed(planned):
    own = plan(planned.scene, planned.parameters, rng=3)
    assert np.array_equal(planned.result.configurations, own.configurations)
    assert planned.result.parameters == own.parameters


def test_the_clouds_are_the_recorded_ones_for_the_same_seed(planned):
    own = plan(planned.scene, planned.parameters, rng=3, record=True)
    traj = own.trajectories[own.best]
    checked = 0
    for pose in range(1, len(traj.configurations)):
        clouds = planned.stage_clouds(pose)
        expected = [r for r in own.stages_of(own.best) if r.target_index == traj.aims[pose]]
        assert len(clouds.runs) == len(expected) > 0
        for a, b in zip(clouds.runs, expected, strict=True):
            assert np.array_equal(a.particles, b.particles) and np.array_equal(a.weights, b.weights)
            assert a.clearance == b.clearance and a.taken == b.taken
        assert np.array_equal(clouds.target, traj.targets[traj.aims[pose]])
        # the pose on screen is the pose the taken run gave (or a repair's part of that motion)
        assert any(r.taken for r in clouds.runs)
        checked += 1
    assert checked == len(traj.configurations) - 1
    assert planned.stage_clouds(0) is None and stage_clouds(None, None, 3) is None


def test_the_outcome_after_a_run(planned):
    head, lines, reached = planned.outcome()
    r = planned.result
    assert head == "Reached the goal" and reached
    assert lines[1] == f"final distance {r.final_distance:.3g},  {r.n_poses} poses,  " \
        f"{r.timings['total'] * 1e3:.0f} ms"
    assert lines[2] == f"trajectory used: D[{r.trajectories[r.best].index}]; tried: " \
        f"{tried_summary(r.trajectories)}"


def test_tried_summary_counts_repeated_attempts_once():
    class T:
        def __init__(self, index, marked):
            self.index, self.marked = index, marked

    assert tried_summary([T(0, False), T(0, False), T(1, True)]) == \
        "D[0] (2 attempts, not marked), D[1] (marked)"


# -- edits ----------------------------------------------------------------------------------------
def test_edits_answer_accepted_and_message(model):
    assert model.move_goal((1.5, 0.8)) == (False, "Goal not moved: goal [1.5, 0.8] lies inside obstacle 0.")
    assert model.move_base((1.5, 0.8)) == (False, "Base not moved: base [1.5, 0.8] lies inside obstacle 0.")
    assert model.remove_obstacle(3) == (False, "Nothing removed: there is no obstacle 3 (the scene has 1).")
    assert model.move_vertex(0, 7, (1, 1)) == (False, "Obstacle not changed: obstacle 0 has no corner 7.")
    assert model.add_rectangle((0, 0), (0.001, 0.5))[0] is False
    assert not model.edited
    assert model.add_rectangle((2.0, -0.8), (2.6, -0.3)) == (True, "Rectangle added as obstacle 1.")
    assert model.remove_obstacle(1) == (True, "Obstacle 1 removed.")
    assert model.edited and model.scene.expected is None
    assert model.reset() == (True, "Scene reset to the original.")
    assert model.scene == pfik.load_scene("corridor") and not model.edited


def test_a_refused_edit_changes_nothing(model):
    assert model.run()[0]
    scene, pre, result = model.scene, model.preprocessing, model.result
    assert not model.move_goal((1.5, 0.8))[0]
    assert model.scene is scene and model.preprocessing is pre and model.result is result


def test_the_start_pose_moves_to_a_free_pose_at_the_click(model):
    ok, message = model.move_start((0.5, 1.6))
    chain = model.scene.chain
    assert ok and message.startswith("Start pose moved: end-effector at (0.5")
    assert np.hypot(*(chain.end_effector(model.scene.initial) - (0.5, 1.6))) < 0.02 * chain.reach
    assert model.scene.first_contact(model.scene.initial) is None
    assert np.allclose(model.preprocessing.graph_path[0], chain.end_effector(model.scene.initial))
    ok, message = model.move_start((2.9, 2.9))
    assert not ok and "beyond the arm's reach" in message


_CORRIDOR = pfik.load_scene("corridor")


@settings(max_examples=25, deadline=None)
@given(x=st.floats(-1.2, 3.2), y=st.floats(-1.2, 3.2))
def test_a_goal_edit_is_accepted_exactly_when_the_scene_accepts_it(x, y):
    m = ExplorerModel(_CORRIDOR, rng=0)
    before = m.preprocessing
    ok, message = m.move_goal((x, y))
    try:
        _CORRIDOR.replace(goal=pfik.Goal(center=(x, y), radius=_CORRIDOR.goal.radius))
        valid = True
    except pfik.SceneError:
        valid = False
    assert ok == valid
    if ok:
        assert np.allclose(m.scene.goal.center, (x, y)) and m.preprocessing is not before
    else:
        assert m.scene is _CORRIDOR and m.preprocessing is before
        assert message.startswith("Goal not moved: ")
    assert apply_edit(_CORRIDOR, goal_edit(_CORRIDOR, (x, y)))[1] == message


def test_save_scene_round_trip(model, tmp_path):
    assert model.add_rectangle((2.0, -0.8), (2.6, -0.3))[0]
    out = tmp_path / "edited.toml"
    assert model.save_scene(out) == (True, f"Scene saved to {out}.")
    assert pfik.load_scene(out) == model.scene
    ok, message = model.save_scene(tmp_path / "no" / "such.toml")
    assert not ok and message.startswith("Scene not saved:")
