"""Helpers of several Chapter 4 row builders: a value at a corner of the (a, b) grid, and the reading of "→ 0"."""

from __future__ import annotations

from typing import Iterable

import xarray as xr

from ...headline import Row, in_band

__all__ = ["corner", "TO_ZERO", "to_zero_rows"]


def corner(da: xr.DataArray, a: str, b: str) -> float:
    """Value at a grid corner: ``a``/``b`` are "min" or "max"."""
    return float(da.isel(a=0 if a == "min" else -1, b=0 if b == "min" else -1).values)


#: "→ 0" at a corner of the (a, b) grid read as below this, in the quantity's unit (rad for phases;
#: docs/CHOICES.md, "Headline bands")
TO_ZERO = 0.05


def to_zero_rows(
    ds: xr.Dataset, figure: str, specs: Iterable[tuple[str, str, str, str, str]], unit: str = ""
) -> list[Row]:
    """Rows "X → 0 at a corner", each read as a value in [0, :data:`TO_ZERO`] (in ``unit``, e.g. " rad").

    ``specs``: one (quantity, variable of ``ds``, corner of a, corner of b, thesis) a row, in the table's order.
    """
    return [
        in_band(
            figure,
            quantity,
            corner(ds[variable], a, b),
            0.0,
            TO_ZERO,
            thesis=thesis,
            note=f"→ 0 read as below {TO_ZERO:g}{unit}",
        )
        for quantity, variable, a, b, thesis in specs
    ]
