"""Chapter 4 expectations (§4.2–4.3, Figs 4.2–4.9): regimes, wave kinematics, energetics, BMR.

Row builders ``rows_<product>`` read one analysis product each (``regimes``, ``example_profiles``,
``regime_snapshots``, ``energetics``, ``bmr_scan``; ``rows_regimes_energetics`` reads two);
:func:`headline` is the registry's ``headline_ch4``.  Bands for the qualitative words:
docs/CHOICES.md, "Headline bands"; the thesis's own contradictions: "Errata of the headline table".
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
import xarray as xr

from .. import costs, waves
from ..headline import Row, compare, grid_note, in_band, inconsistent, rows_dataset

__all__ = [
    "headline",
    "rows_regimes",
    "rows_example_profiles",
    "rows_regime_snapshots",
    "rows_energetics",
    "rows_regimes_energetics",
    "rows_bmr_scan",
    "crossing",
    "homogeneous_wavelength_row",
    "HOMOGENEITY",
]

#: body position of the A(s) middle of Fig 4.3D
MIDPOINT = 0.5


def _corner(da: xr.DataArray, a: str, b: str) -> float:
    """Value at a grid corner: ``a``/``b`` are "min" or "max"."""
    return float(da.isel(a=0 if a == "min" else -1, b=0 if b == "min" else -1).values)


def _example(ex: xr.Dataset, variable: str, a: float, b: float) -> float:
    d = np.hypot(np.log10(ex["a"].values / a), np.log10(ex["b"].values / b))
    i = int(np.argmin(d))
    return float(ex[variable].values[i]) if d[i] < 0.05 else math.nan


def crossing(x: np.ndarray, y: np.ndarray, level: float) -> float:
    """First x (log-interpolated) where y crosses ``level``; NaN if it never does."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    for i in range(len(y) - 1):
        finite = np.isfinite(y[i]) and np.isfinite(y[i + 1])
        if finite and (y[i] - level) * (y[i + 1] - level) <= 0 and y[i] != y[i + 1]:
            w = (level - y[i]) / (y[i + 1] - y[i])
            return float(10 ** (np.log10(x[i]) + w * (np.log10(x[i + 1]) - np.log10(x[i]))))
    return math.nan


def _argmax_where(da: xr.DataArray, mask: xr.DataArray) -> tuple[float, float, float]:
    """(max, a, b) of ``da`` where ``mask`` holds (NaN if nowhere)."""
    values = da.where(mask).transpose("a", "b").values
    if not np.isfinite(values).any():
        return math.nan, math.nan, math.nan
    i, j = np.unravel_index(np.nanargmax(values), values.shape)
    return float(values[i, j]), float(da["a"].values[i]), float(da["b"].values[j])


def rows_regimes(reg: xr.Dataset) -> list[Row]:
    rows: list[Row] = []
    regime = reg["regime"]
    rows.append(
        compare(
            "4.2",
            "max |f − 1| over the (a, b) grid",
            0.0,
            float(np.nanmax(np.abs(reg["f"].values - 1.0))),
            abs_tol=0.05,
            thesis="f = 1.0 everywhere",
            note="tolerance = rounding of 1.0",
            ruled_out="the frequency estimator is exact to 1e-5 over four periods (docs/CHOICES.md)",
        )
    )
    rows.append(
        in_band(
            "4.2",
            "φ̄ at the small-(a, b) corner (rad)",
            _corner(reg["phase_lag_mean"], "min", "min"),
            0.0,
            0.05,
            thesis="φ̄ → 0 at small a, b",
            note="→ 0 read as below 0.05 rad",
        )
    )
    rows.append(
        in_band(
            "4.2",
            "σφ at the small-(a, b) corner (rad)",
            _corner(reg["phase_lag_std"], "min", "min"),
            0.0,
            0.05,
            thesis="σφ → 0 at small a, b",
            note="→ 0 read as below 0.05 rad",
        )
    )
    bottom = reg["phase_lag_mean"].isel(b=0)
    rows.append(
        in_band(
            "4.2",
            "φ̄(a_max, b_min) / max_a φ̄(a, b_min)",
            float(bottom.values[-1] / np.nanmax(bottom.values)),
            0.0,
            0.95,
            thesis="φ̄ decreases again at very large a",
            note="a decrease of at least 5 %",
        )
    )
    small_a = reg["phase_lag_std"].where(reg["a"] <= 1.0)
    rows.append(
        in_band(
            "4.2",
            "max σφ over a ≤ 1, every b (rad)",
            float(small_a.max()),
            0.0,
            0.05,
            thesis="σφ ≈ 0 below an a-threshold whatever b",
            note="threshold taken as a = 1",
        )
    )
    col = reg["phase_lag_std"].sel(a=10**2.5, method="nearest")
    rows.append(
        in_band(
            "4.2",
            "σφ(a ≈ 10^2.5, b_max) / σφ(a ≈ 10^2.5, b_min)",
            float(col.values[-1] / col.values[0]),
            0.0,
            1.0,
            thesis="above the threshold σφ falls as b rises",
            note="a direction ('falls'), no amount: any ratio below 1",
        )
    )
    rows.append(
        in_band(
            "4.3",
            "Ā/A0 at the small-(a, b) corner",
            _corner(reg["A_rel"], "min", "min"),
            0.95,
            1.05,
            thesis="Ā → A0 at small a, b",
        )
    )
    rows.append(
        in_band(
            "4.3",
            "σA/Ā at the small-(a, b) corner",
            _corner(reg["sigma_A_rel"], "min", "min"),
            0.0,
            0.05,
            thesis="σA → 0 at small a, b",
            note="→ 0 read as below 0.05",
        )
    )
    rows.append(
        in_band(
            "4.3",
            "Ā/A0 at the large-(a, b) corner",
            _corner(reg["A_rel"], "max", "max"),
            0.0,
            0.05,
            thesis="Ā → 0 at large a or b",
            note="→ 0 read as below 0.05",
        )
    )
    rows.append(
        in_band(
            "4.8D",
            "decades spanned by Ā",
            costs.log_span(reg["A_rel"].values),
            1.25,
            1.75,
            thesis="~1.5 decades",
            note="rounding of the stated 1.5 (§4.3)",
        )
    )
    rows += _rows_wavelength_map(reg)
    rows.append(
        in_band(
            "4.5",
            "U/Umax at the small-(a, b) corner",
            _corner(reg["U_rel"], "min", "min"),
            0.95,
            1.0,
            thesis="fastest in regime I",
        )
    )
    rows.append(
        in_band(
            "4.5",
            "min Ā/A0 in regime I",
            float(reg["A_rel"].where(regime == 1).min()),
            0.9,
            1.1,
            thesis="Ā ≈ A0 in regime I",
            note="≈ read as within 10 %",
        )
    )
    top, a_top, b_top = _argmax_where(reg["A_rel"], regime == 3)
    u_top = float(reg["U_rel"].sel(a=a_top, b=b_top).values) if math.isfinite(a_top) else math.nan
    rows.append(
        in_band(
            "4.5",
            "max Ā/A0 in regime III",
            top,
            0.0,
            0.1,
            thesis="Ā ≪ A0 in regime III (§4.2)",
            note=f"≪ read as an order of magnitude; the maximum sits at a = {a_top:.3g}, b = {b_top:.3g} "
            f"(U/Umax = {u_top:.3g})",
            ruled_out=_regime_III_amplitude_ruled_out(reg),
        )
    )
    lam = reg["lam_rel"]
    combined = reg["regime_combined"]
    rows.append(homogeneous_wavelength_row(reg))
    het = lam.where(combined.isin((2, 4))).values
    het = het[np.isfinite(het)]
    rows.append(
        in_band(
            "4.6",
            "fraction of heterogeneous II points with λ̄ < λ0",
            float(np.mean(het < 1.0)) if het.size else math.nan,
            0.9,
            1.0,
            thesis="λ̄ < λ0 when heterogeneous",
        )
    )
    return rows


def _regime_III_amplitude_ruled_out(reg: xr.Dataset) -> str:
    """What the 'Ā ≪ A0 in regime III' row has ruled out: how Ā/A0 is spread over III and how U follows Ā."""
    A, U, regime = (reg[v].transpose("a", "b").values for v in ("A_rel", "U_rel", "regime"))
    third = (regime == 3) & np.isfinite(A)
    if not third.any():
        return ""
    fit = third | (regime == 2)
    fit &= np.isfinite(A) & np.isfinite(U) & (A > 0) & (U > 0)
    exponent = float(np.polyfit(np.log10(A[fit]), np.log10(U[fit]), 1)[0]) if fit.sum() >= 2 else math.nan
    above = third & (A >= 0.1)
    below_all = float(np.nanmin(U[above])) if above.any() else math.nan
    return (
        f"the grid's Umax (failed points never count, E21); over the {int(third.sum())} regime-III points Ā/A0 has "
        f"median {float(np.median(A[third])):.3f} and {float(np.mean(A[third] < 0.1)):.0%} lie below 0.1; U/Umax "
        f"follows Ā^{exponent:.2f} over II and III, so the III|II threshold U/Umax = 0.05 (§4.2) admits Ā/A0 up to "
        f"about √0.05 = 0.22 and more where Ā varies along the body; every III point with U/Umax < "
        f"{below_all:.2g} has Ā/A0 < 0.1. The band is not widened: §4.2 gives 'Ā ≪ A0' with no amount"
    )


#: the homogeneity threshold σA/Ā of §4.2 (a), if the regime map does not state its own
HOMOGENEITY = 0.15


def homogeneous_wavelength_row(reg: xr.Dataset) -> Row:
    """Fig 4.6 / §4.2 (a): "λ̄ ≈ λ0" in the homogeneous regimes Ia and IIa.

    §4.2 defines the homogeneous regime as "σA/Ā ≤ 0.15". In that regime "σϕ, σA and σλ are approximately
    zero. Here, the system preserves the preferred wavelength, as λ̄ ≈ λ0". The definition itself calls a
    relative spread of 0.15 "approximately zero", so "≈" in the same passage is read with that tolerance: the
    band is |λ̄/λ0 − 1| ≤ the threshold of the map (docs/CHOICES.md E15, "Bands changed"). The deviation grows
    with σA/Ā towards the boundary, which §4.2 calls "arbitrary". The note says where the largest deviation
    sits, and what Ia alone gives.
    """
    lam, combined = reg["lam_rel"], reg["regime_combined"]
    threshold = float(reg.attrs.get("homogeneity_threshold", HOMOGENEITY))
    dev = np.abs(lam.where(combined.isin((1, 3))) - 1).transpose("a", "b")
    ia = np.abs(lam.where(combined == 1) - 1)
    note = f"≈ read as the definition's own 'approximately zero', σA/Ā ≤ {threshold:g} (§4.2 (a)); s_cut = " + str(
        reg.attrs.get("s_cut", "?")
    )
    if np.isfinite(dev.values).any():
        i, j = np.unravel_index(np.nanargmax(dev.values), dev.shape)
        where = {"a": float(dev["a"].values[i]), "b": float(dev["b"].values[j])}
        spread = float(reg["sigma_A_rel"].sel(where).values) if "sigma_A_rel" in reg else math.nan
        note += (
            f"; largest at a = {where['a']:.3g}, b = {where['b']:.3g} (σA/Ā = {spread:.3f}, "
            f"{'Ia' if int(combined.sel(where).values) == 1 else 'IIa'}); Ia alone {float(ia.max()):.3f}"
        )
    return in_band(
        "4.6",
        "max |λ̄/λ0 − 1| in the homogeneous regimes Ia, IIa",
        float(np.nanmax(dev.values)) if np.isfinite(dev.values).any() else math.nan,
        0.0,
        threshold,
        thesis="λ̄ ≈ λ0 when homogeneous",
        note=note,
    )


#: what the white-area row of Fig 4.6C has ruled out (docs/CHOICES.md E15; benchmarks/s2_wave_reversal.py, full S2)
WHITE_AREA_RULED_OUT = (
    "the cutoff: of the 310 points with a > 10^3, λ̄ is undefined at 0.184 with the maps' s_cut = 0.5, 0.465 with "
    "the text's 0.7 and 0.745 when any reversal in s ∈ [0.1, 0.9] counts (a criterion §4.2's cutoff was made to "
    "avoid); the caption's reversal itself: for b < 10^-1, 190 of the 200 a > 10^3 points reverse inside the body "
    "(at s = 0.29-0.84, median 0.56) and the other 10 have no isolines over it; for b ≥ 10^-1 only 30 of 110 "
    "reverse, where the damping keeps the wave speed positive; so no criterion makes 90 % of a > 10^3 white "
    "(full S2, benchmarks/s2_wave_reversal.py)"
)


def _rows_wavelength_map(reg: xr.Dataset) -> list[Row]:
    """Fig 4.6C: no λ̄ for a > 10³ (white), λ̄ below.  λ̄ is NaN only for a wave-speed reversal inside the
    averaged window s ≤ s_cut (docs/CHOICES.md E15; analysis.waves.wavelength)."""
    lam = reg["lam_rel"]
    valid = reg["failed"].values == 0
    rows = []
    for above, band, text, why in (
        (True, (0.9, 1.0), "no λ for a > 10^3 (white)", WHITE_AREA_RULED_OUT),
        (
            False,
            (0.0, 0.1),
            "λ exists for a ≤ 10^3",
            "the estimator finds a reversal inside the averaged window below a = 10^3",
        ),
    ):
        region = valid & ((reg["a"] > 1e3) == above).values[:, None]
        missing = float(np.mean(np.isnan(lam.values[region]))) if region.any() else math.nan
        rows.append(
            in_band(
                "4.6C",
                f"fraction of a {'>' if above else '≤'} 10^3 points without λ̄",
                missing,
                *band,
                thesis=text,
                note="λ̄ NaN for a reversal at s ≤ s_cut (E15)",
                ruled_out=why,
            )
        )
    return rows


def rows_example_profiles(ex: xr.Dataset) -> list[Row]:
    A_star = ex["A_profile"].isel(point=int(np.argmin(np.abs(np.log10(ex["a"].values / 300.0)))))
    ends = 0.5 * float(A_star.interp(s=0.1) + A_star.interp(s=0.9))
    lam0 = float(ex.attrs["lam0"])
    s_cut = float(ex.attrs.get("s_cut", waves.S_CUT_TEXT))
    return [
        in_band(
            "4.3D",
            "A(s) ends/middle at (300, 0.01): ½(A(0.1)+A(0.9))/A(0.5)",
            ends / float(A_star.interp(s=MIDPOINT)),
            1.0,
            math.inf,
            thesis="A largest at head and tail, smallest mid-body",
            note="an ordering ('largest', 'smallest'), no amount: open above",
        ),
        in_band("4.4C", "λ̄/λ0 at (1, 0.01)", _example(ex, "lam_mean", 1.0, 0.01) / lam0, 0.95, 1.05, thesis="λ ≈ λ0"),
        in_band(
            "4.4C",
            "σλ/λ̄ at (1, 0.01)",
            _example(ex, "lam_std", 1.0, 0.01) / _example(ex, "lam_mean", 1.0, 0.01),
            0.0,
            0.05,
            thesis="λ(s) constant",
            note="constant read as a spread below 5 %",
        ),
        in_band(
            "4.4D",
            f"λ̄/λ0 at (300, 0.01), s ≤ {s_cut:g}",
            _example(ex, "lam_mean", 300.0, 0.01) / lam0,
            0.0,
            1.0 - 1e-9,
            thesis="λ̄ < λ0",
            note="an inequality, no amount (§4.2: 'smaller than the preferred "
            "wavelength'); docs/CHOICES.md E15, E19 (a = 300 run directly)",
        ),
    ]


def rows_regime_snapshots(snap: xr.Dataset) -> list[Row]:
    by_label = {str(lab): i for i, lab in enumerate(snap["label"].values)}

    def value(var, label):
        return float(snap[var].values[by_label[label]]) if label in by_label else math.nan

    def ratio(var, label, other):
        return value(var, label) / value(var, other)

    return [
        in_band(
            "4.7",
            "body half-width III / I",
            ratio("half_width", "III", "I"),
            0.0,
            0.1,
            thesis="almost no motion in III",
            note="an order of magnitude",
        ),
        in_band(
            "4.7",
            "body half-width IIa / I",
            ratio("half_width", "IIa", "I"),
            0.0,
            1.0,
            thesis="amplitude damped in IIa",
            note="'damped' without an amount: any ratio below 1",
        ),
        in_band(
            "4.7",
            "body half-width IIb / I",
            ratio("half_width", "IIb", "I"),
            0.0,
            1.0,
            thesis="amplitude damped in IIb",
            note="'damped' without an amount: any ratio below 1",
        ),
        in_band(
            "4.7",
            "end/middle amplitude ratio IIb / IIa",
            ratio("end_ratio", "IIb", "IIa"),
            1.0,
            math.inf,
            thesis="IIb more curved at head and tail than IIa",
            note="a comparison ('larger'): open above",
        ),
    ]


#: the largest a of the thesis code's S2 (the thesis's own grid, §3.5.2, reaches 10^4; docs/CHOICES.md E19)
CODE_A_MAX = 1e3


def _cot_minimum_ruled_out(en: xr.Dataset) -> str:
    """What the Fig 4.8F corner row has ruled out, with the numbers of this COT* map (docs/CHOICES.md E19)."""
    cot = en["COT"].transpose("a", "b")
    row = cot.isel(b=0).values / float(cot.min())
    log_a = np.log10(cot["a"].values)
    near = log_a[row <= 1.05]
    code = cot.where(cot["a"] <= CODE_A_MAX * (1 + 1e-9), drop=True)
    i, j = np.unravel_index(np.nanargmin(code.values), code.shape) if code.size else (-1, -1)
    on_code_corner = code.size and i == code.sizes["a"] - 1 and j == 0
    return (
        f"the corner a = {cot['a'].values[-1]:.3g} costs {row[-1] - 1:.1%} more than the minimum; on b = "
        f"{float(cot['b'][0]):.3g} COT* stays within 5 % of it over a = 10^[{near.min():.1f}, {near.max():.1f}] "
        f"(the map spans {en.attrs.get('COT_span_decades', math.nan):.1f} decades); on the thesis code's "
        f"a ≤ 10^3 the minimum is {'the corner' if on_code_corner else 'not the corner'}, but §3.5.2 states "
        "a ∈ [10^-2, 10^4] (E19); the discretisation: the minimum stays at a = 10^3.3 at N = 129, 513 and the "
        "thesis's N = 750, Δt = 1e-3, k = 3 without Picard (benchmarks/s2_cot_minimum.py)"
    )


def _cot_spread_ruled_out(en: xr.Dataset) -> str:
    """What the Fig 4.8F straightness row has ruled out: where the spread of ∇ log COT* comes from."""
    cot = en["COT"].transpose("a", "b")
    code = cot.where(cot["a"] <= CODE_A_MAX * (1 + 1e-9), drop=True)
    far = cot.where(cot["a"] >= CODE_A_MAX * (1 - 1e-9), drop=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.log10(cot.values)
    gx, gy = np.gradient(z, np.log10(cot["a"].values), np.log10(cot["b"].values))
    size = np.hypot(gx, gy)
    small = cot["a"].values <= 1.0
    large = cot["a"].values >= CODE_A_MAX * (1 - 1e-9)

    def spread(field: xr.DataArray, **kw) -> float:
        # a gradient needs two grid lines along each axis (a coarse grid may have one a ≥ 10^3)
        if min(field.sizes.values()) < 2:
            return math.nan
        return costs.gradient_direction(field, **kw)[1]

    return (
        f"over a ≤ 10^3 (the thesis code's grid) the spread is {spread(code):.1f}°, weighted by |∇ log COT*| "
        f"(the density of the contour lines a plot draws) {spread(cot, weighted=True):.1f}° over the whole grid; "
        f"the decade a ≥ 10^3 alone spreads by {spread(far):.0f}°, where |∇ log COT*| is "
        f"{np.nanmedian(size[large]):.2g} decade per decade against {np.nanmedian(size[small]):.2g} at a ≤ 1: the "
        "widening bands of §4.3 ('the width of the contour bands expands as a becomes larger'), where a contour "
        "plot draws few lines; the band is not changed, because §4.3 states no region for 'straight and parallel'"
    )


def rows_energetics(en: xr.Dataset) -> list[Row]:
    n_a = en.sizes["a"]
    cells = max(n_a - 1 - int(en.attrs["COT_min_index_x"]), int(en.attrs["COT_min_index_y"]))
    return [
        in_band(
            "4.8B",
            "decades spanned by W",
            en.attrs["W_span_decades"],
            6.5,
            7.5,
            thesis="~7 decades",
            note="rounding of the stated 7 (§4.3 'seven orders of magnitude')",
        ),
        in_band(
            "4.8C",
            "decades spanned by |D_I|",
            en.attrs["D_I_span_decades"],
            9.0,
            11.0,
            thesis="~10 decades",
            note="±1 decade: §4.3 first predicts 'a comparable range' to the nine decades of a and b, then reads "
            "ten off the colour bar",
            ruled_out="D_I is summed over the last period, as W (the energy balance holds to 1e-3)",
        ),
        in_band(
            "4.8D",
            "decades spanned by |D_F|",
            en.attrs["D_F_span_decades"],
            2.5,
            3.5,
            thesis="~3 decades",
            note="rounding of the stated 3",
        ),
        in_band(
            "4.8E",
            "D_I/D at the top-left corner (a_min, b_max)",
            _corner(en["D_I_share"], "min", "max"),
            0.95,
            1.0,
            thesis="D_I/D → 1 top-left",
        ),
        in_band(
            "4.8E",
            "D_I/D at the bottom-right corner (a_max, b_min)",
            _corner(en["D_I_share"], "max", "min"),
            0.0,
            0.05,
            thesis="D_I/D → 0 bottom-right",
            note="the text misplaces this corner (E22)",
        ),
        in_band(
            "4.8F",
            "grid cells between the COT* minimum and the bottom-right corner",
            cells,
            0,
            0,
            thesis="COT* minimal at the bottom-right corner",
            note=f"minimum at a = {en.attrs['COT_min_at_x']:.4g}, b = {en.attrs['COT_min_at_y']:.3g}",
            ruled_out=_cot_minimum_ruled_out(en),
        ),
        in_band(
            "4.8F",
            "circular spread of the direction of ∇log COT* (degrees)",
            en.attrs["COT_gradient_spread_deg"],
            0.0,
            10.0,
            thesis="straight, parallel contours",
            note="straight and parallel read as directions within 10°",
            ruled_out=_cot_spread_ruled_out(en),
        ),
    ]


def rows_regimes_energetics(reg: xr.Dataset, en: xr.Dataset) -> list[Row]:
    share_I = en["D_I_share"].where((reg["regime"] == 1) & (en["b"] > 1e-3 * (1 + 1e-9)))
    return [
        in_band(
            "4.8E",
            "min D_I/D in regime I with b > 1e-3",
            float(share_I.min()),
            0.1,
            1.0,
            thesis="D_I significant throughout regime I",
            note="significant read as at least 10 %",
        )
    ]


#: the MET claims of §4.3 (Vid 4.1, Fig 4.9E) contradict each other (docs/CHOICES.md E46)
MET_DROP = inconsistent(
    "E46: §4.3 says MET at the optimum drops 'by three orders of magnitude' from 'MET = O(10^2)' "
    "('at least a hundred times', struggle regime) until it 'converges to one' (pass-through); from O(10^2) "
    "(10^1.5–10^2.5) to 1 (Eq. 4.13: MET ≥ 1) the drop is 1.5–2.5 decades, not 3"
)


def rows_bmr_scan(scan: xr.Dataset) -> list[Row]:
    regime = scan["regime_opt"].values
    bmr = scan["bmr"].values
    a_opt = scan["a_opt"].values
    met_opt = scan["MET_opt"].values
    u_opt = scan["U_rel_opt"].values
    line = f"b-line {scan.attrs['b_line']:.3g} (E23)"
    rows = [
        in_band(
            "4.9",
            "fraction of BMR* with the global COT minimum on b = b_min",
            scan.attrs["fraction_min_on_bottom_edge"],
            1.0,
            1.0,
            thesis="minimum COT on b = 1e-3 for every BMR",
        ),
        compare(
            "4.9E",
            "regime of the optimum at BMR* = W*min (1 = I, 2 = II, 3 = III)",
            3,
            float(regime[0]),
            abs_tol=0,
            thesis="III",
            note=f"{line}; U/Umax = {u_opt[0]:.3g} at a_opt = {a_opt[0]:.3g}",
            ruled_out="the regime follows U/Umax at a_opt with the thresholds of §4.2 (E21)",
        ),
        compare(
            "4.9E", "regime of the optimum at BMR* = W*max", 1, float(regime[-1]), abs_tol=0, thesis="I", note=line
        ),
        in_band(
            "4.9E",
            "fraction of BMR* steps with a_opt non-increasing",
            float(np.mean(np.diff(a_opt) <= 0)),
            1.0,
            1.0,
            thesis="a_opt moves III → II → I as BMR grows",
        ),
        in_band(
            "4.9E",
            "decades MET at the optimum drops over the scan",
            float(np.log10(met_opt[0] / met_opt[-1])),
            2.5,
            3.5,
            thesis="~3 decades",
            note="rounding of the stated 3",
            cause=MET_DROP,
        ),
        in_band(
            "4.9E",
            "log10 MET at the optimum at BMR* = W*min",
            float(np.log10(met_opt[0])),
            1.5,
            2.5,
            thesis="O(10^2) in III",
            note="O(10^2) read as the nearest decade, 10^1.5–10^2.5",
            ruled_out="MET = 1 + W(a_opt)/BMR* (Eq. 4.13) with BMR* = W*min: it follows how far the optimum "
            "lies from the grid's W minimum",
        ),
        in_band(
            "4.9E",
            "MET at the optimum at BMR* = W*max",
            float(met_opt[-1]),
            1.0,
            1.1,
            thesis="→ 1 in I",
            note="→ 1 read as within 10 % (Eq. 4.13: MET ≥ 1)",
        ),
    ]
    for met_value, where in ((3.0, "water"), (1.7, "agar")):
        bmr_at = crossing(bmr, met_opt, met_value)
        u_at = float(np.interp(np.log10(bmr_at), np.log10(bmr), u_opt)) if np.isfinite(bmr_at) else math.nan
        rows.append(
            in_band(
                "4.9E",
                f"U/Umax at the optimum where MET = {met_value:g} (Laranjeiro, {where})",
                u_at,
                0.5,
                0.95,
                thesis="regime II near the I boundary",
                note="near the boundary read as U/Umax in [0.5, 0.95]",
            )
        )
    for k, (bmr_value, code, label) in enumerate(((0.1, 2, "II"), (10.0, 1, "I"))):
        at = int(np.argmin(np.abs(np.log10(scan["bmr_panel"].values / bmr_value))))
        rows.append(
            compare(
                "4.9" + "CD"[k],
                f"regime of the optimum at BMR* = {bmr_value:g}",
                code,
                float(scan["regime_opt_panel"].values[at]),
                abs_tol=0,
                thesis=label,
                note=line,
            )
        )
    return rows


def headline(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Analysis ``headline_ch4``: Chapter 4's rows as a Dataset over ``row``.

    Inputs: the analysis products ``regimes``, ``energetics``, ``bmr_scan`` and (optional: a missing one
    drops its rows) ``example_profiles``, ``regime_snapshots``.  Option ``grid_note``: appended to the
    note of every row that is not reproduced (e.g. that the smoke grid ran).
    """
    reg, en = inputs["regimes"], inputs["energetics"]
    rows = rows_regimes(reg)
    if inputs.get("example_profiles") is not None:
        rows += rows_example_profiles(inputs["example_profiles"])
    if inputs.get("regime_snapshots") is not None:
        rows += rows_regime_snapshots(inputs["regime_snapshots"])
    rows += rows_energetics(en) + rows_regimes_energetics(reg, en) + rows_bmr_scan(inputs["bmr_scan"])
    return rows_dataset(grid_note(rows, options, "headline_ch4"), chapter="4")
