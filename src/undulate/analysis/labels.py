"""The attributes every variable of an analysis Dataset carries: one helper for all analysis modules."""

from __future__ import annotations

import math

DIMENSIONLESS = "1"  # the CF units string of a dimensionless quantity
#: radians to the degrees the thesis quotes angles in
RAD_TO_DEG = 180.0 / math.pi


def var_attrs(long_name: str, units: str = DIMENSIONLESS, **extra) -> dict:
    """``{"units", "long_name", **extra}`` for an xarray variable (units in CF notation, "1" if dimensionless)."""
    return {"units": units, "long_name": long_name, **extra}
