"""Chapter 3 analysis products against synthetic runs and sweeps with known answers.

Convergence: the synthetic sweep has ε = C Δt^k + D / N² + floor for every quantity (R, U, W)
around U = 0.1, W = 1, R = (0, −0.5); the reference has ε = 0.  Showcase: a prescribed travelling
wave swimming at U = 0.1 whose powers balance up to a known 1e-3 modulation of Ḋ.
"""

import json

import numpy as np
import pytest
import xarray as xr

from figures.synthetic_data import synthetic_convergence, synthetic_showcase
from undulate.analysis.products import chapter3 as analysis
from undulate.pipeline import catalogue

FLOOR_N = 3.0  # D of the synthetic ε: the space error D / N² is the floor of every Δt line


def _convergence(sweep, **options):
    return analysis.convergence({"convergence": sweep}, options)


def _showcase(run, **options):
    return analysis.showcase_energy({"showcase": run}, options)


def _assert_labelled(ds):
    for name, var in ds.variables.items():
        assert "long_name" in var.attrs and "units" in var.attrs, name


def test_products_are_registered_with_their_inputs():
    assert catalogue.analysis_product("convergence").compute == "undulate.analysis.products.chapter3:convergence"
    assert (
        catalogue.analysis_product("showcase_energy").compute == "undulate.analysis.products.chapter3:showcase_energy"
    )
    assert catalogue.analysis_product("convergence").inputs == {"convergence": catalogue.sweep("convergence")}


# ----------------------------------------------------------------------------------------
# convergence


def test_errors_are_the_relative_errors_of_eq_3_99():
    sweep = synthetic_convergence()
    out = _convergence(sweep)
    _assert_labelled(out)
    eps_W = sweep["W"].values - 1.0  # W = 1 + ε, W_ref = 1
    eps_U = np.abs(sweep["U"].values - 0.1) / 0.1
    for flag in (1, 0):
        mine = sweep["iterate"].values == flag
        err = out["error"].sel(iterate=flag)
        np.testing.assert_allclose(err.sel(quantity="W").values[mine], eps_W[mine], rtol=1e-9, atol=1e-15)
        np.testing.assert_allclose(err.sel(quantity="U").values[mine], eps_U[mine], rtol=1e-9, atol=1e-15)
        # |ΔR| = ε |R_ref| by construction
        np.testing.assert_allclose(err.sel(quantity="R").values[mine], eps_W[mine], rtol=1e-9, atol=1e-15)
        assert np.isnan(err.values[:, ~mine]).all()  # the other iterate value's points are not compared


def test_time_and_space_slopes_recovered():
    out = _convergence(synthetic_convergence(n_failed=3))
    for flag in (1, 0):
        o = out.sel(iterate=flag)
        # k = 1: ε ∝ Δt on the N_max line (the floor is reached only for k ≥ 2)
        assert float(o["mean_time_slope"].sel(k=1)) == pytest.approx(1.0, abs=0.05)
        np.testing.assert_allclose(o["time_slope"].sel(k=1).values, 1.0, atol=0.05)
        # space: ε ∝ N^-2 pooled over k ≥ 2, bent by the Δt floor
        assert 1.5 < float(o["mean_space_slope"]) < 2.2
        assert int(o["N_max"]) == 129 and float(o["dt_min"]) == 0.005


def test_saturation_level_is_the_space_error_floor():
    out = _convergence(synthetic_convergence())
    floor = FLOOR_N / 129**2  # D / N_max² on the time line
    for flag in (1, 0):
        sat = out["saturation"].sel(iterate=flag).values
        assert np.all((sat > floor) & (sat < 2 * floor)), sat
        assert np.all(out["saturation_n_points"].sel(iterate=flag).values >= 2)


def test_failure_counts_per_iterate():
    sweep = synthetic_convergence(n_failed=3)
    out = _convergence(sweep)
    for flag in (1, 0):
        expected = int(((sweep["status"] != "ok") & (sweep["iterate"] == flag)).sum())
        assert int(out["n_failed"].sel(iterate=flag)) == expected
        assert int(out["status_count"].sel(iterate=flag, status="diverged")) == expected
        assert int(out["n_points"].sel(iterate=flag)) == int((sweep["iterate"] == flag).sum())
    assert out["n_failed"].sum() == 3 == out["failed"].sum()
    failed = out["failed"].values.astype(bool)
    assert np.isnan(out["error"].values[:, :, failed]).all()


def test_int_status_codes_and_bool_iterate():
    sweep = synthetic_convergence(n_failed=2)
    sweep["status"] = ("point", np.where(sweep["status"].values == "ok", 0, 2))
    sweep["iterate"] = sweep["iterate"].astype(bool)
    out = _convergence(sweep)
    assert int(out["n_failed"].sum()) == 2


def test_reference_per_iterate_and_single_reference_for_both():
    out = _convergence(synthetic_convergence())
    assert out["reference_iterate"].values.tolist() == [1, 0]
    assert json.loads(out.attrs["notes_iterate_0"]) == []
    single = _convergence(synthetic_convergence(single_reference=True))
    assert single["reference_iterate"].values.tolist() == [1, 1]
    assert any("E42" in n for n in json.loads(single.attrs["notes_iterate_0"]))


def test_error_bounds_checked_on_both_lines():
    out = _convergence(synthetic_convergence(), bounds={"U": 1e-6})
    assert out["bound"].sel(quantity="U") == 1e-6 and out["bound"].sel(quantity="R") == 1e-2
    # ε ≥ D/N² = 1.8e-4 everywhere: U misses 1e-6 on every line, R meets 1e-2 at k = 3 (ε ≤ 5 Δt³ + 1.8e-4)
    assert (out["bound_met_time_line"].sel(quantity="U") == 0).all()
    assert (out["bound_met_time_line"].sel(quantity="R", k=3) == 1).all()
    # space line Δt = 0.005 holds N = 33, 65, 129; N = 258 is only the (off-line) reference
    np.testing.assert_array_equal(out["N_grid"].values, [33, 65, 129, 258])
    np.testing.assert_array_equal(out["bound_met_space_line"].values, [[0, 0, 0, np.nan]] * 2)
    relaxed = _convergence(synthetic_convergence())
    np.testing.assert_array_equal(relaxed["bound_met_space_line"].values, [[0, 1, 1, np.nan]] * 2)


def test_no_points_of_one_iterate_value():
    out = _convergence(synthetic_convergence(iterates=(1,)))
    assert int(out["n_points"].sel(iterate=0)) == 0 and int(out["reference_point"].sel(iterate=0)) == -1
    assert np.isnan(out["time_slope"].sel(iterate=0)).all()
    assert float(out["mean_time_slope"].sel(iterate=1, k=1)) == pytest.approx(1.0, abs=0.05)


def test_failed_reference_leaves_errors_undefined_but_runtimes_stand():
    sweep = synthetic_convergence()
    ref = int(np.flatnonzero(sweep["is_reference"].values & (sweep["iterate"].values == 1))[0])
    sweep["status"][ref] = "diverged"
    sweep["U"][ref] = np.nan
    out = _convergence(sweep)
    assert int(out["reference_point"].sel(iterate=1)) == -1
    assert np.isnan(out["error"].sel(iterate=1)).all() and np.isnan(out["time_slope"].sel(iterate=1)).all()
    assert any("reference" in n for n in json.loads(out.attrs["notes_iterate_1"]))
    assert int(out["reference_point"].sel(iterate=0)) >= 0  # the other reference is intact
    np.testing.assert_allclose(out["runtime_exponent"].values, -1.0, atol=1e-6)


def test_runtime_exponent_and_ratio():
    out = _convergence(synthetic_convergence(n_failed=3))
    # T_run ∝ N / Δt, × 1.6 with iteration
    np.testing.assert_allclose(out["runtime_exponent"].values, -1.0, atol=1e-6)
    assert float(out["runtime_ratio_median"]) == pytest.approx(1.6)
    assert int(out["runtime_n_failed"]) == 3
    ok = out["runtime_failed"].values == 0
    np.testing.assert_allclose(
        out["time_per_step"].values[ok], out["wall_time"].values[ok] * out["dt"].values[ok] / 5.0
    )  # T_sim default 5
    assert float(out["total_wall_time"]) == pytest.approx(np.nansum(out["wall_time"].values[ok]))


# ----------------------------------------------------------------------------------------
# showcase


def test_showcase_speed_and_transverse_velocity():
    out = _showcase(synthetic_showcase())
    _assert_labelled(out)
    assert float(out["U"]) == pytest.approx(0.1, rel=1e-6)
    assert abs(float(out["UT_mean"])) < 1e-4
    assert float(out["window_start"]) == 4.0 and float(out["window_end"]) == 5.0
    np.testing.assert_allclose(out["e_S"].values, [0.0, -1.0], atol=1e-6)  # r3 = s − U t: swims along −e3


def test_power_and_energy_balance():
    run = synthetic_showcase()
    out = _showcase(run)
    # Ḋ = −(Ẇ − V̇)(1 + 1e-3 sin 2πt): the power residual is −(Ẇ − V̇) 1e-3 sin 2πt / avg Ẇ, avg Ẇ = 1
    t = run["t"].values
    last = t >= 4.0 - 1e-9
    expected = np.abs((run["W_dot"] - run["V_dot"]).values * 1e-3 * np.sin(2 * np.pi * t))[last].max()
    assert float(out["power_residual_max"]) == pytest.approx(expected, rel=1e-6)
    assert float(out["mean_W_dot_last_period"]) == pytest.approx(1.0, rel=1e-4)
    assert float(out["energy_residual_max"]) < 1e-3
    assert float(out["W"]) == pytest.approx(1.0, rel=1e-4)
    assert abs(float(out["V_change"])) < 1e-12  # V has period 1/2
    assert out.attrs["delta_V_source"] == "V"
    assert int(out["D_monotone_decreasing"]) == 1 and float(out["D_dot_max"]) < 0


def test_energy_balance_uses_the_solver_energies_when_stored():
    run = synthetic_showcase()
    t_last = run["t"].values[run["t"].values >= 4.0 - 1e-9]
    work = t_last - t_last[0]
    run = run.assign_coords(t_last=t_last).assign(
        W_last=("t_last", work),
        D_I_last=("t_last", -0.5 * work),
        D_F_last=("t_last", -0.5 * work),
        V_change_last=("t_last", 1e-3 * work),
    )
    out = _showcase(run)
    assert out.attrs["delta_V_source"] == "solver, every time step"
    # (W + D − ΔV) / W(T) = −1e-3 W(t) / W(T), W(T) = 1
    np.testing.assert_allclose(out["energy_residual"].values, -1e-3 * work, atol=1e-15)
    assert float(out["energy_residual_final"]) == pytest.approx(-1e-3)
    np.testing.assert_array_equal(out["t_energy"].values, t_last)


def test_field_maxima():
    out = _showcase(synthetic_showcase())
    assert float(out["field_max_abs"].sel(field="kappa0")) == pytest.approx(2 * np.pi, rel=1e-3)
    assert float(out["field_max_abs"].sel(field="sigma2")) == pytest.approx(1e-4, rel=1e-3)
    assert float(out["max_strain_over_max_curvature"]) == pytest.approx(1e-4 / (2 * np.pi), rel=1e-2)


def test_nonfinite_samples_dropped_and_counted():
    run = synthetic_showcase(nan_tail=3)
    out = _showcase(run)
    assert int(out["n_dropped_samples"]) == 3 and out.sizes["t"] == run.sizes["t"] - 3
    assert any("3 time samples" in n for n in json.loads(out.attrs["sample_notes"]))
    run.attrs["status"] = "diverged"
    assert "run status: diverged" in json.loads(_showcase(run).attrs["sample_notes"])


def test_showcase_without_centreline_raises():
    with pytest.raises(ValueError, match="centreline"):
        _showcase(synthetic_showcase().drop_vars("r2"))


def test_product_writes_to_netcdf(tmp_path):
    from undulate.pipeline.products import run_analysis
    from undulate.pipeline.provenance import package_versions

    path = tmp_path / "showcase.nc"
    synthetic_showcase().to_netcdf(path)
    written = run_analysis("showcase_energy", {"showcase": path}, tmp_path / "showcase_energy.nc")
    with xr.open_dataset(tmp_path / "showcase_energy.nc") as ds:
        assert float(ds["U"]) == float(written["U"]) and ds.attrs["analysis"] == "showcase_energy"
        assert ds.attrs["versions"] == package_versions()
