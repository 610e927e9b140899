"""Stored points as Datasets: a point's row of its batch's fields file, with its parameters,
status and provenance as attrs (:func:`point_fields`), and its scalars (:func:`point_dataset`)."""

from __future__ import annotations

import json
import math
from typing import TYPE_CHECKING, Any

from ..model.parameters import NUMERICS_VERSION
from ..model.results import SCALAR_META
from .batch_fields import available_compression
from .batch_record import CorruptBatch

if TYPE_CHECKING:
    from .store import Batch, StoredPoint

__all__ = ["point_fields", "point_dataset", "open_fields"]


def point_fields(stored: StoredPoint, fields: Any = None, *, scalars: bool = False) -> Any:
    """The fields of a stored point (its row of the batch's ``fields`` Dataset) with its attrs
    (parameters, status, message, provenance); with ``scalars`` also its 0-d scalars (units,
    long_name).  Without scalars this is what the wave kinematics read."""
    import xarray as xr

    from .io import netcdf_attr

    data, coords = {}, {}
    if fields is not None and stored.row is not None:
        # plain Variables: iterating data_vars or indexing the Dataset builds a DataArray per name
        variables = fields.variables
        for name, var in variables.items():
            if name != "point_id" and name not in fields.coords:
                data[name] = xr.Variable(var.dims[1:], var.values[stored.row], var.attrs)
                for d in var.dims[1:]:
                    if d not in coords and d in fields.coords:
                        coords[d] = variables[d]
    if scalars:
        for key, value in stored.scalars.items():
            units, long_name = SCALAR_META.get(key, ("1", key))
            data[key] = xr.Variable(
                (), math.nan if value is None else float(value), {"units": units, "long_name": long_name}
            )
    ds = xr.Dataset(data, coords=coords)
    attrs = {k: netcdf_attr(v) for k, v in stored.params.items()}
    attrs.update(
        point_id=stored.point_id,
        status=stored.status,
        message=stored.message,
        numerics_version=NUMERICS_VERSION,
        fields=json.dumps(stored.fields_spec),
        computed_for_sweep=stored.sweep,
        created=stored.batch.created,
        batch=stored.batch.bid,
    )
    ds.attrs = attrs
    return ds


def point_dataset(stored: StoredPoint, fields: Any = None) -> Any:
    """The single-point Dataset of a stored point: :func:`point_fields` with its scalars, named as
    in the single-run dataset (docs/ARCHITECTURE.md)."""
    return point_fields(stored, fields, scalars=True)


def open_fields(batch: Batch) -> Any:
    """The fields file of a verified batch, loaded (it passed its checksum, so HDF5 may parse it)."""
    import xarray as xr

    if batch.fields_path is None:
        return None
    if batch.compression == "blosc_lz4" and available_compression() != "blosc_lz4":
        raise RuntimeError(
            f"{batch.fields_path} is compressed with the blosc LZ4 filter, which this netCDF "
            "library lacks; install the environment of workflow/envs/undulate.yaml (netCDF4 wheels "
            "and conda-forge libnetcdf ship the filter)"
        )
    try:
        with xr.open_dataset(batch.fields_path, engine="netcdf4") as ds:
            return ds.load()
    except FileNotFoundError:
        raise
    except Exception as exc:  # noqa: BLE001 - checksummed but unreadable: written by a broken writer
        raise CorruptBatch(
            batch.record_path, f"fields file unreadable ({type(exc).__name__}: {str(exc)[:80]})"
        ) from None
