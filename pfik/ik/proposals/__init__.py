"""Proposals of the predict stage, one move per module, each with its maths.

* :class:`RandomWalk` -- the paper's Gaussian random walk (:mod:`.random_walk`);
* :class:`Swing` -- turn the base onto the target's direction (:mod:`.swing`);
* :class:`DampedLeastSquares` -- the damped least-squares step (:mod:`.dls`);
* :class:`Fold` -- fold one joint to the target's distance, then swing (:mod:`.fold`);
* :class:`Guided` -- pfik's composition of the last three (:mod:`.guided`);
* :class:`SelfMotion` -- spread poses over the target's whole family of exact
  solutions (:mod:`.self_motion`), for clutter.

A filter mixes proposals with fractions: each particle, each iteration, takes
the proposal its draw falls in (:class:`pfik.ik.cloud.FilterSpec`).
"""

from pfik.ik.proposals import dls, fold, random_walk, self_motion, swing  # the modules: pages for their maths
from pfik.ik.proposals.base import Move, Proposal, View, view_of
from pfik.ik.proposals.dls import DampedLeastSquares
from pfik.ik.proposals.fold import Fold
from pfik.ik.proposals.guided import Guided
from pfik.ik.proposals.random_walk import RandomWalk
from pfik.ik.proposals.self_motion import SelfMotion
from pfik.ik.proposals.swing import Swing

__all__ = [
    "DampedLeastSquares",
    "Fold",
    "Guided",
    "Move",
    "Proposal",
    "RandomWalk",
    "SelfMotion",
    "Swing",
    "View",
    "dls",
    "fold",
    "random_walk",
    "self_motion",
    "swing",
    "view_of",
]
