"""Named compositions of the particle filter: ``"paper"`` and ``"pfik"``.

The same names are used by :func:`pfik.ik.solve_ik` (``method=``),
:meth:`pfik.ik.ParticleFilterIK.from_preset`, the planner and the sweeps.

``"paper"``
    The filter of the paper (section 4) and of Courty & Arnaud (2008),
    exactly: every particle takes a Gaussian random-walk step of fixed width
    ``sigma`` (:class:`~pfik.ik.proposals.RandomWalk`); the weights are the
    proximity of the end-effector to the target times ``fac()``; filterpy's
    systematic resampling runs when the effective sample size falls below
    ``N / 2`` (the paper's mutation/selection "only when the number of the
    significant particles is small"); mutation replaces the zero-weight
    particles by perturbed clones of heavy ones. No preference for poses near
    the start, no re-spreading.
``"pfik"``
    pfik's default: three particles in four take a guided move
    (:class:`~pfik.ik.proposals.Guided`: fold when far, otherwise swing and
    a damped least-squares step), the others an adaptive random walk; a mild
    preference for poses near the start; no resampling (the mutation's
    cloning is selection enough with guided particles, and over 600 random
    targets resampling on top of it gave no fewer iterations); a stuck cloud
    is re-spread after 3 iterations. Before any cloud, stage 0
    (``direct``, on with the fold, :mod:`pfik.ik.direct`) folds the start
    pose itself in closed form when the target is far or the start straight
    (and, if all of those collide, bent copies of it): from a far start that
    engineering addition, not the particle filter, answers nearly every
    query, in free space and in ``benchmarks/ik.py``'s clutter; the cloud
    works where the folds collide or break a limit, and on near targets (the
    planner's steps after its first). In clutter (the filter has a collision
    checker), while every particle of a cloud is
    farther than ``0.2 * reach`` from the target, the particles, guided or
    walking, are instead put on the target's family of exact solutions,
    spread evenly over it (:class:`~pfik.ik.proposals.SelfMotion`): where the
    solutions next to the start collide -- a target deep in a narrow slot --
    one batch of particles then holds solutions from all over the family. A
    cloud with a particle nearer (the planner's small stages) moves as
    before, and so does every cloud in free space.

Examples
--------
>>> sorted(PRESETS)
['paper', 'pfik']
>>> preset_options("paper")["guided"]
0.0
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pfik.ik.proposals import DampedLeastSquares, Fold, Guided, Proposal, RandomWalk, SelfMotion

__all__ = ["METHODS", "PRESETS", "compose", "preset_options"]

#: Constructor options of :class:`pfik.ik.ParticleFilterIK` for each preset.
PRESETS: dict[str, dict[str, Any]] = {
    "paper": {
        "guided": 0.0,
        "adaptive": False,
        "resampling": "systematic",
        "ess_threshold": 0.5,
        "start_scale": np.inf,
        "patience": None,
        "self_motion": None,
    },
    "pfik": {
        "guided": 0.75,
        "adaptive": True,
        "resampling": "systematic",
        "ess_threshold": 0.0,
        "start_scale": np.pi,
        "patience": 3,
        "swing": True,
        "fold": 0.2,
        "damping": (0.002, 0.2),
        "self_motion": 1.0,
    },
}

#: The preset names, for validation elsewhere (CLI, plan parameters).
METHODS = tuple(sorted(PRESETS))


def preset_options(method: str) -> dict[str, Any]:
    """A copy of the options of preset ``method``; ``ValueError`` naming it otherwise."""
    if not isinstance(method, str) or method not in PRESETS:
        raise ValueError(f"method: expected one of {list(METHODS)}, got {method!r}")
    return dict(PRESETS[method])


def compose(
    sigma: float, guided: float, adaptive: bool, damping: Any, swing: bool, fold: float | None,
    self_motion: float | None = None, clutter: bool = True,
) -> list[tuple[float, Proposal]]:
    """The proposals that :class:`pfik.ik.ParticleFilterIK`'s options describe.

    A fraction ``guided`` of the particles takes the :class:`Guided` move
    (damped least squares after a swing if ``swing``, folding beyond
    ``fold * reach`` when ``fold`` is not None and ``swing``), the rest a
    random walk of width ``sigma`` radians (``adaptive``). With
    ``self_motion`` (a share in ``(0, 1]``), ``clutter`` and the fold, that
    share of the particles of either kind, in clouds whose particles are all
    farther than ``fold * reach`` from the target, samples the target's
    self-motion family instead (:class:`SelfMotion`). The filter passes
    ``clutter`` when it has a collision checker, so free-space solves run
    exactly as without it; without the fold (the ablations of notebook 04)
    there is no self-motion either.

    Examples
    --------
    >>> [type(p).__name__ for _, p in compose(0.03, 0.75, True, (0.002, 0.2), True, 0.2)]
    ['Guided', 'RandomWalk']
    >>> [type(p).__name__ for _, p in compose(0.03, 0.75, True, (0.002, 0.2), True, 0.2, 1.0)]
    ['SelfMotion', 'SelfMotion']
    """
    pair = tuple(damping) if isinstance(damping, list | tuple | np.ndarray) else damping
    dls = DampedLeastSquares(pair, swing=bool(swing))
    move: Proposal = Guided(dls=dls, fold=Fold(fold) if fold is not None and swing else None)
    walk: Proposal = RandomWalk(sigma, adaptive=bool(adaptive))
    if self_motion is not None:
        far = 0.2 if fold is None else float(fold)
        wide = SelfMotion(otherwise=move, share=float(self_motion), far=far)  # validates
        if clutter and fold is not None and swing:  # it widens the fold: not without it
            move, walk = wide, SelfMotion(otherwise=walk, share=float(self_motion), far=far)
    mix = [(guided, move), (1.0 - guided, walk)]
    return [(f, p) for f, p in mix if f > 0]
