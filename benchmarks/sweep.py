"""Parameter sweeps (issue 7): the full study of figure 3, on 1 and 2 local workers and on Dask.

The study is :meth:`pfik.experiments.Sweep.figure3`: the paper's four ranges
(iterations 5-50, particles 5-30, tolerance 1e-1 to 1e-6, sigma 0.01-0.035),
one parameter at a time around the paper's baseline, 30 runs per setting, on
the three reachable examples (1890 plans). It runs three times: in this
process (1 worker), on 2 local processes (joblib/loky) and on a 2-worker
``dask.distributed.LocalCluster`` (one thread per worker process, loopback).

Targets: the full study in at most 5 minutes on 2 cores; speed-up with 2
workers at least 1.8; Dask at most 10 % slower than local processes; peak
memory independent of the number of runs (rows go to disk as they finish)
and at most 1 GB. Memory is the resident set of this process plus its worker
processes, sampled every 0.1 s; "growth" compares the peak over the first
third of the runs with the peak over the whole study.

``--quick`` runs 3 runs per setting instead of 30.
"""

from __future__ import annotations

import tempfile
import threading
import time
from pathlib import Path

import psutil
from _harness import RESULTS, Table

from pfik.experiments import COLUMNS, TIME_COLUMNS, Sweep, load_results

REPEATS = 2  # alternating runs of the local-process and Dask backends
# Dask's worker profiler samples every thread 100 times a second; in a
# single-worker test the same plans took 15-30 % more CPU with it on. The study
# runs on workers started without it, and once with Dask's defaults, to show
# what it costs in the whole study (little: most of the gap is elsewhere).
QUIET_WORKERS = {"distributed.worker.profile.enabled": False}


class MemoryWatch:
    """Peak resident memory (MB) of this process and its children, against rows written."""

    def __init__(self, out: Path, every: float = 0.1) -> None:
        self.out = out
        self.every = every
        self.samples: list[tuple[int, float]] = []  # (rows on disk, MB)
        # CPU seconds of each process at first and last sight: how busy the
        # workers really were (a shared machine can starve them).
        self.cpu_first: dict[int, float] = {}
        self.cpu_last: dict[int, float] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._watch, daemon=True)

    def _rss(self) -> float:
        me = psutil.Process()
        total = 0
        for proc in [me, *me.children(recursive=True)]:
            try:
                with proc.oneshot():
                    total += proc.memory_info().rss
                    t = proc.cpu_times()
                    cpu = t.user + t.system
            except psutil.Error:
                continue
            self.cpu_first.setdefault(proc.pid, cpu)
            self.cpu_last[proc.pid] = cpu
        return total / 2**20

    def cpu_seconds(self) -> float:
        """CPU seconds used by this process and its children while watched."""
        return sum(self.cpu_last[p] - self.cpu_first[p] for p in self.cpu_last)

    def _rows(self) -> int:
        try:
            with open(self.out, "rb") as fh:
                return max(0, sum(1 for _ in fh) - 1)
        except OSError:
            return 0

    def _watch(self) -> None:
        n = 0
        while not self._stop.is_set():
            n += 1
            # Counting the rows costs more than the RSS: every 5th sample is enough.
            rows = self._rows() if n % 5 == 0 or not self.samples else self.samples[-1][0]
            self.samples.append((rows, self._rss()))
            self._stop.wait(self.every)

    def __enter__(self) -> MemoryWatch:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join()
        self.samples.append((self._rows(), self._rss()))

    def peak(self, upto_rows: int | None = None) -> float:
        vals = [mb for rows, mb in self.samples if upto_rows is None or rows <= upto_rows]
        return max(vals) if vals else float("nan")


def _run(table: Table, label: str, sweep: Sweep, out: Path, workers: int, **kw) -> tuple[float, object]:
    with MemoryWatch(out) as watch:
        t0 = time.perf_counter()
        df = sweep.run(out, overwrite=True, progress=True, **kw)
        seconds = time.perf_counter() - t0
    third = watch.peak(len(sweep) // 3)
    peak = watch.peak()
    table.add(backend=label, workers=workers, runs=len(df), seconds=seconds,
              runs_per_s=len(df) / seconds, cpu_busy=watch.cpu_seconds() / seconds,
              peak_rss_mb=peak, rss_first_third_mb=third,
              rss_growth_mb=peak - third, reached=int(df["reached"].sum()),
              collisions=int(df["collisions"].sum()))
    return seconds, df


def main(quick: bool = False) -> None:
    from dask import config as dask_config
    from dask.distributed import Client, LocalCluster

    runs = 3 if quick else 30
    sweep = Sweep.figure3(runs=runs)
    table = Table("sweep", f"Figure-3 study: {len(sweep)} plans ({sweep!r})")
    tmp = Path(tempfile.mkdtemp(prefix="pfik-sweep-bench-"))
    print(f"  {sweep!r}", flush=True)

    from joblib.externals.loky import get_reusable_executor

    t1, serial = _run(table, "this process (joblib, n_jobs=1)", sweep, tmp / "serial.csv", 1)
    # Local processes and Dask take turns, twice, and each keeps its faster
    # run: on a shared machine a single run of either can be slowed by others.
    local_times, dask_times, startup = [], [], 0.0

    def on_dask(label: str, config: dict) -> tuple[float, object]:
        nonlocal startup
        # loky keeps its idle workers for reuse; they would count in Dask's memory
        get_reusable_executor().shutdown(wait=True)
        t0 = time.perf_counter()
        with dask_config.set(config), LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                protocol="tcp", dashboard_address=None) as cluster, Client(cluster) as client:
            startup = time.perf_counter() - t0
            return _run(table, label, sweep, tmp / "dask.parquet", 2, client=client)

    for rep in range(REPEATS):
        t2, local = _run(table, f"local processes (joblib loky, n_jobs=2), run {rep + 1}", sweep,
                         tmp / "local.csv", 2, n_jobs=2)
        local_times.append(t2)
        td, dask = on_dask(f"Dask LocalCluster (2 workers x 1 thread, profiler off), run {rep + 1}",
                           QUIET_WORKERS)
        dask_times.append(td)
    t_default, _ = on_dask("Dask LocalCluster (2 workers x 1 thread, Dask's defaults)", {})
    t2, td = min(local_times), min(dask_times)

    cols = [c for c in COLUMNS if c not in TIME_COLUMNS]
    same = serial[cols].equals(local[cols]) and serial[cols].equals(dask[cols])
    speedup = t1 / t2
    overhead = td / t2 - 1  # faster run of each
    peak = max(r["peak_rss_mb"] for r in table.rows)
    growth = max(r["rss_growth_mb"] for r in table.rows)
    collisions = sum(r["collisions"] for r in table.rows)
    table.add(backend="targets", seconds=f"2 workers {t2:.0f} s (target <= 300 s)",
              runs_per_s=f"speed-up {speedup:.2f} (target >= 1.8)",
              peak_rss_mb=f"{peak:.0f} MB (target <= 1024)",
              rss_growth_mb=f"{growth:.0f} MB (target ~0: flat in the runs)",
              collisions=f"{collisions} (target 0)")
    table.notes += [
        f"Dask overhead against local processes: {100 * overhead:+.1f} % (target <= +10 %), the "
        f"faster of {REPEATS} alternating runs of each ({', '.join(f'{t:.0f}' for t in local_times)} s "
        f"local, {', '.join(f'{t:.0f}' for t in dask_times)} s Dask); cluster start-up "
        f"{startup:.1f} s, not counted. Speed-up and the 2-worker time use the faster local run. "
        f"Workers started with {QUIET_WORKERS} (Dask's worker profiler off); with Dask's "
        f"defaults one run took {t_default:.0f} s ({100 * (t_default / t2 - 1):+.1f} %).",
        f"Same rows (all but the measured times) on the three backends: {same}.",
        "cpu_busy: CPU seconds used by this process and its workers per wall-clock second "
        "(1 worker: at most 1, 2 workers: at most 2). On a shared machine other jobs take cores "
        "away; a 2-worker run with cpu_busy well below 2 was starved, not slowed by pfik, and its "
        "speed-up is a lower bound of what 2 free cores give.",
        f"Times are wall-clock seconds of Sweep.run, rows written to CSV/Parquet as each run "
        f"finished ({tmp}).",
    ]
    for name in ("iterations", "particles", "tolerance", "sigma"):
        from pfik.experiments import summarize

        s = summarize(local, name, "time_total", baseline=sweep.baseline)
        lo, hi = s.groupby(name)["median"].median().iloc[[0, -1]]
        d = summarize(local, name, "deviation_mean", baseline=sweep.baseline)
        dlo, dhi = d.groupby(name)["median"].median().iloc[[0, -1]]
        table.notes.append(
            f"{name}: median run time {lo * 1e3:.0f} -> {hi * 1e3:.0f} ms, median deviation "
            f"{dlo:.4f} -> {dhi:.4f} scene units from the first to the last value (scenes' medians)")

    import matplotlib

    matplotlib.use("Agg")
    from pfik.viz.experiments import figure3

    fig = figure3(load_results(tmp / "local.csv"), baseline=sweep.baseline)
    RESULTS.mkdir(parents=True, exist_ok=True)
    fig.savefig(RESULTS / "sweep_figure3.png", dpi=110)
    table.notes.append("Figure: results/sweep_figure3.png (from the 2-process run).")
    table.write()


if __name__ == "__main__":
    import sys

    main(quick="--quick" in sys.argv)
