"""The gallery's figures: every bundled scene planned at build time (seed 0).

Each figure is drawn by pfik itself when the docs are built, so it shows what
the current code does: the pose sequence of the returned trajectory (faded to
solid), the end-effector's trace, and the outcome in the title, with its
reason when the goal is not reached.
"""

from __future__ import annotations

from collections.abc import Callable

import matplotlib.pyplot as plt

import pfik
from pfik.io import bundled_scenes
from pfik.viz.plan import draw_poses
from pfik.viz.scene import FONT_SIZE


def scene(name: str) -> None:
    """Plan the bundled scene ``name`` with seed 0 and draw its poses."""
    result = pfik.plan(pfik.load_scene(name), rng=0, progress=False)
    _, ax = plt.subplots(figsize=(5.2, 5.2), layout="constrained")
    draw_poses(ax, result)
    outcome = "reached" if result.reached else f"not reached: {result.reason.replace('_', ' ')}"
    ax.set_title(f"{name}: {outcome}, {result.n_poses} poses", fontsize=FONT_SIZE + 1)
    ax.set_xlabel("x (scene units)", fontsize=FONT_SIZE)
    ax.set_ylabel("y (scene units)", fontsize=FONT_SIZE)
    ax.tick_params(labelsize=FONT_SIZE)


def _drawer(name: str) -> Callable[[], None]:
    """A function of no arguments drawing ``name``: the plot directive calls one by name."""

    def draw() -> None:
        scene(name)

    draw.__doc__ = f"The bundled scene {name!r} planned with seed 0."
    return draw


# One function per scene, named after it, for ``.. plot:: plots/gallery.py <name>``.
for _name in bundled_scenes():
    globals()[_name] = _drawer(_name)
