"""The rehearsal that orders the candidate paths: the paths the arm can follow first (issue 18)."""

from __future__ import annotations

import numpy as np
import pytest

import pfik
from pfik import passages
from pfik.collision import CollisionChecker
from pfik.ik import ParticleFilterIK
from pfik.ik.cloud import project
from pfik.ik.proposals import view_of
from pfik.ik.proposals.dls import dls_steps
from pfik.planning import prepare, rehearsal
from pfik.planning.rehearsal import (
    CHECK_CHUNK,
    DAMPING,
    RehearsedOrder,
    _Arm,
    _least_squares_step,
    rehearse,
    rehearsed_order,
)


@pytest.fixture(scope="module")
def hairpin():
    scene = passages.hairpin(6)
    prep = prepare(scene, rng=0)
    return scene, prep, CollisionChecker.from_scene(scene), ParticleFilterIK(scene.chain).spec


def test_the_hairpin_has_two_followable_paths_of_which_the_shortest_jams(hairpin):
    scene, prep, checker, spec = hairpin
    under, over = prep.followable
    assert (under.index, over.index) == (0, 1)
    # The shortest path passes under the bar: the rehearsal's arm, curled over it, meets it.
    stop = rehearse(spec, scene.initial, under.targets, checker)
    assert 0 < stop < len(under.targets)
    assert rehearse(spec, scene.initial, over.targets, checker) == len(over.targets)


def test_the_rehearsal_draws_nothing_and_repeats_itself(hairpin):
    scene, prep, checker, spec = hairpin
    state = np.random.get_state()[1].copy()  # noqa: NPY002 - checking it is left alone
    runs = {rehearse(spec, scene.initial, prep.followable[0].targets, checker) for _ in range(3)}
    assert len(runs) == 1
    assert np.array_equal(np.random.get_state()[1], state)  # noqa: NPY002


def test_the_order_puts_free_rehearsals_first_and_keeps_each_group_in_order(hairpin):
    scene, prep, checker, spec = hairpin
    for given in (prep.followable, prep.followable[::-1]):
        order = rehearsed_order(given, spec, scene.initial, checker)
        assert [c.index for c in order] == [1, 0]  # the free one first, whatever came first
    assert rehearsed_order(prep.followable[:1], spec, scene.initial, checker) == prep.followable[:1]
    assert rehearsed_order((), spec, scene.initial, checker) == ()


class _Asked:
    """A checker that keeps every batch of poses it is asked about."""

    def __init__(self, checker):
        self.checker, self.batches = checker, []

    def in_collision(self, q):
        self.batches.append(np.array(q))
        return self.checker.in_collision(q)


@pytest.fixture
def count_rehearsals(monkeypatch):
    """How many rehearsals have run (RehearsedOrder calls the module's rehearse)."""
    calls = []

    def counted(*args):
        calls.append(args)
        return rehearse(*args)

    monkeypatch.setattr(rehearsal, "rehearse", counted)
    return calls


def test_the_lazy_order_rehearses_only_as_far_as_it_is_read(hairpin, count_rehearsals):
    scene, prep, checker, spec = hairpin
    under, over = prep.followable
    # Free first: its place is known after one rehearsal, and nothing else is rehearsed.
    timings = {}
    order = RehearsedOrder((over, under), spec, scene.initial, checker, timings)
    assert next(iter(order)) is over
    assert len(count_rehearsals) == 1 and timings["rehearsal"] > 0
    # Read on, it is rehearsed_order's order; read again, nothing is rehearsed again.
    assert list(order) == [over, under] and len(count_rehearsals) == 2
    assert list(order) == [over, under] and len(count_rehearsals) == 2
    # Colliding first: the free one comes first all the same, the colliding one after it.
    count_rehearsals.clear()
    order = RehearsedOrder((under, over), spec, scene.initial, checker)
    assert next(iter(order)) is over and len(count_rehearsals) == 2
    assert tuple(order) == rehearsed_order((under, over), spec, scene.initial, checker)
    # One candidate (or none) is never rehearsed.
    count_rehearsals.clear()
    assert list(RehearsedOrder((under,), spec, scene.initial, checker)) == [under]
    assert list(RehearsedOrder((), spec, scene.initial, checker)) == []
    assert count_rehearsals == []


def test_a_rehearsal_checks_its_poses_in_order_a_chunk_at_a_time_up_to_the_first_collision(hairpin):
    scene, prep, checker, spec = hairpin
    under, over = prep.followable
    for path in (under, over):
        asked = _Asked(checker)
        stop = rehearse(spec, scene.initial, path.targets, asked)
        m = len(path.targets)
        sizes = [len(b) for b in asked.batches]
        # Full chunks, then what is left; no chunk after the one that collides.
        assert all(k == CHECK_CHUNK for k in sizes[:-1]) and 0 < sizes[-1] <= CHECK_CHUNK
        assert sum(sizes) == (m if stop == m else min(m, (stop // CHECK_CHUNK + 1) * CHECK_CHUNK))
        # The answer is the one batch of every pose asked would give.
        poses = np.concatenate(asked.batches)
        hit = checker.in_collision(poses)
        assert stop == (int(hit.argmax()) if hit.any() else m)
        # The poses are the rehearsal's: each within a tiny distance of its target.
        ee = scene.chain.end_effector(poses)
        assert np.all(np.hypot(*(ee - path.targets[:len(poses)]).T) < 0.01 * spec.reach)


def test_the_pose_of_a_free_rehearsal_is_free_and_reaches_every_target():
    scene = pfik.load_scene("gap")
    targets = prepare(scene, rng=0).followable[0].targets
    spec = ParticleFilterIK(scene.chain).spec
    checker = CollisionChecker.from_scene(scene)
    assert rehearse(spec, scene.initial, targets, checker) == len(targets)
    # A checker that finds every pose in collision stops the rehearsal at once.
    class Everywhere:
        def in_collision(self, q):
            return np.ones(len(q), dtype=bool)
    assert rehearse(spec, scene.initial, targets, Everywhere()) == 0


def test_plan_follows_the_rehearsed_order_with_pfik_and_the_paper_order_with_the_paper(hairpin):
    scene = hairpin[0]
    mine = pfik.plan(scene, rng=3, attempts=1)
    assert mine.trajectories[0].index == 1 and mine.reached
    assert mine.timings["rehearsal"] > 0
    paper = pfik.plan(scene, rng=3, attempts=1, method="paper", iterations=20)
    assert paper.trajectories[0].index == 0
    assert paper.timings["rehearsal"] == 0.0


def test_one_followable_path_is_not_rehearsed():
    result = pfik.plan(pfik.load_scene("gap"), rng=0)
    assert result.timings["rehearsal"] == 0.0


def test_the_rehearsal_step_is_the_filters_damped_least_squares_step():
    # The rehearsal takes dls_steps' step (no swing) in Python scalars, for
    # speed, then wraps and clips as project does: the same pose.
    free = pfik.Chain([1.0, 0.8, 0.6, 0.4])
    limited = pfik.Chain([1.0, 0.8, 0.6, 0.4], limits=[(-3.0, 3.0), (-1.0, 1.0), (-2.0, 0.5), (0.0, 2.0)])
    rng = np.random.default_rng(7)
    for arm in (free, limited):
        spec = ParticleFilterIK(arm).spec
        for theta, aim in zip(arm.sample(50, rng=rng), rng.uniform(-1.5, 1.5, (50, 2)), strict=True):
            q = theta[None]
            view = view_of(q, arm.kinematics(q), spec.base, complex(*aim), spec.reach)
            theirs, _ = dls_steps(view, np.arange(1), np.zeros(1), (DAMPING, DAMPING), False)
            mine = np.array(_least_squares_step(theta.tolist(), complex(*aim), _Arm.of(spec)))
            ref = project(q + theirs, spec)[0]
            turn = np.angle(np.exp(1j * (mine - ref)))  # (a wrap may land either side of -pi)
            assert np.allclose(turn, 0.0, atol=1e-9)
            if arm.limits is not None:
                assert np.all((mine >= arm.limits[:, 0]) & (mine <= arm.limits[:, 1]))
