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
    assert (scalars["status"], scalars["message"]) == ("diverged", "blew up")
    assert set(ds.data_vars) == set(SCALAR_KEYS) - {"status", "message"}
    for name, var in ds.data_vars.items():
        assert isinstance(var.attrs.get("units"), str) and var.attrs.get("long_name"), name
    assert SimulationFailure(params, "failed", "no retry", t_reached=0.0).scalars()["retries"] == 0


def test_the_output_interval_only_thins_the_samples(two_periods):
    """dt_report = 2 dt keeps every second step of the same run: times, fields, series, the
    last-period accumulations and every scalar of the trajectory are those of the fine output."""
    fine, coarse = two_periods, simulate(make_parameters("showcase", T=2.0, dt_report=0.02))
    np.testing.assert_array_equal(coarse.t, fine.t[::2])
    assert coarse.t[-1] == pytest.approx(2.0, abs=1e-12)
    for name in fine.series:
        np.testing.assert_array_equal(coarse.series[name], fine.series[name][::2], err_msg=name)
    for name in ("r2", "kappa", "omega"):
        np.testing.assert_array_equal(coarse.fields[name], fine.fields[name][::2], err_msg=name)
    for name in fine.last_period:
        np.testing.assert_array_equal(coarse.last_period[name], fine.last_period[name][::2], err_msg=name)
    for key in ("U", "U_signed", "W", "D_I", "D_F", "V_change", "energy_balance_error", "power_balance_error"):
        assert coarse.scalars()[key] == fine.scalars()[key], key
    ds = coarse.to_dataset()
    assert ds.sizes["t"] == len(coarse.t) and ds.sizes["t_last"] == 51 and ds["W_dot"].dims == ("t",)


def test_positions_velocities_and_centroid_agree_on_every_node():
    """u2, u3 are ∂t r2, ∂t r3 and ω is ∂t θ on the nodes; R (Eq. 3.44) is the arc-length mean of r."""
    result = simulate(make_parameters("showcase", T=1.0))
    f, t = result.fields, result.t
    dt = t[1] - t[0]
    for x, v in (("r2", "u2"), ("r3", "u3"), ("theta", "omega")):
        scale = np.max(np.abs(f[v]))
        assert scale > 0, v
        np.testing.assert_allclose((f[x][2:] - f[x][:-2]) / (2 * dt), f[v][1:-1], atol=0.05 * scale, err_msg=v)
    length = result.s[-1] - result.s[0]
    for axis, name in ((2, "R2"), (3, "R3")):
        mean = np.trapezoid(f[f"r{axis}"], result.s, axis=1) / length
        np.testing.assert_allclose(result.series[name], mean, rtol=1e-12, atol=1e-12)
    assert np.ptp(result.series["R2"]) != np.ptp(result.series["R3"])  # two components, not one twice


def test_a_run_as_a_dataset_labels_every_variable_and_names_its_parameters(two_periods):
    import undulate
    from undulate.model.parameters import NUMERICS_VERSION

    result = two_periods
    ds = result.to_dataset()
    assert {"r2", "kappa", "W_dot", "U", "W_last"} <= set(ds.data_vars) and set(ds.dims) == {"t", "s", "t_last"}
    for name, var in {**ds.data_vars, **ds.coords}.items():
        assert isinstance(var.attrs.get("units"), str) and var.attrs.get("long_name"), name
    assert ds["kappa"].dims == ("t", "s") and ds["W_dot"].dims == ("t",) and ds["U"].dims == ()
    np.testing.assert_array_equal(ds["t"], result.t)
    np.testing.assert_array_equal(ds["s"], result.s)
    np.testing.assert_array_equal(ds["kappa"], result.fields["kappa"])
    # the work accumulated over the last period ends at the period's W (Eq. 3.98 against Eq. 3.73)
    assert ds["t_last"][0] == pytest.approx(1.0) and ds["t_last"][-1] == pytest.approx(2.0)
    assert float(ds["W_last"][-1]) == pytest.approx(result.W, rel=1e-12)
    assert float(ds["V_change_last"][-1]) == pytest.approx(float(ds["V_change"]), rel=1e-12)
    params = result.params
    assert (ds.attrs["A0"], ds.attrs["dt"], ds.attrs["dt_used"]) == (params.A0, params.dt, params.dt)
    assert ds.attrs["undulate_version"] == undulate.__version__ and ds.attrs["numerics_version"] == NUMERICS_VERSION
    assert ds.attrs["title"] and (ds.attrs["status"], ds.attrs["message"]) == ("ok", "")
    scalars_only = result.to_dataset(fields=False)
    assert set(scalars_only.dims) == set() and set(scalars_only.data_vars) == set(SCALAR_KEYS) - {"status", "message"}
    for name, var in scalars_only.data_vars.items():
        assert isinstance(var.attrs.get("units"), str) and var.attrs.get("long_name"), name
        assert float(var) == pytest.approx(float(ds[name]), nan_ok=True), name
    assert scalars_only.attrs["A0"] == params.A0


def test_a_converged_run_reports_its_diagnostics_and_how_it_ran(two_periods):
    result = two_periods
    scalars = result.scalars()
    assert (scalars["status"], scalars["message"], scalars["retries"]) == ("ok", "", 0) and result.retries == 0
    assert result.wall_time == scalars["wall_time_s"] > 0
    # both balances hold to round-off/discretisation, read relative to the work of the period
    last = result.t >= 1.0 - 1e-9
    residual = np.max(np.abs(result.series["power_balance"][last]))
    assert scalars["power_balance_error"] == pytest.approx(residual / scalars["W"], rel=1e-9)
    assert scalars["power_balance_error"] < 1e-6 and scalars["energy_balance_error"] < 1e-3
    imbalance = scalars["W"] + scalars["D_I"] + scalars["D_F"] - scalars["V_change"]  # Eq. 3.37
    assert scalars["energy_balance_error"] == pytest.approx(abs(imbalance) / scalars["W"], rel=1e-9)
    # the showcase wave travels tailwards (Kc > 1): the swimmer moves head first
    assert scalars["U_signed"] == scalars["U"] > 0.05


def test_the_speed_over_a_window_is_the_net_displacement_over_its_duration():
    """U* along e_S over the whole window (here two time units), signed by the head direction;
    U_pca along the path's first principal axis; a body that does not move has every speed 0."""
    from undulate.model.results import last_period_speed

    tau = np.linspace(0.0, 2.0, 401)
    t = 3.0 + tau
    # an L: along e2 for the first half, then along e3: the axis and e_S of the window are diagonal
    L = np.where(tau[:, None] <= 1.0, np.stack([tau, 0 * tau], -1), np.stack([1 + 0 * tau, tau - 1], -1))
    speeds = last_period_speed(t, L, head_direction=np.array([1.0, 0.0]))
    assert speeds["U"] == pytest.approx(np.sqrt(2) / 2, rel=1e-12)
    assert speeds["U_signed"] == speeds["U"]
    assert speeds["U_pca"] == pytest.approx(np.sqrt(2) / 2, rel=1e-3)
    backwards = last_period_speed(t, L, head_direction=np.array([-0.5, -0.2]))
    assert backwards["U_signed"] == -speeds["U"] and backwards["U"] == speeds["U"]
    # a straight path at mean speed 0.3 with a wobble of the speed that averages out over the window
    wobble = np.stack([0.3 * tau + 0.2 * np.sin(2 * np.pi * tau), 0 * tau], -1)
    straight = last_period_speed(t, wobble, head_direction=np.array([0.1, 0.0]))
    assert straight["U"] == pytest.approx(0.3, rel=1e-12) and straight["U_signed"] == straight["U"]
    assert straight["U_pca"] == pytest.approx(0.3, rel=1e-4)
    still = last_period_speed(t, np.ones((len(t), 2)), head_direction=np.array([1.0, 0.0]))
    assert still == {"U": 0.0, "U_signed": 0.0, "U_pca": 0.0}
