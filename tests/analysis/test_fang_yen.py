import numpy as np
import pytest

from undulate.analysis.experiments import DATA_DIR, load_fang_yen
from undulate.analysis.fang_yen import (
    fit_fang_yen,
    fit_sigmoid,
    fits_dataset,
    gait_at_viscosity,
    mean_log10_inflection,
    sigmoid,
)


def test_fits_reproduce_the_parameters_of_figures_md():
    """Eq. 6.1 fits of the Fang-Yen data (computed with scipy 1.17, docs/CHOICES.md Chapter 6): a, b, c, d per quantity within 1e-3."""
    expected = {
        "wavelength": (0.651, -0.324, -2.552, 0.807),
        "frequency": (-1.633, -0.229, 1.812, 1.723),
        "amplitude": (3.949, 0.125, 2.134, 2.940),
    }
    fits = fit_fang_yen()
    for quantity, values in expected.items():
        assert fits[quantity].params == pytest.approx(values, abs=1e-3), quantity
    assert mean_log10_inflection(fits) == pytest.approx(-0.143, abs=1e-3)


def test_water_gait_is_the_characteristic_point_of_chapter_6():
    gait = gait_at_viscosity(1e-3)
    assert gait["f"] == pytest.approx(1.7125, abs=5e-4)
    assert gait["lam0"] == pytest.approx(1.4569, abs=5e-4)
    assert gait["A0"] == pytest.approx(2.9446, abs=5e-4)
    assert gait["A0"] * gait["lam0"] / (2 * np.pi) == pytest.approx(0.683, abs=1e-3)


def test_fits_follow_the_data_and_bad_viscosity_is_rejected():
    data = load_fang_yen()
    fits = fit_fang_yen()
    x = data["log10_mu"].values
    assert np.max(np.abs(fits["frequency"](x) - data["frequency"].values)) < 0.15
    assert sigmoid(0.0, 1.0, 0.0, 1.0, 0.0) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="viscosity"):
        gait_at_viscosity(0.0)


def test_standard_errors_come_from_the_covariance_and_shrink_with_less_noise():
    """A noisy sigmoid: the fit recovers the parameters within a few standard errors, and the
    errors scale with the noise (absolute_sigma=False uses the residual variance)."""
    rng = np.random.default_rng(1)
    x = np.linspace(-3, 2, 40)
    truth = (2.0, -0.5, 2.5, 1.0)
    clean = sigmoid(x, *truth)
    noise = rng.normal(size=x.size)
    loud = fit_sigmoid("y", x, clean + 0.05 * noise, seed=(1.5, 0.0, 2.0, 1.0))
    quiet = fit_sigmoid("y", x, clean + 0.005 * noise, seed=(1.5, 0.0, 2.0, 1.0))
    cov = np.asarray(loud.covariance)
    np.testing.assert_allclose(cov, cov.T)
    assert np.all(np.abs(np.array(loud.params) - truth) < 4 * np.array(loud.stderr))
    np.testing.assert_allclose(np.array(quiet.stderr) / np.array(loud.stderr), 0.1, rtol=0.05)


def test_fits_dataset_carries_parameters_errors_and_the_inflection(tmp_path):
    copy = tmp_path / "fy.csv"
    copy.write_text((DATA_DIR / "fang_yen_2010.csv").read_text())
    fits = fit_fang_yen(copy)  # an explicit path gives the same fit as the repository file
    assert fits["amplitude"].params == pytest.approx(fit_fang_yen()["amplitude"].params)
    ds = fits_dataset(load_fang_yen(copy), fits, np.linspace(-3.5, 1.7, 50))
    assert float(ds["log10_mu_ip_mean"]) == pytest.approx(-0.143, abs=1e-3)
    assert float(ds["mu_ip_mean"]) == pytest.approx(10**-0.1427, rel=1e-3)
    assert np.all(ds["stderr"].values > 0)
    # the fitted frequency at µ̄_ip lies between the water and high-viscosity plateaus
    assert 0.1 < float(ds["f_at_mu_ip_mean"]) < 1.72
    for name, var in ds.variables.items():
        if name not in ds.dims:
            assert "long_name" in var.attrs and "units" in var.attrs, name


def test_sweep_with_fang_yen_gait_derives_frequency_and_waveform_per_viscosity():
    from undulate.pipeline.sweeps import expand_sweep

    config = {
        "numerics": {"N": 33, "dt": 0.02, "k": 2},
        "sweeps": {
            "s": {
                "preset": "c_elegans",
                "axes": [{"name": "mu", "values": [1e-3, 1.0]}],
                "derived": [{"rule": "fang_yen_gait"}],
            }
        },
    }
    points = expand_sweep(config, "s").points
    water, viscous = points[0].params, points[1].params
    assert water.physical.f == pytest.approx(1.7125, abs=5e-4) and water.lam0 == pytest.approx(1.4569, abs=5e-4)
    assert viscous.physical.f < water.physical.f and viscous.lam0 < water.lam0 and viscous.A0 > water.A0
    # a = τ f grows with µ f; b = ξ f falls with f
    assert viscous.a / water.a == pytest.approx(1000 * viscous.physical.f / water.physical.f, rel=1e-9)
    assert viscous.b < water.b
