"""Helpers of several Chapter 5 row builders: a number or NaN, and the rows of the COT saved by swimming slower."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ...headline import compare, in_band

__all__ = ["as_float", "speed_cut_rows", "slow_saving_rows"]


def as_float(value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def speed_cut_rows(
    fig: str, ds: xr.Dataset, first: float, second: float, gain1: float, gain2: float, note: str, reduce=None
) -> list:
    """Rows 'a cut of the top speed by `first` saves ≈ gain1 of the COT, the next `second` ≈ gain2'."""

    def value(name, level):
        v = ds[name].sel(level=level) if np.isclose(ds["level"].values, level).any() else None
        if v is None:
            return math.nan
        return as_float(reduce(v) if reduce is not None else v)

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


def slow_saving_rows(fig: str, quantity: str, gain: xr.DataArray, thesis: str) -> list:
    """Row 'slowing from U/Umax = 0.4 to 0.3 saves a negligible COT', at most 0.05 of COT_max.

    ``gain``: COT_opt/COT_max over ``level``; no row if its levels lack 0.3 or 0.4.
    """
    levels = gain["level"].values
    if not (np.isclose(levels, 0.3).any() and np.isclose(levels, 0.4).any()):
        return []
    return [in_band(fig, quantity, float(gain.sel(level=0.4) - gain.sel(level=0.3)), 0.0, 0.05, thesis=thesis)]
