"""Parameter sweeps: the experiments of section 7 and figure 3 of the paper.

The paper's results are parameter studies: for each example, 30 or more runs
combining 5-30 particles, a tolerance of 1e-1 to 1e-6, 5-50 iterations per
filter stage and sigma 0.01-0.035, with the run time and the end-effector's
proximity to the optimal path plotted against each parameter (figure 3).

* :class:`Sweep` -- scenes x settings x runs with recorded seeds; run in this
  process, in local processes or on a Dask cluster (joblib), one row per
  finished run written to CSV or Parquet, resumable, with a progress bar.
* :func:`run_one` -- one run, measured (the row of the table); :func:`replay`
  plans a row again from its recorded seed.
* :func:`parse_param`, :func:`parse_values` -- value specs such as
  ``particles=5:30:5``.
* :func:`local_cluster`, :data:`WORKER_CONFIG` -- a Dask cluster on this
  machine, and the worker settings that keep Dask's own timers from slowing
  the runs (:mod:`pfik.experiments.cluster`).
* :func:`summarize` -- median and quartiles of a measure against a parameter.
* :func:`pfik.viz.experiments.figure3` -- the figure.
* ``pfik sweep`` -- the same from the command line.

Units: scene units for distances and tolerances, radians for ``sigma``,
seconds for times.

Examples
--------
>>> from pfik.experiments import Sweep, summarize
>>> sweep = Sweep.grid("far_goal", {"particles": [5, 10]}, runs=3, seed=1)
>>> df = sweep.run(progress=False)
>>> summarize(df, "particles", "n_poses")[["particles", "median", "n"]].to_dict("list")
{'particles': [5, 10], 'median': [1.0, 1.0], 'n': [3, 3]}
"""

from pfik.experiments.cluster import WORKER_CONFIG, WORKER_ENVIRONMENT, local_cluster
from pfik.experiments.grid import (
    BASELINE,
    OPTIONAL,
    PAPER_RANGES,
    PARAMETERS,
    SweepError,
    grid_settings,
    one_at_a_time_settings,
    parse_param,
    parse_values,
    setting,
)
from pfik.experiments.run import (
    METRICS,
    TIME_COLUMNS,
    deviation,
    recheck,
    replay,
    row_parameters,
    run_one,
)
from pfik.experiments.store import COLUMNS, ResultWriter, load_results
from pfik.experiments.summary import summarize
from pfik.experiments.sweep import Run, Sweep, batch_sizes, reachable_scenes, seeds_for

__all__ = [
    "BASELINE",
    "COLUMNS",
    "METRICS",
    "OPTIONAL",
    "PAPER_RANGES",
    "PARAMETERS",
    "TIME_COLUMNS",
    "WORKER_CONFIG",
    "WORKER_ENVIRONMENT",
    "ResultWriter",
    "Run",
    "Sweep",
    "SweepError",
    "batch_sizes",
    "deviation",
    "grid_settings",
    "load_results",
    "local_cluster",
    "one_at_a_time_settings",
    "parse_param",
    "parse_values",
    "reachable_scenes",
    "recheck",
    "replay",
    "row_parameters",
    "run_one",
    "seeds_for",
    "setting",
    "summarize",
]
