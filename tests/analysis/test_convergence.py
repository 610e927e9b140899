import numpy as np
import pytest
import xarray as xr

from figures.synthetic_data import synthetic_convergence_lines
from undulate.analysis import convergence as conv


def test_power_law_fit_recovers_exponent():
    h = np.array([1e-2, 5e-3, 2e-3, 1e-3])
    fit = conv.fit_power_law(h, 3.0 * h**2.0)
    assert fit.slope == pytest.approx(2.0, abs=1e-12)
    assert fit.prefactor == pytest.approx(3.0, rel=1e-10)
    assert fit(1e-2) == pytest.approx(3e-4)


def test_power_law_fit_ignores_zero_and_nan():
    h = np.array([1e-1, 1e-2, 1e-3, 1e-4])
    e = np.array([1e-1, 1e-2, 0.0, np.nan])
    fit = conv.fit_power_law(h, e)
    assert fit.n_points == 2 and fit.slope == pytest.approx(1.0)
    assert conv.fit_power_law([1e-2], [1e-3]) is None


def test_saturation_detected_and_slope_fitted_on_power_law_part():
    h = np.array([1e-2, 5e-3, 2.5e-3, 1.25e-3, 6.25e-4, 3.125e-4])
    floor = 1e-5
    e = 10.0 * h**2
    e = np.where(e < floor, floor * np.array([1.0, 1.3, 0.8, 1.1, 0.9, 1.2]), e)
    sat = conv.detect_saturation(h, e)
    assert sat.saturated
    assert sat.level == pytest.approx(floor, rel=0.5)
    assert sat.fit is not None and sat.fit.slope == pytest.approx(2.0, abs=1e-6)
    assert not (sat.power_law & sat.plateau).any()


def test_no_saturation_on_clean_power_law():
    h = np.logspace(-1, -4, 6)
    sat = conv.detect_saturation(h, h**1.0)
    assert not sat.saturated and np.isnan(sat.level)
    assert sat.fit.slope == pytest.approx(1.0)


def test_flat_line_is_all_plateau():
    h = np.array([8e-3, 4e-3, 2e-3, 1e-3])
    sat = conv.detect_saturation(h, np.array([2e-4, 2.1e-4, 1.9e-4, 2e-4]))
    assert sat.plateau.all() and sat.fit is None
    assert sat.level == pytest.approx(2e-4, rel=0.05)


def test_relative_error_vector_and_scalar():
    assert conv.relative_error(np.array([[3.0, 4.0], [0, 5.0]]), np.array([0.0, 5.0])).tolist() == pytest.approx(
        [np.sqrt(10) / 5, 0.0]
    )
    assert conv.relative_error(1.1, 1.0) == pytest.approx(0.1)


def _ds(status, iterate=(1, 1, 0, 0), is_ref=(1, 0, 0, 0)):
    n = len(status)
    return xr.Dataset(
        {
            "U": ("point", np.array([0.1, 0.11, np.nan if status[2] not in ("ok", 0) else 0.1, 0.1])),
            "W": ("point", np.ones(n)),
            "R_final2": ("point", np.zeros(n)),
            "R_final3": ("point", -np.ones(n)),
            "status": ("point", np.array(status)),
        },
        coords={
            "dt": ("point", [1e-3, 1e-2, 1e-2, 1e-3]),
            "N": ("point", [200, 50, 50, 200]),
            "k": ("point", [3, 1, 1, 3]),
            "iterate": ("point", np.array(iterate)),
            "is_reference": ("point", np.array(is_ref).astype(bool)),
        },
    )


def test_failed_mask_strings_and_codes():
    ds = _ds(["ok", "retried", "diverged", "ok"])
    assert conv.failed_mask(ds).tolist() == [False, False, True, False]
    ds = _ds([0, 0, 2, 0])
    assert conv.failed_mask(ds).tolist() == [False, False, True, False]
    ds["status"].attrs.update(flag_values=[0, 1, 2], flag_meanings="ok retried diverged")
    assert conv.failed_mask(ds).tolist() == [False, False, True, False]


def test_select_reference_single_and_per_iterate():
    ds = _ds(["ok"] * 4)
    assert conv.select_reference(ds, True) == 0
    assert conv.select_reference(ds, False) == 0  # only one reference: used for both
    ds2 = _ds(["ok"] * 4, is_ref=(1, 0, 0, 1))
    assert conv.select_reference(ds2, False) == 3
    assert conv.select_reference(ds2, True) == 0
    ds3 = ds.drop_vars("is_reference")
    assert conv.select_reference(ds3, False) == 3  # finest run, matching iterate


def test_failed_reference_raises():
    ds = _ds(["diverged", "ok", "ok", "ok"])
    with pytest.raises(ValueError, match="reference"):
        conv.select_reference(ds, True)


def test_convergence_errors_nan_where_failed():
    ds = _ds(["ok", "ok", "diverged", "ok"])
    err = conv.convergence_errors(ds, 0)
    assert err["eps_U"].values[0] == 0
    assert err["eps_U"].values[1] == pytest.approx(0.1)
    assert np.isnan(err["eps_U"].values[2])
    assert err["failed"].values.tolist() == [False, False, True, False]


def test_retried_run_at_other_dt_counts_as_failed():
    ds = _ds(["ok", "retried", "ok", "ok"])
    ds["dt_used"] = ("point", np.array([1e-3, 5e-3, 1e-2, 1e-3]))
    assert conv.resolution_changed(ds).tolist() == [False, True, False, False]
    assert conv.failed_mask(ds)[1]
    assert not conv.failed_mask(ds, check_resolution=False)[1]


def test_the_n_fit_leaves_out_points_held_at_their_orders_dt_error():
    """Errors 5 Δt^k + 3 N^-2 with Δt_min = 2e-3: k = 2's N line stops at its Δt error 2e-5 beyond N = 250
    (Fig 3.8F's k = 2 in ε_W).  Those points measure Δt; without them the pooled N fit finds the exponent 2
    (with them 1.84, r² 0.94)."""
    from undulate.analysis.products import chapter3

    an = chapter3.convergence({"convergence": synthetic_convergence_lines(dts=(1e-2, 5e-3, 2e-3))}, {})
    fit = an.sel(iterate=1)
    assert fit["space_slope"].values == pytest.approx(2.0, abs=0.02)
    assert np.all(fit["space_fit_r2"].values > 0.99)
    # only k = 2's point at N = 500 is left out: k = 2, 3, 4, 5 at N = 125, 250, 500 less that one
    assert np.all(fit["space_fit_n_points"].values == 11)
    assert np.all(fit["space_fit_k_min"].values == 2)  # k = 2 keeps N = 125 and 250, so it is still pooled
