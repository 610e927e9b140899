"""Chapter 5 rows of the waveform: Fig 5.2 (the shape grid at the thesis code's (a_c, b_c) = (1, 10^-2.5), E24) and Fig 5.3 (over frequency), §5.2.2."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr
from scipy.interpolate import interp1d

from ...headline import compare, grid_limited, in_band
from ...labels import RAD_TO_DEG
from ...optima import OPTIMAL_F_LIMIT
from .shared import as_float, slow_saving_rows, speed_cut_rows

__all__ = ["rows_waveform_modulation", "POWER_LIMITED_CHANGE", "POWER_LIMITED_NOTE", "rows_frequency_waveform"]


def _edge_cause(product: xr.Dataset, grid: str, prefix: str = "fastest", **at) -> object:
    """grid-limited, applying when the product flags the ``prefix`` optimum on a shape-grid edge."""
    flag = product[f"{prefix}_on_grid_edge"].sel(**at) if f"{prefix}_on_grid_edge" in product else None
    where = (
        str(product["fastest_grid_edge"].sel(**at).values)
        if prefix == "fastest" and "fastest_grid_edge" in product
        else "an edge"
    )
    return grid_limited(
        f"the {prefix} waveform sits on the {grid} edge {where}: the optimum lies beyond the grid",
        as_float(flag) if flag is not None else None,
    )


def _shape_grid(wm: xr.Dataset) -> str:
    return (
        f"S3 (λ0 ∈ [{wm['lam0'].values.min():g}, {wm['lam0'].values.max():g}], "
        f"c0 ∈ [{wm['c0'].values.min():g}, {wm['c0'].values.max():g}])"
    )


def _rows_fastest_5_2(wm: xr.Dataset) -> list:
    """Fig 5.2: the fastest waveform at (a_c, b_c), its ψ̄, and whether it sits on a grid edge."""
    lam_top = as_float(wm["fastest_lam0"])
    psi_top = as_float(wm["fastest_psi_mean"]) * RAD_TO_DEG
    grid = _shape_grid(wm)
    rows = [
        compare("5.2", "λ0,max at (a_c, b_c)", 1.1, lam_top, abs_tol=0.1, thesis="≈1.1", cause=_edge_cause(wm, grid)),
        compare(
            "5.2",
            "ψ̄ at the fastest waveform [deg]",
            50.0,
            psi_top,
            abs_tol=5.0,
            thesis="≈50°",
            note="theory optimum 45° (Eq. 5.3)",
            cause=_edge_cause(wm, grid),
        ),
        in_band(
            "5.2",
            "fastest waveform on a shape-grid edge (1 = yes)",
            as_float(wm["fastest_on_grid_edge"]),
            0,
            0,
            thesis="unique interior maximum",
            note=f"{grid}; flag of analysis.optima.grid_edge",
        ),
    ]
    return rows


def _rows_surface_5_2(wm: xr.Dataset) -> list:
    """Fig 5.2: the ψ̄ band, the u_T,max peak and the lowest COT over the shape grid."""
    rows = []
    x, y = wm.attrs.get("shape_x", "lam0"), wm.attrs.get("shape_y", "c0")
    # the 40–50° band of ψ̄ covers every λ0: per λ0 column, does any c0 give 40° ≤ ψ̄ ≤ 50°?
    psi = wm["psi_deg"].transpose(x, y).values
    covered = []
    for column in psi:
        ok = np.isfinite(column)
        covered.append(bool(ok.sum() >= 2 and column[ok].min() <= 50 and column[ok].max() >= 40))
    rows.append(
        in_band(
            "5.2",
            "fraction of λ0 columns crossing the 40–50° ψ̄ band",
            float(np.mean(covered)),
            1.0,
            1.0,
            thesis="the 40–50° band extends over all λ0",
        )
    )
    # u_T,max peaks at λ0 ≈ 1.3 on the top edge c0 = max
    top_edge = wm["uT_max"].transpose(x, y).values[:, -1]
    lam_grid = wm[x].values
    ok = np.isfinite(top_edge)
    if ok.sum() >= 4:
        fine = np.linspace(lam_grid[ok].min(), lam_grid[ok].max(), 1001)
        lam_uT = float(fine[np.argmax(interp1d(lam_grid[ok], top_edge[ok], kind="cubic")(fine))])
    else:
        lam_uT = float(lam_grid[ok][np.argmax(top_edge[ok])]) if ok.any() else math.nan
    rows.append(
        compare("5.2", "λ0 of the u_T,max peak on the top edge", 1.3, lam_uT, abs_tol=0.15, thesis="≈1.3 at c0 = 1.6")
    )
    cot = wm["COT_grid"].transpose(x, y).values
    i, j = np.unravel_index(np.nanargmin(cot), cot.shape)
    rows.append(
        in_band(
            "5.2",
            "c0 of the lowest COT (no BMR) [grid]",
            float(wm[y].values[j]),
            float(wm[y].values.min()),
            float(wm[y].values.min()),
            thesis="bottom edge c0 = 0.4",
        )
    )
    rows.append(
        in_band(
            "5.2",
            "λ0 of the lowest COT (no BMR) [grid]",
            float(wm[x].values[i]),
            1.0,
            float(wm[x].values.max()),
            thesis="λ0 > 1",
        )
    )
    return rows


def _rows_optimal_5_2(wm: xr.Dataset) -> list:
    """Fig 5.2: the optimal waveforms against the fastest, the COT saving of a speed cut and the BMR minimum."""
    lam_top = as_float(wm["fastest_lam0"])
    rows = []
    gap = np.nanmin(wm["opt_lam0"].values - lam_top) if np.isfinite(wm["opt_lam0"].values).any() else math.nan
    rows.append(
        in_band("5.2", "min over levels of λ0,opt − λ0,max", gap, 0.0, np.inf, thesis="λ0,opt > λ0,max everywhere")
    )
    rows += speed_cut_rows("5.2", wm, 0.1, 0.1, 0.35, 0.10, note="COT_opt/COT_max without BMR (Fig 5.2F dots)")
    rows.append(
        in_band(
            "5.2",
            "U_min/U_max with BMR = 0.1 W_max",
            as_float(wm["min_U_rel"]),
            0.0,
            1.0,
            thesis="interior minimum (Fig 5.2E, F)",
        )
    )
    return rows


def rows_waveform_modulation(wm: xr.Dataset) -> list:
    """Rows of Fig 5.2 from the ``waveform_modulation`` product (S3)."""
    return _rows_fastest_5_2(wm) + _rows_surface_5_2(wm) + _rows_optimal_5_2(wm)


#: §5.2.2 "Amax decreases rapidly with f, mirrored by a rapid increase in λmax": one reading of "rapidly" for
#: both, a relative change of at least 10 % over the power-limited range (docs/CHOICES.md, "Open bands")
POWER_LIMITED_CHANGE = 0.1


POWER_LIMITED_NOTE = (
    "§5.2.2 'Amax decreases rapidly with f, mirrored by a rapid increase in λmax': 'rapidly' read once for both, "
    "at least 10 % over the power-limited range; open on the far side (an ordering, no upper amount)"
)


def _relative_change(v) -> float:
    """(max − min)/mean, NaN for fewer than two finite values."""
    return float((np.nanmax(v) - np.nanmin(v)) / np.nanmean(v)) if np.isfinite(v).sum() >= 2 else math.nan


def _rows_fastest_5_3(fw: xr.Dataset) -> list:
    """Fig 5.3: the fastest waveform over frequency below the power limit, and where the limit starts to bind."""
    rows = []
    free, capped = fw.sel(limit="free"), fw.sel(limit="capped")
    f_rel = fw["f_rel"].values
    unlimited = ~capped["power_limited"].values.astype(bool)
    psi = free["fastest_psi_deg"].values
    x, y = fw.attrs.get("shape_x", "lam0"), fw.attrs.get("shape_y", "A0")
    grid = (
        f"S4 ({x} ∈ [{fw[x].values.min():g}, {fw[x].values.max():g}], {y} ∈ [{fw[y].values.min():g}, "
        f"{fw[y].values.max():g}])"
        if x in fw.variables and y in fw.variables
        else f"the S4 ({x}, {y}) grid"
    )
    low_f = f_rel < OPTIMAL_F_LIMIT
    on_edge = free["fastest_on_grid_edge"].values[low_f] if "fastest_on_grid_edge" in free else np.array([np.nan])
    n_edge = float(np.nansum(on_edge)) if np.isfinite(on_edge).any() else math.nan
    edge = grid_limited(f"{n_edge:g} free fastest waveforms at f/f_c < 4 sit on an edge of {grid}", n_edge)
    rows.append(
        compare(
            "5.3",
            "ψ̄ of the fastest waveform (not power-limited) [deg]",
            50.0,
            float(np.nanmean(psi[unlimited])) if unlimited.any() else math.nan,
            abs_tol=5.0,
            thesis="≈50°",
            cause=edge,
        )
    )
    rows.append(
        in_band(
            "5.3",
            "free fastest waveforms at f/f_c < 4 on a shape-grid edge",
            n_edge,
            0,
            0,
            thesis="check: Fig 5.3A/B read the fastest waveform off the grid",
            note=grid,
            ruled_out="the count is over the product's on_grid_edge flags (analysis.optima.grid_edge)",
        )
    )
    # A_max and λ_max ~constant below the power limit: (symbol, variable, thesis)
    for symbol, variable, thesis in (
        ("A_max", "fastest_A_mean", "~constant (slight rise)"),
        ("λ_max", "fastest_lam_mean", "~constant (slight fall)"),
    ):
        rows.append(
            in_band(
                "5.3",
                f"relative change of {symbol} without the power limit (f/f_c < 4)",
                _relative_change(free[variable].values[low_f]),
                0.0,
                0.25,
                thesis=thesis,
                cause=edge,
            )
        )
    rows.append(
        compare(
            "5.3",
            "f/f_c where the power limit A0 ≤ 12 starts to bind",
            4.0,
            as_float(fw.attrs.get("power_limited_from")),
            rel=0.5,
            thesis="f/f_c > 4 (red band)",
            note="first S4 frequency whose capped fastest waveform sits on A0 = 12 (E24, E25)",
        )
    )
    return rows


def _rows_power_limit_5_3(fw: xr.Dataset) -> list:
    """Fig 5.3: U ∝ f until the power limit, then A_max falls and λ_max rises."""
    rows = []
    capped = fw.sel(limit="capped")
    f_rel = fw["f_rel"].values
    unlimited = ~capped["power_limited"].values.astype(bool)
    u = capped["U_max_rel"].values
    pick = unlimited & np.isfinite(u) & (u > 0)
    slope = np.polyfit(np.log10(f_rel[pick]), np.log10(u[pick]), 1)[0] if pick.sum() >= 2 else math.nan
    rows.append(
        in_band(
            "5.3",
            "d log U_max / d log f before the power limit",
            slope,
            0.85,
            1.15,
            thesis="U ∝ f until the power limit",
        )
    )
    limited = ~unlimited
    if limited.any() and unlimited.any():
        onset, top = int(np.flatnonzero(unlimited)[-1]), len(f_rel) - 1
        A_c, lam_c = capped["fastest_A_mean"].values, capped["fastest_lam_mean"].values
        rows.append(
            in_band(
                "5.3",
                "A_max at the highest f over A_max before the power limit",
                float(A_c[top] / A_c[onset]),
                0.0,
                1.0 - POWER_LIMITED_CHANGE,
                thesis="A_max falls fast when limited",
                note=POWER_LIMITED_NOTE,
            )
        )
        rows.append(
            in_band(
                "5.3",
                "λ_max at the highest f over λ_max before the power limit",
                float(lam_c[top] / lam_c[onset]),
                1.0 + POWER_LIMITED_CHANGE,
                np.inf,
                thesis="λ_max rises fast when limited",
                note=POWER_LIMITED_NOTE,
            )
        )
    return rows


def _rows_optimal_5_3(fw: xr.Dataset) -> list:
    """Fig 5.3: the optimal waveforms below f/f_c = 4 and the COT saving of slowing down."""
    rows = []
    free = fw.sel(limit="free")
    f_rel = fw["f_rel"].values
    low = f_rel < OPTIMAL_F_LIMIT
    if "level" in fw.dims and low.any():
        frequency = fw.attrs.get("frequency_dim", "x")
        sub = free.isel({frequency: np.flatnonzero(low)})
        rows += slow_saving_rows(
            "5.3",
            "COT saving from U/Umax = 0.4 to 0.3 (f/f_c < 4)",
            sub["opt_COT_rel"].mean(frequency),
            thesis="negligible below U/Umax = 0.3",
        )
        rows += speed_cut_rows(
            "5.3",
            sub,
            0.2,
            0.2,
            0.40,
            0.10,
            reduce=lambda v: v.mean(),
            note="COT_opt/COT_max averaged over f/f_c < 4 (Fig 5.3F)",
        )
        A_opt = sub["opt_A_mean"].sel(level=0.5).values if np.isclose(fw["level"].values, 0.5).any() else np.array([])
        rows.append(
            in_band(
                "5.3",
                "relative change of A_opt(U/Umax = 0.5) over f/f_c < 4",
                _relative_change(A_opt),
                0.0,
                0.25,
                thesis="A_opt ~constant in f",
            )
        )
        lam_opt = sub["opt_lam_mean"].sel(level=0.5).values if np.isclose(fw["level"].values, 0.5).any() else []
        trend = (lam_opt[-1] - lam_opt[0]) if len(lam_opt) >= 2 else math.nan
        rows.append(
            in_band(
                "5.3",
                "λ_opt(0.5) at the highest minus the lowest f (f/f_c < 4)",
                trend,
                -np.inf,
                0.0,
                thesis="λ_opt falls with f",
                note="E28: convex or concave",
            )
        )
    return rows


def rows_frequency_waveform(fw: xr.Dataset) -> list:
    """Rows of Fig 5.3 from the ``frequency_waveform`` product (S4, free and power-capped)."""
    return _rows_fastest_5_3(fw) + _rows_power_limit_5_3(fw) + _rows_optimal_5_3(fw)
