"""Chunked, cached simulation jobs (undulate.pipeline.jobs) with a fake simulate_batch."""

import json

import numpy as np
import pytest
import xarray as xr

import fake_solver
from undulate.pipeline import jobs
from undulate.pipeline.sweeps import expand_sweep

NUMERICS = {"N": 20, "dt": 0.01, "k": 2, "iterate": False, "T": 2.0, "dt_report": 0.02}


def cfg(fields="none", values=(1.0, 2.0, 3.0), A0=(6.0,)):
    return {"numerics": dict(NUMERICS), "chunk_size": 2, "sweeps": {"s": {
        "fields": fields,
        "axes": [{"name": "a", "values": list(values)}, {"name": "A0", "values": list(A0)}]}}}


class Counter:
    def __init__(self):
        self.calls = []

    def __call__(self, params):
        self.calls.extend(params)
        return fake_solver.simulate_batch(params)


def run_all(sweep, tmp_path, sim, **kw):
    return [jobs.run_chunk(sweep, c, tmp_path, simulate_batch=sim, **kw) for c in sweep.chunk_names]


def test_one_file_per_point_and_manifest(tmp_path):
    sweep = expand_sweep(cfg(), "s")
    sim = Counter()
    manifests = run_all(sweep, tmp_path, sim)
    assert len(sim.calls) == 3
    for pid in sweep.point_ids:
        with xr.open_dataset(jobs.point_path(tmp_path, pid)) as ds:
            assert ds.attrs["status"] == "ok" and ds.attrs["point_id"] == pid
            assert set(ds.dims) == set()  # scalars only: no fields requested
            assert float(ds["U"]) > 0 and ds.attrs["numerics_version"]
            assert ds.attrs["a"] in (1.0, 2.0, 3.0)
    assert sum(m["n_points"] for m in manifests) == 3
    marker = jobs.chunk_marker_path(tmp_path, "s", sweep.chunk_names[0])
    assert json.loads(marker.read_text())["counts"]["ok"] >= 1


def test_cached_points_are_not_recomputed(tmp_path):
    sweep = expand_sweep(cfg(), "s")
    run_all(sweep, tmp_path, Counter())
    before = {pid: jobs.point_path(tmp_path, pid).stat().st_mtime_ns for pid in sweep.point_ids}
    sim = Counter()
    manifests = run_all(sweep, tmp_path, sim)
    assert sim.calls == []
    assert all(not m["simulated"] for m in manifests)
    assert before == {pid: jobs.point_path(tmp_path, pid).stat().st_mtime_ns for pid in sweep.point_ids}


def test_extending_grid_simulates_only_new_points(tmp_path):
    run_all(expand_sweep(cfg(values=(1.0, 2.0, 3.0)), "s"), tmp_path, Counter())
    sim = Counter()
    run_all(expand_sweep(cfg(values=(1.0, 2.0, 3.0, 4.0)), "s"), tmp_path, sim)
    assert [p.a for p in sim.calls] == [4.0]


def test_failures_are_recorded_and_cached(tmp_path, capsys):
    sweep = expand_sweep(cfg(A0=(6.0, 0.0)), "s")
    log = tmp_path / "chunk.log"
    manifests = [jobs.run_chunk(sweep, c, tmp_path, simulate_batch=Counter(), log_file=log) for c in sweep.chunk_names]
    assert sum(m["n_failed"] for m in manifests) == 3
    failed = [p for p in sweep.points if p.params.A0 == 0]
    with xr.open_dataset(jobs.point_path(tmp_path, failed[0].point_id)) as ds:
        assert ds.attrs["status"] == "diverged" and "fake divergence" in ds.attrs["message"]
        assert ds["U"].isnull() and float(ds["t_reached"]) == 1.0
    out = capsys.readouterr().out
    assert out.count("sweep s chunk") == len(sweep.chunk_names) and "(diverged " in out
    text = log.read_text()
    assert "diverged" in text and "failed point" in text
    # failures are cached like results ...
    sim = Counter()
    run_all(sweep, tmp_path, sim)
    assert sim.calls == []
    # ... unless retry_failed is asked for
    run_all(sweep, tmp_path, sim, retry_failed=True)
    assert sorted(p.a for p in sim.calls) == [1.0, 2.0, 3.0] and all(p.A0 == 0 for p in sim.calls)


def test_exception_in_solver_becomes_failed_point(tmp_path):
    def boom(params):
        if any(p.a == 2.0 for p in params):
            raise RuntimeError("solver bug")
        return fake_solver.simulate_batch(params)

    sweep = expand_sweep(cfg(), "s")
    out = jobs.run_points(sweep.points, tmp_path, sweep.fields, simulate_batch=boom, batch_size=3)
    assert sorted(out["points"].values()) == ["failed", "ok", "ok"]  # culprit isolated
    bad = [p for p in sweep.points if p.params.a == 2.0][0]
    with xr.open_dataset(jobs.point_path(tmp_path, bad.point_id)) as ds:
        assert "RuntimeError: solver bug" in ds.attrs["message"]


def test_fields_selection_and_last_period(tmp_path):
    sweep = expand_sweep(cfg(fields=["kappa", "r2"], values=(1.0,)), "s")
    run_all(sweep, tmp_path, Counter())
    with xr.open_dataset(jobs.point_path(tmp_path, sweep.point_ids[0])) as ds:
        assert set(v for v in ds.data_vars if ds[v].dims) == {"kappa", "r2"}
        assert float(ds.t.min()) == pytest.approx(1.0) and float(ds.t.max()) == pytest.approx(2.0)
    # asking for more fields later recomputes the point (the cached file lacks them)
    more = expand_sweep(cfg(fields=["kappa", "r2", "r3"], values=(1.0,)), "s")
    sim = Counter()
    run_all(more, tmp_path, sim)
    assert len(sim.calls) == 1
    sim2 = Counter()
    run_all(sweep, tmp_path, sim2)  # the superset satisfies the smaller request
    assert sim2.calls == []


def test_all_fields_and_s_report(tmp_path):
    c = cfg(fields="all", values=(1.0,))
    c["sweeps"]["s"]["s_report"] = 11
    sweep = expand_sweep(c, "s")
    run_all(sweep, tmp_path, Counter())
    with xr.open_dataset(jobs.point_path(tmp_path, sweep.point_ids[0])) as ds:
        assert ds.sizes["s"] == 11 and ds.sizes["t"] == 101 and "R2" in ds


def test_simulator_is_a_config_choice():
    assert jobs.load_simulate_batch("fake_solver:simulate_batch") is fake_solver.simulate_batch
    from undulate.model.solver import simulate_batch

    assert jobs.load_simulate_batch() is simulate_batch


def test_field_precision_is_a_storage_choice_that_caching_respects():
    from undulate.pipeline.sweeps import FieldSpec

    f32 = FieldSpec(variables=("kappa",), dtype="float32")
    f64 = FieldSpec(variables=("kappa",), dtype="float64")
    assert f64.covers(f32) and f64.covers(f64) and f32.covers(f32)
    assert not f32.covers(f64)  # a float32 file cannot serve a sweep that asks for every bit
    ds = xr.Dataset({"kappa": (("t", "s"), np.zeros((3, 4))), "W_dot": ("t", np.zeros(3)), "U": ((), 0.1)})
    assert jobs.point_encoding(ds, "float64") == {"kappa": {"dtype": "float64", **jobs.FIELD_COMPRESSION}}
    assert jobs.point_encoding(ds)["kappa"]["dtype"] == "float32"  # time series and scalars keep float64
