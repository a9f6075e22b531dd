"""The planner's parameters: one schema, from which every front end is generated.

Each parameter of :func:`pfik.plan` is declared once, here, as a
:class:`ParameterSpec`: its type, default, unit, valid range, whether a sweep
may vary it, the range worth offering (sliders, sweeps) and a line of help.
:class:`PlanParameters` validates against it; the command line
(:mod:`pfik.cli`), the explorer's sliders and the sweep grids
(:mod:`pfik.experiments.grid`) are built from :data:`SCHEMA`, so the defaults
agree everywhere. The values of section 7 of the paper are quoted in the help.

Units: scene units for lengths, radians for angles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from pfik._validate import is_integer
from pfik.chain import Chain
from pfik.errors import PfikError
from pfik.ik.cloud import MAX_PARTICLES
from pfik.ik.presets import METHODS as PRESET_METHODS

__all__ = [
    "CLEARANCE_LEVELS",
    "FALLBACKS",
    "MAX_PARTICLES",
    "METHODS",
    "RELATIVE_DEFAULTS",
    "SCHEMA",
    "ParameterSpec",
    "PlanError",
    "PlanParameters",
    "check_parameters",
]


class PlanError(PfikError):
    """A planner parameter or plan file is invalid.

    The message names the field, the value given and what was expected, e.g.
    ``particles: expected an integer >= 1, got 0``. Attributes ``field``,
    ``reason`` and ``source`` (the plan file, when it comes from one) as for
    every :class:`pfik.PfikError`.
    """


#: The filters a plan can use, the presets of :mod:`pfik.ik.presets`: ``"pfik"``
#: (pfik's guided filter, the default) or ``"paper"`` (the filter of section 4).
METHODS = ("pfik", *(m for m in PRESET_METHODS if m != "pfik"))

#: What a plan does when the filter gives up (issue 18): ``"none"`` (the
#: paper's method alone, the default) or ``"ompl"`` (OMPL's RRTConnect searches
#: joint space from the filter's poses; needs the extra ``pfik[ompl]``).
FALLBACKS = ("none", "ompl")

#: The clearance filters of a stage keep these fractions of ``clearance``, in turn.
CLEARANCE_LEVELS = (1.0, 0.4, 0.12)


@dataclass(frozen=True)
class ParameterSpec:
    """What one planner parameter is: type, default, unit, range and help.

    Attributes
    ----------
    name : str
        The keyword of :func:`pfik.plan` and the field of :class:`PlanParameters`.
    kind : type
        ``int``, ``float``, ``bool`` or ``str``.
    default : Any
        The default; ``None`` for a distance that defaults to ``relative``
        times the arm's reach.
    help : str
        One line for ``--help`` and tooltips.
    unit : str
        ``"scene units"``, ``"radians"`` or ``""``.
    low, high : float or None
        Valid range (``None``: unbounded); ``low_open`` excludes ``low``.
    noun : str
        What a number is, for messages ("distance", "width", ...).
    relative : float or None
        Default as a fraction of the reach (then ``None`` is a valid value).
    nullable : bool
        ``None`` is a valid value of its own (e.g. no time limit).
    per_thickness : float
        Added to a relative default, in arm thicknesses: a path for a thick arm
        has to keep farther from the corners than one for a thin arm.
    choices : tuple of str or None
        The valid values of a ``str`` parameter.
    sweepable : bool
        Whether a sweep may vary it.
    typical : (float, float) or None
        The range worth exploring (paper's ranges where it gives them), for
        sliders and sweep suggestions.
    log : bool
        Explore ``typical`` on a log scale.
    """

    name: str
    kind: type
    default: Any
    help: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    noun: str = "number"
    relative: float | None = None
    nullable: bool = False
    per_thickness: float = 0.0
    choices: tuple[str, ...] | None = None
    sweepable: bool = True
    typical: tuple[float, float] | None = None
    log: bool = False

    @property
    def optional(self) -> bool:
        """Whether ``None`` (a fraction of the reach, or "none" for ``nullable``) is valid."""
        return self.relative is not None or self.nullable

    def expected(self) -> str:
        """What a valid value is, in words (the end of every error message)."""
        if self.kind is bool:
            return "True or False"
        if self.kind is str:
            return "one of " + ", ".join(repr(c) for c in self.choices or ())
        if self.kind is int:
            return f"an integer >= {self.low:g}"
        sign = ">" if self.low_open else ">="
        unit = f" ({self.unit})" if self.unit else ""
        text = f"a finite {self.noun} {sign} {self.low:g}{unit}"
        if self.relative is not None:
            return text + " or None (a fraction of the reach)"
        return text + (" or None (none)" if self.nullable else "")

    def check(self, value: Any) -> Any:
        """``value`` as this parameter's type, or :class:`PlanError` naming the field.

        Examples
        --------
        >>> SCHEMA["particles"].check(10)
        10
        >>> SCHEMA["sigma"].check(-1.0)
        Traceback (most recent call last):
        ...
        pfik.planning.parameters.PlanError: sigma: expected a finite width > 0 (radians), got -1.0
        """
        if value is None and self.optional:
            return None
        if self.kind is bool:
            if isinstance(value, (bool, np.bool_)):
                return bool(value)
        elif self.kind is str:
            if isinstance(value, str) and value in (self.choices or ()):
                return value
        elif self.kind is int:
            if is_integer(value) and self.high is not None and value > self.high:
                raise PlanError(self.name, f"expected an integer from {self.low:g} to {self.high:g} "
                                f"(a larger value would not fit in memory), got {value!r}")
            if is_integer(value) and self._within(value):
                return int(value)
        elif not isinstance(value, bool) and isinstance(value, (int, float, np.integer,
                                                                np.floating)):
            v = float(value)
            if math.isfinite(v) and self._within(v):
                return v
        raise PlanError(self.name, f"expected {self.expected()}, got {value!r}")

    def _within(self, v: float) -> bool:
        if self.low is not None and (v < self.low or (self.low_open and v == self.low)):
            return False
        return self.high is None or v <= self.high


def _spec(name: str, kind: type, default: Any, help: str, **kw: Any) -> ParameterSpec:
    return ParameterSpec(name, kind, default, help, **kw)


_DIST = {"unit": "scene units", "noun": "distance"}

#: Every planner parameter, in order: the one place they are declared.
SCHEMA: dict[str, ParameterSpec] = {s.name: s for s in (
    _spec("particles", int, 25, "particles of the filter (paper: 5-30, settles on 25)",
          low=1, high=MAX_PARTICLES, typical=(5, 50)),
    _spec("sigma", float, 0.03, "width of the filter's Gaussian exploration (paper: 0.01-0.035)",
          unit="radians", noun="width", low=0, low_open=True, typical=(0.005, 0.1), log=True),
    _spec("iterations", int, 5, "iteration limit of each intermediate stage (paper: 5-50)",
          low=1, typical=(1, 50)),
    _spec("tolerance", float, None, "a stage ends when the end-effector is this close to its "
          "target (paper: 1e-1 to 1e-6)", low=0, low_open=True, relative=1 / 2400,
          typical=(1e-6, 1e-1), log=True, **_DIST),
    _spec("spacing", float, None, "largest distance between consecutive intermediate targets",
          low=0, low_open=True, relative=1 / 24, typical=(0.02, 0.4),
          **_DIST),
    _spec("open_factor", float, 1.0, "where the end-effector has room, targets up to "
          "open_factor * spacing apart (each step at most its clearance); 1: even, as in "
          "the paper", noun="factor", low=1, typical=(1.0, 4.0)),
    _spec("epsilon", float, None, "the goal is reached when the end-effector ends this close "
          "to G", low=0, relative=1 / 2400, typical=(1e-6, 1e-1), log=True, **_DIST),
    _spec("final_iterations", int, 50, "iteration limit of the last stage (the paper forces 50)",
          low=1, typical=(5, 200)),
    _spec("max_trajectories", int, 5, "candidate end-effector paths to consider, shortest first",
          low=1, typical=(1, 20)),
    _spec("try_all", bool, False, "follow every candidate path, not only up to the first marked"),
    _spec("margin", float, None, "clearance of the optimal path from the obstacle corners "
          "(default reach / 48 plus the arm's thickness)",
          low=0, relative=1 / 48, per_thickness=1.0, typical=(0.0, 0.2), **_DIST),
    _spec("clearance", float, None, "room each stage first tries to keep from everything; "
          "0 switches it off", low=0, relative=1 / 10, typical=(0.0, 0.5),
          **_DIST),
    _spec("attempts", int, 6, "rounds of attempts over the candidate paths", low=1,
          typical=(1, 12)),
    _spec("lag", float, 2.0, "an attempt is given up when the arm ends lag * spacing "
          "behind its targets for patience stages",
          noun="factor", low=0, low_open=True, typical=(0.5, 5.0)),
    _spec("patience", int, 2, "stages in a row the arm may lag before the attempt is given "
          "up (0: never)",
          low=0, typical=(0, 10)),
    _spec("repair_attempts", int, 2, "times a stage is solved again after a blocked motion",
          low=0, typical=(0, 6)),
    _spec("max_step", float, 1.0, "largest change of any joint in one stage", unit="radians",
          noun="angle", low=0, low_open=True, typical=(0.2, 3.0)),
    _spec("motion_iterations", int, 2000, "step limit of one swept-motion check (not certified:"
          " blocked)", low=1, typical=(100, 5000), log=True),
    _spec("taut_check", bool, True, "skip candidate paths the arm is provably too short for"),
    _spec("method", str, "pfik", "the particle filter: 'pfik' (guided) or 'paper' (the plain "
          "random walk of section 4)", choices=METHODS),
    _spec("time_limit", float, None, "stop planning after this many seconds (the result says "
          "so); None: no limit", unit="seconds", noun="time", low=0, low_open=True,
          nullable=True, sweepable=False, typical=(0.1, 60.0), log=True),
    _spec("fallback", str, "none", "when the filter gives up: 'none' or 'ompl' (OMPL's "
          "RRTConnect in joint space from the filter's poses, pfik[ompl])", choices=FALLBACKS,
          sweepable=False),
    _spec("fallback_time", float, 10.0, "seconds the joint-space fallback may search",
          unit="seconds", noun="time", low=0, low_open=True, typical=(1.0, 60.0), sweepable=False),
    _spec("withdraw", bool, False, "first draw the arm out of the passage it starts in, "
          "along its own body (pfik.planning.withdraw), then plan from there", sweepable=False),
)}

#: Defaults of the distance parameters that scale with the arm, as fractions of its reach.
RELATIVE_DEFAULTS = {s.name: s.relative for s in SCHEMA.values() if s.relative is not None}


@dataclass(frozen=True)
class PlanParameters:
    """The planner's parameters (section 7 of the paper), validated against :data:`SCHEMA`.

    ``tolerance``, ``spacing``, ``epsilon``, ``margin`` and ``clearance``
    default to ``None``: a fraction of the arm's reach
    (:data:`RELATIVE_DEFAULTS`; ``tolerance`` and ``epsilon`` reach / 2400,
    that is 1e-3 for the bundled three-link arm; ``margin`` reach / 48 plus
    the arm's thickness, since a thick arm's end-effector path must keep
    farther from the corners), so that a scene drawn in other units behaves
    the same; :meth:`resolve` fills them in, and
    :attr:`PlanResult.parameters` holds the values used. Each field's type,
    unit, range and meaning are in :data:`SCHEMA` (``SCHEMA[name].help``).

    The less obvious ones: ``open_factor`` -- above 1, the targets are
    thinned where the end-effector has room, up to ``open_factor * spacing``
    apart (:func:`pfik.freespace.partition`; 1, the default, spaces them
    evenly as the paper does); ``clearance`` -- each stage first asks filters whose
    feasibility test keeps ``clearance`` times each of
    :data:`CLEARANCE_LEVELS` from everything
    (:class:`pfik.collision.clearance.ClearanceChecker`), then the exact filter;
    ``lag`` and ``patience`` -- an attempt is given up when the arm ends
    ``patience`` stages in a row more than ``lag * spacing`` from their
    targets; ``taut_check`` -- skip the candidate paths along which the arm,
    pulled taut round the obstacles, would need to be longer than it is
    (:class:`pfik.planning.RuledOut`); ``method`` -- which particle filter
    (:data:`METHODS`); ``time_limit`` -- seconds after which planning stops
    with the reason ``"time_limit"`` (checked between the stages and inside
    every filter run); ``fallback`` -- after the filter gives up, ``"ompl"``
    searches joint space with OMPL's RRTConnect from the filter's poses for
    up to ``fallback_time`` seconds (:mod:`pfik.planning.fallback`; the
    default ``"none"`` is the paper's method alone); ``withdraw`` -- first
    draw the arm out of the passage it starts in along its own body
    (:mod:`pfik.planning.withdraw`), then plan from there (off: the paper's
    method).

    Examples
    --------
    >>> import pfik
    >>> PlanParameters(particles=10).resolve(pfik.Chain([1.0, 0.8, 0.6])).spacing
    0.1
    >>> PlanParameters(particles=0)
    Traceback (most recent call last):
    ...
    pfik.planning.parameters.PlanError: particles: expected an integer >= 1, got 0
    """

    particles: int = 25
    sigma: float = 0.03
    iterations: int = 5
    tolerance: float | None = None
    spacing: float | None = None
    open_factor: float = 1.0
    epsilon: float | None = None
    final_iterations: int = 50
    max_trajectories: int = 5
    try_all: bool = False
    margin: float | None = None
    clearance: float | None = None
    attempts: int = 6
    lag: float = 2.0
    patience: int = 2
    repair_attempts: int = 2
    max_step: float = 1.0
    motion_iterations: int = 2000
    taut_check: bool = True
    method: str = "pfik"
    time_limit: float | None = None
    fallback: str = "none"
    fallback_time: float = 10.0
    withdraw: bool = False

    def __post_init__(self) -> None:
        for name, spec in SCHEMA.items():
            object.__setattr__(self, name, spec.check(getattr(self, name)))

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The parameter names, in order."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def defaults(cls, chain: Chain) -> dict[str, Any]:
        """Every parameter's default for ``chain``, the relative distances filled in.

        Examples
        --------
        >>> import pfik
        >>> PlanParameters.defaults(pfik.Chain([1.0, 0.8, 0.6]))["spacing"]
        0.1
        """
        return cls().resolve(chain).as_dict()

    def resolve(self, chain: Chain) -> PlanParameters:
        """These parameters with every ``None`` replaced by its default for ``chain``."""
        # 12 significant digits (not decimals): reach / 24 of a micro-scale arm is
        # not rounded to zero, and 2.4 / 24 is exactly 0.1.
        fill = {name: float(f"{frac * chain.reach + SCHEMA[name].per_thickness * chain.thickness:.12g}")
                for name, frac in RELATIVE_DEFAULTS.items() if getattr(self, name) is None}
        return replace(self, **fill) if fill else self

    def as_dict(self) -> dict[str, Any]:
        """The parameters as a plain dictionary (for files and reports)."""
        return {name: getattr(self, name) for name in self.names()}


def check_parameters(parameters: PlanParameters | None, options: dict[str, Any]) -> PlanParameters:
    """``parameters`` (default ``PlanParameters()``) with the keyword ``options`` applied.

    Raises :class:`PlanError` for something other than :class:`PlanParameters`,
    an unknown keyword (naming the valid ones) or an invalid value.
    """
    if parameters is not None and not isinstance(parameters, PlanParameters):
        raise PlanError("parameters", "expected a pfik.PlanParameters, got "
                        f"{type(parameters).__name__}")
    unknown = sorted(set(options) - set(SCHEMA))
    if unknown:
        raise PlanError(unknown[0], f"unknown parameter; expected one of {', '.join(SCHEMA)}")
    base = parameters or PlanParameters()
    return replace(base, **options) if options else base


def _schema_matches_fields() -> None:
    # The dataclass fields are written out for readers and type checkers; they
    # must be the schema's, in order, with the same defaults.
    declared = [(f.name, f.default) for f in fields(PlanParameters)]
    if declared != [(s.name, s.default) for s in SCHEMA.values()]:
        raise RuntimeError("PlanParameters and SCHEMA disagree")  # pragma: no cover


_schema_matches_fields()
