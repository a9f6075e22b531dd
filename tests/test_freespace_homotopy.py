"""Taut curves of a homotopy class (pfik.freespace.homotopy).

Cross-checks: the optimal path of section 5.3 with no margin (L-BFGS-B on the
walls' heights, an independent method) is the taut curve of a corridor
crossed in one direction; with one convex obstacle the shorter of the two
ways round is the exact shortest path of the visibility graph.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString

from pfik.freespace import (
    FreeSpaceError,
    Roadmap,
    TrapezoidalMap,
    first_taut_over,
    optimal_path,
    shortest_path_length,
    taut_lengths,
    taut_path,
    wall_crossings,
)

BOX = [(1, 1), (2, 1), (2, 2), (1, 2)]
BOUNDS = (0.0, 0.0, 10.0, 10.0)


def length(points) -> float:
    return float(np.hypot(*np.diff(np.asarray(points), axis=0).T).sum())


@pytest.fixture(scope="module")
def box_map() -> TrapezoidalMap:
    return TrapezoidalMap((0, 0, 4, 3), [BOX], rng=0)


def test_a_loop_round_the_box_is_pulled_onto_its_corners(box_map):
    p = (0.5, 1.5)
    loop = [p, (0.5, 0.5), (3.5, 0.5), (3.5, 2.5), (0.5, 2.5), p]
    assert len(wall_crossings(box_map, loop)[0]) == 4
    taut = taut_path(box_map, loop)
    np.testing.assert_allclose(taut, [p, (1, 1), (2, 1), (2, 2), (1, 2), p])  # anticlockwise
    assert length(taut) == pytest.approx(3 + 2 * math.hypot(0.5, 0.5), rel=1e-12)


def test_there_and_back_cancels(box_map):
    out_and_back = [(0.5, 1.5), (0.5, 0.5), (3.5, 0.5), (3.5, 2.5), (3.5, 0.4), (0.6, 0.4), (0.5, 1.6)]
    assert wall_crossings(box_map, out_and_back) == [[]]
    assert length(taut_path(box_map, out_and_back)) == pytest.approx(0.1, rel=1e-12)


def test_prefix_lengths_follow_the_curve(box_map):
    curve = [(0, 0.5), (1.5, 0.5), (3.0, 0.5), (3.0, 2.5), (1.5, 2.5), (0.5, 2.5)]
    got = taut_lengths(box_map, curve, [0, 2, 3, 4, 5])
    # under the box to its lower-right corner, then up its right side and over it
    under = math.hypot(2, 0.5)
    expected = [0.0, 3.0, under + math.hypot(1, 1.5), under + 1 + math.hypot(0.5, 0.5),
                under + 1 + math.hypot(1.5, 0.5)]
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    # the same end reached the other way round the box is shorter: another class
    other = [(0, 0.5), (0.5, 2.5)]
    assert taut_lengths(box_map, other, [1])[0] == pytest.approx(math.hypot(0.5, 2), rel=1e-12)


def test_a_curve_through_an_obstacle_has_no_class(box_map):
    assert wall_crossings(box_map, [(0.5, 1.5), (3.5, 1.5)]) is None
    assert taut_path(box_map, [(1.5, 1.5), (3.5, 1.5)]) is None  # starts inside the box
    assert taut_lengths(box_map, [(0.5, 1.5), (1.5, 0.5)], [1]) is None  # through a corner


def test_bad_input_is_named(box_map):
    with pytest.raises(FreeSpaceError, match=r"^polyline: expected a finite \(m, 2\) array"):
        taut_path(box_map, [(0, 0, 0)])
    with pytest.raises(FreeSpaceError, match=r"^polyline: "):
        taut_path(box_map, [(0.5, np.nan)])
    with pytest.raises(FreeSpaceError, match=r"^stops: expected increasing vertex indices in \[0, 1\]"):
        taut_lengths(box_map, [(0.5, 0.5), (0.6, 0.5)], [1, 0])
    with pytest.raises(FreeSpaceError, match=r"^stops: "):
        taut_lengths(box_map, [(0.5, 0.5), (0.6, 0.5)], [2])


# -- properties on random scenes -------------------------------------------------------
@st.composite
def convex_obstacle(draw):
    cx, cy = draw(st.floats(2.0, 8.0)), draw(st.floats(2.0, 8.0))
    n = draw(st.integers(3, 7))
    r = draw(st.floats(0.5, 1.8))
    turn = draw(st.floats(0, 2 * np.pi))
    ang = turn + np.arange(n) * 2 * np.pi / n
    return [(cx + r * np.cos(a), cy + r * np.sin(a)) for a in ang]


def free_points(tmap, seed, n):
    pts = np.random.default_rng(seed).uniform(0.2, 9.8, (10 * n, 2))
    return pts[tmap.locate(pts) >= 0][:n]


@settings(max_examples=40, deadline=None)
@given(st.lists(convex_obstacle(), min_size=1, max_size=5), st.integers(0, 2**16))
def test_taut_length_is_bounded_by_the_optimal_and_the_exact_shortest(obstacles, seed):
    tmap = TrapezoidalMap(BOUNDS, obstacles, rng=seed)
    pts = free_points(tmap, seed, 4)
    assume(len(pts) >= 2)
    closed = tmap.free_space.buffer(1e-9)
    for s, g in itertools.pairwise(pts):
        exact = shortest_path_length(BOUNDS, obstacles, s, g)
        for path in Roadmap(tmap).paths(s, g, k=3):
            taut = taut_path(tmap, path.points)
            assert taut is not None  # roadmap paths are free
            np.testing.assert_array_equal(taut[[0, -1]], [s, g])
            assert closed.covers(LineString(taut))
            n = length(taut)
            assert exact * (1 - 1e-9) <= n <= path.length * (1 + 1e-12)
            opt = optimal_path(tmap, path, margin=0.0)  # same class, x held at the walls
            assert n <= opt.length * (1 + 1e-9)
            xs = opt.points[[k for k, kind in enumerate(opt.kinds) if kind == "wall"], 0]
            if len(xs) < 2 or np.all(np.diff(xs) > 0) or np.all(np.diff(xs) < 0):
                assert n == pytest.approx(opt.length, rel=1e-6)  # a corridor: both are taut


@settings(max_examples=40, deadline=None)
@given(convex_obstacle(), st.integers(0, 2**16))
def test_with_one_obstacle_the_shorter_way_round_is_the_shortest_path(obstacle, seed):
    tmap = TrapezoidalMap(BOUNDS, [obstacle], rng=seed)
    pts = free_points(tmap, seed, 3)
    assume(len(pts) >= 2)
    for s, g in itertools.pairwise(pts):
        best = min(length(taut_path(tmap, p.points)) for p in Roadmap(tmap).paths(s, g, k=6))
        assert best == pytest.approx(shortest_path_length(BOUNDS, [obstacle], s, g), rel=1e-9)


@settings(max_examples=30, deadline=None)
@given(st.lists(convex_obstacle(), min_size=1, max_size=4), st.integers(0, 2**16))
def test_detours_inside_a_trapezoid_change_nothing(obstacles, seed):
    tmap = TrapezoidalMap(BOUNDS, obstacles, rng=seed)
    pts = free_points(tmap, seed, 2)
    assume(len(pts) == 2)
    paths = Roadmap(tmap).paths(pts[0], pts[1], k=2)
    assume(paths)
    rng = np.random.default_rng(seed)
    for path in paths:
        curve = [path.points[0]]
        for (a, b), t in zip(itertools.pairwise(path.points), path.trapezoids, strict=True):
            # a point of the piece's own (convex) trapezoid, visited on the way
            c = tmap.trapezoids[t].corners.mean(axis=0)
            w = rng.uniform(0.05, 0.95)
            curve += [w * c + (1 - w) * a, b]
        assert wall_crossings(tmap, curve) == wall_crossings(tmap, path.points)
        assert length(taut_path(tmap, curve)) == pytest.approx(length(taut_path(tmap, path.points)),
                                                               rel=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.lists(convex_obstacle(), min_size=1, max_size=4), st.integers(0, 2**16),
       st.floats(0.0, 1.5))
def test_the_first_stop_over_a_limit_is_the_scan_of_taut_lengths(obstacles, seed, fraction):
    tmap = TrapezoidalMap(BOUNDS, obstacles, rng=seed)
    pts = free_points(tmap, seed, 3)
    assume(len(pts) >= 3)
    paths = Roadmap(tmap).paths(pts[0], pts[1], k=2) + Roadmap(tmap).paths(pts[1], pts[2], k=1)
    assume(paths)
    for path in paths:
        curve = path.points
        stops = list(range(1, len(curve)))
        lengths = taut_lengths(tmap, curve, stops)
        limit = fraction * float(lengths.max())
        over = np.flatnonzero(lengths > limit)
        got = first_taut_over(tmap, curve, stops, limit)
        if len(over):  # the same stop, and its length bit for bit
            assert got == (int(over[0]), float(lengths[over[0]]))
        else:
            assert got is None
    assert first_taut_over(tmap, [(-1.0, -1.0), (0.5, 0.5)], [1], 0.0) is None  # not free
