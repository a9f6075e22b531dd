"""The explorer's model: the scene being edited, the parameters, the pre-processing and the last run.

Nothing here draws or imports matplotlib: :class:`ExplorerModel` can be
driven from a script or a test, and :class:`pfik.viz.Explorer` is a view
over it. Every action returns ``(accepted, message)``: whether it was done,
and one sentence saying what happened or why not. A refused action leaves
the model exactly as it was.

Units: scene units for lengths, radians for angles, seconds for times.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pfik._random import seed_of
from pfik._validate import is_integer
from pfik.scene import Scene
from pfik.viz.explorer import edits
from pfik.viz.explorer.edits import Edit, apply_edit
from pfik.viz.explorer.outcome import Preprocessing, StageClouds, outcome_text, stage_clouds

__all__ = ["PARAMETERS", "ExplorerModel", "Outcome"]

FloatArray = NDArray[np.float64]
Outcome = tuple[bool, str]

#: The planner parameters the explorer has controls for (fields of :class:`pfik.planning.PlanParameters`).
PARAMETERS = ("particles", "sigma", "iterations", "tolerance", "spacing")


def _fmt_value(value: Any) -> str:
    if isinstance(value, (bool, str)):
        return repr(value)
    return f"{value:.3g}"


class ExplorerModel:
    """The state of the explorer and every action on it, without a figure.

    Parameters
    ----------
    scene : Scene, str or Path
        The scene, a scene file or the name of a bundled example.
    parameters : PlanParameters, optional
        The planner's parameters; default the planner's own defaults.
    rng : int or None
        Seed of the runs and of the map's random insertion order. ``None``
        picks one at random.
    **options
        Any field of :class:`pfik.planning.PlanParameters`, overriding
        ``parameters`` (sigma in radians, lengths in scene units).

    Attributes
    ----------
    scene : Scene
        The current (possibly edited) scene.
    parameters : PlanParameters
        The planner's parameters, with the defaults that scale with the arm
        filled in for this scene's chain.
    seed : int
        The seed of the next run.
    preprocessing : Preprocessing
        The pre-processing of the current scene (recomputed on every edit).
    result : PlanResult or None
        The last run, until the scene or the path spacing changes.

    Raises
    ------
    SceneError
        When ``scene`` names a file or example that cannot be loaded.
    PlanError
        For an invalid parameter or seed.

    Examples
    --------
    >>> model = ExplorerModel("corridor", rng=0)
    >>> model.parameters.spacing                 # reach / 24, as pfik.plan uses
    0.1
    >>> model.move_goal((1.5, 0.8))
    (False, 'Goal not moved: goal [1.5, 0.8] lies inside obstacle 0.')
    >>> model.move_goal((2.5, 2.5))
    (True, 'Goal moved to (2.50, 2.50).')
    >>> model.set_parameter("particles", 0)
    (False, 'particles not changed: expected an integer >= 1, got 0.')
    """

    def __init__(self, scene: Scene | str | Path, parameters: Any = None, *,
                 rng: int | None = 0, **options: Any) -> None:
        from pfik.io import load_scene
        from pfik.planning.parameters import PlanError, check_parameters

        if not isinstance(scene, Scene):
            scene = load_scene(scene)
        params = check_parameters(parameters, options)
        if rng is None:
            rng = seed_of(None)
        if not is_integer(rng) or rng < 0:
            raise PlanError("rng", f"expected a seed: an integer >= 0 or None, got {rng!r}")
        self.scene: Scene = scene
        self.original: Scene = scene
        self.edited = False
        # Edits never change the arm's lengths, so the filled-in defaults stay right.
        self.parameters = params.resolve(scene.chain)
        self.seed = int(rng)
        self.result: Any = None
        self._result_key: tuple[Any, int] | None = None
        self.recompute()

    # -- parameters ----------------------------------------------------------------
    def set_parameter(self, name: str, value: Any) -> Outcome:
        """Set a planner parameter, or ``"rng"`` (the seed). Returns ``(accepted, message)``.

        ``name`` is any field of :class:`pfik.planning.PlanParameters`. A
        field the pre-processing reads
        (:data:`~pfik.planning.prepare.PREPARE_PARAMETERS`) recomputes it with
        the new value; a change of ``spacing`` also drops the last run, whose
        targets were cut at the old spacing. The others apply at the next
        :meth:`run`.
        """
        from pfik.planning import SCHEMA, PlanError
        from pfik.planning.prepare import PREPARE_PARAMETERS

        if name == "rng":
            return self.set_seed(value)
        if name not in SCHEMA:
            return False, (f"Unknown parameter {name!r}: expected one of {', '.join(SCHEMA)} "
                           "or rng.")
        if SCHEMA[name].kind is int and isinstance(value, float) and value.is_integer():
            value = int(value)  # a slider's position
        try:
            new = replace(self.parameters, **{name: value})
        except PlanError as err:
            return False, f"{name} not changed: {err.reason}."
        shown = _fmt_value(getattr(new, name))
        if new == self.parameters:
            return True, f"{name} = {shown} already."
        self.parameters = new
        if name == "spacing":
            self.forget_result()
        if name in PREPARE_PARAMETERS:
            self.recompute()
        if name == "spacing":
            return True, f"spacing = {shown}: intermediate targets recomputed."
        return True, f"{name} = {shown}; press Run to plan with it."

    def set_seed(self, value: Any) -> Outcome:
        """Set the seed of the next run (an integer >= 0, or its text)."""
        try:
            seed = int(value.strip()) if isinstance(value, str) else value
        except ValueError:
            seed = None
        if not is_integer(seed) or seed < 0:
            return False, f"Seed not changed: expected an integer >= 0, got {value!r}."
        seed = int(seed)
        if seed != self.seed:
            self.seed = seed
            self.recompute()  # the map's insertion order follows the seed
        return True, f"seed = {seed}; press Run to plan with it."

    @property
    def stale(self) -> bool:
        """Whether the parameters or the seed changed since the last run."""
        return self._result_key is not None and self._result_key != (self.parameters, self.seed)

    # -- pre-processing ------------------------------------------------------------
    def recompute(self) -> Preprocessing:
        """Recompute the pre-processing of section 7 (kept as :attr:`preprocessing`).

        ``Trap(S)``, ``Traj(T)``, the shortest roadmap path from the
        end-effector of ``R_0`` to the goal, ``Opt(t, T)`` and its partition at
        the current spacing. A missing part is explained in ``problem``.
        """
        from pfik.planning import prepare

        timings: dict[str, float] = {}  # prepare's own clock: its stages, not module loading
        try:
            prep = prepare(self.scene, self.parameters, rng=self.seed, timings=timings)
        except ImportError as err:
            pre = Preprocessing(problem=f"the free-space module is not available ({err})")
        except ValueError as err:  # FreeSpaceError and friends name the argument
            pre = Preprocessing(problem=f"pre-processing failed: {err}")
        else:
            problem = prep.message or None
            if prep.reason is None and not prep.followable:
                problem = "the arm is too short for every candidate path"
            pre = Preprocessing(prep, sum(timings.values()), problem)
        self.preprocessing = pre
        return pre

    # -- the last run ---------------------------------------------------------------
    def run(self) -> Outcome:
        """Plan with the current scene, parameters and seed (the result is :attr:`result`)."""
        from pfik.planning import PlanError, plan

        try:
            result = plan(self.scene, self.parameters, rng=self.seed, record=True)
        except ImportError as err:
            return False, f"Cannot run: part of the planner is not available ({err})."
        except (PlanError, ValueError) as err:
            return False, f"Run refused: {err}."
        self.result = result
        self._result_key = (self.parameters, self.seed)
        if result.reached:
            return True, (f"Reached the goal in {result.n_poses} poses "
                          f"({result.timings['total'] * 1e3:.0f} ms).")
        return True, f"Not reached ({result.reason.replace('_', ' ')}): see the panel on the right."

    def forget_result(self) -> None:
        """Drop the last run."""
        self.result = None
        self._result_key = None

    @property
    def n_poses(self) -> int:
        """Poses of the last run (0 before a run)."""
        return 0 if self.result is None else len(self.result.configurations)

    def configuration(self, index: int) -> FloatArray:
        """Pose ``index`` of the last run, or the start pose before a run (radians)."""
        if self.result is None:
            return np.asarray(self.scene.initial, dtype=float)
        return np.asarray(self.result.configurations[index], dtype=float)

    def shown_trajectory(self) -> Any:
        """The trajectory of ``D`` the last run returned, or ``None``."""
        r = self.result
        if r is None or r.best is None:
            return None
        return r.trajectories[r.best]

    def shown_paths(self) -> tuple[FloatArray | None, FloatArray | None, FloatArray | None]:
        """Graph path, optimal path and targets: of the run's trajectory, else of the pre-processing."""
        traj = self.shown_trajectory()
        if traj is not None:
            return traj.graph_path, traj.optimal_path, traj.targets
        pre = self.preprocessing
        return pre.graph_path, pre.optimal_path, pre.targets

    def stage_clouds(self, index: int) -> StageClouds | None:
        """The particle clouds of the stage that produced pose ``index`` of the last run.

        ``None`` before a run, for ``R_0`` and for poses no stage aimed at.
        """
        traj = self.shown_trajectory()
        if traj is None or not 0 < index < len(traj.configurations) or traj.aims[index] < 0:
            return None
        return stage_clouds(self.result, self.result.best, index)

    def outcome(self) -> tuple[str, list[str], bool | None]:
        """The outcome panel: a headline, its lines and whether the goal was reached (None: no run)."""
        return outcome_text(self.preprocessing, self.result, self.stale)

    # -- editing --------------------------------------------------------------------
    def _apply(self, edit: Edit) -> Outcome:
        """Replace the scene with an edited copy, or refuse the edit."""
        new, message = apply_edit(self.scene, edit)
        if new is None:
            return False, message
        self.scene = new
        self.edited = True
        self.forget_result()
        self.recompute()
        return True, message

    def move_goal(self, xy: ArrayLike) -> Outcome:
        """Move the goal region so its centre is at ``xy`` (scene units)."""
        return self._apply(edits.goal_edit(self.scene, xy))

    def move_base(self, xy: ArrayLike) -> Outcome:
        """Move the chain's base to ``xy``, keeping the start angles."""
        return self._apply(edits.base_edit(self.scene, xy))

    def move_start(self, xy: ArrayLike) -> Outcome:
        """Choose a free start pose ``R_0`` with the end-effector at ``xy`` (:func:`~edits.start_edit`)."""
        p = self.parameters
        return self._apply(edits.start_edit(self.scene, xy, p.particles, p.sigma, self.seed))

    def move_vertex(self, obstacle: int, vertex: int, xy: ArrayLike) -> Outcome:
        """Move corner ``vertex`` of obstacle ``obstacle`` to ``xy`` (scene units)."""
        return self._apply(edits.vertex_edit(self.scene, obstacle, vertex, xy))

    def add_rectangle(self, corner: ArrayLike, opposite: ArrayLike) -> Outcome:
        """Add an axis-aligned rectangular obstacle with two opposite corners (scene units)."""
        return self._apply(edits.rectangle_edit(self.scene, corner, opposite))

    def remove_obstacle(self, obstacle: int) -> Outcome:
        """Delete obstacle number ``obstacle``."""
        return self._apply(edits.removal_edit(self.scene, obstacle))

    def reset(self) -> Outcome:
        """Go back to the scene the model was opened with."""
        self.scene = self.original
        self.edited = False
        self.forget_result()
        self.recompute()
        return True, "Scene reset to the original."

    @property
    def size(self) -> float:
        """The larger side of the environment ``B``, scene units."""
        b = self.scene.bounds
        return float(max(b[2] - b[0], b[3] - b[1]))

    def save_scene(self, path: str | Path) -> Outcome:
        """Write the current scene as TOML (loads back with :func:`pfik.load_scene`)."""
        from pfik.io import save_scene

        try:
            save_scene(self.scene, path)
        except (OSError, ValueError) as err:
            return False, f"Scene not saved: {err}."
        return True, f"Scene saved to {path}."

    def __repr__(self) -> str:
        run = "no run" if self.result is None else (
            "reached" if self.result.reached else f"not reached ({self.result.reason})")
        return (f"ExplorerModel({self.scene.name or 'scene'!r}, {len(self.scene.obstacles)} "
                f"obstacles, {run})")
