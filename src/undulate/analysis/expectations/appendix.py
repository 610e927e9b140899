"""Appendix A expectations (App. A.3–A.4, Figs A.1–A.3): geometric model, shape space in water, drag ratio.

Row builders ``rows_<product>`` read one analysis product each (``geometric_model``,
``c_elegans_shape_water``, ``drag_ratio_fit``); :func:`headline` is the registry's ``headline_appendix``.
Tolerances: ±0.05 for waveform numbers (half the 0.1 shape-grid step) or ±5 % for A (docs/CHOICES.md,
Chapter 6 "Headline tolerances").
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import xarray as xr

from ..headline import Row, compare, grid_limited, grid_note, in_band, reference, rows_dataset
from .chapter6 import rows_with_grids, scalar

__all__ = [
    "headline",
    "rows_geometric_model",
    "rows_c_elegans_shape_water",
    "rows_drag_ratio_fit",
    "cot_excess",
    "cot_valley",
    "THESIS_CHEAPEST",
    "COT_ACCURACY",
]


def rows_geometric_model(ds: xr.Dataset) -> list[Row]:
    note = f"ψ̄ at t = {ds.attrs.get('time')}; integration constant {bool(ds.attrs.get('integration_constant'))} (E35)"
    return [
        in_band(
            "A.1",
            "max |ψ̄ − (2/π)c| at λ = 1, 1/2 [deg]",
            scalar(ds, "psi_whole_wavelength_deviation"),
            0.0,
            0.1,
            thesis="ψ̄ = (2/π)c for λ = 1/n",
            note=note,
        ),
        compare(
            "A.1",
            "ψ̄ at λ = 1, c = 1.4 [deg]",
            51.0,
            scalar(ds, "psi_mean_lam1_c14"),
            abs_tol=0.5,
            note="(2/π)·1.4 rad = 51.07°",
        ),
        in_band("A.1", "correlation of u2,max with cλ", scalar(ds, "u2_corr_c_lam"), 0.95, 1.0, thesis="u2,max ∝ cλ"),
        in_band(
            "A.1",
            "u2,max/max at the top-right corner",
            scalar(ds, "u2_corner"),
            0.999,
            1.0,
            thesis="maximum at the top-right corner",
        ),
        in_band(
            "A.1",
            "u2,max/(2cλ) at c = 0.01",
            scalar(ds, "u2_small_c_ratio"),
            0.99,
            1.01,
            thesis="u2,max ∝ cλ (small-c limit 2cλ, derived here)",
        ),
        in_band(
            "A.1",
            "relative ripple of ψ̄ along λ",
            scalar(ds, "psi_ripple_max"),
            0.0,
            0.2,
            thesis="horizontal bands, modulated by λ",
            note=note,
        ),
    ]


#: the most cost-effective waveform in water that the Fig A.2 caption prints, (λ0,min, A0,min)
THESIS_CHEAPEST = (1.61, 3.8)
#: how far above its minimum the thesis's COT may lie and still be its minimum: the error bounds of §3.5.2
#: (Fig 3.8: ε_U ≤ 1e-3 and ε_W ≤ 1e-3) bound the relative error of COT = (W + BMR)/U by their sum
COT_ACCURACY = 2e-3


def cot_excess(ds: xr.Dataset, lam0: float, A0: float) -> float:
    """COT(λ0, A0)/COT_min − 1 with the BMR of Fig A.2, read off the product's refined COT map (cubic).

    COT_min is that of the polished optimum (``min_U``, ``min_W``); the map ``COT_bmr_rel`` is normalised by
    the fastest waveform's COT.  NaN without the map or outside it.
    """
    if "COT_bmr_rel" not in ds:
        return math.nan
    bmr = scalar(ds, "bmr")
    cot_max = (scalar(ds, "fastest_W") + bmr) / scalar(ds, "fastest_U")
    cot_min = (scalar(ds, "min_W") + bmr) / scalar(ds, "min_U")
    c0 = A0 * lam0 / (2 * math.pi)
    return float(ds["COT_bmr_rel"].interp(lam0_fine=lam0, c0_fine=c0, method="cubic")) * cot_max / cot_min - 1


def cot_valley(ds: xr.Dataset, tol: float) -> tuple[float, float]:
    """The λ0 extent of the refined-map cells whose COT lies within ``tol`` of COT_min (NaN without the map)."""
    if "COT_bmr_rel" not in ds:
        return math.nan, math.nan
    bmr = scalar(ds, "bmr")
    ratio = ((scalar(ds, "fastest_W") + bmr) / scalar(ds, "fastest_U")) / (
        (scalar(ds, "min_W") + bmr) / scalar(ds, "min_U")
    )
    near = (ds["COT_bmr_rel"] * ratio - 1 <= tol).any("c0_fine")
    lam = ds["lam0_fine"].values[near.values]
    return (float(lam.min()), float(lam.max())) if lam.size else (math.nan, math.nan)


def rows_c_elegans_shape_water(ds: xr.Dataset) -> list[Row]:
    note = f"a = {scalar(ds, 'a'):.3f}, b = {scalar(ds, 'b'):.4f}; ±0.05 = half the shape-grid step"
    text = "§6.2 text: λ_max ≈ 1.14, A_max ≈ 7.78"
    grid = (
        f"S7 (λ0 ∈ [{ds['lam0'].values.min():g}, {ds['lam0'].values.max():g}], "
        f"c0 ∈ [{ds['c0'].values.min():g}, {ds['c0'].values.max():g}])"
    )
    fastest = grid_limited(
        f"the fastest waveform sits on the edge {ds['fastest_grid_edge'].values} of {grid}",
        _flag(ds, "fastest_on_grid_edge"),
    )
    cheapest = grid_limited(
        f"the most cost-effective waveform sits on an edge of {grid}", _flag(ds, "min_on_grid_edge")
    )
    valley = cot_valley(ds, COT_ACCURACY)
    return [
        compare("A.2", "λ0,max", 1.13, scalar(ds, "fastest_lam0"), abs_tol=0.05, note=f"{note}; {text}", cause=fastest),
        compare("A.2", "A0,max", 7.84, scalar(ds, "fastest_A0"), rel=0.05, note=text, cause=fastest),
        compare("A.2", "c0,max", 1.41, scalar(ds, "fastest_c0"), abs_tol=0.05, cause=fastest),
        reference(
            "A.2",
            "λ0,min (β = 0.5)",
            THESIS_CHEAPEST[0],
            scalar(ds, "min_lam0"),
            thesis=f"{THESIS_CHEAPEST[0]:g}",
            compared_instead=f"the COT at the caption's (λ0,min, A0,min) = {THESIS_CHEAPEST} (next row): the COT "
            f"valley runs along λ0 at nearly constant A0, and stays within the thesis's accuracy "
            f"{COT_ACCURACY:g} of its minimum over λ0 ∈ [{valley[0]:.3g}, {valley[1]:.3g}], so its λ0 is fixed by "
            "errors the thesis allows (E33)",
            note="BMR = 0.5 W_c, W_c at (λ_c, A_c) (E33)",
        ),
        in_band(
            "A.2",
            f"COT/COT_min − 1 at the caption's (λ0,min, A0,min) = {THESIS_CHEAPEST} (β = 0.5)",
            cot_excess(ds, *THESIS_CHEAPEST),
            0.0,
            COT_ACCURACY,
            thesis="the most efficient waveform",
            note=f"band = ε_U + ε_W, the error bounds of §3.5.2 (Fig 3.8: 1e-3 each) (E33); our minimum at λ0 = "
            f"{scalar(ds, 'min_lam0'):.3f}, A0 = {scalar(ds, 'min_A0'):.3f}",
            cause=cheapest,
        ),
        compare("A.2", "A0,min (β = 0.5)", 3.8, scalar(ds, "min_A0"), rel=0.05, cause=cheapest),
        compare(
            "A.2",
            "c0,min (β = 0.5)",
            0.97,
            scalar(ds, "min_c0"),
            abs_tol=0.05,
            note="c0 = A0 λ0/2π follows λ0 along the valley of constant A0 (E33)",
            cause=cheapest,
        ),
        in_band(
            "A.2",
            "optima (fastest, most cost-effective) on a shape-grid edge",
            _flag(ds, "fastest_on_grid_edge") + _flag(ds, "min_on_grid_edge"),
            0,
            0,
            thesis="both optima inside the shape space (Fig A.2)",
            note=grid,
        ),
    ]


def _flag(ds: xr.Dataset, name: str) -> float:
    return float(ds[name].values) if name in ds else math.nan


#: the Kc range App. A.4.2 reads off the drag-ratio curves, (low, high)
THESIS_KC_RANGE = (3.25, 4.0)


def rows_drag_ratio_fit(ds: xr.Dataset) -> list[Row]:
    clipped = " (confidence range reaches the simulated Kc range)" if ds.attrs.get("range_clipped") else ""
    level = float(ds.attrs.get("level", 0.95))
    instead = (
        "the least-squares Kc inside the thesis's range (first A.3 row): App. A.4.2 reads its range off "
        "curves 0.25 apart and states no criterion, ours is a profile F-test"
    )
    low, high = THESIS_KC_RANGE
    rows = [
        in_band(
            "A.3",
            "least-squares Kc",
            scalar(ds, "Kc_best"),
            low,
            high,
            thesis="Kc ∈ [3.25, 4.0]",
            note=f"RMS residual {scalar(ds, 'rms'):.3f} mm/s, {ds.attrs.get('n_data')} points",
            ruled_out="ξ = 0.01 s, the runs behind the thesis's range (E32)",
        )
    ]
    # the ends of the thesis's range against ours: (end, thesis number, as printed, variable)
    for end, value, text, variable in (("lower", low, "3.25", "Kc_low"), ("upper", high, "4.0", "Kc_high")):
        rows.append(
            reference(
                "A.3",
                f"{end} end of the {level:.0%} Kc range",
                value,
                scalar(ds, variable),
                thesis=text,
                compared_instead=instead,
                note=clipped.strip(" ()"),
            )
        )
    rows.append(
        compare(
            "A.3",
            "RFT Kc of the unconfined body",
            1.51,
            scalar(ds, "Kc_rft"),
            abs_tol=0.01,
            note="E1: Tab 6.2 1.51; App. A.4.2 text 1.40",
        )
    )
    return rows


#: (input, its row builder), in the order of the table
_SECTIONS = (
    ("geometric", rows_geometric_model),
    ("shape_water", rows_c_elegans_shape_water),
    ("drag_fit", rows_drag_ratio_fit),
)


def headline(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Analysis ``headline_appendix``: Appendix A's rows.  Inputs ``geometric``, ``shape_water``, ``drag_fit``."""
    rows = rows_with_grids(inputs, _SECTIONS)
    return rows_dataset(grid_note(rows, options, "headline_appendix"), chapter="A")
