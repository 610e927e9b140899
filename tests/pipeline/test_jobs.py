"""Chunked, cached simulation jobs (undulate.pipeline.jobs) with a fake simulate_batch."""

import json

import numpy as np
import pytest

import fake_solver
from undulate.pipeline import job_log, jobs, point_contents, results_dir, simulators, store, store_reuse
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

    monkeypatch.setattr(job_log, "PROGRESS_INTERVAL", 0.05)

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

    monkeypatch.setattr(job_log, "PROGRESS_INTERVAL", 0.0)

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
        fast, fast_coords = point_contents._result_arrays(result, spec)
        slow, slow_coords = point_contents._dataset_arrays(result, spec)
        assert set(fast) == set(slow) and set(fast_coords) == set(slow_coords)
        for name in fast:
            assert fast[name][0] == tuple(slow[name][0])
            np.testing.assert_allclose(fast[name][1], slow[name][1], rtol=1e-12, atol=1e-14, err_msg=name)
        for name in fast_coords:
            np.testing.assert_allclose(fast_coords[name][0], slow_coords[name][0], rtol=0, atol=1e-15)
            assert fast_coords[name][1] == slow_coords[name][1], name
        for name in fast:
            assert fast[name][2] == slow[name][2] and fast[name][2]["units"] and fast[name][2]["long_name"], name
    # the kept times end at the run's last sample and step back by fields_dt to the window's start
    times = point_contents._result_arrays(result, FieldSpec(variables=("kappa",), window=1.0, dt=0.04))[1]["t"][0]
    np.testing.assert_allclose(times, np.linspace(1.0, 2.0, 26), rtol=0, atol=1e-12)
    for path in (point_contents._result_arrays, point_contents._dataset_arrays):
        with pytest.raises(KeyError, match=r"no variable\(s\) \['nope'\]; available: \[.*'kappa'"):
            path(result, FieldSpec(variables=("kappa", "nope")))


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
    # the creation time (whole seconds) differs when the two runs straddle a second, and the job's own cost
    # (time, points reused or computed) is how it ran, not what it computed
    from undulate.pipeline.provenance import COST_ATTRS

    assert (from_memory.attrs["points_reused"], parallel.attrs["points_computed"]) == (4, 4)
    for ds in (parallel, from_memory):
        for name in ("created", *COST_ATTRS):
            ds.attrs.pop(name, None)
    xr.testing.assert_identical(parallel, from_memory)
    with xr.open_dataset(tmp_path / "parallel.nc") as written:
        assert np.isfinite(written["f"].values).all() and set(written["f"].dims) == {"a"}


@pytest.mark.parametrize(
    "finer",
    [{"fields": "all", "fields_window": "all", "fields_dt": None}, {"fields_dtype": "float64", "s_report": None}],
    ids=["every_field_and_step", "float64_every_node"],
)
def test_a_sweep_s_kinematics_do_not_depend_on_which_sweep_stored_its_points(tmp_path, finer):
    """A shared point simulated first by a sweep that keeps more of it (every field, node and output step of
    the whole run, as S2_regime_points for S2) gives the sweep the kinematics of a point it stored itself."""
    from undulate.model.solver import simulate_batch
    from undulate.pipeline.kinematics import run_kinematics_sweep

    def kinematics(results, first_extra):
        config = _kinematics_sweep_config()
        if first_extra is not None:  # another sweep over the same points stores them first
            fine = {**config["sweeps"]["s"], **first_extra, "kinematics": False}
            for key in [k for k, v in fine.items() if v is None]:
                fine.pop(key)
            config["sweeps"]["fine"] = fine
            first = expand_sweep(config, "fine")
            run_all(first, results, simulate_batch)
        sweep = expand_sweep(config, "s")
        manifests = run_all(sweep, results, simulate_batch)
        return sweep, manifests, run_kinematics_sweep(sweep, results, results / "kin.nc")

    _, own_manifests, own = kinematics(tmp_path / "own", None)
    sweep, shared_manifests, shared = kinematics(tmp_path / "shared", finer)
    assert all(not m["simulated"] for m in shared_manifests)  # the finer file served every point
    assert sum(len(m["simulated"]) for m in own_manifests) == len(sweep.point_ids)
    assert shared.attrs["points_computed"] == len(sweep.point_ids)  # from the other sweep's files
    for name, var in own.data_vars.items():
        np.testing.assert_array_equal(shared[name].values, var.values, err_msg=name)


@pytest.mark.parametrize(
    ("stored", "later", "simulated"),
    [
        ({"fields": "all"}, {"fields": ["kappa"]}, 0),
        ({"s_report": 11}, {"s_report": 11}, 0),
        ({"s_report": 11}, {"s_report": 21}, 1),  # another grid along s
        ({"fields_dt": 0.04}, {"fields_dt": 0.08}, 0),
        ({"fields_dt": 0.04}, {}, 1),  # every output sample, the file kept every second
        ({"fields_dtype": "float64"}, {"fields_dtype": "float64"}, 0),
        ({"fields_dtype": "float64"}, {}, 0),
        ({"fields_window": "all"}, {"fields_window": 1.5}, 0),
        ({}, {"fields_window": "all"}, 1),  # the file kept the last period only
    ],
    ids=["all_serves_one", "same_s", "other_s", "coarser_dt", "finer_dt", "f64", "f64_serves_f32", "all_t", "more_t"],
)
def test_what_a_stored_point_holds_decides_whether_a_later_sweep_simulates_it(tmp_path, stored, later, simulated):
    def sweep(extra):
        c = cfg(fields=["kappa"], values=(1.0,))
        c["sweeps"]["s"].update(extra)
        return expand_sweep(c, "s")

    run_all(sweep(stored), tmp_path, Counter())
    sim = Counter()
    run_all(sweep(later), tmp_path, sim)
    assert len(sim.calls) == simulated


def test_a_solver_exception_is_recorded_with_where_it_was_raised(tmp_path):
    import inspect

    def check(params):
        raise ZeroDivisionError("pivot")

    line = inspect.getsourcelines(check)[1] + 1

    def solver(params):
        if any(p.a == 2.0 for p in params):
            check(params)
        return fake_solver.simulate_batch(params)

    sweep = expand_sweep(cfg(), "s")
    jobs.run_points(sweep.points, tmp_path, sweep.fields, simulate_batch=solver, batch_size=3)
    bad = [p for p in sweep.points if p.params.a == 2.0][0]
    assert point_ds(tmp_path, bad.point_id).attrs["message"] == f"ZeroDivisionError: pivot at {__file__}:{line}"
    # a solver that raises itself (called from the job's code): its own file and line, not its caller's

    def singular(params):
        return [1.0 / 0.0]

    where = f"{__file__}:{inspect.getsourcelines(singular)[1] + 1}"
    out = jobs.run_points(sweep.points[:1], tmp_path / "again", sweep.fields, simulate_batch=singular)
    message = point_ds(tmp_path / "again", sweep.point_ids[0]).attrs["message"]
    assert (
        out["points"][sweep.point_ids[0]] == "failed"
        and message == f"ZeroDivisionError: float division by zero at {where}"
    )


def test_kinematics_that_fail_in_memory_are_left_to_the_kinematics_job(tmp_path, monkeypatch, caplog):
    import logging

    from undulate.pipeline import kinematics

    def broken(fields, options, spec):
        raise ValueError("no wave")

    monkeypatch.setattr(kinematics, "kinematics_record", broken)
    c = cfg(fields=["kappa", "r2", "r3"], values=(1.0,))
    c["sweeps"]["s"]["kinematics"] = True
    sweep = expand_sweep(c, "s")
    with caplog.at_level(logging.WARNING, logger="undulate.jobs"):
        (manifest,) = run_all(sweep, tmp_path, Counter())
    assert manifest["counts"]["ok"] == 1 and "kinematics" not in manifest  # the point is stored all the same
    batch = store.linked_batch(tmp_path, sweep.point_ids[0])
    (warning,) = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert warning.startswith(f"wave kinematics of batch {batch} failed in memory (ValueError: no wave at ")
    assert warning.endswith("the kinematics job recomputes them")


def test_progress_lines_estimate_the_time_left_from_the_points_done(monkeypatch):
    clock = [100.0]
    monkeypatch.setattr(job_log.time, "monotonic", lambda: clock[0])
    progress = job_log.Progress(4, "sweep s")
    try:
        assert progress.line() == "sweep s: 0 of 4 points to simulate done, 0 s elapsed, no estimate yet"
        clock[0] = 130.0
        progress.add(1)
        assert progress.line() == "sweep s: 1 of 4 points to simulate done, 30 s elapsed, about 90 s to go"
        clock[0] = 140.0
        progress.add(1)
        assert progress.line() == "sweep s: 2 of 4 points to simulate done, 40 s elapsed, about 40 s to go"
    finally:
        progress.close()


def test_point_progress_is_rate_limited_and_survives_an_index_outside_the_batch(monkeypatch, caplog):
    import logging

    sweep = expand_sweep(cfg(values=(1.0, 2.0)), "s")
    clock = [10.0]
    monkeypatch.setattr(job_log.time, "monotonic", lambda: clock[0])
    report = job_log.PointProgress(sweep.points)
    with caplog.at_level(logging.INFO, logger="undulate.jobs"):
        clock[0] += job_log.PROGRESS_INTERVAL / 2
        report(0, 0.5, 2.0)  # too soon after the start: silent
        assert caplog.records == []
        clock[0] += job_log.PROGRESS_INTERVAL
        report(2, 1.0, 2.0)
        clock[0] += job_log.PROGRESS_INTERVAL
        report(1, 1.5, 2.0)
    assert [r.getMessage() for r in caplog.records] == [
        "point ? (3 of 2 in this batch) simulated to t = 1 of 2 periods",
        f"point {sweep.point_ids[1]} (2 of 2 in this batch) simulated to t = 1.5 of 2 periods",
    ]


def test_plugins_named_in_the_environment_register_their_simulators(tmp_path, monkeypatch):
    import sys

    for name in ("plugin_a", "plugin_b"):
        (tmp_path / f"{name}.py").write_text(
            f"from undulate.pipeline import jobs\njobs.register_simulator('{name}:run', lambda params: ['{name}'])\n"
        )
        monkeypatch.delitem(sys.modules, name, raising=False)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv(simulators.PLUGIN_ENV, " plugin_a , plugin_b,")
    monkeypatch.setattr(simulators, "SIMULATORS", dict(simulators.SIMULATORS))
    assert jobs.check_simulator("plugin_b:run") == "plugin_b:run" and "plugin_a:run" in simulators.SIMULATORS
    assert jobs.check_simulator(None) == jobs.DEFAULT_SIMULATOR
    assert jobs.load_simulate_batch("plugin_b:run")([]) == ["plugin_b"]  # the registered function itself


def test_the_results_dir_check_walks_up_to_what_exists(tmp_path, monkeypatch):
    import errno

    jobs.check_results_dir(tmp_path / "not" / "yet" / "there")  # created later, under a writable directory
    assert list(tmp_path.iterdir()) == []  # the check creates nothing
    (tmp_path / "a_file").write_text("")
    with pytest.raises(jobs.ResultsDirError) as below_a_file:
        jobs.check_results_dir(tmp_path / "a_file" / "results")
    assert below_a_file.value.errno == errno.EACCES
    assert str(below_a_file.value) == (
        f"the results directory {str(tmp_path / 'a_file' / 'results')!r} cannot be written: "
        f"{tmp_path / 'a_file'} is not a directory; nothing was simulated. "
        "Choose another one with `--config results_dir=DIR`"
    )
    # a read-only mount (root writes through permission bits, so the mount is modelled by os.access)
    monkeypatch.setattr(results_dir.os, "access", lambda path, mode: not mode & results_dir.os.W_OK)
    with pytest.raises(jobs.ResultsDirError, match=f"{tmp_path} is not writable by this user"):
        jobs.check_results_dir(tmp_path / "results")
    assert store_reuse.heal_hint(tmp_path / "r").startswith(f"python -m undulate cache verify {tmp_path / 'r'} ")


def test_a_chunk_reports_every_outcome_in_its_line_log_and_manifest(tmp_path, capsys, caplog):
    import logging
    import re
    import time
    from datetime import datetime, timedelta, timezone

    import undulate
    from undulate.model.parameters import NUMERICS_VERSION

    def solver(params):
        out = []
        for p in params:
            if p.a == 3.0 and p.A0 == 6.0:
                raise RuntimeError("no convergence")
            (result,) = fake_solver.simulate_batch([p])
            if p.a == 2.0 and p.A0 == 6.0:
                result.status = "retried"
            out.append(result)
        return out

    c = cfg(A0=(6.0, 0.0))
    c["chunk_size"] = 8
    sweep = expand_sweep(c, "s")
    (chunk,) = sweep.chunk_names
    log = tmp_path / "logs" / "sweep" / "chunk.log"
    tic = time.perf_counter()
    with caplog.at_level(logging.INFO, logger="undulate.jobs"):
        manifest = jobs.run_chunk(sweep, chunk, tmp_path / "results", simulate_batch=solver, log_file=log)
    assert (manifest["sweep"], manifest["chunk"]) == ("s", chunk)
    assert manifest["job_time_s"] <= time.perf_counter() - tic
    counts = {"ok": 1, "retried": 1, "diverged": 3, "failed": 1}
    assert manifest["counts"] == counts and manifest["n_failed"] == 4 and manifest["n_points"] == 6
    assert manifest["simulated"] == sweep.chunk_ids(chunk) and manifest["quarantined"] == {}
    assert sorted(manifest["points"].values()) == sorted(name for name, n in counts.items() for _ in range(n))
    assert {pid: r["status"] for pid, r in manifest["records"].items()} == manifest["points"]
    assert 0 <= manifest["sim_time_s"] <= manifest["job_time_s"]
    assert (manifest["numerics_version"], manifest["undulate_version"]) == (NUMERICS_VERSION, undulate.__version__)
    finished = datetime.fromisoformat(manifest["finished"])
    assert abs(finished - datetime.now(timezone.utc)) < timedelta(minutes=5)
    marker = chunk_marker_path(tmp_path / "results", "s", chunk)
    assert json.loads(marker.read_text()) == json.loads(json.dumps(manifest))
    line = capsys.readouterr().out.strip()
    assert re.fullmatch(
        rf"sweep s chunk {chunk}: 6 points, 6 simulated, 0 cached, 0 bad stored batches replaced; "
        r"ok 1, retried 1, failed 4 \(diverged 3\); simulation \d+\.\d\d s of \d+\.\d\d s",
        line,
    ), line
    logged = log.read_text().splitlines()
    assert logged[0] == line and len(logged) == 5 and line in caplog.messages
    failed = [pid for pid, status in manifest["points"].items() if status in ("failed", "diverged")]
    for pid, text in zip(failed, logged[1:]):
        message = manifest["records"][pid]["message"]
        assert text == f"  failed point {pid} {sweep.point(pid).coords}: {message}" and message
    again = jobs.run_chunk(sweep, chunk, tmp_path / "results", simulate_batch=solver, log_file=log)
    assert again["simulated"] == [] and again["counts"] == counts
    assert "6 points, 0 simulated, 6 cached" in log.read_text().splitlines()[5]
    # the simulator named in the config (no function handed over) is the one that runs
    named = jobs.run_chunk(sweep, chunk, tmp_path / "named", simulator="fake_solver:simulate_batch")
    assert named["counts"] == {"ok": 3, "retried": 0, "diverged": 3, "failed": 0}


def test_a_chunk_hands_its_batch_size_and_its_label_to_the_job(tmp_path, monkeypatch, caplog):
    import logging
    import time

    from undulate.pipeline.schema import schema_default

    monkeypatch.setattr(job_log, "PROGRESS_INTERVAL", 0.05)
    calls = []

    def slow(params):
        calls.append(len(params))
        time.sleep(0.2)
        return fake_solver.simulate_batch(params)

    c = cfg(values=(1.0, 2.0, 3.0, 4.0, 5.0))
    c["chunk_size"] = 8
    sweep = expand_sweep(c, "s")
    (chunk,) = sweep.chunk_names
    with caplog.at_level(logging.INFO, logger="undulate.jobs"):
        jobs.run_chunk(sweep, chunk, tmp_path / "results", simulate_batch=slow, batch_size=2)
    assert calls == [2, 2, 1]
    progress = [m for m in caplog.messages if "points to simulate done" in m]
    assert progress and all(m.startswith(f"sweep s chunk {chunk}: ") for m in progress)
    # without a batch size, a chunk hands the config's default number of points to each call
    assert jobs.DEFAULT_BATCH_SIZE == schema_default("sim_batch")
    c = cfg(values=tuple(float(v) for v in range(1, jobs.DEFAULT_BATCH_SIZE + 2)))
    c["chunk_size"] = 2 * jobs.DEFAULT_BATCH_SIZE
    sweep = expand_sweep(c, "s")
    (chunk,) = sweep.chunk_names
    sizes = []

    def sized(params):
        sizes.append(len(params))
        return fake_solver.simulate_batch(params)

    jobs.run_chunk(sweep, chunk, tmp_path / "default", simulate_batch=sized)
    assert sizes == [jobs.DEFAULT_BATCH_SIZE, 1]


def test_a_chunk_log_names_each_bad_stored_batch_it_replaced(tmp_path):
    c = cfg(values=(1.0, 2.0))
    c["chunk_size"] = 8
    sweep = expand_sweep(c, "s")
    (chunk,) = sweep.chunk_names
    results = tmp_path / "results"
    jobs.run_chunk(sweep, chunk, results, simulate_batch=fake_solver.simulate_batch, batch_size=1)
    victim = sweep.point_ids[0]
    record = store.batch_paths(results, store.linked_batch(results, victim))[0]
    record.write_bytes(record.read_bytes()[:-10])
    log = tmp_path / "chunk.log"
    manifest = jobs.run_chunk(sweep, chunk, results, simulate_batch=fake_solver.simulate_batch, log_file=log)
    assert list(manifest["quarantined"]) == [victim] and manifest["simulated"] == [victim]
    why = manifest["quarantined"][victim]
    assert why.startswith(f"{record.name}: ")
    line, bad = log.read_text().splitlines()
    assert "2 points, 1 simulated, 1 cached, 1 bad stored batches replaced" in line
    assert bad == f"  bad stored batch of point {victim} {sweep.point(victim).coords}: {why}"


def test_a_batch_size_below_one_means_one_point_per_call(tmp_path):
    sizes = []

    def sized(params):
        sizes.append(len(params))
        return fake_solver.simulate_batch(params)

    sweep = expand_sweep(cfg(), "s")
    for batch_size, results in ((1, "one"), (0, "zero")):
        sizes.clear()
        jobs.run_points(sweep.points, tmp_path / results, sweep.fields, simulate_batch=sized, batch_size=batch_size)
        assert sizes == [1, 1, 1]
    # each point was simulated under its own lock
    assert sorted(p.name for p in (tmp_path / "one" / "locks").iterdir()) == sorted(
        f"{pid}.lock" for pid in sweep.point_ids
    )


@pytest.mark.parametrize("holder_stores_it", [False, True])
def test_a_point_another_process_holds_is_left_for_last_then_waited_for(tmp_path, holder_stores_it):
    """The lock is taken without waiting while the job has other points to do: a point held by
    another process is taken up after them, once that process lets go, and reused if that
    process stored it meanwhile."""
    import os
    import subprocess
    import sys

    sweep = expand_sweep(cfg(), "s")
    results = tmp_path / "results"
    held = sweep.point_ids[0]
    (results / "locks").mkdir(parents=True)
    store_it = (
        "from undulate.pipeline.sweeps import expand_sweep\n"
        f"sweep = expand_sweep({cfg()!r}, 's')\n"
        f"jobs.run_points([sweep.point({held!r})], {str(results)!r}, sweep.fields, simulate_batch=fake_solver.simulate_batch)\n"
        if holder_stores_it
        else ""
    )
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import fcntl, os, select, sys\n"
            "import fake_solver\n"
            "from undulate.pipeline import jobs\n"
            f"fd = os.open({str(results / 'locks' / f'{held}.lock')!r}, os.O_RDWR | os.O_CREAT)\n"
            "fcntl.lockf(fd, fcntl.LOCK_EX)\n"
            "print('locked', flush=True)\n"
            "select.select([sys.stdin], [], [], 20)  # until the test lets go (or 20 s)\n" + store_it,
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(map(str, sys.path))},
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        order = []
        point_of = {id(p.params): p.point_id for p in sweep.points}

        def simulate(params):
            order.extend(point_of[id(p)] for p in params)
            if len(order) == len(sweep.points) - 1:
                holder.stdin.close()  # the job's own points are done: let the held one go
            return fake_solver.simulate_batch(params)

        out = jobs.run_points(sweep.points, results, sweep.fields, simulate_batch=simulate, batch_size=1)
    finally:
        if not holder.stdin.closed:
            holder.stdin.close()
        assert holder.wait(timeout=60) == 0
    if holder_stores_it:
        assert order == sweep.point_ids[1:] and out["cached"] == [held]
    else:
        assert order == [*sweep.point_ids[1:], held] and out["cached"] == []
    assert out["simulated"] == order and set(out["points"]) == set(sweep.point_ids)


def test_run_points_defaults_keep_failed_points_and_use_the_default_batch_size(tmp_path):
    sizes = []

    def sized(params):
        sizes.append(len(params))
        return fake_solver.simulate_batch(params)

    sweep = expand_sweep(cfg(A0=(0.0,)), "s")  # every point fails
    first = jobs.run_points(sweep.points, tmp_path, sweep.fields, simulate_batch=sized)
    assert set(first["points"].values()) == {"diverged"} and sizes == [3]
    again = jobs.run_points(sweep.points, tmp_path, sweep.fields, simulate_batch=sized)
    assert again["simulated"] == [] and again["cached"] == sweep.point_ids  # a failure is not retried by default
    c = cfg(values=tuple(float(v) for v in range(1, jobs.DEFAULT_BATCH_SIZE + 2)))
    sweep = expand_sweep(c, "s")
    sizes.clear()
    jobs.run_points(sweep.points, tmp_path / "many", sweep.fields, simulate_batch=sized)
    assert sizes == [jobs.DEFAULT_BATCH_SIZE, 1]


@pytest.mark.parametrize("part", ["points/batches", "points/index", "locks"])
def test_a_store_directory_that_cannot_be_written_stops_the_job_before_any_simulation(tmp_path, part):
    results = tmp_path / "results"
    (results / part).parent.mkdir(parents=True, exist_ok=True)
    (results / part).write_text("a file where the store keeps a directory")
    counter = Counter()
    sweep = expand_sweep(cfg(), "s")
    with pytest.raises(jobs.ResultsDirError, match=f"is not writable \\({results / part}: "):
        jobs.run_points(sweep.points, results, sweep.fields, simulate_batch=counter)
    assert counter.calls == []


def test_force_simulates_again_the_points_the_store_holds(tmp_path):
    sweep = expand_sweep(cfg(), "s")
    jobs.run_points(sweep.points, tmp_path, sweep.fields, simulate_batch=fake_solver.simulate_batch)
    again = jobs.run_points(sweep.points, tmp_path, sweep.fields, simulate_batch=fake_solver.simulate_batch, force=True)
    assert again["simulated"] == sweep.point_ids and again["cached"] == []


def _hold_points(results, held: list, release_after: float, store_them: bool):
    """A process that holds the locks of ``held`` until its stdin closes (or ``release_after`` s), then,
    if ``store_them``, simulates and stores those points before it exits (and lets go)."""
    import os
    import subprocess
    import sys

    (results / "locks").mkdir(parents=True, exist_ok=True)
    lock_lines = "".join(
        f"fds.append(os.open({str(results / 'locks' / f'{pid}.lock')!r}, os.O_RDWR | os.O_CREAT)); "
        "fcntl.lockf(fds[-1], fcntl.LOCK_EX)\n"
        for pid in held
    )
    store_lines = (
        "from undulate.pipeline.sweeps import expand_sweep\n"
        f"sweep = expand_sweep({cfg()!r}, 's')\n"
        f"jobs.run_points([sweep.point(p) for p in {held!r}], {str(results)!r}, sweep.fields, "
        "simulate_batch=fake_solver.simulate_batch)\n"
        if store_them
        else ""
    )
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import fcntl, os, select, sys\nimport fake_solver\nfrom undulate.pipeline import jobs\nfds = []\n"
            + lock_lines
            + "print('locked', flush=True)\n"
            + f"select.select([sys.stdin], [], [], {release_after})\n"
            + store_lines,
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(map(str, sys.path))},
    )
    assert holder.stdout.readline().strip() == "locked"
    return holder


def test_a_job_whose_only_point_another_process_holds_waits_for_it(tmp_path):
    """With nothing of its own to do, the job waits for the held point's lock (it does not spin on
    empty batches), then simulates it."""
    sweep = expand_sweep(cfg(), "s")
    results = tmp_path / "results"
    held = sweep.point_ids[0]
    holder = _hold_points(results, [held], release_after=1.0, store_them=False)
    try:
        out = jobs.run_points([sweep.point(held)], results, sweep.fields, simulate_batch=fake_solver.simulate_batch)
    finally:
        holder.stdin.close()
        assert holder.wait(timeout=60) == 0
    assert out["simulated"] == [held] and out["cached"] == []


def test_points_another_process_stored_while_held_are_all_reused(tmp_path):
    """Two points held and then stored by another process: the job waits for each in turn; the first
    comes back served (an empty batch), and the job still goes on to the second."""
    sweep = expand_sweep(cfg(), "s")
    results = tmp_path / "results"
    held = sweep.point_ids[:2]
    holder = _hold_points(results, held, release_after=20.0, store_them=True)
    order = []

    def simulate(params):
        order.extend(p.a for p in params)
        holder.stdin.close()  # the job's own point is done: let the held ones go (they are stored first)
        return fake_solver.simulate_batch(params)

    try:
        out = jobs.run_points(sweep.points, results, sweep.fields, simulate_batch=simulate, batch_size=1)
    finally:
        if not holder.stdin.closed:
            holder.stdin.close()
        assert holder.wait(timeout=60) == 0
    assert out["simulated"] == sweep.point_ids[2:] and sorted(out["cached"]) == sorted(held)
    assert set(out["points"]) == set(sweep.point_ids)


def test_the_simulation_time_of_a_job_adds_up_its_batches(tmp_path, monkeypatch):
    seconds, real = iter([1.0, 2.0, 4.0]), jobs.simulate_and_store

    def timed(*args):
        real(*args)
        return next(seconds)

    monkeypatch.setattr(jobs, "simulate_and_store", timed)
    sweep = expand_sweep(cfg(), "s")
    out = jobs.run_points(sweep.points, tmp_path, sweep.fields, simulate_batch=fake_solver.simulate_batch, batch_size=1)
    assert out["sim_time_s"] == 7.0
