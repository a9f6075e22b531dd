"""Figure 3 of the paper in both filter presets, ``"paper"`` and ``"pfik"`` (issue 16).

The study of section 7 -- iterations per stage 5-50, particles 5-30,
tolerance 1e-1 to 1e-6 and sigma 0.01-0.035 (:data:`pfik.experiments.PAPER_RANGES`),
one parameter at a time around the paper's baseline (25 particles, 5
iterations per stage; :data:`pfik.experiments.BASELINE`) -- planned with
``method="paper"`` (the paper's random-walk filter) and with
``method="pfik"`` (the guided default) in ONE sweep, so that both presets run
on the same seeds and, their settings taking turns (:meth:`Sweep.schedule
<pfik.experiments.Sweep.schedule>`), in the same minutes of this shared
machine. ``benchmarks/sweep.py`` is the other figure-3 study: the default
preset only, 30 runs a point, timed on three backends.

A third, smaller design asks why the tolerance does (or does not) matter:
the tolerance range again with the paper's preset, at 20 iterations per stage
instead of 5. A stage ends at its iteration limit or once the end-effector is
within ``tolerance`` of the stage's intermediate target; whether the tolerance
can bind depends on whether the random walk gets there within the limit.

Everything else is the planner's default, for both presets: the planner's own
additions (motion certification, repairs, the lag/patience rule that gives up
an attempt whose arm falls behind, several attempts) run in both.

Writes ``results/figure3_rows.parquet`` (one row per plan,
:data:`pfik.experiments.COLUMNS`), ``results/figure3.md`` and ``.csv`` (the
trend of every measure on every axis for each preset), and the figures
``results/figure3_<measure>.png`` of :func:`side_by_side` (run time,
deviation, share reached; the two presets one above the other) and
``results/figure3_tolerance.png`` (:func:`tolerance_figure`). Notebook 09 and
the guide's parameters page draw and show the same figures from the committed
rows. The rows file is written as runs finish and resumed when the script is
run again (``--fresh`` starts over); the time the plans took is kept in
``results/figure3_run.json`` by the run that planned them, so that redrawing
from complete rows does not overwrite it.

``--quick``: 2 runs, ``corridor`` only, to ``results/quick/``.
"""

from __future__ import annotations

import itertools
import json
import os
import subprocess
import time
from pathlib import Path
from typing import Any

from _harness import Table, results_dir

from pfik.experiments import BASELINE, PAPER_RANGES, Sweep, load_results, summarize
from pfik.experiments.grid import one_at_a_time_settings

#: The paper's example of figure 3 (figure 2(a): every target reachable) first, so that
#: an interrupted study has it complete; then the two other reachable examples.
SCENES = ("corridor", "gap", "cluttered")
RUNS = 10
PRESETS = ("paper", "pfik")
#: Iterations per stage of the tolerance design (figure 3(c) again, at a limit
#: the random walk can converge within).
TOLERANCE_ITERATIONS = 20
MEASURES = ("time_total", "deviation_mean", "ik_iterations", "reached")


def baseline(method: str, **over: Any) -> dict[str, Any]:
    """The paper's baseline setting with filter preset ``method`` (and overrides)."""
    return {**BASELINE, "method": method, **over}


def study(runs: int = RUNS, scenes: tuple[str, ...] = SCENES) -> Sweep:
    """Both presets' figure-3 designs plus the tolerance design, as one sweep."""
    settings = [s for method in PRESETS
                for s in one_at_a_time_settings(PAPER_RANGES, baseline(method))]
    settings += one_at_a_time_settings({"tolerance": PAPER_RANGES["tolerance"]},
                                       baseline("paper", iterations=TOLERANCE_ITERATIONS))
    return Sweep(list(scenes), settings, runs=runs, seed=0)


def _commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             cwd=Path(__file__).parent, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "pfik"], capture_output=True,
                               text=True, cwd=Path(__file__).parent, check=True).stdout.strip()
        return out + (" (pfik/ modified)" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def trend(rows: Any, parameter: str, metric: str, base: dict[str, Any]) -> dict[str, Any]:
    """How ``metric`` moves along ``parameter``: per-value medians over the scenes' medians.

    The values in the order of :data:`~pfik.experiments.PAPER_RANGES` (tolerance
    from 1e-1 to 1e-6, the others ascending).

    ``rising`` counts the steps between consecutive values where the median
    went up (of ``steps``); ``spearman`` is the rank correlation of the
    per-value medians with their place in the range (+1: rises all along the
    range, -1: falls all along; for the tolerance, along its tightening).
    """
    import pandas as pd

    s = summarize(rows, parameter, metric, baseline=base)
    col = "mean" if metric == "reached" else "median"
    # In the order of the paper's range (tolerance from loose to tight).
    by_value = s.groupby(parameter)[col].median().reindex(PAPER_RANGES[parameter])
    values = by_value.to_numpy()
    steps = len(values) - 1
    rising = int(sum(b > a for a, b in itertools.pairwise(values)))
    rho = pd.Series(values).corr(pd.Series(range(len(values)), dtype=float), method="spearman")
    return {"first": float(values[0]), "last": float(values[-1]),
            "ratio": float(values[-1] / values[0]) if values[0] else float("nan"),
            "rising": f"{rising}/{steps}", "spearman": float(rho),
            "n_min": int(s["n"].min()), "medians": [float(v) for v in values]}


#: The measures of the side-by-side figures, with their y scale.
FIGURES = {"time_total": "log", "deviation_mean": "log", "reached": "linear"}


def side_by_side(rows: Any, metric: str = "time_total", *, runs: int | None = None) -> Any:
    """Figure 3 for both presets: a row per preset, a column per parameter, one measure.

    Each panel is :func:`pfik.viz.experiments.draw_panel` with the preset's
    baseline (so a column shows one parameter varied, the others at the
    paper's baseline): a line per scene, the median over its runs, and the
    interquartile range as a band. All panels share the y axis (logarithmic
    for times and deviations), so the presets' heights compare directly.
    """
    import matplotlib.pyplot as plt

    from pfik.viz.experiments import LABELS, draw_panel

    parameters = list(PAPER_RANGES)
    fig, axes = plt.subplots(len(PRESETS), len(parameters), figsize=(13, 6.4), sharex="col",
                             sharey=True, squeeze=False,
                             layout="constrained")
    scenes = [s for s in SCENES if s in set(rows["scene"])]
    colors = {name: c for name, c in zip(SCENES, ("#1f4e9c", "#d1495b", "#2a9d4b"), strict=True)}
    for i, method in enumerate(PRESETS):
        for j, p in enumerate(parameters):
            ax = axes[i, j]
            draw_panel(ax, rows, p, metric, baseline=baseline(method), scenes=scenes, colors=colors)
            if FIGURES.get(metric) == "log":
                ax.set_yscale("log")
            if i < len(PRESETS) - 1:
                ax.set_xlabel("")
            ax.set_ylabel(f'method="{method}"\n{LABELS.get(metric, metric)}' if j == 0 else "")
            if i == 0:
                ax.set_title(f"({chr(ord('a') + j)}) {LABELS.get(p, p).split(' [')[0]}", loc="left")
    # Loose to tight, left to right (the column shares its x axis: invert it once).
    axes[0, parameters.index("tolerance")].invert_xaxis()
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside upper right", ncols=len(labels), frameon=False,
               title="scene (share of runs)" if metric == "reached" else "scene (median, IQR band)")
    n = f", {runs} runs per point" if runs else ""
    fig.suptitle(f"Figure 3 in both presets: {LABELS.get(metric, metric).replace(chr(10), ' ')}{n}",
                 x=0.01, ha="left")
    return fig


def tolerance_figure(rows: Any, *, runs: int | None = None) -> Any:
    """Deviation against tolerance for the paper's preset at 5 and at 20 iterations per stage."""
    import matplotlib.pyplot as plt

    from pfik.viz.experiments import draw_panel

    limits = (BASELINE["iterations"], TOLERANCE_ITERATIONS)
    fig, axes = plt.subplots(1, len(limits), figsize=(10, 4.2), sharey=True, layout="constrained")
    scenes = [s for s in SCENES if s in set(rows["scene"])]
    colors = {name: c for name, c in zip(SCENES, ("#1f4e9c", "#d1495b", "#2a9d4b"), strict=True)}
    for ax, limit in zip(axes, limits, strict=True):
        draw_panel(ax, rows, "tolerance", "deviation_mean",
                   baseline=baseline("paper", iterations=limit), scenes=scenes, colors=colors)
        ax.set_yscale("log")
        ax.invert_xaxis()
        ax.set_title(f'method="paper", {limit} iterations per stage', loc="left")
    axes[1].set_ylabel("")
    axes[0].legend(title="scene", loc="best")
    n = f" ({runs} runs per point)" if runs else ""
    fig.suptitle("The tolerance binds only when a stage can reach it within its iterations" + n,
                 x=0.01, ha="left")
    return fig


def _run_info(path: Path, ran: bool, info: dict[str, Any]) -> dict[str, Any]:
    """The timing of the run that planned the rows: this one's, or the one kept in ``path``."""
    if ran:
        path.write_text(json.dumps(info, indent=1) + "\n")
        return info
    return json.loads(path.read_text()) if path.exists() else info


def main(quick: bool = False, fresh: bool = False) -> None:
    sweep = study(runs=2, scenes=("corridor",)) if quick else study()
    out = results_dir(quick)
    rows_file = out / "figure3_rows.parquet"
    if fresh and rows_file.exists():
        rows_file.unlink()
    print(sweep, flush=True)
    before = len(load_results(rows_file)) if rows_file.exists() else 0
    load_before = os.getloadavg()
    t0 = time.perf_counter()
    started = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    sweep.run(rows_file, n_jobs=2, resume=True, progress=True)
    rows = load_results(rows_file)
    info = _run_info(out / "figure3_run.json", len(rows) > before, {
        "started": started, "minutes": (time.perf_counter() - t0) / 60, "plans": len(rows) - before,
        "load_before": list(load_before), "load_after": list(os.getloadavg()), "commit": _commit(),
        "plan_seconds": float(rows["wall_time"].sum())})

    table = Table("figure3", f"Figure 3 in both presets: {len(rows)} plans ({sweep})", quick=quick)
    designs = [(m, baseline(m), list(PAPER_RANGES)) for m in PRESETS]
    designs.append((f"paper, {TOLERANCE_ITERATIONS} iterations",
                    baseline("paper", iterations=TOLERANCE_ITERATIONS), ["tolerance"]))
    found: dict[tuple[str, str, str], dict[str, Any]] = {}
    for label, base, parameters in designs:
        for p in parameters:
            for m in MEASURES:
                t = trend(rows, p, m, base)
                found[label, p, m] = t
                table.add(preset=label, parameter=p, measure=m,
                          values=", ".join(f"{v:g}" for v in PAPER_RANGES[p]),
                          first=t["first"], last=t["last"], ratio=t["ratio"], rising=t["rising"],
                          spearman=t["spearman"], runs_per_point=t["n_min"],
                          medians=" / ".join(f"{v:.4g}" for v in t["medians"]))

    def line(label: str, p: str, m: str, unit: str = "", scale: float = 1.0) -> str:
        t = found[label, p, m]
        rho = "n/a, constant" if t["spearman"] != t["spearman"] else f"{t['spearman']:+.2f}"
        return (f"{t['first'] * scale:.3g} -> {t['last'] * scale:.3g}{unit} (x{t['ratio']:.3g}, "
                f"rises on {t['rising']} steps, Spearman {rho})")

    reached = {m: rows.loc[rows["method"] == m, "reached"].mean() for m in PRESETS}
    iters = f"paper, {TOLERANCE_ITERATIONS} iterations"
    table.notes += [
        f"Started {info['started']}; {info['plans']} plans in {info['minutes']:.1f} min wall on 2 "
        f"local worker processes (joblib loky, nice 5), {info['plan_seconds'] / 60:.1f} min of "
        "plan time summed over the rows. Load average (1, 5, 15 min) before "
        f"{', '.join(f'{v:.2f}' for v in info['load_before'])}, after "
        f"{', '.join(f'{v:.2f}' for v in info['load_after'])}: the 2 cores were shared with "
        "other jobs, so run times are this machine's under that load; ik_iterations, deviation "
        "and reached do not depend on the load (the seeds fix the plans).",
        f"Code: commit {info['commit']}. The 'pfik' preset is being changed by other work: its "
        "rows here are of this commit. The 'paper' preset's rows stay valid while the paper "
        "filter (pfik.ik.presets['paper']) and the planner are unchanged.",
        f"Design: {len(set(rows['scene']))} scenes x {len(sweep.settings)} settings x "
        f"{len(sweep.seeds)} runs (seeds of SeedSequence(0), the first seeds of "
        "benchmarks/sweep.py's study too). A trend is the median over the scenes of each "
        "scene's median at each value (for reached: the mean), from the first to the last "
        "value of the paper's range (tolerance from 1e-1 to 1e-6); 'rises on k/5 steps' counts "
        "the steps between consecutive values where it went up.",
        f"Runs that reached the goal: paper {reached['paper']:.0%}, pfik {reached['pfik']:.0%} "
        "(all settings together).",
        "paper, iterations 5 -> 50: run time " + line("paper", "iterations", "time_total", " s")
        + "; IK iterations " + line("paper", "iterations", "ik_iterations")
        + "; deviation " + line("paper", "iterations", "deviation_mean", " scene units"),
        "paper, particles 5 -> 30: run time " + line("paper", "particles", "time_total", " s")
        + "; IK iterations " + line("paper", "particles", "ik_iterations"),
        "paper, tolerance 1e-1 -> 1e-6 at 5 iterations: deviation "
        + line("paper", "tolerance", "deviation_mean", " scene units")
        + "; run time " + line("paper", "tolerance", "time_total", " s"),
        f"paper, tolerance 1e-1 -> 1e-6 at {TOLERANCE_ITERATIONS} iterations: deviation "
        + line(iters, "tolerance", "deviation_mean", " scene units")
        + "; run time " + line(iters, "tolerance", "time_total", " s"),
        "paper, sigma 0.01 -> 0.035: run time " + line("paper", "sigma", "time_total", " s"),
        "pfik, iterations 5 -> 50: run time " + line("pfik", "iterations", "time_total", " s")
        + "; IK iterations " + line("pfik", "iterations", "ik_iterations"),
        "pfik, particles 5 -> 30: run time " + line("pfik", "particles", "time_total", " s")
        + "; IK iterations " + line("pfik", "particles", "ik_iterations"),
        "pfik, tolerance 1e-1 -> 1e-6: deviation "
        + line("pfik", "tolerance", "deviation_mean", " scene units")
        + "; run time " + line("pfik", "tolerance", "time_total", " s"),
        "pfik, sigma 0.01 -> 0.035: run time " + line("pfik", "sigma", "time_total", " s"),
        f"Rows: {'results/quick' if quick else 'results'}/figure3_rows.parquet; figures "
        + ", ".join(f"figure3_{m}.png" for m in FIGURES) + ", figure3_tolerance.png.",
    ]
    table.write()

    import matplotlib

    matplotlib.use("Agg")
    for metric in FIGURES:
        side_by_side(rows, metric, runs=len(sweep.seeds)).savefig(out / f"figure3_{metric}.png",
                                                                  dpi=100)
    tolerance_figure(rows, runs=len(sweep.seeds)).savefig(out / "figure3_tolerance.png", dpi=100)


if __name__ == "__main__":
    import sys

    main(quick="--quick" in sys.argv, fresh="--fresh" in sys.argv)
