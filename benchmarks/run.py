"""Run every benchmark script in this folder (``make bench``).

Each ``benchmarks/<name>.py`` defines ``main(quick: bool = False)``, which runs
pfik and its peers in one process and writes ``results/<name>.md`` and ``.csv``.
``python benchmarks/run.py [--quick] [name ...]``; ``--quick`` writes to
``results/quick/`` instead of the committed results.
"""

from __future__ import annotations

import argparse
import csv
import importlib
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from _harness import Table, machine, results_dir  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("names", nargs="*", help="benchmarks to run (default: all)")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions, for a smoke run")
    args = parser.parse_args()
    available = sorted(p.stem for p in HERE.glob("*.py") if not p.stem.startswith("_") and p.stem != "run")
    names = args.names or available
    summary = Table("summary", "pfik benchmark runs (the latest run of each benchmark)", quick=args.quick)
    # A run of some benchmarks keeps the other benchmarks' rows of earlier runs.
    previous = results_dir(args.quick) / "summary.csv"
    if previous.exists():
        with open(previous, newline="") as fh:
            summary.rows = [r for r in csv.DictReader(fh) if r.get("benchmark") not in names]
    for name in names:
        if name not in available:
            print(f"pfik bench: no benchmark {name!r}; available: {', '.join(available)}", file=sys.stderr)
            return 2
        print(f"== {name}", flush=True)
        t0 = time.perf_counter()
        importlib.import_module(name).main(quick=args.quick)
        summary.add(benchmark=name, seconds=time.perf_counter() - t0, date=time.strftime("%Y-%m-%d %H:%M"))
    summary.notes.append("machine: " + machine()["cpu"])
    summary.write()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
