import numpy as np
import pytest

from undulate.analysis.geometric import (
    centreline,
    centreline_velocity,
    geometric_maps,
    max_transverse_velocity,
    mean_attack_angle,
    tangent_angle,
    tangent_angle_rate,
)


@pytest.mark.parametrize("lam", [1.0, 0.5, 1 / 3])
@pytest.mark.parametrize("c", [0.4, 1.0, 1.4])
def test_mean_angle_is_two_over_pi_c_for_whole_wavelengths(lam, c):
    """App. A.3: ψ̄ = (2/π)c when the body holds a whole number of wavelengths (λ = 1/n)."""
    assert mean_attack_angle(lam, c) == pytest.approx(2 / np.pi * c, rel=2e-4)
    assert np.degrees(mean_attack_angle(1.0, 1.4)) == pytest.approx(51.07, abs=0.02)


def test_lambda_ripples_the_snapshot_but_not_the_period_average():
    """At one instant ψ̄ depends on λ (the ripple of Fig A.1C); averaged over a period it is (2/π)c for
    every λ when the integration constant is dropped (Eq. A.84 as printed)."""
    snapshot = np.array([mean_attack_angle(lam, 1.0) for lam in (1.3, 1.6, 1.9)])
    assert np.ptp(snapshot) > 0.02
    averaged = np.array([mean_attack_angle(lam, 1.0, time="period") for lam in (1.3, 1.6, 1.9)])
    np.testing.assert_allclose(averaged, 2 / np.pi, rtol=1e-4)
    with_constant = np.array(
        [mean_attack_angle(lam, 1.0, time="period", integration_constant=True) for lam in (1.3, 1.6, 1.9)]
    )
    assert np.ptp(with_constant) > 0.02


def test_tangent_angle_integrates_the_curvature_wave():
    """∂sψ = κ = A sin(qs − 2πt) with A = c q, in both forms; the exact integral keeps ψ(0, t) = 0."""
    s = np.linspace(0, 1, 2001)
    lam, c, t = 0.8, 1.1, 0.37
    q = 2 * np.pi / lam
    kappa = c * q * np.sin(q * s - 2 * np.pi * t)
    for constant in (False, True):
        psi = tangent_angle(s, t, lam, c, constant)
        np.testing.assert_allclose(np.gradient(psi, s)[5:-5], kappa[5:-5], atol=2e-3)
    assert tangent_angle(0.0, t, lam, c, integration_constant=True) == pytest.approx(0.0, abs=1e-12)
    assert tangent_angle(0.0, t, lam, c) == pytest.approx(-c * np.cos(-2 * np.pi * t))


@pytest.mark.parametrize("constant", [False, True])
def test_velocity_is_the_time_derivative_of_the_centreline(constant):
    """u = ∫ ∂tψ N ds' (re-derived Eq. A.76) equals ∂t r computed by finite differences."""
    s = np.linspace(0, 1, 801)
    lam, c, t, h = 1.2, 0.9, 0.3, 1e-5
    r1, r2 = centreline(s, np.array([t - h, t + h])[:, None], lam, c, constant)
    u1, u2 = centreline_velocity(s, t, lam, c, constant)
    np.testing.assert_allclose((r1[1] - r1[0]) / (2 * h), u1, atol=1e-7)
    np.testing.assert_allclose((r2[1] - r2[0]) / (2 * h), u2, atol=1e-7)
    rate = tangent_angle_rate(s, t, lam, c, constant)
    numeric = (tangent_angle(s, t + h, lam, c, constant) - tangent_angle(s, t - h, lam, c, constant)) / (2 * h)
    np.testing.assert_allclose(rate, numeric, atol=1e-6)


def test_transverse_velocity_scales_as_c_lambda():
    """Small c: u2 ≈ −cλ[cos 2πt − cos(qs − 2πt)], so u2,max = 2cλ for λ ≤ 2; the map peaks at the corner."""
    for lam in (0.5, 1.0, 1.5, 2.0):
        assert max_transverse_velocity(lam, 0.01) == pytest.approx(2 * 0.01 * lam, rel=1e-3)
    ds = geometric_maps(np.linspace(0.5, 2.0, 7), np.linspace(0.4, 1.6, 5), [0.4, 1.2], n_s=201, n_t=16)
    corner = ds["u2_max_norm"].isel(lam=-1, c=-1)
    assert float(corner) == pytest.approx(1.0, abs=1e-3)
    assert np.corrcoef(ds["u2_max"].values.ravel(), (ds["lam"] * ds["c"]).values.ravel())[0, 1] > 0.95
    assert ds["example_psi"].shape == (2, 201)
    with pytest.raises(ValueError, match="time"):
        mean_attack_angle(1.0, 1.0, time="always")
