"""Narrow-slot IK cases: goals deep in slots where few of the arm's IK solutions are free.

A 3-link arm (1.0, 0.8, 0.6) at the origin, straight start pose; each case is
one slot -- two parallel walls and a back wall -- whose closed end holds the
target. Cases are drawn at random (seeded) and kept when the *free fraction*
of the target's IK solutions lies in [0.5 %, 10 %].

The oracle of the free fraction
-------------------------------
For a 3-link arm the IK solutions of a target ``t`` form a one-parameter
family: with the first link at heading ``phi0`` the second joint is at
``p = L0 e^{i phi0}`` and the last two links reach ``t`` from ``p`` when
``|L1 - L2| <= |t - p| <= L1 + L2``, in two ways (elbow up and down), given in
closed form by the law of cosines. The free fraction is the measure (in
``phi0``) of the free solutions over the measure of all solutions, both
branches. The reachable ``phi0`` range is known in closed form; the free set
is found on a grid of ``GRID`` steps per branch, and every change between free
and not free is then located by bisection to ``1e-10`` rad, so the fraction is
exact up to that (and up to free or blocked intervals narrower than a grid
step, 2 pi / GRID). Collision is decided by the shapely checker of
``tests/independent_checker.py``, which shares no code with pfik.

The fractions of the cases
--------------------------
Drawn as above, free fractions near the top of the range are far more common
than near the bottom: the 16 cases of ``cases()`` lie in 1.1-9.9 %, 15 of
them above 4 %. ``cases(spread=True)`` instead keeps ``k / 4`` cases in each
of the four bins [0.5, 1.06), [1.06, 2.24), [2.24, 4.73), [4.73, 10] % (even
in the logarithm), drawing until every bin is full: the hard end of the
range weighs as much as the easy one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from independent_checker import IndependentChecker

from pfik import Chain, Goal, Scene
from pfik.scene import SceneError

LENGTHS = (1.0, 0.8, 0.6)
GRID = 3600
BOUNDS = (-3.0, -3.0, 3.0, 3.0)
#: Edges of the free-fraction bins of ``cases(spread=True)``: 0.5 % * 20^(i/4).
SPREAD_EDGES = tuple(0.005 * 20.0 ** (i / 4) for i in range(5))


@dataclass
class SlotCase:
    """One narrow-slot case: obstacles, target and the oracle's free fraction."""

    obstacles: list[np.ndarray]
    target: np.ndarray
    free_fraction: float
    width: float
    depth: float


def _rect(centre: np.ndarray, u: np.ndarray, half_len: float, half_wid: float) -> np.ndarray:
    w = np.array([-u[1], u[0]])
    return np.array([centre + sx * half_len * u + sy * half_wid * w
                     for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))])


def slot(goal: np.ndarray, angle: float, width: float, depth: float,
         wall: float = 0.05) -> list[np.ndarray]:
    """Two side walls and a back wall around a slot whose closed end is at ``goal``."""
    u = np.array([np.cos(angle), np.sin(angle)])  # from the closed end to the opening
    w = np.array([-u[1], u[0]])
    mid = goal + u * depth / 2
    side = (width + wall) / 2
    return [
        _rect(mid + w * side, u, depth / 2 + wall, wall / 2),
        _rect(mid - w * side, u, depth / 2 + wall, wall / 2),
        _rect(goal - u * wall / 2, u, wall / 2, width / 2 + wall),
    ]


def solutions(target: np.ndarray, phi0: np.ndarray, branch: int) -> tuple[np.ndarray, np.ndarray]:
    """IK solutions ``(k, 3)`` of the 3-link arm at first-link headings ``phi0``, and which exist."""
    l0, l1, l2 = LENGTHS
    p = l0 * np.stack((np.cos(phi0), np.sin(phi0)), axis=-1)
    d = target - p
    r2 = np.einsum("ij,ij->i", d, d)
    c = (r2 - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    ok = np.abs(c) <= 1
    t2 = branch * np.arccos(np.clip(c, -1, 1))
    phi1 = np.arctan2(d[:, 1], d[:, 0]) - np.arctan2(l2 * np.sin(t2), l1 + l2 * np.cos(t2))
    return np.stack((phi0, phi1 - phi0, t2), axis=-1), ok


def free_fraction(checker: IndependentChecker, target: np.ndarray) -> float:
    """The oracle of the module docstring."""
    step = 2 * np.pi / GRID
    grid = -np.pi + step * np.arange(GRID)
    total = free = 0.0
    for branch in (1, -1):
        def status(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            q, ok = solutions(target, phi, branch)
            return ok, ok & checker.free(q)

        ok, fr = status(grid)
        # Interval measures: each grid cell counts by its left end, and every
        # change inside a cell is located by bisection.
        for state, acc in ((ok, "total"), (fr, "free")):
            measure = float(state.sum()) * step
            change = np.flatnonzero(state != np.roll(state, -1))
            for i in change.tolist():
                lo, hi = grid[i], grid[i] + step
                left = bool(state[i])
                while hi - lo > 1e-10:
                    mid = 0.5 * (lo + hi)
                    o, f = status(np.array([mid]))
                    now = bool(o[0] if acc == "total" else f[0])
                    lo, hi = (mid, hi) if now == left else (lo, mid)
                # the left state holds on [grid[i], lo]: correct the cell's count
                measure += (lo - grid[i] - step) if left else (grid[i] + step - lo)
            if acc == "total":
                total += measure
            else:
                free += measure
    return free / total if total > 0 else 0.0


def cases(k: int = 16, seed: int = 7, spread: bool = False) -> list[SlotCase]:
    """``k`` cases with a free fraction in [0.5 %, 10 %], drawn with ``seed``.

    ``spread``: ``k / 4`` (rounded up) in each bin of ``SPREAD_EDGES``, in the
    order drawn (module docstring).
    """
    chain = Chain(list(LENGTHS))
    rng = np.random.default_rng(seed)
    out: list[SlotCase] = []
    zero = np.zeros((1, 3))
    per_bin = -(-k // 4)
    filled = [0, 0, 0, 0]
    while len(out) < k:
        r = rng.uniform(1.2, 2.2)
        at = rng.uniform(0.3, np.pi - 0.3) * rng.choice([-1, 1])
        goal = r * np.array([np.cos(at), np.sin(at)])
        angle = at + rng.uniform(-2.0, 2.0)  # the opening's direction, off the radial line
        width, depth = rng.uniform(0.1, 0.25), rng.uniform(0.25, 0.6)
        obstacles = slot(goal, angle, width, depth)
        target = goal + 0.06 * np.array([np.cos(angle), np.sin(angle)])
        try:
            scene = Scene(bounds=BOUNDS, obstacles=obstacles, chain=chain, goal=Goal(center=target))
        except SceneError:
            continue  # the straight start touches the slot
        checker = IndependentChecker(scene)
        if not checker.free(zero)[0]:
            continue  # the straight start must be free
        f = free_fraction(checker, target)
        if not 0.005 <= f <= 0.10:
            continue
        if spread:
            b = min(int(np.searchsorted(SPREAD_EDGES, f, side="right")) - 1, 3)
            if filled[b] >= per_bin:
                continue
            filled[b] += 1
        out.append(SlotCase(obstacles, target, f, width, depth))
    return out
