"""Parameter sweeps (pfik.experiments, ``pfik sweep``): specs, seeds, files, backends, resume, plots."""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given
from hypothesis import strategies as st
from independent_checker import IndependentChecker

import pfik
from pfik.cli import main as cli_main
from pfik.experiments import (
    BASELINE,
    COLUMNS,
    OPTIONAL,
    PAPER_RANGES,
    PARAMETERS,
    TIME_COLUMNS,
    WORKER_CONFIG,
    WORKER_ENVIRONMENT,
    ResultWriter,
    Sweep,
    SweepError,
    batch_sizes,
    deviation,
    load_results,
    local_cluster,
    one_at_a_time_settings,
    parse_param,
    parse_values,
    recheck,
    replay,
    row_parameters,
    run_one,
    seeds_for,
    summarize,
)
from pfik.experiments.sweep import keys_of

ROOT = Path(__file__).resolve().parent.parent
#: A reachable example and an unreachable one (decided before planning, so cheap).
REACHABLE = "cluttered"
UNREACHABLE = "far_goal"
#: Light settings: the tests check the machinery, not the planner's quality.
LIGHT = {"particles": [10, 25]}


def same_rows(a: pd.DataFrame, b: pd.DataFrame) -> None:
    """Equal in everything but the measured times."""
    cols = [c for c in COLUMNS if c not in TIME_COLUMNS]
    pd.testing.assert_frame_equal(a[cols].reset_index(drop=True), b[cols].reset_index(drop=True))


# -- specs ------------------------------------------------------------------------
@pytest.mark.parametrize(("spec", "values"), [
    ("particles=5:30:5", [5, 10, 15, 20, 25, 30]),
    ("particles=30:5:-10", [30, 20, 10]),
    ("iterations=5", [5]),
    ("iterations=5,10,5,50", [5, 10, 50]),
    ("sigma=0.01,0.02,0.035", [0.01, 0.02, 0.035]),
    ("sigma=0.01:0.035:0.005", [0.01, 0.015, 0.02, 0.025, 0.03, 0.035]),
    ("tolerance=1e-1:1e-6:*0.1", [0.1, 0.01, 0.001, 1e-4, 1e-5, 1e-6]),
    ("particles=1:64:*2", [1, 2, 4, 8, 16, 32, 64]),
    ("try_all=true,false", [True, False]),
    (" spacing = 0.05 ", [0.05]),
])
def test_parse_param_known_values(spec, values):
    name, got = parse_param(spec)
    assert name == spec.split("=")[0].strip()
    assert got == values
    assert all(type(v) is type(values[0]) for v in got)


@pytest.mark.parametrize(("spec", "message"), [
    ("particles", "particles: expected name=values, e.g. particles=5:30:5"),
    ("particlez=5", "particlez=5: unknown planner parameter; expected one of " + ", ".join(PARAMETERS)),
    ("particles=5:30:0", "particles=5:30:0: expected a step != 0, got '0'"),
    ("particles=5:30:-5", "particles=5:30:-5: the step -5 goes away from 30 (start 5)"),
    ("particles=5.5", "particles=5.5: expected an integer, got '5.5'"),
    ("particles=0,5", "particles=0,5: expected an integer >= 1, got 0"),
    ("particles=", "particles=: expected at least one value"),
    ("particles=5,,6", "particles=5,,6: expected values separated by commas, got '5,,6'"),
    ("sigma=abc", "sigma=abc: expected a finite number, got 'abc'"),
    ("sigma=nan", "sigma=nan: expected a finite number, got 'nan'"),
    ("sigma=-0.01", "sigma=-0.01: expected a finite width > 0 (radians), got -0.01"),
    ("sigma=1:2:3:4", "sigma=1:2:3:4: expected start:stop, start:stop:step or start:stop:*factor, "
                      "got '1:2:3:4'"),
    ("tolerance=1e-1:1e-6:*10", "tolerance=1e-1:1e-6:*10: the factor 10 never takes 1e-1 to 1e-6"),
    ("tolerance=0:1:*2", "tolerance=0:1:*2: a geometric range needs start and stop > 0, got '0:1:*2'"),
    ("particles=1:10:*1.5", "particles=1:10:*1.5: expected integers, but '1:10:*1.5' gives "
                            "non-integer values"),
    ("particles=1:1000000", "particles=1:1000000: expands to more than 10000 values"),
    ("try_all=yes", "try_all=yes: expected true or false, got 'yes'"),
])
def test_parse_param_errors_name_the_spec(spec, message):
    with pytest.raises(SweepError) as info:
        parse_param(spec)
    assert str(info.value) == message


def test_paper_ranges_and_designs():
    assert PAPER_RANGES["particles"] == parse_values("particles", "5:30:5")
    assert PAPER_RANGES["tolerance"] == parse_values("tolerance", "1e-1:1e-6:*0.1")
    assert PAPER_RANGES["sigma"] == parse_values("sigma", "0.01:0.035:0.005")
    # One at a time: each range around the baseline, the baseline itself once.
    settings = one_at_a_time_settings(PAPER_RANGES)
    assert len(settings) == sum(len(v) for v in PAPER_RANGES.values()) - 3
    assert sum(s == BASELINE for s in settings) == 1
    for s in settings:
        off = [p for p in PAPER_RANGES if s[p] != BASELINE[p]]
        assert len(off) <= 1
    sweep = Sweep.figure3(runs=30)
    assert sweep.labels == ("cluttered", "corridor", "gap")
    assert len(sweep) == 3 * 21 * 30
    assert sweep.varied == ("particles", "sigma", "iterations", "tolerance")
    grid = Sweep.grid(UNREACHABLE, {"particles": "5:30:5", "sigma": "0.01,0.02,0.035"}, runs=2)
    assert len(grid.settings) == 18 and len(grid) == 36
    assert [(s["particles"], s["sigma"]) for s in grid.settings[:4]] == [
        (5, 0.01), (5, 0.02), (5, 0.035), (10, 0.01)]


def test_sweep_rejects_bad_definitions():
    with pytest.raises(SweepError, match=r"^scenes: expected at least one scene$"):
        Sweep([], [{}])
    with pytest.raises(SweepError, match=r"^scenes: expected scenes with different names, got "
                                         r"\['far_goal'\] twice$"):
        Sweep(["far_goal", "far_goal"], [{}])
    with pytest.raises(SweepError, match=r"^runs: expected an integer >= 1, got 0$"):
        Sweep(UNREACHABLE, [{}], runs=0)
    with pytest.raises(SweepError, match=r"^seed: expected an integer >= 0, got -1$"):
        Sweep(UNREACHABLE, [{}], seed=-1)
    with pytest.raises(SweepError, match=r"^particles: expected an integer >= 1, got 0$"):
        Sweep(UNREACHABLE, [{"particles": 0}])
    with pytest.raises(SweepError, match=r"^bogus: unknown planner parameter"):
        Sweep(UNREACHABLE, [{"bogus": 1}])
    with pytest.raises(SweepError, match=r"^n_jobs: expected an integer other than 0"):
        Sweep(UNREACHABLE, [{}], runs=1).run(n_jobs=0, progress=False)


# -- seeds --------------------------------------------------------------------------
def test_seeds_are_distinct_recorded_and_prefix_stable():
    assert seeds_for(0, 10) == seeds_for(0, 40)[:10]
    assert len(set(seeds_for(3, 5000))) == 5000
    assert seeds_for(1, 5) != seeds_for(2, 5)
    sweep = Sweep.grid(UNREACHABLE, {"particles": [5, 10]}, runs=4, seed=9)
    df = sweep.run(progress=False)
    # Runs with the same index share their seed across settings (common random numbers).
    assert df.groupby("run")["seed"].nunique().eq(1).all()
    assert sorted(set(df["seed"])) == sorted(seeds_for(9, 4))
    assert df.groupby("particles")["seed"].nunique().eq(4).all()


def test_global_random_state_untouched():
    np.random.seed(1234)  # noqa: NPY002 - the state under test
    before = np.random.get_state()[1].copy()  # noqa: NPY002
    Sweep.grid([UNREACHABLE, REACHABLE], {"particles": [10]}, runs=1).run(progress=False)
    assert np.array_equal(np.random.get_state()[1], before)  # noqa: NPY002


# -- files ----------------------------------------------------------------------------
def _row(i: int, **over):
    row = {name: kind() for name, kind in COLUMNS.items()}
    row.update(BASELINE)
    row.update(scene="a, \"quoted\" name", run=i, seed=2**31 + i, reached=i % 2 == 0, reason="reached",
               final_distance=0.1 + 0.2, deviation_mean=float("nan"), deviation_max=float("inf"),
               path_length=1e-300 * (i + 1), time_total=np.float64(1 / 3), n_poses=np.int64(7))
    row.update(over)
    return row


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_writer_round_trips_exactly(tmp_path, suffix):
    out = tmp_path / f"rows{suffix}"
    with ResultWriter(out) as w:
        for i in range(3):
            w.write(_row(i))
    df = load_results(out)
    assert list(df.columns) == list(COLUMNS)
    assert df["run"].tolist() == [0, 1, 2] and df["seed"].tolist() == [2**31, 2**31 + 1, 2**31 + 2]
    assert df["scene"].tolist() == ['a, "quoted" name'] * 3
    assert df["final_distance"].tolist() == [0.1 + 0.2] * 3  # exact, not 0.3
    assert df["path_length"].tolist() == [1e-300, 2e-300, 3e-300]
    assert df["time_total"].tolist() == [1 / 3] * 3
    assert df["deviation_mean"].isna().all() and np.isinf(df["deviation_max"]).all()
    assert df["reached"].tolist() == [True, False, True] and df["reached"].dtype == bool
    assert df["n_poses"].dtype == np.int64
    assert not (tmp_path / f"rows{suffix}.partial.csv").exists()


def test_writer_refuses_to_overwrite_and_checks_columns(tmp_path):
    out = tmp_path / "rows.csv"
    with ResultWriter(out) as w:
        w.write(_row(0))
    with pytest.raises(SweepError) as info:
        ResultWriter(out)
    assert str(info.value) == (f"out: {str(out)!r} already exists; resume it (--resume) or start "
                               "again (--overwrite)")
    with ResultWriter(out, overwrite=True) as w:
        assert len(w.existing) == 0
    assert len(load_results(out)) == 0
    bad = tmp_path / "bad.csv"
    bad.write_text("scene,run,colour\nx,1,red\n")
    with pytest.raises(SweepError, match=r"is not a pfik sweep results file of this version \(missing "):
        ResultWriter(bad, resume=True)
    with pytest.raises(SweepError, match=r"^out: expected a \.csv, \.parquet or \.pq file, got "):
        ResultWriter(tmp_path / "rows.xlsx")
    with pytest.raises(SweepError, match=r"^out: folder .* does not exist$"):
        ResultWriter(tmp_path / "missing" / "rows.csv")


def test_half_written_row_is_dropped_and_resume_appends(tmp_path):
    out = tmp_path / "rows.csv"
    with ResultWriter(out) as w:
        w.write(_row(0))
        w.write(_row(1))
    text = out.read_text()
    out.write_text(text + text.splitlines()[-1][:25])  # a kill in mid-write
    assert load_results(out)["run"].tolist() == [0, 1]
    with ResultWriter(out, resume=True) as w:
        assert w.existing["run"].tolist() == [0, 1]
        w.write(_row(2))
    assert load_results(out)["run"].tolist() == [0, 1, 2]
    assert out.read_text().count("\n") == 4


def test_interrupted_parquet_keeps_its_journal(tmp_path):
    out = tmp_path / "rows.parquet"
    with ResultWriter(out) as w:
        w.write(_row(0))
    w = ResultWriter(out, resume=True)
    w.write(_row(1))
    # The process dies here: no close(), rows 1 only in the journal.
    journal = tmp_path / "rows.parquet.partial.csv"
    assert journal.exists()
    assert load_results(out)["run"].tolist() == [0, 1]
    w2 = ResultWriter(out, resume=True)
    assert w2.existing["run"].tolist() == [0, 1]
    w2.write(_row(2))
    w2.close()
    assert not journal.exists()
    assert load_results(out)["run"].tolist() == [0, 1, 2]
    w._fh.close()


# -- measures -------------------------------------------------------------------------
def test_deviation_known_values():
    chain = pfik.Chain([1.0])
    # End-effector at (1, 0) and (0, 1); the path is the horizontal line y = 0.5.
    mean, largest = deviation(chain, [[0.0], [math.pi / 2]], [[-2.0, 0.5], [2.0, 0.5]])
    assert mean == pytest.approx(0.5) and largest == pytest.approx(0.5)
    # Path through the first end-effector position: distances 0 and sqrt(2)/2... to the segment end.
    mean, largest = deviation(chain, [[0.0], [math.pi / 2]], [[1.0, 0.0], [2.0, 0.0]])
    assert largest == pytest.approx(math.sqrt(2.0)) and mean == pytest.approx(math.sqrt(2.0) / 2)


def test_recheck_finds_collisions():
    scene = pfik.load_scene(REACHABLE)
    checker = IndependentChecker(scene)
    rng = np.random.default_rng(0)
    q = rng.uniform(-np.pi, np.pi, size=(400, scene.chain.n_links))
    free = checker.free(q)
    assert free.any() and (~free).any()
    bad = q[~free][:3]
    good = q[free][:1]
    assert recheck(scene, bad) >= 3
    assert recheck(scene, good) == 0
    # A motion between two free poses through an obstacle counts too.
    a, b = q[free][0], None
    for cand in q[free][1:]:
        if checker.check_path([a, cand]):
            b = cand
            break
    assert b is not None
    assert recheck(scene, [a, b]) == 1


def test_summarize_known_values():
    df = pd.DataFrame({
        "scene": ["s"] * 6 + ["t"] * 2,
        "particles": [5, 5, 5, 5, 10, 10, 5, 5],
        "sigma": [0.03, 0.03, 0.03, 0.03, 0.03, 0.01, 0.03, 0.03],
        "time_total": [1.0, 2.0, 3.0, 4.0, 10.0, 99.0, 7.0, 9.0],
    })
    table = summarize(df, "particles", baseline={"particles": 25, "sigma": 0.03})
    assert table.to_dict("list") == {
        "scene": ["s", "s", "t"], "particles": [5, 10, 5], "median": [2.5, 10.0, 8.0],
        "q25": [1.75, 10.0, 7.5], "q75": [3.25, 10.0, 8.5], "mean": [2.5, 10.0, 8.0],
        "n": [4, 1, 2]}
    pooled = summarize(df, "particles", scenes=["s"])
    assert pooled["median"].tolist() == [2.5, 54.5]
    with pytest.raises(SweepError, match=r"^speed: not a column of the results$"):
        summarize(df, "particles", "speed")


# -- runs and backends -------------------------------------------------------------------
@pytest.fixture(scope="module")
def local_rows():
    """A small sweep on 2 local processes: a reachable and an unreachable example."""
    sweep = Sweep.grid([REACHABLE, UNREACHABLE], LIGHT, runs=2, seed=5)
    return sweep, sweep.run(n_jobs=2, progress=False)


def test_run_one_is_determined_by_its_seed():
    scene = pfik.load_scene(REACHABLE)
    a = run_one(scene, {"particles": 10}, seed=11)
    b = run_one(scene, {"particles": 10}, seed=11, cache_key="k")
    c = run_one(scene, {"particles": 10}, seed=12)
    for row in (a, b, c):
        assert set(row) == set(COLUMNS) - {"run"}
        assert row["collisions"] == 0
    assert {k: v for k, v in a.items() if k not in TIME_COLUMNS} == \
        {k: v for k, v in b.items() if k not in TIME_COLUMNS}
    assert a["path_length"] != c["path_length"]  # another seed, another motion
    assert a["reached"] and a["reason"] == "reached" and a["final_distance"] <= BASELINE["epsilon"]
    assert 0 <= a["deviation_mean"] <= a["deviation_max"]
    assert a["n_poses"] >= 2 and a["n_targets"] >= 1 and a["trajectories_tried"] >= 1
    assert a["time_total"] >= a["time_ik"] > 0 and a["wall_time"] >= a["time_total"]


def test_rows_replay_from_their_recorded_seeds(local_rows):
    """Each row is the plan of its seed; the plan passes the independent (shapely, dense) checker."""
    sweep, df = local_rows
    scenes = dict(zip(sweep.labels, sweep.scenes))
    for row in df.to_dict("records"):
        scene = scenes[row["scene"]]
        result = replay(row, scene)
        assert result.reached == row["reached"] and result.reason == row["reason"]
        assert result.n_poses == row["n_poses"]
        assert result.final_distance == row["final_distance"]
        assert IndependentChecker(scene).check_path(result.configurations) == []
        assert row["collisions"] == 0
    assert df.loc[df["scene"] == REACHABLE, "reached"].all()
    assert (df.loc[df["scene"] == UNREACHABLE, "reason"] == "beyond_reach").all()
    assert df["deviation_mean"].isna().tolist() == (df["scene"] == UNREACHABLE).tolist()


def test_local_processes_and_dask_cluster_give_the_same_rows(local_rows):
    from dask.distributed import Client, LocalCluster

    sweep, local = local_rows
    serial = sweep.run(n_jobs=1, progress=False)
    same_rows(local, serial)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, host="127.0.0.1",
                      protocol="tcp", dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        by_address = sweep.run(scheduler=cluster.scheduler_address, progress=False)
        with Client(cluster) as client:
            by_client = sweep.run(client=client, progress=False)
    same_rows(local, by_address)
    same_rows(local, by_client)
    assert (local["collisions"] == 0).all()
    # The times are measured, not copied: they differ from one backend to another.
    assert not np.array_equal(local["wall_time"], serial["wall_time"])


def test_schedule_starts_every_run_once_with_the_settings_taking_turns():
    sweep = Sweep.grid([REACHABLE, UNREACHABLE], {"particles": [5, 10, 15]}, runs=4)
    started = list(sweep.schedule())
    assert sorted(r.key for r in started) == sorted(r.key for r in sweep.runs())
    assert len({r.key for r in started}) == len(sweep) == 24
    first = started[:3]  # run 0 of each setting before run 1 of any
    assert [(r.scene, r.run, r.params["particles"]) for r in first] == [
        (REACHABLE, 0, 5), (REACHABLE, 0, 10), (REACHABLE, 0, 15)]
    assert started[3].run == 1


@given(st.integers(0, 3000), st.integers(0, 64), st.integers(1, 16))
def test_batch_sizes_share_out_every_run_and_shrink_to_one(runs, workers, largest):
    sizes = batch_sizes(runs, workers, largest)
    assert sum(sizes) == runs
    assert all(1 <= s <= largest for s in sizes)
    assert sizes == sorted(sizes, reverse=True)
    if runs:
        assert sizes[-1] == 1
        # Half an even share at most, so no task outlasts what the others still have.
        left = runs
        for s in sizes:
            assert s == 1 or s <= left / (2 * max(1, workers))
            left -= s


def test_dask_gets_the_runs_in_shrinking_batches():
    from dask.distributed import get_task_stream

    sweep = Sweep(UNREACHABLE, [{"particles": p} for p in (5, 10, 15, 20, 25)], runs=8)
    with local_cluster(2, processes=False) as client, get_task_stream(client) as stream:
        rows = sweep.run(client=client, progress=False)
    assert len(rows) == 40
    assert len(stream.data) == len(batch_sizes(40, 2)) == 14
    same_rows(rows, sweep.run(progress=False))


def _worker_settings() -> list:
    import dask
    import distributed  # noqa: F401  (loads Dask's defaults for the distributed keys)

    return [dask.config.get(key) for key in WORKER_CONFIG]


def test_local_cluster_starts_workers_with_worker_config(local_rows):
    import dask
    import distributed  # noqa: F401

    sweep, local = local_rows
    tick = dask.config.get("distributed.admin.tick.interval")
    with local_cluster(2) as client:  # worker processes, as on a real cluster
        assert len(client.scheduler_info()["workers"]) == 2
        settings = client.run(_worker_settings)
        rows = sweep.run(client=client, progress=False)
    assert list(settings.values()) == [list(WORKER_CONFIG.values())] * 2
    same_rows(local, rows)
    # The settings were for the cluster's workers, not for the caller.
    assert dask.config.get("distributed.admin.tick.interval") == tick


def test_local_cluster_with_dask_defaults():
    import dask
    import distributed  # noqa: F401

    defaults = [dask.config.get(key) for key in WORKER_CONFIG]
    assert defaults != list(WORKER_CONFIG.values())
    # A numpy integer is as good as an int for a size.
    with local_cluster(np.int64(1), config={}, processes=False) as client:
        assert list(client.run(_worker_settings).values()) == [defaults]


def test_worker_environment_is_read_back_by_dask_as_worker_config():
    import dask.config

    parsed = dask.config.collect_env(WORKER_ENVIRONMENT)
    assert [dask.config.get(key, config=parsed) for key in WORKER_CONFIG] == list(WORKER_CONFIG.values())
    assert WORKER_ENVIRONMENT["DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL"] == "200ms"


@pytest.mark.parametrize(("options", "message"), [
    ({"n_workers": 0}, "n_workers: expected an integer >= 1, got 0"),
    ({"n_workers": True}, "n_workers: expected an integer >= 1, got True"),
    ({"n_workers": 2, "threads_per_worker": 1.5}, "threads_per_worker: expected an integer >= 1, got 1.5"),
])
def test_local_cluster_rejects_bad_sizes(options, message):
    with pytest.raises(SweepError, match=f"^{re.escape(message)}$"), local_cluster(**options):
        pass


def test_unreachable_scheduler_is_reported(monkeypatch):
    import pfik.experiments.sweep as sweep_module

    monkeypatch.setattr(sweep_module, "CONNECT_TIMEOUT", 0.5)
    with pytest.raises(SweepError, match=r"^scheduler: could not connect to 'tcp://127\.0\.0\.1:9' \("):
        Sweep(UNREACHABLE, [{}], runs=1).run(scheduler="tcp://127.0.0.1:9", progress=False)
    with pytest.raises(SweepError, match=r"^scheduler: give a scheduler address or a client, not both$"):
        Sweep(UNREACHABLE, [{}], runs=1).run(scheduler="tcp://127.0.0.1:9", client=object())


def test_progress_bar_counts_the_runs(capsys):
    Sweep.grid(UNREACHABLE, {"particles": [5, 10]}, runs=3).run(progress=True)
    err = capsys.readouterr().err
    assert "sweep: 100%" in err and "6/6" in err and "collisions=0" in err


def test_resume_skips_finished_runs_and_checks_seeds(tmp_path):
    out = tmp_path / "part.csv"
    small = Sweep.grid(UNREACHABLE, {"particles": [5, 10]}, runs=2, seed=3)
    first = small.run(out, progress=False)
    assert len(first) == 4
    bigger = Sweep.grid(UNREACHABLE, {"particles": [5, 10, 15]}, runs=3, seed=3)
    both = bigger.run(out, resume=True, progress=False)
    assert len(both) == 9 and len(set(map(tuple, both[["particles", "run"]].values))) == 9
    # The first four rows were kept as they were (times included), not run again.
    kept = both.merge(first, on=["particles", "run"], suffixes=("", "_first"))
    assert len(kept) == 4 and (kept["wall_time"] == kept["wall_time_first"]).all()
    with pytest.raises(SweepError) as info:
        Sweep.grid(UNREACHABLE, {"particles": [5]}, runs=2, seed=4).run(out, resume=True, progress=False)
    assert str(info.value).startswith("resume: the file's run 0 of 'far_goal' has seed ")
    assert str(info.value).endswith("was the file written with another seed?")


# -- the command --------------------------------------------------------------------------
def _pfik(*args: str) -> list[str]:
    return [sys.executable, "-m", "pfik.cli", *args]


def test_killed_sweep_resumes_with_every_run_exactly_once(tmp_path):
    out = tmp_path / "killed.csv"
    args = ["sweep", REACHABLE, "--param", "particles=10,25", "--runs", "15", "--jobs", "2",
            "--seed", "2", "--out", str(out), "--no-progress"]
    proc = subprocess.Popen(_pfik(*args), cwd=tmp_path, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if out.exists() and out.read_text().count("\n") >= 1 + 2:
                break
            time.sleep(0.02)
    finally:
        # Kill the command and its worker processes (its own process group) at once.
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL, proc.stderr.read().decode()
    before = load_results(out)
    assert 2 <= len(before) < 30  # killed part-way: some runs on disk, not all

    assert cli_main([*args, "--resume"]) == 0
    after = load_results(out)
    sweep = Sweep.grid(REACHABLE, {"particles": [10, 25]}, runs=15, seed=2)
    keys = [tuple(k) for k in after[["particles", "run"]].values]
    assert len(after) == 30 and sorted(keys) == sorted({(s["particles"], k) for s in sweep.settings
                                                        for k in range(15)})
    assert after.merge(before, how="inner").shape[0] == len(before)  # kept row for row
    assert (after["collisions"] == 0).all()
    assert set(after["seed"]) == set(seeds_for(2, 15))


def test_cli_sweep_writes_results_and_figure(tmp_path, capsys):
    out, fig = tmp_path / "study.parquet", tmp_path / "fig3.png"
    code = cli_main(["sweep", UNREACHABLE, "inner_hole", "--param", "particles=5:10:5",
                     "--param", "sigma=0.01,0.035", "--runs", "2", "--out", str(out),
                     "--plot", str(fig), "--no-progress"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    df = load_results(out)
    assert len(df) == 2 * 4 * 2 and (df["collisions"] == 0).all()
    assert fig.stat().st_size > 10_000
    assert captured.out.splitlines()[0].startswith(
        f"16 runs (2 scenes x 4 settings x 2 runs) in {out}; reached 0/16; "
        "collisions found by re-checking: 0; ")
    # The same command again without --resume: refused, nothing lost.
    code = cli_main(["sweep", UNREACHABLE, "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert code == 2 and err == (f"pfik sweep: --out {str(out)!r} already exists; continue it with "
                                 "--resume or replace it with --overwrite\n")
    assert len(load_results(out)) == 16


@pytest.mark.parametrize(("args", "message"), [
    (["--param", "particles=5:30:0"], "--param particles=5:30:0: expected a step != 0, got '0'"),
    (["--param", "sigma=0.01,abc"], "--param sigma=0.01,abc: expected a finite number, got 'abc'"),
    (["--param", "speed=1"], "--param speed=1: unknown planner parameter; expected one of "
     + ", ".join(PARAMETERS)),
    (["--param", "particles=5", "--param", "particles=6"], "--param particles=6: particles is given twice"),
    (["--set", "sigma=0.01,0.02"], "--set sigma=0.01,0.02: expected one value, got 2"),
    (["--runs", "0"], "argument --runs: expected an integer >= 1, got '0'"),
    (["--jobs", "0"], "--jobs: expected a number of processes >= 1 (or -1 for every core), got 0"),
    (["--out", "r.txt"], "--out expected a .csv, .parquet or .pq file, got 'r.txt'"),
    (["--out", "nowhere/r.csv"], "--out: folder 'nowhere' does not exist"),
    (["--resume", "--overwrite"], "--resume and --overwrite exclude each other"),
])
def test_cli_bad_input_is_one_line_exit_2(tmp_path, monkeypatch, capsys, args, message):
    monkeypatch.chdir(tmp_path)
    assert cli_main(["sweep", UNREACHABLE, *args]) == 2
    err = capsys.readouterr().err
    assert err == f"pfik sweep: {message}\n"


def test_cli_bad_param_in_a_subprocess_has_no_traceback(tmp_path):
    proc = subprocess.run(_pfik("sweep", UNREACHABLE, "--param", "particles=5:30:0"), cwd=tmp_path,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr == "pfik sweep: --param particles=5:30:0: expected a step != 0, got '0'\n"
    assert not list(tmp_path.iterdir())


# -- figure 3 --------------------------------------------------------------------------------
def test_figure3_panels_follow_the_paper():
    from pfik.viz.experiments import figure3

    sweep = Sweep.figure3([UNREACHABLE], runs=2, ranges={p: v[::5] for p, v in PAPER_RANGES.items()})
    df = sweep.run(progress=False)
    fig = figure3(df, baseline=sweep.baseline)
    axes = np.array(fig.axes).reshape(3, 4)
    assert [ax.get_title(loc="left") for ax in axes[0]] == [
        "(a) iterations per stage", "(b) particles", "(c) tolerance", "(d) sigma"]
    assert [ax.get_xlabel() for ax in axes[-1]] == [
        "iterations per stage", "particles", "tolerance [scene units]", "sigma [rad]"]
    assert [ax.get_ylabel() for ax in axes[:, 0]] == [
        "run time [s]", "mean deviation from\noptimal path [scene units]", "reached [%]"]
    assert axes[0, 2].get_xscale() == "log" and axes[0, 1].get_xscale() == "linear"
    # Each panel's line: one point per value of its parameter, at the median run time.
    line = axes[0, 1].get_lines()[0]
    table = summarize(df, "particles", baseline=sweep.baseline)
    assert line.get_xdata().tolist() == [5, 25, 30]  # the baseline (25) is on every panel
    assert line.get_ydata().tolist() == table["median"].tolist()
    with pytest.raises(SweepError, match=r"^parameters: no planner parameter varies in these results"):
        figure3(df[df["particles"] == 25].assign(iterations=5, tolerance=1e-3, sigma=0.03))


def test_corrupted_value_is_reported_with_its_column(tmp_path):
    out = tmp_path / "rows.csv"
    with ResultWriter(out) as w:
        w.write(_row(0))
    lines = out.read_text().splitlines()
    cells = lines[1].split(",")
    header = lines[0].split(",")
    cells[header.index("n_poses") + 1] = "seven"  # +1: the scene name holds a quoted comma
    out.write_text("\n".join([lines[0], ",".join(cells)]) + "\n")
    with pytest.raises(SweepError) as info:
        load_results(out)
    assert str(info.value) == f"out: {out}: column n_poses holds 'seven', expected int values"


def test_cli_exit_1_when_the_recheck_finds_a_collision(tmp_path, monkeypatch, capsys):
    """The command does not hide a collision: a (simulated) failed re-check gives exit 1."""
    import pfik.experiments.run as run_module

    monkeypatch.setattr(run_module, "recheck", lambda scene, q, checker=None: 2)
    out = tmp_path / "bad.csv"
    code = cli_main(["sweep", UNREACHABLE, "--runs", "2", "--out", str(out), "--no-progress"])
    captured = capsys.readouterr()
    assert code == 1
    assert captured.err.splitlines()[-1] == (
        "pfik sweep: 4 collisions found by re-checking the returned motions")
    assert load_results(out)["collisions"].tolist() == [2, 2]


def test_optional_parameters_round_trip_as_none(tmp_path):
    """``spacing=None`` (the planner's own choice) survives the file and resume."""
    assert "spacing" in OPTIONAL and BASELINE["spacing"] is None
    assert parse_param("spacing=none,0.05") == ("spacing", [None, 0.05])
    for suffix in (".csv", ".parquet"):
        out = tmp_path / f"opt{suffix}"
        sweep = Sweep.grid(UNREACHABLE, {"spacing": [None, 0.05]}, runs=2)
        first = sweep.run(out, progress=False)
        assert first["spacing"].isna().tolist() == [True, True, False, False]
        again = sweep.run(out, resume=True, progress=False)  # nothing left to run
        assert again["wall_time"].tolist() == first["wall_time"].tolist()
        assert [row_parameters(r)["spacing"] for _, r in again.iterrows()] == [None, None, 0.05, 0.05]
        # Keys read column by column (resume, order) agree with the rows' own parameters.
        assert keys_of(again) == [
            (r["scene"], r["run"], *row_parameters(r).values()) for _, r in again.iterrows()]
        assert keys_of(again) == [r.key for r in sweep.runs()]


def test_cli_paper_design_with_a_baseline_override(tmp_path, capsys):
    out = tmp_path / "paper.csv"
    code = cli_main(["sweep", UNREACHABLE, "--paper", "--param", "iterations=5,50", "--set",
                     "particles=10", "--runs", "1", "--out", str(out), "--no-progress"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    # iterations {5, 50}, particles 5..30 (10 is the baseline), the paper's tolerance and sigma.
    assert captured.out.startswith(f"17 runs (1 scene x 17 settings x 1 run) in {out}; ")  # 2+5+5+5
    df = load_results(out)
    assert sorted(set(df["iterations"])) == [5, 50]
    assert sorted(set(df["particles"])) == PAPER_RANGES["particles"]
    off_baseline = (df[["iterations", "tolerance", "sigma"]] != [5, 1e-3, 0.03]).sum(axis=1) \
        + (df["particles"] != 10)
    assert off_baseline.max() == 1 and (off_baseline == 0).sum() == 1


def test_results_written_before_method_and_the_newer_timings_load_with_them(tmp_path):
    from pfik.experiments.store import COLUMNS, LATER_COLUMNS, ResultWriter

    new = tmp_path / "new.csv"
    Sweep.grid([UNREACHABLE], {"particles": [5]}, runs=2).run(new, progress=False)
    old = pd.read_csv(new, dtype=str, keep_default_na=False).drop(columns=list(LATER_COLUMNS))
    path = tmp_path / "old.csv"
    old.to_csv(path, index=False)
    back = load_results(path)
    assert list(back.columns) == list(COLUMNS)
    assert (back["method"] == "pfik").all() and back["time_checker"].isna().all()
    assert (back["open_factor"] == 1.0).all()  # the even partition, the only one then
    assert back["time_total"].tolist() == load_results(new)["time_total"].tolist()
    with pytest.raises(SweepError, match=r"was written by an older pfik"):
        ResultWriter(path, resume=True)
