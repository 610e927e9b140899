"""Chapter 4 rows of the energetics (S2): the COT* map and the dissipation shares of Fig 4.8 (§4.3)."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ... import costs
from ...headline import Row, in_band
from .shared import TO_ZERO, corner

__all__ = ["CODE_A_MAX", "rows_energetics", "rows_regimes_energetics"]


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
            corner(en["D_I_share"], "min", "max"),
            0.95,
            1.0,
            thesis="D_I/D → 1 top-left",
        ),
        in_band(
            "4.8E",
            "D_I/D at the bottom-right corner (a_max, b_min)",
            corner(en["D_I_share"], "max", "min"),
            0.0,
            TO_ZERO,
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
