"""Helpers of several Chapter 6 and Appendix A products: a sweep's parameters, grid sizes and failed runs."""

from __future__ import annotations

import numpy as np
import xarray as xr

from ....model.results import usable as status_usable

__all__ = ["SLICE_TOLERANCE_DECADES", "sweep_parameter", "sweep_constant", "nearest_on_grid", "grid_sizes", "n_failed"]


#: how far (decades) a requested slice (ξ = 1e-2, E = 1e5, the Fig 6.3F example) may lie from a grid row
SLICE_TOLERANCE_DECADES = 0.05


def sweep_parameter(ds: xr.Dataset, name: str) -> xr.DataArray | float:
    """A parameter of a sweep aggregate: its coordinate when it varies, its attribute when constant."""
    if name in ds.coords or name in ds.data_vars:
        return ds[name]
    if name in ds.attrs:
        return float(ds.attrs[name])
    raise KeyError(f"the sweep {ds.attrs.get('sweep', '')!r} has no parameter {name!r} (coordinate or attribute)")


def sweep_constant(ds: xr.Dataset, name: str) -> float:
    value = sweep_parameter(ds, name)
    if isinstance(value, xr.DataArray):
        values = np.unique(np.round(value.values[np.isfinite(value.values)], 12))
        if len(values) != 1:
            raise ValueError(f"parameter {name!r} varies across the sweep ({values[:4]} …); expected one value")
        return float(values[0])
    return float(value)


def nearest_on_grid(coord: xr.DataArray, value: float, what: str) -> float:
    logs = np.log10(coord.values.astype(float))
    j = int(np.argmin(np.abs(logs - np.log10(value))))
    if abs(logs[j] - np.log10(value)) > SLICE_TOLERANCE_DECADES:
        raise ValueError(f"{what} = {value:g} is not on the grid (nearest {coord.values[j]:g})")
    return float(coord.values[j])


def grid_sizes(*sweeps: xr.Dataset) -> str:
    """The grid sizes of the sweeps, e.g. "S9 21x16x17" (headline notes name the resolution they used)."""
    return ", ".join(f"{ds.attrs.get('sweep', 'sweep')} " + "x".join(str(n) for n in ds["U"].shape) for ds in sweeps)


def n_failed(ds: xr.Dataset) -> int:
    return int((~status_usable(ds["status"])).sum()) if "status" in ds else 0
