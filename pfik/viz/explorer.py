"""The explorer: the graphical tool of section 7, for clicking and seeing what happens.

Section 7 of the paper describes a tool that shows the pre-processing of a
scene before running it -- the trapezoidal map of the obstacles, the graph
path through it, the optimal path the end-effector will follow -- and then
runs the arm towards the target. :class:`Explorer` is that tool as one
matplotlib figure with widgets, so it works wherever matplotlib is
interactive: a desktop window (``pfik gui corridor``, or any interactive
backend) and a Jupyter notebook with the ipympl widget backend
(``%matplotlib widget``).

What the figure offers
----------------------
* **Layers**, each a group of artists toggled by a check box: the
  trapezoidal map ``Trap(S)``, the roadmap graph ``Traj(T)``, the initial
  (graph) path, the optimal path ``Opt(t, T)``, the intermediate targets of
  its partition, the pose sequence of the last run, the particle clouds of
  the filter and the arm's reach.
* **Parameters** of the planner as sliders (particles, sigma, iterations per
  stage, tolerance, path spacing) and the seed as a text box.
* **Run** plans with :func:`pfik.plan` and plays the pose sequence; the panel
  shows the outcome (reached or why not, final distance, time, poses) and
  which trajectory of the dictionary ``D`` was used. The pose slider scrubs
  through the motion; with the particle layer on, it shows the clouds of the
  filter at the stage that produced the pose on screen.
* **Editing**: a click moves the goal; shift+click moves the base and
  ctrl+click (or alt+click) puts the end-effector of the start pose at the
  click (or choose what a click does with the buttons beside the scene). Drag an
  obstacle corner to reshape it, drag in "add rectangle" mode for a new
  obstacle, click one in "remove obstacle" mode to delete it. Every edit goes
  through :meth:`pfik.Scene.replace`, so an invalid one (an obstacle over the
  base, a goal inside an obstacle, a start pose in collision) is refused with
  a message in the figure and the scene stays as it was.
* **Saving** the scene (TOML, loads back with :func:`pfik.load_scene`), the
  figure (PNG) and the animation of the last run (GIF).

Every control is also a method (:meth:`Explorer.move_goal`,
:meth:`Explorer.set_parameter`, :meth:`Explorer.run`, ...), so a notebook
without widgets -- or a test -- can drive the same figure from code.

Units: scene units for lengths, radians for angles, seconds for times.
"""

from __future__ import annotations

import functools
import importlib
import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backend_bases import FigureCanvasBase, MouseButton, MouseEvent
from matplotlib.collections import LineCollection
from matplotlib.patches import Circle
from matplotlib.patches import Polygon as PolygonPatch
from matplotlib.widgets import Button, CheckButtons, RadioButtons, Slider, TextBox
from numpy.typing import ArrayLike, NDArray

from pfik._validate import is_integer
from pfik.chain import Chain
from pfik.scene import Goal, Scene, SceneError
from pfik.viz.scene import COLORS, draw_arm, draw_scene

__all__ = ["LAYERS", "MODES", "PARAMETERS", "Explorer", "Preprocessing"]

FloatArray = NDArray[np.float64]
_log = logging.getLogger(__name__)
_F = TypeVar("_F", bound=Callable[..., Any])

#: The toggleable layers, in the order of the check boxes.
LAYERS = (
    "trapezoidal map",
    "roadmap graph",
    "initial path",
    "optimal path",
    "intermediate targets",
    "pose sequence",
    "particle clouds",
    "reach",
)

#: What a plain click in the scene does, in the order of the radio buttons.
MODES = ("move goal", "move base", "move start pose", "add rectangle", "remove obstacle")

#: The planner parameters the sliders control (keywords of :func:`pfik.plan`).
PARAMETERS = ("particles", "sigma", "iterations", "tolerance", "spacing")

_DEFAULT_LAYERS = ("trapezoidal map", "initial path", "optimal path", "intermediate targets",
                   "pose sequence")
_INTEGER = {"particles", "iterations"}
_PICK_PIXELS = 9.0  # how close (in pixels) a press must be to grab an obstacle corner
_MAX_GHOSTS = 24  # faded poses drawn in the pose-sequence layer
_REFUSED, _INFO, _DONE = "#b2182b", "#444444", "#1a7f37"
_CLOUD, _GHOST, _MAP_EDGE, _ROADMAP = "#7b3294", "#6f8fc7", "#5b84b1", "#4a6f94"
_LAYER_COLORS = {
    "trapezoidal map": _MAP_EDGE, "roadmap graph": _ROADMAP, "initial path": COLORS["path"],
    "optimal path": "#c98a1b", "intermediate targets": COLORS["targets"],
    "pose sequence": _GHOST, "particle clouds": _CLOUD, "reach": "#555555",
}


@dataclass
class Preprocessing:
    """The pre-processing of section 7 for the current scene and parameters.

    Attributes
    ----------
    tmap : TrapezoidalMap or None
        ``Trap(S)``, the trapezoidal map of the obstacles.
    roadmap : Roadmap or None
        ``Traj(T)``, the graph of possible end-effector paths.
    graph_path : (k, 2) ndarray or None
        The shortest roadmap path from the end-effector to the goal, scene units.
    optimal_path : (k, 2) ndarray or None
        ``Opt(t, T)`` for that path: its nodes slid along their walls.
    targets : (m, 2) ndarray or None
        The intermediate targets: the optimal path cut at ``spacing``.
    seconds : float
        Time the pre-processing took.
    problem : str or None
        Why a part is missing (no free path, free-space module unavailable, ...).
    """

    tmap: Any = None
    roadmap: Any = None
    graph_path: FloatArray | None = None
    optimal_path: FloatArray | None = None
    targets: FloatArray | None = None
    seconds: float = 0.0
    problem: str | None = None


def _guarded(method: _F) -> _F:
    """Run a widget or mouse callback so that no error escapes as a traceback.

    Expected refusals are handled inside the methods; this is the last line of
    defence for the unexpected, which is logged and reported in the figure.
    """

    @functools.wraps(method)
    def wrapper(self: Explorer, *args: Any, **kwargs: Any) -> Any:
        try:
            return method(self, *args, **kwargs)
        except Exception as err:
            _log.exception("explorer callback %s failed", method.__name__)
            self._say(f"Internal error ({type(err).__name__}): {err}", _REFUSED)
            return None

    return wrapper  # type: ignore[return-value]


def _fmt_point(p: ArrayLike) -> str:
    x, y = np.asarray(p, dtype=float)
    return f"({x:.2f}, {y:.2f})"


class Explorer:
    """An interactive figure for a scene: pre-processing layers, parameters, runs, edits.

    Parameters
    ----------
    scene : Scene, str or Path
        The scene, a scene file or the name of a bundled example.
    particles, sigma, iterations, tolerance, spacing : optional
        Initial planner parameters (see :class:`pfik.planner.PlanParameters`;
        sigma in radians, tolerance and spacing in scene units).
    rng : int or None
        Seed of the runs and of the map's random insertion order; shown in the
        seed box so a run can be repeated. ``None`` picks one at random.
    layers : sequence of str, optional
        The layers shown at first (names from :data:`LAYERS`); default the map,
        the paths, the targets and the pose sequence.
    directory : str or Path
        Where the save buttons write their files. Default the working directory.
    figsize : (float, float)
        Figure size in inches.

    Attributes
    ----------
    scene : Scene
        The current (possibly edited) scene.
    fig : matplotlib.figure.Figure
        The figure; ``ax`` is its scene axes.
    preprocessing : Preprocessing
        The pre-processing of the current scene (recomputed on every edit).
    result : PlanResult or None
        The last run, until the scene or the path spacing changes.
    mode : str
        What a plain click does (one of :data:`MODES`).

    Raises
    ------
    SceneError
        When ``scene`` names a file or example that cannot be loaded.
    PlanError
        For an invalid initial parameter.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from pfik.viz.explorer import Explorer
    >>> ex = Explorer("corridor", rng=0)
    >>> ex.move_goal((2.5, 2.5))        # inside B and free: accepted
    True
    >>> ex.move_goal((1.5, 0.8))        # inside the box: refused, goal unchanged
    False
    >>> ex.message
    'Goal not moved: goal [1.5, 0.8] lies inside obstacle 0.'
    >>> ex.scene.goal.center.tolist()
    [2.5, 2.5]
    >>> ex.set_layer("roadmap graph", True)
    >>> len(ex.layer_artists("roadmap graph")) > 0
    True
    """

    def __init__(
        self,
        scene: Scene | str | Path,
        *,
        particles: int = 25,
        sigma: float = 0.03,
        iterations: int = 5,
        tolerance: float = 1e-3,
        spacing: float = 0.1,
        rng: int | None = 0,
        layers: Sequence[str] | None = None,
        directory: str | Path = ".",
        figsize: tuple[float, float] = (13.0, 8.0),
    ) -> None:
        from pfik.io import load_scene
        from pfik.planner import PlanError, PlanParameters

        if not isinstance(scene, Scene):
            scene = load_scene(scene)
        # Validate the numbers the way the planner will, so a bad one fails here.
        PlanParameters(particles=particles, sigma=sigma, iterations=iterations,
                       tolerance=tolerance, spacing=spacing)
        if rng is None:
            rng = int(np.random.default_rng().integers(0, 10_000))
        if not is_integer(rng) or rng < 0:
            raise PlanError("rng", f"expected a seed: an integer >= 0 or None, got {rng!r}")
        shown = _DEFAULT_LAYERS if layers is None else tuple(layers)
        unknown = [name for name in shown if name not in LAYERS]
        if unknown:
            raise ValueError(f"layers: unknown layer {unknown[0]!r}; expected names from {LAYERS}")

        self.scene: Scene = scene
        self._original = scene
        self._params: dict[str, float] = {
            "particles": int(particles), "sigma": float(sigma), "iterations": int(iterations),
            "tolerance": float(tolerance), "spacing": float(spacing),
        }
        self.seed = int(rng)
        self.directory = Path(directory)
        self.mode = MODES[0]
        self.preprocessing = Preprocessing()
        self.result: Any = None
        self._result_settings: dict[str, float] | None = None
        self._clouds: dict[int, Any] = {}
        self._cloud_checker: Any = None
        self._edited = False
        self._visible = {name: name in shown for name in LAYERS}
        self._layers: dict[str, list[Artist]] = {name: [] for name in LAYERS}
        self._scene_artists: list[Artist] = []
        self._frame_artists: list[Artist] = []
        self._ghost: Artist | None = None
        self._drag: tuple[Any, ...] | None = None
        self._map_cache: tuple[Any, ...] | None = None
        self._timer: Any = None
        self.playing = False
        self._displayed = False
        self.frame = 0

        # Built with interactive mode off, so that show() decides where and
        # when the figure appears (and Jupyter does not show it twice).
        with plt.ioff():
            self.fig = plt.figure(figsize=figsize)
        self.ax: Axes = self.fig.add_axes((0.04, 0.17, 0.54, 0.76))
        if self._live:
            self._build_controls()
        else:
            # Each new slider asks for a redraw, which a bare canvas does at
            # once: skip those, nothing is on screen yet.
            self.fig.canvas.draw_idle = lambda *args, **kwargs: None  # type: ignore[method-assign]
            try:
                self._build_controls()
            finally:
                del self.fig.canvas.draw_idle
        self._message = self.fig.text(0.04, 0.075, "", fontsize=9.5, color=_INFO, va="top",
                                      linespacing=1.3)
        self.fig.text(
            0.04, 0.02,
            "click: move goal   shift+click: move base   ctrl/alt+click: move start pose   "
            "drag a corner: reshape an obstacle",
            fontsize=8, color="0.45", va="center",
        )
        self._cids = [
            self.fig.canvas.mpl_connect("button_press_event", self._on_press),
            self.fig.canvas.mpl_connect("motion_notify_event", self._on_motion),
            self.fig.canvas.mpl_connect("button_release_event", self._on_release),
        ]
        self._draw_scene()
        self.recompute()
        self._say("Ready: click in the scene to move the goal, or press Run.", _INFO)

    # -- the controls -----------------------------------------------------------
    def _build_controls(self) -> None:
        fig = self.fig
        fig.text(0.62, 0.955, "Layers", fontsize=10, weight="bold")
        # The labels take the colours of their layers: the check boxes double as the legend.
        self._checks = CheckButtons(fig.add_axes((0.62, 0.66, 0.17, 0.285)), list(LAYERS),
                                    [self._visible[name] for name in LAYERS],
                                    label_props={"color": [_LAYER_COLORS[name] for name in LAYERS]})
        self._checks.on_clicked(self._on_layer_clicked)
        fig.text(0.805, 0.955, "A click in the scene will", fontsize=10, weight="bold")
        self._radio = RadioButtons(fig.add_axes((0.805, 0.66, 0.175, 0.285)), list(MODES), active=0)
        self._radio.on_clicked(self._on_mode_clicked)

        size = float(max(self.scene.bounds[2] - self.scene.bounds[0],
                         self.scene.bounds[3] - self.scene.bounds[1]))
        p = self._params
        specs = {
            # name: (label, low, high, step, initial slider value)
            "particles": ("particles", 1, 60, 1, p["particles"]),
            "sigma": ("sigma (rad)", 0.005, 0.1, 0.001, p["sigma"]),
            "iterations": ("iterations / stage", 1, 50, 1, p["iterations"]),
            "tolerance": ("tolerance (log10)", -6.0, -1.0, 0.25, math.log10(p["tolerance"])),
            "spacing": ("path spacing", round(0.01 * size, 3), round(0.25 * size, 3), None,
                        p["spacing"]),
        }
        self._sliders: dict[str, Slider] = {}
        for row, (name, (label, low, high, step, value)) in enumerate(specs.items()):
            ax = fig.add_axes((0.72, 0.595 - 0.042 * row, 0.18, 0.028))
            slider = Slider(ax, label, min(low, value), max(high, value), valinit=value,
                            valstep=step)
            slider.on_changed(functools.partial(self._on_slider, name))
            self._sliders[name] = slider
        self._sliders["tolerance"].valtext.set_text(f"{p['tolerance']:.1e}")

        self._seed_box = _TextBox(fig.add_axes((0.66, 0.36, 0.08, 0.04)), "seed ",
                                 initial=str(self.seed))
        self._seed_box.on_submit(self._on_seed)
        stem = self.scene.name or "scene"
        self._file_box = _TextBox(fig.add_axes((0.83, 0.36, 0.15, 0.04)), "save as ", initial=stem)

        def button(x: float, y: float, label: str, action: Callable[[], Any]) -> Button:
            b = Button(fig.add_axes((x, y, 0.115, 0.045)), label)
            b.on_clicked(lambda _event: self._click_action(action))
            return b

        self._buttons = {
            "run": button(0.62, 0.295, "Run", self.run),
            "play": button(0.74, 0.295, "Play / pause", self.toggle_play),
            "reset": button(0.86, 0.295, "Reset scene", self.reset),
            "save scene": button(0.62, 0.24, "Save scene", self.save_scene),
            "save figure": button(0.74, 0.24, "Save figure", self.save_figure),
            "save animation": button(0.86, 0.24, "Save GIF", self.save_animation),
        }
        self._buttons["run"].color = "#cfe3f7"
        self._buttons["run"].hovercolor = "#a9cdf0"
        self._buttons["run"].ax.set_facecolor("#cfe3f7")

        self._pose_slider = Slider(fig.add_axes((0.09, 0.1, 0.44, 0.03)), "pose", 0, 1,
                                   valinit=0, valstep=1)
        self._pose_slider.on_changed(self._on_pose_slider)
        self._outcome_head = fig.text(0.62, 0.215, "", fontsize=10.5, weight="bold", va="top")
        self._outcome = fig.text(0.62, 0.18, "", fontsize=9, va="top", linespacing=1.45)
        if not self._live:
            for widget in (*self._sliders.values(), *self._buttons.values(), self._pose_slider,
                           self._checks, self._radio, self._seed_box, self._file_box):
                widget.drawon = False

    @_guarded
    def _click_action(self, action: Callable[[], Any]) -> None:
        action()

    @_guarded
    def _on_layer_clicked(self, label: str | None) -> None:
        if label is None:
            return
        index = LAYERS.index(label)
        self._show_layer(label, bool(self._checks.get_status()[index]))

    @_guarded
    def _on_mode_clicked(self, label: str | None) -> None:
        if label in MODES:
            self.mode = label
            self._say(f"A click in the scene will now {label}.", _INFO)

    @_guarded
    def _on_slider(self, name: str, value: float) -> None:
        if name == "tolerance":
            self._sliders["tolerance"].valtext.set_text(f"{10.0 ** value:.1e}")
            value = 10.0 ** value
        self._store_parameter(name, value)

    @_guarded
    def _on_seed(self, text: str) -> None:
        try:
            seed = int(text.strip())
            if seed < 0:
                raise ValueError
        except ValueError:
            self._say(f"Seed not changed: expected an integer >= 0, got {text!r}.", _REFUSED)
            self._seed_box.set_val(str(self.seed))
            return
        if seed != self.seed:
            self.seed = seed
            self._after_parameter_change("seed")

    @_guarded
    def _on_pose_slider(self, value: float) -> None:
        self._draw_frame(round(value))

    # -- parameters ---------------------------------------------------------------
    @property
    def parameters(self) -> dict[str, float]:
        """The current planner parameters (keywords of :func:`pfik.plan`), plus ``rng``."""
        return {**self._params, "rng": self.seed}

    def set_parameter(self, name: str, value: float) -> bool:
        """Set a planner parameter (or ``"rng"``, the seed) as its control would.

        Parameters
        ----------
        name : str
            One of :data:`PARAMETERS` or ``"rng"``.
        value : float
            The new value (sigma in radians, tolerance and spacing in scene
            units). An invalid value is refused with a message.

        Returns
        -------
        bool
            Whether the value was accepted.
        """
        if name == "rng":
            with _silenced(self._seed_box):
                self._seed_box.set_val(str(value))
            self._on_seed(str(value))
            return self.seed == value
        if name not in PARAMETERS:
            self._say(f"Unknown parameter {name!r}: expected one of {', '.join(PARAMETERS)} or rng.",
                      _REFUSED)
            return False
        if not self._store_parameter(name, value):
            return False
        slider = self._sliders[name]
        shown = math.log10(value) if name == "tolerance" else value
        if not slider.valmin <= shown <= slider.valmax:
            # The slider cannot show it; widen its range rather than clip the value.
            slider.valmin, slider.valmax = min(slider.valmin, shown), max(slider.valmax, shown)
            slider.ax.set_xlim(slider.valmin, slider.valmax)
        with _silenced(slider):
            slider.set_val(shown)
        if name == "tolerance":
            slider.valtext.set_text(f"{value:.1e}")
        return True

    def _store_parameter(self, name: str, value: float) -> bool:
        from pfik.planner import PlanError, PlanParameters

        value = round(value) if name in _INTEGER else float(value)
        try:
            PlanParameters(**{name: value})
        except PlanError as err:
            self._say(f"{name} not changed: {err.reason}.", _REFUSED)
            return False
        if self._params[name] == value:
            return True
        self._params[name] = value
        self._after_parameter_change(name)
        return True

    def _after_parameter_change(self, name: str) -> None:
        if name == "spacing":
            # The targets of the last run were cut at the old spacing.
            self._forget_result()
            self.recompute()
            self._say(f"spacing = {self._params['spacing']:.3g}: intermediate targets recomputed.",
                      _INFO)
        else:
            value = self.seed if name == "seed" else self._params[name]
            self._say(f"{name} = {value:.3g}; press Run to plan with it.", _INFO)
        self._update_outcome()

    # -- layers --------------------------------------------------------------------
    def set_layer(self, name: str, visible: bool) -> None:
        """Show or hide a layer (one of :data:`LAYERS`), ticking its check box."""
        if name not in LAYERS:
            raise ValueError(f"layer: unknown layer {name!r}; expected one of {LAYERS}")
        index = LAYERS.index(name)
        if bool(self._checks.get_status()[index]) != bool(visible):
            self._checks.set_active(index)  # its callback shows or hides the layer
        else:
            self._show_layer(name, bool(visible))

    def layer_visible(self, name: str) -> bool:
        """Whether a layer is switched on."""
        return self._visible[name]

    def layer_artists(self, name: str) -> list[Artist]:
        """The artists a layer currently has in the scene axes (empty when hidden)."""
        return list(self._layers[name])

    def _show_layer(self, name: str, visible: bool) -> None:
        self._visible[name] = visible
        self._clear_layer(name)
        if visible:
            self._layers[name] = self._draw_layer(name)
        if name == "particle clouds":
            self._draw_frame(self.frame)
        self._redraw()

    def _clear_layer(self, name: str) -> None:
        for artist in self._layers[name]:
            artist.remove()
        self._layers[name] = []

    def _redraw_layers(self) -> None:
        for name in LAYERS:
            self._clear_layer(name)
            if self._visible[name]:
                self._layers[name] = self._draw_layer(name)

    def _shown_paths(self) -> tuple[FloatArray | None, FloatArray | None, FloatArray | None]:
        """Graph path, optimal path and targets: of the run's trajectory, else of the pre-processing."""
        traj = self._shown_trajectory()
        if traj is not None:
            return traj.graph_path, traj.optimal_path, traj.targets
        pre = self.preprocessing
        return pre.graph_path, pre.optimal_path, pre.targets

    def _shown_trajectory(self) -> Any:
        r = self.result
        if r is None or r.best is None:
            return None
        return r.trajectories[r.best]

    def _draw_layer(self, name: str) -> list[Artist]:
        ax = self.ax
        graph_path, optimal, targets = self._shown_paths()
        artists: list[Artist] = []
        if name == "trapezoidal map" and self.preprocessing.tmap is not None:
            from pfik.viz.freespace import draw_trapezoids

            # Coloured by connected component, as in the free-space notebooks.
            artists += draw_trapezoids(ax, self.preprocessing.tmap)
        elif name == "roadmap graph" and self.preprocessing.roadmap is not None:
            from pfik.viz.freespace import draw_roadmap

            artists += draw_roadmap(ax, self.preprocessing.roadmap)
        elif name == "initial path" and graph_path is not None:
            artists += ax.plot(*np.asarray(graph_path).T, "--", color=COLORS["path"], lw=1.6,
                               marker="o", ms=3.5, zorder=3.5, label="initial path")
        elif name == "optimal path" and optimal is not None:
            artists += ax.plot(*np.asarray(optimal).T, "-", color=COLORS["optimal"], lw=2.6,
                               zorder=3.6, label="optimal path")
        elif name == "intermediate targets" and targets is not None and len(targets):
            t = np.asarray(targets)
            artists.append(ax.scatter(t[:, 0], t[:, 1], s=14, color=COLORS["targets"],
                                      zorder=3.8, label="intermediate targets"))
        elif name == "pose sequence" and self.result is not None:
            q = self.result.configurations
            pick = np.unique(np.linspace(0, len(q) - 1, min(len(q), _MAX_GHOSTS)).round().astype(int))
            for rank, i in enumerate(pick):
                # Faded to solid, as in figure 2 of the paper.
                alpha = 0.12 + 0.5 * rank / max(len(pick) - 1, 1)
                artists += draw_arm(ax, self.scene.chain, q[i], color=_GHOST, alpha=alpha,
                                    linewidth=1.4, joints=False, zorder=4)
        elif name == "reach":
            chain = self.scene.chain
            for radius in (chain.reach, chain.inner_reach):
                if radius > 0:
                    artists.append(ax.add_patch(Circle(chain.base, radius, fill=False, ls=":",
                                                       lw=1.2, color="0.35", zorder=1.5)))
        return artists

    # -- the scene and the current pose ---------------------------------------------------
    def _draw_scene(self) -> None:
        for artist in self._scene_artists:
            artist.remove()
        limits = (self.ax.get_xlim(), self.ax.get_ylim()) if self._scene_artists else None
        name = self.scene.name or "scene"
        title = f"{name} (edited)" if self._edited else name
        self._scene_artists = draw_scene(self.ax, self.scene, arm=False, labels=True, title=title)
        self._scene_artists.append(self.ax.scatter(*self.scene.chain.base, marker="s", s=50,
                                                   color=COLORS["base"], zorder=6))
        if limits is not None:  # keep the user's zoom
            self.ax.set_xlim(*limits[0])
            self.ax.set_ylim(*limits[1])

    @property
    def n_frames(self) -> int:
        """Poses in the animation of the last run (0 before a run)."""
        return 0 if self.result is None else len(self.result.configurations)

    def show_pose(self, index: int) -> None:
        """Show pose ``index`` of the last run (0 is ``R_0``), moving the pose slider."""
        index = int(index)
        if self.n_frames:
            index = min(max(index, 0), self.n_frames - 1)
        else:
            index = 0
        if int(self._pose_slider.val) != index:
            self._pose_slider.set_val(index)  # draws the frame through its callback
        else:
            self._draw_frame(index)

    def _current_configuration(self, index: int) -> FloatArray:
        if self.result is None:
            return np.asarray(self.scene.initial, dtype=float)
        return np.asarray(self.result.configurations[index], dtype=float)

    def _draw_frame(self, index: int) -> None:
        for artist in self._frame_artists:
            artist.remove()
        self._frame_artists = []
        index = min(max(int(index), 0), max(self.n_frames - 1, 0))
        self.frame = index
        ax, chain = self.ax, self.scene.chain
        theta = self._current_configuration(index)
        arts = self._frame_artists
        arts += draw_arm(ax, chain, theta, zorder=5)
        if self.result is not None:
            ee = chain.end_effector(self.result.configurations[: index + 1])
            arts += ax.plot(ee[:, 0], ee[:, 1], "-", color=COLORS["arm"], lw=1.0, alpha=0.8, zorder=4.5)
            if self._visible["particle clouds"]:
                arts += self._draw_clouds(index)
        self._redraw()

    def stage_history(self, index: int) -> list[Any] | None:
        """The particle filter's clouds for the stage that produced pose ``index`` of the run.

        The stage is solved again as the planner solved it -- from pose
        ``index - 1`` towards the target that pose aimed at, with the run's
        particles, sigma, tolerance and iteration limit -- keeping the cloud of
        every iteration (:class:`pfik.ik.IterationRecord`). It is a re-run with
        its own seed (derived from the run's seed and ``index``), so it shows
        how the filter behaves at that stage, not the very particles of the run.

        Returns
        -------
        list of IterationRecord or None
            ``None`` before a run, for ``R_0`` and for poses no stage aimed at.
        """
        from pfik.collision import CollisionChecker
        from pfik.ik import ParticleFilterIK

        traj = self._shown_trajectory()
        if traj is None or not 0 < index < len(traj.configurations) or traj.aims[index] < 0:
            return None
        if index not in self._clouds:
            params, q = self.result.parameters, traj.configurations
            aim = int(traj.aims[index])
            last = aim == len(traj.targets) - 1
            if self._cloud_checker is None:
                self._cloud_checker = CollisionChecker.from_scene(self.scene)
            ik = ParticleFilterIK(self.scene.chain, checker=self._cloud_checker,
                                  n_particles=params.particles, sigma=params.sigma)
            res = ik.solve(traj.targets[aim], initial=q[index - 1], tolerance=params.tolerance,
                           max_iterations=params.final_iterations if last else params.iterations,
                           rng=np.random.default_rng([self.seed if self.result.seed is None
                                                      else self.result.seed, index]),
                           history=True)
            self._clouds[index] = res.history
        return self._clouds[index]

    def _draw_clouds(self, index: int) -> list[Artist]:
        """The particles of the stage that produced pose ``index``: one cloud per iteration."""
        history = self.stage_history(index)
        if not history:
            return []
        chain, ax = self.scene.chain, self.ax
        angles = np.concatenate([rec.particles for rec in history])
        free = np.concatenate([rec.feasible for rec in history])
        ee = chain.end_effector(angles)
        arts: list[Artist] = []
        # The arms of the last cloud, faintly: where the filter's particles ended the stage.
        arts.append(ax.add_collection(LineCollection(
            chain.joint_positions(history[-1].particles), colors=_CLOUD, linewidths=0.8,
            alpha=0.2, zorder=4.6)))
        arts.append(ax.scatter(ee[free, 0], ee[free, 1], s=6, color=_CLOUD, alpha=0.6,
                               zorder=4.7, label="particles (free)"))
        if not free.all():
            arts.append(ax.scatter(ee[~free, 0], ee[~free, 1], s=12, marker="x", color=_REFUSED,
                                   alpha=0.8, zorder=4.7, label="particles (infeasible)"))
        traj = self._shown_trajectory()
        target = traj.targets[int(traj.aims[index])]
        arts.append(ax.scatter(*target, s=90, facecolor="none", edgecolor=_CLOUD, lw=1.5,
                               zorder=4.8, label="stage target"))
        arts.append(ax.text(0.01, 0.01, f"stage of pose {index}: {len(history)} clouds of "
                            f"{len(history[0].particles)} particles, {int((~free).sum())} infeasible",
                            transform=ax.transAxes, fontsize=8, color=_CLOUD, zorder=8,
                            bbox={"facecolor": "white", "alpha": 0.8, "edgecolor": "none"}))
        return arts

    # -- pre-processing ---------------------------------------------------------------
    def recompute(self) -> Preprocessing:
        """Recompute the pre-processing of section 7 and redraw its layers.

        ``Trap(S)``, ``Traj(T)``, the shortest roadmap path from the
        end-effector of ``R_0`` to the goal, ``Opt(t, T)`` and its partition at
        the current spacing. Called after every edit and spacing change; the
        map and paths are reused when only the spacing changed.

        Returns
        -------
        Preprocessing
            Also kept as :attr:`preprocessing`.
        """
        pre = Preprocessing()
        try:
            # Imported first so that their first-time loading is not timed.
            for module in ("pfik.freespace", "pfik.planner"):
                importlib.import_module(module)
            t0 = time.perf_counter()
            pre = self._preprocess()
        except ImportError as err:
            pre.problem = f"the free-space module is not available ({err})"
        except ValueError as err:  # FreeSpaceError and friends name the argument
            pre.problem = f"pre-processing failed: {err}"
        else:
            pre.seconds = time.perf_counter() - t0
        self.preprocessing = pre
        self._redraw_layers()
        self._draw_frame(self.frame)
        self._update_outcome()
        return pre

    def _preprocess(self) -> Preprocessing:
        # The same steps as pfik.plan takes before its first IK stage, for its
        # first candidate path (the run then shows the trajectory it used).
        import pfik.freespace as fs
        import pfik.planner as planner

        scene = self.scene
        margin = planner.PlanParameters().resolve(self.scene.chain).margin
        start = scene.chain.end_effector(scene.initial)
        cache = self._map_cache
        if cache is None or cache[0] is not scene or cache[1] != self.seed:
            tmap = fs.TrapezoidalMap(scene.bounds, scene.obstacles, rng=self.seed)  # Trap(S)
            roadmap = fs.Roadmap(tmap)  # Traj(T)
            paths = roadmap.paths(start, scene.goal.center, k=1, distinct=True)
            graph_path = optimal = None
            if paths:
                graph_path = np.asarray(paths[0].points, dtype=float)
                optimal = np.asarray(fs.optimal_path(tmap, paths[0], margin=margin).points,
                                     dtype=float)  # Opt(t, T)
            self._map_cache = cache = (scene, self.seed, tmap, roadmap, graph_path, optimal)
        _, _, tmap, roadmap, graph_path, optimal = cache
        pre = Preprocessing(tmap=tmap, roadmap=roadmap, graph_path=graph_path, optimal_path=optimal)
        if optimal is None:
            pre.problem = "no free end-effector path from the start to the goal"
        else:
            targets = np.asarray(fs.partition(optimal, self._params["spacing"]), dtype=float)
            if len(targets) > 1 and np.allclose(targets[0], start):
                targets = targets[1:]  # the end-effector is there already
            pre.targets = targets
        return pre

    # -- editing ------------------------------------------------------------------------
    def _apply(self, what: str, **changes: Any) -> bool:
        """Replace the scene with an edited copy, or refuse the edit with a message."""
        try:
            # An edited example no longer has a known outcome.
            new = self.scene.replace(expected=None, **changes)
        except SceneError as err:
            self._say(f"{what} not {_PAST[what]}: {err.reason}.", _REFUSED)
            self._redraw()
            return False
        self.scene = new
        self._edited = True
        self._forget_result()
        self._draw_scene()
        self.recompute()
        return True

    def move_goal(self, xy: ArrayLike) -> bool:
        """Move the goal region so its centre is at ``xy`` (scene units).

        Returns whether the edit was accepted; a refused edit (goal outside
        ``B`` or inside an obstacle) leaves the scene unchanged and says why.
        """
        p = np.asarray(xy, dtype=float)
        goal = self.scene.goal
        if goal.polygon is not None:
            new_goal = Goal(polygon=goal.polygon + (p - goal.center), center=p)
        else:
            new_goal = Goal(center=p, radius=goal.radius)
        if not self._apply("Goal", goal=new_goal):
            return False
        self._say(f"Goal moved to {_fmt_point(p)}.", _DONE)
        return True

    def move_base(self, xy: ArrayLike) -> bool:
        """Move the chain's base to ``xy``, keeping the start angles. Returns whether accepted."""
        p = np.asarray(xy, dtype=float)
        c = self.scene.chain
        chain = Chain(c.lengths, base=p, limits=c.limits, thickness=c.thickness)
        if not self._apply("Base", chain=chain):
            return False
        self._say(f"Base moved to {_fmt_point(p)}.", _DONE)
        return True

    def move_start(self, xy: ArrayLike) -> bool:
        """Choose a free start pose ``R_0`` whose end-effector is at ``xy``.

        The pose is found with the particle filter from the current start pose
        (so the arm moves as little as it must). Refused when no free pose puts
        the end-effector within 2 % of the arm's reach of ``xy``.
        """
        from pfik.collision import CollisionChecker
        from pfik.ik import ParticleFilterIK

        p = np.asarray(xy, dtype=float)
        chain = self.scene.chain
        ik = ParticleFilterIK(chain, checker=CollisionChecker.from_scene(self.scene),
                              n_particles=max(int(self._params["particles"]), 25),
                              sigma=float(self._params["sigma"]))
        res = ik.solve(p, initial=self.scene.initial, tolerance=1e-3 * chain.reach,
                       max_iterations=200, rng=self.seed)
        if not np.all(np.isfinite(res.configuration)) or res.error > 0.02 * chain.reach:
            why = {"beyond_reach": "it is beyond the arm's reach",
                   "target_in_obstacle": "it lies inside an obstacle"}.get(
                res.reason or "", f"no free pose gets closer than {res.error:.3g}")
            self._say(f"Start pose not moved: the end-effector cannot be put at {_fmt_point(p)}; "
                      f"{why}.", _REFUSED)
            self._redraw()
            return False
        if not self._apply("Start pose", initial=res.configuration):
            return False
        self._say(f"Start pose moved: end-effector at {_fmt_point(res.end_effector)}.", _DONE)
        return True

    def move_vertex(self, obstacle: int, vertex: int, xy: ArrayLike) -> bool:
        """Move corner ``vertex`` of obstacle ``obstacle`` to ``xy``. Returns whether accepted."""
        if not self._obstacle_exists(obstacle, "Obstacle not changed"):
            return False
        if not 0 <= vertex < len(self.scene.obstacles[obstacle]):
            self._say(f"Obstacle not changed: obstacle {obstacle} has no corner {vertex}.", _REFUSED)
            return False
        verts = np.array(self.scene.obstacles[obstacle], dtype=float)
        verts[vertex] = np.asarray(xy, dtype=float)
        obstacles = list(self.scene.obstacles)
        obstacles[obstacle] = verts
        if not self._apply("Obstacle", obstacles=obstacles, obstacle_names=self.scene.obstacle_names):
            return False
        self._say(f"Obstacle {obstacle} reshaped: corner {vertex} at {_fmt_point(xy)}.", _DONE)
        return True

    def add_rectangle(self, corner: ArrayLike, opposite: ArrayLike) -> bool:
        """Add an axis-aligned rectangular obstacle with two opposite corners (scene units)."""
        (x0, y0), (x1, y1) = np.asarray(corner, dtype=float), np.asarray(opposite, dtype=float)
        size = float(max(np.ptp(self.scene.bounds[[0, 2]]), np.ptp(self.scene.bounds[[1, 3]])))
        if min(abs(x1 - x0), abs(y1 - y0)) < 0.005 * size:
            self._say("Rectangle not added: drag out a rectangle with some width and height.",
                      _REFUSED)
            self._redraw()
            return False
        xa, xb, ya, yb = min(x0, x1), max(x0, x1), min(y0, y1), max(y0, y1)
        rect = np.array([(xa, ya), (xb, ya), (xb, yb), (xa, yb)])
        if not self._apply("Rectangle", obstacles=[*self.scene.obstacles, rect],
                           obstacle_names=[*self.scene.obstacle_names, ""]):
            return False
        self._say(f"Rectangle added as obstacle {len(self.scene.obstacles) - 1}.", _DONE)
        return True

    def remove_obstacle(self, obstacle: int) -> bool:
        """Delete obstacle number ``obstacle``. Returns whether accepted."""
        if not self._obstacle_exists(obstacle, "Nothing removed"):
            return False
        keep = [i for i in range(len(self.scene.obstacles)) if i != obstacle]
        if not self._apply("Obstacle", obstacles=[self.scene.obstacles[i] for i in keep],
                           obstacle_names=[self.scene.obstacle_names[i] for i in keep]):
            return False
        self._say(f"Obstacle {obstacle} removed.", _DONE)
        return True

    def _obstacle_exists(self, obstacle: int, refusal: str) -> bool:
        n = len(self.scene.obstacles)
        if isinstance(obstacle, (int, np.integer)) and 0 <= obstacle < n:
            return True
        self._say(f"{refusal}: there is no obstacle {obstacle!r} (the scene has {n}).", _REFUSED)
        return False

    def reset(self) -> None:
        """Go back to the scene the explorer was opened with."""
        self.stop()
        self.scene = self._original
        self._edited = False
        self._forget_result()
        self._draw_scene()
        self.recompute()
        self._say("Scene reset to the original.", _INFO)

    # -- mouse --------------------------------------------------------------------------
    def _toolbar_busy(self) -> bool:
        toolbar = getattr(self.fig.canvas, "toolbar", None)
        mode = getattr(toolbar, "mode", "")
        return mode not in ("", None)  # pan or zoom is active: the click is theirs

    def _click_mode(self, event: MouseEvent) -> str:
        keys = set(getattr(event, "modifiers", None) or ())
        keys |= set((event.key or "").split("+"))
        if "shift" in keys:
            return "move base"
        if keys & {"control", "ctrl", "alt"}:
            return "move start pose"
        return self.mode

    def _vertex_near(self, event: MouseEvent) -> tuple[int, int] | None:
        """The obstacle corner within a few pixels of the event, if any."""
        best, where = _PICK_PIXELS, None
        for i, verts in enumerate(self.scene.obstacles):
            pix = self.ax.transData.transform(verts)
            d = np.hypot(pix[:, 0] - event.x, pix[:, 1] - event.y)
            j = int(np.argmin(d))
            if d[j] <= best:
                best, where = float(d[j]), (i, j)
        return where

    def _event_point(self, event: MouseEvent) -> FloatArray:
        """Where the event is, in scene units, rounded to about a thousandth of the scene.

        A pixel is coarser than that, and round numbers make tidy messages and
        scene files.
        """
        b = self.scene.bounds
        size = float(max(b[2] - b[0], b[3] - b[1]))
        digits = max(0, -math.floor(math.log10(size / 1000.0)))
        return np.round(np.array([event.xdata, event.ydata], dtype=float), digits)

    @_guarded
    def _on_press(self, event: MouseEvent) -> None:
        if event.inaxes is not self.ax or event.xdata is None or self._toolbar_busy():
            return
        if event.button != MouseButton.LEFT:
            return
        xy = self._event_point(event)
        mode = self._click_mode(event)
        if mode == "add rectangle":
            self._drag = ("rectangle", xy)
            self._ghost = self.ax.add_patch(PolygonPatch(np.repeat(xy[None], 4, axis=0), closed=True,
                                                         fill=False, ls="--", color=COLORS["obstacle_edge"],
                                                         zorder=7))
            return
        if mode == "remove obstacle":
            hit = [i for i, v in enumerate(self.scene.obstacles)
                   if PolygonPatch(v).get_path().contains_point(xy)]
            if hit:
                self.remove_obstacle(hit[-1])
            else:
                self._say("Nothing removed: click inside an obstacle to remove it.", _INFO)
                self._redraw()
            return
        corner = self._vertex_near(event)
        if corner is not None:
            i, j = corner
            self._drag = ("vertex", i, j)
            self._ghost = self.ax.add_patch(PolygonPatch(self.scene.obstacles[i], closed=True, fill=False,
                                                         ls="--", lw=1.5, color=COLORS["path"], zorder=7))
            return
        if mode == "move base":
            self.move_base(xy)
        elif mode == "move start pose":
            self.move_start(xy)
        else:
            self.move_goal(xy)

    @_guarded
    def _on_motion(self, event: MouseEvent) -> None:
        if self._drag is None or self._ghost is None or event.inaxes is not self.ax or event.xdata is None:
            return
        xy = self._event_point(event)
        if self._drag[0] == "rectangle":
            (x0, y0), (x1, y1) = self._drag[1], xy
            self._ghost.set_xy([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
        else:
            _, i, j = self._drag
            verts = np.array(self.scene.obstacles[i], dtype=float)
            verts[j] = xy
            self._ghost.set_xy(verts)
        self._redraw()

    @_guarded
    def _on_release(self, event: MouseEvent) -> None:
        if self._drag is None:
            return
        drag, self._drag = self._drag, None
        if self._ghost is not None:
            self._ghost.remove()
            self._ghost = None
        if event.xdata is None or event.inaxes is not self.ax:
            self._say("Drag cancelled: released outside the scene.", _INFO)
            self._redraw()
            return
        xy = self._event_point(event)
        if drag[0] == "rectangle":
            self.add_rectangle(drag[1], xy)
        else:
            self.move_vertex(drag[1], drag[2], xy)

    # -- running --------------------------------------------------------------------------
    def run(self) -> Any:
        """Plan with the current scene and parameters, then play the motion.

        Returns
        -------
        PlanResult or None
            The plan (also kept as :attr:`result`), or ``None`` when the
            planner refused the parameters (the message says why).
        """
        from pfik.planner import PlanError, plan

        self.stop()
        self._say("Planning ...", _INFO)
        self._flush()
        settings = dict(self._params)
        try:
            result = plan(self.scene, **settings, rng=self.seed)  # type: ignore[arg-type]
        except ImportError as err:
            self._say(f"Cannot run: part of the planner is not available ({err}).", _REFUSED)
            self._redraw()
            return None
        except (PlanError, ValueError) as err:
            self._say(f"Run refused: {err}.", _REFUSED)
            self._redraw()
            return None
        self.result = result
        self._result_settings = {**settings, "rng": self.seed}
        self._clouds = {}
        n = len(result.configurations)
        slider = self._pose_slider
        slider.valmin, slider.valmax = 0, max(n - 1, 1)
        slider.ax.set_xlim(0, max(n - 1, 1))
        self._redraw_layers()
        self.show_pose(0)
        self._update_outcome()
        if result.reached:
            self._say(f"Reached the goal in {n} poses ({result.timings['total'] * 1e3:.0f} ms).", _DONE)
        else:
            self._say(f"Not reached ({result.reason.replace('_', ' ')}): see the panel on the right.",
                      _REFUSED)
        self.play()
        return result

    def _forget_result(self) -> None:
        self.stop()
        self.result = None
        self._result_settings = None
        self._clouds = {}
        self._cloud_checker = None
        self.frame = 0
        with _silenced(self._pose_slider):
            self._pose_slider.set_val(0)
        self._pose_slider.valmax = 1
        self._pose_slider.ax.set_xlim(0, 1)

    def play(self) -> None:
        """Play the pose sequence of the last run (from the start when at the end)."""
        if self.n_frames < 2:
            return
        if self.frame >= self.n_frames - 1:
            self.show_pose(0)
        if self._timer is None:
            self._timer = self.fig.canvas.new_timer(interval=70)
            self._timer.add_callback(self._tick)
        self._timer.start()
        self.playing = True

    def stop(self) -> None:
        """Pause the animation."""
        if self._timer is not None:
            self._timer.stop()
        self.playing = False

    def toggle_play(self) -> None:
        """Play or pause, as the Play / pause button does."""
        if self.playing:
            self.stop()
        else:
            self.play()

    @_guarded
    def _tick(self) -> None:
        """Advance the animation by one pose; stop at the last one."""
        if self.frame >= self.n_frames - 1:
            self.stop()
            return
        self.show_pose(self.frame + 1)

    def _update_outcome(self) -> None:
        pre = self.preprocessing
        if pre.tmap is not None:
            n_nodes = pre.roadmap.graph.number_of_nodes() if pre.roadmap is not None else 0
            n_targets = 0 if pre.targets is None else len(pre.targets)
            found = f"{n_targets} targets" if pre.problem is None else pre.problem
            lines = [f"Pre-processing ({pre.seconds * 1e3:.0f} ms): {len(pre.tmap.trapezoids)} "
                     f"trapezoids, {n_nodes} roadmap nodes; {found}."]
        else:
            lines = [f"Pre-processing: {pre.problem}."] if pre.problem else []
        r = self.result
        if r is None:
            head, color = "No run yet: press Run.", _INFO
        else:
            head = "Reached the goal" if r.reached else f"Not reached: {r.reason.replace('_', ' ')}"
            color = _DONE if r.reached else _REFUSED
            lines.append(f"final distance {r.final_distance:.3g},  {r.n_poses} "
                         f"pose{'s' if r.n_poses != 1 else ''},  "
                         f"{r.timings['total'] * 1e3:.0f} ms")
            if r.best is not None:
                lines.append(f"trajectory used: D[{r.trajectories[r.best].index}]; "
                             f"tried: {_tried(r.trajectories)}")
            if not r.reached:
                lines.append(r.message[0].upper() + r.message[1:] + ".")
            if self._result_settings is not None and self._result_settings != self.parameters:
                lines.append("(parameters changed since this run: press Run again)")
        self._outcome_head.set_text(head)
        self._outcome_head.set_color(color)
        self._outcome.set_text("\n".join(_wrap(line, 74) for line in lines))

    # -- saving ---------------------------------------------------------------------------
    def _target(self, path: str | Path | None, suffix: str) -> Path:
        if path is not None:
            return Path(path)
        stem = (self._file_box.text or "").strip() or self.scene.name or "scene"
        return self.directory / f"{stem}{suffix}"

    def save_scene(self, path: str | Path | None = None) -> Path | None:
        """Write the current scene as TOML (default ``<directory>/<save as>.toml``).

        Returns the path written, or ``None`` when it could not be (the
        message says why).
        """
        from pfik.io import save_scene

        out = self._target(path, ".toml")
        try:
            save_scene(self.scene, out)
        except (OSError, ValueError) as err:
            self._say(f"Scene not saved: {err}.", _REFUSED)
            self._redraw()
            return None
        self._say(f"Scene saved to {out}.", _DONE)
        self._redraw()
        return out

    def save_figure(self, path: str | Path | None = None, dpi: float = 100) -> Path | None:
        """Write the whole figure as an image (default ``<directory>/<save as>_explorer.png``)."""
        out = self._target(path, "_explorer.png")
        try:
            self.fig.savefig(out, dpi=dpi)
        except (OSError, ValueError) as err:
            self._say(f"Figure not saved: {err}.", _REFUSED)
            self._redraw()
            return None
        self._say(f"Figure saved to {out}.", _DONE)
        self._redraw()
        return out

    def save_animation(self, path: str | Path | None = None, fps: int = 20, frames: int = 80,
                       dpi: int = 80) -> Path | None:
        """Write the motion of the last run as a GIF (default ``<directory>/<save as>.gif``).

        The same animation as ``pfik plan --gif`` (:func:`pfik.viz.plan.save_gif`):
        ``frames`` frames spread along the joint-space motions. Returns the
        path, or ``None`` before a run or when it cannot be written (the
        message says why).
        """
        from pfik.viz.plan import save_gif

        if self.result is None:
            self._say("No animation to save yet: press Run first.", _REFUSED)
            self._redraw()
            return None
        out = self._target(path, ".gif")
        if not out.parent.is_dir():
            self._say(f"Animation not saved: folder {str(out.parent)!r} does not exist.", _REFUSED)
            self._redraw()
            return None
        self._say(f"Writing {out} ...", _INFO)
        self._flush()
        try:
            save_gif(self.result, out, fps=fps, dpi=dpi, frames=frames)
        except (OSError, ValueError) as err:
            self._say(f"Animation not saved: {err}.", _REFUSED)
            self._redraw()
            return None
        self._say(f"Animation saved to {out}.", _DONE)
        self._redraw()
        return out

    # -- showing ---------------------------------------------------------------------------
    def show(self, block: bool | None = None) -> None:
        """Show the figure where it can be shown.

        * Jupyter with ``%matplotlib widget`` (ipympl): displays the live
          figure the first time; later calls only redraw it (every method
          updates the figure already on the page).
        * Jupyter with the inline backend (no widgets): displays a static
          picture of the current state each time; the widgets do not respond,
          but every control is a method, so a cell can change something and
          call ``show()`` again.
        * A desktop backend: opens the window, blocking in a script as
          :func:`matplotlib.pyplot.show` does (``block`` is passed on).
        """
        backend = matplotlib.get_backend().lower()
        if "ipympl" in backend or backend == "widget":
            if self._displayed:
                self._redraw()
                return
            from IPython.display import display

            display(self.fig.canvas)
            self._displayed = True
        elif "inline" in backend:
            from IPython.display import display

            display(self.fig)
            plt.close(self.fig)  # else the inline backend shows it again at the end of the cell
        else:
            manager = self.fig.canvas.manager
            if manager is not None:
                manager.show()
            plt.show(block=block)

    def _say(self, text: str, color: str = _INFO) -> None:
        self._message.set_text(_wrap(text, 105))
        self._message.set_color(color)

    @property
    def message(self) -> str:
        """The message line under the scene (what the last action did, or why not)."""
        return " ".join(self._message.get_text().split())

    @property
    def _live(self) -> bool:
        """Whether the canvas is on screen (a GUI or ipympl), not a bare Agg canvas.

        A bare canvas's ``draw_idle`` renders the whole figure at once; there
        is no screen to update, and saving or displaying renders anyway.
        """
        return type(self.fig.canvas).draw_idle is not FigureCanvasBase.draw_idle

    def _redraw(self) -> None:
        if self._live:
            self.fig.canvas.draw_idle()

    def _flush(self) -> None:
        # Let "Planning ..." appear before a long computation.
        if not self._live:
            return
        try:
            self.fig.canvas.draw()
            self.fig.canvas.flush_events()
        except (NotImplementedError, RuntimeError):
            pass

    def close(self) -> None:
        """Stop the animation, disconnect the mouse and close the figure."""
        self.stop()
        for cid in self._cids:
            self.fig.canvas.mpl_disconnect(cid)
        plt.close(self.fig)

    def __repr__(self) -> str:
        run = "no run" if self.result is None else (
            "reached" if self.result.reached else f"not reached ({self.result.reason})")
        return f"Explorer({self.scene.name or 'scene'!r}, {len(self.scene.obstacles)} obstacles, {run})"


_PAST = {"Goal": "moved", "Base": "moved", "Start pose": "moved", "Obstacle": "changed",
         "Rectangle": "added"}


class _TextBox(TextBox):
    """A text box that leaves the figure alone when the click is somewhere else.

    matplotlib's TextBox redraws the whole figure on every click anywhere
    (to hide its cursor); with two boxes that doubled the cost of each click
    in the scene.
    """

    def _click(self, event: Any) -> None:
        if not self.capturekeystrokes and event.inaxes is not self.ax:
            return
        super()._click(event)


class _silenced:
    """Context manager: change a widget's value without running its callbacks."""

    def __init__(self, widget: Any) -> None:
        self.widget = widget

    def __enter__(self) -> None:
        self._events = self.widget.eventson
        self.widget.eventson = False

    def __exit__(self, *exc: object) -> None:
        self.widget.eventson = self._events


def _tried(trajectories: Sequence[Any]) -> str:
    """The tried trajectories of D, repeated attempts at one path counted once."""
    groups: list[list[Any]] = []
    for t in trajectories:
        if groups and groups[-1][0].index == t.index:
            groups[-1].append(t)
        else:
            groups.append([t])
    parts = []
    for g in groups:
        attempts = f"{len(g)} attempts, " if len(g) > 1 else ""
        parts.append(f"D[{g[0].index}] ({attempts}{'marked' if g[-1].marked else 'not marked'})")
    return ", ".join(parts)


def _wrap(line: str, width: int) -> str:
    import textwrap

    # Never break inside a word: paths and numbers stay whole.
    return "\n".join(textwrap.wrap(line, width, subsequent_indent="  ", break_long_words=False,
                                   break_on_hyphens=False)) or line
