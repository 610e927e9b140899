"""model.results: lazily built fields give the same arrays and compute only what is read."""

import math

import numpy as np
import pytest
import xarray as xr

from undulate.model.parameters import make_parameters
from undulate.model.results import SCALAR_KEYS, LazyFields, SimulationFailure, Status, usable
from undulate.model.solver import simulate


@pytest.fixture(scope="module")
def two_periods():
    """The showcase swimmer over two periods (0.1 s): the last period follows a first one."""
    return simulate(make_parameters("showcase", T=2.0))


def test_lazy_fields_compute_each_field_once_and_only_when_read():
    calls = []

    def maker(name, value):
        def make():
            calls.append(name)
            return np.full(3, value)

        return make

    fields = LazyFields({"a": maker("a", 1.0), "b": maker("b", 2.0)})
    assert list(fields) == ["a", "b"] and len(fields) == 2 and "a" in fields
    assert calls == []  # listing the names computes nothing
    np.testing.assert_array_equal(fields["b"], 2.0)
    np.testing.assert_array_equal(fields["b"], 2.0)
    assert calls == ["b"]
    import pickle

    copy = pickle.loads(pickle.dumps(fields))  # a result sent to another process carries every field
    assert isinstance(copy, dict) and sorted(copy) == ["a", "b"] and sorted(calls) == ["a", "b"]


def test_the_fields_of_a_run_are_the_state_history_on_the_nodes():
    result = simulate(make_parameters("showcase", T=1.0))
    f = result.fields
    assert set(f) == {"r2", "r3", "theta", "kappa", "kappa0", "sigma2", "sigma3", "u2", "u3", "omega"}
    n_t, n_s = len(result.t), len(result.s)
    assert all(f[name].shape == (n_t, n_s) for name in f)
    assert np.all(f["kappa"][:, [0, -1]] == 0.0)  # free ends carry no bending (Eq. 3.22's boundary)
    assert np.max(np.abs(f["kappa"][:, 1:-1])) > 1.0  # the swimmer bends
    # the lazily built preferred curvature is the wave of the parameters
    from undulate.model.actuation import preferred_curvature

    np.testing.assert_array_equal(f["kappa0"], preferred_curvature(result.params, result.s, result.t))
    # node velocities are the time derivative of the node positions (centred differences, interior times)
    dt = np.diff(result.t)[0]
    np.testing.assert_allclose(
        (f["r3"][2:] - f["r3"][:-2]) / (2 * dt), f["u3"][1:-1], atol=0.05 * np.max(np.abs(f["u3"]))
    )


def test_a_run_covers_its_periods_and_its_scalars_are_those_of_the_record(two_periods):
    result, T = two_periods, 2.0
    scalars = result.scalars()
    assert set(scalars) == set(SCALAR_KEYS)  # the store and the aggregates keep exactly these
    assert result.t[0] == 0.0 and result.t[-1] == pytest.approx(T, abs=1e-12) and scalars["t_reached"] == T
    assert (scalars["R_final2"], scalars["R_final3"]) == (result.series["R2"][-1], result.series["R3"][-1])
    # U* (Eq. 3.76) along e_S (Eq. 3.46) is the net displacement over the last period, t in [T - 1, T]
    start = int(np.argmin(np.abs(result.t - (T - 1.0))))
    R = np.stack([result.series["R2"], result.series["R3"]], axis=-1)
    assert scalars["U"] == pytest.approx(np.linalg.norm(R[-1] - R[start]), rel=1e-9)


def test_the_power_balance_series_is_the_residual_of_eq_3_36(two_periods):
    """V̇* = Ẇ* + Ḋ*_I + Ḋ*_F holds at every step of a converged run: the residual is round-off
    against the actuation power (a sign error in one term would make it of the order of Ẇ*)."""
    series = two_periods.series
    assert np.max(np.abs(series["power_balance"])) < 1e-6 * np.max(np.abs(series["W_dot"]))


def test_edge_quantities_on_the_nodes_are_continuous_up_to_the_free_ends(two_periods):
    """θ, ω and the strains live on edges; on the nodes each is the mean of its two edges and the end
    nodes take their one edge, so the end values join the interior as smoothly as neighbours do."""
    for name in ("theta", "omega", "sigma2", "sigma3"):
        f = two_periods.fields[name]
        end_jump = max(np.max(np.abs(f[:, 1] - f[:, 0])), np.max(np.abs(f[:, -1] - f[:, -2])))
        assert end_jump <= np.max(np.abs(np.diff(f[:, 1:-1], axis=1))), name


def test_a_retried_run_names_the_step_it_asked_for_and_the_one_it_used(two_periods, tmp_path):
    import copy

    result = copy.copy(two_periods)
    result.requested, result.status = make_parameters("showcase", T=2.0, dt=0.02), "retried"  # as the solver sets them
    for fields in (True, False):
        ds = result.to_dataset(fields=fields)
        assert (ds.attrs["dt"], ds.attrs["dt_used"], ds.attrs["status"]) == (0.02, result.params.dt, "retried")
    ds.to_netcdf(tmp_path / "run.nc")  # netCDF has no booleans: they are stored as 0/1
    with xr.open_dataset(tmp_path / "run.nc") as back:
        assert back.attrs["iterate"] == 1 and back.attrs["iterate_used"] == 1 and usable(back)


def test_a_failure_keeps_how_far_it_got_and_no_numbers_of_a_result():
    params = make_parameters("showcase", T=3.0)
    failure = SimulationFailure(params, "diverged", "blew up", t_reached=0.7, wall_time=1.5, retries=2, cpu_time=1.2)
    scalars = failure.scalars()
    assert set(scalars) == set(SCALAR_KEYS)
    assert all(math.isnan(scalars[key]) for key in ("U", "U_signed", "W", "D_I", "D_F", "energy_balance_error"))
    assert (scalars["dt_used"], scalars["N_used"], scalars["retries"]) == (params.dt, params.N, 2)
    assert (scalars["t_reached"], scalars["wall_time_s"], scalars["cpu_time_s"]) == (0.7, 1.5, 1.2)
    ds = failure.to_dataset()
    assert ds.attrs["status"] == "diverged" and ds.attrs["message"] == "blew up" and not usable(ds)
    assert ds.attrs["t_reached"] == float(ds["t_reached"]) == 0.7 and Status.of(ds.attrs["status"]) is Status.DIVERGED
