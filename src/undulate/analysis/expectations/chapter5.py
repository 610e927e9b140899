"""Chapter 5 expectations (§5.2–5.3, Figs 5.1–5.8): gait modulation over frequency, waveform, viscosity.

Row builders ``rows_<product>`` read one analysis product each (``frequency_modulation``,
``waveform_modulation``, ``frequency_waveform``, ``frequency_adaptation``, ``viscosity_waveform``);
:func:`headline` is the registry's ``headline_ch5``.  Tolerances: docs/CHOICES.md, Chapter 5 "Headline
rows"; the thesis's own contradictions: "Errata of the headline table"; optima on a shape-grid edge
(the products' ``*_on_grid_edge`` flags) make a miss ``grid-limited``.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
import xarray as xr
from scipy.interpolate import interp1d

from ..headline import compare, grid_limited, grid_note, in_band, inconsistent, rows_dataset
from ..labels import RAD_TO_DEG
from ..optima import OPTIMAL_F_LIMIT
from ..regimes import REGIME_UPPER

__all__ = [
    "headline",
    "rows_frequency_modulation",
    "rows_waveform_modulation",
    "rows_frequency_waveform",
    "rows_frequency_adaptation",
    "rows_viscosity_waveform",
]

_SECTIONS = (
    ("frequency_modulation", "rows_frequency_modulation"),
    ("waveform_modulation", "rows_waveform_modulation"),
    ("frequency_waveform", "rows_frequency_waveform"),
    ("frequency_adaptation", "rows_frequency_adaptation"),
    ("viscosity_waveform", "rows_viscosity_waveform"),
)

#: Fig 5.1B as §5.2.1 prints it: "fmax is approximately five times larger than ... fc, whereas the maximum
#: swimming Umax is only 2.4 larger than Uc" (rows and figure)
THESIS_FREQUENCY_5_1 = {"f_max": 5.0, "U_max": 2.4}
#: the fastest waveforms (λ0, c0) of Fig 5.5 as §5.3.2 prints them, at µ/µ0 = 1 and 10⁴ (rows and figure)
THESIS_FASTEST_5_5 = {1.0: (1.13, 1.40), 1e4: (1.04, 1.75)}
#: tolerance of the rows λ0,max and c0,max of Fig 5.5
FASTEST_5_5_TOL = 0.1
#: U of the thesis's fastest waveform at 10⁴ µ0, (λ0, c0) = (1.04, 1.75), over our U_max there: direct runs at
#: the default numerics (docs/CHOICES.md, "E25 — shape ranges and the power limit"; benchmarks/s5_cot_flatness.py)
THESIS_FASTEST_SPEED_1E4 = 0.990


def headline(inputs: Mapping[str, xr.Dataset], options: Mapping[str, Any]) -> xr.Dataset:
    """Analysis ``headline_ch5``: every Chapter 5 number and expectation (a missing product drops its rows)."""
    rows = [
        row for name, builder in _SECTIONS if inputs.get(name) is not None for row in globals()[builder](inputs[name])
    ]
    return rows_dataset(grid_note(rows, options, "headline_ch5"), chapter="5")


def _f(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def _level(ds: xr.Dataset, name: str, level: float) -> float:
    """``name`` at a speed level (NaN if the level is not part of the product)."""
    levels = ds["level"].values
    hit = np.flatnonzero(np.isclose(levels, level))
    return _f(ds[name].isel(level=hit[0])) if hit.size else math.nan


def _speed_cut_rows(
    fig: str, ds: xr.Dataset, first: float, second: float, gain1: float, gain2: float, note: str, reduce=None
) -> list:
    """Rows 'a cut of the top speed by `first` saves ≈ gain1 of the COT, the next `second` ≈ gain2'."""

    def value(name, level):
        v = ds[name].sel(level=level) if np.isclose(ds["level"].values, level).any() else None
        if v is None:
            return math.nan
        return _f(reduce(v) if reduce is not None else v)

    l1, l2 = round(1 - first, 6), round(1 - first - second, 6)
    cut1 = 1 - value("opt_COT_rel", l1)
    cut2 = value("opt_COT_rel", l1) - value("opt_COT_rel", l2)
    return [
        compare(
            fig, f"COT saving of a {first:.0%} speed cut", gain1, cut1, abs_tol=0.1, thesis=f"≈{gain1:.0%}", note=note
        ),
        compare(
            fig,
            f"further COT saving of the next {second:.0%}",
            gain2,
            cut2,
            abs_tol=0.07,
            thesis=f"≈{gain2:.0%}",
            note=note,
        ),
    ]


def rows_frequency_modulation(fm: xr.Dataset) -> list:
    f_rel, physical = fm["f_rel"].values, fm["U_phys_rel"].values
    regime = fm["regime_line"].values
    rows = [
        compare(
            "5.1",
            "f_max/f_c (fixed waveform)",
            THESIS_FREQUENCY_5_1["f_max"],
            _f(fm["f_max"]),
            rel=0.3,
            thesis=f"≈{THESIS_FREQUENCY_5_1['f_max']:g}",
            note=str(fm["f_max_reason"].values)
            or f"E24: f_c = {fm.attrs.get('characteristic')} (x_c = {fm.attrs.get('x_c', math.nan):.3g})",
        ),
        compare(
            "5.1",
            "U_max/U_c",
            THESIS_FREQUENCY_5_1["U_max"],
            _f(fm["U_max_rel"]),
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
            _f(fm["MET_at_f_min"].sel(beta=small)),
            rel=0.15,
            thesis="≈2",
        )
    )
    rows.append(
        in_band(
            "5.1",
            f"MET at f_min for large BMR (β = {large:g})",
            _f(fm["MET_at_f_min"].sel(beta=large)),
            1.0,
            1.2,
            thesis="→ 1",
        )
    )
    rows.append(
        in_band(
            "5.1",
            f"f_min/f_max for large BMR (β = {large:g})",
            _f(fm["f_min_rel"].sel(beta=large)),
            0.8,
            1.0,
            thesis="f_min → f_max",
        )
    )
    return rows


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
        _f(flag) if flag is not None else None,
    )


def rows_waveform_modulation(wm: xr.Dataset) -> list:
    lam_top = _f(wm["fastest_lam0"])
    psi_top = _f(wm["fastest_psi_mean"]) * RAD_TO_DEG
    grid = (
        f"S3 (λ0 ∈ [{wm['lam0'].values.min():g}, {wm['lam0'].values.max():g}], "
        f"c0 ∈ [{wm['c0'].values.min():g}, {wm['c0'].values.max():g}])"
    )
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
            _f(wm["fastest_on_grid_edge"]),
            0,
            0,
            thesis="unique interior maximum",
            note=f"{grid}; flag of analysis.optima.grid_edge",
        ),
    ]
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
    gap = np.nanmin(wm["opt_lam0"].values - lam_top) if np.isfinite(wm["opt_lam0"].values).any() else math.nan
    rows.append(
        in_band("5.2", "min over levels of λ0,opt − λ0,max", gap, 0.0, np.inf, thesis="λ0,opt > λ0,max everywhere")
    )
    rows += _speed_cut_rows("5.2", wm, 0.1, 0.1, 0.35, 0.10, note="COT_opt/COT_max without BMR (Fig 5.2F dots)")
    rows.append(
        in_band(
            "5.2",
            "U_min/U_max with BMR = 0.1 W_max",
            _f(wm["min_U_rel"]),
            0.0,
            1.0,
            thesis="interior minimum (Fig 5.2E, F)",
        )
    )
    return rows


#: §5.2.2 "Amax decreases rapidly with f, mirrored by a rapid increase in λmax": one reading of "rapidly" for
#: both, a relative change of at least 10 % over the power-limited range (docs/CHOICES.md, "Open bands")
POWER_LIMITED_CHANGE = 0.1
POWER_LIMITED_NOTE = (
    "§5.2.2 'Amax decreases rapidly with f, mirrored by a rapid increase in λmax': 'rapidly' read once for both, "
    "at least 10 % over the power-limited range; open on the far side (an ordering, no upper amount)"
)


def rows_frequency_waveform(fw: xr.Dataset) -> list:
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
    A = free["fastest_A_mean"].values
    lam = free["fastest_lam_mean"].values
    spread = lambda v: float((np.nanmax(v) - np.nanmin(v)) / np.nanmean(v)) if np.isfinite(v).sum() >= 2 else math.nan  # noqa: E731
    rows.append(
        in_band(
            "5.3",
            "relative change of A_max without the power limit (f/f_c < 4)",
            spread(A[low_f]),
            0.0,
            0.25,
            thesis="~constant (slight rise)",
            cause=edge,
        )
    )
    rows.append(
        in_band(
            "5.3",
            "relative change of λ_max without the power limit (f/f_c < 4)",
            spread(lam[low_f]),
            0.0,
            0.25,
            thesis="~constant (slight fall)",
            cause=edge,
        )
    )
    rows.append(
        compare(
            "5.3",
            "f/f_c where the power limit A0 ≤ 12 starts to bind",
            4.0,
            _f(fw.attrs.get("power_limited_from")),
            rel=0.5,
            thesis="f/f_c > 4 (red band)",
            note="first S4 frequency whose capped fastest waveform sits on A0 = 12 (E24, E25)",
        )
    )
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
    low = f_rel < OPTIMAL_F_LIMIT
    if (
        "level" in fw.dims
        and low.any()
        and np.isclose(fw["level"].values, 0.3).any()
        and np.isclose(fw["level"].values, 0.4).any()
    ):
        gain = (
            free["opt_COT_rel"]
            .isel({fw.attrs.get("frequency_dim", "x"): np.flatnonzero(low)})
            .mean(fw.attrs.get("frequency_dim", "x"))
        )
        rows.append(
            in_band(
                "5.3",
                "COT saving from U/Umax = 0.4 to 0.3 (f/f_c < 4)",
                float(gain.sel(level=0.4) - gain.sel(level=0.3)),
                0.0,
                0.05,
                thesis="negligible below U/Umax = 0.3",
            )
        )
    if "level" in fw.dims and low.any():
        sub = free.isel({fw.attrs.get("frequency_dim", "x"): np.flatnonzero(low)})
        rows += _speed_cut_rows(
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
                spread(A_opt),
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


def rows_frequency_adaptation(fa: xr.Dataset) -> list:
    cot = fa["COT_path"].sel(beta=0.0)
    mu = fa["mu_rel"].values
    rise = lambda c: math.log10(float(c.values[np.argmax(mu)] / c.values[np.argmin(mu)]))  # noqa: E731
    note = "E26: caption path (a0, b0) = (0.5, 0.02), θ = 2, α = 3"
    factor = "a factor stated with its decade count: within a factor 2, ±0.3 decade (§5.3.1)"
    rows = [
        in_band(
            "5.4",
            "log10 COT rise over µ/µ0 ∈ [1, 1e4] without adaptation",
            rise(cot.sel(adapted=False)),
            2 - 0.3,
            2 + 0.3,
            thesis="~100× ('two orders of magnitude', 'a hundred times')",
            thesis_value=2.0,
            note=f"{note}; {factor}",
        ),
        in_band(
            "5.4",
            "log10 COT rise over µ/µ0 ∈ [1, 1e4] with adaptation",
            rise(cot.sel(adapted=True)),
            1 - 0.3,
            1 + 0.3,
            thesis="~10× ('one order of magnitude', 'ten times')",
            thesis_value=1.0,
            note=f"{note}; {factor}",
        ),
        in_band(
            "5.4",
            "log10 COT_adapted/COT_fixed at µ/µ0 = 1e4",
            math.log10(_f(fa["COT_ratio"].sel(beta=0.0).isel(mu_rel=int(np.argmax(mu))))),
            -1 - 0.3,
            -1 + 0.3,
            thesis="≈0.1",
            thesis_value=-1.0,
            note="≈0.1 read as within a factor 2, ±0.3 decade",
        ),
        in_band(
            "5.4",
            "COT_adapted/COT_fixed at µ0",
            _f(fa["COT_ratio"].sel(beta=0.0).isel(mu_rel=int(np.argmin(mu)))),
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


#: what the c0,max row at 10⁴ µ0 has ruled out (docs/CHOICES.md E25, E26)
C0_MAX_RULED_OUT = (
    "the grid edge (c0 ≤ 2.4, flag on_grid_edge); a direct 9 × 13 run at 10^4 µ0 (λ0 ∈ [0.7, 1.5], c0 ∈ "
    "[1.2, 2.4], default numerics) puts the maximum at (1.10, 1.99); the caption's adaptation (a0, b0) = "
    "(0.5, 0.02), θ = 2 (E26) moves it beyond c0 = 2.4, not to 1.75; the accuracy: the speed ridge is flat, but the "
    "thesis's (1.04, 1.75) swims at 0.990 of our U_max (benchmarks/s5_cot_flatness.py), ten times the error bound "
    "1e-3 of §3.5.2 below it"
)

#: what the flatness row of Fig 5.7F has ruled out (docs/CHOICES.md E26, "Fig 5.7F flatness"; full configuration,
#: benchmarks/s5_cot_flatness.py)
FLATNESS_RULED_OUT = (
    "branch switches (none at any level or µ, no rival within 2 %); the grid edge (every fastest waveform "
    "interior); the normalisation (COT_opt/COT_max = W_opt/(ℓ W_max) at one f; direct runs at 10^4 µ0 confirm "
    "U, W of the fastest); the caption's adaptation (a0, b0) = (0.5, 0.02), θ = 2 (E26), which gives a spread of "
    "0.18-0.20. About 0.10 is a hump between µ0 and ≈340 µ0 (ℓ = 0.3: 0.390 → 0.485; ℓ = 0.9: 0.624 → 0.722). The rest "
    "comes from the top two µ, where the fastest waveform moves along a flat speed ridge from (0.96, 1.47) to (1.10, "
    "1.99) (thesis 1.75, row c0,max at 1e4 µ0). At 10^4 µ0 the thesis's (1.04, 1.75) swims at 0.990 U_max with "
    "0.84 W_max, so normalised by it the spread is 0.104-0.109. No passage reads 'approximately horizontal' "
    "looser: the same paragraph calls changes of 10 % and 20 % 'minor to moderate'"
)

#: §5.3.2: "Amax and λmax exhibit minor to moderate relative changes of approximately 10% and 20%"; the row's
#: tolerance on the relative change (max − min)/mean of A_max over µ
A_MAX_CHANGE_THESIS, A_MAX_CHANGE_TOL = 0.10, 0.1

#: §5.3.2's A_max change contradicts its c_max and λ_max (docs/CHOICES.md E47)
A_MAX_CHANGE = inconsistent(
    "E47: §5.3.2 gives the emergent c_max ≈ 1.40 'in both limits' and c = Aλ/2π (§5.2.2), so A_max changes "
    "between the limits by the factor λ_max does, inversely; with λ_max changing ≈20 % A_max must change ≈20 % "
    "(1/0.8 = 1.25), not ≈10 %"
)


def rows_viscosity_waveform(vw: xr.Dataset) -> list:
    mu = vw["mu_rel"].values
    lo, hi = int(np.argmin(mu)), int(np.argmax(mu))
    at = lambda name, i: _f(vw[name].isel(mu_rel=i))  # noqa: E731
    c0_range = f"S5 c0 ∈ [{vw['c0'].values.min():g}, {vw['c0'].values.max():g}]"

    def edge(i):
        """The grid-limited cause of a µ's fastest-waveform rows: applies when the product flags its edge."""
        where = str(vw["fastest_grid_edge"].isel(mu_rel=i).values) if "fastest_grid_edge" in vw else ""
        return grid_limited(
            f"the fastest waveform sits on the shape-grid edge {where} ({c0_range}; E25): the "
            "maximum lies beyond the grid",
            at("fastest_on_grid_edge", i),
        )

    (lam_lo, c0_lo), (lam_hi, c0_hi) = THESIS_FASTEST_5_5[1.0], THESIS_FASTEST_5_5[1e4]
    rows = [
        compare(
            "5.5",
            "λ0,max at µ0",
            lam_lo,
            at("fastest_lam0", lo),
            abs_tol=FASTEST_5_5_TOL,
            thesis="1.13",
            cause=edge(lo),
        ),
        compare(
            "5.5",
            "λ0,max at 1e4 µ0",
            lam_hi,
            at("fastest_lam0", hi),
            abs_tol=FASTEST_5_5_TOL,
            thesis="1.04",
            cause=edge(hi),
        ),
        compare(
            "5.5", "c0,max at µ0", c0_lo, at("fastest_c0", lo), abs_tol=FASTEST_5_5_TOL, thesis="1.40", cause=edge(lo)
        ),
        compare(
            "5.5",
            "c0,max at 1e4 µ0",
            c0_hi,
            at("fastest_c0", hi),
            abs_tol=FASTEST_5_5_TOL,
            thesis="1.75",
            note="§5.3.2: 'within the specified range'",
            cause=edge(hi),
            ruled_out=C0_MAX_RULED_OUT,
        ),
        compare(
            "5.5", "emergent c_max at µ0", 1.40, at("fastest_c_mean", lo), abs_tol=0.1, thesis="≈1.40", cause=edge(lo)
        ),
        compare(
            "5.5",
            "emergent c_max at 1e4 µ0",
            1.40,
            at("fastest_c_mean", hi),
            abs_tol=0.1,
            thesis="≈1.40",
            cause=edge(hi),
        ),
        in_band(
            "5.5",
            "fastest waveforms of the S5 µ grid on a shape-grid edge",
            float(np.nansum(vw["fastest_on_grid_edge"].values)) if "fastest_on_grid_edge" in vw else math.nan,
            0,
            0,
            thesis="interior maxima 'within the specified range' (§5.3.2)",
            note=c0_range,
            ruled_out="the count is over the product's on_grid_edge flags (analysis.optima.grid_edge)",
        ),
    ]
    levels = vw["level"].values
    slow = float(levels.min())
    rows.append(
        compare(
            "5.5",
            f"λ0,opt at µ0 (U/Umax = {slow:g})",
            1.6,
            _f(vw["opt_lam0"].isel(mu_rel=lo).sel(level=slow)),
            abs_tol=0.2,
            thesis="→ ≈1.6",
        )
    )
    rows.append(
        compare(
            "5.5",
            f"λ0,opt at 1e4 µ0 (U/Umax = {slow:g})",
            0.6,
            _f(vw["opt_lam0"].isel(mu_rel=hi).sel(level=slow)),
            abs_tol=0.2,
            thesis="→ ≈0.6",
        )
    )
    c_opt = vw["opt_c0"].isel(mu_rel=lo).values
    ok = np.isfinite(c_opt)
    corr = float(np.corrcoef(levels[ok], c_opt[ok])[0, 1]) if ok.sum() >= 3 else math.nan
    rows.append(
        in_band(
            "5.5", "correlation of c0,opt with the speed level at µ0", corr, 0.5, 1.0, thesis="c0,opt falls with speed"
        )
    )

    def spread(v):
        return float((np.nanmax(v) - np.nanmin(v)) / np.nanmean(v))

    rows.append(
        compare(
            "5.7",
            "relative change of A_max over µ",
            A_MAX_CHANGE_THESIS,
            spread(vw["fastest_A_mean"].values),
            abs_tol=A_MAX_CHANGE_TOL,
            thesis="≈10 %",
            cause=A_MAX_CHANGE,
        )
    )
    rows.append(
        compare(
            "5.7",
            "relative change of λ_max over µ",
            0.20,
            spread(vw["fastest_lam_mean"].values),
            abs_tol=0.1,
            thesis="≈20 %",
        )
    )
    rows.append(
        compare(
            "5.7",
            "ψ̄ of the fastest waveform, mean over µ [deg]",
            50.0,
            float(np.nanmean(vw["fastest_psi_deg"].values)),
            abs_tol=5.0,
            thesis="≈50°",
        )
    )
    rows.append(
        in_band("5.7", "U_max/U_0,max at 1e4 µ0", at("U_max_rel", hi), 0.0, 0.5, thesis="U_max falls with µ (f falls)")
    )
    mid = 0.5 if np.isclose(levels, 0.5).any() else float(levels[len(levels) // 2])
    A_opt = vw["opt_A_mean"].sel(level=mid).values
    lam_opt = vw["opt_lam_mean"].sel(level=mid).values
    rows.append(
        in_band(
            "5.7",
            f"A_opt({mid:g}) at 1e4 µ0 over µ0",
            float(A_opt[hi] / A_opt[lo]),
            1.0,
            np.inf,
            thesis="A_opt rises with µ",
        )
    )
    rows.append(
        in_band(
            "5.7",
            f"λ_opt({mid:g}) at 1e4 µ0 over µ0",
            float(lam_opt[hi] / lam_opt[lo]),
            0.0,
            1.0,
            thesis="λ_opt falls with µ",
        )
    )
    rows += _speed_cut_rows(
        "5.7", vw, 0.1, 0.1, 0.35, 0.10, reduce=lambda v: v.mean(), note="COT_opt/COT_max averaged over µ (Fig 5.7F)"
    )
    flat = float(np.nanmax(vw["opt_COT_rel"].max("mu_rel") - vw["opt_COT_rel"].min("mu_rel")))
    rows.append(
        in_band(
            "5.7",
            "largest spread of COT_opt/COT_max over µ (any level)",
            flat,
            0.0,
            0.1,
            thesis="lines ~flat in µ",
            note="§5.3.2 'approximately horizontal': the spread max − min over µ, at most 0.1",
            ruled_out=FLATNESS_RULED_OUT,
        )
    )
    gain = vw["opt_COT_rel"].mean("mu_rel")
    if np.isclose(levels, 0.3).any() and np.isclose(levels, 0.4).any():
        rows.append(
            in_band(
                "5.7",
                "COT saving from U/Umax = 0.4 to 0.3",
                float(gain.sel(level=0.4) - gain.sel(level=0.3)),
                0.0,
                0.05,
                thesis="negligible below 0.3 (U_min/U_max ≈ 0.3)",
            )
        )
    share = vw["opt_D_I_share"].sel(level=mid).values
    rows.append(
        in_band(
            "5.8", f"D_I/D of the optimal waveform ({mid:g}) at µ0", float(share[lo]), 0.7, 1.0, thesis="→ 1 at low µ"
        )
    )
    rows.append(
        in_band(
            "5.8",
            f"D_I/D of the optimal waveform ({mid:g}) at 1e4 µ0",
            float(share[hi]),
            0.0,
            0.3,
            thesis="→ 0 at high µ",
        )
    )
    monotone = float(np.all(np.diff(share[np.isfinite(share)]) <= 1e-3))
    rows.append(in_band("5.8", "D_I/D decreasing in µ (1 = yes)", monotone, 1, 1, thesis="sigmoid 1 → 0"))
    return rows
