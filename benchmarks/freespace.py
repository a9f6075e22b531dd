"""Free space (issue 5): building and querying the trapezoidal map, and the optimal path.

For 100, 1,000 and 10,000 obstacle edges (random non-overlapping polygons,
ten edges each, one per cell of a square grid) time:

* building :class:`pfik.freespace.TrapezoidalMap` (merge, clip, randomized
  incremental construction with its search structure, free trapezoids,
  walls, components) -- median of several builds with different seeds. The
  builds of all sizes take turns (one round: a few small builds, then one of
  each larger size), so the growth from 1,000 to 10,000 edges compares
  builds made under the same load of the shared machine; each build starts
  after a full garbage collection;
* point location: one point per call (the search-structure walk in Python)
  and a batch of 100,000 points (the vectorised walk), per point.

The reference, in the same run, is matplotlib's C++ ``TrapezoidMapTriFinder``
(the same algorithm) on a Delaunay triangulation with about the same number of
edges. The answers are checked: pfik against shapely on the query points, and
matplotlib's triangles against the points' barycentric coordinates.

Also: the optimal path of section 5.3 through a 50-wall corridor (the
staircase channel of the tests) and the roadmap's k = 5 shortest paths in the
10,000-edge map.

Targets (issue 5): 10,000 edges built in at most 1 s; growth from 1,000 to
10,000 edges at most 14 times (n log n); point location median at most
20 us; optimal path for a 50-wall corridor at most 5 ms; peak memory of the
10,000-edge map at most 200 MB.

``--quick`` uses 100 and 1,000 edges, fewer repetitions.
"""

from __future__ import annotations

import gc
import os
import sys
import time
from pathlib import Path

import numpy as np
import shapely

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

from _harness import Table, median, peak_memory_mb
from matplotlib.tri import TrapezoidMapTriFinder, Triangulation
from test_freespace_paths import staircase_corridor  # the channel the tests check with the funnel

from pfik.freespace import Roadmap, TrapezoidalMap, optimal_path


def random_polygons(n_edges: int, seed: int = 0, k: int = 10) -> tuple[tuple, list[np.ndarray]]:
    """About ``n_edges`` edges: star-shaped ``k``-gons, one per cell of a grid, disjoint."""
    rng = np.random.default_rng(seed)
    m = max(1, n_edges // k)
    g = int(np.ceil(np.sqrt(m)))
    obstacles = []
    for i in range(m):
        cx, cy = (i % g) + 0.5, (i // g) + 0.5
        ang = (np.arange(k) + rng.uniform(0, 0.8, k)) * 2 * np.pi / k
        r = rng.uniform(0.2, 0.45, k)
        obstacles.append(np.column_stack([cx + r * np.cos(ang), cy + r * np.sin(ang)]))
    return (0.0, 0.0, float(g), float(g)), obstacles


def triangulation_with_edges(n_edges: int, seed: int = 0) -> Triangulation:
    """A Delaunay triangulation of random points with about ``n_edges`` edges (~3 per point)."""
    rng = np.random.default_rng(seed)
    n = max(4, n_edges // 3)
    for _ in range(20):
        pts = rng.uniform(0, 1, (n, 2))
        tri = Triangulation(pts[:, 0], pts[:, 1])
        e = len(tri.edges)
        if abs(e - n_edges) <= 0.02 * n_edges + 3:
            return tri
        n = max(4, round(n * n_edges / e))
    return tri


def per_call_us(fn, args: list) -> tuple[float, float]:
    """Median wall-clock and CPU time of one call ``fn(a)`` over the arguments, microseconds."""
    wall, cpu = [], []
    for a in args:
        t0, c0 = time.perf_counter(), time.process_time()
        fn(a)
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return 1e6 * median(wall), 1e6 * median(cpu)


def interleaved_builds(scenes: dict[int, tuple], rounds: int,
                       per_round: dict[int, int]) -> dict[int, tuple[float, float]]:
    """Median wall-clock and CPU seconds of a map build for every scene, sizes taking turns.

    Every round builds each scene ``per_round[n]`` times (a new seed each
    time), so a change of the machine's load during the run shifts all sizes
    alike instead of one of them. One warm-up build per size comes first.
    Each build starts after a full garbage collection, so that it pays for
    the collection of its own objects (included in its time) and not for
    the objects of earlier builds and of the rest of the benchmark.
    """
    wall: dict[int, list[float]] = {n: [] for n in scenes}
    cpu: dict[int, list[float]] = {n: [] for n in scenes}
    seed = 1000
    for bounds, obstacles in scenes.values():
        TrapezoidalMap(bounds, obstacles, rng=0)
    for _ in range(rounds):
        for n, (bounds, obstacles) in scenes.items():
            for _ in range(per_round[n]):
                seed += 1
                gc.collect()
                t0, c0 = time.perf_counter(), time.process_time()
                TrapezoidalMap(bounds, obstacles, rng=seed)
                wall[n].append(time.perf_counter() - t0)
                cpu[n].append(time.process_time() - c0)
    return {n: (median(wall[n]), median(cpu[n])) for n in scenes}


def timed(fn, repeat: int) -> tuple[float, float]:
    """Median wall-clock and CPU seconds of ``fn()`` over ``repeat`` calls (after a warm-up)."""
    fn()
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return median(wall), median(cpu)


def main(quick: bool = False) -> None:
    sizes = (100, 1000) if quick else (100, 1000, 10_000)
    builds = 3 if quick else 9
    load_before = os.getloadavg()[0]
    table = Table("freespace", "Free space: trapezoidal map build and point location (pfik vs matplotlib)",
                  quick=quick)
    rng = np.random.default_rng(1)
    scenes = {n: random_polygons(n) for n in sizes}
    # small builds are cheap: more of them per round for a steadier median
    per_round = {n: max(1, min(10, 10_000 // n // 2)) for n in sizes}
    build = interleaved_builds(scenes, builds, per_round)
    maps = {}
    for n in sizes:
        bounds, obstacles = scenes[n]
        tmap = maps[n] = TrapezoidalMap(bounds, obstacles, rng=0)
        # point location: single points and a batch; answers checked against shapely
        single = [tuple(p) for p in rng.uniform(bounds[:2], bounds[2:], (2000, 2)).tolist()]
        batch = rng.uniform(bounds[:2], bounds[2:], (100_000, 2))
        one_us, one_cpu_us = per_call_us(tmap.locate, single)
        batch_s, _ = timed(lambda: tmap.locate(batch), 3 if quick else 5)
        ids = tmap.locate(batch[:5000])
        oracle = ~shapely.intersects(tmap.obstacle_region, shapely.points(batch[:5000]))
        agree = bool(np.array_equal(ids >= 0, oracle))
        # matplotlib's C++ trapezoid map on a triangulation with as many edges
        tri = triangulation_with_edges(tmap.n_segments)
        mpl_build, mpl_build_cpu = timed(lambda: TrapezoidMapTriFinder(tri), builds)
        finder = TrapezoidMapTriFinder(tri)
        q = rng.uniform(0, 1, (100_000, 2))
        mpl_batch, _ = timed(lambda: finder(q[:, 0], q[:, 1]), 3 if quick else 5)
        mpl_one, _ = per_call_us(lambda p: finder(np.array([p[0]]), np.array([p[1]])),
                                 [tuple(p) for p in q[:2000].tolist()])
        found = finder(q[:2000, 0], q[:2000, 1])
        mpl_ok = _check_triangles(tri, q[:2000], found)
        table.add(edges=tmap.n_segments, free_trapezoids=len(tmap.trapezoids),
                  dag_depth=tmap.decomposition.depth(),
                  build_ms=1e3 * build[n][0], build_cpu_ms=1e3 * build[n][1],
                  mpl_edges=len(tri.edges), mpl_build_ms=1e3 * mpl_build,
                  mpl_build_cpu_ms=1e3 * mpl_build_cpu,
                  locate_one_us=one_us, locate_one_cpu_us=one_cpu_us, mpl_locate_one_us=mpl_one,
                  locate_batch_us=1e6 * batch_s / len(batch), mpl_batch_us=1e6 * mpl_batch / len(q),
                  agree=agree and mpl_ok)
        last_one = (one_us, one_cpu_us)

    big = sizes[-1]
    tmap = maps[big]
    _, peak = peak_memory_mb(lambda: TrapezoidalMap(*random_polygons(big), rng=0))
    ref = 1000 if big == 10_000 else 100
    growth = build[big][0] / build[ref][0]
    growth_cpu = build[big][1] / build[ref][1]
    # the optimal path through a 50-wall corridor
    bounds, obstacles, start, goal = staircase_corridor(50, seed=3)
    cmap = TrapezoidalMap(bounds, obstacles, rng=0)
    (path,) = Roadmap(cmap).paths(start, goal)
    opt_s, opt_cpu = timed(lambda: optimal_path(cmap, path, margin=0.02), 10 if quick else 50)
    opt0 = optimal_path(cmap, path, margin=0.0)
    # the roadmap, and paths corner to corner
    notes_paths = []
    for n, k in ((1000, 5), (big, 1)):
        m = maps[n]
        t0 = time.perf_counter()
        rm = Roadmap(m)
        rm_ms = 1e3 * (time.perf_counter() - t0)
        b = m.bounds
        pts = np.random.default_rng(2).uniform(b[:2], b[2:], (200, 2))
        pts = pts[m.locate(pts) >= 0]
        far = (pts[np.argmin(pts.sum(axis=1))], pts[np.argmax(pts.sum(axis=1))])
        p_s, _ = timed(lambda rm=rm, far=far, k=k: rm.paths(*far, k=k), 3)
        notes_paths.append(f"roadmap of the {m.n_segments:,}-edge map: {rm_ms:.0f} ms to build "
                           f"({rm.graph.number_of_nodes()} nodes); k = {k} shortest paths corner to "
                           f"corner: {1e3 * p_s:.0f} ms")
    load_after = os.getloadavg()[0]

    def verdict(wall: float, cpu: float, limit: float) -> str:
        if wall <= limit:
            return "met"
        return "met on CPU time, missed on wall-clock time" if cpu <= limit else "MISSED"

    one_us, one_cpu_us = last_one
    table.notes += [
        f"target: {big:,} edges built in <= 1 s: measured {build[big][0]:.3f} s wall-clock, "
        f"{build[big][1]:.3f} s CPU ("
        + (verdict(*build[big], 1.0) if big == 10_000 else "10,000 edges not run with --quick") + ")",
        f"target: growth of the build time {ref:,} -> {big:,} edges <= 14x (n log n): measured "
        f"{growth:.1f}x wall-clock, {growth_cpu:.1f}x CPU ({verdict(growth, growth_cpu, 14)})",
        f"target: point location median <= 20 us (one point per call, {big:,} edges): measured "
        f"{one_us:.1f} us wall-clock, {one_cpu_us:.1f} us CPU ({verdict(one_us, one_cpu_us, 20)}); "
        "batches of 100,000 points: locate_batch_us per point",
        f"target: optimal path, 50-wall corridor <= 5 ms: measured median {1e3 * opt_s:.2f} ms "
        f"wall-clock, {1e3 * opt_cpu:.2f} ms CPU ({verdict(opt_s, opt_cpu, 5e-3)}); "
        f"taut length {opt0.length:.6f} (funnel-checked in the tests)",
        f"target: peak memory of the {big:,}-edge map <= 200 MB: measured {peak:.1f} MB of Python "
        f"allocations (tracemalloc) ({'met' if peak <= 200 else 'MISSED'})",
        *notes_paths,
        f"load average (1 min) of the shared 2-core machine: {load_before:.1f} before, "
        f"{load_after:.1f} after the run. The code is single-threaded, so its CPU time is what the "
        "wall clock shows on an idle machine; wall-clock times above it mean waiting for a core.",
        "matplotlib: TrapezoidMapTriFinder (C++) on a Delaunay triangulation of random points with "
        "about the same number of edges; mpl_locate_one_us includes its Python call overhead.",
        "pfik build: shapely merge and clip, segment insertion in random order, free trapezoids, "
        "walls and components; medians of builds with different seeds, the sizes taking turns "
        f"({builds} rounds of " + ", ".join(f"{k} x {n:,}" for n, k in per_round.items())
        + " edges) so that all sizes see the same machine load, each build after a full garbage "
        "collection (its own objects' collection is timed, earlier builds' is not).",
        "agree: pfik's free/not-free answers equal shapely's on 5,000 points, and every triangle "
        "matplotlib returned contains its point.",
    ]
    table.write()


def _check_triangles(tri: Triangulation, pts: np.ndarray, found: np.ndarray) -> bool:
    """Every point found inside a triangle (-1 only outside the hull)."""
    ok = found >= 0
    t = tri.triangles[found[ok]]
    a, b, c = (np.column_stack([tri.x[t[:, i]], tri.y[t[:, i]]]) for i in range(3))
    p = pts[ok]

    def cross(u, v, w):
        return (v[:, 0] - u[:, 0]) * (w[:, 1] - u[:, 1]) - (v[:, 1] - u[:, 1]) * (w[:, 0] - u[:, 0])

    s = np.sign(cross(a, b, c))
    inside = (s * cross(a, b, p) >= -1e-12) & (s * cross(b, c, p) >= -1e-12) & (s * cross(c, a, p) >= -1e-12)
    return bool(inside.all())


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
