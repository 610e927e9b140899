"""Per-sweep aggregation (undulate.pipeline.aggregate)."""

import numpy as np
import pytest
import xarray as xr

import fake_solver
from undulate.pipeline import jobs
from undulate.pipeline.aggregate import aggregate_sweep, status_names, write_aggregate
from undulate.pipeline.sweeps import expand_sweep

NUMERICS = {"N": 20, "dt": 0.01, "k": 2, "iterate": False, "T": 2.0, "dt_report": 0.02}


def make(tmp_path, sweep_cfg, skip=()):
    config = {"numerics": dict(NUMERICS), "sweeps": {"s": sweep_cfg}}
    sweep = expand_sweep(config, "s")
    points = [p for p in sweep.points if p.point_id not in skip]
    jobs.run_points(points, tmp_path, sweep.fields, simulate_batch=fake_solver.simulate_batch)
    return config, sweep


def test_grid_coords_units_scalars_and_attrs(tmp_path):
    config, sweep = make(
        tmp_path,
        {
            "axes": [{"name": "mu", "values": [1e-3, 1e-2]}, {"name": "k", "values": [1, 2, 3]}],
            "preset": "showcase",
            "attrs": {"note": "hello", "ref": [1, 2]},
        },
    )
    path = tmp_path / "sweeps" / "s.nc"
    write_aggregate(sweep, tmp_path, path, config)
    with xr.open_dataset(path) as ds:
        assert ds["U"].dims == ("mu", "k") and ds["U"].shape == (2, 3)
        assert list(ds.mu.values) == [1e-3, 1e-2] and list(ds.k.values) == [1, 2, 3]
        assert ds.mu.attrs["units"] == "Pa s" and ds.mu.attrs["long_name"]
        assert ds["U"].attrs["units"] and ds["U"].attrs["long_name"]
        assert (ds.status == 0).all() and ds.attrs["n_failed"] == 0 and ds.attrs["n_points"] == 6
        for key in (
            "config_hash",
            "sweep_config_hash",
            "undulate_version",
            "numerics_version",
            "git_commit",
            "versions",
            "created",
        ):
            assert ds.attrs[key]
        assert ds.attrs["note"] == "hello" and ds.attrs["ref"] == "[1, 2]"
        assert ds.attrs["T"] == 2.0  # constant parameters are global attrs
        assert ds["a"].dims == ("mu", "k") and ds["a"][1, 0] == pytest.approx(10 * ds["a"][0, 0])  # varying ones coords
        assert set(ds.point_id.values.ravel()) == set(sweep.point_ids)
        assert "flag_meanings" in ds.status.attrs and list(status_names(ds.status.values.ravel()))[0] == "ok"


def test_missing_and_failed_points_are_nan(tmp_path):
    cfg = {"axes": [{"name": "a", "values": [1.0, 2.0, 3.0]}, {"name": "A0", "values": [6.0, 0.0]}]}
    config = {"numerics": dict(NUMERICS), "sweeps": {"s": cfg}}
    skip = [expand_sweep(config, "s").points[0].point_id]
    config, sweep = make(tmp_path, cfg, skip=skip)
    ds = aggregate_sweep(sweep, tmp_path, config)
    assert ds.attrs["n_failed"] == 3 and ds.attrs["n_missing"] == 1 and ds.attrs["n_ok"] == 2
    names = status_names(ds.status.values)
    assert names[0, 0] == "missing" and list(names[:, 1]) == ["diverged"] * 3
    assert np.isnan(ds.U.values[0, 0]) and np.isnan(ds.U.values[:, 1]).all()
    assert np.isfinite(ds.U.values[1:, 0]).all()
    assert np.isfinite(ds.wall_time_s.values[:, 1]).all()  # bookkeeping kept for failures
    assert "fake divergence" in str(ds.message.values[0, 1])


def test_points_layout_for_union_of_lines(tmp_path):
    cfg = {
        "layout": "points",
        "dims": ["dt", "N", "k"],
        "grids": [
            {
                "name": "vs_dt",
                "fixed": {"N": 40},
                "axes": [{"name": "dt", "values": [0.02, 0.01]}, {"name": "k", "values": [1, 2]}],
            },
            {
                "name": "vs_N",
                "fixed": {"dt": 0.01},
                "axes": [{"name": "N", "values": [20, 40]}, {"name": "k", "values": [1, 2]}],
            },
            {"name": "reference", "fixed": {"dt": 0.01, "N": 40, "k": 2}},
        ],
        "fixed": {"dt_report": 0.02},
    }
    config, sweep = make(tmp_path, cfg)
    path = tmp_path / "agg.nc"
    write_aggregate(sweep, tmp_path, path, config)
    with xr.open_dataset(path) as ds:
        assert ds["U"].dims == ("point",) and ds.sizes["point"] == 6
        assert int(ds.is_reference.sum()) == 1 and bool(ds.in_vs_dt.sum() == 4)
        ref = ds.isel(point=int(ds.is_reference.values.argmax()))
        assert float(ref.dt) == 0.01 and int(ref.N) == 40 and int(ref.k) == 2
        assert ds.dt.attrs["units"] == "period"


def test_grid_layout_of_union_marks_absent_cells(tmp_path):
    cfg = {
        "grids": [
            {"name": "one", "fixed": {"N": 40}, "axes": [{"name": "dt", "values": [0.02, 0.01]}]},
            {"name": "two", "fixed": {"dt": 0.01}, "axes": [{"name": "N", "values": [20, 40]}]},
        ],
        "fixed": {"dt_report": 0.02},
    }
    config, sweep = make(tmp_path, cfg)
    ds = aggregate_sweep(sweep, tmp_path, config)
    assert ds["U"].dims == ("dt", "N")
    names = status_names(ds.status.values)
    assert names[list(ds.dt.values).index(0.02), list(ds.N.values).index(20)] == "absent"
    assert ds.attrs["n_points"] == 3


def test_fields_have_extra_dims_only_when_asked(tmp_path):
    config, sweep = make(
        tmp_path, {"axes": [{"name": "a", "values": [1.0, 2.0]}], "fields": ["kappa"], "aggregate_fields": True}
    )
    ds = aggregate_sweep(sweep, tmp_path, config)
    assert ds.kappa.dims == ("a", "t", "s") and ds.sizes["s"] == 20 and ds.sizes["t"] == 51
    config, sweep = make(tmp_path, {"axes": [{"name": "a", "values": [1.0, 2.0]}], "fields": ["kappa"]})
    assert "kappa" not in aggregate_sweep(sweep, tmp_path, config)  # big sweeps keep fields in the point files


def test_single_point_sweep_is_the_point_dataset(tmp_path):
    config, sweep = make(tmp_path, {"preset": "showcase", "fields": "all"})
    ds = aggregate_sweep(sweep, tmp_path, config)
    assert ds.kappa.dims == ("t", "s") and ds.attrs["status"] == "ok" and ds.attrs["n_failed"] == 0
    assert ds.attrs["point_id"] == sweep.point_ids[0] and ds.attrs["git_commit"]


def test_the_kinematics_aggregate_records_the_options_its_chunks_used(tmp_path):
    import json

    from undulate.analysis.waves import KINEMATICS_META, kinematics_options
    from undulate.pipeline.aggregate import kinematics_dataset
    from undulate.pipeline.io import write_json

    config = {"numerics": dict(NUMERICS), "sweeps": {"s": {"axes": [{"name": "a", "values": [1.0, 2.0]}]}}}
    sweep = expand_sweep(config, "s")
    tables = []
    for i, (pid, s_cut) in enumerate(zip(sweep.point_ids, (0.7, 0.7))):
        path = tmp_path / f"chunk{i}.json"
        write_json(path, {"records": {pid: {k: 1.0 for k in KINEMATICS_META}}, "options": {"s_cut": s_cut}})
        tables.append(path)
    ds = kinematics_dataset(sweep, tables, KINEMATICS_META, config)
    assert json.loads(ds.attrs["kinematics_options"]) == json.loads(
        json.dumps(kinematics_options({"s_cut": 0.7}), default=str)
    )
    write_json(tables[1], {"records": {sweep.point_ids[1]: {}}, "options": {"s_cut": 0.5}})
    with pytest.raises(ValueError, match="different options"):
        kinematics_dataset(sweep, tables, KINEMATICS_META, config)
