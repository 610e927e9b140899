"""Helpers of several Chapter 4 row builders: a value at a corner of the (a, b) grid."""

from __future__ import annotations

import xarray as xr

__all__ = ["corner"]


def corner(da: xr.DataArray, a: str, b: str) -> float:
    """Value at a grid corner: ``a``/``b`` are "min" or "max"."""
    return float(da.isel(a=0 if a == "min" else -1, b=0 if b == "min" else -1).values)
