"""Regime classification, stored contour lines and regime points (undulate.analysis.regimes).

The synthetic speed field is linear in log10 a, so contourpy's linear interpolation must put the
U/Umax = 0.95 and 0.05 lines exactly where the formula does; the spread field is linear in log10 a
as well, which fixes the homogeneity line.
"""

import numpy as np
import pytest
import xarray as xr

from undulate.analysis import regimes

SLOPE = 0.16  # U/Umax = 1 − SLOPE (log10 a + 2): 0.95 at log10 a = −1.6875, 0.05 at 3.9375
X_UPPER = -2 + 0.05 / SLOPE
X_LOWER = -2 + 0.95 / SLOPE
X_HOMOGENEOUS = 1.0  # σA/Ā = 0.15 at log10 a = 1


def plane(n_a=25, n_b=13, failed=()):
    a = np.logspace(-2, 4, n_a)
    b = np.logspace(-3, 0, n_b)
    x = np.log10(a)[:, None] + 0 * np.log10(b)[None, :]
    U = 0.1 * (1 - SLOPE * (x + 2))
    status = np.zeros(U.shape, dtype=np.int8)
    for i, j in failed:
        status[i, j] = 2
        U[i, j] = 10.0  # a failed point's number must never become Umax
    sweep = xr.Dataset({"U": (("a", "b"), U), "status": (("a", "b"), status)}, coords={"a": a, "b": b})
    A_mean = 6.0 * np.ones_like(U)
    spread = 0.15 + 0.05 * (x - X_HOMOGENEOUS)
    kin = xr.Dataset({"A_mean": (("a", "b"), A_mean), "A_std": (("a", "b"), spread * A_mean)},
                     coords={"a": a, "b": b})
    return sweep, kin


def test_classify_speed_thresholds_are_inclusive_as_defined():
    codes = regimes.classify_speed([1.0, 0.95, 0.9499, 0.5, 0.0501, 0.05, 0.0, np.nan])
    assert codes.tolist() == [1, 1, 2, 2, 2, 3, 3, 0]
    with pytest.raises(ValueError):
        regimes.classify_speed([0.5], upper=0.05, lower=0.95)


def test_combined_classes_and_struggle_not_split():
    speed = np.array([1, 1, 2, 2, 3, 3, 0])
    homog = np.array([1, 2, 1, 2, 1, 2, 1])
    labels = [regimes.COMBINED_REGIMES[c] for c in regimes.combine_regimes(speed, homog)]
    assert labels == ["Ia", "Ib", "IIa", "IIb", "III", "III", "undefined"]


def test_boundary_lines_sit_where_the_linear_field_crosses_the_levels():
    sweep, kin = plane()
    ds = regimes.regime_map(sweep, kin)
    for name, x_expected in (("U_upper", X_UPPER), ("U_lower", X_LOWER), ("homogeneous", X_HOMOGENEOUS)):
        (piece,) = regimes.contour_segments(ds, name)
        np.testing.assert_allclose(piece[:, 0], x_expected, atol=1e-12)
        assert piece[:, 1].min() == pytest.approx(-3) and piece[:, 1].max() == pytest.approx(0)
        assert ds[f"{name}_x"].dims == (f"vertex_{name}",)
        assert ds[f"{name}_x"].attrs["transform"] == "log10"
    assert ds.attrs["contour_lines"].split() == ["U_upper", "U_lower", "homogeneous"]


def test_regime_codes_follow_the_speed_field():
    sweep, kin = plane()
    ds = regimes.regime_map(sweep, kin)
    x = np.log10(ds["a"].values)
    regime = ds["regime"].isel(b=0).values
    assert np.all(regime[x <= X_UPPER] == 1)
    assert np.all(regime[(x > X_UPPER) & (x < X_LOWER)] == 2)
    assert np.all(regime[x >= X_LOWER] == 3)
    combined = ds["regime_combined"].isel(b=0).values
    assert set(combined[(x > X_HOMOGENEOUS) & (x < X_LOWER)]) == {4}  # IIb
    assert set(combined[(x > X_UPPER) & (x < X_HOMOGENEOUS)]) == {3}  # IIa


def test_failed_points_are_undefined_counted_and_never_umax():
    sweep, kin = plane(failed=[(3, 2), (10, 5)])
    ds = regimes.regime_map(sweep, kin)
    assert ds.attrs["n_failed"] == 2
    assert ds["regime"].values[3, 2] == 0 and ds["regime_combined"].values[10, 5] == 0
    assert ds.attrs["U_max"] == pytest.approx(0.1)
    assert np.isnan(ds["U_rel"].values[3, 2])


def test_without_kinematics_there_are_no_subregimes():
    sweep, _ = plane()
    ds = regimes.regime_map(sweep, None)
    assert "regime_combined" not in ds and "homogeneous_x" not in ds
    with pytest.raises(ValueError):
        regimes.pick_regime_points(ds)


def test_regime_map_survives_netcdf(tmp_path):
    sweep, kin = plane()
    ds = regimes.regime_map(sweep, kin)
    ds.to_netcdf(tmp_path / "regimes.nc")
    back = xr.open_dataset(tmp_path / "regimes.nc")
    for a, b in zip(regimes.contour_segments(ds, "U_upper"), regimes.contour_segments(back, "U_upper")):
        np.testing.assert_array_equal(a, b)


def test_a_level_outside_the_field_gives_an_empty_line():
    sweep, _ = plane()
    lines = regimes.contour_lines(sweep["U"], 5.0, "none")
    assert lines["none_x"].size == 0
    ds = xr.Dataset(lines)
    assert regimes.contour_segments(ds, "none") == []


def test_regime_points_are_deep_inside_and_deterministic():
    sweep, kin = plane(n_a=31, n_b=16)
    ds = regimes.regime_map(sweep, kin)
    points = regimes.pick_regime_points(ds)
    again = regimes.pick_regime_points(ds)
    assert set(points.data_vars) == {"a", "b", "label"}
    assert points["label"].values.tolist() == ["I", "IIa", "IIb", "III"]
    xr.testing.assert_identical(points, again)
    codes = ds["regime_combined"]
    for a, b, cls in zip(points["a"].values, points["b"].values, points.attrs["classes"].split()):
        assert regimes.COMBINED_REGIMES[int(codes.sel(a=a, b=b).values)] == cls
    # IIa spans log10 a in (−1.69, 1): its deepest column is the middle one, in the middle row of b
    iia = points.sel(point=1)
    assert abs(np.log10(float(iia["a"])) - (X_UPPER + X_HOMOGENEOUS) / 2) <= 0.2 + 1e-9
    assert abs(np.log10(float(iia["b"])) + 1.5) <= 0.2 + 1e-9


def test_a_class_absent_from_the_grid_is_reported():
    sweep, kin = plane()
    kin["A_std"] = 0.0 * kin["A_std"]  # everything homogeneous: no IIb
    points = regimes.pick_regime_points(regimes.regime_map(sweep, kin))
    assert "IIb" in points.attrs["missing_classes"].split()
    assert "IIb" not in points["label"].values.tolist()
