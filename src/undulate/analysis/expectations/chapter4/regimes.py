"""Chapter 4 rows of the regime map (S2): Figs 4.2–4.6 and the span of Fig 4.8D (§4.2)."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ... import costs
from ...headline import Row, compare, in_band
from .shared import corner, to_zero_rows

__all__ = ["rows_regimes", "HOMOGENEITY", "homogeneous_wavelength_row", "WHITE_AREA_RULED_OUT"]


def _argmax_where(da: xr.DataArray, mask: xr.DataArray) -> tuple[float, float, float]:
    """(max, a, b) of ``da`` where ``mask`` holds (NaN if nowhere)."""
    values = da.where(mask).transpose("a", "b").values
    if not np.isfinite(values).any():
        return math.nan, math.nan, math.nan
    i, j = np.unravel_index(np.nanargmax(values), values.shape)
    return float(values[i, j]), float(da["a"].values[i]), float(da["b"].values[j])


def _rows_phase_4_2(reg: xr.Dataset) -> list[Row]:
    """Fig 4.2: the frequency is 1 everywhere; the phase lag φ̄ and its spread σφ over (a, b)."""
    rows: list[Row] = []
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
    # (quantity, variable, corner of a, corner of b, thesis)
    vanishing = (
        ("φ̄ at the small-(a, b) corner (rad)", "phase_lag_mean", "min", "min", "φ̄ → 0 at small a, b"),
        ("σφ at the small-(a, b) corner (rad)", "phase_lag_std", "min", "min", "σφ → 0 at small a, b"),
    )
    rows += to_zero_rows(reg, "4.2", vanishing, unit=" rad")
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
    return rows


def _rows_amplitude_4_3(reg: xr.Dataset) -> list[Row]:
    """Fig 4.3 (and the span of Fig 4.8D): the amplitude Ā and its spread σA at the corners of (a, b)."""
    rows: list[Row] = []
    rows.append(
        in_band(
            "4.3",
            "Ā/A0 at the small-(a, b) corner",
            corner(reg["A_rel"], "min", "min"),
            0.95,
            1.05,
            thesis="Ā → A0 at small a, b",
        )
    )
    # (quantity, variable, corner of a, corner of b, thesis)
    vanishing = (
        ("σA/Ā at the small-(a, b) corner", "sigma_A_rel", "min", "min", "σA → 0 at small a, b"),
        ("Ā/A0 at the large-(a, b) corner", "A_rel", "max", "max", "Ā → 0 at large a or b"),
    )
    rows += to_zero_rows(reg, "4.3", vanishing)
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
    return rows


def _rows_regime_amplitude_4_5(reg: xr.Dataset) -> list[Row]:
    """Fig 4.5: the speed in regime I, and the amplitude Ā in regimes I and III."""
    rows: list[Row] = []
    regime = reg["regime"]
    rows.append(
        in_band(
            "4.5",
            "U/Umax at the small-(a, b) corner",
            corner(reg["U_rel"], "min", "min"),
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
    return rows


def _rows_wavelength_4_6(reg: xr.Dataset) -> list[Row]:
    """Fig 4.6: λ̄ homogeneous in regime II, below λ0 where heterogeneous."""
    rows: list[Row] = []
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


def rows_regimes(reg: xr.Dataset) -> list[Row]:
    """Rows of Figs 4.2–4.6 and 4.8D from the ``regimes`` product (S2)."""
    return (
        _rows_phase_4_2(reg)
        + _rows_amplitude_4_3(reg)
        + _rows_wavelength_map(reg)
        + _rows_regime_amplitude_4_5(reg)
        + _rows_wavelength_4_6(reg)
    )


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
