import numpy as np
import pytest
import xarray as xr

from undulate.analysis.drag_fit import fit_drag_ratio, model_at_viscosities, physical_speed_mm_s, speed_at_kc


def _model(kc, mu):
    """A smooth speed model U(Kc, µ) in mm/s: grows with Kc, falls at high µ."""
    return 0.1 * kc[:, None] ** 0.8 / (1 + (mu[None, :] / 0.3) ** 1.5)


def test_physical_speed_is_u_star_f_L0_in_mm_per_second():
    assert physical_speed_mm_s(0.1, 2.0, 1e-3) == pytest.approx(0.2)  # 0.1 L0/period · 2 Hz · 1 mm
    U = xr.DataArray([0.1, 0.2], dims="mu")
    assert physical_speed_mm_s(U, 1.0, 1.13e-3).dims == ("mu",)


def test_the_fit_recovers_kc_and_its_range_narrows_with_less_noise():
    kc = np.arange(1.5, 5.01, 0.25)
    mu = np.logspace(-3, 1, 21)
    speed = xr.DataArray(_model(kc, mu), dims=("Kc", "mu"), coords={"Kc": kc, "mu": mu})
    mu_data = np.logspace(-3, -0.2, 16)
    truth = _model(np.array([3.4]), mu_data)[0]
    noise = np.random.default_rng(3).normal(size=mu_data.size)
    model = model_at_viscosities(speed, mu_data).values
    loud = fit_drag_ratio(kc, model, truth + 0.02 * noise)
    quiet = fit_drag_ratio(kc, model, truth + 0.002 * noise)
    assert quiet.kc_best == pytest.approx(3.4, abs=0.02)
    assert loud.kc_low < 3.4 < loud.kc_high
    assert (quiet.kc_high - quiet.kc_low) < 0.2 * (loud.kc_high - loud.kc_low)
    assert loud.n_data == 16 and not loud.at_boundary
    np.testing.assert_allclose(quiet.residuals, speed_at_kc(kc, model, quiet.kc_best) - truth - 0.002 * noise)


def test_data_outside_the_simulated_viscosities_are_left_out_not_extrapolated():
    kc = np.array([1.0, 2.0, 3.0, 4.0])
    mu = np.logspace(-3, 0, 7)
    speed = xr.DataArray(_model(kc, mu), dims=("Kc", "mu"), coords={"Kc": kc, "mu": mu})
    model = model_at_viscosities(speed, np.array([0.97e-3, 1e-2, 30.0])).values
    assert np.isfinite(model[:, 0]).all()  # 0.013 decades below the grid: the edge value
    np.testing.assert_allclose(model[:, 0], speed.values[:, 0])
    assert np.isnan(model[:, 2]).all()
    fit = fit_drag_ratio(kc, model, np.array([0.1, 0.12, 0.05]))
    assert fit.n_data == 2 and np.isnan(fit.residuals[2])
    edge = fit_drag_ratio(kc, model[:, :2], 10 * _model(np.array([6.0]), np.array([0.97e-3, 1e-2]))[0])
    assert edge.at_boundary and edge.range_clipped
