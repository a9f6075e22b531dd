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

import multiprocessing
import os
import tempfile
import time
from pathlib import Path

import psutil
from _harness import RESULTS, Table

from pfik.experiments import COLUMNS, TIME_COLUMNS, WORKER_CONFIG, Sweep, load_results, local_cluster
from pfik.experiments.store import _journal, results_format

REPEATS = 2  # alternating runs of the local-process and Dask backends


def _watch(parent: int, rows_file: str, every: float, conn) -> None:
    """Sample the memory of ``parent`` and its children until told to stop, then send the samples."""
    me = os.getpid()
    samples: list[tuple[int, float]] = []
    cpu_first: dict[int, float] = {}
    cpu_last: dict[int, float] = {}

    def rows() -> int:
        try:
            with open(rows_file, "rb") as fh:
                return max(0, sum(1 for _ in fh) - 1)
        except OSError:
            return 0

    def rss() -> float:
        root = psutil.Process(parent)
        total = 0
        for proc in [root, *root.children(recursive=True)]:
            if proc.pid == me:
                continue
            try:
                with proc.oneshot():
                    total += proc.memory_info().rss
                    t = proc.cpu_times()
            except psutil.Error:
                continue
            cpu_first.setdefault(proc.pid, t.user + t.system)
            cpu_last[proc.pid] = t.user + t.system
        return total / 2**20

    n = 0
    while not conn.poll(every):
        n += 1
        # Counting the rows costs more than the RSS: every 5th sample is enough.
        samples.append((rows() if n % 5 == 1 else samples[-1][0], rss()))
    samples.append((rows(), rss()))
    conn.send((samples, sum(cpu_last[p] - cpu_first[p] for p in cpu_last)))


class MemoryWatch:
    """Peak resident memory (MB) of this process and its children, against rows written.

    The sampling runs in a process of its own: a sampling thread in this
    process would wake every 0.1 s and take the GIL from the plans of the
    serial run (their summed time was 267 s beside such a thread, 192 s
    without, in two runs of the full study), which would flatter the speed-up
    of the parallel runs.
    """

    def __init__(self, out: Path, every: float = 0.1) -> None:
        # A Parquet file is written at the end; its rows accumulate in a journal.
        self.rows_file = _journal(out) if results_format(out) == "parquet" else out
        self.every = every
        self.samples: list[tuple[int, float]] = []  # (rows on disk, MB)
        self.cpu = 0.0

    def __enter__(self) -> MemoryWatch:
        ctx = multiprocessing.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._proc = ctx.Process(target=_watch, args=(os.getpid(), str(self.rows_file), self.every, child),
                                 daemon=True)
        self._proc.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._conn.send("stop")
        self.samples, self.cpu = self._conn.recv()
        self._proc.join()

    def cpu_seconds(self) -> float:
        """CPU seconds used by this process and its children while watched (not the watcher)."""
        return self.cpu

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
              plan_seconds=float(df["wall_time"].sum()),
              peak_rss_mb=peak, rss_first_third_mb=third,
              rss_growth_mb=peak - third, reached=int(df["reached"].sum()),
              collisions=int(df["collisions"].sum()))
    return seconds, df


def main(quick: bool = False) -> None:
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

    def on_dask(label: str, config: dict | None) -> tuple[float, object]:
        nonlocal startup
        # loky keeps its idle workers for reuse; they would count in Dask's memory
        get_reusable_executor().shutdown(wait=True)
        t0 = time.perf_counter()
        with local_cluster(2, config=config) as client:
            startup = time.perf_counter() - t0
            return _run(table, label, sweep, tmp / "dask.parquet", 2, client=client)

    for rep in range(REPEATS):
        t2, local = _run(table, f"local processes (joblib loky, n_jobs=2), run {rep + 1}", sweep,
                         tmp / "local.csv", 2, n_jobs=2)
        local_times.append(t2)
        td, dask = on_dask(f"Dask LocalCluster (2 workers x 1 thread, WORKER_CONFIG), run {rep + 1}",
                           None)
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
        f"Workers started with pfik.experiments.WORKER_CONFIG {WORKER_CONFIG}; with Dask's "
        f"defaults one run took {t_default:.0f} s ({100 * (t_default / t2 - 1):+.1f} %).",
        f"Same rows (all but the measured times) on the three backends: {same}.",
        "cpu_busy: CPU seconds used by this process and its workers per wall-clock second "
        "(1 worker: at most 1, 2 workers: at most 2). On a shared machine other jobs take cores "
        "away; a 2-worker run with cpu_busy well below 2 was starved, not slowed by pfik, and its "
        "speed-up is a lower bound of what 2 free cores give.",
        "plan_seconds: the planner's own wall-clock time summed over the rows (measured inside "
        "the worker): where it grows from one backend to another, the plans themselves ran "
        "slower there, not the scheduling around them.",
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
