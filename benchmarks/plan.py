"""Benchmark of the planner: pfik.plan against OMPL's RRTConnect, and the exact shortest path.

For the three reachable examples and two cluttered scenes defined here, and
several seeds each:

* pfik: ``pfik.plan(scene, rng=seed)`` with its defaults -- wall time, whether
  the goal was reached, the end-effector's path length (along the motions), and
  the collisions the dense independent re-check of ``tests/`` finds (every pose
  and every motion, at most 0.0005 rad between checked configurations);
* OMPL 2.x RRTConnect (PyPI ``ompl``), planning in joint space from ``R_0`` to
  the goal configuration pfik found, with the same fcl geometry
  (:class:`pfik.collision.CollisionChecker`) for states and a motion validator
  that checks every motion at 0.0005 rad in one batched call (OMPL's own
  per-state callback at that resolution takes seconds per plan here). Its solve
  time, path length of the end-effector (raw and after OMPL's simplifier) and
  the same dense re-check. OMPL at its default resolution (1 % of the space
  extent) is run too, for its collision count;
* the exact shortest end-effector path among the obstacles
  (:func:`pfik.freespace.shortest_path_length`), the lower bound;
* the peak memory of one plan (tracemalloc).

Each seed is timed in :data:`ROUNDS` rounds, round after round over the seeds
with pfik and OMPL taking turns, and a seed's time is the median of its
rounds. pfik gives the same plan every round (asserted); OMPL's random stream
runs on, so each of its rounds grows a fresh tree to the same goal. Both
medians then say more about the problem than about one tree or one slow
spell of the machine.

Targets (issue 6): median plan time at most OMPL RRTConnect's in the same run;
end-effector path length at most 1.05 times the exact shortest; zero collisions
for pfik; peak memory of one plan at most 300 MB.

``python benchmarks/run.py plan`` or ``python benchmarks/plan.py [--quick]``.
"""

from __future__ import annotations

import itertools
import resource
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))

from _harness import Table, median, peak_memory_mb, percentile  # noqa: E402
from independent_checker import IndependentChecker  # noqa: E402

import pfik  # noqa: E402
from pfik import Chain, Goal, Scene  # noqa: E402
from pfik.collision import CollisionChecker  # noqa: E402
from pfik.freespace import shortest_path_length, taut_path  # noqa: E402
from pfik.planning import PlanParameters, prepare  # noqa: E402

RESOLUTION = 0.0005  # radians between checked configurations of a motion
ROUNDS = 3  # timed runs of each planner per seed; a seed's time is their median


def _box(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, float]]:
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def shelves() -> Scene:
    """Three links among six small boxes, the goal above the arm."""
    return Scene(
        bounds=(-1.5, -1.5, 3.0, 3.0),
        obstacles=[_box(1.3, 0.35, 1.7, 0.55), _box(0.7, 1.0, 1.1, 1.2), _box(1.6, 1.2, 2.0, 1.4),
                   _box(-0.9, 0.9, -0.5, 1.1), _box(0.6, -0.9, 1.0, -0.6),
                   _box(1.8, -0.6, 2.2, -0.3)],
        goal=Goal(center=(0.2, 1.9), radius=0.05), chain=Chain([1.0, 0.8, 0.6]), name="shelves",
        description="Six small boxes between the arm and a goal above it.")


def clutter4() -> Scene:
    """Four links among eight obstacles, the goal on the far side of the base."""
    return Scene(
        bounds=(-2.5, -2.5, 3.0, 3.0),
        obstacles=[_box(1.1, 0.5, 1.4, 0.8), [(0.2, 1.3), (0.6, 1.3), (0.4, 1.6)],
                   _box(-0.9, 1.0, -0.6, 1.3), _box(-1.8, -0.3, -1.5, 0.2),
                   _box(0.3, -1.4, 0.7, -1.1), _box(1.8, -1.0, 2.1, -0.7),
                   [(-1.0, -1.5), (-0.6, -1.5), (-0.8, -1.0)], _box(2.2, 0.9, 2.5, 1.3)],
        goal=Goal(center=(-1.6, 0.9), radius=0.05), chain=Chain([0.8, 0.7, 0.6, 0.5]),
        name="clutter4", description="A four-link arm among eight obstacles.")


def scenes() -> list[Scene]:
    return [pfik.load_scene("corridor"), pfik.load_scene("gap"), pfik.load_scene("cluttered"),
            shelves(), clutter4()]


def followable_shortest(scene: Scene, k: int = 20) -> tuple[float, int]:
    """Shortest end-effector path among the classes the arm is long enough to follow.

    The global shortest path may wrap the arm round an obstacle (a class no
    arm of this length can follow, see pfik.planning.RuledOut). The planner's
    own pre-processing (:func:`pfik.planning.prepare`, its margin, targets
    0.02 reach apart) rules on the roadmap's ``k`` shortest distinct paths;
    of those it keeps, return the length of the shortest curve in the best
    class (its taut path) and how many classes passed. An upper estimate of
    the true bound when a better class lies beyond the ``k`` paths.
    """
    params = PlanParameters(max_trajectories=k, spacing=0.02 * scene.chain.reach)
    prep = prepare(scene, params, rng=0)
    if prep.free_space is None:
        return float("inf"), 0
    lengths = [float(np.hypot(*np.diff(taut_path(prep.free_space.tmap, c.graph_path),
                                        axis=0).T).sum()) for c in prep.followable]
    return min(lengths, default=float("inf")), len(lengths)


def end_effector_length(chain: Chain, q: np.ndarray, step: float = 0.001) -> float:
    """Length of the end-effector's path along straight joint-space motions."""
    total = 0.0
    for a, b in itertools.pairwise(q):
        k = max(1, int(np.ceil(np.max(np.abs(b - a)) / step)))
        pts = chain.end_effector(a + np.linspace(0, 1, k + 1)[:, None] * (b - a))
        total += float(np.hypot(*np.diff(pts, axis=0).T).sum())
    return total


def colliding_motions(checker: IndependentChecker, q: np.ndarray) -> int:
    """How many poses and motions of a path the dense re-check finds in collision."""
    return len(checker.check_path(q, step=RESOLUTION))


# -- OMPL -------------------------------------------------------------------------------
_OMPL_READY = False


def _ompl():
    global _OMPL_READY
    try:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou
    except ImportError:
        return None
    if not _OMPL_READY:
        # One global seed, set before OMPL makes any random generator (it
        # cannot be reseeded later), and only warnings on the console.
        ou.RNG.setSeed(20260)
        ou.setLogLevel(ou.LogLevel.LOG_WARN)
        _OMPL_READY = True
    return ob, og


def ompl_plan(scene: Scene, goal_q: np.ndarray, checker: CollisionChecker,
              dense: bool = True, time_limit: float = 10.0) -> dict:
    """RRTConnect from R_0 to ``goal_q`` in joint space; time, path and success."""
    ob, og = _ompl()
    n = scene.chain.n_links
    start_q = np.asarray(scene.initial, dtype=float)
    space = ob.RealVectorStateSpace(n)
    bounds = ob.RealVectorBounds(n)
    lo = np.minimum(start_q, goal_q) - np.pi
    hi = np.maximum(start_q, goal_q) + np.pi
    for i in range(n):
        bounds.setLow(i, float(lo[i]))
        bounds.setHigh(i, float(hi[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)

    def values(state) -> np.ndarray:
        return np.array([state[i] for i in range(n)])

    ss.setStateValidityChecker(lambda s: not bool(checker.in_collision(values(s))))
    si = ss.getSpaceInformation()
    if dense:
        class DenseMotions(ob.MotionValidator):
            """Every motion checked at RESOLUTION rad, all states in one batch call."""

            def checkMotion(self, s1, s2, *rest):
                a, b = values(s1), values(s2)
                k = max(1, int(np.ceil(np.max(np.abs(b - a)) / RESOLUTION)))
                s = np.linspace(0.0, 1.0, k + 1)[1:, None]
                for lo_ in range(0, k, 4096):
                    if checker.in_collision(a + s[lo_:lo_ + 4096] * (b - a)).any():
                        return False
                return True

        validator = DenseMotions(si)
        si.setMotionValidator(validator)
    si.setup()
    start, goal = space.allocState(), space.allocState()
    for i in range(n):
        start[i] = float(start_q[i])
        goal[i] = float(goal_q[i])
    ss.setStartAndGoalStates(start, goal)
    ss.setPlanner(og.RRTConnect(si))
    t0 = time.perf_counter()
    solved = ss.solve(time_limit)
    elapsed = time.perf_counter() - t0
    exact = bool(solved) and ss.haveExactSolutionPath()
    out = {"time": elapsed, "success": exact, "path": None, "simplified": None,
           "simplify_time": float("nan")}
    if exact:
        path = ss.getSolutionPath()
        out["path"] = np.array([values(path.getState(i)) for i in range(path.getStateCount())])
        t0 = time.perf_counter()
        ss.simplifySolution()
        out["simplify_time"] = time.perf_counter() - t0
        path = ss.getSolutionPath()
        out["simplified"] = np.array([values(path.getState(i))
                                      for i in range(path.getStateCount())])
    return out


# -- the benchmark ----------------------------------------------------------------------
def main(quick: bool = False) -> None:
    seeds = range(3 if quick else 10)
    rounds = 1 if quick else ROUNDS
    have_ompl = _ompl() is not None
    table = Table("plan", "Planner: pfik.plan against OMPL RRTConnect, and the exact shortest path",
                  quick=quick)
    pfik.plan(pfik.load_scene("gap"), rng=0)  # import and warm-up outside the timings
    all_ratio, followable_ratio, pfik_medians, ompl_medians, peaks = [], [], [], [], []
    pfik_bad_total = ompl_bad_total = ompl_default_bad_total = 0
    for scene in scenes():
        checker = CollisionChecker.from_scene(scene)
        independent = IndependentChecker(scene)
        start = scene.chain.end_effector(scene.initial)
        exact = shortest_path_length(scene.bounds, scene.obstacles, start, scene.goal.center)
        followable, n_classes = followable_shortest(scene)
        answers: dict[int, np.ndarray] = {}
        p_times: dict[int, list[float]] = {seed: [] for seed in seeds}
        o_times: dict[int, list[float]] = {seed: [] for seed in seeds}
        reached, lengths, bad = 0, [], 0
        o_runs, o_ok, o_len, o_len_s, o_bad, o_bad_default = 0, 0, [], [], 0, 0
        # Round after round over the seeds, each planner in turn: a slow spell
        # of the machine then falls on both and on several seeds' rounds, and
        # each seed's time is the median of its rounds.
        for rnd in range(rounds):
            for seed in seeds:
                t0 = time.perf_counter()
                result = pfik.plan(scene, rng=seed)
                p_times[seed].append(time.perf_counter() - t0)
                if rnd:  # the same seed gives the same plan; only the clock differs
                    assert np.array_equal(result.configurations, answers[seed]), (scene, seed)
                    if not result.reached:
                        continue
                else:
                    answers[seed] = result.configurations
                    reached += result.reached
                    bad += colliding_motions(independent, result.configurations)
                    if not result.reached:
                        continue
                    lengths.append(end_effector_length(scene.chain, result.configurations))
                if not have_ompl:
                    continue
                goal_q = result.configurations[-1]
                o = ompl_plan(scene, goal_q, checker, time_limit=5.0 if quick else 10.0)
                o_times[seed].append(o["time"])
                o_runs += 1
                if o["success"]:
                    o_ok += 1
                    o_len.append(end_effector_length(scene.chain, o["path"]))
                    o_len_s.append(end_effector_length(scene.chain, o["simplified"]))
                    o_bad += colliding_motions(independent, o["path"])
                if rnd == 0:
                    d = ompl_plan(scene, goal_q, checker, dense=False, time_limit=5.0)
                    if d["success"]:
                        o_bad_default += colliding_motions(independent, d["path"])
        times = [median(t) for t in p_times.values()]
        o_seed_times = [median(t) for t in o_times.values() if t]
        _, peak = peak_memory_mb(lambda scene=scene: pfik.plan(scene, rng=0))
        ratio = median(lengths) / exact if lengths else float("nan")
        f_ratio = median(lengths) / followable if lengths else float("nan")
        all_ratio.append(ratio)
        followable_ratio.append(f_ratio)
        pfik_medians.append(median(times))
        peaks.append(peak)
        pfik_bad_total += bad
        row = dict(
            scene=scene.name, runs=len(seeds), pfik_reached=f"{reached}/{len(seeds)}",
            pfik_median_ms=median(times) * 1e3, pfik_p90_ms=percentile(times, 90) * 1e3,
            pfik_ee_length=median(lengths) if lengths else float("nan"),
            exact_shortest=exact, length_ratio=ratio, followable_shortest=followable,
            followable_classes=n_classes, followable_ratio=f_ratio, pfik_collisions=bad,
            peak_mb=peak,
        )
        if have_ompl and o_seed_times:
            ompl_medians.append(median(o_seed_times))
            ompl_bad_total += o_bad
            ompl_default_bad_total += o_bad_default
            row.update(
                ompl_solved=f"{o_ok}/{o_runs}", ompl_median_ms=median(o_seed_times) * 1e3,
                ompl_ee_length=median(o_len) if o_len else float("nan"),
                ompl_ee_length_simplified=median(o_len_s) if o_len_s else float("nan"),
                ompl_collisions=o_bad, ompl_default_res_collisions=o_bad_default,
                time_ratio=median(times) / median(o_seed_times),
            )
        table.add(**row)
    table.notes.append(
        "pfik: pfik.plan(scene, rng=seed) with its defaults, wall time of the whole call "
        "(map, roadmap, optimisation, IK stages, swept-motion checks), each seed's time the "
        f"median of {rounds} rounds (the same plan each round); end-effector length "
        "along the returned motions; collisions = poses and motions the independent shapely "
        f"re-check (tests/independent_checker.py, <= {RESOLUTION} rad steps) finds."
    )
    if have_ompl:
        table.notes.append(
            "OMPL: RRTConnect in joint space (R^n, each joint within pi of start and goal) from "
            "R_0 to pfik's final configuration; states checked with pfik's fcl CollisionChecker; "
            f"motions with a batched validator at {RESOLUTION} rad; solve time only (simplifier "
            f"not included), each seed's time the median of {rounds} solves taking turns with "
            "pfik's rounds (fresh trees: OMPL's random stream runs on); ompl_solved counts the "
            "solves. ompl_default_res_collisions: the same planner with OMPL's default "
            "motion checking (1 % of the space extent), re-checked densely."
        )
        pairs = list(zip(pfik_medians, ompl_medians, strict=False))
        verdict = all(p <= o for p, o in pairs)
        ratios = ", ".join(f"{p / o:.2f}" for p, o in pairs)
        table.notes.append(f"Target: median plan time <= OMPL's: {'met' if verdict else 'NOT met'} "
                           f"(pfik/OMPL time ratios per scene {ratios}).")
        table.notes.append(f"OMPL collisions under the dense re-check: {ompl_bad_total} at "
                           f"{RESOLUTION} rad, {ompl_default_bad_total} at its default resolution.")
    else:
        table.notes.append("OMPL (PyPI `ompl`) is not importable here: its columns are skipped "
                           "(pip install ompl).")
    worst = max(r for r in all_ratio if np.isfinite(r)) if any(np.isfinite(all_ratio)) else np.nan
    over = [f"{s.name} {r:.3f}" for s, r in zip(scenes(), all_ratio, strict=True) if r > 1.05]
    table.notes.append(f"Target: end-effector length <= 1.05 x exact shortest: "
                       f"{'met' if worst <= 1.05 else 'NOT met'} (worst median ratio {worst:.3f}"
                       + (f"; over it: {', '.join(over)}" if over else "") + ").")
    f_worst = max(r for r in followable_ratio if np.isfinite(r))
    table.notes.append(
        "followable_shortest: the exact shortest end-effector path among the homotopy classes "
        "(of the roadmap's 20 shortest distinct paths) that an arm of this length can follow at "
        "all -- along which the arm, pulled taut round the obstacles, never needs more than its "
        "length (pfik.freespace.taut_lengths). Where the global shortest path would wrap the arm "
        "round an obstacle, no planner can reach exact_shortest; followable_classes says how many "
        f"classes passed. Against it: worst median ratio {f_worst:.3f} "
        f"({'within' if f_worst <= 1.05 else 'above'} 1.05).")
    table.notes.append(f"Target: zero collisions for pfik: "
                       f"{'met' if pfik_bad_total == 0 else 'NOT met'} ({pfik_bad_total}).")
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    table.notes.append(f"Target: peak memory of one plan <= 300 MB: "
                       f"{'met' if max(peaks) <= 300 else 'NOT met'} (max {max(peaks):.1f} MB of "
                       "Python and numpy allocations under tracemalloc; fcl's own memory is not "
                       f"traced: the whole benchmark process peaked at {rss:.0f} MB resident, "
                       "OMPL included).")
    table.notes.append("OMPL is given the goal configuration pfik found; pfik has to find one "
                       "(and the end-effector path) itself.")
    table.write()


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
