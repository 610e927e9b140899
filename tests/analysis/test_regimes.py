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
    kin = xr.Dataset({"A_mean": (("a", "b"), A_mean), "A_std": (("a", "b"), spread * A_mean)}, coords={"a": a, "b": b})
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


# ---------------------------------------------------------------- the parts, one by one


def test_usable_keeps_finite_values_of_valid_points_only():
    ds = xr.Dataset(
        {"U": ("p", [1.0, 2.0, np.nan, 4.0, 5.0]), "status": ("p", np.array([0, 1, 0, 2, 3], dtype=np.int8))}
    )
    np.testing.assert_array_equal(regimes.usable(ds, "U").values, [1.0, 2.0, np.nan, np.nan, np.nan])
    bare = xr.Dataset({"U": ("p", np.array([1, 2], dtype=np.int64))})  # no status: finite is enough
    out = regimes.usable(bare, "U")
    assert out.dtype == float and out.values.tolist() == [1.0, 2.0]


def test_plot_coordinate_is_log10_for_log_axes_only():
    np.testing.assert_allclose(regimes.plot_coordinate([0.01, 1, 1000], log=True), [-2, 0, 3])
    assert regimes.plot_coordinate([-1, 0, 2], log=False).tolist() == [-1.0, 0.0, 2.0]
    for bad in ([1.0, 0.0], [-1.0]):
        with pytest.raises(ValueError, match="positive"):
            regimes.plot_coordinate(bad, log=True)


@pytest.mark.parametrize("upper, lower", [(0.95, 0.0), (0.5, 0.5), (0.4, 0.6), (1.01, 0.05), (0.95, -0.1)])
def test_classify_speed_refuses_thresholds_out_of_order(upper, lower):
    with pytest.raises(ValueError, match=f"lower={lower}, upper={upper}"):
        regimes.classify_speed([0.5], upper=upper, lower=lower)


def test_classify_speed_with_other_thresholds():
    codes = regimes.classify_speed([1.0, 0.99, 0.8, 0.2, 0.1], upper=1.0, lower=0.2)
    assert codes.tolist() == [1, 2, 2, 3, 3] and codes.dtype == np.int8


def test_classify_homogeneity_is_inclusive_at_the_threshold():
    codes = regimes.classify_homogeneity([0.0, 0.15, 0.1501, 2.0, np.nan, np.inf])
    assert codes.tolist() == [1, 1, 2, 2, 0, 0] and codes.dtype == np.int8
    assert regimes.classify_homogeneity([0.25, 0.35], threshold=0.3).tolist() == [1, 2]


def test_struggle_needs_a_defined_homogeneity_and_undefined_speed_stays_undefined():
    out = regimes.combine_regimes(np.array([3, 3, 0, 0, 1]), np.array([0, 2, 1, 2, 0]))
    assert out.tolist() == [0, 5, 0, 0, 0] and out.dtype == np.int8
    assert regimes.COMBINED_REGIMES == {0: "undefined", 1: "Ia", 2: "Ib", 3: "IIa", 4: "IIb", 5: "III"}


def test_regime_map_flags_attributes_and_the_place_of_the_maximum():
    sweep, kin = plane()
    sweep["U"][4, 7] = 0.2  # the maximum, at a known point
    ds = regimes.regime_map(sweep, kin)
    for variable, mapping in (
        ("regime", regimes.REGIMES),
        ("homogeneity", regimes.SUBREGIMES),
        ("regime_combined", regimes.COMBINED_REGIMES),
    ):
        attrs = ds[variable].attrs
        assert attrs["flag_values"].tolist() == sorted(mapping) and attrs["units"] == "1"
        assert attrs["flag_meanings"].split() == [mapping[c] for c in sorted(mapping)]
        assert ds[variable].dims == ("a", "b")
    assert ds.attrs["U_max"] == 0.2
    assert ds.attrs["U_max_at_x"] == sweep.a.values[4] and ds.attrs["U_max_at_y"] == sweep.b.values[7]
    assert ds["U_rel"].values[4, 7] == 1.0 and float(ds["U_rel"].max()) == 1.0
    assert (ds.attrs["upper"], ds.attrs["lower"], ds.attrs["homogeneity_threshold"]) == (0.95, 0.05, 0.15)
    assert ds.attrs["n_points"] == 25 * 13 and ds.attrs["n_failed"] == 0 and ds.attrs["has_subregimes"] == 1
    assert (ds.attrs["x"], ds.attrs["y"], ds.attrs["x_transform"], ds.attrs["y_transform"]) == (
        "a",
        "b",
        "log10",
        "log10",
    )
    np.testing.assert_allclose(ds["sigma_A_rel"].values, kin["A_std"].values / kin["A_mean"].values)
    assert all(ds[v].attrs.get("long_name") for v in ds.data_vars)


def test_regime_map_of_a_transposed_sweep_and_of_one_that_failed_everywhere():
    sweep, kin = plane()
    flipped = regimes.regime_map(sweep.transpose("b", "a"), kin.transpose("b", "a"))
    xr.testing.assert_identical(flipped, regimes.regime_map(sweep, kin))
    dead = sweep.assign(status=sweep.status * 0 + 3)
    with pytest.raises(ValueError, match="every point failed"):
        regimes.regime_map(dead, kin)
    failed = regimes.regime_map(sweep.assign(status=sweep.status.where(sweep.a > 0.05, 2)), kin)
    assert failed.attrs["n_failed"] == 3 * 13 and np.isnan(failed["sigma_A_rel"].values[:3]).all()


def test_contour_lines_carry_what_they_are_and_keep_pieces_apart():
    a = np.linspace(0.0, 4.0, 41)
    b = np.linspace(0.0, 1.0, 11)
    bump = np.exp(-((a[:, None] - 2.0) ** 2) / 0.5) + 0 * b[None, :]  # crosses 0.5 twice: two pieces
    field = xr.DataArray(bump, dims=("a", "b"), coords={"a": a, "b": b}, name="bump")
    lines = regimes.contour_lines(field, 0.5, "half", log_x=False, log_y=False, long_name="half height")
    x_attrs = lines["half_x"].attrs
    assert (x_attrs["field"], x_attrs["level"], x_attrs["coordinate"], x_attrs["transform"]) == (
        "bump",
        0.5,
        "a",
        "linear",
    )
    assert lines["half_y"].attrs["coordinate"] == "b" and lines["half_x"].attrs["long_name"].startswith("half height")
    assert lines["half_segment"].dtype == np.int32 and set(lines["half_segment"].values) == {0, 1}
    pieces = regimes.contour_segments(xr.Dataset(lines), "half")
    crossing = np.sqrt(0.5 * np.log(2.0))
    assert sorted(round(float(np.mean(p[:, 0])), 2) for p in pieces) == [round(2 - crossing, 2), round(2 + crossing, 2)]
    assert all(p.shape[1] == 2 and np.ptp(p[:, 1]) == pytest.approx(1.0) for p in pieces)


def test_contour_lines_skip_masked_cells_and_tiny_fields():
    sweep, _ = plane()
    masked = sweep["U"].where(sweep.a > 1.0)  # the upper line lies in the masked part
    assert regimes.contour_lines(masked, 0.095, "gone")["gone_x"].size == 0
    tiny = sweep["U"].isel(a=slice(0, 1), b=slice(0, 3))  # three values: no cell to contour
    assert regimes.contour_lines(tiny, float(tiny.mean()), "t", log_x=True)["t_x"].size == 0
    with pytest.raises(KeyError, match="no stored contour line 'nope'"):
        regimes.contour_segments(xr.Dataset(attrs={"contour_lines": "U_upper"}), "nope")


def test_regime_points_with_and_without_the_grid_edge_as_a_boundary():
    sweep, kin = plane(n_a=31, n_b=16)  # log10 a = -2, -1.8, ..., 4: IIb spans 1.2 ... 3.8
    ds = regimes.regime_map(sweep, kin)
    inner = regimes.pick_regime_points(ds, classes=(("IIb", "IIb"),))
    free = regimes.pick_regime_points(ds, classes=(("IIb", "IIb"),), edge_is_boundary=False)
    # without the edge every b is as deep: the tie goes to the first row; 1.4 decades from IIa and III
    assert float(free["b"][0]) == ds.b.values[0] and "grid edge" not in free.attrs["selection"]
    assert free.attrs["distance_decades"][0] == pytest.approx(1.4, abs=1e-9)
    assert np.log10(float(free["a"][0])) == pytest.approx(2.4, abs=1e-9)
    # with it the point moves off the edge rows, to the middle of b
    assert ds.b.values[2] < float(inner["b"][0]) < ds.b.values[-3] and "from the grid edge" in inner.attrs["selection"]
    assert inner.attrs["distance_decades"][0] <= free.attrs["distance_decades"][0] + 1e-9
    assert inner.attrs["classes"] == "IIb" and inner.attrs["missing_classes"] == ""
    assert inner["a"].attrs["units"] == "1" and inner["label"].values.tolist() == ["IIb"]


def test_a_single_class_grid_picks_its_first_point_without_the_edge():
    sweep, kin = plane(n_a=5, n_b=4)
    ds = regimes.regime_map(sweep.assign(U=sweep.U * 0 + 0.1), kin.assign(A_std=kin.A_std * 0))  # all Ia
    points = regimes.pick_regime_points(ds, edge_is_boundary=False)
    assert points["label"].values.tolist() == ["I"] and np.isinf(points.attrs["distance_decades"][0])
    assert (float(points["a"][0]), float(points["b"][0])) == (ds.a.values[0], ds.b.values[0])  # ties: first point
    assert points.attrs["missing_classes"].split() == ["IIa", "IIb", "III"]


def test_contour_lines_default_to_log_axes_and_keep_a_two_vertex_line():
    a, b = np.array([1.0, 10.0]), np.array([0.1, 1.0])
    field = xr.DataArray([[0.0, 0.0], [1.0, 1.0]], dims=("a", "b"), coords={"a": a, "b": b}, name="f")
    lines = regimes.contour_lines(field, 0.5, "mid", long_name="half")  # 2 x 2 values: one straight piece
    assert lines["mid_x"].attrs["transform"] == "log10" and lines["mid_y"].attrs["transform"] == "log10"
    np.testing.assert_allclose(lines["mid_x"].values, [0.5, 0.5])
    np.testing.assert_allclose(sorted(lines["mid_y"].values), [-1.0, 0.0])
    assert lines["mid_segment"].values.tolist() == [0, 0]
    for part in ("x", "y", "segment"):
        assert lines[f"mid_{part}"].attrs["long_name"].startswith("half: ")
    empty = regimes.contour_lines(field, 2.0, "none")
    assert empty["none_segment"].dtype == np.int32 and empty["none_x"].attrs["long_name"].startswith("none: ")


def test_a_missing_line_lists_what_is_stored():
    with pytest.raises(KeyError, match=r"no stored contour line 'nope'; stored: U_upper U_lower"):
        regimes.contour_segments(xr.Dataset(attrs={"contour_lines": "U_upper U_lower"}), "nope")
    with pytest.raises(KeyError, match=r"stored: \"$"):
        regimes.contour_segments(xr.Dataset(), "nope")


def test_regime_map_passes_its_thresholds_names_and_axes_on():
    sweep, kin = plane()
    renamed = {"a": "mu", "b": "f"}
    sweep, kin = sweep.rename(renamed), kin.rename(renamed)
    ds = regimes.regime_map(sweep, kin, lower=0.3, homogeneity=0.1, x="mu", y="f", log_x=True, log_y=False)
    x = np.log10(ds["mu"].values)
    assert np.all(ds["regime"].isel(f=0).values[ds["U_rel"].isel(f=0).values <= 0.3] == 3)
    assert np.all(ds["homogeneity"].isel(f=0).values[(ds["sigma_A_rel"].isel(f=0).values > 0.1)] == 2)
    (lower,) = regimes.contour_segments(ds, "U_lower")
    np.testing.assert_allclose(lower[:, 0], -2 + 0.7 / SLOPE, atol=1e-12)  # U/Umax = 0.3
    assert lower[:, 1].min() == pytest.approx(ds["f"].values.min())  # linear f axis
    (homogeneous,) = regimes.contour_segments(ds, "homogeneous")
    np.testing.assert_allclose(homogeneous[:, 0], X_HOMOGENEOUS - 1.0, atol=1e-12)  # σA/Ā = 0.1
    assert ds["U_lower_x"].attrs["coordinate"] == "mu" and ds["U_lower_y"].attrs["coordinate"] == "f"
    assert ds["U_lower_y"].attrs["transform"] == "linear" and ds["U_lower_x"].attrs["transform"] == "log10"
    assert ds["U_lower_x"].attrs["long_name"].startswith("U/Umax = 0.3 (regime II | III)")
    assert ds["homogeneous_x"].attrs["long_name"].startswith("σA/Ā = 0.1")
    assert (ds.attrs["x"], ds.attrs["y"], ds.attrs["x_transform"], ds.attrs["y_transform"]) == (
        "mu",
        "f",
        "log10",
        "linear",
    )
    assert "III: U/Umax <= lower" in ds.attrs["regime_definition"]
    assert x.size == 25 and all(ds[v].attrs["units"] == "1" for v in ("U", "U_rel", "sigma_A_rel"))
    assert all(ds[v].attrs["flag_values"].dtype == np.int8 for v in ("regime", "homogeneity", "regime_combined"))
    linear = regimes.regime_map(sweep, kin, x="mu", y="f", log_x=False, log_y=False)
    assert linear.attrs["x_transform"] == "linear" and linear["U_upper_x"].attrs["transform"] == "linear"


def test_regime_points_read_names_and_transforms_from_the_map_or_default_to_log_a_b():
    sweep, kin = plane(n_a=31, n_b=16)
    ds = regimes.regime_map(sweep, kin)
    points = regimes.pick_regime_points(ds)
    bare = ds.copy()
    for key in ("x", "y", "x_transform", "y_transform"):
        del bare.attrs[key]
    xr.testing.assert_identical(regimes.pick_regime_points(bare), points)  # the defaults: log10 a, log10 b
    renamed = regimes.regime_map(sweep.rename(a="mu", b="f"), kin.rename(a="mu", b="f"), x="mu", y="f")
    named = regimes.pick_regime_points(renamed)
    assert set(named.data_vars) == {"mu", "f", "label"}
    np.testing.assert_array_equal(named["mu"].values, points["a"].values)
    assert points["label"].dtype == object and points.point.values.tolist() == [0, 1, 2, 3] and "point" in points.coords
    with pytest.raises(ValueError, match="no sub-regimes"):
        regimes.pick_regime_points(regimes.regime_map(sweep, None))


def test_the_grid_edge_lies_half_a_cell_beyond_the_outermost_points():
    sweep, kin = plane(n_a=5, n_b=3)  # log10 a = -2, -0.5, 1, 2.5, 4 (1.5 apart); log10 b = -3, -1.5, 0
    one_class = regimes.regime_map(sweep.assign(U=sweep.U * 0 + 0.1), kin.assign(A_std=kin.A_std * 0))
    point = regimes.pick_regime_points(one_class, classes=(("Ia", "I"),))
    # the middle point is 2 cells + half a cell from the a edges, 1 cell + half from the b edges
    assert point.attrs["distance_decades"][0] == pytest.approx(1.5 + 0.75)
    assert (np.log10(float(point["a"][0])), np.log10(float(point["b"][0]))) == pytest.approx((-0.5, -1.5))
    column = regimes.regime_map(
        sweep.isel(a=[0]).assign(U=sweep.U.isel(a=[0]) * 0 + 0.1),
        kin.isel(a=[0]).assign(A_std=kin.A_std.isel(a=[0]) * 0),
    )
    single = regimes.pick_regime_points(column, classes=(("Ia", "I"),))
    assert single.attrs["distance_decades"][0] == pytest.approx(0.5)  # one column: half a unit on either side
    row = regimes.regime_map(
        sweep.isel(b=[1]).assign(U=sweep.U.isel(b=[1]) * 0 + 0.1),
        kin.isel(b=[1]).assign(A_std=kin.A_std.isel(b=[1]) * 0),
    )
    assert regimes.pick_regime_points(row, classes=(("Ia", "I"),)).attrs["distance_decades"][0] == pytest.approx(0.5)


def test_plot_coordinates_are_floats_and_regime_points_follow_a_linear_map():
    assert regimes.plot_coordinate([1, 2], log=False).dtype == float
    sweep, kin = plane(n_a=31, n_b=16)
    linear = regimes.regime_map(sweep, kin, log_x=False, log_y=False)
    points = regimes.pick_regime_points(linear, classes=(("IIb", "IIb"),), edge_is_boundary=False)
    # in linear a the IIb columns (a = 10^1.2 ... 10^3.8) are deepest far from IIa, next to III at a = 10^4
    x_iia = linear.a.values[linear["regime_combined"].isel(b=0).values == 3].max()
    x_iii = linear.a.values[-1]
    assert points.attrs["distance_decades"][0] == pytest.approx(
        max(min(a - x_iia, x_iii - a) for a in linear.a.values[linear["regime_combined"].isel(b=0).values == 4])
    )


def test_a_two_point_axis_puts_the_edge_half_its_spacing_away():
    sweep, kin = plane(n_a=2, n_b=2)  # log10 a = -2, 4; log10 b = -3, 0
    flat = regimes.regime_map(sweep.assign(U=sweep.U * 0 + 0.1), kin.assign(A_std=kin.A_std * 0))
    point = regimes.pick_regime_points(flat, classes=(("Ia", "I"),))
    assert point.attrs["distance_decades"][0] == pytest.approx(1.5)  # half of the 3 decades of b
