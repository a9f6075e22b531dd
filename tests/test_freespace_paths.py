"""Roadmap, shortest and optimal end-effector paths, partition (sections 5.2 and 5.3).

Oracles: shapely for freedom of every piece, the visibility graph for the
exact shortest path, and the funnel algorithm for the shortest path inside
one corridor of trapezoids (the optimal path of section 5.3).
"""

from __future__ import annotations

import itertools
import math

import networkx as nx
import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, Polygon

from pfik.freespace import (
    FreePath,
    FreeSpaceError,
    Roadmap,
    TrapezoidalMap,
    VisibilityGraph,
    free_clearance,
    optimal_path,
    partition,
    shortest_path,
    shortest_path_length,
)
from pfik.freespace.optimal_path import path_bounds
from pfik.io import bundled_scenes, load_scene

GRID = 8
BOUNDS = (0.0, 0.0, float(GRID), float(GRID))


@st.composite
def obstacle(draw):
    if draw(st.booleans()):  # grid rectangle: vertical edges, shared x, touching
        x0, y0 = draw(st.integers(-1, GRID - 1)), draw(st.integers(-1, GRID - 1))
        w, h = draw(st.integers(1, 3)), draw(st.integers(1, 3))
        return [(x0, y0), (x0 + w, y0), (x0 + w, y0 + h), (x0, y0 + h)]
    cx, cy = draw(st.floats(0.5, GRID - 0.5)), draw(st.floats(0.5, GRID - 0.5))
    n = draw(st.integers(3, 6))
    radii = draw(st.lists(st.floats(0.3, 1.5), min_size=n, max_size=n))
    ang = (np.arange(n) + 0.25) * 2 * np.pi / n
    return [(cx + r * np.cos(a), cy + r * np.sin(a)) for r, a in zip(radii, ang)]


scenes = st.lists(obstacle(), min_size=1, max_size=6)


def free_points(tmap: TrapezoidalMap, rng: np.random.Generator, n: int) -> np.ndarray:
    pts = rng.uniform(0, GRID, (8 * n, 2))
    return pts[tmap.locate(pts) >= 0][:n]


def assert_free_path(tmap: TrapezoidalMap, path: FreePath, touching: bool = False) -> None:
    """Every piece avoids the closed obstacles and lies in the trapezoid it names.

    With ``touching`` (a taut path, margin 0) pieces may touch obstacles but
    not enter them.
    """
    region = tmap.obstacle_region.buffer(-1e-9) if touching else tmap.obstacle_region
    for (a, b), t in zip(zip(path.points[:-1], path.points[1:]), path.trapezoids):
        piece = LineString([a, b]) if np.any(a != b) else Point(a)
        assert not region.intersects(piece), (a, b)
        assert tmap.trapezoids[t].polygon.buffer(1e-9).covers(piece)
    assert path.length == pytest.approx(np.hypot(*np.diff(path.points, axis=0).T).sum(), rel=1e-12)


# -- the funnel algorithm (Lee and Preparata; "simple stupid funnel") ------------------------
def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def funnel(start, goal, portals) -> np.ndarray:
    """Shortest path from ``start`` to ``goal`` crossing ``portals`` ((left, right) pairs) in order."""
    start, goal = tuple(start), tuple(goal)
    seq = [(start, start), *portals, (goal, goal)]
    apex = left = right = start
    ia = il = ir = 0
    out = [start]
    i = 1
    while i < len(seq):
        pl, pr = seq[i]
        if _cross(apex, right, pr) >= 0:  # the right side tightens
            if apex == right or _cross(apex, left, pr) < 0:
                right, ir = pr, i
            else:  # it crossed the left side: the left point is a corner of the path
                out.append(left)
                apex = right = left
                ia = ir = il
                i = ia + 1
                continue
        if _cross(apex, left, pl) <= 0:  # the left side tightens
            if apex == left or _cross(apex, right, pl) > 0:
                left, il = pl, i
            else:
                out.append(right)
                apex = left = right
                ia = il = ir
                i = ia + 1
                continue
        i += 1
    out.append(goal)
    return np.array(out, dtype=float)


def corridor_portals(tmap: TrapezoidalMap, path: FreePath, margin: float) -> list[tuple] | None:
    """The walls of an x-monotone path as funnel portals, shrunk by ``margin``; else None."""
    lo, hi = path_bounds(path, margin)
    walls = [i for i, k in enumerate(path.kinds) if k == "wall"]
    xs = path.points[walls, 0]
    if not walls or not (np.all(np.diff(xs) > 0) or np.all(np.diff(xs) < 0)):
        return None  # a U-turn inside a trapezoid: not a corridor crossed in one direction
    rightwards = xs[0] == tmap.trapezoids[path.trapezoids[0]].right_x
    out = []
    for i in walls:
        top, bottom = (path.points[i, 0], hi[i]), (path.points[i, 0], lo[i])
        out.append((top, bottom) if rightwards else (bottom, top))
    return out


def staircase_corridor(n_walls: int, seed: int):
    """A channel through n_walls + 1 unit cells whose heights wander: blocks above and below."""
    rng = np.random.default_rng(seed)
    centre = np.cumsum(rng.uniform(-0.6, 0.6, n_walls + 1))
    half = rng.uniform(0.5, 1.0, n_walls + 1)
    lo, hi = centre - half, centre + half
    ymin, ymax = float(lo.min()) - 1, float(hi.max()) + 1
    obstacles = []
    for i in range(n_walls + 1):
        obstacles.append([(i, ymin), (i + 1, ymin), (i + 1, lo[i]), (i, lo[i])])
        obstacles.append([(i, hi[i]), (i + 1, hi[i]), (i + 1, ymax), (i, ymax)])
    bounds = (0.0, ymin, float(n_walls + 1), ymax)
    return bounds, obstacles, (0.5, centre[0]), (n_walls + 0.5, centre[-1])


# -- roadmap -------------------------------------------------------------------------------------
def test_roadmap_graph_structure():
    scene = load_scene("cluttered")
    tmap = TrapezoidalMap(scene.bounds, scene.obstacles, rng=0)
    rm = Roadmap(tmap)
    g = rm.graph
    n, w = len(tmap.trapezoids), len(tmap.walls)
    assert g.number_of_nodes() == n + w and g.number_of_edges() == 2 * w
    for i, t in enumerate(tmap.trapezoids):
        assert g.nodes[rm.centre_node(i)]["kind"] == "centre"
        np.testing.assert_array_equal(g.nodes[i]["pos"], t.centre)
    for wall in tmap.walls:
        node = rm.wall_node(wall.id)
        assert g.nodes[node]["kind"] == "wall"
        np.testing.assert_array_equal(g.nodes[node]["pos"], wall.midpoint)
        assert set(g.neighbors(node)) == {wall.left, wall.right}
    for u, v, d in g.edges(data=True):
        assert d["length"] == pytest.approx(math.dist(g.nodes[u]["pos"], g.nodes[v]["pos"]))
    # components of the graph are the map's components
    comps = sorted(sorted(c for c in comp if c < n) for comp in nx.connected_components(g))
    assert comps == sorted(sorted(c) for c in tmap.components)


def test_same_trapezoid_gives_the_straight_segment():
    tmap = TrapezoidalMap((0, 0, 4, 4), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=0)
    paths = Roadmap(tmap).paths((0.2, 0.3), (0.8, 3.5), k=4)
    assert len(paths) == 1
    np.testing.assert_array_equal(paths[0].points, [[0.2, 0.3], [0.8, 3.5]])
    assert paths[0].trapezoids == (0,) and paths[0].length == pytest.approx(math.hypot(0.6, 3.2))


def test_box_paths_known_values():
    tmap = TrapezoidalMap((0, 0, 4, 4), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=0)
    rm = Roadmap(tmap)
    over, under = rm.paths((0.5, 1.5), (3.5, 0.5), k=5)
    # start -> centre (0.5, 2) -> wall (1, 3) -> centre (1.5, 3) -> wall (2, 3) -> centre (3, 2)
    np.testing.assert_allclose(over.points, [[0.5, 1.5], [0.5, 2], [1, 3], [1.5, 3], [2, 3],
                                             [3, 2], [3.5, 0.5]])
    assert over.kinds == ("start", "centre", "wall", "centre", "wall", "centre", "goal")
    assert over.trapezoids == (0, 0, 2, 2, 3, 3)
    np.testing.assert_allclose(over.y_limits[1:-1], [[0, 4], [2, 4], [2, 4], [2, 4], [0, 4]])
    assert over.length == pytest.approx(
        0.5 + math.hypot(0.5, 1) + 0.5 + 0.5 + math.hypot(1, 1) + math.hypot(0.5, 1.5))
    assert under.trapezoids == (0, 0, 1, 1, 3, 3) and under.length > over.length
    np.testing.assert_allclose(under.points[2:5], [[1, 0.5], [1.5, 0.5], [2, 0.5]])
    assert rm.shortest_path((0.5, 1.5), (3.5, 0.5)).length == over.length


@settings(max_examples=40)
@given(scenes, st.integers(0, 2**16))
def test_paths_are_free_sorted_and_start_with_the_graph_shortest(obstacles, seed):
    tmap = TrapezoidalMap(BOUNDS, obstacles, rng=seed)
    rm = Roadmap(tmap)
    pts = free_points(tmap, np.random.default_rng(seed), 6)
    assume(len(pts) >= 2)
    for s, g in itertools.pairwise(pts):
        paths = rm.paths(s, g, k=4)
        if not tmap.connected(s, g):
            assert paths == [] and math.isinf(shortest_path_length(BOUNDS, obstacles, s, g))
            continue
        assert paths
        lengths = [p.length for p in paths]
        assert lengths == sorted(lengths)
        exact = shortest_path_length(BOUNDS, obstacles, s, g)
        for p in paths:
            assert_free_path(tmap, p)
            np.testing.assert_array_equal(p.points[0], s)
            np.testing.assert_array_equal(p.points[-1], g)
            assert p.length >= exact - 1e-9
        # the first is the shortest roadmap path (networkx's Dijkstra on a copy with the ends)
        if len(paths[0].points) > 2:
            g2 = rm.graph.copy()
            ts, tg = tmap.locate(tuple(s)).id, tmap.locate(tuple(g)).id
            g2.add_edge("s", ts, length=math.dist(s, g2.nodes[ts]["pos"]))
            g2.add_edge(tg, "g", length=math.dist(g, g2.nodes[tg]["pos"]))
            assert paths[0].length == pytest.approx(
                nx.dijkstra_path_length(g2, "s", "g", weight="length"), rel=1e-12)
        assert "start" not in rm.graph and "goal" not in rm.graph  # the roadmap is left as it was


def _winding(loop: np.ndarray, p) -> float:
    """Winding number by summing the turning angle seen from ``p``."""
    v = loop - np.asarray(p)
    ang = np.arctan2(v[:, 1], v[:, 0])
    d = np.diff(np.append(ang, ang[0]))
    return float(np.round(np.sum((d + np.pi) % (2 * np.pi) - np.pi) / (2 * np.pi)))


def test_alternatives_go_round_obstacles_differently():
    boxes = [[(1, 1), (2, 1), (2, 3), (1, 3)], [(3.5, 1.5), (4.5, 1.5), (4.5, 2.5), (3.5, 2.5)]]
    tmap = TrapezoidalMap((0, 0, 6, 4), boxes, rng=0)
    rm = Roadmap(tmap)
    every = rm.paths((0.5, 2), (5.5, 2), k=30)
    assert len(every) == 4  # above or below each of the two boxes
    distinct = rm.paths((0.5, 2), (5.5, 2), k=30, distinct=True)
    assert [p.length for p in distinct] == [p.length for p in every]
    inside = [(1.5, 2), (4, 2)]
    for i in range(len(every)):
        for j in range(i):
            loop = np.vstack([every[i].points, every[j].points[::-1]])
            assert any(_winding(loop, c) != 0 for c in inside)
    opts = [optimal_path(tmap, p, margin=0.05).points for p in every]
    for i in range(len(opts)):
        for j in range(i):
            assert not np.allclose(opts[i], opts[j])


def test_no_path_is_an_empty_result():
    scene = load_scene("walled_goal")
    tmap = TrapezoidalMap(scene.bounds, scene.obstacles, rng=0)
    rm = Roadmap(tmap)
    assert rm.paths(scene.chain.base, scene.goal.center) == []
    assert rm.shortest_path(scene.chain.base, scene.goal.center) is None
    assert shortest_path(scene.bounds, scene.obstacles, scene.chain.base, scene.goal.center) is None


@pytest.mark.parametrize("name", [n for n in bundled_scenes() if n != "walled_goal"])
def test_bundled_scene_paths(name):
    scene = load_scene(name)
    tmap = TrapezoidalMap(scene.bounds, scene.obstacles, rng=1)
    start = scene.chain.end_effector(scene.initial)
    paths = Roadmap(tmap).paths(start, scene.goal.center, k=3)
    assert paths
    exact = shortest_path_length(scene.bounds, scene.obstacles, start, scene.goal.center)
    for p in paths:
        assert_free_path(tmap, p)
        opt = optimal_path(tmap, p, margin=0.02)
        assert_free_path(tmap, opt)
        assert exact - 1e-9 <= opt.length <= p.length + 1e-12


def test_bad_points_are_named():
    tmap = TrapezoidalMap((0, 0, 4, 4), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=0)
    rm = Roadmap(tmap)
    with pytest.raises(FreeSpaceError, match=r"^start: point \[1.5, 1.5\] lies inside an obstacle"):
        rm.paths((1.5, 1.5), (3, 3))
    with pytest.raises(FreeSpaceError, match=r"^goal: point \[2.0, 1.5\] lies inside an obstacle "
                       r"\(or on its boundary\)"):
        rm.paths((0.5, 0.5), (2.0, 1.5))
    with pytest.raises(FreeSpaceError, match=r"^goal: point \[5.0, 1.0\] is outside the environment "
                       r"bounds \[0.0, 0.0, 4.0, 4.0\]"):
        rm.paths((0.5, 0.5), (5, 1))
    with pytest.raises(FreeSpaceError, match=r"^start: expected a point \(x, y\) of shape \(2,\)"):
        rm.paths((0.5, 0.5, 1), (3, 3))
    with pytest.raises(FreeSpaceError, match=r"^k: expected an integer >= 1, got 0"):
        rm.paths((0.5, 0.5), (3, 3), k=0)
    with pytest.raises(FreeSpaceError, match=r"^tmap: expected a TrapezoidalMap, got list"):
        Roadmap([])
    obstacles = [[(1, 1), (2, 1), (2, 2), (1, 2)]]
    with pytest.raises(FreeSpaceError, match=r"^start: point \[1.0, 1.5\] lies inside an obstacle"):
        shortest_path((0, 0, 4, 4), obstacles, (1.0, 1.5), (3, 3))
    with pytest.raises(FreeSpaceError, match=r"^goal: point \[-1.0, 0.0\] is outside"):
        shortest_path_length((0, 0, 4, 4), obstacles, (0.5, 0.5), (-1, 0))


# -- optimal path (section 5.3) ------------------------------------------------------------------
@settings(max_examples=40)
@given(scenes, st.integers(0, 2**16), st.sampled_from([0.0, 0.01, 0.05]))
def test_optimal_path_is_free_shorter_and_matches_the_funnel(obstacles, seed, margin):
    tmap = TrapezoidalMap(BOUNDS, obstacles, rng=seed)
    rm = Roadmap(tmap)
    pts = free_points(tmap, np.random.default_rng(seed + 1), 6)
    assume(len(pts) >= 2)
    for s, g in itertools.pairwise(pts):
        paths = rm.paths(s, g, k=2)
        exact = shortest_path_length(BOUNDS, obstacles, s, g) if paths else math.inf
        for p in paths:
            opt = optimal_path(tmap, p, margin=margin)
            assert_free_path(tmap, opt, touching=margin == 0.0)
            # the same walls, each vertex at its x within its margin-shrunk limits
            kept = [i for i, k in enumerate(p.kinds) if k != "centre"]
            assert [k for k in opt.kinds if k != "centre"] == [p.kinds[i] for i in kept]
            assert set(opt.nodes) <= set(p.nodes)
            idx = [p.nodes.index(n) for n in opt.nodes]
            np.testing.assert_array_equal(opt.points[:, 0], p.points[idx, 0])
            lo, hi = path_bounds(p, margin)
            assert np.all(opt.points[:, 1] >= lo[idx]) and np.all(opt.points[:, 1] <= hi[idx])
            assert opt.length <= p.length * (1 + 1e-12)
            # locally optimal: no single vertex can slide within its limits to shorten it
            olo, ohi = path_bounds(opt, margin)
            for i in range(1, len(opt.points) - 1):
                for y_new in (olo[i], ohi[i], opt.points[i, 1] + 1e-4, opt.points[i, 1] - 1e-4):
                    if olo[i] <= y_new <= ohi[i]:
                        moved = opt.points.copy()
                        moved[i, 1] = y_new
                        assert np.hypot(*np.diff(moved, axis=0).T).sum() >= opt.length - 1e-12
            assert opt.length >= math.dist(s, g) * (1 - 1e-12)
            assert opt.length >= exact * (1 - 1e-9)
            portals = corridor_portals(tmap, p, margin)
            if portals is not None:  # crossed in one direction: the funnel is exact
                ref = funnel(s, g, portals)
                ref_len = np.hypot(*np.diff(ref, axis=0).T).sum()
                assert opt.length == pytest.approx(ref_len, rel=1e-6)


@pytest.mark.parametrize("margin", [0.0, 0.02, 0.1])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_optimal_path_in_a_50_wall_corridor_matches_the_funnel(margin, seed):
    bounds, obstacles, start, goal = staircase_corridor(50, seed)
    tmap = TrapezoidalMap(bounds, obstacles, rng=seed)
    paths = Roadmap(tmap).paths(start, goal, k=3)
    assert len(paths) == 1  # a corridor: one way through
    path = paths[0]
    assert path.kinds.count("wall") == 50
    opt = optimal_path(tmap, path, margin=margin)
    assert_free_path(tmap, opt, touching=margin == 0.0)
    ref = funnel(start, goal, corridor_portals(tmap, path, margin))
    ref_len = np.hypot(*np.diff(ref, axis=0).T).sum()
    assert opt.length == pytest.approx(ref_len, rel=1e-6)
    if margin == 0.0:  # the corridor's taut string is the global shortest path
        assert opt.length == pytest.approx(shortest_path_length(bounds, obstacles, start, goal),
                                           rel=1e-6)
    # the taut path bends only at the ends of walls (where margin puts it)
    assert opt.kinds == ("start", *["wall"] * 50, "goal")  # no centre: it never turns back
    lo, hi = path_bounds(opt, margin)
    walls = [i for i, k in enumerate(opt.kinds) if k == "wall"]
    d1 = np.diff(opt.points, axis=0)
    turn = d1[:-1, 0] * d1[1:, 1] - d1[:-1, 1] * d1[1:, 0]
    for i in np.flatnonzero(np.abs(turn) > 1e-6) + 1:
        assert i in walls and min(abs(opt.points[i, 1] - lo[i]), abs(opt.points[i, 1] - hi[i])) < 1e-6


def test_optimal_path_known_box_and_errors():
    tmap = TrapezoidalMap((0, 0, 4, 4), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=0)
    over, under = Roadmap(tmap).paths((0.5, 1.5), (3.5, 0.5))
    # over the box: round its corners (1, 2) and (2, 2); under it: (1, 1) and (2, 1)
    opt = optimal_path(tmap, over, margin=0.0)
    np.testing.assert_allclose(opt.points, [[0.5, 1.5], [1, 2], [2, 2], [3.5, 0.5]])
    assert opt.kinds == ("start", "wall", "wall", "goal") and opt.trapezoids == (0, 2, 3)
    assert opt.length == pytest.approx(math.hypot(0.5, 0.5) + 1 + math.hypot(1.5, 1.5))
    opt = optimal_path(tmap, under, margin=0.0)  # round (1, 1), then passing under (2, 1)
    assert opt.length == pytest.approx(math.hypot(0.5, 0.5) + math.hypot(2.5, 0.5))
    opt_m = optimal_path(tmap, under, margin=0.1)
    assert opt_m.length > opt.length
    np.testing.assert_allclose(opt_m.points[1], [1, 0.9])  # 0.1 below the corner
    np.testing.assert_allclose(opt_m.points[2], [2, 0.9 - 0.4 / 2.5])  # on the line to the goal
    with pytest.raises(FreeSpaceError, match=r"^margin: expected a finite clearance >= 0 \(scene "
                       r"units\), got -0.1"):
        optimal_path(tmap, under, margin=-0.1)
    with pytest.raises(FreeSpaceError, match=r"^path: expected a FreePath, got ndarray"):
        optimal_path(tmap, under.points)
    small = TrapezoidalMap((0, 0, 1, 1), [])
    with pytest.raises(FreeSpaceError, match=r"^path: its trapezoids .* are not all in the map"):
        optimal_path(small, under)


def test_start_on_the_centre_vertical_is_handled():
    # the start has the x of its trapezoid's centre: a vertical first piece
    tmap = TrapezoidalMap((0, 0, 4, 4), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=0)
    path = Roadmap(tmap).paths((0.5, 1.5), (3.5, 1.5))[0]
    assert path.points[1, 0] == path.points[0, 0]
    opt = optimal_path(tmap, path, margin=0.0)
    exact = shortest_path_length((0, 0, 4, 4), [[(1, 1), (2, 1), (2, 2), (1, 2)]], (0.5, 1.5),
                                 (3.5, 1.5))
    assert opt.length == pytest.approx(exact, rel=1e-9)


# -- partition -------------------------------------------------------------------------------------
polylines = st.lists(st.tuples(st.floats(-10, 10), st.floats(-10, 10)), min_size=1, max_size=8)


@settings(max_examples=100)
@given(polylines, st.floats(1e-3, 5.0))
def test_partition_spacing_ends_and_vertices(pts, spacing):
    pts = np.array(pts, dtype=float)
    out = partition(pts, spacing)
    np.testing.assert_array_equal(out[0], pts[0])
    np.testing.assert_array_equal(out[-1], pts[-1])
    steps = np.hypot(*np.diff(out, axis=0).T)
    assert np.all(steps <= spacing)
    assert np.all(steps > 0)
    # the path's vertices are all among the targets, in order, and the targets lie on the path
    j = 0
    for v in pts:
        while not np.array_equal(out[j], v) and j < len(out) - 1:
            j += 1
        np.testing.assert_array_equal(out[j], v)
    if len(pts) > 1 and np.any(pts[1:] != pts[:-1]):
        line = LineString(pts)
        assert max(line.distance(Point(p)) for p in out) < 1e-9
    # the fewest pieces that respect the spacing, up to one extra where rounding bit
    lengths = np.hypot(*np.diff(pts, axis=0).T)
    need = sum(math.ceil(d / spacing) for d in lengths if d > 0)
    assert need <= len(out) - 1 <= need + np.count_nonzero(lengths)


def test_partition_known_values_and_errors():
    out = partition([(0, 0), (1, 0)], 0.5)
    np.testing.assert_array_equal(out, [[0, 0], [0.5, 0], [1, 0]])
    assert partition([(2, 3)], 0.1).tolist() == [[2.0, 3.0]]
    assert partition([(0, 0), (0, 0), (0, 1)], 2).tolist() == [[0.0, 0.0], [0.0, 1.0]]
    tmap = TrapezoidalMap((0, 0, 4, 4), [], rng=0)
    p = Roadmap(tmap).paths((0, 0), (0, 4))[0]  # along B's left side: free
    np.testing.assert_array_equal(partition(p, 1.0), np.linspace([0, 0], [0, 4], 5))
    # 0.6 and 0.8 are not floats: a fifth of (3, 4) is a hair longer than 1, so six pieces
    assert len(partition([(0, 0), (3, 4)], 1.0)) == 7
    with pytest.raises(FreeSpaceError, match=r"^spacing: expected a finite distance > 0 \(scene "
                       r"units\), got 0"):
        partition([(0, 0), (1, 0)], 0)
    with pytest.raises(FreeSpaceError, match=r"^spacing: expected a finite distance > 0"):
        partition([(0, 0), (1, 0)], float("nan"))
    with pytest.raises(FreeSpaceError, match=r"^points: expected an \(m, 2\) array with m >= 1, "
                       r"got shape \(0,\)"):
        partition([], 1.0)
    with pytest.raises(FreeSpaceError, match=r"^points: expected finite coordinates"):
        partition([(0, 0), (np.inf, 0)], 1.0)


@settings(max_examples=100)
@given(polylines, st.floats(1e-2, 2.0), st.floats(1.0, 4.0),
       st.lists(st.floats(0.0, 3.0), min_size=1, max_size=5))
def test_thinned_partition_keeps_some_even_targets(pts, spacing, factor, levels):
    """Thinned targets: a subset of the even ones, with every vertex, the ends, and steps
    within max(spacing, the smallest clearance on the way) and factor * spacing."""
    pts = np.array(pts, dtype=float)

    def room(p):  # a clearance that changes along the path (piecewise constant in x)
        return np.asarray(levels)[np.floor(np.abs(p[:, 0])).astype(int) % len(levels)]

    even = partition(pts, spacing)
    out = partition(pts, spacing, open_factor=factor, clearance=room)
    np.testing.assert_array_equal(out[0], even[0])
    np.testing.assert_array_equal(out[-1], even[-1])
    index = [0]  # where each target is among the even ones (a path may pass a point twice)
    for q in out[1:]:
        index.append(index[-1] + 1 + int(np.flatnonzero(np.all(even[index[-1] + 1:] == q,
                                                              axis=1))[0]))
    assert set(index) >= {0, len(even) - 1}
    for v in pts:
        assert np.any(np.all(out == v, axis=1))
    c = room(even)
    for i, j in itertools.pairwise(index):
        step = float(np.hypot(*(even[j] - even[i])))
        assert step <= factor * spacing * (1 + 1e-12)
        assert step <= max(spacing, c[i:j + 1].min())
    if factor == 1.0:
        np.testing.assert_array_equal(out, even)


def test_thinned_partition_known_values_and_errors():
    line = [(0, 0), (2, 0)]
    wide = lambda p: np.full(len(p), 10.0)  # noqa: E731
    # in the open, every fourth even target at open_factor 4; near walls, every one
    np.testing.assert_allclose(partition(line, 0.25, open_factor=4.0, clearance=wide),
                               [[0, 0], [1, 0], [2, 0]])
    tight = lambda p: np.full(len(p), 0.1)  # noqa: E731
    np.testing.assert_array_equal(partition(line, 0.25, open_factor=4.0, clearance=tight),
                                  partition(line, 0.25))
    # room grows along the path: the targets spread out where it does
    out = partition(line, 0.25, open_factor=4.0, clearance=lambda p: p[:, 0] / 2)
    assert np.all(np.diff(np.diff(out[:, 0])) >= -1e-12)
    with pytest.raises(FreeSpaceError, match=r"^open_factor: expected a finite factor >= 1, "
                       r"got 0.5"):
        partition(line, 0.25, open_factor=0.5, clearance=wide)
    with pytest.raises(FreeSpaceError, match=r"^clearance: expected a clearance function with "
                       r"open_factor > 1, got None"):
        partition(line, 0.25, open_factor=2.0)
    with pytest.raises(FreeSpaceError, match=r"^clearance: expected one distance \(scene units, "
                       r"not NaN\) for each of the 9 points, got shape \(3,\)$"):
        partition(line, 0.25, open_factor=2.0, clearance=lambda p: np.ones(3))
    with pytest.raises(FreeSpaceError, match=r"of the 9 points, got shape \(9,\) with NaN$"):
        partition(line, 0.25, open_factor=2.0, clearance=lambda p: np.full(len(p), np.nan))
    with pytest.raises(FreeSpaceError, match=r"of the 9 points, got values that are not numbers$"):
        partition(line, 0.25, open_factor=2.0, clearance=lambda p: ["wide"] * len(p))


def test_free_clearance_against_the_obstacles_and_walls():
    tmap = TrapezoidalMap((0, 0, 4, 4), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=0)
    room = free_clearance(tmap.free_space)
    pts = np.array([(3.0, 3.0), (0.5, 1.5), (1.5, 1.5), (1.0, 1.0), (3.5, 0.2)])
    # nearest wall of B, the obstacle's left side, inside the obstacle, its corner, B's floor
    np.testing.assert_allclose(room(pts), [1.0, 0.5, 0.0, 0.0, 0.2])
    # cross-check with shapely's distances to the obstacle and to B's border, one by one
    rng = np.random.default_rng(0)
    free = rng.uniform(0, 4, (200, 2))
    free = free[[not Polygon([(1, 1), (2, 1), (2, 2), (1, 2)]).intersects(Point(q)) for q in free]]
    expect = [min(Polygon([(1, 1), (2, 1), (2, 2), (1, 2)]).distance(Point(q)),
                  q[0], q[1], 4 - q[0], 4 - q[1]) for q in free]
    np.testing.assert_allclose(room(free), expect, atol=1e-12)


# -- the exact shortest path ------------------------------------------------------------------------
def test_shortest_path_known_values():
    square = [[(1, 1), (3, 1), (3, 3), (1, 3)]]
    b = (0, 0, 4, 4)
    assert shortest_path_length(b, square, (0.5, 2.5), (3.5, 2.5)) == pytest.approx(2 + math.sqrt(2))
    assert shortest_path_length(b, square, (0.5, 0.5), (3.5, 0.5)) == pytest.approx(3.0)  # straight
    assert shortest_path_length(b, square, (0, 0), (4, 4)) == pytest.approx(2 * math.sqrt(10))
    path = shortest_path(b, square, (0, 0), (4, 4))  # round either of two corners
    assert len(path) == 3 and tuple(path[1]) in {(1.0, 3.0), (3.0, 1.0)}
    # along an edge of the obstacle (touching it) from corner to corner: not free, an error
    with pytest.raises(FreeSpaceError, match=r"^start: point"):
        shortest_path_length(b, square, (1, 1), (3, 1))
    assert shortest_path_length(b, [], (0, 0), (3, 4)) == pytest.approx(5.0)


def test_shortest_path_never_passes_between_obstacles_touching_at_a_point():
    # two squares meeting at the corner (2, 2): the straight line through it is not free
    touching = [[(1, 1), (2, 1), (2, 2), (1, 2)], [(2, 2), (3, 2), (3, 3), (2, 3)]]
    b = (0, 0, 4, 4)
    s, g = (1.5, 2.5), (2.5, 1.5)
    d = shortest_path_length(b, touching, s, g)
    assert d == pytest.approx(2 + math.sqrt(2))  # round either square
    assert shortest_path_length(b, touching[:1], s, g) == pytest.approx(math.sqrt(2))  # one alone
    tmap = TrapezoidalMap(b, touching, rng=0)
    assert tmap.connected(s, g)
    paths = Roadmap(tmap).paths(s, g)
    assert min(optimal_path(tmap, p, margin=0.0).length for p in paths) >= d
    # a point-touch on the boundary between two free pockets keeps them apart
    ring = [[(1, 1), (2, 1), (2, 2), (1, 2)], [(2, 2), (3, 2), (3, 3), (2, 3)],
            [(2, 0), (3, 0), (3, 1), (2, 1)], [(3, 1), (4, 1), (4, 2), (3, 2)]]
    assert math.isinf(shortest_path_length(b, ring, (2.5, 1.5), (0.5, 3.5)))
    assert not TrapezoidalMap(b, ring).connected((2.5, 1.5), (0.5, 3.5))


def test_turning_back_keeps_the_centre_x():
    # Round the left end of a wall: the path enters the strip left of it and
    # turns back; as in section 5.3 the turning vertex keeps its trapezoid
    # centre's x, so the result is longer than the exact shortest path.
    tmap = TrapezoidalMap((0, 0, 4, 4), [[(1, 1.9), (4, 1.9), (4, 2.1), (1, 2.1)]], rng=0)
    s, g = (2.5, 3), (2.5, 1)
    (path,) = Roadmap(tmap).paths(s, g)
    opt = optimal_path(tmap, path, margin=0.0)
    assert "centre" in opt.kinds
    turn = opt.points[opt.kinds.index("centre")]
    assert turn[0] == pytest.approx(0.5) and turn[1] == pytest.approx(2.0)
    exact = shortest_path_length((0, 0, 4, 4), [[(1, 1.9), (4, 1.9), (4, 2.1), (1, 2.1)]], s, g)
    assert exact == pytest.approx(2 * math.hypot(1.5, 0.9) + 0.2)
    assert opt.length == pytest.approx(2 * math.hypot(2, 1), rel=1e-9) and opt.length > exact


@settings(max_examples=30)
@given(scenes, st.integers(0, 2**16))
def test_shortest_path_is_free_symmetric_and_a_lower_bound(obstacles, seed):
    vg = VisibilityGraph(BOUNDS, obstacles)
    tmap = TrapezoidalMap(BOUNDS, obstacles, rng=seed)
    pts = free_points(tmap, np.random.default_rng(seed), 4)
    assume(len(pts) >= 2)
    closed = vg.free_space.buffer(1e-9)
    for s, g in itertools.pairwise(pts):
        path = vg.shortest_path(s, g)
        if path is None:
            assert not tmap.connected(s, g)
            continue
        assert tmap.connected(s, g)
        assert closed.covers(LineString(path))  # it may touch corners, never cross obstacles
        d = vg.shortest_path_length(s, g)
        assert d == pytest.approx(vg.shortest_path_length(g, s), rel=1e-12)
        assert d >= math.dist(s, g) * (1 - 1e-12)
        rm_len = min(optimal_path(tmap, p, margin=0.0).length for p in Roadmap(tmap).paths(s, g, k=3))
        assert d <= rm_len * (1 + 1e-9)


def test_polygon_inputs_are_accepted():
    poly = Polygon([(1, 1), (2, 1), (2, 2), (1, 2)])
    a = TrapezoidalMap((0, 0, 3, 3), [poly])
    b = TrapezoidalMap((0, 0, 3, 3), [np.array(poly.exterior.coords[:-1])])
    np.testing.assert_array_equal(a.corners, b.corners)
    assert shapely.equals(a.free_space, b.free_space)
