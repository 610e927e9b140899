"""A job's points over worker processes (undulate.pipeline.parallel_points): the same stored results
as one process, each point simulated once, and a failing worker reported."""

from __future__ import annotations

import os

import pytest
import xarray as xr

import fake_solver  # noqa: F401  (importing it registers the simulator FAKE)
from undulate.pipeline import jobs
from undulate.pipeline.parallel_points import merge_point_runs, run_points_in_processes
from undulate.pipeline.products import run_dependent_sweep
from undulate.pipeline.sweeps import expand_sweep

from .test_dependent_sweeps import FAKE, RESIM, _config, _points


def test_a_dependent_sweep_in_two_processes_stores_what_one_process_stores(tmp_path, monkeypatch):
    source = tmp_path / "points.nc"
    _points(7).to_netcdf(source)
    out = {}
    for workers in (1, 2):
        results = tmp_path / f"w{workers}"
        log = tmp_path / f"calls{workers}.log"
        monkeypatch.setenv("FAKE_SOLVER_LOG", str(log))
        ds = run_dependent_sweep(RESIM, source, results, results / "R.nc", _config(), simulator=FAKE, workers=workers)
        assert (ds.attrs["n_simulated"], ds.attrs["n_reused"]) == (7, 0)
        assert len(log.read_text().splitlines()) == 7  # every point once, whichever process
        out[workers] = ds
    volatile = ("wall_time_s", "cpu_time_s")
    one, two = (out[w].drop_vars([v for v in volatile if v in out[w]]) for w in (1, 2))
    xr.testing.assert_identical(one.drop_attrs(deep=False), two.drop_attrs(deep=False))  # attrs: provenance and times
    assert list(two["label"].values) == [f"p{i}" for i in range(7)]


def test_the_points_are_shared_out_between_the_processes(tmp_path, monkeypatch):
    sweep = expand_sweep(_config(), "S8")
    points = list(sweep.points)
    seen = []

    def run(part):
        seen.append(os.getpid())  # in the worker: the parent's list is not touched
        summary = jobs.run_points(part, tmp_path, sweep.fields, simulator=FAKE)
        summary["pid"] = os.getpid()
        return summary

    parts = []

    def record(part):
        result = run(part)
        parts.append(result)
        return result

    merged = run_points_in_processes(record, points, 2)
    assert seen == [] and parts == []  # both parts ran in other processes
    assert list(merged["points"]) == [p.point_id for p in points]  # the order of the points
    assert sorted(merged["simulated"]) == sorted(p.point_id for p in points)
    again = jobs.run_points(points, tmp_path, sweep.fields, simulator=FAKE, workers=2)
    assert again["simulated"] == [] and sorted(again["cached"]) == sorted(p.point_id for p in points)


def test_a_worker_that_fails_is_named(tmp_path):
    def run(part):
        if "boom" in part:
            raise ValueError("a point that cannot be simulated")
        return {"points": {}, "records": {}, "simulated": [], "cached": [], "quarantined": {}, "sim_time_s": 0.0}

    with pytest.raises(RuntimeError, match=r"(?s)worker 1 of 2.*ValueError: a point that cannot be simulated"):
        run_points_in_processes(run, ["fine", "boom", "fine", "fine"], 2)


def test_a_worker_that_dies_is_named():
    def run(part):
        os._exit(3)

    with pytest.raises(RuntimeError, match="worker 0 ended without a result"):
        run_points_in_processes(run, ["a", "b"], 2)


def test_merged_summaries_follow_the_points_and_add_the_times():
    class P:
        def __init__(self, pid):
            self.point_id = pid

    a = {
        "points": {"x": "ok"},
        "records": {"x": 1},
        "simulated": ["x"],
        "cached": [],
        "quarantined": {},
        "sim_time_s": 1.5,
        "kinematics": {},
    }
    b = {
        "points": {"w": "ok", "y": "failed"},
        "records": {"w": 2, "y": 3},
        "simulated": ["y"],
        "cached": ["w"],
        "quarantined": {"y": "bad"},
        "sim_time_s": 2.0,
        "kinematics": {"w": {}},
    }
    merged = merge_point_runs([P("y"), P("x"), P("w")], [a, b])
    assert list(merged["points"]) == ["y", "x", "w"] and merged["records"] == {"y": 3, "x": 1, "w": 2}
    assert merged["sim_time_s"] == 3.5 and merged["quarantined"] == {"y": "bad"}
    assert merged["simulated"] == ["x", "y"] and merged["cached"] == ["w"] and merged["kinematics"] == {"w": {}}
