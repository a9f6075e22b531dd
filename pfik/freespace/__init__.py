"""Free space of the end-effector: trapezoidal map, roadmap, paths (section 5 of the paper).

This subpackage knows nothing of arms. Its inputs are the environment ``B``
(an axis-aligned rectangle ``(xmin, ymin, xmax, ymax)``), the obstacle
polygons ``S`` and points; lengths are in scene units.

* :class:`TrapezoidalMap` -- the trapezoidal map of ``B \\ S`` with point
  location (section 5.1; de Berg et al., *Computational Geometry*, ch. 6),
  built on :class:`TrapezoidalDecomposition`, the general algorithm;
* :class:`Roadmap` -- the graph of trapezoid centres and wall midpoints and
  its free paths, shortest first (section 5.2), as :class:`FreePath`;
* :func:`optimal_path` -- the path straightened by sliding its vertices
  vertically (section 5.3);
* :func:`partition` -- intermediate targets along a path (second section 5.3),
  optionally thinned where :func:`free_clearance` leaves room;
* :func:`shortest_path`, :func:`shortest_path_length`,
  :class:`VisibilityGraph` -- the exact shortest free path, for comparison;
* :func:`taut_path`, :func:`taut_lengths`, :func:`first_taut_over`,
  :func:`wall_crossings` -- the shortest curve that a given curve can be
  pulled to without crossing an obstacle (its homotopy class), which tells
  the planner which paths an arm of a given length can follow.

Examples
--------
>>> from pfik.freespace import Roadmap, TrapezoidalMap, optimal_path, partition
>>> tmap = TrapezoidalMap((0, 0, 4, 4), [[(1, 1), (2, 1), (2, 2), (1, 2)]], rng=0)
>>> path = Roadmap(tmap).paths((0.5, 1.5), (3.5, 1.5))[0]
>>> best = optimal_path(tmap, path, margin=0.05)
>>> best.length < path.length
True
>>> targets = partition(best, spacing=0.25)
>>> targets[0].tolist(), targets[-1].tolist()
([0.5, 1.5], [3.5, 1.5])
"""

from pfik.freespace._common import FreeSpaceError
from pfik.freespace.decomposition import (
    RawTrapezoid,
    SegmentCrossingError,
    TrapezoidalDecomposition,
)
from pfik.freespace.homotopy import first_taut_over, taut_lengths, taut_path, wall_crossings
from pfik.freespace.optimal_path import optimal_path
from pfik.freespace.partition import free_clearance, partition
from pfik.freespace.roadmap import FreePath, Roadmap
from pfik.freespace.trapezoidal_map import Trapezoid, TrapezoidalMap, Wall
from pfik.freespace.visibility import VisibilityGraph, shortest_path, shortest_path_length

__all__ = [
    "FreePath",
    "FreeSpaceError",
    "RawTrapezoid",
    "Roadmap",
    "SegmentCrossingError",
    "Trapezoid",
    "TrapezoidalDecomposition",
    "TrapezoidalMap",
    "VisibilityGraph",
    "Wall",
    "first_taut_over",
    "free_clearance",
    "optimal_path",
    "partition",
    "shortest_path",
    "shortest_path_length",
    "taut_lengths",
    "taut_path",
    "wall_crossings",
]
