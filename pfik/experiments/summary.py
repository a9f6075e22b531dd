"""Spread of a measure over runs, against one parameter (the numbers behind figure 3)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

from pfik.experiments.grid import PARAMETERS, SweepError

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd

__all__ = ["select_panel", "summarize"]


def select_panel(results: pd.DataFrame, parameter: str,
                 baseline: Mapping[str, Any] | None = None) -> pd.DataFrame:
    """The rows that show the effect of ``parameter``.

    With a ``baseline`` (a one-at-a-time design), the rows where every other
    parameter that varies in ``results`` is at its baseline value; without
    one, every row (the other parameters pooled).
    """
    if parameter not in PARAMETERS:
        raise SweepError("parameter", f"expected one of {', '.join(PARAMETERS)}, got {parameter!r}")
    if baseline is None:
        return results
    keep = results.index == results.index  # all True, aligned with the index
    for name in PARAMETERS:
        if (name != parameter and name in baseline and name in results.columns
                and results[name].nunique(dropna=False) > 1):
            value = baseline[name]
            keep &= results[name].isna() if value is None else results[name] == value
    return results[keep]


def summarize(
    results: pd.DataFrame,
    parameter: str,
    metric: str = "time_total",
    *,
    baseline: Mapping[str, Any] | None = None,
    scenes: Sequence[str] | None = None,
) -> pd.DataFrame:
    """Median, quartiles and mean of ``metric`` for each scene and value of ``parameter``.

    Parameters
    ----------
    results : pandas.DataFrame
        A sweep's results (:meth:`pfik.experiments.Sweep.run`,
        :func:`pfik.experiments.load_results`).
    parameter : str
        The planner parameter on the x axis.
    metric : str
        A column of the results: ``time_total`` (run time, seconds),
        ``deviation_mean`` (proximity to the optimal path, scene units),
        ``reached`` (the mean is then the fraction reached), ...
    baseline : mapping, optional
        Keep only the rows with the other parameters at these values (see
        :func:`select_panel`).
    scenes : sequence of str, optional
        Only these scenes (default: all, in order of appearance).

    Returns
    -------
    pandas.DataFrame
        Columns ``scene``, ``parameter``, ``median``, ``q25``, ``q75``,
        ``mean`` and ``n`` (runs with a value), sorted by scene then value.

    Examples
    --------
    >>> import pandas as pd
    >>> df = pd.DataFrame({"scene": ["a"] * 4, "particles": [5, 5, 5, 10],
    ...                    "time_total": [1.0, 2.0, 4.0, 3.0]})
    >>> summarize(df, "particles").values.tolist()
    [['a', 5, 2.0, 1.5, 3.0, 2.3333333333333335, 3], ['a', 10, 3.0, 3.0, 3.0, 3.0, 1]]
    """
    import pandas as pd

    for name in (parameter, metric, "scene"):
        if name not in results.columns:
            raise SweepError(name, "not a column of the results")
    rows = select_panel(results, parameter, baseline)
    order = list(dict.fromkeys(rows["scene"])) if scenes is None else list(scenes)
    rows = rows[rows["scene"].isin(order)]
    values = rows[metric].astype(float)
    grouped = values.groupby([rows["scene"], rows[parameter]], sort=False)
    out = pd.DataFrame({
        "median": grouped.median(),
        "q25": grouped.quantile(0.25),
        "q75": grouped.quantile(0.75),
        "mean": grouped.mean(),
        "n": grouped.count(),
    }).reset_index()
    out["scene"] = pd.Categorical(out["scene"], categories=order, ordered=True)
    out = out.sort_values(["scene", parameter]).reset_index(drop=True)
    out["scene"] = out["scene"].astype(str)
    return out[["scene", parameter, "median", "q25", "q75", "mean", "n"]]
