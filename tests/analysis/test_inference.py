import numpy as np
import pytest
import xarray as xr

from undulate.analysis.inference import crossing, monotone_fraction, transition_points, zero_error_line


def test_linear_crossing_is_exact_for_piecewise_linear_data_and_nan_without_crossing():
    x = np.array([0.0, 1.0, 2.0, 3.0])
    y = np.array([1.0, 0.8, 0.2, 0.0])
    assert crossing(x, y, 0.5) == pytest.approx(1.5)
    assert crossing(x[::-1], y[::-1], 0.5) == pytest.approx(1.5)  # order does not matter
    assert np.isnan(crossing(x, y + 2.0, 0.5))
    y_nan = np.array([1.0, np.nan, 0.2, 0.0])  # a failed point is skipped, the bracket widens
    assert crossing(x, y_nan, 0.6) == pytest.approx(2 * (1.0 - 0.6) / 0.8)


def test_logistic_crossing_recovers_the_midpoint_on_a_coarse_grid():
    x = np.linspace(-3, 1, 6)
    y = 1 / (1 + np.exp((x + 0.77) / 0.4))
    assert crossing(x, y, 0.5, method="logistic") == pytest.approx(-0.77, abs=1e-6)
    assert abs(crossing(x, y, 0.5) + 0.77) > 1e-3  # linear interpolation is only approximate here
    with pytest.raises(ValueError, match="method"):
        crossing(x, y, 0.5, method="cubic")


def _synthetic_share(log10_eta_star=3.35, slope=-1.0, target=-0.143):
    """D_I/D = 1/(1 + µ/µ_ip) whose log error log10 µ_ip − target vanishes on the line
    log10 ξ = slope·(log10 E − 5) + log10 η* − 5 (constant η = η* for slope −1)."""
    E = np.logspace(4, 6, 11)
    xi = np.logspace(-3, -1, 11)
    mu = np.logspace(-3, 1, 41)
    lE, lxi = np.log10(E)[:, None], np.log10(xi)[None, :]
    log_ip = target + lxi - (slope * (lE - 5.0) + log10_eta_star - 5.0)
    share = 1 / (1 + 10 ** (np.log10(mu)[None, None, :] - log_ip[:, :, None]))
    return xr.DataArray(share, dims=("E", "xi", "mu"), coords={"E": E, "xi": xi, "mu": mu}), log_ip


def test_transition_points_and_the_constant_eta_manifold_are_recovered():
    share, log_ip = _synthetic_share()
    found = transition_points(share)
    ok = np.isfinite(found.values)
    np.testing.assert_allclose(found.values[ok], log_ip[ok], atol=0.01)
    assert monotone_fraction(found, "xi") == 1.0
    line = zero_error_line(found + 0.143)
    assert line.slope == pytest.approx(-1.0, abs=0.01)
    assert line.log10_eta == pytest.approx(3.35, abs=0.01)
    assert line.log10_eta_spread < 0.01


def test_a_manifold_that_is_not_constant_eta_shows_in_the_slope():
    share, _ = _synthetic_share(slope=-0.8)
    line = zero_error_line(transition_points(share) + 0.143)
    assert line.slope == pytest.approx(-0.8, abs=0.02)
    assert line.slope_stderr < 0.02
    assert line.log10_eta_spread > 0.05  # ξE is not constant along the zero set
    assert monotone_fraction(xr.DataArray([1.0, 2.0, 1.5], dims="E"), "E") == pytest.approx(0.5)
