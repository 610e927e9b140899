"""Chapter 5 rows over frequency and viscosity at a fixed waveform: Fig 5.1 (§5.2.1) and Fig 5.4 (§5.3.1)."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ...headline import compare, in_band
from ...regimes import REGIME_UPPER
from .shared import as_float

__all__ = ["THESIS_FREQUENCY_5_1", "rows_frequency_modulation", "rows_frequency_adaptation"]


#: Fig 5.1B as §5.2.1 prints it: "fmax is approximately five times larger than ... fc, whereas the maximum
#: swimming Umax is only 2.4 larger than Uc" (rows and figure)
THESIS_FREQUENCY_5_1 = {"f_max": 5.0, "U_max": 2.4}


#: "within a factor 2" in decades (log10 2 ≈ 0.3): the band of Fig 5.4's factors, which §5.3.1 states with
#: their decade counts
FACTOR_2 = 0.3


def rows_frequency_modulation(fm: xr.Dataset) -> list:
    f_rel, physical = fm["f_rel"].values, fm["U_phys_rel"].values
    regime = fm["regime_line"].values
    rows = [
        compare(
            "5.1",
            "f_max/f_c (fixed waveform)",
            THESIS_FREQUENCY_5_1["f_max"],
            as_float(fm["f_max"]),
            rel=0.3,
            thesis=f"≈{THESIS_FREQUENCY_5_1['f_max']:g}",
            note=str(fm["f_max_reason"].values)
            or f"E24: f_c = {fm.attrs.get('characteristic')} (x_c = {fm.attrs.get('x_c', math.nan):.3g})",
        ),
        compare(
            "5.1",
            "U_max/U_c",
            THESIS_FREQUENCY_5_1["U_max"],
            as_float(fm["U_max_rel"]),
            rel=0.15,
            thesis=f"≈{THESIS_FREQUENCY_5_1['U_max']:g}",
            note="E24: the ratio depends on where f_c sits on the line",
        ),
    ]
    # "U grows linearly with f in I, sublinearly in II": slope of log U/U_c against log f per regime
    for code, name, low, high, thesis in (
        (1, "I", 0.9, 1.1, "linear (slope 1)"),
        (2, "II", -np.inf, 0.9, "sublinear (< 1)"),
    ):
        pick = (regime == code) & np.isfinite(physical)
        slope = np.polyfit(np.log10(f_rel[pick]), np.log10(physical[pick]), 1)[0] if pick.sum() >= 2 else math.nan
        rows.append(
            in_band(
                "5.1",
                f"d log U / d log f in regime {name}",
                slope,
                low,
                high,
                thesis=thesis,
                note="" if pick.sum() >= 2 else f"fewer than 2 line points in regime {name}",
            )
        )
    cot0 = fm["COT_rel"].sel(beta=0.0).values
    ok = np.isfinite(cot0)
    slope = np.polyfit(np.log10(f_rel[ok]), np.log10(cot0[ok]), 1)[0] if ok.sum() >= 2 else math.nan
    rows.append(in_band("5.1", "d log COT / d log f without BMR", slope, 0.8, 1.2, thesis="COT ∝ f"))
    betas = fm["beta"].values
    small, large = betas[betas > 0].min(), betas.max()
    rows.append(
        compare(
            "5.1",
            f"MET at f_min for small BMR (β = {small:g})",
            2.0,
            as_float(fm["MET_at_f_min"].sel(beta=small)),
            rel=0.15,
            thesis="≈2",
        )
    )
    rows.append(
        in_band(
            "5.1",
            f"MET at f_min for large BMR (β = {large:g})",
            as_float(fm["MET_at_f_min"].sel(beta=large)),
            1.0,
            1.2,
            thesis="→ 1",
        )
    )
    rows.append(
        in_band(
            "5.1",
            f"f_min/f_max for large BMR (β = {large:g})",
            as_float(fm["f_min_rel"].sel(beta=large)),
            0.8,
            1.0,
            thesis="f_min → f_max",
        )
    )
    return rows


def rows_frequency_adaptation(fa: xr.Dataset) -> list:
    cot = fa["COT_path"].sel(beta=0.0)
    mu = fa["mu_rel"].values
    rise = lambda c: math.log10(float(c.values[np.argmax(mu)] / c.values[np.argmin(mu)]))  # noqa: E731
    note = "E26: caption path (a0, b0) = (0.5, 0.02), θ = 2, α = 3"
    factor = "a factor stated with its decade count: within a factor 2, ±0.3 decade (§5.3.1)"
    rows = []
    # the COT rise without and with adaptation: (adapted, which, decades stated, thesis)
    for adapted, which, decades, thesis in (
        (False, "without", 2.0, "~100× ('two orders of magnitude', 'a hundred times')"),
        (True, "with", 1.0, "~10× ('one order of magnitude', 'ten times')"),
    ):
        rows.append(
            in_band(
                "5.4",
                f"log10 COT rise over µ/µ0 ∈ [1, 1e4] {which} adaptation",
                rise(cot.sel(adapted=adapted)),
                decades - FACTOR_2,
                decades + FACTOR_2,
                thesis=thesis,
                thesis_value=decades,
                note=f"{note}; {factor}",
            )
        )
    rows += [
        in_band(
            "5.4",
            "log10 COT_adapted/COT_fixed at µ/µ0 = 1e4",
            math.log10(as_float(fa["COT_ratio"].sel(beta=0.0).isel(mu_rel=int(np.argmax(mu))))),
            -1 - FACTOR_2,
            -1 + FACTOR_2,
            thesis="≈0.1",
            thesis_value=-1.0,
            note="≈0.1 read as within a factor 2, ±0.3 decade",
        ),
        in_band(
            "5.4",
            "COT_adapted/COT_fixed at µ0",
            as_float(fa["COT_ratio"].sel(beta=0.0).isel(mu_rel=int(np.argmin(mu)))),
            0.95,
            1.05,
            thesis="→ 1 at low µ",
        ),
    ]
    # "U independent of µ while in I": spread of U/U0 over the fixed-path points in regime I
    fixed = fa.sel(adapted=False)
    U_star, speed = fixed["U_path"].values, fixed["U_rel_path"].values
    in_I = np.isfinite(speed) & (U_star >= float(fa.attrs.get("upper", REGIME_UPPER)) * np.nanmax(U_star))
    spread = float(np.nanmax(speed[in_I]) - np.nanmin(speed[in_I])) if in_I.sum() >= 2 else math.nan
    rows.append(
        in_band(
            "5.4",
            "spread of U/U0 over the regime-I points of the fixed path",
            spread,
            0.0,
            0.05,
            thesis="U independent of µ in I",
            note=f"{int(in_I.sum())} path points with U* ≥ 0.95 max U*",
        )
    )
    return rows
