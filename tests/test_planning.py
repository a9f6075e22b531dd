"""The planner as a composition of public parts: prepare, follow, the record, the schema, timings."""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pfik
from pfik.cli import build_parser
from pfik.collision import CollisionChecker
from pfik.experiments.grid import BASELINE, OPTIONAL, PARAMETERS, setting
from pfik.planning import (
    METHODS,
    SCHEMA,
    STAGES,
    PlanError,
    PlanParameters,
    follow,
    make_filters,
    prepare,
)
from pfik.planning.prepare import PREPARE_PARAMETERS

REACHED = ("corridor", "gap", "cluttered")


@pytest.fixture(scope="module")
def scenes():
    return {name: pfik.load_scene(name) for name in pfik.bundled_scenes()}


# -- prepare ----------------------------------------------------------------------
@pytest.mark.parametrize("name", (*REACHED, "blocked_arm"))
def test_prepare_gives_the_paths_and_targets_the_plan_followed(name, scenes):
    scene = scenes[name]
    prep = prepare(scene, rng=3)
    result = pfik.plan(scene, rng=3)
    by_index = {c.index: c for c in prep.candidates}
    assert result.trajectories
    for traj in result.trajectories:
        c = by_index[traj.index]
        assert np.array_equal(traj.optimal_path, c.optimal_path)
        assert np.array_equal(traj.graph_path, c.graph_path)
        assert np.array_equal(traj.targets, c.targets)
    assert [r.index for r in result.ruled_out] == [r.index for r in prep.ruled_out]
    corners = [np.array([t.corners for t in fs.tmap.trapezoids])
               for fs in (result.free_space, prep.free_space)]
    assert np.array_equal(*corners)


def test_prepare_targets_end_in_the_goal_and_respect_the_spacing(scenes):
    scene = scenes["cluttered"]
    prep = prepare(scene, PlanParameters(spacing=0.2), rng=0)
    assert prep.parameters.spacing == 0.2 and prep.reason is None
    for c in prep.candidates:
        assert scene.goal.distance(c.targets[-1]) == 0.0
        steps = np.hypot(*np.diff(np.vstack([prep.free_space.start, c.targets]), axis=0).T)
        assert steps.max() <= 0.2 + 1e-9


def test_prepare_reasons_match_the_plans(scenes):
    for name in ("far_goal", "inner_hole", "walled_goal"):
        prep = prepare(scenes[name], rng=0)
        assert prep.reason == pfik.plan(scenes[name], rng=0).reason == scenes[name].expected.reason
        assert prep.candidates == () and prep.message
    assert prepare(scenes["far_goal"]).free_space is None  # decided without a map
    assert prepare(scenes["far_goal"], reach_check=False).free_space is not None


def _another(spec, current):
    """A valid value of ``spec`` other than ``current``."""
    if spec.kind is bool:
        return not current
    if spec.choices is not None:
        return next(c for c in spec.choices if c != current)
    low, high = spec.typical
    return spec.kind(high) if spec.kind(high) != current else spec.kind(low)


@pytest.mark.parametrize("field", sorted(set(SCHEMA) - PREPARE_PARAMETERS))
def test_prepare_reads_only_its_parameters(field, scenes):
    # The explorer prepares again only when one of PREPARE_PARAMETERS changes.
    scene = scenes["cluttered"]
    base = PlanParameters().resolve(scene.chain)
    changed = replace(base, **{field: _another(SCHEMA[field], getattr(base, field))})
    a, b = prepare(scene, base, rng=4), prepare(scene, changed, rng=4)
    assert [c.index for c in a.candidates] == [c.index for c in b.candidates]
    for x, y in zip(a.candidates, b.candidates):
        assert np.array_equal(x.targets, y.targets)
        assert np.array_equal(x.optimal_path, y.optimal_path)
        assert (x.ruled_out is None) == (y.ruled_out is None)


def test_each_prepare_parameter_changes_what_prepare_gives(scenes):
    assert PREPARE_PARAMETERS <= set(SCHEMA)
    scene = scenes["cluttered"]
    base = prepare(scene, rng=4)
    assert len(prepare(scene, PlanParameters(max_trajectories=1), rng=4).candidates) == 1
    assert len(base.candidates) > 1
    assert len(prepare(scene, PlanParameters(spacing=0.3), rng=4).candidates[0].targets) < len(
        base.candidates[0].targets)
    thinned = prepare(scene, PlanParameters(open_factor=3.0), rng=4).candidates[0].targets
    assert len(thinned) < len(base.candidates[0].targets)
    assert {tuple(t) for t in thinned} <= {tuple(t) for t in base.candidates[0].targets}
    wide = prepare(scene, PlanParameters(margin=0.2), rng=4).candidates[0].optimal_path
    assert not np.array_equal(wide, base.candidates[0].optimal_path)
    assert base.ruled_out and not prepare(scene, PlanParameters(taut_check=False), rng=4).ruled_out
    far = scenes["far_goal"]
    gap = pfik.planning.reach_interval(far.goal, far.chain.base)[0] - far.chain.reach
    assert prepare(far).reason == "beyond_reach"
    assert prepare(far, PlanParameters(epsilon=1.01 * gap)).reason != "beyond_reach"


def test_prepare_rejects_what_is_not_a_scene():
    with pytest.raises(PlanError, match=r"^scene: expected a pfik.Scene, got str$"):
        prepare("gap")


def test_the_taut_ruling_rules_out_what_the_plan_does_not_follow(scenes):
    scene = scenes["blocked_arm"]
    prep = prepare(scene, rng=0)
    result = pfik.plan(scene, rng=0)
    assert prep.ruled_out and all(r.needed > scene.chain.reach for r in prep.ruled_out)
    followed = {t.index for t in result.trajectories}
    if prep.followable:
        assert followed <= {c.index for c in prep.followable}
    off = prepare(scene, PlanParameters(taut_check=False), rng=0)
    assert off.ruled_out == () and len(off.candidates) == len(prep.candidates)


# -- follow by hand = the loop ------------------------------------------------------
@pytest.mark.parametrize("name", REACHED)
def test_stepping_by_hand_gives_what_plan_gives(name, scenes):
    scene = scenes[name]
    gen = np.random.default_rng(11)
    prep = prepare(scene, rng=gen)
    checker = CollisionChecker.from_scene(scene)
    filters = make_filters(scene, checker, prep.parameters)
    c = prep.followable[0]
    traj = follow(scene.chain, c.targets, scene.initial, scene.goal, filters, checker,
                  prep.parameters, gen, index=c.index)
    result = pfik.plan(scene, rng=11)
    first = result.trajectories[0]
    assert np.array_equal(traj.configurations, first.configurations)
    assert traj.marked == first.marked


def test_make_filters_builds_one_filter_per_clearance_level_then_the_exact_one(scenes):
    scene = scenes["gap"]
    checker = CollisionChecker.from_scene(scene)
    params = PlanParameters().resolve(scene.chain)
    filters = make_filters(scene, checker, params)
    assert [f.clearance for f in filters] == pytest.approx([0.24, 0.096, 0.0288, 0.0])
    assert filters[-1].filter.checker is checker
    assert len(make_filters(scene, checker, replace(params, clearance=0.0))) == 1
    # The presets of pfik.ik.presets: the paper's random walk alone, or pfik's guided mix.
    from pfik.ik.proposals import Guided, RandomWalk, SelfMotion

    paper = make_filters(scene, checker, replace(params, method="paper"))
    for f in paper:
        spec = f.filter.spec
        assert spec.proposals == ((1.0, RandomWalk(params.sigma, adaptive=False)),)
        assert (spec.ess_threshold, spec.patience, spec.start_scale) == (0.5, None, np.inf)
    (frac, move), _ = filters[0].filter.spec.proposals
    # (with a checker, the guided move is wrapped by the self-motion sampler, for far clouds)
    assert isinstance(move, SelfMotion) and isinstance(move.otherwise, Guided)
    assert frac == 0.75 and filters[0].filter.n_particles == 25


def test_the_paper_method_plans_free_motions(scenes):
    from independent_checker import IndependentChecker

    scene = scenes["gap"]
    result = pfik.plan(scene, rng=0, method="paper")
    assert result.parameters.method == "paper"
    assert IndependentChecker(scene).check_path(result.configurations, step=0.002) == []
    assert result.reached == (result.final_distance <= result.parameters.epsilon)


# -- the record ---------------------------------------------------------------------
def test_the_record_holds_each_filter_run_and_does_not_change_the_plan(scenes):
    scene = scenes["cluttered"]
    plain = pfik.plan(scene, rng=1)
    recorded = pfik.plan(scene, rng=1, record=True)
    assert plain.record is None
    assert np.array_equal(plain.configurations, recorded.configurations)
    records = recorded.record
    assert records and {r.trajectory for r in records} == set(range(len(recorded.trajectories)))
    n, m = recorded.parameters.particles, scene.chain.n_links
    for r in records:
        # A run stage 0 answered (the first stage, from the straight R_0) built no
        # cloud: its record holds the one pose, of weight 1.
        direct = r.particles.shape == (1, m)
        assert direct or (r.particles.shape == (n, m) and r.weights.shape == (n,))
        if direct:
            assert r.target_index == 0 and r.weights.tolist() == [1.0]
            assert np.array_equal(r.particles[0], r.configuration)
        assert r.weights.sum() == pytest.approx(1.0)
        traj = recorded.trajectories[r.trajectory]
        assert (r.index, r.attempt) == (traj.index, traj.attempt)
        assert np.array_equal(r.target, traj.targets[r.target_index])
    for i, traj in enumerate(recorded.trajectories):
        stages = recorded.stages_of(i)
        # Every stage worked on has at least one run, and its first solve
        # starts from the pose the previous stage ended at.
        assert {r.target_index for r in stages} == set(np.flatnonzero(np.isfinite(traj.stage_errors)))
        assert np.array_equal(stages[0].start, scene.initial)
        # A pose added by a stage is the pose of the run it took (same branch).
        for k in set(traj.aims[1:]):
            taken = [r for r in stages if r.target_index == k and r.taken]
            assert taken
            wrapped = pfik.wrap_angles(traj.configurations[traj.aims == k] - taken[-1].configuration)
            assert np.min(np.abs(wrapped).max(axis=1)) < 1.0  # near it (repairs keep a part)
    with pytest.raises(ValueError, match=r"^record: this plan was not recorded"):
        plain.stages_of(0)


def test_a_stage_ends_with_the_run_it_took_when_that_run_succeeded(scenes):
    result = pfik.plan(scenes["gap"], rng=2, record=True)
    groups: dict[tuple[int, int, int], list] = {}
    for r in result.record:
        groups.setdefault((r.trajectory, r.target_index, r.repair), []).append(r)
    for runs in groups.values():
        taken = [r for r in runs if r.taken]
        assert len(taken) <= 1
        if taken and taken[0].success:
            assert taken[0] is runs[-1]  # the most cautious filter that got there
        if taken:  # otherwise the closest acceptable pose
            step = result.parameters.max_step  # gap's arm has no joint limits
            ok = [r for r in runs if np.all(np.isfinite(r.configuration))
                  and np.abs(pfik.wrap_angles(r.configuration - r.start)).max() <= step]
            assert taken[0].error == min(r.error for r in ok) or taken[0].success


# -- timings -------------------------------------------------------------------------
def test_the_later_stages_are_stages_and_old_files_read_them_as_untimed():
    from pfik.experiments.store import LATER_COLUMNS

    assert set(pfik.planning.LATER_STAGES) < set(STAGES)
    assert all(np.isnan(LATER_COLUMNS[f"time_{s}"]) for s in pfik.planning.LATER_STAGES)


@pytest.mark.parametrize("name", (*REACHED, "blocked_arm"))
def test_stage_timings_add_up_to_the_total(name, scenes):
    result = pfik.plan(scenes[name], rng=0)
    assert tuple(result.timings) == STAGES
    parts = sum(v for k, v in result.timings.items() if k != "total")
    assert parts == pytest.approx(result.timings["total"], rel=0.05)
    assert result.timings["checker"] > 0 and result.timings["ik"] > 0


def test_repairs_are_timed_apart(scenes):
    # Big stages against a thick arm: motions get blocked and repaired.
    result = pfik.plan(scenes["cluttered"], rng=0, clearance=0.0, spacing=0.3)
    assert sum(t.repairs for t in result.trajectories) > 0
    assert result.timings["repair"] > 0
    parts = sum(v for k, v in result.timings.items() if k != "total")
    assert parts == pytest.approx(result.timings["total"], rel=0.05)


# -- the schema and its front ends -----------------------------------------------------
def test_the_schema_is_the_dataclass():
    assert tuple(SCHEMA) == PlanParameters.names()
    defaults = PlanParameters()
    for name, spec in SCHEMA.items():
        assert getattr(defaults, name) == spec.default
        assert spec.help and spec.kind in (int, float, bool, str)
        assert spec.check(spec.default) == spec.default
        if spec.typical is not None:  # the range offered is valid
            low, high = spec.typical
            assert spec.check(spec.kind(low)) == spec.kind(low)
            assert spec.check(spec.kind(high)) == spec.kind(high)
    assert SCHEMA["method"].choices == METHODS


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from([n for n, s in SCHEMA.items() if s.kind in (int, float)]),
       value=st.one_of(st.integers(-5, 5), st.floats(-2, 2), st.just(float("nan")), st.none()))
def test_a_value_is_valid_exactly_when_its_spec_says(name, value):
    spec = SCHEMA[name]
    try:
        PlanParameters(**{name: value})
        ok = True
    except PlanError as err:
        ok = False
        assert err.field == name and str(err) == f"{name}: expected {spec.expected()}, got {value!r}"
    if value is None:
        assert ok == spec.optional
    elif spec.kind is int and isinstance(value, float):
        assert not ok
    else:
        v = float(value)
        inside = np.isfinite(v) and v >= spec.low and not (spec.low_open and v == spec.low)
        assert ok == bool(inside)


def _flags(command: str) -> dict[str, argparse.Action]:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return {a.dest: a for a in sub.choices[command]._actions}


@pytest.mark.parametrize("command", ["plan", "gui"])
def test_cli_flags_are_generated_from_the_schema(command):
    flags = _flags(command)
    for name, spec in SCHEMA.items():
        action = flags[name]
        assert "--" + name.replace("_", "-") in action.option_strings
        assert action.default == spec.default and spec.help in action.help
        if spec.choices:
            assert tuple(action.choices) == spec.choices
    args = build_parser().parse_args([command, "gap"])
    from pfik.cli import _parameters

    assert _parameters(args) == PlanParameters()


def test_cli_parameters_reach_the_schema():
    from pfik.cli import _parameters

    args = build_parser().parse_args(["plan", "gap", "--method", "paper", "--no-taut-check",
                                      "--trajectories", "3", "--spacing", "0.2"])
    assert _parameters(args) == PlanParameters(method="paper", taut_check=False,
                                               max_trajectories=3, spacing=0.2)


def test_sweep_parameters_are_the_sweepable_fields_with_their_defaults():
    assert list(PARAMETERS) == [n for n, s in SCHEMA.items() if s.sweepable]
    assert all(PARAMETERS[n] is SCHEMA[n].kind for n in PARAMETERS)
    assert OPTIONAL == {n for n in PARAMETERS if SCHEMA[n].relative is not None}
    # The study of section 7 holds tolerance and epsilon at 1e-3 scene units on every
    # scene (what reach / 2400 gives the bundled three-link arm); the rest are the defaults.
    assert BASELINE == {n: SCHEMA[n].default for n in PARAMETERS} | {"tolerance": 1e-3,
                                                                   "epsilon": 1e-3}
    assert PlanParameters.defaults(pfik.Chain([1.0, 0.8, 0.6]))["tolerance"] == 1e-3
    assert setting(method="paper")["method"] == "paper"


def test_every_front_end_resolves_the_same_defaults(scenes):
    from pfik.viz.explorer.model import ExplorerModel

    scene = scenes["corridor"]
    expected = PlanParameters.defaults(scene.chain)
    assert expected["spacing"] == pytest.approx(scene.chain.reach / 24)
    assert pfik.plan(scene, rng=0).parameters.as_dict() == expected
    assert prepare(scene).parameters.as_dict() == expected
    assert ExplorerModel(scene, rng=0).parameters.as_dict() == expected
    from pfik.cli import _parameters

    for command in ("plan", "gui"):
        args = build_parser().parse_args([command, "corridor"])
        assert _parameters(args).resolve(scene.chain).as_dict() == expected
