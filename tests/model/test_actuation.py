import numpy as np
import pytest

from undulate.model.actuation import body_wave, mask, preferred_curvature, ramp
from undulate.model.parameters import make_parameters


def test_mask_vanishes_at_the_ends_and_is_one_mid_body():
    s = np.array([0.0, 0.05, 0.5, 0.95, 1.0])
    m = mask(s)
    assert m[0] == pytest.approx(1 / (1 + np.exp(5)), rel=1e-6)  # 0.0067 (docs/CHOICES.md E4)
    assert m[1] == pytest.approx(0.5, abs=1e-6) and m[3] == pytest.approx(0.5, abs=1e-6)
    assert m[2] == pytest.approx(1.0, abs=1e-12)


def test_ramp_and_travelling_wave():
    assert ramp(0.5) == pytest.approx(0.5)
    assert ramp(5.0) == pytest.approx(1.0)
    p = make_parameters(A0=3.0, lam0=1.0, ramp=False)
    s = np.linspace(0.3, 0.8, 6)
    # a wave travelling toward +s: κ0(s, t) = κ0(s − λ0 f t, 0)
    np.testing.assert_allclose(preferred_curvature(p, s, 0.1), preferred_curvature(p, s - 0.1, 0.0), atol=1e-5)
    assert np.max(np.abs(preferred_curvature(p, np.linspace(0, 1, 1001), 0.3))) == pytest.approx(3.0, rel=1e-3)


def test_body_wave_is_unit_length_and_deeper_for_larger_c0():
    x1, y1 = body_wave(0.4)
    x2, y2 = body_wave(1.6)
    length = np.sum(np.hypot(np.diff(x2), np.diff(y2)))
    assert length == pytest.approx(1.0, rel=1e-4)
    assert np.ptp(x2) > np.ptp(x1)
