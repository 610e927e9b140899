"""Optima of speed and cost (undulate.analysis.optima) on analytic surfaces with known optima."""

import math

import numpy as np
import pytest
import xarray as xr

from undulate.analysis import optima

LAM0 = np.round(np.arange(0.5, 2.0001, 0.1), 10)
C0 = np.round(np.arange(0.4, 1.6001, 0.1), 10)
LAM_STAR, C_STAR = 1.13, 1.40  # off-grid optimum (the thesis's µ0 values, Fig 5.5A)


def speed_surface(lam, c, depth=1.0):
    """U = 1 − depth·[((λ−λ*)/0.5)² + ((c−c*)/0.6)²]: a bicubic spline reproduces it exactly."""
    return 1.0 - depth * (((lam - LAM_STAR) / 0.5) ** 2 + ((c - C_STAR) / 0.6) ** 2)


def grid_dataset(U_fn, W_fn, extra=None, lam=LAM0, c=C0):
    L, C = np.meshgrid(lam, c, indexing="ij")
    data = {"U": (("lam0", "c0"), U_fn(L, C)), "W": (("lam0", "c0"), W_fn(L, C))}
    for name, fn in (extra or {}).items():
        data[name] = (("lam0", "c0"), fn(L, C))
    return xr.Dataset(data, coords={"lam0": lam, "c0": c})


def surface_of(ds, **kw):
    return optima.ShapeSurface(ds.lam0.values, ds.c0.values, {v: ds[v].values for v in ds.data_vars}, **kw)


def test_fastest_recovers_off_grid_maximum():
    ds = grid_dataset(speed_surface, lambda L, C: C**2)
    top = surface_of(ds).fastest()
    assert top["x"] == pytest.approx(LAM_STAR, abs=1e-5)
    assert top["y"] == pytest.approx(C_STAR, abs=1e-5)
    assert top["U"] == pytest.approx(1.0, abs=1e-9)
    # the grid argmax alone would be off by up to half a grid step
    i, j = np.unravel_index(np.argmax(ds.U.values), ds.U.shape)
    assert abs(LAM0[i] - LAM_STAR) > 1e-3


def test_optimal_on_level_is_lowest_point_of_the_ellipse():
    # W = c: on the ellipse U/Umax = ℓ the cheapest point is its bottom, c = c* − 0.6 √(1 − ℓ), λ = λ*
    ds = grid_dataset(speed_surface, lambda L, C: C)
    surface = surface_of(ds)
    for level in (0.3, 0.6, 0.9):
        opt = surface.optimal_on_level(level, 1.0)
        assert opt["reason"] == ""
        assert opt["x"] == pytest.approx(LAM_STAR, abs=2e-3)
        assert opt["y"] == pytest.approx(C_STAR - 0.6 * math.sqrt(1 - level), abs=1e-4)
        assert float(surface("U", opt["x"], opt["y"])) == pytest.approx(level, abs=1e-4)


def test_optimal_on_level_matches_a_dense_search_for_a_tilted_cost():
    ds = grid_dataset(speed_surface, lambda L, C: C**2 + 0.4 * L)
    level = 0.5
    opt = surface_of(ds).optimal_on_level(level, 1.0)
    # independent reference: the ellipse parametrised analytically, sampled densely
    t = np.linspace(0, 2 * np.pi, 400001)
    r = math.sqrt(1 - level)
    lam, c = LAM_STAR + 0.5 * r * np.cos(t), C_STAR + 0.6 * r * np.sin(t)
    inside = (lam >= LAM0[0]) & (lam <= LAM0[-1]) & (c >= C0[0]) & (c <= C0[-1])
    k = np.argmin(np.where(inside, c**2 + 0.4 * lam, np.inf))
    assert opt["x"] == pytest.approx(lam[k], abs=2e-3)
    assert opt["y"] == pytest.approx(c[k], abs=2e-3)
    assert opt["W"] == pytest.approx(c[k] ** 2 + 0.4 * lam[k], rel=1e-5)


def test_level_that_does_not_cross_the_grid_is_nan_with_a_reason():
    shallow = grid_dataset(lambda L, C: speed_surface(L, C, depth=0.05), lambda L, C: C)
    out = optima.shape_optima(shallow, levels=(0.3, 0.9), bmr=0.1)
    low, high = out.sel(level=0.3), out.sel(level=0.9)
    assert np.isnan(float(low["opt_lam0"])) and np.isnan(float(low["opt_COT_rel"]))
    assert "not crossed" in str(low["opt_reason"].values)
    assert np.isfinite(float(high["opt_lam0"])) and str(high["opt_reason"].values) == ""


def test_cheapest_with_bmr_is_the_analytic_minimum():
    # U = c (1 − (λ − 1.2)²), W = c²: (W + B)/U is minimal at λ = 1.2, c = √B
    ds = grid_dataset(lambda L, C: C * (1 - (L - 1.2) ** 2), lambda L, C: C**2)
    surface = surface_of(ds)
    for bmr in (0.64, 1.0):
        low = surface.cheapest(bmr)
        assert low["x"] == pytest.approx(1.2, abs=1e-4)
        assert low["y"] == pytest.approx(math.sqrt(bmr), abs=1e-4)


def test_cheapest_without_bmr_goes_to_the_low_amplitude_edge():
    # thesis §5.2.2: without BMR the COT is lowest at the bottom edge (c0 → small)
    ds = grid_dataset(lambda L, C: C * (1 - (L - 1.2) ** 2), lambda L, C: C**2)
    low = surface_of(ds).cheapest(0.0)
    assert low["y"] == pytest.approx(C0[0], abs=1e-9)


def test_power_limit_caps_the_amplitude():
    A0 = np.arange(1.0, 15.1, 1.0)
    L, A = np.meshgrid(LAM0, A0, indexing="ij")
    ds = xr.Dataset(
        {"U": (("lam0", "A0"), 1 - ((L - 1.0) / 0.5) ** 2 - ((A - 14.0) / 6) ** 2), "W": (("lam0", "A0"), A**2)},
        coords={"lam0": LAM0, "A0": A0},
    )
    free = optima.shape_optima(ds, "lam0", "A0", levels=(0.5,))
    capped = optima.shape_optima(ds, "lam0", "A0", levels=(0.5,), amplitude_cap=12.0)
    assert float(free["fastest_A0"]) == pytest.approx(14.0, abs=1e-4)
    assert not bool(free["power_limited"])
    assert float(capped["fastest_A0"]) == pytest.approx(12.0, abs=1e-6)
    assert float(capped["fastest_lam0"]) == pytest.approx(1.0, abs=1e-4)
    assert bool(capped["power_limited"])
    assert float(capped["fastest_c0"]) == pytest.approx(12.0 * 1.0 / (2 * np.pi), abs=1e-4)
    assert float(capped["opt_A0"].sel(level=0.5)) <= 12.0 + 1e-9


def test_power_limit_on_a_shape_factor_grid_is_the_curve_A0_equals_cap():
    # U grows with c0 everywhere: the capped fastest shape sits on 2π c0/λ0 = cap
    ds = grid_dataset(lambda L, C: C - 0.3 * (L - 1.5) ** 2, lambda L, C: C**2)
    out = optima.shape_optima(ds, levels=(0.5,), amplitude_cap=5.0)
    A_top = 2 * np.pi * float(out["fastest_c0"]) / float(out["fastest_lam0"])
    assert A_top == pytest.approx(5.0, rel=1e-4)
    assert bool(out["power_limited"])


def test_shape_optima_vectorises_over_an_extra_dim_and_keeps_its_coordinates():
    x = np.array([1.0, 3.0, 10.0])
    parts = []
    for i in range(len(x)):
        shift = 0.1 * i
        parts.append(
            grid_dataset(
                lambda L, C, s=shift: 1 - ((L - 1.0 - s) / 0.5) ** 2 - ((C - 1.2) / 0.6) ** 2,
                lambda L, C: C,
                extra={"lam_mean": lambda L, C: 0.9 * L},
            )
        )
    ds = xr.concat(parts, dim=xr.DataArray(x, dims="x", name="x"))
    ds = ds.assign_coords(a=("x", 1.0 * x), b=("x", 10**-2.5 * x)).transpose("x", "lam0", "c0")
    out = optima.shape_optima(ds, carry=("lam_mean",), levels=(0.5, 0.7), bmr_fraction=0.1)
    assert out["fastest_lam0"].dims == ("x",)
    np.testing.assert_allclose(out["fastest_lam0"].values, [1.0, 1.1, 1.2], atol=1e-4)
    np.testing.assert_allclose(out["fastest_lam_mean"].values, 0.9 * np.array([1.0, 1.1, 1.2]), atol=1e-4)
    np.testing.assert_allclose(out["a"].values, x)
    assert set(out["opt_c0"].dims) == {"x", "level"}
    np.testing.assert_allclose(out["opt_c0"].sel(level=0.5).values, 1.2 - 0.6 * math.sqrt(0.5), atol=1e-4)
    # BMR = 0.1 W at the fastest waveform of each slice (Fig 5.2E / 5.5E convention)
    np.testing.assert_allclose(out["bmr"].values, 0.1 * out["fastest_W"].values)
    for name in out.data_vars:
        assert "long_name" in out[name].attrs and "units" in out[name].attrs


def test_an_optimum_beyond_the_grid_is_flagged_on_its_edge():
    # the speed maximum c* = 1.75 (the thesis's c0,max at 10⁴ µ0) lies beyond a c0 ≤ 1.6 grid, inside c0 ≤ 2.4
    U = lambda L, C: 1 - ((L - 1.04) / 0.5) ** 2 - ((C - 1.75) / 0.6) ** 2  # noqa: E731
    short = optima.shape_optima(grid_dataset(U, lambda L, C: C), levels=(0.5,))
    assert float(short["fastest_c0"]) == pytest.approx(1.6, abs=1e-6)
    assert int(short["fastest_on_grid_edge"]) == 1 and str(short["fastest_grid_edge"].values) == "c0 = 1.6 (max)"
    wide_c = np.round(np.arange(0.4, 2.4001, 0.1), 10)
    wide = optima.shape_optima(grid_dataset(U, lambda L, C: C, c=wide_c), levels=(0.5,))
    assert float(wide["fastest_c0"]) == pytest.approx(1.75, abs=1e-4)
    assert int(wide["fastest_on_grid_edge"]) == 0 and str(wide["fastest_grid_edge"].values) == ""
    # a corner names both edges; NaN is no edge
    assert optima.grid_edge(0.5, 1.6, LAM0, C0, "lam0", "c0") == "lam0 = 0.5 (min), c0 = 1.6 (max)"
    assert optima.grid_edge(math.nan, 1.0, LAM0, C0, "lam0", "c0") == ""


def test_cost_ratios_and_speed_of_the_optima():
    ds = grid_dataset(speed_surface, lambda L, C: C)
    out = optima.shape_optima(ds, levels=(0.5,), bmr_fraction=0.2)
    c_opt = C_STAR - 0.6 * math.sqrt(0.5)
    expected = (c_opt / 0.5) / (C_STAR / 1.0)
    assert float(out["opt_COT_rel"].sel(level=0.5)) == pytest.approx(expected, rel=1e-4)
    assert float(out["opt_U"].sel(level=0.5)) == pytest.approx(0.5, abs=1e-4)
    assert 0 < float(out["min_U_rel"]) <= 1
    assert float(out["min_COT_rel"]) <= 1.0 + 1e-9  # the cheapest beats the fastest


def test_a_failed_point_is_bridged_and_counted():
    ds = grid_dataset(speed_surface, lambda L, C: C)
    ds["U"][0, 0] = np.nan
    ds["status"] = xr.zeros_like(ds["U"], dtype=np.int8)
    ds["status"][0, 0] = 2
    out = optima.shape_optima(optima.mask_failed(ds), levels=(0.5,))
    assert int(out["n_missing"]) == 1
    assert float(out["fastest_lam0"]) == pytest.approx(LAM_STAR, abs=1e-3)


def test_mask_failed_blanks_failed_points_only():
    ds = xr.Dataset({"U": ("x", [1.0, 2.0, 3.0]), "status": ("x", np.array([0, 1, 2], dtype=np.int8))})
    out = optima.mask_failed(ds)
    assert np.isnan(out["U"].values[2]) and out["U"].values[1] == 2.0


def test_shape_maps_normalise_by_the_fastest_waveform():
    ds = grid_dataset(speed_surface, lambda L, C: C)
    maps = optima.shape_maps(ds, bmr_fraction=0.1, refine=41)
    assert float(maps["U_rel"].max()) == pytest.approx(1.0, abs=2e-3)
    assert float(maps["U_rel"].max()) <= 1.0 + 1e-9
    L, C = np.meshgrid(maps["lam0_fine"].values, maps["c0_fine"].values, indexing="ij")
    U = speed_surface(L, C)
    expected = np.where(U > 0, (C / U) / (C_STAR / 1.0), np.nan)
    np.testing.assert_allclose(maps["COT_rel"].values, expected, rtol=1e-6)
    expected_bmr = np.where(U > 0, ((C + 0.1 * C_STAR) / U) / (1.1 * C_STAR), np.nan)
    np.testing.assert_allclose(maps["COT_bmr_rel"].values, expected_bmr, rtol=1e-6)


# ---------------------------------------------------------------------------- frequency and viscosity


def test_normalised_cot_reduces_to_eqs_5_2_and_5_8():
    U, W = np.array([0.5, 1.0]), np.array([2.0, 3.0])
    # Eq. 5.2 (no BMR): (f/fc)(COT*/COT*c)
    np.testing.assert_allclose(optima.normalised_cot(U, W, f_rel=2.0, U_ref=1.0, W_ref=1.0), 2.0 * W / U)
    # Eq. 5.8: (µ/µ0)(f/f0)(COT*/COT*0)
    np.testing.assert_allclose(
        optima.normalised_cot(U, W, f_rel=0.5, mu_rel=10.0, U_ref=0.5, W_ref=2.0), 10 * 0.5 * (W / U) / (2.0 / 0.5)
    )
    # the reference gait has COT/COT_ref = 1 whatever the BMR
    for beta in (0.0, 0.1, 10.0):
        assert float(optima.normalised_cot(0.3, 2.0, beta=beta, U_ref=0.3, W_ref=2.0)) == pytest.approx(1.0)


def test_pass_through_optimum_is_sqrt_beta_with_met_two():
    # FIGURES bookkeeping check: W*, U* constant → COT ∝ f + β/f, f_min = √β, MET(f_min) = 2
    x = np.logspace(-1, 1, 21)
    U = xr.DataArray(np.full_like(x, 0.1), dims="x", coords={"x": x})
    W = xr.DataArray(np.full_like(x, 5.0), dims="x", coords={"x": x})
    out = optima.frequency_optima(U, W, U["x"], betas=[0.0, 0.25, 1.0, 4.0])
    np.testing.assert_allclose(out["f_min"].sel(beta=[0.25, 1.0, 4.0]).values, [0.5, 1.0, 2.0], rtol=2e-3)
    np.testing.assert_allclose(out["MET_at_f_min"].sel(beta=[0.25, 1.0, 4.0]).values, 2.0, rtol=2e-3)
    # no BMR: COT ∝ f, cheapest at the lowest frequency of the line (an edge, with its reason)
    np.testing.assert_allclose(out["COT_rel"].sel(beta=0.0).values, x, rtol=1e-12)
    assert "lower end" in str(out["f_min_reason"].sel(beta=0.0).values)
    # U ∝ f: the fastest frequency is the top of the line
    assert "upper end" in str(out["f_max_reason"].values)


def test_f_max_of_a_low_pass_speed():
    # U* = 1/(1 + (f/2)²): physical U = f U* peaks at f = 2 with U/U_c = 1.25
    x = np.logspace(-1, 1, 21)
    U = xr.DataArray(1 / (1 + (x / 2) ** 2), dims="x", coords={"x": x})
    out = optima.frequency_optima(U, xr.ones_like(U), U["x"], betas=[1.0])
    assert float(out["f_max"]) == pytest.approx(2.0, rel=2e-3)
    assert float(out["U_max_rel"]) == pytest.approx(1.25, rel=1e-3)
    assert str(out["f_max_reason"].values) == ""
    assert 0 < float(out["f_min_rel"].sel(beta=1.0)) < 1


def test_f_max_between_the_last_two_samples_is_refined_inside_the_line():
    # U* = 1/(1 + (f/f0)²) peaks in physical speed f U* at f = f0; put f0 between the last two samples:
    # the largest sample is the line's end, the maximum lies just inside it (Fig 6.2's f_max)
    x = np.logspace(-1, 1, 21)
    f0 = 10**0.97  # between x[-2] = 10^0.9 and x[-1] = 10, nearer the end
    U = xr.DataArray(1 / (1 + (x / f0) ** 2), dims="x", coords={"x": x})
    assert int(np.argmax(x * U.values)) == len(x) - 1
    out = optima.frequency_optima(U, xr.ones_like(U), U["x"], betas=[1.0])
    assert float(out["f_max"]) == pytest.approx(f0, rel=5e-3)
    assert str(out["f_max_reason"].values) == "" and int(out["f_max_on_line_end"]) == 0
    # a speed still rising at the end stays on the end, flagged
    rising = optima.frequency_optima(xr.ones_like(U), xr.ones_like(U), U["x"], betas=[1.0])
    assert float(rising["f_max"]) == pytest.approx(10.0) and int(rising["f_max_on_line_end"]) == 1


def test_reference_is_interpolated_when_f_c_is_not_sampled():
    x = np.logspace(-1, 1, 4)  # smoke line: 10^{-1, -1/3, 1/3, 1}
    U = xr.DataArray(0.2 * np.ones(4), dims="x", coords={"x": x})
    W = xr.DataArray(3.0 * np.ones(4), dims="x", coords={"x": x})
    out = optima.frequency_optima(U, W, U["x"], betas=[0.0])
    assert float(out["U_c"]) == pytest.approx(0.2)
    np.testing.assert_allclose(out["U_phys_rel"].values, x)


def test_frequency_optima_vectorises_over_viscosity():
    x = np.logspace(-1, 1, 21)
    f1 = np.array([1.0, 2.0, 4.0])
    U = xr.DataArray(
        1 / (1 + (x[None, :] / f1[:, None]) ** 2), dims=("mu_rel", "x"), coords={"mu_rel": [1.0, 10.0, 100.0], "x": x}
    )
    out = optima.frequency_optima(U, xr.ones_like(U), U["x"], betas=[1.0], dim="x")
    np.testing.assert_allclose(out["f_max"].values, f1, rtol=3e-3)
    assert out["COT_rel"].dims == ("mu_rel", "beta", "x")


def _two_valley_sweep(tilts, level_lam_half=0.5):
    """U: the ellipse of speed_surface; W = 2 − ((λ−λ*)/0.5)² + m (λ − λ*): on every speed level two local
    minima of W, at the left and right ends of the contour, the right one cheaper for m < 0."""
    parts = [
        grid_dataset(speed_surface, lambda L, C, m=m: 2 - ((L - LAM_STAR) / level_lam_half) ** 2 + m * (L - LAM_STAR))
        for m in tilts
    ]
    mu = np.arange(1.0, len(tilts) + 1)
    return xr.concat(parts, dim=xr.DataArray(mu, dims="mu_rel", name="mu_rel")).transpose("mu_rel", "lam0", "c0")


def test_branch_switch_of_the_optimal_waveform_is_found_and_near_ties_are_not_unique():
    tilts = [-0.3, -0.15, -0.03, 0.03, 0.15, 0.3]
    out = optima.track_optimal_branch(optima.shape_optima(_two_valley_sweep(tilts), levels=(0.6,)), "mu_rel")
    opt = out.sel(level=0.6)
    r = 0.5 * math.sqrt(1 - 0.6)  # half-width in λ of the contour U = 0.6
    expect = [LAM_STAR + r if m < 0 else LAM_STAR - r for m in tilts]
    np.testing.assert_allclose(opt["opt_lam0"].values, expect, atol=5e-3)
    np.testing.assert_allclose(opt["opt_rival_lam0"].values, 2 * LAM_STAR - np.array(expect), atol=5e-3)
    assert opt["opt_n_minima"].values.tolist() == [2] * len(tilts)
    # W_rival/W_opt − 1 = 2 |m| r / W_opt: 1.2 % at |m| = 0.03 (below the 2 % tolerance), ≥ 6 % otherwise
    w_opt = 2 - (r / 0.5) ** 2 - np.abs(tilts) * r
    np.testing.assert_allclose(opt["opt_rival_W_rel"].values, 1 + 2 * np.abs(tilts) * r / w_opt, rtol=1e-3)
    assert opt["opt_switch"].values.tolist() == [False, False, False, True, False, False]
    assert opt["opt_unique"].values.tolist() == [True, True, False, False, True, True]


def test_a_single_valley_has_one_minimum_and_no_switch():
    parts = [grid_dataset(speed_surface, lambda L, C: C) for _ in range(3)]
    ds = xr.concat(parts, dim=xr.DataArray([1.0, 2.0, 3.0], dims="mu_rel", name="mu_rel"))
    out = optima.track_optimal_branch(optima.shape_optima(ds, levels=(0.5, 0.7)), "mu_rel")
    assert (out["opt_n_minima"] == 1).all() and out["opt_rival_W_rel"].isnull().all()
    assert not out["opt_switch"].any() and out["opt_unique"].all()
