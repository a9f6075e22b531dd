"""Plan files: a plan result as JSON, loaded back with :func:`load_plan`.

A plan file holds everything a :class:`~pfik.planning.PlanResult` says: the
scene (in the scene-file structure of :mod:`pfik.io`), the parameters and
seed, the outcome and its reason, and the dictionary ``D``: every tried
trajectory with its paths, targets, configurations (radians) and mark, and
the candidate paths ruled out as too long for the arm. The trapezoidal
map and roadmap are not stored (figures rebuild them from the
scene). Floats are written with ``repr`` precision, so configurations load back
bit for bit::

    {"format": "pfik-plan", "version": 1,
     "scene": {...}, "parameters": {...}, "seed": 3,
     "reached": true, "reason": "reached", "message": "...",
     "chosen": 0, "best": 0, "final_distance": 0.0, "best_distance": 0.0,
     "stuck": null, "timings": {"map": 0.002, ...},
     "configurations": [[0.0, 0.0, 0.0], ...],
     "trajectories": [{"candidate": 1, "marked": true, "configurations": [...], ...}],
     "ruled_out": [{"candidate": 0, "stage": 11, "needed": 3.9, "optimal_path": [...]}]}

``chosen`` and ``best`` are positions in ``trajectories`` (from 0); each
trajectory's ``candidate`` is the rank of the candidate path it followed among
the roadmap's paths, shortest first (``Trajectory.index`` in Python), which
is also what ``ruled_out`` entries name.

Files that call ``candidate`` ``index`` (before 0.2) load as well. Files
written before ``ruled_out`` existed load with none ruled out, and
files without the newer timing stages (``taut``, ``checker``, ``repair``,
``follow``) load with them 0; files without ``method`` used ``"pfik"``.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from pfik._validate import is_integer, reject_non_numbers
from pfik.io import read_document, scene_from_dict, scene_to_dict
from pfik.planning.parameters import PlanError, PlanParameters
from pfik.planning.result import LATER_STAGES, STAGES, PlanResult, RuledOut, Stuck, Trajectory
from pfik.scene import PLAN_REASONS, SceneError

__all__ = ["PLAN_FORMAT", "PLAN_VERSION", "load_plan", "plan_from_dict", "plan_to_dict", "save_plan"]

PLAN_FORMAT = "pfik-plan"
PLAN_VERSION = 1


def _num(x: float) -> float | str:
    """JSON has no infinity: write it as a string."""
    return x if math.isfinite(x) else ("inf" if x > 0 else ("-inf" if x < 0 else "nan"))


def _stuck_to(s: Stuck | None) -> dict[str, Any] | None:
    if s is None:
        return None
    return {"stage": s.stage, "target": s.target.tolist(), "end_effector": s.end_effector.tolist(),
            "pose": s.pose, "distance_to_goal": s.distance_to_goal}


def _trajectory_to(t: Trajectory) -> dict[str, Any]:
    return {
        "candidate": t.index,
        "marked": t.marked,
        "final_distance": t.final_distance,
        "best_distance": t.best_distance,
        "iterations": t.iterations,
        "repairs": t.repairs,
        "attempt": t.attempt,
        "stuck": _stuck_to(t.stuck),
        "graph_path": None if t.graph_path is None else t.graph_path.tolist(),
        "optimal_path": None if t.optimal_path is None else t.optimal_path.tolist(),
        "targets": t.targets.tolist(),
        "stage_errors": [_num(float(e)) for e in t.stage_errors],
        "aims": t.aims.tolist(),
        "configurations": t.configurations.tolist(),
    }


def plan_to_dict(result: PlanResult) -> dict[str, Any]:
    """The file structure of a plan result (plain lists, numbers and strings)."""
    if not isinstance(result, PlanResult):
        raise PlanError("result", f"expected a pfik.PlanResult, got {type(result).__name__}")
    return {
        "format": PLAN_FORMAT,
        "version": PLAN_VERSION,
        "scene": scene_to_dict(result.scene),
        "parameters": result.parameters.as_dict(),
        "seed": result.seed,
        "reached": result.reached,
        "reason": result.reason,
        "message": result.message,
        "found_by": result.found_by,
        "chosen": result.chosen,
        "best": result.best,
        "final_distance": result.final_distance,
        "best_distance": result.best_distance,
        "stuck": _stuck_to(result.stuck),
        "timings": dict(result.timings),
        "configurations": result.configurations.tolist(),
        "trajectories": [_trajectory_to(t) for t in result.trajectories],
        "ruled_out": [{"candidate": r.index, "stage": r.stage, "needed": r.needed,
                       "optimal_path": r.optimal_path.tolist()} for r in result.ruled_out],
    }


def save_plan(result: PlanResult, path: str | Path) -> Path:
    """Write a plan result to ``path`` as JSON; :func:`load_plan` reads it back.

    Examples
    --------
    >>> import pfik, tempfile, pathlib
    >>> result = pfik.plan(pfik.load_scene("far_goal"), rng=1)
    >>> path = save_plan(result, pathlib.Path(tempfile.mkdtemp()) / "far.json")
    >>> pfik.load_plan(path).reason
    'beyond_reach'
    """
    path = Path(path)
    path.write_text(json.dumps(plan_to_dict(result), indent=1) + "\n", encoding="utf-8")
    return path


# -- reading --------------------------------------------------------------------
class _Reader:
    """Typed access to a JSON object that names the field in every error."""

    def __init__(self, data: Any, where: str) -> None:
        if not isinstance(data, dict):
            raise PlanError(where or "<file>", f"expected an object, got {type(data).__name__}")
        self.data = data
        self.where = where

    def name(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def get(self, key: str) -> Any:
        if key not in self.data:
            raise PlanError(self.name(key), "missing required key")
        return self.data[key]

    def number(self, key: str) -> float:
        v = self.get(key)
        if isinstance(v, str) and v in ("inf", "-inf", "nan"):
            return float(v)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise PlanError(self.name(key), f"expected a number, got {v!r}")
        return float(v)

    def either(self, key: str, older: str) -> str:
        """``key``, or the ``older`` name of the same field when only that is present."""
        return older if key not in self.data and older in self.data else key

    def integer(self, key: str, optional: bool = False) -> int | None:
        v = self.get(key)
        if v is None and optional:
            return None
        if not is_integer(v):
            raise PlanError(self.name(key), f"expected an integer{' or null' if optional else ''}, "
                            f"got {v!r}")
        return v

    def boolean(self, key: str) -> bool:
        v = self.get(key)
        if not isinstance(v, bool):
            raise PlanError(self.name(key), f"expected true or false, got {v!r}")
        return v

    def array(self, key: str, shape: tuple[int, ...], optional: bool = False) -> Any:
        v = self.get(key)
        if v is None and optional:
            return None
        if isinstance(v, list):  # the only strings pfik writes: non-finite numbers
            v = [float(x) if isinstance(x, str) and x in ("inf", "-inf", "nan") else x for x in v]
        try:
            reject_non_numbers(v, self.name(key), f"numbers of shape {_shape(shape)}")
        except ValueError as err:
            raise PlanError(self.name(key), str(err).partition(": ")[2]) from None
        try:
            arr = np.array(v, dtype=float)
        except (TypeError, ValueError):
            raise PlanError(self.name(key), f"expected numbers of shape {_shape(shape)}") from None
        if len(v) == 0 and len(shape) == 2:
            arr = arr.reshape(0, shape[1] if shape[1] != -1 else 0)
        if arr.ndim != len(shape) or any(s not in (-1, a) for s, a in zip(shape, arr.shape, strict=True)):
            raise PlanError(self.name(key),
                            f"expected shape {_shape(shape)}, got shape {arr.shape}")
        return arr


def _shape(shape: tuple[int, ...]) -> str:
    return "(" + ", ".join("n" if s == -1 else str(s) for s in shape) + ")"


def _stuck_from(data: Any, where: str) -> Stuck | None:
    if data is None:
        return None
    r = _Reader(data, where)
    return Stuck(stage=int(r.integer("stage")), target=r.array("target", (2,)),
                 end_effector=r.array("end_effector", (2,)), pose=int(r.integer("pose")),
                 distance_to_goal=r.number("distance_to_goal"))


def plan_from_dict(data: Any) -> PlanResult:
    """Rebuild a :class:`~pfik.planning.PlanResult` from the file structure above."""
    r = _Reader(data, "")
    if r.get("format") != PLAN_FORMAT:
        raise PlanError("format", f"expected {PLAN_FORMAT!r}, got {r.get('format')!r}")
    if r.get("version") != PLAN_VERSION:
        raise PlanError("version",
                        f"this pfik reads plan format version {PLAN_VERSION}, got {r.get('version')!r}")
    try:
        scene = scene_from_dict(r.get("scene"))
    except SceneError as err:
        raise PlanError(f"scene.{err.field}", err.reason) from None
    n = scene.chain.n_links
    params_data = r.get("parameters")
    if not isinstance(params_data, dict):
        raise PlanError("parameters", f"expected an object, got {params_data!r}")
    unknown = set(params_data) - set(PlanParameters.names())
    if unknown:
        raise PlanError(f"parameters.{sorted(unknown)[0]}", "unknown parameter")
    try:
        params = PlanParameters(**params_data)
    except PlanError as err:
        raise PlanError(f"parameters.{err.field}", err.reason) from None
    reason = r.get("reason")
    if reason not in PLAN_REASONS:
        raise PlanError("reason", f"expected one of {PLAN_REASONS}, got {reason!r}")
    reached = r.boolean("reached")
    if reached != (reason == "reached"):
        raise PlanError("reason", f"reason {reason!r} contradicts reached = {reached}")
    timings_data = r.get("timings")
    if not isinstance(timings_data, dict):
        raise PlanError("timings", f"expected an object, got {timings_data!r}")
    tr = _Reader(timings_data, "timings")
    timings = {k: tr.number(k) if k in timings_data or k not in LATER_STAGES else 0.0
               for k in STAGES}
    raw = r.get("trajectories")
    if not isinstance(raw, list):
        raise PlanError("trajectories", f"expected a list, got {raw!r}")
    tried = []
    for i, item in enumerate(raw):
        t = _Reader(item, f"trajectories[{i}]")
        q = t.array("configurations", (-1, n))
        aims = t.array("aims", (len(q),)).astype(np.int64)
        tried.append(Trajectory(
            index=int(t.integer(t.either("candidate", "index"))),
            graph_path=t.array("graph_path", (-1, 2), optional=True),
            optimal_path=t.array("optimal_path", (-1, 2), optional=True),
            targets=t.array("targets", (-1, 2)),
            configurations=q,
            aims=aims,
            stage_errors=t.array("stage_errors", (-1,)),
            marked=t.boolean("marked"),
            final_distance=t.number("final_distance"),
            best_distance=t.number("best_distance"),
            stuck=_stuck_from(t.get("stuck"), f"trajectories[{i}].stuck"),
            iterations=int(t.integer("iterations")),
            repairs=int(t.integer("repairs")),
            attempt=int(t.integer("attempt")),
        ))
    chosen = r.integer("chosen", optional=True)
    best = r.integer("best", optional=True)
    for key, value in (("chosen", chosen), ("best", best)):
        if value is not None and not 0 <= value < len(tried):
            raise PlanError(key, f"expected an index into the {len(tried)} trajectories, "
                            f"got {value}")
    raw_ruled = data.get("ruled_out", []) if isinstance(data, dict) else []
    if not isinstance(raw_ruled, list):
        raise PlanError("ruled_out", f"expected a list, got {raw_ruled!r}")
    ruled_out = []
    for i, item in enumerate(raw_ruled):
        u = _Reader(item, f"ruled_out[{i}]")
        ruled_out.append(RuledOut(index=int(u.integer(u.either("candidate", "index"))),
                                  stage=int(u.integer("stage")),
                                  needed=u.number("needed"),
                                  optimal_path=u.array("optimal_path", (-1, 2))))
    # Files written before the fallback existed: a reached plan was the filter's.
    found_by = (data.get("found_by", "particle_filter" if reached else None)
                if isinstance(data, dict) else None)
    if found_by is not None and not isinstance(found_by, str):
        raise PlanError("found_by", f"expected a string or null, got {found_by!r}")
    return PlanResult(
        scene=scene,
        reached=reached,
        reason=reason,
        configurations=r.array("configurations", (-1, n)),
        trajectories=tuple(tried),
        chosen=chosen,
        best=best,
        final_distance=r.number("final_distance"),
        best_distance=r.number("best_distance"),
        stuck=_stuck_from(r.get("stuck"), "stuck"),
        timings=timings,
        parameters=params,
        message=str(r.get("message")),
        seed=r.integer("seed", optional=True),
        free_space=None,
        ruled_out=tuple(ruled_out),
        found_by=found_by,
    )


def load_plan(path: str | Path) -> PlanResult:
    """Read a plan file written by :func:`save_plan` (or ``pfik plan --json``).

    Raises
    ------
    PlanError
        When the file is missing, not JSON, or not a valid plan; the message
        names the file, the field and the reason.
    """
    data = read_document(path, PlanError, kind="JSON")
    try:
        return plan_from_dict(data)
    except PlanError as err:
        raise PlanError(err.field, err.reason, str(path)) from None
    except RecursionError:
        raise PlanError("<file>", "nested too deeply to be a plan", str(path)) from None
