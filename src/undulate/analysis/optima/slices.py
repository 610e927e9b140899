"""The xarray layer: a function of one core slice applied over every extra dim of a labelled Dataset."""

from __future__ import annotations

from typing import Callable, Sequence

import xarray as xr

__all__ = ["map_slices", "slice_coords"]


def map_slices(ds: xr.Dataset, core: Sequence[str], fn: Callable[[xr.Dataset], xr.Dataset]) -> xr.Dataset:
    """Apply ``fn`` to every 2-D ``core`` slice of ``ds``; the extra dims come back as labelled dims."""
    extra = [d for d in ds.dims if d not in core and any(d in ds[v].dims for v in ds.data_vars)]
    if not extra:
        return fn(ds)
    dim = extra[0]
    parts = [map_slices(ds.isel({dim: i}), core, fn) for i in range(ds.sizes[dim])]
    return xr.concat(parts, dim=ds[dim], coords="different", compat="equals")


def slice_coords(sub: xr.Dataset, core: Sequence[str]) -> dict:
    """Scalar coordinates of a slice (e.g. a, b, mu_rel of one frequency), without the core axes."""
    return {name: c for name, c in sub.coords.items() if not set(c.dims) & set(core) and name not in core}
