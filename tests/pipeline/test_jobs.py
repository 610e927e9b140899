"""Chunked, cached simulation jobs (undulate.pipeline.jobs) with a fake simulate_batch."""

import json

import numpy as np
import pytest

import fake_solver
from undulate.pipeline import jobs, store
from undulate.pipeline.chunking import chunk_marker_path
from undulate.pipeline.sweeps import expand_sweep

NUMERICS = {"N": 20, "dt": 0.01, "k": 2, "iterate": False, "T": 2.0, "dt_report": 0.02}


def cfg(fields="none", values=(1.0, 2.0, 3.0), A0=(6.0,)):
    return {
        "numerics": dict(NUMERICS),
        "chunk_size": 2,
        "sweeps": {
            "s": {"fields": fields, "axes": [{"name": "a", "values": list(values)}, {"name": "A0", "values": list(A0)}]}
        },
    }


class Counter:
    def __init__(self):
        self.calls = []

    def __call__(self, params):
        self.calls.extend(params)
        return fake_solver.simulate_batch(params)


def run_all(sweep, tmp_path, sim, **kw):
    return [jobs.run_chunk(sweep, c, tmp_path, simulate_batch=sim, **kw) for c in sweep.chunk_names]


def point_ds(results, pid):
    """The stored point as its single-point Dataset (fields, scalars, attrs)."""
    return dict(store.load_points(results, [pid]))[pid]


def links(results, ids):
    """Which batch holds each point: a point written again gets a new batch."""
    return {pid: store.linked_batch(results, pid) for pid in ids}


def test_one_batch_per_simulate_call_an_index_entry_per_point_and_manifest(tmp_path):
    sweep = expand_sweep(cfg(), "s")
    sim = Counter()
    manifests = run_all(sweep, tmp_path, sim)
    assert len(sim.calls) == 3
    calls = len(sweep.chunk_names)  # batch_size 64 > chunk size: one simulate call per chunk
    assert len(list(store.batches_dir(tmp_path).glob("*.json"))) == calls
    assert not list(store.batches_dir(tmp_path).glob("*.nc"))  # no fields asked for: no fields file
    for pid in sweep.point_ids:
        ds = point_ds(tmp_path, pid)
        assert ds.attrs["status"] == "ok" and ds.attrs["point_id"] == pid
        assert set(ds.dims) == set()  # scalars only: no fields requested
        assert float(ds["U"]) > 0 and ds.attrs["numerics_version"]
        assert ds.attrs["a"] in (1.0, 2.0, 3.0)
    assert sum(m["n_points"] for m in manifests) == 3
    marker = chunk_marker_path(tmp_path, "s", sweep.chunk_names[0])
    assert json.loads(marker.read_text())["counts"]["ok"] >= 1


def test_cached_points_are_not_recomputed(tmp_path):
    sweep = expand_sweep(cfg(), "s")
    run_all(sweep, tmp_path, Counter())
    before = links(tmp_path, sweep.point_ids)
    sim = Counter()
    manifests = run_all(sweep, tmp_path, sim)
    assert sim.calls == []
    assert all(not m["simulated"] for m in manifests)
    assert before == links(tmp_path, sweep.point_ids)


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
    ds = point_ds(tmp_path, failed[0].point_id)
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
    assert "RuntimeError: solver bug" in point_ds(tmp_path, bad.point_id).attrs["message"]


def test_fields_selection_and_last_period(tmp_path):
    sweep = expand_sweep(cfg(fields=["kappa", "r2"], values=(1.0,)), "s")
    run_all(sweep, tmp_path, Counter())
    ds = point_ds(tmp_path, sweep.point_ids[0])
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
    ds = point_ds(tmp_path, sweep.point_ids[0])
    assert ds.sizes["s"] == 11 and ds.sizes["t"] == 101 and "R2" in ds


def test_simulator_is_a_registered_name():
    assert jobs.load_simulate_batch("fake_solver:simulate_batch") is fake_solver.simulate_batch
    from undulate.model.solver import simulate_batch

    assert jobs.load_simulate_batch() is simulate_batch


def test_a_config_naming_an_arbitrary_module_is_refused_and_nothing_is_imported(tmp_path, monkeypatch):
    import sys

    marker = tmp_path / "imported"
    (tmp_path / "mischief.py").write_text(f"open({str(marker)!r}, 'w').write('ran')\ndef run(p):\n    return []\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    for name in ("mischief:run", "os:system", "undulate.model.solver:simulate"):
        with pytest.raises(jobs.UnknownSimulator, match="not a registered simulator"):
            jobs.load_simulate_batch(name)
    sweep = expand_sweep(cfg(), "s")
    with pytest.raises(jobs.UnknownSimulator):
        jobs.run_points(sweep.points, tmp_path / "results", sweep.fields, simulator="mischief:run")
    assert not marker.exists() and "mischief" not in sys.modules
    assert not (tmp_path / "results").exists()  # refused before any work


def test_field_precision_is_a_storage_choice_that_caching_respects():
    from undulate.pipeline.sweeps import FieldSpec

    f32 = FieldSpec(variables=("kappa",), dtype="float32")
    f64 = FieldSpec(variables=("kappa",), dtype="float64")
    assert f64.covers(f32) and f64.covers(f64) and f32.covers(f32)
    assert not f32.covers(f64)  # a float32 file cannot serve a sweep that asks for every bit

    class Result(fake_solver.FakeResult):
        def to_dataset(self, fields=True):
            ds = super().to_dataset(fields)
            return ds.assign(W_dot=("t", np.linspace(0.0, 1.0, ds.sizes["t"])))

    params = expand_sweep(cfg(values=(1.0,)), "s").points[0]
    for dtype in ("float32", "float64"):
        spec = FieldSpec(variables=("kappa", "W_dot"), window="all", dtype=dtype)
        data = jobs.point_data(params, Result(params.params), spec, None)
        assert data.arrays["kappa"][1].dtype == dtype
        assert data.arrays["W_dot"][1].dtype == "float64"  # time series keep float64


def test_long_jobs_log_progress(tmp_path, monkeypatch, caplog):
    import logging
    import time

    monkeypatch.setattr(jobs, "PROGRESS_INTERVAL", 0.05)

    def slow(params):
        time.sleep(0.3)
        return fake_solver.simulate_batch(params)

    sweep = expand_sweep(cfg(), "s")
    with caplog.at_level(logging.INFO, logger="undulate.jobs"):
        jobs.run_points(sweep.points, tmp_path, sweep.fields, simulate_batch=slow, batch_size=1, label="sweep s")
    lines = [r.getMessage() for r in caplog.records if "points to simulate done" in r.getMessage()]
    assert len(lines) >= 3 and lines[0].startswith("sweep s: ") and "of 3 points" in lines[-1]
    assert any("s to go" in line for line in lines)  # an estimate once a point is done


def test_a_simulator_with_a_progress_hook_reports_simulated_time(tmp_path, monkeypatch, caplog):
    import logging

    monkeypatch.setattr(jobs, "PROGRESS_INTERVAL", 0.0)

    def with_progress(params, progress=None):
        for i, p in enumerate(params):
            for t in (1.0, 2.0):
                progress(i, t, p.T)
        return fake_solver.simulate_batch(params)

    sweep = expand_sweep(cfg(values=(1.0,)), "s")
    with caplog.at_level(logging.INFO, logger="undulate.jobs"):
        jobs.run_points(sweep.points, tmp_path, sweep.fields, simulate_batch=with_progress)
    assert f"point {sweep.point_ids[0]} (1 of 1 in this batch) simulated to t = 2 of 2 periods" in caplog.text


def test_stored_fields_from_solver_arrays_match_the_dataset_path():
    """The array path of point_data (SimulationResult) selects the same window, samples and nodes as
    selecting on the single-run Dataset with xarray (time rows, every fields_dt, linear resampling)."""
    from undulate.model.solver import simulate_batch
    from undulate.pipeline.sweeps import FieldSpec

    c = cfg(fields="all", values=(1.0,))
    c["numerics"] = {**NUMERICS, "N": 21, "T": 2.0}
    point = expand_sweep(c, "s").points[0]
    result = simulate_batch([point.params])[0]
    for spec in (
        FieldSpec(variables="all", window=1.0, s_report=11, dt=0.04, dtype="float64"),
        FieldSpec(variables=("kappa", "r2", "W_dot"), window="last_period", s_report=8, dtype="float64"),
        FieldSpec(variables=("u2",), window="all", dtype="float64"),
    ):
        fast, fast_coords = jobs._result_arrays(result, spec)
        slow, slow_coords = jobs._dataset_arrays(result, spec)
        assert set(fast) == set(slow) and set(fast_coords) == set(slow_coords)
        for name in fast:
            assert fast[name][0] == tuple(slow[name][0])
            np.testing.assert_allclose(fast[name][1], slow[name][1], rtol=1e-12, atol=1e-14, err_msg=name)
        for name in fast_coords:
            np.testing.assert_allclose(fast_coords[name][0], slow_coords[name][0], rtol=0, atol=1e-15)


def _kinematics_sweep_config(n_points=2):
    return {
        "numerics": {"N": 33, "dt": 0.01, "k": 2, "iterate": False, "T": 3.0, "dt_report": 0.01},
        "sweeps": {
            "s": {
                "fixed": {"lam0": 1.0, "c0": 1.0},
                "axes": [{"name": "a", "values": list(np.geomspace(1.0, 100.0, n_points))}],
                "fields": ["kappa", "r2", "r3", "u2", "u3"],
                "fields_window": 1.0,
                "fields_dt": 0.02,
                "s_report": 17,
                "kinematics": True,
                "chunk_size": 2,
            }
        },
    }


def _forget_memory_kinematics(tmp_path, chunk):
    """As after an edit of the kinematics code: the manifest's in-memory records no longer count."""
    path = chunk_marker_path(tmp_path, "s", chunk)
    data = json.loads(path.read_text())
    data.pop("kinematics")
    path.write_text(json.dumps(data))
    store._VERIFIED.clear()


def test_kinematics_from_memory_equal_those_recomputed_from_the_stored_fields(tmp_path):
    from undulate.model.solver import simulate_batch
    from undulate.pipeline.kinematics import chunk_kinematics, kinematics_cache_path

    sweep = expand_sweep(_kinematics_sweep_config(), "s")
    chunk = sweep.chunk_names[0]
    manifest = jobs.run_chunk(sweep, chunk, tmp_path, simulate_batch=simulate_batch)
    assert set(manifest["kinematics"]["records"]) == set(sweep.chunk_ids(chunk))
    options = dict(sweep.kinematics)
    reused = chunk_kinematics(sweep, chunk, tmp_path, options)
    assert reused["reused"] == len(sweep.chunk_ids(chunk)) and reused["computed"] == 0
    kinematics_cache_path(tmp_path, "s", chunk).unlink()
    _forget_memory_kinematics(tmp_path, chunk)
    assert chunk_kinematics(sweep, chunk, tmp_path, options, compute=False) is None
    recomputed = chunk_kinematics(sweep, chunk, tmp_path, options)
    assert recomputed["computed"] == len(sweep.chunk_ids(chunk))
    assert recomputed["records"] == reused["records"]
    assert all(r["scalars"].get("f") for r in reused["records"].values())
    # the cache now serves them, and a point whose batch changed is computed again
    again = chunk_kinematics(sweep, chunk, tmp_path, options)
    assert again["reused"] == len(sweep.chunk_ids(chunk)) and again["records"] == reused["records"]
    cache = kinematics_cache_path(tmp_path, "s", chunk)
    data = json.loads(cache.read_text())
    moved = sorted(data["batches"])[0]
    data["batches"][moved] = "another-batch"
    cache.write_text(json.dumps(data))
    assert chunk_kinematics(sweep, chunk, tmp_path, options)["computed"] == 1


def test_the_kinematics_of_a_sweep_do_not_depend_on_the_number_of_worker_processes(tmp_path):
    import xarray as xr

    from undulate.model.solver import simulate_batch
    from undulate.pipeline.kinematics import kinematics_cache_path, run_kinematics_sweep

    sweep = expand_sweep(_kinematics_sweep_config(n_points=4), "s")
    assert len(sweep.chunk_names) >= 2
    for chunk in sweep.chunk_names:
        jobs.run_chunk(sweep, chunk, tmp_path, simulate_batch=simulate_batch)
    from_memory = run_kinematics_sweep(sweep, tmp_path, tmp_path / "memory.nc")
    for chunk in sweep.chunk_names:
        kinematics_cache_path(tmp_path, "s", chunk).unlink()
        _forget_memory_kinematics(tmp_path, chunk)
    parallel = run_kinematics_sweep(sweep, tmp_path, tmp_path / "parallel.nc", workers=2)
    # the creation time (whole seconds) differs when the two runs straddle a second
    for ds in (parallel, from_memory):
        ds.attrs.pop("created")
    xr.testing.assert_identical(parallel, from_memory)
    with xr.open_dataset(tmp_path / "parallel.nc") as written:
        assert np.isfinite(written["f"].values).all() and set(written["f"].dims) == {"a"}
