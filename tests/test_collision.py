"""pfik.collision: the fcl checker, its Minkowski-sum cross-check and swept motions."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
import shapely
from hypothesis import event, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Polygon, box

from pfik import Chain, load_scene
from pfik.collision import CollisionChecker, Contact, convex_pieces, minkowski, segment_distance
from pfik.collision._geometry import is_convex
from pfik.collision.swept import advance
from pfik.scene import link_geometries

L_SHAPE = [(0, 0), (4, 0), (4, 1), (1, 1), (1, 4), (0, 4)]
BOUNDS = (-5.0, -5.0, 5.0, 5.0)


def exact_distance(chain, theta, obstacle):
    """Distance from each link to a polygon (shapely), scene units."""
    return np.array([g.distance(Polygon(obstacle)) for g in link_geometries(chain, theta)])


# -- convex pieces -----------------------------------------------------------------


@st.composite
def star_polygons(draw, max_vertices=10):
    """Random simple polygons: vertices at sorted angles around a centre (star-shaped)."""
    k = draw(st.integers(3, max_vertices))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    angles = np.sort(rng.uniform(0, 2 * np.pi, k))
    radii = rng.uniform(0.2, 1.0, k) * draw(st.floats(0.2, 2.0))
    centre = rng.uniform(-3, 3, 2)
    pts = centre + np.column_stack((radii * np.cos(angles), radii * np.sin(angles)))
    poly = Polygon(pts)
    if not poly.is_valid or poly.area < 1e-3:
        pts = centre + 0.5 * np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, -0.2]])
    return pts


def test_convex_pieces_of_l_shape():
    pieces = convex_pieces(L_SHAPE)
    assert len(pieces) == 2
    assert all(is_convex(p) for p in pieces)
    union = shapely.union_all([Polygon(p) for p in pieces])
    assert union.symmetric_difference(Polygon(L_SHAPE)).area < 1e-12
    # A convex input stays in one piece, whatever its orientation.
    assert len(convex_pieces([(0, 0), (0, 1), (1, 1), (1, 0)])) == 1


@given(star_polygons())
def test_convex_pieces_cover_the_polygon_exactly(poly):
    pieces = convex_pieces(poly)
    target = Polygon(poly)
    assert all(is_convex(p) for p in pieces)
    assert sum(Polygon(p).area for p in pieces) == pytest.approx(target.area, rel=1e-9)
    union = shapely.union_all([Polygon(p) for p in pieces])
    assert union.symmetric_difference(target).area <= 1e-9 * target.area
    assert len(pieces) <= len(poly) - 2  # never more pieces than triangles


@given(star_polygons())
def test_prisms_match_trimesh_extrusion(poly):
    import trimesh

    from pfik.collision._geometry import prism_mesh

    for piece in convex_pieces(poly):
        vertices, faces = prism_mesh(piece, height=2.0)
        mesh = trimesh.Trimesh(vertices, faces, process=False)
        assert mesh.is_watertight and mesh.is_winding_consistent
        assert mesh.volume == pytest.approx(2.0 * Polygon(piece).area, rel=1e-9)  # outward faces
        fan = np.column_stack(
            (np.zeros(len(piece) - 2, int), np.arange(1, len(piece) - 1), np.arange(2, len(piece)))
        )
        ref = trimesh.creation.extrude_triangulation(piece, fan, 2.0)
        ref.apply_translation((0, 0, -1.0))
        assert np.allclose(np.unique(ref.vertices.round(12), axis=0),
                           np.unique(vertices.round(12), axis=0))
        assert mesh.volume == pytest.approx(ref.volume, rel=1e-9)


# -- known cases -------------------------------------------------------------------


def test_link_wholly_inside_a_non_convex_obstacle_collides():
    # A short link inside the corner of the L (it spans both convex pieces)
    # and one inside one arm only: no surface crossing in either case.
    for base, angle in [((0.3, 0.3), 0.3), ((2.0, 0.5), 0.0), ((0.5, 2.5), np.pi / 2)]:
        chain = Chain([0.4], base=base)
        checker = CollisionChecker(chain, [L_SHAPE])
        assert checker.in_collision([angle])
        assert checker.contacts([angle]).first() == Contact(0, "obstacle", 0)
        assert minkowski.in_collision(chain, [L_SHAPE], [angle])


def test_link_in_the_notch_of_a_non_convex_obstacle_is_free():
    chain = Chain([1.0], base=(1.5, 1.5))
    checker = CollisionChecker(chain, [L_SHAPE])
    assert not checker.in_collision([np.pi / 4])
    assert not minkowski.in_collision(chain, [L_SHAPE], [np.pi / 4])
    # Pointing down-left it reaches the inner corner (1, 1) exactly: contact.
    assert checker.in_collision([-3 * np.pi / 4 + 0.0])  # length 1 > distance 0.707
    chain_touch = Chain([np.hypot(0.5, 0.5)], base=(1.5, 1.5))
    assert CollisionChecker(chain_touch, [L_SHAPE]).in_collision([-3 * np.pi / 4])


@pytest.mark.parametrize("thickness", [0.0, 0.1])
def test_link_touching_a_vertex_collides(thickness):
    # A triangle whose apex is exactly at the end of the link (end face centre).
    tri = [(2.0, 0.0), (3.0, -1.0), (3.0, 1.0)]
    chain = Chain([1.0, 1.0], thickness=thickness)
    checker = CollisionChecker(chain, [tri], bounds=BOUNDS)
    assert checker.in_collision([0.0, 0.0])
    assert checker.contacts([0.0, 0.0]).contacts() == [Contact(1, "obstacle", 0)]
    size = checker.size
    assert checker.contact_distance == pytest.approx(1e-9 * size)
    # Pulled back by a millionth of the scene: free. Inside the band: contact.
    gap = 1e-6 * size
    shorter = Chain([1.0, 1.0 - gap], thickness=thickness)
    assert not CollisionChecker(shorter, [tri], bounds=BOUNDS).in_collision([0.0, 0.0])
    within = Chain([1.0, 1.0 - 0.5e-9 * size], thickness=thickness)
    assert CollisionChecker(within, [tri], bounds=BOUNDS).in_collision([0.0, 0.0])


def test_thick_link_touching_an_edge_side_on_collides():
    # A link of thickness 0.2 lying along y = 0 touches the plate y >= 0.1.
    plate = [(-1.0, 0.1), (3.0, 0.1), (3.0, 1.0), (-1.0, 1.0)]
    chain = Chain([2.0], thickness=0.2)
    assert CollisionChecker(chain, [plate]).in_collision([0.0])
    thinner = Chain([2.0], thickness=0.2 - 1e-6)
    assert not CollisionChecker(thinner, [plate]).in_collision([0.0])


@pytest.mark.parametrize("thickness", [0.0, 0.05])
def test_link_crossing_a_thin_sliver_collides(thickness):
    # A sliver 1e-7 wide (a millionth of a millimetre on a metre arm) across the link.
    sliver = [(1.2, -0.5), (1.2 + 1e-7, -0.5), (1.2 + 1e-7, 0.5), (1.2, 0.5)]
    chain = Chain([1.0, 1.0], thickness=thickness)
    checker = CollisionChecker(chain, [sliver], bounds=BOUNDS)
    report = checker.contacts([0.0, 0.0])
    assert report.colliding
    assert report.contacts() == [Contact(1, "obstacle", 0)]
    # A sliver of a thin triangle: needle-like, pointing across the link.
    needle = [(1.5, -1.0), (1.5 + 1e-7, -1.0), (1.5, 0.0)]
    assert CollisionChecker(chain, [needle]).in_collision([0.0, 0.0])
    # ... and just missing it.
    short = [(1.5, -1.0), (1.5 + 1e-7, -1.0), (1.5, -1e-6 - thickness / 2)]
    assert not CollisionChecker(chain, [short]).in_collision([0.0, 0.0])


def test_all_links_free_and_last_link_hitting():
    scene = load_scene("cluttered")
    checker = CollisionChecker.from_scene(scene)
    free = checker.contacts(scene.initial)
    assert not free.colliding
    assert free.contacts() == [] and free.first() is None
    assert not free.obstacle.any() and not free.bounds.any() and not free.self.any()
    # Only the last link reaches the triangle obstacle (index 0).
    chain = Chain([1.0, 0.5, 0.5])
    tri = [(1.5, 0.6), (2.5, 0.6), (2.0, -0.2)]
    checker = CollisionChecker(chain, [tri], bounds=BOUNDS)
    theta = [0.0, 0.0, 0.6]
    report = checker.contacts(theta)
    assert report.obstacle.tolist() == [[False], [False], [True]]
    assert report.first() == Contact(2, "obstacle", 0)
    assert str(report.first()) == "link 2 touches obstacle 0"
    truth = exact_distance(chain, theta, tri)
    assert truth[0] > 0 and truth[1] > 0 and truth[2] == 0


def test_report_names_each_obstacle_and_overlaps_are_allowed():
    a = [(1.0, -0.5), (2.0, -0.5), (2.0, 0.5), (1.0, 0.5)]
    b = [(1.5, -0.5), (2.5, -0.5), (2.5, 0.5), (1.5, 0.5)]  # overlaps a
    chain = Chain([3.0])
    report = CollisionChecker(chain, [a, b]).contacts([0.0])
    assert report.obstacle.tolist() == [[True, True]]
    assert [str(c) for c in report.contacts()] == [
        "link 0 touches obstacle 0",
        "link 0 touches obstacle 1",
    ]


def test_environment_bound():
    chain = Chain([2.0, 2.0])
    checker = CollisionChecker(chain, [], bounds=(-4.0, -1.0, 4.0, 4.0))
    assert not checker.in_collision([0.0, 0.0])  # reaches x = 4 exactly: on the border
    assert checker.in_collision([-np.pi / 2, 0.0])  # y = -2 < -1
    report = checker.contacts([-np.pi / 2, 0.0])
    assert report.bounds.tolist() == [True, True]
    assert report.first() == Contact(0, "bounds")
    assert str(report.first()) == "link 0 leaves the environment bounds"
    # Thickness counts: a thick arm along the bottom border pokes out below it.
    thick = CollisionChecker(Chain([2.0], base=(0, -1), thickness=0.2), [], bounds=(-4, -1, 4, 4))
    assert thick.in_collision([0.0])
    assert not thick.in_collision([np.pi / 2])
    assert not CollisionChecker(chain, []).in_collision([-np.pi / 2, 0.0])  # no B


def test_self_collision_between_non_adjacent_links():
    chain = Chain([1.0, 1.0, 1.0, 1.0])
    # Folded into a closed square: link 3 ends on the base, touching link 0.
    square = [0.0, np.pi / 2, np.pi / 2, np.pi / 2]
    crossing = [0.0, 2.5, 2.5, 0.0]
    on = CollisionChecker(chain, [])
    off = CollisionChecker(chain, [], self_collision=False)
    for theta in (square, crossing):
        assert on.in_collision(theta)
        assert not off.in_collision(theta)
    report = on.contacts(square)
    assert Contact(0, "self", 3) in report.contacts() and Contact(3, "self", 0) in report.contacts()
    assert report.self[0, 3] and report.self[3, 0] and not report.self[0, 1]
    assert not off.contacts(square).self.any()
    # Adjacent links are never tested: folding straight back is not a self-collision.
    assert not CollisionChecker(Chain([1.0, 1.0]), []).in_collision([0.0, np.pi])


@settings(max_examples=60)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(3, 6),
    thickness=st.sampled_from([0.0, 0.05, 0.3]),
)
def test_self_collision_agrees_with_shapely(seed, n, thickness):
    rng = np.random.default_rng(seed)
    chain = Chain(rng.uniform(0.3, 1.2, n), thickness=thickness)
    checker = CollisionChecker(chain, [])
    thetas = chain.sample(50, rng=rng)
    report = checker.contacts(thetas)
    band = 2 * checker.contact_distance
    for k, theta in enumerate(thetas):
        links = link_geometries(chain, theta)
        for i in range(n):
            for j in range(i + 2, n):
                d = links[i].distance(links[j])
                if d > band:
                    assert not report.self[k, i, j]
                elif d == 0:
                    assert report.self[k, i, j]
    assert np.array_equal(report.colliding, report.self.any(axis=(1, 2)))


# -- batches and input -----------------------------------------------------------------


def test_batches_equal_single_calls_and_keep_their_shape():
    scene = load_scene("cluttered")
    checker = CollisionChecker.from_scene(scene)
    thetas = scene.chain.sample((4, 6), rng=3)
    batch = checker.in_collision(thetas)
    assert batch.shape == (4, 6)
    single = np.array([[bool(checker.in_collision(t)) for t in row] for row in thetas])
    assert np.array_equal(batch, single)
    report = checker.contacts(thetas)
    assert np.array_equal(report.colliding, batch)
    assert report.obstacle.shape == (4, 6, 4, 4) and report.self.shape == (4, 6, 4, 4)
    assert np.array_equal(checker.is_free(thetas), ~batch)
    assert checker.clearance(thetas).shape == (4, 6)
    assert checker.clearance(thetas, per_link=True).shape == (4, 6, 4)
    assert checker.in_collision(thetas[0, 0]).shape == ()
    assert batch.any() and not batch.all()


def test_in_collision_agrees_with_scene_first_contact():
    scene = load_scene("cluttered")
    checker = CollisionChecker.from_scene(scene, self_collision=False)
    thetas = scene.chain.sample(300, rng=11)
    fast = checker.in_collision(thetas)
    slow = np.array([scene.first_contact(t) is not None for t in thetas])
    assert np.array_equal(fast, slow)


@pytest.mark.parametrize("name", ["corridor", "gap", "cluttered", "far_goal", "inner_hole",
                                  "walled_goal", "blocked_arm"])
def test_bundled_initial_configurations_are_free(name):
    scene = load_scene(name)
    checker = CollisionChecker.from_scene(scene)
    assert not checker.in_collision(scene.initial)
    assert checker.motion_is_free(scene.initial, scene.initial)


def test_bad_configurations_raise_naming_the_expected_shape():
    checker = CollisionChecker(Chain([1.0, 1.0, 1.0]), [L_SHAPE])
    with pytest.raises(ValueError, match=r"theta: expected joint angles \(radians\) of shape "
                                         r"\(N, 3\) or \(3,\), got shape \(4,\)"):
        checker.in_collision([0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"shape \(N, 3\) or \(3,\), got shape \(5, 2\)"):
        checker.contacts(np.zeros((5, 2)))
    with pytest.raises(ValueError, match=r"theta: expected finite joint angles \(radians\) of "
                                         r"shape \(N, 3\) or \(3,\), got non-finite values"):
        checker.in_collision([[0.0, np.nan, 0.0]])
    with pytest.raises(ValueError, match=r"shape \(N, 3\) or \(3,\), got shape \(\)"):
        checker.clearance(1.0)
    with pytest.raises(ValueError, match=r"theta_b: expected finite joint angles"):
        checker.motion_is_free([0.0, 0.0, 0.0], [0.0, np.inf, 0.0])
    with pytest.raises(ValueError, match=r"theta_a: expected one configuration of shape \(3,\), "
                                         r"got shape \(2, 3\)"):
        checker.motion_is_free(np.zeros((2, 3)), np.zeros(3))
    with pytest.raises(ValueError, match=r"configurations: expected a path of shape \(m, 3\)"):
        checker.path_is_free(np.zeros(3))
    with pytest.raises(ValueError, match=r"max_iterations: expected an integer >= 1, got 0"):
        checker.motion_is_free(np.zeros(3), np.ones(3), max_iterations=0)


def test_bad_construction_arguments():
    chain = Chain([1.0])
    with pytest.raises(ValueError, match=r"obstacles\[1\]: expected polygon vertices of shape "
                                         r"\(k, 2\) with k >= 3, got shape \(2, 2\)"):
        CollisionChecker(chain, [L_SHAPE, [(0, 0), (1, 1)]])
    with pytest.raises(ValueError, match=r"obstacles\[0\]: expected a simple polygon, got an "
                                         r"invalid one \(Self-intersection"):
        CollisionChecker(chain, [[(0, 0), (1, 1), (1, 0), (0, 1)]])
    with pytest.raises(ValueError, match=r"obstacles\[0\]: expected finite vertex coordinates"):
        CollisionChecker(chain, [[(0, 0), (1, np.nan), (1, 0)]])
    with pytest.raises(ValueError, match=r"bounds: expected finite \(xmin, ymin, xmax, ymax\) "
                                         r"with xmin < xmax and ymin < ymax \(scene units\), "
                                         r"got \[1.0, 0.0, 0.0, 1.0\]"):
        CollisionChecker(chain, [], bounds=(1, 0, 0, 1))
    with pytest.raises(ValueError, match=r"tolerance: expected a fraction of the scene size in "
                                         r"\[0, 1e-3\], got 0.1"):
        CollisionChecker(chain, [], tolerance=0.1)
    with pytest.raises(TypeError, match=r"chain: expected a pfik.Chain, got list"):
        CollisionChecker([1.0], [])
    with pytest.raises(TypeError, match=r"scene: expected a pfik.Scene, got str"):
        CollisionChecker.from_scene("cluttered")


def test_checker_is_deterministic_and_reusable():
    scene = load_scene("gap")
    a = CollisionChecker.from_scene(scene)
    b = CollisionChecker.from_scene(scene)
    thetas = scene.chain.sample(200, rng=5)
    first = a.in_collision(thetas)
    assert np.array_equal(first, b.in_collision(thetas))
    assert np.array_equal(first, a.in_collision(thetas))  # no state left behind
    assert "convex pieces" in repr(a)


# -- the cross-check: fcl against the Minkowski sums ------------------------------------

CONFIGS_PER_SCENE = 100


@st.composite
def scenes(draw):
    """A random chain (1-5 links, thin or thick) and 1-4 random obstacles."""
    n = draw(st.integers(1, 5))
    lengths = draw(st.lists(st.floats(0.2, 1.2), min_size=n, max_size=n))
    thickness = draw(st.sampled_from([0.0, 0.0, 0.02, 0.15]))
    obstacles = draw(st.lists(star_polygons(), min_size=1, max_size=4))
    return Chain(lengths, thickness=thickness), obstacles


@settings(max_examples=100)
@given(scene=scenes(), seed=st.integers(0, 2**32 - 1))
def test_fcl_agrees_with_minkowski_sums(scene, seed):
    """100 examples x 100 configurations: 10,000 (scene, configuration) pairs.

    The two methods may differ only where a link's exact distance to an
    obstacle is inside the contact band, below 2 * 1e-9 of the scene size.
    """
    chain, obstacles = scene
    checker = CollisionChecker(chain, obstacles, self_collision=False)
    thetas = chain.sample(CONFIGS_PER_SCENE, rng=seed)
    fast = checker.contacts(thetas).obstacle
    slow = minkowski.contacts(chain, obstacles, thetas)
    band = 2 * checker.contact_distance
    for k, i, m in np.argwhere(fast != slow):
        d = link_geometries(chain, thetas[k])[i].distance(Polygon(obstacles[m]))
        assert d <= band, (k, i, m, d)
    assert np.array_equal(checker.in_collision(thetas), fast.any(axis=(1, 2)))


@settings(max_examples=60)
@given(
    poly=star_polygons(),
    where=st.floats(0.05, 0.95),
    tilt=st.floats(-1.2, 1.2),
    thickness=st.sampled_from([0.0, 0.1]),
    edge=st.integers(0, 20),
    gap=st.sampled_from([0.0, -1.0, 2.5, 100.0]),
)
def test_contact_band_near_an_edge(poly, where, tilt, thickness, edge, gap):
    """A link end placed ``gap`` bands from an obstacle edge: in contact iff gap <= 0.

    ``gap`` is in units of the checker's contact distance; 0 is exact contact.
    Both methods must see contact at gap <= 0 and none well outside the band.
    """
    pts = np.asarray(poly)
    if shapely.is_ccw(LineString(np.vstack((pts, pts[:1])))) is False:
        pts = pts[::-1]
    e = edge % len(pts)
    a, b = pts[e], pts[(e + 1) % len(pts)]
    t = (b - a) / np.linalg.norm(b - a)
    outward = np.array([t[1], -t[0]])
    q = a + where * (b - a)
    u = -(np.cos(tilt) * outward + np.sin(tilt) * t)  # pointing into the obstacle
    side = np.array([-u[1], u[0]]) * thickness / 2
    corner = side if side @ outward < -side @ outward else -side
    probe = Chain([1.0], thickness=thickness)
    size = CollisionChecker(probe, [pts], bounds=(-6, -6, 6, 6)).size
    tip = q + gap * 1e-9 * size * outward - corner
    chain = Chain([1.0], base=tip - u, thickness=thickness)
    theta = [np.arctan2(u[1], u[0])]
    checker = CollisionChecker(chain, [pts], bounds=(-6, -6, 6, 6), self_collision=False)
    hit = bool(checker.in_collision(theta))
    mink = bool(minkowski.in_collision(chain, [pts], theta, tolerance=checker.contact_distance))
    d = link_geometries(chain, theta)[0].distance(Polygon(pts))
    if gap <= 0:  # touching (up to rounding far below the band) or inside by one band
        assert hit and mink
    elif d > 2 * checker.contact_distance:  # (another part of a star may come nearer)
        assert not hit and not mink


# -- clearance ---------------------------------------------------------------------------


def test_clearance_known_values():
    chain = Chain([1.0, 1.0])
    wall = [(3.0, -1.0), (4.0, -1.0), (4.0, 1.0), (3.0, 1.0)]
    checker = CollisionChecker(chain, [wall])
    assert checker.clearance([0.0, 0.0]) == pytest.approx(1.0, abs=1e-8)
    assert checker.clearance([0.0, 0.0], per_link=True) == pytest.approx([2.0, 1.0], abs=1e-8)
    assert checker.clearance([np.pi, 0.0]) == pytest.approx(3.0, abs=1e-8)
    assert checker.clearance([0.0, 0.0]) <= 1.0  # never above the true distance
    touching = CollisionChecker(Chain([1.5, 1.5]), [wall])
    assert touching.clearance([0.0, 0.0]) == 0.0
    assert CollisionChecker(chain, []).clearance([0.0, 0.0]) == np.inf


@settings(max_examples=25)
@given(scene=scenes(), seed=st.integers(0, 2**32 - 1))
def test_clearance_matches_shapely_distance(scene, seed):
    chain, obstacles = scene
    checker = CollisionChecker(chain, obstacles)
    thetas = chain.sample(20, rng=seed)
    got = checker.clearance(thetas, per_link=True)
    band = 2 * checker.contact_distance
    polys = [Polygon(p) for p in obstacles]
    for k, theta in enumerate(thetas):
        for i, link in enumerate(link_geometries(chain, theta)):
            true = min(link.distance(p) for p in polys)
            assert true - band - 1e-12 <= got[k, i] <= true + 1e-12


# -- swept motion ------------------------------------------------------------------------


def dense_first_contact(chain, obstacles, a, b, samples=4001):
    """Fraction of the first sampled configuration that touches an obstacle (shapely), or None.

    Vectorised shapely: every link of every sample against each prepared obstacle.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    fractions = np.linspace(0.0, 1.0, samples)
    segs = chain.segments(a + fractions[:, None] * (b - a))  # (S, n, 2, 2)
    links = shapely.linestrings(segs.reshape(-1, 2, 2))
    if chain.thickness > 0:
        links = shapely.buffer(links, chain.thickness / 2, cap_style="flat")
    hit = np.zeros(len(links), dtype=bool)
    for p in obstacles:
        poly = Polygon(p)
        shapely.prepare(poly)
        hit |= shapely.intersects(poly, links)
    first = np.flatnonzero(hit.reshape(samples, -1).any(axis=1))
    return float(fractions[first[0]]) if first.size else None


def test_link_swinging_past_a_corner_is_caught():
    # Both end poses are free; in between the link sweeps over the post's corner.
    post = [(0.9, 0.9), (1.1, 0.9), (1.1, 1.1), (0.9, 1.1)]
    chain = Chain([2.0])
    checker = CollisionChecker(chain, [post])
    a, b = np.array([0.0]), np.array([np.pi / 2])
    assert not checker.in_collision(a) and not checker.in_collision(b)
    result = checker.motion_is_free(a, b)
    assert not result and not result.free and result.reason == "contact"
    first = np.arctan2(0.9, 1.1) / (np.pi / 2)  # the ray first meets corner (1.1, 0.9)
    assert result.fraction == pytest.approx(first, abs=1e-6)
    assert result.fraction <= first
    assert result.contact == Contact(0, "obstacle", 0)
    assert result.configuration == pytest.approx(a + result.fraction * (b - a))
    # A discrete check every 30 degrees misses the post entirely.
    assert not checker.in_collision(np.linspace(0, np.pi / 2, 4)[:, None]).any()
    # A two-link version: the distal link swings past the corner.
    chain2 = Chain([1.0, 1.0])
    corner = [(1.5, 0.3), (2.5, 0.3), (2.5, 1.0), (1.5, 1.0)]
    checker2 = CollisionChecker(chain2, [corner])
    a2, b2 = np.array([0.0, -0.4]), np.array([0.0, 1.2])
    assert checker2.is_free(np.stack((a2, b2))).all()
    res2 = checker2.motion_is_free(a2, b2)
    assert not res2 and res2.contact == Contact(1, "obstacle", 0)
    truth = dense_first_contact(chain2, [corner], a2, b2)
    assert truth is not None and res2.fraction <= truth + 1e-9
    assert res2.fraction == pytest.approx(truth, abs=1e-3)


def test_thin_obstacle_between_two_free_poses():
    wall = [(1.9, -3.0), (1.9 + 1e-4, -3.0), (1.9 + 1e-4, 3.0), (1.9, 3.0)]
    chain = Chain([1.0, 1.0])
    checker = CollisionChecker(chain, [wall], bounds=BOUNDS)
    a, b = np.array([0.0, 2.0]), np.array([0.0, -2.0])  # the tip flips across x = 1.9
    assert checker.is_free(np.stack((a, b))).all()
    assert not checker.in_collision(np.linspace(a, b, 4)).any()  # coarse samples miss it
    result = checker.motion_is_free(a, b)
    assert not result
    truth = dense_first_contact(chain, [wall], a, b, samples=20001)
    assert truth is not None
    assert result.fraction <= truth + 1e-9 and result.fraction == pytest.approx(truth, abs=1e-4)
    assert checker.in_collision(a + (result.fraction + 1e-4) * (b - a))


def test_free_motions_and_near_misses():
    post = [(0.9, 0.9), (1.1, 0.9), (1.1, 1.1), (0.9, 1.1)]
    r = np.hypot(0.9, 0.9)
    # A link just shorter than the distance to the post's nearest corner: it
    # sweeps past, 1e-4 short, and is free all the way.
    chain = Chain([r - 1e-4])
    checker = CollisionChecker(chain, [post])
    result = checker.motion_is_free([0.0], [np.pi / 2])
    assert result and result.fraction == 1.0 and result.reason == "free"
    assert result.contact is None
    assert result.configuration == pytest.approx([np.pi / 2])
    assert dense_first_contact(chain, [post], np.array([0.0]), np.array([np.pi / 2])) is None
    # 1e-4 too long: blocked.
    assert not CollisionChecker(Chain([r + 1e-4]), [post]).motion_is_free([0.0], [np.pi / 2])
    # Not moving at all is free, and so is a motion far from everything.
    assert checker.motion_is_free([0.3], [0.3])
    assert checker.motion_is_free([-0.5], [-2.5])


def test_motion_starting_in_collision_and_bounds_and_self():
    wall = [(0.5, -1.0), (0.7, -1.0), (0.7, 1.0), (0.5, 1.0)]
    checker = CollisionChecker(Chain([1.0, 1.0]), [wall], bounds=BOUNDS)
    result = checker.motion_is_free([0.0, 0.0], [np.pi, 0.0])
    assert not result and result.reason == "start_in_collision" and result.fraction == 0.0
    assert result.contact == Contact(0, "obstacle", 0)
    # Swinging out of B: blocked by the bounds.
    chain = Chain([2.0, 2.0])
    inside = CollisionChecker(chain, [], bounds=(-4.5, -1.0, 4.5, 4.0))
    res = inside.motion_is_free([0.5, 0.0], [-0.5, 0.0])
    assert not res and res.contact == Contact(1, "bounds")
    # The tip of the arm reaches y = -1 at heading asin(-1/4): fraction found from that.
    first = (0.5 - np.arcsin(-0.25)) / 1.0
    assert res.fraction == pytest.approx(first, abs=1e-6) and res.fraction <= first
    # Folding a four-link chain until its last link meets its first.
    four = CollisionChecker(Chain([1.0, 1.0, 1.0, 1.0]), [])
    fold = four.motion_is_free([0.0, 1.2, 1.2, 1.2], [0.0, 1.8, 1.8, 1.8])
    assert not fold and fold.contact.kind == "self"
    assert CollisionChecker(Chain([1.0] * 4), [], self_collision=False).motion_is_free(
        [0.0, 1.2, 1.2, 1.2], [0.0, 1.8, 1.8, 1.8]
    )


def test_a_start_known_free_is_not_checked_again():
    scene = load_scene("cluttered")
    calls = []

    class Counting(CollisionChecker):
        def in_collision(self, theta):
            calls.append(np.shape(theta))
            return super().in_collision(theta)

    checker = Counting.from_scene(scene)
    path = np.linspace(scene.initial, scene.initial + 0.1, 4)
    plain = CollisionChecker.from_scene(scene)
    for a, b in itertools.pairwise(path):
        want = plain.motion_is_free(a, b)
        calls.clear()
        got = checker.motion_is_free(a, b, start_free=True)
        assert calls == [] and (got.free, got.fraction, got.reason) == (want.free, want.fraction, want.reason)
    # A path checks its first pose only: each motion certified free ends on a free pose.
    calls.clear()
    assert checker.path_is_free(path) and calls == [(scene.chain.n_links,)]
    # Without start_free a colliding start is still caught.
    wall = [(0.5, -1.0), (0.7, -1.0), (0.7, 1.0), (0.5, 1.0)]
    blocked = CollisionChecker(Chain([1.0, 1.0]), [wall], bounds=BOUNDS)
    assert blocked.motion_is_free([0.0, 0.0], [np.pi, 0.0]).reason == "start_in_collision"


def test_iteration_limit_is_reported_as_not_free():
    post = [(0.9, 0.9), (1.1, 0.9), (1.1, 1.1), (0.9, 1.1)]
    checker = CollisionChecker(Chain([2.0]), [post])
    result = checker.motion_is_free([0.0], [np.pi / 2], max_iterations=2)
    assert not result and result.reason == "iteration_limit" and result.iterations == 2
    assert 0 < result.fraction < np.arctan2(0.9, 1.1) / (np.pi / 2)


def test_path_is_free():
    scene = load_scene("cluttered")
    checker = CollisionChecker.from_scene(scene)
    start = scene.initial
    path = start + np.array([[0.0, 0.0, 0.0, 0.0], [0.1, 0.0, 0.0, 0.0], [0.2, 0.1, 0.0, 0.0]])
    result = checker.path_is_free(path)
    assert result and result.segment == 1
    single = checker.path_is_free(path[:1])
    assert single and single.iterations == 0
    wall = [(1.5, -3.0), (1.6, -3.0), (1.6, 3.0), (1.5, 3.0)]
    arm = CollisionChecker(Chain([1.0, 1.0]), [wall])
    blocked = arm.path_is_free([[0.0, 2.0], [0.0, 2.5], [0.0, -2.0]])
    assert not blocked and blocked.segment == 1
    assert not arm.path_is_free([[0.0, 0.0]]) and arm.path_is_free([[0.0, 0.0]]).reason == (
        "start_in_collision"
    )


def _free_poses(checker: CollisionChecker, count: int, rng: np.random.Generator):
    """The free poses among ``count`` random ones, or None (a hypothesis event) below two."""
    poses = checker.chain.sample(count, rng=rng)
    poses = poses[checker.is_free(poses)]
    if len(poses) < 2:
        event("no free start")
        return None
    return poses


@settings(max_examples=40)
@given(scene=scenes(), seed=st.integers(0, 2**32 - 1), long=st.booleans())
def test_swept_check_is_conservative_against_dense_sampling(scene, seed, long):
    """Whatever the answer, dense re-checking with shapely finds no contact before it."""
    chain, obstacles = scene
    checker = CollisionChecker(chain, obstacles, self_collision=False)
    rng = np.random.default_rng(seed)
    free = _free_poses(checker, 200, rng)
    if free is None:
        return
    a = free[0]
    # Short motions (mostly free) and long sweeps to another free pose (often blocked).
    b = free[1] if long else a + rng.uniform(-0.6, 0.6, chain.n_links)
    if checker.in_collision(b):
        event("end in collision")
        return
    result = checker.motion_is_free(a, b)
    event("free" if result else "blocked")
    truth = dense_first_contact(chain, obstacles, a, b, samples=801)
    if result:
        assert truth is None
    else:
        assert result.reason == "contact"
        if truth is not None:
            assert result.fraction <= truth + 1e-9
        # The reported configuration is within a few contact bands of an obstacle.
        at = link_geometries(chain, result.configuration)
        d = min(link.distance(Polygon(p)) for link in at for p in obstacles)
        assert d <= 4 * checker.contact_distance


@settings(max_examples=40)
@given(scene=scenes(), seed=st.integers(0, 2**32 - 1))
def test_swept_self_step_shortcut_changes_no_answer(scene, seed):
    """The swept test's cheap certificate for link pairs (centre distance less
    pair_reach) gives the same answers as the exact segment distance alone.

    With ``pair_reach`` infinite the certificate never holds, so every step
    takes the exact path.
    """
    chain, obstacles = scene
    checker = CollisionChecker(chain, obstacles, self_collision=True)
    model = checker.link_model
    exact = dataclasses.replace(model, pair_reach=np.full(model.pair_reach.shape, np.inf))
    rng = np.random.default_rng(seed)
    poses = _free_poses(checker, 60, rng)
    if poses is None:
        return
    for a, b in zip(poses[:-1][:8], poses[1:][:8]):
        for end in (b, a + rng.uniform(-0.4, 0.4, chain.n_links)):
            fast, slow = advance(model, a, end), advance(exact, a, end)
            assert (fast.free, fast.fraction, fast.reason, fast.iterations, fast.contact) == (
                slow.free, slow.fraction, slow.reason, slow.iterations, slow.contact)
            assert np.array_equal(fast.configuration, slow.configuration)
    event("link pairs" if model.pairs.size else "no link pairs")


def test_segment_distance_known_values():
    p0, p1 = np.array([0.0, 0.0]), np.array([2.0, 0.0])
    assert segment_distance(p0, p1, np.array([1.0, 1.0]), np.array([1.0, 3.0])) == 1.0
    assert segment_distance(p0, p1, np.array([1.0, -1.0]), np.array([1.0, 1.0])) == 0.0
    assert segment_distance(p0, p1, np.array([3.0, 0.0]), np.array([5.0, 0.0])) == 1.0  # collinear
    assert segment_distance(p0, p1, np.array([0.5, 0.5]), np.array([1.5, 0.5])) == 0.5  # parallel
    rng = np.random.default_rng(0)
    seg = rng.uniform(-1, 1, (200, 4, 2))
    got = segment_distance(seg[:, 0], seg[:, 1], seg[:, 2], seg[:, 3])
    want = [LineString(s[:2]).distance(LineString(s[2:])) for s in seg]
    assert got == pytest.approx(want, abs=1e-12)


def test_minkowski_pieces_by_hand():
    square = [(0, 0), (1, 0), (1, 1), (0, 1)]
    grown = minkowski.grown_obstacle(square, [(2.0, 0.5), (3.0, 0.5)], (2.0, 0.5))
    assert grown.equals(box(-1, 0, 1, 1))
    assert minkowski.minkowski_sum(square, [(0, 0), (1, 1)]).area == pytest.approx(3.0)
    # A non-convex obstacle grows piece by piece; the union keeps the notch.
    grown_l = minkowski.grown_obstacle(L_SHAPE, [(0.0, 0.0), (0.1, 0.0)], (0.0, 0.0))
    assert grown_l.area == pytest.approx(Polygon(L_SHAPE).area + 0.1 * 4, rel=1e-9)
    assert len(minkowski.convex_parts(L_SHAPE)) >= 2
    reference, outline = minkowski.link_shape(Chain([1.0], thickness=0.2), [0.0], 0)
    assert reference.tolist() == [0.0, 0.0]
    assert box(0, -0.1, 1, 0.1).equals(Polygon(outline))


@pytest.mark.parametrize("name", ["cluttered", "gap", "corridor"])
def test_swept_check_on_bundled_scenes_against_dense_sampling(name):
    """Long motions between random free poses of a bundled scene, re-checked densely."""
    scene = load_scene(name)
    checker = CollisionChecker.from_scene(scene, self_collision=False)
    rng = np.random.default_rng(7)
    poses = scene.chain.sample(400, rng=rng)
    poses = poses[checker.is_free(poses)][:24]
    outcomes = []
    for a, b in zip(poses[0::2], poses[1::2]):
        b = a + 0.5 * (b - a)  # long but not whole-turn sweeps
        if checker.in_collision(b):
            continue
        result = checker.motion_is_free(a, b)
        outcomes.append(bool(result))
        truth = dense_first_contact(scene.chain, scene.obstacles, a, b, samples=1001)
        # Leaving B also blocks a motion; the dense check looks at obstacles only.
        if result:
            assert truth is None
        elif result.contact.kind == "obstacle":
            assert truth is None or result.fraction <= truth + 1e-9
            links = link_geometries(scene.chain, result.configuration)
            d = min(link.distance(Polygon(p)) for link in links for p in scene.obstacles)
            assert d <= 4 * checker.contact_distance
    assert len(outcomes) >= 6 and any(outcomes) and not all(outcomes)


def test_checker_pickles_and_rebuilds_its_geometry():
    import pickle

    scene = load_scene("cluttered")
    checker = CollisionChecker.from_scene(scene, self_collision=False, tolerance=1e-8)
    copy = pickle.loads(pickle.dumps(checker))
    assert copy.self_collision is False and copy.tolerance == 1e-8
    assert copy.n_pieces == checker.n_pieces
    thetas = scene.chain.sample(100, rng=2)
    assert np.array_equal(copy.in_collision(thetas), checker.in_collision(thetas))


# -- the frozen link model ------------------------------------------------------------
def test_link_model_is_frozen_and_read_only():
    import dataclasses

    checker = CollisionChecker(Chain([1.0, 1.0]), [[(1.5, -0.5), (2.5, -0.5), (2.5, 0.5)]])
    model = checker.link_model
    with pytest.raises(dataclasses.FrozenInstanceError):
        model.eps = 0.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        model.lengths[0] = 2.0
    assert model.pairs.shape == (0, 2)  # two links: no non-adjacent pair
    assert not model.pairs.flags.writeable


def test_swept_module_does_not_import_the_checker():
    """The swept-motion test works on the link model alone: no import circle."""
    import ast
    import inspect

    import pfik.collision.link_model as link_model
    import pfik.collision.swept as swept

    for module in (swept, link_model):
        tree = ast.parse(inspect.getsource(module))
        imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        assert "pfik.collision.checker" not in imported, module.__name__
        assert "pfik.collision" not in imported, module.__name__
