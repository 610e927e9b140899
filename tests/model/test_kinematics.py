import numpy as np
import pytest
import xarray as xr

from undulate.model import kinematics as kin


def _dataset(r2, r3, t, s):
    return xr.Dataset({"r2": (("t", "s"), r2), "r3": (("t", "s"), r3)}, coords={"t": t, "s": s})


def test_centroid_of_straight_rod():
    s = np.linspace(0, 1, 51)
    R = kin.centroid(0.3 + 0 * s, s, s)
    assert np.allclose(R, [0.3, 0.5])


def test_centroid_nonuniform_mesh_uses_trapezoid():
    s = np.concatenate([np.linspace(0, 0.5, 40), np.linspace(0.5, 1, 5)[1:]])
    R = kin.centroid(s**1, 0 * s, s)  # linear: trapezoid is exact
    assert R[0] == pytest.approx(0.5, abs=1e-12)
    # an arithmetic node mean would be biased toward the dense half
    assert abs(s.mean() - 0.5) > 0.05


def test_rigid_translation_speed_and_directions():
    t = np.linspace(0, 3, 301)
    s = np.linspace(0, 1, 21)
    v = np.array([0.06, -0.08])  # |v| = 0.1
    r2 = 0.0 + v[0] * t[:, None] + 0 * s
    r3 = s[None, :] + v[1] * t[:, None]
    k = kin.from_dataset(_dataset(r2, r3, t, s))
    assert k.U == pytest.approx(0.1, rel=1e-10)
    assert np.allclose(k.U_t, 0.1)
    assert np.allclose(k.e_S, v / 0.1)
    assert np.allclose(k.e_S_pca, v / 0.1)
    assert k.e_T @ k.e_S == pytest.approx(0.0, abs=1e-14)
    assert np.linalg.norm(k.e_T) == pytest.approx(1.0)
    assert np.allclose(k.UT_t, 0.0, atol=1e-12)
    assert k.window == (2.0, 3.0)
    assert np.allclose(k.midpoint[:, 1], 0.5 + v[1] * t)


def test_transverse_direction_is_e1_cross_eS():
    for ang in np.linspace(0, 2 * np.pi, 7):
        e_S = np.array([np.cos(ang), np.sin(ang)])
        e_T = kin.transverse_direction(e_S)
        # e1 x (a e2 + b e3) = a e3 - b e2
        assert np.allclose(e_T, [-e_S[1], e_S[0]])
        assert e_T @ e_S == pytest.approx(0.0, abs=1e-15)


def test_wobbling_centroid_mean_transverse_velocity_zero():
    t = np.linspace(0, 5, 501)
    s = np.linspace(0, 1, 11)
    U, a = 0.1, 0.01
    R2 = a * np.sin(2 * np.pi * t)
    R3 = 0.5 - U * t + 0.002 * np.sin(4 * np.pi * t)
    r2 = R2[:, None] + 0 * s
    r3 = R3[:, None] + (s - 0.5)[None, :]
    k = kin.from_dataset(_dataset(r2, r3, t, s))
    assert np.allclose(k.e_S, [0, -1], atol=1e-12)
    assert k.U == pytest.approx(U, rel=1e-3)
    assert kin.time_average(t, k.UT_t, 4, 5) == pytest.approx(0.0, abs=1e-4)
    assert np.max(np.abs(k.UT_t)) == pytest.approx(2 * np.pi * a, rel=1e-2)
    # transverse velocity field: e_T . u of a rod moving with dR/dt
    u2 = np.gradient(r2, t, axis=0)
    u3 = np.gradient(r3, t, axis=0)
    assert np.allclose(k.transverse_velocity(u2, u3)[:, 0], -k.e_S[1] * u2[:, 0] + k.e_S[0] * u3[:, 0])


def test_zero_displacement_raises():
    t = np.linspace(0, 2, 21)
    R = np.zeros((21, 2))
    with pytest.raises(ValueError):
        kin.swimming_direction(t, R)


def test_interpolate_in_s():
    s = np.linspace(0, 1, 100)
    f = 2 * s + 1
    assert kin.interpolate_in_s(f, s, 0.5) == pytest.approx(2.0)
