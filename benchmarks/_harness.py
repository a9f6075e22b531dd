"""Shared pieces of the benchmark scripts: timing, the machine's description, results tables.

Every script in ``benchmarks/`` runs pfik and its peers in the same process run
and writes ``benchmarks/results/<name>.md`` (a Markdown table headed by the
machine it ran on) and ``<name>.csv``. ``run.py`` runs them all. A ``--quick``
run is a smoke test with fewer repetitions: it writes to ``results/quick/``
(not committed), so it leaves the committed results alone.
"""

from __future__ import annotations

import csv
import os
import platform
import statistics
import sys
import time
import tracemalloc
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from importlib import metadata
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).resolve().parent / "results"
QUICK_RESULTS = RESULTS / "quick"


def results_dir(quick: bool = False) -> Path:
    """Where a run writes its tables and figures (made if missing)."""
    path = QUICK_RESULTS if quick else RESULTS
    path.mkdir(parents=True, exist_ok=True)
    return path


def machine() -> dict[str, str]:
    """What the numbers were measured on."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    versions = {}
    for dist in ("pfik", "numpy", "python-fcl", "filterpy", "shapely", "ikpy",
                 "roboticstoolbox-python", "ompl"):
        try:
            versions[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            pass
    return {
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "cpu": cpu,
        "cores": str(os.cpu_count()),
        "packages": ", ".join(f"{k} {v}" for k, v in versions.items()),
    }


def timeit(fn: Callable[[], Any], repeat: int = 20, number: int = 1) -> list[float]:
    """Seconds per call of ``fn`` for ``repeat`` rounds of ``number`` calls (after one warm-up)."""
    fn()
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        out.append((time.perf_counter() - t0) / number)
    return out


def median(xs: Sequence[float]) -> float:
    return float(statistics.median(xs))


def percentile(xs: Sequence[float], q: float) -> float:
    s = sorted(xs)
    if not s:
        return float("nan")
    k = min(len(s) - 1, max(0, round(q / 100 * (len(s) - 1))))
    return float(s[k])


def peak_memory_mb(fn: Callable[[], Any]) -> tuple[Any, float]:
    """Run ``fn`` under tracemalloc; return its result and the peak of Python allocations (MB)."""
    tracemalloc.start()
    try:
        result = fn()
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return result, peak / 2**20


@dataclass
class Table:
    """A results table: ``rows`` of dicts with the same keys, plus free-text notes."""

    name: str
    title: str
    rows: list[dict[str, Any]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    quick: bool = False  # a smoke run: written to results/quick/

    def add(self, **row: Any) -> None:
        self.rows.append(row)
        print("  " + ", ".join(f"{k}={_fmt(v)}" for k, v in row.items()), flush=True)

    def write(self) -> Path:
        out = results_dir(self.quick)
        keys: list[str] = []
        for row in self.rows:
            keys += [k for k in row if k not in keys]
        md = [f"# {self.title}", ""]
        md += [f"- {k}: {v}" for k, v in machine().items()]
        md += ["", "| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
        md += ["| " + " | ".join(_fmt(r.get(k, "")) for k in keys) + " |" for r in self.rows]
        if self.notes:
            md += ["", *[f"- {n}" for n in self.notes]]
        path = out / f"{self.name}.md"
        path.write_text("\n".join(md) + "\n")
        with open(out / f"{self.name}.csv", "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=keys)
            writer.writeheader()
            writer.writerows(self.rows)
        print(f"wrote {path}")
        return path


def _fmt(v: Any) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)
