"""Inverse kinematics, in the style of TRAC-IK's protocol (GUIDE section 4).

Random reachable targets (end-effectors of uniformly random configurations),
every solve starting from the zero pose (singular for a planar chain), at
tolerance 1e-5 and 1e-3 (Euclidean end-effector error, scene units), for a
3-link (1.0, 0.8, 0.6) and a 10-link (0.3 each) chain, in free space and in a
cluttered scene. Every solver runs in the same process run on the same
targets:

* pfik's particle filter (``ParticleFilterIK``, defaults: 25 particles);
* ikpy's ``inverse_kinematics`` (scipy least squares);
* robotics-toolbox's ``ikine_LM`` (Python) and ``ik_LM`` (C++), position-only
  mask, one search from the zero pose, ``tol = tol_d**2 / 2`` (its tolerance
  bounds ``0.5 |e|^2``, GUIDE section 1);
* a damped-least-squares loop in numpy, the reference a user would write.

In the cluttered scene the peers get what a user without pfik would do:
solve, check the answer for collision (shapely, not pfik's checker), retry
from a uniformly random start, until a time budget. pfik runs once with its
collision checker. A target counts as solved within a budget when a free
answer within tolerance was found in that time; every answer is re-checked
with the same shapely check.

Targets of issue 4, free space, tolerance 1e-5: success >= 99.9 %, median
<= 0.25 ms (3 links) and <= 1 ms (10 links); cluttered: higher success than
every peer-with-restarts at equal time budget; batch of 10,000 targets in one
call with peak memory <= 500 MB.

``python benchmarks/run.py ik [--quick]``.
"""

from __future__ import annotations

import os
import time
import warnings
from collections.abc import Callable

import numpy as np
from _harness import Table, median, peak_memory_mb, percentile

from pfik import Chain
from pfik.collision import CollisionChecker
from pfik.ik import ParticleFilterIK, solve_ik
from pfik.ik._feasibility import ShapelyChecker

CHAINS = {"3 links": [1.0, 0.8, 0.6], "10 links": [0.3] * 10}
BUDGETS_MS = (2.0, 10.0, 50.0)
TARGETS = {  # issue 4, free space, tolerance 1e-5
    "3 links": ">= 99.9 %, median <= 0.25 ms",
    "10 links": ">= 99.9 %, median <= 1 ms",
}


def clutter(chain: Chain) -> tuple[list[np.ndarray], tuple[float, ...]]:
    """Six boxes around the base, none on the straight start pose; scaled to the reach."""
    s = chain.reach / 2.4
    boxes = [(0.8, 0.45, 1.2, 1.2), (-1.2, 0.6, -0.6, 1.0), (0.4, -1.3, 1.0, -0.7),
             (-1.6, -1.0, -1.0, -0.4), (1.6, -0.6, 2.0, -0.12), (1.5, 0.15, 1.9, 0.5)]
    polys = [np.array([(a, b), (c, b), (c, d), (a, d)]) * s for a, b, c, d in boxes]
    r = 3.0 * s
    return polys, (-r, -r, r, r)


# -- the peers ----------------------------------------------------------------------


def make_ikpy(lengths: list[float]) -> Callable[[np.ndarray, np.ndarray], np.ndarray]:
    import ikpy.chain
    import ikpy.link

    n = len(lengths)
    links = [ikpy.link.OriginLink()] + [
        ikpy.link.URDFLink(name=f"j{i}", origin_translation=[lengths[i - 1] if i else 0.0, 0, 0],
                           origin_orientation=[0, 0, 0], rotation=[0, 0, 1])
        for i in range(n)
    ] + [ikpy.link.URDFLink(name="tip", origin_translation=[lengths[-1], 0, 0],
                            origin_orientation=[0, 0, 0], joint_type="fixed")]
    chain = ikpy.chain.Chain(links, active_links_mask=[False] + [True] * n + [False])

    def solve(target: np.ndarray, q0: np.ndarray, tol: float) -> np.ndarray:
        q = chain.inverse_kinematics([target[0], target[1], 0.0],
                                     initial_position=[0.0, *q0, 0.0])
        return np.asarray(q[1:-1])

    return solve


def make_rtb(lengths: list[float], which: str) -> Callable[[np.ndarray, np.ndarray, float], np.ndarray]:
    import roboticstoolbox as rtb
    from spatialmath import SE3

    ets = rtb.ETS([e for length in lengths for e in (rtb.ET.Rz(), rtb.ET.tx(length))])
    robot = rtb.Robot(ets)
    mask = np.array([1.0, 1.0, 0.0, 0.0, 0.0, 0.0])

    def solve(target: np.ndarray, q0: np.ndarray, tol: float) -> np.ndarray:
        tep = SE3.Trans(target[0], target[1], 0.0)
        rtb_tol = 0.5 * (0.5 * tol) ** 2  # its tol bounds 0.5 |e|^2; aim a little inside ours
        if which == "ikine_LM":
            sol = robot.ikine_LM(tep, q0=q0, mask=mask, tol=rtb_tol, slimit=1, ilimit=100,
                                 joint_limits=False)
        else:
            sol = ets.ik_LM(tep.A, q0=q0, mask=mask, tol=rtb_tol, slimit=1, ilimit=100,
                            joint_limits=False)
        return np.asarray(sol[0] if isinstance(sol, tuple) else sol.q)

    return solve


def make_dls(chain: Chain) -> Callable[[np.ndarray, np.ndarray, float], np.ndarray]:
    """Damped least squares in numpy: what a user writes in ten lines."""
    lam2 = (0.05 * chain.reach) ** 2

    def solve(target: np.ndarray, q0: np.ndarray, tol: float) -> np.ndarray:
        q = np.array(q0, dtype=float)
        for _ in range(200):
            e = target - chain.end_effector(q)
            if e @ e <= tol * tol:
                break
            J = chain.jacobian(q)
            q = q + J.T @ np.linalg.solve(J @ J.T + lam2 * np.eye(2), e)
        return q

    return solve


def peers(chain: Chain, notes: list[str]) -> dict[str, Callable]:
    out: dict[str, Callable] = {}
    try:
        out["ikpy"] = make_ikpy(list(chain.lengths))
    except ImportError:
        notes.append("ikpy is not installed: skipped (pip install ikpy)")
    try:
        out["rtb ikine_LM"] = make_rtb(list(chain.lengths), "ikine_LM")
        out["rtb ik_LM (C++)"] = make_rtb(list(chain.lengths), "ik_LM")
    except ImportError:
        notes.append("roboticstoolbox-python is not installed: skipped")
    out["numpy DLS"] = make_dls(chain)
    return out


# -- measuring --------------------------------------------------------------------------


def summarise(table: Table, base: dict, times: list[float], errors: list[float],
              solved: list[bool], target: str = "", cpu: list[float] | None = None) -> None:
    row = dict(base, targets=len(times), success_pct=100 * float(np.mean(solved)),
               median_ms=median(times) * 1e3, p90_ms=percentile(times, 90) * 1e3)
    if cpu is not None:
        row["median_cpu_ms"] = median(cpu) * 1e3
    row["median_error"] = median(errors)
    if target:
        row["issue_target"] = target
    table.add(**row)


def free_space(table: Table, name: str, chain: Chain, n: int, n_slow: int) -> None:
    rng = np.random.default_rng(1)
    targets = chain.end_effector(chain.sample(n, rng=rng))
    zero = np.zeros(chain.n_links)
    notes: list[str] = []
    others = peers(chain, notes)
    table.notes.extend(f"{name}: {x}" for x in notes)
    for tol in (1e-5, 1e-3):
        base = dict(scene="free", chain=name, tolerance=tol)
        pf = ParticleFilterIK(chain)
        times, cpu, errors, solved = [], [], [], []
        for i, t in enumerate(targets):
            c0, t0 = time.thread_time(), time.perf_counter()
            res = pf.solve(t, initial=zero, tolerance=tol, rng=i)
            times.append(time.perf_counter() - t0)
            cpu.append(time.thread_time() - c0)
            err = float(np.hypot(*(chain.end_effector(res.configuration) - t)))
            errors.append(err)
            solved.append(bool(err <= tol))
        summarise(table, dict(base, solver="pfik"), times, errors, solved,
                  TARGETS[name] if tol == 1e-5 else "", cpu)
        for peer, solve in others.items():
            subset = targets[:n_slow] if peer == "ikpy" else targets
            times, cpu, errors, solved = [], [], [], []
            for t in subset:
                c0, t0 = time.thread_time(), time.perf_counter()
                q = solve(t, zero, tol)
                times.append(time.perf_counter() - t0)
                cpu.append(time.thread_time() - c0)
                err = float(np.hypot(*(chain.end_effector(q) - t)))
                errors.append(err)
                solved.append(bool(err <= tol))
            summarise(table, dict(base, solver=peer), times, errors, solved, cpu=cpu)


def cluttered(table: Table, name: str, chain: Chain, n: int, n_slow: int) -> None:
    polys, bounds = clutter(chain)
    fcl_checker = CollisionChecker(chain, polys, bounds)
    recheck = ShapelyChecker(chain, polys, bounds)  # what a user writes; also the referee
    rng = np.random.default_rng(2)
    pool = chain.sample(20 * n, rng=rng)
    free = pool[~recheck.in_collision(pool)]
    targets = chain.end_effector(free[:n])
    zero = np.zeros(chain.n_links)
    assert not recheck.in_collision(zero[None])[0], "the zero start must be free"
    others = peers(chain, [])
    budget = max(BUDGETS_MS) / 1e3
    for tol in (1e-5, 1e-3):
        base = dict(scene="cluttered", chain=name, tolerance=tol)
        pf = ParticleFilterIK(chain, checker=fcl_checker, bounds=bounds, obstacles=polys)
        first: list[float] = []
        errors: list[float] = []
        for i, t in enumerate(targets):
            t0 = time.perf_counter()
            res = pf.solve(t, initial=zero, tolerance=tol, rng=i)
            dt = time.perf_counter() - t0
            ok = res.success and not recheck.in_collision(res.configuration[None])[0]
            first.append(dt if ok else np.inf)
            errors.append(res.error)
        _clutter_row(table, dict(base, solver="pfik"), first, errors)
        for peer, solve in others.items():
            subset = targets[:n_slow] if peer == "ikpy" else targets
            first, errors = [], []
            restart = np.random.default_rng(3)
            for t in subset:
                t0 = time.perf_counter()
                q0, found, best = zero, np.inf, np.inf
                while time.perf_counter() - t0 < budget:
                    q = solve(t, q0, tol)
                    err = float(np.hypot(*(chain.end_effector(q) - t)))
                    best = min(best, err)
                    if err <= tol and not recheck.in_collision(q[None])[0]:
                        found = time.perf_counter() - t0
                        break
                    q0 = chain.sample(1, rng=restart)[0]
                first.append(found)
                errors.append(best)
            _clutter_row(table, dict(base, solver=f"{peer} + restarts"), first, errors)


def _clutter_row(table: Table, base: dict, first: list[float], errors: list[float]) -> None:
    t = np.array(first)
    ok = np.isfinite(t)
    row = dict(base, targets=len(t))
    for b in BUDGETS_MS:
        row[f"success_{b:g}ms_pct"] = 100 * float(np.mean(t <= b / 1e3))
    row["median_ms_solved"] = median(t[ok]) * 1e3 if ok.any() else float("nan")
    row["p90_ms_solved"] = percentile(list(t[ok]), 90) * 1e3 if ok.any() else float("nan")
    row["median_error"] = median(errors)
    table.add(**row)


def batch(table: Table, m: int) -> None:
    arm = Chain(CHAINS["3 links"])
    targets = arm.end_effector(arm.sample(m, rng=4))
    t0 = time.perf_counter()
    results = solve_ik(arm, targets, tolerance=1e-5, rng=0)
    dt = time.perf_counter() - t0
    _, peak = peak_memory_mb(lambda: solve_ik(arm, targets, tolerance=1e-5, rng=0))
    table.add(scene="batch (one solve_ik call)", chain="3 links", tolerance=1e-5, solver="pfik",
              targets=m, success_pct=100 * float(np.mean([r.success for r in results])),
              targets_per_s=m / dt, peak_memory_mb=peak,
              issue_target="10,000 targets, peak <= 500 MB")


def planner_stage(table: Table, m: int) -> None:
    """What the planner asks of the filter: a small step from a free pose, 5 iterations."""
    from pfik import load_scene

    scene = load_scene("corridor")
    chain = scene.chain
    checker = CollisionChecker.from_scene(scene)
    rng = np.random.default_rng(5)
    pool = chain.sample(4 * m, rng=rng)
    starts = pool[~checker.in_collision(pool)][:m]
    pf = ParticleFilterIK(chain, checker=checker)
    times, solved, moved = [], [], []
    with pf.session():  # the planner's stages share one save of numpy's global state
        for i, q in enumerate(starts[: max(1, m // 5)]):
            direction = rng.normal(size=2)
            direction *= 0.05 / np.linalg.norm(direction)
            for k in range(5):  # five stages, each from where the last one ended
                t = chain.end_effector(q) + direction
                t0 = time.perf_counter()
                res = pf.solve(t, initial=q, tolerance=1e-3, max_iterations=5, rng=5 * i + k)
                times.append(time.perf_counter() - t0)
                solved.append(res.success)
                moved.append(float(np.max(np.abs(res.configuration - q))))
                if not np.all(np.isfinite(res.configuration)):
                    break
                q = res.configuration
    table.add(scene="planner stage (corridor)", chain="3 links", tolerance=1e-3, solver="pfik",
              targets=len(times), success_pct=100 * float(np.mean(solved)),
              median_ms=median(times) * 1e3, p90_ms=percentile(times, 90) * 1e3,
              median_joint_move_rad=median(moved),
              issue_target="25 particles, 5 iterations: about 1 ms or less (planner)")


def main(quick: bool = False) -> None:
    n = 100 if quick else 1000
    n_slow = 30 if quick else 200
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    free_table = Table("ik", "Inverse kinematics: random reachable targets from the zero pose")
    for name, lengths in CHAINS.items():
        free_space(free_table, name, Chain(lengths), n, n_slow)
    for name, lengths in CHAINS.items():
        cluttered(free_table, name, Chain(lengths), n if name == "3 links" else n // 2, n_slow // 2)
    planner_stage(free_table, 100 if quick else 500)
    batch(free_table, 1000 if quick else 10_000)
    free_table.notes += [
        "success = end-effector within the tolerance (Euclidean, scene units) of the target; in "
        "the cluttered scene also free of collision (re-checked with shapely for every solver)",
        "median_ms is wall-clock, median_cpu_ms the thread's CPU time, per target, on a shared "
        "2-core machine with other jobs running (load average "
        f"{os.getloadavg()[0]:.1f} at the end): compare solvers by their ratio, e.g. to the "
        "numpy DLS reference, measured at 0.12 ms on an idle machine (GUIDE section 2)",
        "pfik's free-space solves are numpy-bound: about 3.3 iterations on average from the zero "
        "pose, some 60 numpy calls each, no resampling by default (ess_threshold=None picks 0 "
        "at guided=0.75)",
        f"ikpy is slow: it ran on the first {n_slow} targets (free) / {n_slow // 2} (cluttered)",
        "robotics-toolbox: one search from the zero pose (slimit=1) in free space; "
        "tol = 0.5 (tol/2)^2 as its residual is 0.5 |e|^2",
        "cluttered: six boxes around the base (scaled to the reach), bounds +-1.25 reach; "
        "pfik's fcl checker costs about 0.15-0.2 ms per call, one call per iteration",
        f"cluttered budgets: {', '.join(f'{b:g}' for b in BUDGETS_MS)} ms per target; the peers "
        "restart from uniformly random poses until a free answer or the largest budget",
    ]
    free_table.write()


if __name__ == "__main__":
    main()
