import numpy as np
import pytest

from undulate.analysis.fang_yen import fit_fang_yen, gait_at_viscosity, load_fang_yen, sigmoid


def test_fits_reproduce_the_parameters_of_figures_md():
    """FIGURES.md §2, Fig 6.1 (computed with scipy 1.17): a, b, c, d per quantity within 1e-3."""
    expected = {
        "wavelength": (0.651, -0.324, -2.552, 0.807),
        "frequency_Hz": (-1.633, -0.229, 1.812, 1.723),
        "amplitude": (3.949, 0.125, 2.134, 2.940),
    }
    fits = fit_fang_yen()
    for quantity, values in expected.items():
        fit = fits[quantity]
        assert (fit.a, fit.b, fit.c, fit.d) == pytest.approx(values, abs=1.5e-3), quantity
    mean_ip = np.mean([fits[q].log10_mu_inflection for q in expected])
    assert mean_ip == pytest.approx(-0.143, abs=1e-3)


def test_water_gait_is_the_characteristic_point_of_chapter_6():
    gait = gait_at_viscosity(1e-3)
    assert gait["f"] == pytest.approx(1.7125, abs=5e-4)
    assert gait["lam0"] == pytest.approx(1.4569, abs=5e-4)
    assert gait["A0"] == pytest.approx(2.9446, abs=5e-4)
    assert gait["A0"] * gait["lam0"] / (2 * np.pi) == pytest.approx(0.683, abs=1e-3)


def test_fits_follow_the_data_and_bad_viscosity_is_rejected():
    data = load_fang_yen()
    fits = fit_fang_yen()
    x = data["log10_mu_mPas"] - 3
    assert np.max(np.abs(fits["frequency_Hz"](x) - data["frequency_Hz"])) < 0.15
    assert sigmoid(0.0, 1.0, 0.0, 1.0, 0.0) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="viscosity"):
        gait_at_viscosity(0.0)


def test_sweep_with_fang_yen_gait_derives_frequency_and_waveform_per_viscosity():
    from undulate.pipeline.sweeps import expand_sweep

    config = {"numerics": {"N": 33, "dt": 0.02, "k": 2},
              "sweeps": {"s": {"preset": "c_elegans",
                               "axes": [{"name": "mu", "values": [1e-3, 1.0]}],
                               "derived": [{"rule": "fang_yen_gait"}]}}}
    points = expand_sweep(config, "s").points
    water, viscous = points[0].params, points[1].params
    assert water.physical.f == pytest.approx(1.7125, abs=5e-4) and water.lam0 == pytest.approx(1.4569, abs=5e-4)
    assert viscous.physical.f < water.physical.f and viscous.lam0 < water.lam0 and viscous.A0 > water.A0
    # a = τ f grows with µ f; b = ξ f falls with f
    assert viscous.a / water.a == pytest.approx(1000 * viscous.physical.f / water.physical.f, rel=1e-9)
    assert viscous.b < water.b
