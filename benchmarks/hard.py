"""Benchmark of hard scenes: the whole arm through narrow, winding passages (issue 18).

Families (:mod:`pfik.passages`): the horn of OMPL's KinematicChainBenchmark
and three of pfik's own -- a turning slot, a zig-zag between staggered walls,
and a hairpin that first leads away from the goal -- for several numbers of
links ``n``. For every instance and seed:

* pfik: ``pfik.plan(scene, rng=seed, withdraw=True, fallback="ompl",
  open_factor=2)`` -- the arm first withdrawn from its passage along its own body
  (:mod:`pfik.planning.withdraw`), then the paper's method from there (with
  two or more followable candidates, those whose rehearsal is free first:
  :mod:`pfik.planning.rehearsal`), then
  OMPL's RRTConnect in joint space from the filter's poses with pfik's
  checker and swept-motion test when the filter gives up; the targets up to
  twice the spacing apart where the end-effector has room
  (:func:`pfik.freespace.partition`); CPU time of the
  process (a fallback that runs out of time counts as a failure at the time spent),
  which method found the path, and the collisions the dense independent
  re-check of ``tests/`` finds (every pose, every motion at 0.0005 rad);
* OMPL RRTConnect alone from ``R_0`` to a goal pose, every motion checked at
  0.0005 rad with pfik's checker (``benchmarks/plan.py``'s ``ompl_plan``),
  capped in time: a cap counts as a failure at the cap.

Where the two planners are close (OMPL's median in the first round below
:data:`ROUNDS_BELOW`), every seed is timed in :data:`ROUNDS` rounds and its
time is the median of them, for both (:func:`measure`): OMPL's random stream
runs on through the process, so one round's OMPL times hang on every solve
before them.

An instance counts as known feasible when some method found a path that the
independent re-check passes.

``python benchmarks/hard.py [--quick]``; writes ``results/hard.md``,
``hard.csv`` and ``hard.png``. The machine is shared: caps are short and
seeds few (see the table's notes).
"""

from __future__ import annotations

import itertools
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent / "tests"))

from _harness import Table, median, percentile, results_dir  # noqa: E402
from independent_checker import IndependentChecker  # noqa: E402
from plan import RESOLUTION, ompl_plan  # noqa: E402

import pfik  # noqa: E402
from pfik import passages  # noqa: E402
from pfik.collision import CollisionChecker  # noqa: E402
from pfik.planning.joint_search import goal_poses  # noqa: E402

#: Rounds of the filter before the fallback: pfik's default. (With the withdrawal doing the
#: passage's work the filter no longer spends its rounds on passages it cannot thread, and
#: on the hairpin family six rounds reach more often, and sooner, than two and the fallback.)
ATTEMPTS = 6

#: Targets up to this many spacings apart where the end-effector has room
#: (``open_factor``; 1 is the paper's even partition). At 2 every family keeps
#: its seeds and most rows get faster; at 3 the hairpin of 20 links jams.
OPEN_FACTOR = 2.0


def goal_pose(scene: pfik.Scene, family: str, n: int, seed: int) -> np.ndarray | None:
    """The joint-space goal OMPL alone aims at: OMPL's own for the horn, else an IK pose in G."""
    if family == "horn":
        q = np.zeros(n)
        q[0] = np.pi - 0.001 + (scene.initial[0])  # the horn's turn is R_0's first angle
        return q
    checker = CollisionChecker.from_scene(scene)
    found = goal_poses(scene, checker, scene.initial[None], tolerance=scene.goal.radius,
                       rng=seed, count=1)
    return found[0] if len(found) else None


#: Timed rounds over the seeds where the two planners are close (see :func:`measure`).
ROUNDS = 3

#: Rounds after the first only where OMPL's first-round median is below this (CPU seconds).
ROUNDS_BELOW = 1.0

#: Numbers of links of every family.
SIZES = (4, 5, 6, 7, 8, 9, 10, 12, 14, 16, 18, 20)


class Recheck:
    """The independent re-check of paths, each motion (pair of consecutive poses) checked once.

    Every seed's path starts with the same withdrawal; the motions it shares with
    an earlier path are not checked again.
    """

    def __init__(self, scene: pfik.Scene) -> None:
        self.independent = IndependentChecker(scene)
        self.seen: dict[bytes, int] = {}

    def collisions(self, q: np.ndarray) -> int:
        q = np.atleast_2d(np.asarray(q, dtype=float))
        bad = 0
        for a, b in itertools.pairwise(q):
            key = a.tobytes() + b.tobytes()
            if key not in self.seen:
                self.seen[key] = len(self.independent.check_path(np.vstack((a, b)),
                                                                 step=RESOLUTION))
            bad += self.seen[key]
        return bad


def cases(quick: bool) -> list[tuple[str, int]]:
    if quick:
        return [("horn", 4), ("hairpin", 6)]
    # No hairpin of 5 links: its passage would be wider than its bend (pfik.passages.hairpin).
    return [(f, n) for f in ("horn", "turning_slot", "zigzag", "hairpin") for n in SIZES
            if (f, n) != ("hairpin", 5)]


def measure(family: str, n: int, seeds: range, fallback_cap: float, ompl_cap: float,
            rounds: int) -> tuple[dict, tuple]:
    """One row of the table: pfik and OMPL alone on one instance, seed by seed, in rounds.

    Round 1 times every seed once. Where OMPL's median in it is below
    :data:`ROUNDS_BELOW`, ``rounds - 1`` more rounds follow and each seed's
    time is the median of its rounds, for both planners (pfik gives the same
    plan every round: asserted; OMPL's stream runs on, so each round grows a
    fresh tree). Elsewhere one round decides: OMPL's solves take seconds or
    hit the cap, and pfik's lead is many times the noise.
    """
    scene = passages.family(family)(n)
    independent = Recheck(scene)
    checker = CollisionChecker.from_scene(scene)
    p_times: dict[int, list[float]] = {seed: [] for seed in seeds}
    o_times: dict[int, list[float]] = {seed: [] for seed in seeds}
    answers: dict[int, np.ndarray] = {}
    goals = {seed: goal_pose(scene, family, n, seed) for seed in seeds}
    ok, methods, bad, o_runs, o_ok, o_bad = 0, [], 0, 0, 0, 0
    for rnd in range(rounds):
        # pfik and OMPL take turns seed by seed: a slow spell of the shared machine
        # (several seconds, 1.3-1.8x) then falls on both alike.
        for seed in seeds:
            t0 = time.process_time()
            r = pfik.plan(scene, rng=seed, attempts=ATTEMPTS, withdraw=True, fallback="ompl",
                          fallback_time=fallback_cap, open_factor=OPEN_FACTOR)
            p_times[seed].append(time.process_time() - t0)
            if rnd:  # the same seed gives the same plan; only the clock differs
                assert np.array_equal(r.configurations, answers[seed]), (family, n, seed)
            else:
                answers[seed] = r.configurations
                if r.reached:
                    ok += 1
                    methods.append(r.found_by)
                    bad += independent.collisions(r.configurations)
            if goals[seed] is None:
                continue
            t0 = time.process_time()
            o = ompl_plan(scene, goals[seed], checker, time_limit=ompl_cap)
            o_times[seed].append(min(time.process_time() - t0, ompl_cap) if o["success"]
                                 else ompl_cap)
            o_runs += 1
            if o["success"]:
                o_ok += 1
                o_bad += independent.collisions(o["path"])
        if rnd == 0 and median([t[0] for t in o_times.values() if t] or [ompl_cap]) >= ROUNDS_BELOW:
            break
    times = [median(t) for t in p_times.values()]
    o_seed = [median(t) for t in o_times.values() if t]
    feasible = (ok > 0 and bad == 0) or (o_ok > 0 and o_bad == 0)
    pm, om = median(times), median(o_seed) if o_seed else float("nan")
    row = dict(family=family, n=n, known_feasible=feasible, rounds=len(p_times[seeds[0]]),
               pfik_solved=f"{ok}/{len(times)}", pfik_median_s=pm,
               pfik_p90_s=percentile(times, 90),
               by_withdraw_filter=methods.count("withdraw+particle_filter"),
               by_filter=methods.count("particle_filter"),
               by_ompl_fallback=sum(1 for m in methods if m and "ompl" in m),
               pfik_collisions=bad, ompl_solved=f"{o_ok}/{o_runs}",
               ompl_median_s=om, ompl_p90_s=percentile(o_seed, 90) if o_seed else float("nan"),
               ompl_collisions=o_bad, time_ratio=pm / om if om > 0 else float("nan"))
    return row, (family, n, ok / len(times), pm, o_ok / max(o_runs, 1), om)


def main(quick: bool = False, only: list[tuple[str, int]] | None = None) -> None:
    """The whole table (``only``: just those instances, written to ``results/quick/``)."""
    seeds = range(1 if quick else 10)
    fallback_cap = 2.0 if quick else 5.0
    ompl_cap = 2.0 if quick else 5.0
    rounds = 1 if quick else ROUNDS
    table = Table("hard", "Hard scenes: pfik (withdrawal, filter, then OMPL fallback) vs OMPL "
                  "RRTConnect at 0.0005 rad", quick=quick or only is not None)
    figure_rows = []
    for family, n in only or cases(quick):
        row, point = measure(family, n, seeds, fallback_cap, ompl_cap, rounds)
        table.add(**row)
        figure_rows.append(point)
    table.notes += [
        f"pfik: plan(attempts={ATTEMPTS}, withdraw=True, fallback='ompl', "
        f"fallback_time={fallback_cap:g} s, open_factor={OPEN_FACTOR:g}), {len(seeds)} seeds; "
        f"OMPL RRTConnect alone: {len(seeds)} seeds (taking turns with pfik, seed by seed), "
        f"capped at {ompl_cap:g} s (a cap is a "
        "failure at the cap; medians include failures at the time they took).",
        f"rounds: where OMPL's median in round 1 is below {ROUNDS_BELOW:g} s (the rows where the "
        f"two planners are close), {rounds} rounds over the seeds, each seed's time the median "
        "of its rounds for both planners (pfik the same plan every round; OMPL's random stream "
        "runs on, so each round is a fresh tree; ompl_solved counts every run). OMPL is seeded "
        "once per process, so one round's OMPL time depends on every solve before it.",
        "time_ratio = pfik median / OMPL median (below 1: pfik faster). Times are CPU "
        "seconds of the process (time.process_time), OMPL's C++ included.",
        "by_withdraw_filter: the arm withdrawn along its own body, then the paper's filter; "
        "by_filter: the paper's method alone (the withdrawal found nothing); by_ompl_fallback: "
        "OMPL's RRTConnect took over after the filter (after a withdrawal or not).",
        "Measured on a 2-core machine shared with other agents: times are under load.",
        "collisions: poses and motions the independent shapely re-check (0.0005 rad) finds.",
        *verdicts(table.rows),
    ]
    table.write()
    _figure(figure_rows, results_dir(table.quick) / "hard.png")


def verdicts(rows: list[dict]) -> list[str]:
    """The issue's targets, one line per family: every seed solved, no collision, a median
    no slower than OMPL's, and at most 1 s for n <= 10."""
    lines = []
    for family in dict.fromkeys(r["family"] for r in rows):
        rs = [r for r in rows if r["family"] == family]
        slower = [f"{r['n']} (ratio {float(r['time_ratio']):.2f})" for r in rs
                  if float(r["time_ratio"]) > 1]
        small = [float(r["pfik_median_s"]) for r in rs if int(r["n"]) <= 10]
        unsolved = [str(r["n"]) for r in rs if len(set(r["pfik_solved"].split("/"))) > 1]
        collisions = sum(int(r["pfik_collisions"]) for r in rs)
        met = not slower and not unsolved and collisions == 0 and max(small, default=0) <= 1.0
        lines.append(
            f"Targets, {family} n = {rs[0]['n']}-{rs[-1]['n']} (every seed, 0 collisions, median "
            f"<= OMPL's, <= 1 s for n <= 10): {'met' if met else 'NOT met'} (largest median for "
            f"n <= 10: {max(small, default=float('nan')):.2f} s; collisions {collisions}"
            + (f"; slower than OMPL at n = {', '.join(slower)}" if slower else "")
            + (f"; not every seed solved at n = {', '.join(unsolved)}" if unsolved else "") + ").")
    return lines


def _figure(rows: list[tuple], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    for family in dict.fromkeys(r[0] for r in rows):
        rs = [r for r in rows if r[0] == family]
        ns = [r[1] for r in rs]
        line, = a.plot(ns, [r[2] for r in rs], "o-", label=f"pfik {family}")
        a.plot(ns, [r[4] for r in rs], "x--", color=line.get_color(), label=f"OMPL {family}")
        b.semilogy(ns, [r[3] for r in rs], "o-", color=line.get_color(), label=f"pfik {family}")
        b.semilogy(ns, [r[5] for r in rs], "x--", color=line.get_color(),
                   label=f"OMPL {family}")
    a.set(xlabel="links n", ylabel="success rate", title="solved (of the seeds)", ylim=(-0.05, 1.05))
    b.set(xlabel="links n", ylabel="median seconds", title="median time (failures included)")
    b.axhline(1.0, color="grey", lw=0.5)
    a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    print(f"wrote {path}")


if __name__ == "__main__":
    # --only family:n[,family:n...] runs just those instances (into results/quick/).
    picked = next((a.split("=", 1)[1] for a in sys.argv if a.startswith("--only=")), None)
    main(quick="--quick" in sys.argv,
         only=None if picked is None else [(f, int(k)) for f, k in
                                           (p.split(":") for p in picked.split(","))])
