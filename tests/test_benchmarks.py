"""The benchmark scripts stay importable (``make bench`` runs them; CI does not).

A benchmark that no longer imports -- a renamed pfik name, a moved helper --
only shows when someone runs ``make bench``; importing each one here catches
it in every test run. Running them is ``make bench``'s job (they take minutes
and need the ``bench`` extra's peers, which they import only when run).
"""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"
NAMES = sorted(p.stem for p in BENCHMARKS.glob("*.py") if not p.stem.startswith("_") and p.stem != "run")


def test_the_runner_finds_the_benchmarks():
    assert {"collision", "freespace", "ik", "kinematics", "plan", "sweep"} <= set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_benchmark_imports_and_has_main(name, monkeypatch):
    monkeypatch.syspath_prepend(str(BENCHMARKS.parent / "tests"))
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    monkeypatch.delitem(sys.modules, name, raising=False)
    module = importlib.import_module(name)
    assert callable(module.main)


def test_a_quick_run_leaves_the_committed_results_alone(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    import _harness

    monkeypatch.setattr(_harness, "RESULTS", tmp_path / "results")
    monkeypatch.setattr(_harness, "QUICK_RESULTS", tmp_path / "results" / "quick")
    table = _harness.Table("demo", "A smoke run", quick=True)
    table.add(case="a", seconds=1.0)
    path = table.write()
    assert path == tmp_path / "results" / "quick" / "demo.md"
    assert sorted(p.name for p in (tmp_path / "results").iterdir()) == ["quick"]
    assert (tmp_path / "results" / "quick" / "demo.csv").read_text().splitlines() == ["case,seconds", "a,1.0"]
    full = _harness.Table("demo", "A full run")
    assert full.write() == tmp_path / "results" / "demo.md"


def test_the_machine_check_runs_its_two_processes_and_ends_them(monkeypatch):
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    import psutil
    import sweep

    def children() -> set[int]:
        # multiprocessing's resource tracker, started with the first spawned process, stays.
        return {p.pid for p in psutil.Process().children(recursive=True)
                if "resource_tracker" not in " ".join(p.cmdline())}

    before = children()
    ratio = sweep.machine_slowdown(reps=1)
    # A ratio of two CPU times of the same loop: positive and finite whatever the machine does.
    assert 0.2 < ratio < 5.0
    assert children() <= before
