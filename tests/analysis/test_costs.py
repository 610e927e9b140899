"""Cost of Transport, MET and the BMR scan (undulate.analysis.costs) on surfaces with known optima.

With W = (1 + b)/a and U = 1/(1 + a), COT = (W + B)/U along a line of constant b is
(1 + b)/a + (1 + b) + B + B a, minimal at a_opt = √((1 + b)/B), where W = √(B (1 + b)) and
MET = 1 + √((1 + b)/B).  COT grows with b everywhere, so the global minimum lies on b = b_min.
"""

import math

import numpy as np
import pytest
import xarray as xr

from undulate.analysis import costs


def analytic_sweep(n_a=141, n_b=7, failed=()):
    a = np.logspace(-3, 4, n_a)
    b = np.logspace(-3, 0, n_b)
    A, B = np.meshgrid(a, b, indexing="ij")
    W = (1 + B) / A
    U = 1 / (1 + A)
    share = B / (B + 0.01 * A)
    status = np.zeros(A.shape, dtype=np.int8)
    for i, j in failed:
        status[i, j] = 3
    return xr.Dataset(
        {
            "U": (("a", "b"), U),
            "W": (("a", "b"), W),
            "D_I": (("a", "b"), -share * W),
            "D_F": (("a", "b"), -(1 - share) * W),
            "status": (("a", "b"), status),
        },
        coords={"a": a, "b": b},
    )


def test_cot_and_met_follow_eqs_4_9_to_4_13():
    assert costs.cot(2.0, 0.5) == pytest.approx(4.0)
    assert costs.cot(2.0, 0.5, bmr=1.0) == pytest.approx(6.0)
    assert np.isnan(costs.cot(1.0, 0.0)) and np.isnan(costs.cot(1.0, -0.1))
    assert costs.met(3.0, 1.5) == pytest.approx(3.0)
    with pytest.raises(ValueError):
        costs.met(1.0, 0.0)
    da = costs.cot(xr.DataArray([1.0, 2.0]), xr.DataArray([0.5, 0.0]))
    assert da.values[0] == pytest.approx(2.0) and np.isnan(da.values[1])


def test_dissipation_share_limits():
    assert costs.dissipation_share(-1.0, -1.0) == pytest.approx(0.5)
    assert costs.dissipation_share(-1.0, 0.0) == pytest.approx(1.0)
    assert costs.dissipation_share(0.0, -2.0) == pytest.approx(0.0)


def test_line_minimum_refines_a_log_log_parabola_exactly():
    a = np.logspace(-2, 4, 25)
    x_opt = 1.234
    cost = 10 ** ((np.log10(a) - x_opt) ** 2)
    a_opt, value, index = costs.line_minimum(a, cost, refine=True)
    assert math.log10(a_opt) == pytest.approx(x_opt, abs=1e-10)
    assert value == pytest.approx(1.0, abs=1e-10)
    a_grid, _, i = costs.line_minimum(a, cost, refine=False)
    assert i == index and a_grid == pytest.approx(a[i])
    assert costs.line_minimum(a, np.full(len(a), np.nan))[2] == -1


def test_select_line_rejects_rows_far_from_the_request():
    b = np.logspace(-3, 0, 31)
    j, value = costs.select_line(b, "text")
    assert value == pytest.approx(10**-2.3)
    assert costs.select_line(b, "caption")[1] == pytest.approx(10**-2.5)
    with pytest.raises(ValueError):
        costs.select_line(np.logspace(-3, 0, 4), "text")


def test_energetics_spans_and_cot_minimum_location():
    sweep = analytic_sweep()
    en = costs.energetics(sweep)
    # W = (1 + b)/a spans the 7 decades of a plus log10(2/1.001) of b
    assert en.attrs["W_span_decades"] == pytest.approx(7 + math.log10(2 / 1.001), abs=1e-9)
    assert float(en["W_rel"].min()) == pytest.approx(1.0)
    # COT = (1 + b)(1 + a)/a falls with a and rises with b: minimum at (a_max, b_min)
    assert en.attrs["COT_min_index_x"] == sweep.sizes["a"] - 1 and en.attrs["COT_min_index_y"] == 0
    np.testing.assert_allclose((en["D_I"] + en["D_F"]).values, -sweep["W"].values)
    assert float(en["D_I_share"].min()) >= 0 and float(en["D_I_share"].max()) <= 1
    assert en.attrs["work_normalisation"] == "min" and "bmr_normalisation" in en.attrs
    assert float(costs.energetics(sweep, work_normalisation="max")["W_rel"].max()) == pytest.approx(1.0)


def test_gradient_direction_of_a_plane():
    a = np.logspace(-2, 4, 13)
    b = np.logspace(-3, 0, 7)
    field = xr.DataArray(
        10 ** (np.log10(a)[:, None] - 2 * np.log10(b)[None, :]), coords={"a": a, "b": b}, dims=("a", "b")
    )
    direction, spread = costs.gradient_direction(field)
    assert direction == pytest.approx(math.degrees(math.atan2(-2, 1)), abs=1e-9)
    assert spread == pytest.approx(0.0, abs=1e-6)


def test_weighted_gradient_direction_discounts_a_nearly_flat_region():
    # log10 field rises along +a with slope 1 for a <= 10; beyond, it is nearly flat (slopes of 1e-3) and its
    # gradient turns from 90° to 180° with b
    a = np.logspace(-2, 4, 61)
    b = np.logspace(-3, 0, 31)
    la, lb = np.meshgrid(np.log10(a), np.log10(b), indexing="ij")
    z = np.where(la <= 1, la - 1, 1e-3 * lb * (la - 1))
    field = xr.DataArray(10**z, coords={"a": a, "b": b}, dims=("a", "b"))
    _, plain = costs.gradient_direction(field)
    direction, weighted = costs.gradient_direction(field, weighted=True)
    assert plain > 40
    assert weighted < 5 and direction == pytest.approx(0.0, abs=2)


def test_bmr_scan_finds_the_analytic_optimum():
    sweep = analytic_sweep()
    scan = costs.bmr_scan(sweep, b_line="caption", n_bmr=9, panel_bmr=[0.1, 10.0])
    b = scan.attrs["b_line"]
    assert b == pytest.approx(10**-2.5)
    expected = np.sqrt((1 + b) / scan["bmr"].values)
    inside = (expected > sweep["a"].values[1]) & (expected < sweep["a"].values[-2])
    np.testing.assert_allclose(scan["a_opt"].values[inside], expected[inside], rtol=0.01)
    np.testing.assert_allclose(scan["MET_opt"].values[inside], 1 + expected[inside], rtol=0.02)
    u_rel = (1 + sweep["a"].values[0]) / (1 + expected)
    np.testing.assert_allclose(scan["U_rel_opt"].values[inside], u_rel[inside], rtol=0.02)
    # every BMR: the global minimum sits on the bottom edge b = b_min
    assert scan.attrs["fraction_min_on_bottom_edge"] == 1.0
    assert scan["bmr"].values[0] == pytest.approx(float(sweep["W"].min()))
    assert scan["bmr"].values[-1] == pytest.approx(float(sweep["W"].max()))
    assert scan.attrs["bmr_normalisation"] == costs.BMR_ABSOLUTE
    np.testing.assert_allclose(scan["a_opt_panel"].values, np.sqrt((1 + b) / np.array([0.1, 10.0])), rtol=0.01)
    assert float(np.nanmin(scan["COT_line_rel_panel"].values)) == pytest.approx(1.0)


def test_bmr_scan_regime_change_where_u_crosses_the_threshold():
    sweep = analytic_sweep()
    scan = costs.bmr_scan(sweep, n_bmr=61)
    # U/Umax = 1.001/(1 + a_opt) = 0.05 at a_opt = 19.0, i.e. BMR* = (1 + b)/19.0² (III → II), and = 0.95
    # at a_opt = 0.054 (II → I); both lie inside [Wmin, Wmax] = [1e-4, 2e3]
    b = scan.attrs["b_line"]
    pairs = list(zip(scan["regime_from"].values.tolist(), scan["regime_to"].values.tolist()))
    assert pairs == [(3, 2), (2, 1)]
    for threshold, bmr in zip((0.05, 0.95), scan["bmr_change"].values):
        a_cross = 1.001 / threshold - 1
        assert math.log10(bmr) == pytest.approx(math.log10((1 + b) / a_cross**2), abs=0.05)


def test_failed_points_drop_out_of_the_scan():
    sweep = analytic_sweep(failed=[(60, 2)])
    scan = costs.bmr_scan(sweep, n_bmr=5)
    assert np.isnan(scan["COT_rel_map"].values[:, 60, 2]).all()
    assert np.isfinite(scan["a_opt"].values).all()
