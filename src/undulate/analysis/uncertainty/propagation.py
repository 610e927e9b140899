"""Step 2, first order: each sample's log10 µ̄_ip solved on the S8 map log10 µ_ip(E, ξ) of the nominal gait."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ..inference import zero_error_line
from .intervals import beyond, censored_crossing

__all__ = ["log10_E_at_xi", "propagate_map"]


def log10_E_at_xi(log_ip: xr.DataArray, xi: float, target: float) -> float:
    """log10 E where log10 µ_ip(E, ξ) = ``target`` at ξ (linear in log10 ξ between grid rows, then along E)."""
    log_xi = np.log10(log_ip["xi"].values)
    row = log_ip.assign_coords(xi=log_xi).interp(xi=math.log10(xi)).values
    return censored_crossing(np.log10(log_ip["E"].values), row, target)


def propagate_map(log_ip: xr.DataArray, targets, xi_slice: float, E_slice: float) -> dict[str, np.ndarray]:
    """First order: the nominal map log10 µ_ip(E, ξ) solved for each target log10 µ̄_ip.

    Returns arrays over the targets: ``log10_E_at_xi`` (ξ = ``xi_slice``), ``log10_xi_at_E``
    (E = ``E_slice``), ``log10_eta`` (constant-η line of the zero set) and ``slope`` (free line).
    A target beyond the map's range gives ±inf (:func:`censored_crossing`; η: beyond every body's µ_ip).
    """
    log_ip = log_ip.transpose("E", "xi")
    log_E, log_xi = np.log10(log_ip["E"].values), np.log10(log_ip["xi"].values)
    row = log_ip.sel(xi=xi_slice).values
    col = log_ip.sel(E=E_slice).values
    targets = np.atleast_1d(np.asarray(targets, float))
    out = {k: np.full(targets.shape, np.nan) for k in ("log10_E_at_xi", "log10_xi_at_E", "log10_eta", "slope")}
    for i, t in enumerate(targets):
        if not np.isfinite(t):
            continue
        out["log10_E_at_xi"][i] = censored_crossing(log_E, row, t)
        out["log10_xi_at_E"][i] = censored_crossing(log_xi, col, t)
        line = zero_error_line(log_ip - t)
        out["log10_eta"][i], out["slope"][i] = line.log10_eta, line.slope
        if not len(line.log10_E):
            out["log10_eta"][i] = beyond(log_ip.values, t)
    return out
