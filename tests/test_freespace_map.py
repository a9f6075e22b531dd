"""The trapezoidal map of the free space (section 5.1) and its search structure.

Random scenes are drawn on a coarse integer grid on purpose: vertices then
share x-coordinates, edges are vertical or collinear, obstacles touch each
other and B's border, vertices lie on other obstacles' edges, and lattice
query points land exactly on walls, edges and corners.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import Point, Polygon, box

from pfik.freespace import (
    FreeSpaceError,
    SegmentCrossingError,
    TrapezoidalDecomposition,
    TrapezoidalMap,
)
from pfik.io import bundled_scenes, load_scene

GRID = 8
BOUNDS = (0.0, 0.0, float(GRID), float(GRID))


@st.composite
def obstacle(draw):
    kind = draw(st.sampled_from(["rect", "triangle", "star"]))
    if kind == "rect":  # grid-aligned: vertical edges, shared x, touching, reaching past B
        x0, y0 = draw(st.integers(-1, GRID)), draw(st.integers(-1, GRID))
        w, h = draw(st.integers(1, 4)), draw(st.integers(1, 4))
        return [(x0, y0), (x0 + w, y0), (x0 + w, y0 + h), (x0, y0 + h)]
    if kind == "triangle":  # lattice triangles: vertices on other edges, collinear edges
        pts = draw(st.lists(st.tuples(st.integers(-1, GRID + 1), st.integers(-1, GRID + 1)),
                            min_size=3, max_size=3, unique=True))
        if Polygon(pts).area == 0:
            pts = [(1, 1), (3, 1), (2, 3)]
        return pts
    # a star-shaped polygon with float vertices, convex or not
    cx, cy = draw(st.floats(0.5, GRID - 0.5)), draw(st.floats(0.5, GRID - 0.5))
    n = draw(st.integers(3, 7))
    radii = draw(st.lists(st.floats(0.3, 1.8), min_size=n, max_size=n))
    ang = (np.arange(n) + 0.5) * 2 * np.pi / n
    return [(cx + r * np.cos(a), cy + r * np.sin(a)) for r, a in zip(radii, ang)]


scenes = st.lists(obstacle(), min_size=0, max_size=7)


def lattice_points(step: float = 0.5) -> np.ndarray:
    g = np.arange(-0.5, GRID + 0.51, step)
    return np.array([(x, y) for x in g for y in g])


def free_oracle(tmap: TrapezoidalMap, pts: np.ndarray) -> np.ndarray:
    """Shapely's answer: in closed B and not in any closed obstacle.

    The obstacles as the map sees them: merged and clipped to B, where
    clipping may move an edge that crosses B's border by a rounding error.
    """
    p = shapely.points(pts)
    return shapely.covers(box(*tmap.bounds), p) & ~shapely.intersects(tmap.obstacle_region, p)


# -- the decomposition covers exactly B \ S ---------------------------------------------
@settings(max_examples=60)
@given(scenes, st.integers(0, 2**16))
def test_trapezoids_tile_the_free_space(obstacles, seed):
    tmap = TrapezoidalMap(BOUNDS, obstacles, rng=seed)
    polys = [t.polygon for t in tmap.trapezoids]
    free_area = tmap.free_space.area
    total = sum(p.area for p in polys)
    union = shapely.unary_union(polys) if polys else Polygon()
    # union == B \ S, and the pieces do not overlap (their areas add up to the union's)
    assert total == pytest.approx(free_area, rel=1e-9, abs=1e-12)
    assert union.area == pytest.approx(total, rel=1e-9, abs=1e-12)
    assert union.symmetric_difference(tmap.free_space).area <= 1e-9 * max(free_area, 1.0)
    assert tmap.area == pytest.approx(free_area, rel=1e-9, abs=1e-12)
    # de Berg et al., lemma 6.2: at most 3n + 1 trapezoids for n segments
    n = tmap.n_segments
    assert tmap.decomposition.n_segments == n
    assert tmap.decomposition.n_trapezoids <= 3 * n + 1
    assert len(tmap.trapezoids) <= 3 * n + 1
    for t in tmap.trapezoids:
        assert t.right_x > t.left_x
        c = t.corners
        assert np.all(c[3, 1] >= c[0, 1]) and np.all(c[2, 1] >= c[1, 1])


@settings(max_examples=40)
@given(scenes, st.integers(0, 2**16))
def test_every_trapezoid_interior_is_free(obstacles, seed):
    tmap = TrapezoidalMap(BOUNDS, obstacles, rng=seed)
    region = tmap.obstacle_region
    grown = tmap.free_space.buffer(1e-9)  # the corners are rounded to floats
    for t in tmap.trapezoids:
        assert region.intersection(t.polygon).area <= 1e-12
        assert grown.covers(t.polygon)
        if t.right_x - t.left_x > 1e-9:  # (a sliver's centre may round onto its side)
            assert tmap.locate(tuple(t.centre)) == t  # the centre is free and found again


@settings(max_examples=50)
@given(scenes, st.integers(0, 2**16), st.integers(0, 2**16))
def test_locate_agrees_with_shapely(obstacles, seed, pseed):
    tmap = TrapezoidalMap(BOUNDS, obstacles, rng=seed)
    rng = np.random.default_rng(pseed)
    # lattice points hit walls, edges, vertices and B's border exactly
    pts = np.vstack([lattice_points(), rng.uniform(-0.5, GRID + 0.5, (400, 2))])
    ids = tmap.locate(pts)
    np.testing.assert_array_equal(ids >= 0, free_oracle(tmap, pts))
    # the one-point walk (exact predicates) gives the same answers as the vectorised one
    one = np.array([-1 if (t := tmap.locate(tuple(p))) is None else t.id for p in pts])
    np.testing.assert_array_equal(ids, one)
    for p, i in zip(pts, ids):
        if i >= 0:
            assert tmap.trapezoids[i].contains(p)


@settings(max_examples=40)
@given(scenes, st.integers(0, 2**16))
def test_components_match_shapely(obstacles, seed):
    tmap = TrapezoidalMap(BOUNDS, obstacles, rng=seed)
    free = tmap.free_space
    parts = [p for p in getattr(free, "geoms", [free]) if not p.is_empty]
    assert len(tmap.components) == len(parts)
    assert sorted(i for c in tmap.components for i in c) == list(range(len(tmap.trapezoids)))
    for k, comp in enumerate(tmap.components):
        # every component lies in one shapely part and fills it
        area = sum(tmap.trapezoids[i].area for i in comp)
        owner = [p for p in parts if p.covers(Point(tmap.trapezoids[comp[0]].centre))]
        assert len(owner) == 1 and owner[0].area == pytest.approx(area, rel=1e-9)
        assert all(tmap.trapezoids[i].component == k for i in comp)
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, GRID, (40, 2))
    pts = pts[tmap.locate(pts) >= 0]
    for p, q in itertools.pairwise(pts):
        same = any(part.covers(Point(p)) and part.covers(Point(q)) for part in parts)
        assert tmap.connected(p, q) == same


@settings(max_examples=40)
@given(scenes, st.integers(0, 2**16))
def test_walls_join_neighbours(obstacles, seed):
    tmap = TrapezoidalMap(BOUNDS, obstacles, rng=seed)
    region = tmap.obstacle_region
    for w in tmap.walls:
        left, right = tmap.trapezoids[w.left], tmap.trapezoids[w.right]
        assert left.right_x == w.x == right.left_x and w.y_high > w.y_low
        lo_l, hi_l = left.y_limits(w.x)
        lo_r, hi_r = right.y_limits(w.x)
        assert w.y_low == max(lo_l, lo_r) and w.y_high == min(hi_l, hi_r)
        seg = shapely.LineString([(w.x, w.y_low), (w.x, w.y_high)])
        assert region.intersection(seg).length <= 1e-12  # the open wall is free
        assert w.right in left.right_neighbours and w.left in right.left_neighbours
        assert left.component == right.component
        assert tmap.locate(tuple(w.midpoint)) in (left, right)


@settings(max_examples=25)
@given(scenes, st.integers(0, 2**16), st.integers(0, 2**16))
def test_map_does_not_depend_on_insertion_order(obstacles, s1, s2):
    a = TrapezoidalMap(BOUNDS, obstacles, rng=s1)
    b = TrapezoidalMap(BOUNDS, obstacles, rng=s2)
    np.testing.assert_array_equal(a.corners, b.corners)
    assert [(w.x, w.y_low, w.y_high, w.left, w.right) for w in a.walls] == \
        [(w.x, w.y_low, w.y_high, w.left, w.right) for w in b.walls]
    assert a.components == b.components


def test_same_seed_same_search_structure_and_global_state_untouched():
    scene = load_scene("cluttered")
    before = np.random.get_state()[1].copy()  # noqa: NPY002 - checking it is left alone
    a = TrapezoidalMap(scene.bounds, scene.obstacles, rng=7)
    b = TrapezoidalMap(scene.bounds, scene.obstacles, rng=np.random.default_rng(7))
    TrapezoidalMap(scene.bounds, scene.obstacles)  # fresh entropy
    np.testing.assert_array_equal(np.random.get_state()[1], before)  # noqa: NPY002
    sa, sb = a.decomposition.search_structure(), b.decomposition.search_structure()
    for key in sa:
        np.testing.assert_array_equal(sa[key], sb[key])
    c = TrapezoidalMap(scene.bounds, scene.obstacles, rng=8).decomposition.search_structure()
    assert any(sa[k].shape != c[k].shape or not np.array_equal(sa[k], c[k]) for k in sa)


# -- known maps -----------------------------------------------------------------------------
def test_single_box_known_map():
    tmap = TrapezoidalMap((0, 0, 4, 3), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=0)
    corners = [t.corners.tolist() for t in tmap.trapezoids]
    assert corners == [
        [[0, 0], [1, 0], [1, 3], [0, 3]],
        [[1, 0], [2, 0], [2, 1], [1, 1]],
        [[1, 2], [2, 2], [2, 3], [1, 3]],
        [[2, 0], [4, 0], [4, 3], [2, 3]],
    ]
    assert [(w.left, w.right, w.x, w.y_low, w.y_high) for w in tmap.walls] == [
        (0, 1, 1.0, 0.0, 1.0), (0, 2, 1.0, 2.0, 3.0), (1, 3, 2.0, 0.0, 1.0), (2, 3, 2.0, 2.0, 3.0)]
    assert tmap.trapezoids[0].right_neighbours == (1, 2)
    assert tmap.trapezoids[3].left_neighbours == (1, 2)
    np.testing.assert_allclose(tmap.trapezoids[1].centre, [1.5, 0.5])
    assert tmap.trapezoids[1].top.tolist() == [[1, 1], [2, 1]]
    assert tmap.n_segments == 8  # B's four sides and the box's four


def test_no_obstacles_and_full_cover():
    tmap = TrapezoidalMap((-1, -2, 3, 4), [])
    assert len(tmap.trapezoids) == 1 and tmap.trapezoids[0].corners.tolist() == [
        [-1, -2], [3, -2], [3, 4], [-1, 4]]
    covered = TrapezoidalMap((0, 0, 1, 1), [[(-1, -1), (2, -1), (2, 2), (-1, 2)]])
    assert covered.trapezoids == [] and covered.components == []
    assert covered.locate((0.5, 0.5)) is None
    assert covered.locate(np.zeros((20, 2))).tolist() == [-1] * 20


def test_triangle_gives_triangular_trapezoids():
    tmap = TrapezoidalMap((0, 0, 4, 4), [[(1, 1), (3, 2), (1, 3)]])
    areas = sorted(round(t.area, 12) for t in tmap.trapezoids)
    assert sum(areas) == pytest.approx(16 - 2)
    # the pieces right of x=1 above and below the triangle are trapezoids with a slanted side
    upper = tmap.locate((2, 3.5))
    assert upper.bottom.tolist() == [[1, 3], [3, 2]] and upper.left_x == 1 and upper.right_x == 3


def test_pocket_is_its_own_component():
    scene = load_scene("walled_goal")
    tmap = TrapezoidalMap(scene.bounds, scene.obstacles, rng=0)
    assert len(tmap.components) == 2
    assert tmap.component_of(scene.goal.center) != tmap.component_of(scene.chain.base)
    assert not tmap.connected(scene.chain.base, scene.goal.center)
    inner = tmap.components[tmap.component_of(scene.goal.center)]
    assert sum(tmap.trapezoids[i].area for i in inner) == pytest.approx(0.6 * 0.6)


def test_obstacles_touching_at_a_corner_do_not_let_a_path_through():
    # four squares meeting corner to corner round a square pocket
    sq = [[(1, 2), (2, 2), (2, 3), (1, 3)], [(2, 1), (3, 1), (3, 2), (2, 2)],
          [(3, 2), (4, 2), (4, 3), (3, 3)], [(2, 3), (3, 3), (3, 4), (2, 4)]]
    tmap = TrapezoidalMap((0, 0, 5, 5), sq, rng=1)
    assert len(tmap.components) == 2  # the pocket (2..3, 2..3) touches the outside only at corners
    assert not tmap.connected((2.5, 2.5), (0.5, 0.5))
    for corner in [(2, 2), (3, 2), (3, 3), (2, 3)]:
        assert tmap.locate(corner) is None


@pytest.mark.parametrize("name", bundled_scenes())
def test_bundled_scenes(name):
    scene = load_scene(name)
    tmap = TrapezoidalMap(scene.bounds, scene.obstacles, rng=3)
    assert tmap.area == pytest.approx(tmap.free_space.area, rel=1e-12)
    assert tmap.locate(tuple(scene.chain.base)) is not None
    assert tmap.locate(tuple(scene.goal.center)) is not None
    assert tmap.connected(scene.chain.base, scene.goal.center) == (name != "walled_goal")


def test_overlapping_and_outside_obstacles_are_merged_and_clipped():
    a = [(1, 1), (3, 1), (3, 3), (1, 3)]
    b = [(2, 2), (6, 2), (6, 2.5), (2, 2.5)]  # overlaps a and leaves B = [0, 5]^2
    tmap = TrapezoidalMap((0, 0, 5, 5), [a, b])
    merged = shapely.unary_union([Polygon(a), Polygon(b)]).intersection(box(0, 0, 5, 5))
    assert tmap.obstacle_region.equals(merged)
    assert tmap.area == pytest.approx(25 - merged.area)
    # b reaches B's right side, but the free space above and below it stays
    # joined round the left of a
    assert len(tmap.components) == 1
    assert tmap.connected((4, 1), (4, 4))
    assert tmap.locate((5, 2.2)) is None and tmap.locate((5, 2.6)) is not None


# -- boundary rule of locate --------------------------------------------------------------
def test_locate_boundary_rule():
    tmap = TrapezoidalMap((0, 0, 4, 3), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=0)
    # on an obstacle (edges, corners): not free
    for p in [(1, 1.5), (2, 1.5), (1.5, 1), (1.5, 2), (1, 1), (2, 2)]:
        assert tmap.locate(p) is None, p
    # on B's border: free; the trapezoid to the right/above, or left/below on the far sides
    assert tmap.locate((0, 1.5)).id == 0
    assert tmap.locate((4, 1.5)).id == 3
    assert tmap.locate((1.5, 0)).id == 1 and tmap.locate((1.5, 3)).id == 2
    assert tmap.locate((4, 3)).id == 3 and tmap.locate((0, 0)).id == 0
    # on a wall: the trapezoid to its right
    assert tmap.locate((1, 0.5)).id == 1 and tmap.locate((2, 2.5)).id == 3
    # outside B
    assert tmap.locate((-0.1, 1)) is None and tmap.locate((1, 3.5)) is None
    assert tmap.is_free((0.5, 0.5)) and not tmap.is_free((1.5, 1.5))
    np.testing.assert_array_equal(tmap.is_free([(0.5, 0.5), (1.5, 1.5)]), [True, False])
    assert tmap.locate(np.array([0.5, 0.5])).id == 0  # an ndarray point works too


def test_obstacle_touching_b_from_outside_makes_the_border_point_unfree():
    tmap = TrapezoidalMap((0, 0, 4, 4), [[(-1, 1), (0, 1), (0, 2), (-1, 2)]])
    assert tmap.locate((0, 1.5)) is None and tmap.locate((0, 0.5)) is not None
    assert tmap.locate(np.array([(0, 1.5)] * 20)).tolist() == [-1] * 20


# -- the general decomposition --------------------------------------------------------------
def test_decomposition_counts_and_errors():
    d = TrapezoidalDecomposition((0, 0, 10, 10))
    assert d.n_trapezoids == 1 and d.depth() == 0
    d.insert((2, 5), (8, 6))
    assert d.n_trapezoids == 4 and d.depth() == 3
    d.insert((8, 6), (5, 1))  # shares an endpoint
    assert d.n_trapezoids == 6
    with pytest.raises(SegmentCrossingError, match=r"passes through the endpoint|overlaps or touches"):
        d.insert((5, 0.5), (5, 9))  # crosses the first segment
    assert d.n_segments == 2 and d.n_trapezoids == 6  # unchanged
    with pytest.raises(SegmentCrossingError):
        d.insert((5, 5.5), (6, 9))  # starts on the first segment, (2, 5)-(8, 6)
    with pytest.raises(FreeSpaceError, match=r"p: expected a point strictly inside the box"):
        d.insert((0, 5), (3, 3))
    with pytest.raises(FreeSpaceError, match="two distinct endpoints"):
        d.insert((3, 3), (3, 3))
    with pytest.raises(FreeSpaceError, match=r"box: expected finite \(xmin, ymin, xmax, ymax\)"):
        TrapezoidalDecomposition((0, 0, 0, 1))


def test_decomposition_vertical_and_collinear_segments():
    d = TrapezoidalDecomposition((-1, -1, 5, 5))
    for seg in [((1, 0), (1, 2)), ((1, 2), (1, 3)), ((0, 3), (1, 3)), ((1, 3), (3, 3)),
                ((3, 3), (4, 3))]:
        d.insert(*seg)
    n = d.n_segments
    assert d.n_trapezoids <= 3 * n + 1
    traps = d.trapezoids()
    area = sum(Polygon(t.corners).area for t in traps if t.right_x > t.left_x)
    assert area == pytest.approx(36.0)
    # a point just right of the vertical wall below (1, 3) is below the horizontal segments
    t = d.locate((1, 1))
    assert t.top.tolist() == [[1, 3], [3, 3]] and t.left_x == 1


def _structure(d: TrapezoidalDecomposition) -> tuple:
    """Everything observable of a decomposition: its DAG and its trapezoids."""
    st_ = {k: v.tolist() for k, v in d.search_structure().items()}
    traps = [(t.index, t.leftp.tolist(), t.rightp.tolist(), t.top_index, t.bottom_index)
             for t in d.trapezoids()]
    return st_, traps, d.points_array().tolist(), d.segments_array().tolist()


@settings(max_examples=40)
@given(scenes, st.integers(0, 2**16))
def test_bulk_build_is_one_by_one_insertion(obstacles, seed):
    """The map's bulk insertion gives the very DAG of inserting its segments one at a time."""
    tmap = TrapezoidalMap(BOUNDS, obstacles, rng=seed)
    order = np.random.default_rng(seed).permutation(tmap.n_segments)
    d = TrapezoidalDecomposition(tmap.decomposition.box)
    for p, q in tmap.segments[order]:
        d.insert(p, q)
    assert _structure(d) == _structure(tmap.decomposition)
    assert d.depth() == tmap.decomposition.depth()


def test_insert_after_bulk_build_and_rollback():
    tmap = TrapezoidalMap((0, 0, 4, 4), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=3)
    dec = tmap.decomposition
    n_traps = dec.n_trapezoids
    # a segment that starts at an existing vertex (found without the DAG) ...
    s = dec.insert((2, 1), (3, 0.5))
    assert s == 2 + tmap.n_segments and dec.n_trapezoids > n_traps
    # ... one through a vertex is refused and leaves the map as it was
    before = _structure(dec)
    with pytest.raises(SegmentCrossingError, match="passes through the endpoint"):
        dec.insert((0.5, 0.5), (1.5, 1.5))
    with pytest.raises(SegmentCrossingError, match="overlaps or touches"):
        dec.insert((1, 1), (1.5, 1))  # along the square's bottom edge
    assert _structure(dec) == before
    # the new segment is at height 0.75 at x = 2.5
    assert dec.locate((2.5, 0.6)).top_index == s and dec.locate((2.5, 0.9)).bottom_index == s


def test_search_depth_grows_slowly():
    rng = np.random.default_rng(0)
    k = 400  # disjoint short segments on a grid
    cells = rng.permutation(k)  # one segment per cell of a 20 x 20 grid, in random order
    xs, ys = (cells % 20).astype(float), (cells // 20).astype(float)
    d = TrapezoidalDecomposition((-1, -1, 21, 21))
    for x, y in zip(xs, ys):
        d.insert((x + 0.1, y + 0.1), (x + 0.8, y + 0.4))
    assert d.n_trapezoids == 3 * k + 1
    assert d.depth() < 8 * np.log2(k)  # expected O(log n)


# -- bad input ------------------------------------------------------------------------------
def test_bad_input_is_named():
    with pytest.raises(FreeSpaceError, match=r"bounds: expected finite \(xmin, ymin, xmax, ymax\) "
                       r"with xmin < xmax and ymin < ymax, got \[0.0, 0.0, -1.0, 1.0\]"):
        TrapezoidalMap((0, 0, -1, 1), [])
    with pytest.raises(FreeSpaceError, match=r"obstacles\[1\]: expected a simple polygon, got an "
                       r"invalid one \(Self-intersection"):
        TrapezoidalMap((0, 0, 4, 4), [[(1, 1), (2, 1), (2, 2)], [(0, 0), (1, 1), (1, 0), (0, 1)]])
    with pytest.raises(FreeSpaceError, match=r"obstacles\[0\]: a polygon needs at least 3 vertices, got 2"):
        TrapezoidalMap((0, 0, 4, 4), [[(1, 1), (2, 1)]])
    with pytest.raises(FreeSpaceError, match=r"obstacles\[0\]: expected a \(k, 2\) array of vertices, "
                       r"got shape \(3,\)"):
        TrapezoidalMap((0, 0, 4, 4), [[1, 2, 3]])
    with pytest.raises(FreeSpaceError, match=r"obstacles\[0\]: expected finite vertices"):
        TrapezoidalMap((0, 0, 4, 4), [[(1, 1), (2, np.nan), (2, 2)]])
    with pytest.raises(FreeSpaceError, match="obstacles: expected a sequence"):
        TrapezoidalMap((0, 0, 4, 4), 5)
    tmap = TrapezoidalMap((0, 0, 4, 4), [])
    with pytest.raises(FreeSpaceError, match=r"points: expected a point \(2,\) or points \(m, 2\), "
                       r"got shape \(3,\)"):
        tmap.locate([1, 2, 3])
    with pytest.raises(FreeSpaceError, match="points: expected finite coordinates"):
        tmap.locate((np.nan, 1.0))
    with pytest.raises(FreeSpaceError, match=r"p: expected a point \(x, y\) of shape \(2,\)"):
        tmap.connected([1, 2, 3], (1, 1))
    with pytest.raises(FreeSpaceError, match=r"x: expected 0.0 <= x <= 4.0 \(trapezoid 0\), got 5"):
        tmap.trapezoids[0].y_limits(5)
    assert issubclass(FreeSpaceError, ValueError)
