"""The planner of section 6 as a composition of public parts.

* :mod:`~pfik.planning.parameters` -- :class:`PlanParameters` and
  :data:`SCHEMA`, the one declaration of every parameter (type, default,
  unit, range, help) from which the command line, the explorer and the
  sweeps are generated.
* :mod:`~pfik.planning.prepare` -- :func:`prepare`: the map ``Trap(S)``, the
  roadmap ``Traj(T)``, the candidate paths ``Opt(t, T)`` with their targets
  and the taut-arm ruling, before any IK.
* :mod:`~pfik.planning.follow` -- :func:`follow`: the arm following one path,
  a filter stage per target, every motion certified free;
  :func:`make_filters` builds the filters.
* :mod:`~pfik.planning.plan` -- :func:`plan`, the loop over the two.
* :mod:`~pfik.planning.withdraw` -- :func:`withdrawal`: an arm that starts in
  a passage drawn out along its own body (``plan(..., withdraw=True)``; beyond
  the paper).
* :mod:`~pfik.planning.result` -- :class:`PlanResult` and its parts.
* :mod:`~pfik.planning.io` -- plan files (:func:`save_plan`, :func:`load_plan`).

Examples
--------
>>> import numpy as np, pfik
>>> from pfik.planning import prepare
>>> scene = pfik.load_scene("gap")
>>> prep = prepare(scene, rng=0)
>>> result = pfik.plan(scene, rng=0)
>>> bool(np.array_equal(result.trajectories[0].optimal_path, prep.candidates[0].optimal_path))
True
"""

from pfik.planning.follow import StageFilter, clearance_levels, follow, make_filters
from pfik.planning.io import PLAN_FORMAT, PLAN_VERSION, load_plan, plan_from_dict, plan_to_dict, save_plan
from pfik.planning.parameters import (
    CLEARANCE_LEVELS,
    METHODS,
    RELATIVE_DEFAULTS,
    SCHEMA,
    ParameterSpec,
    PlanError,
    PlanParameters,
)
from pfik.planning.plan import plan
from pfik.planning.prepare import Candidate, Preparation, prepare, reach_interval, taut_ruling, within_reach
from pfik.planning.result import (
    LATER_STAGES,
    STAGES,
    FreeSpace,
    PlanResult,
    RuledOut,
    StageRecord,
    Stuck,
    Trajectory,
)
from pfik.planning.withdraw import Withdrawal, withdrawal

__all__ = [
    "CLEARANCE_LEVELS",
    "LATER_STAGES",
    "METHODS",
    "PLAN_FORMAT",
    "PLAN_VERSION",
    "RELATIVE_DEFAULTS",
    "SCHEMA",
    "STAGES",
    "Candidate",
    "FreeSpace",
    "ParameterSpec",
    "PlanError",
    "PlanParameters",
    "PlanResult",
    "Preparation",
    "RuledOut",
    "StageFilter",
    "StageRecord",
    "Stuck",
    "Trajectory",
    "Withdrawal",
    "clearance_levels",
    "follow",
    "load_plan",
    "make_filters",
    "plan",
    "plan_from_dict",
    "plan_to_dict",
    "prepare",
    "reach_interval",
    "save_plan",
    "taut_ruling",
    "withdrawal",
    "within_reach",
]
