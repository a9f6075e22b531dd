"""pfik.collision.clearance and the batch kernels: the fast paths give the plain answers bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import pfik.passages
from pfik import Chain, load_scene
from pfik.collision import CollisionChecker
from pfik.collision.batch import PairSet, candidates, out_of_bounds, self_hits
from pfik.collision.clearance import ClearanceChecker
from pfik.scene import Scene


def thick_checker(scene: Scene, clearance: float) -> CollisionChecker:
    """The thick-link checker the class docstring describes, built from its definition."""
    chain = scene.chain
    lengths = np.array(chain.lengths, dtype=float)
    lengths[-1] -= min(clearance, 0.5 * lengths[-1])
    thick = Chain(lengths, base=chain.base, limits=chain.limits,
                  thickness=chain.thickness + 2 * clearance)
    return CollisionChecker(thick, scene.obstacles, scene.bounds)


def two_passes(thick: CollisionChecker, exact: CollisionChecker, q: np.ndarray) -> np.ndarray:
    """The definition: the thick links touch something, or else the real ones do."""
    hit = np.array(thick.in_collision(q), dtype=bool)
    rest = ~hit
    if rest.any():
        hit[rest] = exact.in_collision(q[rest])
    return hit


def on_boundary(in_collision, n: int, rng: np.random.Generator, k: int) -> np.ndarray:
    """Configurations bisected to within ~1e-13 rad of the boundary of ``in_collision``, both sides."""
    a, b = rng.uniform(-np.pi, np.pi, (2, 12 * k, n))
    ha, hb = in_collision(a), in_collision(b)
    sel = np.flatnonzero(ha != hb)[:k]
    free = np.where(ha[sel, None], b[sel], a[sel])
    hit = np.where(ha[sel, None], a[sel], b[sel])
    for _ in range(45):
        mid = 0.5 * (free + hit)
        hm = in_collision(mid)[:, None]
        free, hit = np.where(hm, free, mid), np.where(hm, mid, hit)
    return np.concatenate((free, hit, free + 1e-9 * (hit - free)))


def poses_to_check(scene, checkers, rng):
    n = scene.chain.n_links
    parts = [rng.uniform(-np.pi, np.pi, (600, n)), scene.initial + rng.normal(0, 0.2, (300, n))]
    parts += [on_boundary(c.in_collision, n, rng, 60) for c in checkers]
    return np.concatenate(parts)


SCENES = ["gap", "cluttered", "corridor", "reach_shelf", "blocked_arm"]


@pytest.mark.parametrize("name", [*SCENES, "horn"])
@pytest.mark.parametrize("fraction", [0.08, 0.0096, 0.3])
def test_clearance_checker_is_the_two_passes_bit_for_bit(name, fraction):
    scene = pfik.passages.horn(6) if name == "horn" else load_scene(name)
    exact = CollisionChecker.from_scene(scene)
    c = fraction * scene.chain.reach
    thick = thick_checker(scene, c)
    checker = ClearanceChecker(scene, c, exact)
    rng = np.random.default_rng(7)
    q = poses_to_check(scene, [exact, thick], rng)
    want = two_passes(thick, exact, q)
    assert np.array_equal(checker.in_collision(q), want)
    # Small batches, as the particle filter asks (the broad phase depends on the batch).
    i = 0
    while i < len(q):
        k = int(rng.integers(1, 31))
        assert np.array_equal(checker.in_collision(q[i:i + k]), two_passes(thick, exact, q[i:i + k]))
        i += k


@pytest.mark.parametrize("exact", [
    lambda s: CollisionChecker.from_scene(s, self_collision=False),  # one pass, no self pairs
    lambda s: CollisionChecker.from_scene(s, tolerance=1e-6),  # another band: two passes
    lambda s: CollisionChecker(s.chain, s.obstacles),  # no B: another frame, two passes
])
def test_clearance_checker_with_other_exact_checkers(exact):
    scene = load_scene("cluttered")
    ex = exact(scene)
    c = 0.03 * scene.chain.reach
    checker = ClearanceChecker(scene, c, ex)
    thick = thick_checker(scene, c)
    rng = np.random.default_rng(3)
    q = poses_to_check(scene, [ex, thick], rng)
    assert np.array_equal(checker.in_collision(q), two_passes(thick, ex, q))


def test_clearance_checker_shapes_and_errors():
    scene = load_scene("gap")
    checker = ClearanceChecker(scene, 0.1)
    assert checker.in_collision(scene.initial).shape == ()
    assert checker.in_collision(np.zeros((2, 5, 3))).shape == (2, 5)
    assert checker.in_collision(np.zeros((0, 3))).shape == (0,)
    with pytest.raises(ValueError, match=r"^theta: expected joint angles \(radians\) of shape \(N, 3\)"):
        checker.in_collision([0.0, 1.0])
    with pytest.raises(ValueError, match="got non-finite values"):
        checker.in_collision([0.0, np.nan, 0.0])


# -- the batch kernels against their plain formulas ---------------------------------


def plain_self_hits(m, q):
    """Separating axes on every non-adjacent pair, one term at a time (the formula of the docs)."""
    centre, heading = q.centre[:, m.pairs], np.conj(q.heading[:, m.pairs])
    gap = centre[..., 1] - centre[..., 0]
    near = np.abs(gap) <= m.pair_reach
    local = gap[..., None] * heading
    turn = heading[..., 0] * np.conj(heading[..., 1])
    cosd, sind = np.abs(turn.real)[..., None], np.abs(turn.imag)[..., None]
    hl_self = m.hl[m.pairs]
    hl_other = hl_self[:, ::-1]
    along = hl_self + hl_other * cosd + m.hw * sind
    across = m.hw + hl_other * sind + m.hw * cosd
    apart = (np.abs(local.real) > along) | (np.abs(local.imag) > across)
    return near & ~apart.any(axis=-1)


def plain_boxes(m, q):
    x, y, ex, ey = q.x, q.y, q.ex, q.ey
    lo, hi = m.piece_lo, m.piece_hi
    overlap = ((x + ex)[..., None] >= lo[0]) & ((x - ex)[..., None] <= hi[0])
    overlap &= ((y + ey)[..., None] >= lo[1]) & ((y - ey)[..., None] <= hi[1])
    b = m.bounds
    out = (x - ex < b[0]) | (y - ey < b[1]) | (x + ex > b[2]) | (y + ey > b[3])
    return overlap, out


@pytest.mark.parametrize("name", ["cluttered", "reach_shelf", "corridor"])
@pytest.mark.parametrize("thickness", [0.0, 0.05])
def test_batch_kernels_match_the_plain_formulas(name, thickness):
    scene = load_scene(name)
    chain = Chain(scene.chain.lengths, base=scene.chain.base, thickness=thickness)
    checker = CollisionChecker(chain, scene.obstacles, scene.bounds)
    m = checker.link_model
    rng = np.random.default_rng(11)
    q = m.poses(rng.uniform(-np.pi, np.pi, (500, chain.n_links)))
    assert np.array_equal(self_hits(m, q), plain_self_hits(m, q))
    some = np.arange(0, len(m.pairs), 2)
    assert np.array_equal(self_hits(m, q, PairSet.of(m, some)), plain_self_hits(m, q)[:, some])
    overlap, out = plain_boxes(m, q)
    assert np.array_equal(out_of_bounds(m, q), out)
    tested = 0
    for k in range(len(q)):  # one configuration at a time: the broad phase's boxes alone
        one = type(q)(*(a[k:k + 1] for a in q))
        got = np.stack(candidates(m, one, None))
        if np.count_nonzero(overlap[k]) <= 32:  # no projection test: the boxes' answer
            assert np.array_equal(got, np.stack(np.nonzero(overlap[k:k + 1])))
            tested += 1
        else:  # the projection test only drops pairs
            assert overlap[k][got[1], got[2]].all()
    assert tested > 0


def test_a_checker_shares_the_obstacle_geometry_only_where_it_may():
    scene = load_scene("cluttered")
    exact = CollisionChecker.from_scene(scene)
    other = Chain([0.9, 0.7, 0.5], thickness=0.05)
    shared = CollisionChecker(other, scene.obstacles, scene.bounds, share=exact)
    alone = CollisionChecker(other, scene.obstacles, scene.bounds)
    # Same obstacles and bounds, so the same working frame: the pieces and prisms are reused ...
    assert shared.link_model.geometry is exact.link_model.geometry
    assert alone.link_model.geometry is not exact.link_model.geometry
    q = other.sample(400, rng=2)
    assert np.array_equal(shared.in_collision(q), alone.in_collision(q))
    assert shared.in_collision(q).any() and not shared.in_collision(q).all()
    # ... but not for other obstacles, other bounds, or (no B) a frame set by another reach.
    fewer = CollisionChecker(other, scene.obstacles[1:], scene.bounds, share=exact)
    wider = CollisionChecker(other, scene.obstacles, np.asarray(scene.bounds) * 2, share=exact)
    free = CollisionChecker(scene.chain, scene.obstacles)
    longer = CollisionChecker(Chain([3.0, 3.0]), scene.obstacles, share=free)
    for c in (fewer, wider, longer):
        assert c.link_model.geometry is not exact.link_model.geometry
        assert c.link_model.geometry is not free.link_model.geometry
