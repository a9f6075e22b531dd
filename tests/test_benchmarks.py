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


def test_the_hard_benchmark_states_each_family_s_verdict(monkeypatch):
    monkeypatch.syspath_prepend(str(BENCHMARKS.parent / "tests"))
    monkeypatch.syspath_prepend(str(BENCHMARKS))
    hard = importlib.import_module("hard")

    def row(family, n, solved="10/10", median=0.1, ratio=0.5, collisions=0):
        return dict(family=family, n=n, pfik_solved=solved, pfik_median_s=median,
                    time_ratio=ratio, pfik_collisions=collisions)

    lines = hard.verdicts([row("horn", 4), row("horn", 12, median=2.0),
                           row("hairpin", 6, ratio=2.5), row("hairpin", 8, solved="9/10")])
    assert lines[0].startswith("Targets, horn n = 4-12 ") and ": met (" in lines[0]
    assert ": NOT met (" in lines[1]
    assert lines[1].endswith("slower than OMPL at n = 6 (ratio 2.50); "
                             "not every seed solved at n = 8).")
