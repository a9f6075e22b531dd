"""Parameter sweeps (issue 7): the full study of figure 3, on 1 and 2 local workers and on Dask.

The study is :meth:`pfik.experiments.Sweep.figure3`: the paper's four ranges
(iterations 5-50, particles 5-30, tolerance 1e-1 to 1e-6, sigma 0.01-0.035),
one parameter at a time around the paper's baseline, 30 runs per setting, on
the three reachable examples (1890 plans). Every plan of it runs on three
backends: in this process (1 worker), on 2 local processes (joblib/loky) and
on a 2-worker ``dask.distributed.LocalCluster`` (one thread per worker
process, loopback, :data:`pfik.experiments.WORKER_CONFIG`).

Targets: the full study in at most 5 minutes on 2 cores; speed-up with 2
workers at least 1.8; Dask at most 10 % slower than local processes; peak
memory independent of the number of runs (rows go to disk as they finish)
and at most 1 GB.

**How the backends are compared.** The machine is shared: its speed drifts
by 20-50 % over minutes, so whole studies run one after the other compare the
minutes they ran in as much as the backends (in earlier runs the same
2-process study took 126 s and 197 s). The study is therefore cut into
chunks, each scene's settings in four groups (12 chunks of 120-180 plans, 10-25 s each);
the three backends run each chunk in turn, in an order that rotates from
chunk to chunk, and every backend's time is the sum over its chunks. Each
backend writes all its chunks to one results file with ``resume=True``, so
every backend plans the whole study exactly once, into one file, with
the same seeds. The loky workers and the Dask cluster stay up from their
first chunk to the end, as they would in one long sweep; loky's start (its
workers are spawned and import pfik inside the first local chunk) is
counted, the cluster's start is reported apart. The cluster runs in a process
of its own and is reached by its address; between its chunks its processes
are stopped, since even idle they would take CPU from the other backends'
workers (:class:`ClusterProcess`).

A second, shorter comparison runs Dask with its default worker settings
against local processes on four of the chunks (alternating, both warmed up
first), to show what :data:`~pfik.experiments.WORKER_CONFIG` is for.

**What the machine allows.** Two busy cores here run slower than one: the
same work takes more CPU time (caches, memory and the host are shared). The
report gives that slowdown twice: for the study's own runs (the 2 local
workers' CPU seconds against the one process's) and, before and after the
study, for a numpy loop with no pfik in it (:func:`machine_slowdown`). Either
caps the speed-up of 2 workers at about 2 divided by it.

Memory is the resident set of this process plus the backend's own worker
processes (and on Dask the scheduler's process), sampled every 0.25 s by a
separate process over the backend's chunks; "growth" compares the peak over
the backend's first third of chunks with its peak over the whole study, for
the worker processes, this process and the scheduler's process apart.

``--quick`` runs 3 runs per setting instead of 30, and writes to ``results/quick/``.
"""

from __future__ import annotations

import itertools
import json
import multiprocessing
import os
import statistics
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import psutil
from _harness import Table, results_dir

from pfik.experiments import COLUMNS, TIME_COLUMNS, WORKER_CONFIG, Sweep, load_results, local_cluster

GROUPS = 4  # chunks per scene
DEFAULTS_CHUNKS = (0, 3, 6, 9)  # the chunks of the Dask-defaults comparison


def _spawn(target: Any, *args: Any, daemon: bool = True) -> tuple[Any, Any]:
    """Start ``target(*args, conn)`` in a spawned process; return this end of the pipe and the process."""
    ctx = multiprocessing.get_context("spawn")
    conn, child = ctx.Pipe()
    proc = ctx.Process(target=target, args=(*args, child), daemon=daemon)
    proc.start()
    return conn, proc


def _watch(parent: int, every: float, conn) -> None:
    """Sample the resident memory of ``parent`` and each descendant until told to stop."""
    me = os.getpid()
    samples: list[tuple[float, dict[int, int]]] = []
    procs: list[psutil.Process] = []
    n = 0
    while not conn.poll(every):
        # Listing the descendants scans all of /proc (most of the cost of a
        # sample): once a second is enough, processes live for minutes here.
        if n % round(1 / every) == 0:
            try:
                root = psutil.Process(parent)
                procs = [p for p in [root, *root.children(recursive=True)] if p.pid != me]
            except psutil.Error:
                break
        n += 1
        sample = {}
        for proc in procs:
            try:
                sample[proc.pid] = proc.memory_info().rss
            except psutil.Error:
                pass
        samples.append((time.time(), sample))
    conn.send(samples)


class MemoryWatch:
    """Resident memory of this process and each of its descendants over time.

    The sampling runs in a process of its own: a sampling thread in this
    process would wake every 0.1 s and take the GIL from the plans of the
    serial backend (their summed time was 267 s beside such a thread, 192 s
    without, in two runs of the full study), which would flatter the speed-up
    of the parallel ones.
    """

    def __init__(self, every: float = 0.25) -> None:
        self.every = every
        self.samples: list[tuple[float, dict[int, int]]] = []  # (time.time(), {pid: bytes})

    def __enter__(self) -> MemoryWatch:
        self._conn, self._proc = _spawn(_watch, os.getpid(), self.every)
        return self

    def __exit__(self, *exc: object) -> None:
        self._conn.send("stop")
        self.samples = self._conn.recv()
        self._proc.join()

    def peak_mb(self, windows: list[tuple[float, float]], pids: set[int]) -> float:
        """Peak over the samples inside ``windows`` of the memory of ``pids`` together."""
        vals = [sum(rss for pid, rss in s.items() if pid in pids)
                for t, s in self.samples if any(a <= t <= b for a, b in windows)]
        return max(vals) / 2**20 if vals else float("nan")

    def growth_mb(self, early: list[tuple[float, float]], windows: list[tuple[float, float]],
                  pids: set[int]) -> float:
        """How much higher the peak of ``pids`` over ``windows`` is than over ``early``."""
        return self.peak_mb(windows, pids) - self.peak_mb(early, pids)


def _serve(conn) -> None:
    """Run the chunks sent by :class:`SweepProcess`, send back the seconds of each."""
    while True:
        job = conn.recv()
        if job is None:
            return
        chunk, out, options = job
        t0 = time.perf_counter()
        chunk.run(out, resume=True, progress=True, **options)
        conn.send(time.perf_counter() - t0)


class SweepProcess:
    """A process of its own that runs chunks on request, for the serial backend.

    The LocalCluster's scheduler runs in the benchmark's own process, and its
    event loop wakes several times a second: plans run there would share the
    GIL with it (a quick study took 39.6 s there, 24.7 s in a process of its
    own).
    """

    def __enter__(self) -> SweepProcess:
        self._conn, self._proc = _spawn(_serve)
        self.pid = self._proc.pid
        return self

    def run(self, chunk: Sweep, out: Path, **options: Any) -> float:
        self._conn.send((chunk, out, options))
        return self._conn.recv()

    def __exit__(self, *exc: object) -> None:
        self._conn.send(None)
        self._proc.join()


def _hold_cluster(config: dict[str, Any], conn) -> None:
    """Start a 2-worker LocalCluster, send back its address, keep it until told to stop."""
    import dask

    # Frozen for a minute, the scheduler would otherwise warn that its event
    # loop was unresponsive (tick.limit) when it is let go again.
    with dask.config.set({"distributed.admin.tick.limit": "1h"}), \
            local_cluster(2, config=config) as client:
        conn.send(client.scheduler.address)
        conn.recv()


class ClusterProcess:
    """A 2-worker Dask LocalCluster in a process of its own, frozen while other backends run.

    An idle cluster is not idle: its scheduler, nannies and workers wake
    several times a second (see :meth:`idle_cores`). Left running during the
    other backends' chunks it would take that from their workers, and the
    2-process backend, which keeps both cores busy, would pay for it. So the
    cluster's processes are stopped (SIGSTOP) between its own chunks and
    continued before each, as if the cluster had been there alone; the
    benchmark reaches it by address, as ``pfik sweep --scheduler`` does.
    """

    def __init__(self, config: dict[str, Any]) -> None:
        self.config = config

    def __enter__(self) -> ClusterProcess:
        # Not a daemon: a daemonic process may not start the cluster's worker processes.
        self._conn, self._proc = _spawn(_hold_cluster, self.config, daemon=False)
        self.address: str = self._conn.recv()
        self.pid = self._proc.pid
        return self

    def processes(self) -> list[psutil.Process]:
        """The scheduler's process (first), then its workers."""
        root = psutil.Process(self.pid)
        return [root, *root.children(recursive=True)]

    def pids(self) -> set[int]:
        return {p.pid for p in self.processes()}

    def freeze(self) -> None:
        for proc in self.processes():
            proc.suspend()

    def thaw(self, settle: float = 0.5) -> None:
        """Continue the cluster, then give it ``settle`` seconds to catch up on its timers.

        Just continued, the processes run the periodic work they missed (in
        checks, 30-50 ms of CPU in the first 0.5 s against 10-30 ms idle); a
        cluster that had been running all along would not.
        """
        for proc in reversed(self.processes()):
            proc.resume()
        time.sleep(settle)

    def idle_cores(self, seconds: float = 5.0) -> float:
        """Cores the running cluster uses while it has nothing to do."""
        before = _cpu_seconds(self.pids())
        time.sleep(seconds)
        return (_cpu_seconds(self.pids()) - before) / seconds

    def __exit__(self, *exc: object) -> None:
        self.thaw(settle=0)
        self._conn.send("stop")
        self._proc.join()


def _numpy_loop(conn) -> None:
    """Time a small-array numpy loop (no pfik in it) on request: CPU seconds per call."""
    import numpy as np

    a = np.random.default_rng(0).random((30, 4))

    def loop() -> None:
        for _ in range(60_000):
            np.hypot(*(np.sin(np.cumsum(a, axis=1)) @ np.ones((4, 2))).T).sum()

    loop()  # warm
    while conn.recv() is not None:
        c0 = time.process_time()
        loop()
        conn.send(time.process_time() - c0)


def machine_slowdown(reps: int = 4) -> float:
    """How much slower a pfik-free numpy loop runs in two processes at once than alone.

    The ratio of the median CPU seconds of one loop run side by side with
    another to that of one run alone (in turn on either process). CPU time
    leaves out the moments a process waits for a core, so this is the
    machine's own slowdown with both cores busy: it caps any workload's
    speed-up on 2 processes at about ``2 / ratio``.
    """
    procs = [_spawn(_numpy_loop) for _ in range(2)]
    alone, paired = [], []
    for k in range(reps):
        conn = procs[k % 2][0]
        conn.send(1)
        alone.append(conn.recv())
        for c, _ in procs:
            c.send(1)
        paired += [c.recv() for c, _ in procs]
    for c, p in procs:
        c.send(None)
        p.join()
    return statistics.median(paired) / statistics.median(alone)


def _descendants() -> set[int]:
    return {p.pid for p in psutil.Process().children(recursive=True)}


def _cpu_seconds(pids: set[int]) -> float:
    total = 0.0
    for pid in pids:
        try:
            t = psutil.Process(pid).cpu_times()
        except psutil.Error:
            continue
        total += t.user + t.system
    return total


@dataclass
class Backend:
    """One way of running the chunks, and what was measured on each."""

    label: str
    out: Path
    options: dict[str, Any]
    workers: int
    pids: set[int] = field(default_factory=set)  # this process and the backend's workers
    seconds: list[float] = field(default_factory=list)  # per chunk
    cpu: list[float] = field(default_factory=list)
    windows: list[tuple[float, float]] = field(default_factory=list)
    rows_after: list[int] = field(default_factory=list)  # rows in the file after each chunk
    caller_cpu: list[float] = field(default_factory=list)  # this process's CPU seconds per chunk
    process: SweepProcess | None = None  # runs the chunks instead of this process
    cluster: ClusterProcess | None = None  # the Dask cluster the chunks go to

    def run(self, chunk: Sweep, others: set[int]) -> None:
        if self.process is not None:
            self.pids = {self.process.pid}
        else:
            self.pids.add(os.getpid())
        if self.cluster is not None:
            self.cluster.thaw()
            self.pids |= self.cluster.pids()
        before = _descendants()
        cpu0 = _cpu_seconds(self.pids)
        mine0 = _cpu_seconds({os.getpid()})
        w0 = time.time()
        if self.process is not None:
            self.seconds.append(self.process.run(chunk, self.out, **self.options))
        else:
            t0 = time.perf_counter()
            chunk.run(self.out, resume=True, progress=True, **self.options)
            self.seconds.append(time.perf_counter() - t0)
        self.windows.append((w0, time.time()))
        if self.cluster is not None:
            self.cluster.freeze()
        # loky spawns its workers in its first chunk: they are this backend's from then on.
        self.pids |= _descendants() - before - others
        self.cpu.append(_cpu_seconds(self.pids) - cpu0)
        self.caller_cpu.append(_cpu_seconds({os.getpid()}) - mine0)
        # Every chunk plans all its runs (checked at the end): no need to read the file.
        self.rows_after.append((self.rows_after[-1] if self.rows_after else 0) + len(chunk))

    def results(self, sweep: Sweep):
        return sweep.order(load_results(self.out))


def chunks_of(sweep: Sweep, groups: int = GROUPS) -> list[Sweep]:
    """The study cut into pieces: each scene's settings in ``groups`` consecutive groups.

    Every piece has the study's runs per setting and seed, so its runs have
    the study's seeds and rows.
    """
    out = []
    n = len(sweep.settings)
    bounds = [round(k * n / groups) for k in range(groups + 1)]
    for label in sweep.labels:
        for a, b in itertools.pairwise(bounds):
            out.append(Sweep(label, sweep.settings[a:b], runs=len(sweep.seeds), seed=sweep.seed,
                             baseline=sweep.baseline))
    return out


def _spread(xs: list[float]) -> str:
    return f"median {statistics.median(xs):.2f}, range {min(xs):.2f}-{max(xs):.2f}"


def main(quick: bool = False) -> None:
    runs = 3 if quick else 30
    sweep = Sweep.figure3(runs=runs)
    chunks = chunks_of(sweep)
    assert sorted(r.key for c in chunks for r in c.runs()) == sorted(r.key for r in sweep.runs())
    table = Table("sweep", f"Figure-3 study: {len(sweep)} plans ({sweep!r})", quick=quick)
    tmp = Path(tempfile.mkdtemp(prefix="pfik-sweep-bench-"))
    print(f"  {sweep!r} in {len(chunks)} chunks", flush=True)

    slowdown_before = machine_slowdown()
    local = Backend("local processes (joblib loky, n_jobs=2)", tmp / "local.csv", {"n_jobs": 2}, 2)
    with MemoryWatch() as watch, SweepProcess() as alone:
        serial = Backend("one process (joblib, n_jobs=1)", tmp / "serial.csv", {"n_jobs": 1}, 1,
                         process=alone)
        t0 = time.perf_counter()
        with ClusterProcess(WORKER_CONFIG) as cluster:
            startup = time.perf_counter() - t0
            idle = cluster.idle_cores()
            cluster.freeze()
            dask = Backend("Dask LocalCluster (2 workers x 1 thread, WORKER_CONFIG)",
                           tmp / "dask.parquet", {"scheduler": cluster.address}, 2, cluster=cluster)
            backends = [serial, local, dask]
            for i, chunk in enumerate(chunks):
                print(f"  chunk {i + 1}/{len(chunks)}: {chunk!r}", flush=True)
                for b in backends[i % 3:] + backends[:i % 3]:
                    b.run(chunk, cluster.pids() | {alone.pid})
        # Dask's defaults against local processes on a few chunks, both warm.
        picked = [chunks[i] for i in DEFAULTS_CHUNKS if i < len(chunks)]
        with ClusterProcess({}) as plain:
            Sweep("corridor", [sweep.baseline], runs=2).run(scheduler=plain.address, progress=False)
            idle_defaults = plain.idle_cores()
            plain.freeze()
            defaults = Backend("Dask LocalCluster (2 workers x 1 thread, Dask's defaults)",
                               tmp / "defaults.parquet", {"scheduler": plain.address}, 2,
                               cluster=plain)
            local_again = Backend("local processes, same chunks", tmp / "local_again.csv",
                                  {"n_jobs": 2}, 2, pids=set(local.pids))
            for k, chunk in enumerate(picked):
                pair = [local_again, defaults] if k % 2 == 0 else [defaults, local_again]
                for b in pair:
                    b.run(chunk, plain.pids() | {alone.pid})

    slowdown_after = machine_slowdown()
    # The samples, for a closer look at where memory went.
    (tmp / "memory.json").write_text(json.dumps({
        "samples": watch.samples,
        "backends": {b.label: {"pids": sorted(b.pids), "windows": b.windows} for b in backends}}))
    frames = {b.label: b.results(sweep) for b in backends}
    third = len(sweep) / 3
    for b in backends:
        df = frames[b.label]
        seconds = sum(b.seconds)
        early = [w for w, n in zip(b.windows, b.rows_after, strict=True) if n <= third]
        peak = watch.peak_mb(b.windows, b.pids)
        # The plans run in the workers (for the serial backend, in its process);
        # this process hands out the runs and writes the rows, through the
        # scheduler's process on Dask.
        scheduler = {b.cluster.pid} if b.cluster is not None else set()
        workers = b.pids - {os.getpid()} - scheduler
        table.add(backend=b.label, workers=b.workers, runs=len(df), seconds=seconds,
                  runs_per_s=len(df) / seconds, cpu_busy=sum(b.cpu) / seconds,
                  plan_seconds=float(df["wall_time"].sum()), peak_rss_mb=peak,
                  rss_first_third_mb=watch.peak_mb(early, b.pids),
                  workers_growth_mb=watch.growth_mb(early, b.windows, workers),
                  caller_growth_mb=(watch.growth_mb(early, b.windows, {os.getpid()})
                                    if b.process is None else 0.0),
                  scheduler_growth_mb=watch.growth_mb(early, b.windows, scheduler) if scheduler else 0.0,
                  reached=int(df["reached"].sum()), collisions=int(df["collisions"].sum()))
    for b in (local_again, defaults):
        df = load_results(b.out)
        table.add(backend=f"{b.label} ({len(picked)} chunks)", workers=b.workers, runs=len(df),
                  seconds=sum(b.seconds), runs_per_s=len(df) / sum(b.seconds),
                  cpu_busy=sum(b.cpu) / sum(b.seconds), plan_seconds=float(df["wall_time"].sum()),
                  reached=int(df["reached"].sum()), collisions=int(df["collisions"].sum()))

    t1, t2, td = (sum(b.seconds) for b in backends)
    speedup, overhead = t1 / t2, td / t2 - 1
    plan_ratio = frames[local.label]["wall_time"].sum() / frames[serial.label]["wall_time"].sum()
    # CPU time does not count the moments a worker waits for a core, so this ratio is
    # how much slower the same work ran with both cores busy, whatever took turns with it.
    cpu_ratio = (sum(local.cpu) - sum(local.caller_cpu)) / sum(serial.cpu)
    ceiling = local.workers / cpu_ratio
    per_chunk_speedup = [a / b for a, b in zip(serial.seconds, local.seconds, strict=True)]
    per_chunk_overhead = [100 * (d / b - 1) for d, b in zip(dask.seconds, local.seconds, strict=True)]
    defaults_overhead = sum(defaults.seconds) / sum(local_again.seconds) - 1
    cols = [c for c in COLUMNS if c not in TIME_COLUMNS]
    first = frames[serial.label][cols]
    same = all(first.equals(frames[b.label][cols]) for b in backends)
    complete = all(len(f) == len(sweep) and not f.duplicated(["scene", "run", *sweep.varied]).any()
                   for f in frames.values())
    peak = max(r["peak_rss_mb"] for r in table.rows[:3])
    growth = max(r["workers_growth_mb"] for r in table.rows[:3])
    caller_growth = max(r["caller_growth_mb"] for r in table.rows[:3])
    scheduler_growth = max(r["scheduler_growth_mb"] for r in table.rows[:3])
    # Chunks run by this process, and the Dask-defaults cluster's warm-up.
    sweeps_here = sum(len(b.seconds) for b in (local, dask, local_again, defaults)) + 1
    hand_out = {b.label: 1e3 * sum(b.caller_cpu) / len(sweep) for b in (local, dask)}
    collisions = sum(r["collisions"] for r in table.rows)
    table.add(backend="targets", seconds=f"2 workers {t2:.0f} s (target <= 300 s)",
              runs_per_s=f"speed-up {speedup:.2f} (target >= 1.8; {ceiling:.2f} at best here)",
              plan_seconds=f"Dask overhead {100 * overhead:+.1f} % (target <= +10 %)",
              peak_rss_mb=f"{peak:.0f} MB (target <= 1024)",
              workers_growth_mb=f"{growth:.0f} MB (target ~0: flat in the runs)",
              collisions=f"{collisions} (target 0)")
    table.notes += [
        f"The study ran in {len(chunks)} chunks (each scene's settings in {GROUPS} groups), each "
        "chunk on the three backends in turn, the order rotating from chunk to chunk; seconds "
        "are the sums over the chunks (see the module docstring for why).",
        f"Per chunk: speed-up of 2 local processes {_spread(per_chunk_speedup)}; Dask against "
        f"local processes {_spread(per_chunk_overhead)} %.",
        f"Every backend planned every run of the study exactly once: {complete}. Same rows (all "
        f"but the measured times) on the three backends: {same}.",
        f"Dask cluster start-up {startup:.1f} s, not counted; loky's start is counted in its "
        f"first chunk ({local.seconds[0]:.1f} s, against {serial.seconds[0]:.1f} s in one "
        "process), and so is the Dask workers' import of pfik, in theirs. The serial backend "
        "runs in a process of its own (spawned before the study, pfik imported inside its "
        "first chunk); the cluster too, reached by its address, as with pfik sweep --scheduler.",
        f"An idle cluster is not idle: running with nothing to do, it used {idle:.3f} of a core "
        f"with WORKER_CONFIG ({idle_defaults:.3f} with Dask's defaults). So its processes are "
        "stopped (SIGSTOP) outside its own chunks, and take nothing from the other backends.",
        f"Dask with its default worker settings (profiler every 10 ms, tick 20 ms, ...) against "
        f"local processes on chunks {', '.join(str(i + 1) for i in DEFAULTS_CHUNKS)}: "
        f"{100 * defaults_overhead:+.1f} % ({sum(defaults.seconds):.0f} s against "
        f"{sum(local_again.seconds):.0f} s); with pfik.experiments.WORKER_CONFIG "
        f"{WORKER_CONFIG}: {100 * overhead:+.1f} % over the whole study.",
        "Handing out the runs and writing the rows cost this process "
        + ", ".join(f"{ms:.1f} ms of CPU per run on {label.split(' (')[0]}"
                    for label, ms in hand_out.items())
        + ": time the two cores' workers lose to it.",
        f"Memory: peak_rss_mb is the backend's processes together (its workers, this process, "
        "which hands out the runs and writes the rows, and on Dask the scheduler's process; for "
        "the serial backend, the one process that plans); the growth columns compare the "
        "backend's first third of chunks with all of them. The workers, where the runs are "
        f"planned, stay flat. This process grew by up to {caller_growth:.0f} MB over the "
        f"{sweeps_here} sweeps it ran, the scheduler's process by {scheduler_growth:.0f} MB over "
        f"its {len(dask.seconds)} (distributed keeps a record of the tasks it was sent).",
        f"The plans themselves took {plan_ratio:.3f} times as long on 2 local processes as in "
        "one (plan_seconds, wall-clock time inside the workers): with both cores busy, what "
        "else runs (this process handing out the runs, the memory sampler) takes turns with "
        "the workers, and the two cores share caches, memory and the host.",
        f"What caps the speed-up: the 2 local workers used {cpu_ratio:.3f} times the CPU "
        "seconds that the one process used for the same runs (each worker also imports pfik "
        "once). CPU time leaves out the moments a worker waits for a core, so this is the "
        "work itself running slower with both cores busy. With that slowdown and nothing "
        f"else, 2 workers would reach a speed-up of {ceiling:.2f}; the measured {speedup:.2f} "
        f"is {100 * speedup / ceiling:.0f} % of it. The rest is this process handing out "
        "the runs, the workers' start, and a worker idle at the end of a chunk.",
        "The machine itself, with no pfik: a loop of small-array numpy operations used "
        f"{slowdown_before:.3f} times the CPU seconds in two processes at once as alone before "
        f"the study, {slowdown_after:.3f} after it (machine_slowdown), a ceiling of "
        f"{2 / slowdown_before:.2f} and {2 / slowdown_after:.2f} for such a workload on 2 "
        "processes.",
        "cpu_busy: CPU seconds used by this process and the backend's workers per wall-clock "
        "second (1 worker: at most 1, 2 workers: at most 2). On a shared machine other jobs take "
        "cores away; a 2-worker run with cpu_busy well below 2 was starved, not slowed by pfik.",
        "plan_seconds: the planner's own wall-clock time summed over the rows (measured inside "
        "the worker): where it grows from one backend to another, the plans themselves ran "
        "slower there, not the scheduling around them.",
        f"Rows were written to CSV/Parquet as each run finished ({tmp}).",
    ]
    from pfik.experiments import summarize

    local_rows = frames[local.label]
    for name in ("iterations", "particles", "tolerance", "sigma"):
        s = summarize(local_rows, name, "time_total", baseline=sweep.baseline)
        lo, hi = s.groupby(name)["median"].median().iloc[[0, -1]]
        d = summarize(local_rows, name, "deviation_mean", baseline=sweep.baseline)
        dlo, dhi = d.groupby(name)["median"].median().iloc[[0, -1]]
        table.notes.append(
            f"{name}: median run time {lo * 1e3:.0f} -> {hi * 1e3:.0f} ms, median deviation "
            f"{dlo:.4f} -> {dhi:.4f} scene units from the first to the last value (scenes' medians)")

    import matplotlib

    matplotlib.use("Agg")
    from pfik.viz.experiments import figure3

    fig = figure3(local_rows, baseline=sweep.baseline)
    out = results_dir(quick)
    fig.savefig(out / "sweep_figure3.png", dpi=110)
    # The figure's rows, for notebook 09 to read its findings from (every column
    # but the times is the same on every backend and in every run of the study).
    local_rows.to_parquet(out / "sweep_rows.parquet", index=False)
    where = "results/quick" if quick else "results"
    table.notes.append(f"Figure: {where}/sweep_figure3.png, drawn from the 2-process run's rows "
                       f"({where}/sweep_rows.parquet).")
    table.write()


if __name__ == "__main__":
    import sys

    main(quick="--quick" in sys.argv)
