import numpy as np
import pytest
import xarray as xr

from undulate.model.parameters import make_parameters
from undulate.model.results import SimulationFailure, last_period_speed
from undulate.model.solver import simulate


@pytest.fixture(scope="module")
def result():
    return simulate(make_parameters("showcase", N=33, dt=0.02, k=3, T=2))


def test_dataset_has_named_dims_units_and_provenance(result):
    ds = result.to_dataset()
    assert ds.sizes["t"] == 101 and ds.sizes["s"] == 33
    for name in ("r2", "r3", "theta", "kappa", "kappa0", "sigma2", "sigma3", "u2", "u3", "omega"):
        assert ds[name].dims == ("t", "s")
    for name in ("W_dot", "D_I_dot", "D_F_dot", "V_dot", "V", "R2", "R3"):
        assert ds[name].dims == ("t",)
    for name in ds.variables:
        assert ds[name].attrs.get("units") is not None and ds[name].attrs.get("long_name"), name
    assert ds.attrs["a"] == pytest.approx(0.0338, abs=1e-4) and ds.attrs["k"] == 3
    assert ds.attrs["status"] == "ok" and ds.attrs["numerics_version"]


def test_netcdf_round_trip_is_lossless(result, tmp_path):
    ds = result.to_dataset()
    path = tmp_path / "r.nc"
    ds.to_netcdf(path)
    back = xr.open_dataset(path)
    xr.testing.assert_identical(back.load(), ds)
    back.close()


def test_scalars_are_consistent_with_the_time_series(result):
    s = result.scalars()
    ds = result.to_dataset()
    R = np.stack([ds.R2.values, ds.R3.values], axis=-1)
    assert s["R_final3"] == pytest.approx(R[-1, 1])
    last = ds.t.values >= ds.t.values[-1] - 1 - 1e-9
    assert s["U"] == pytest.approx(np.linalg.norm(R[last][-1] - R[last][0]), rel=1e-12)
    assert s["U_pca"] == pytest.approx(s["U"], rel=5e-3)  # E13: the two definitions differ little
    assert s["V_change"] == pytest.approx(float(ds.V[-1] - ds.V[last][0]), abs=1e-9)


def test_last_period_speed_of_a_rigid_translation():
    t = np.linspace(0.0, 1.0, 11)
    R = np.stack([0.3 * t, -0.1 * t], axis=-1)
    speeds = last_period_speed(t, R, head_direction=np.array([-1.0, 0.0]))
    assert speeds["U"] == pytest.approx(np.hypot(0.3, 0.1))
    assert speeds["U_signed"] == pytest.approx(-np.hypot(0.3, 0.1))
    assert speeds["U_pca"] == pytest.approx(np.hypot(0.3, 0.1))


def test_failure_scalars_are_nan_with_status():
    p = make_parameters(N=17)
    f = SimulationFailure(p, status="diverged", message="boom", t_reached=1.5)
    s = f.scalars()
    assert np.isnan(s["U"]) and s["status"] == "diverged" and s["t_reached"] == 1.5
    ds = f.to_dataset()
    assert ds.attrs["status"] == "diverged" and np.isnan(ds["W"])


def test_scalar_only_dataset_matches_the_full_one(result):
    full, light = result.to_dataset(), result.to_dataset(fields=False)
    assert not light.dims and set(light.data_vars) == {v for v in full.data_vars if not full[v].dims}
    for name in light.data_vars:
        assert float(light[name]) == float(full[name]) and light[name].attrs == full[name].attrs
    assert light.attrs == full.attrs
