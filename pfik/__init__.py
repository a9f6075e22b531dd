"""pfik: collision-free motions for planar kinematic chains.

An implementation of *Using Particle Filters to Find Free Obstacle Trajectories
for a Kinematic Chain*: a trapezoidal map of the free space gives the
end-effector a free path, and a particle filter over joint angles (inverse
kinematics as state estimation) makes the whole arm follow it without touching
an obstacle.

Lengths are in scene units and angles in radians throughout.

Examples
--------
>>> import pfik
>>> arm = pfik.Chain([1.0, 0.8, 0.6])
>>> arm.end_effector([0.0, 0.0, 0.0]).tolist()
[2.4, 0.0]
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from pfik._lazy import lazy_names
from pfik._version import __version__
from pfik.chain import Chain, wrap_angles
from pfik.errors import PfikError
from pfik.io import bundled_scenes, load_scene, save_scene
from pfik.scene import Expected, Goal, Scene, SceneError

# The heavier parts load on first use, so `import pfik` stays quick for a
# forward-kinematics query (PEP 562 module __getattr__).
_LAZY = {
    "CollisionChecker": "pfik.collision",
    "ParticleFilterIK": "pfik.ik",
    "IKResult": "pfik.ik",
    "solve_ik": "pfik.ik",
    "TrapezoidalMap": "pfik.freespace",
    "Roadmap": "pfik.freespace",
    "optimal_path": "pfik.freespace",
    "partition": "pfik.freespace",
    "plan": "pfik.planning",
    "prepare": "pfik.planning",
    "PlanParameters": "pfik.planning",
    "PlanError": "pfik.planning",
    "PlanResult": "pfik.planning",
    "load_plan": "pfik.planning",
    "save_plan": "pfik.planning",
}

__all__ = [
    "Chain",
    "CollisionChecker",
    "Expected",
    "Goal",
    "IKResult",
    "ParticleFilterIK",
    "PfikError",
    "PlanError",
    "PlanParameters",
    "PlanResult",
    "Roadmap",
    "Scene",
    "SceneError",
    "TrapezoidalMap",
    "__version__",
    "bundled_scenes",
    "load_plan",
    "load_scene",
    "optimal_path",
    "partition",
    "plan",
    "prepare",
    "save_plan",
    "save_scene",
    "solve_ik",
    "wrap_angles",
]


# The subpackages and modules the documentation names as ``pfik.<module>.<name>``:
# reachable after a bare ``import pfik``, each loaded on first use.
_SUBMODULES = ("collision", "experiments", "extras", "freespace", "ik", "outputs", "passages",
               "planning", "presets", "quaternion", "trajectory", "viz")

__getattr__, _ = lazy_names(__name__, _LAZY, _SUBMODULES)


def __dir__() -> list[str]:
    return sorted(__all__)


if TYPE_CHECKING:  # pragma: no cover
    from pfik.collision import CollisionChecker
    from pfik.freespace import Roadmap, TrapezoidalMap, optimal_path, partition
    from pfik.ik import IKResult, ParticleFilterIK, solve_ik
    from pfik.planning import (
        PlanError,
        PlanParameters,
        PlanResult,
        load_plan,
        plan,
        prepare,
        save_plan,
    )
