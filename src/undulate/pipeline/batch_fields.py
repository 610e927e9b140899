"""What a batch of finished points gives the store: their record entries and field arrays
(:class:`PointData`), grouped by field shape (:func:`group_points`), as one Dataset with a leading
``point`` dim (:func:`fields_dataset`) and its compressed netCDF encoding (:func:`fields_encoding`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

__all__ = ["PointData", "group_points", "COMPRESSIONS", "available_compression", "fields_dataset", "fields_encoding"]


@dataclass
class PointData:
    """What one finished point gives the store: record entries and (possibly) field arrays."""

    point_id: str
    sweep: str
    params: dict[str, Any]
    status: str
    message: str
    scalars: dict[str, float | None]
    #: name → (dims without `point`, array, attrs); the arrays are already at storage precision
    arrays: dict[str, tuple[tuple[str, ...], Any, dict]] = field(default_factory=dict)
    #: coordinate name → (array, attrs)
    coords: dict[str, tuple[Any, dict]] = field(default_factory=dict)

    def shape_key(self) -> tuple:
        """Points with equal keys can share one fields file."""
        import numpy as np

        return (
            tuple((k, v[0], np.shape(v[1]), str(np.asarray(v[1]).dtype)) for k, v in sorted(self.arrays.items())),
            tuple((k, np.asarray(v[0]).tobytes()) for k, v in sorted(self.coords.items())),
        )


def group_points(points: Sequence[PointData]) -> list[list[PointData]]:
    """Points of one simulate call split into groups of equal field shapes (order kept); points
    without fields (failed, or none asked for) join the first group."""
    groups: dict[tuple, list[PointData]] = {}
    bare = [p for p in points if not p.arrays]
    for p in points:
        if p.arrays:
            groups.setdefault(p.shape_key(), []).append(p)
    out = list(groups.values())
    if not out:
        return [bare] if bare else []
    out[0].extend(bare)
    return out


#: lossless compression of the stored fields, fastest first (docs/CHOICES.md, "Point storage"): LZ4
#: through the blosc HDF5 filter where the netCDF library has it, else zlib; both with byte shuffle
COMPRESSIONS = {
    "blosc_lz4": {"compression": "blosc_lz4", "complevel": 5, "shuffle": True},
    "zlib": {"zlib": True, "complevel": 4, "shuffle": True},
}


def available_compression() -> str:
    """The first of :data:`COMPRESSIONS` this netCDF library can write and read."""
    import netCDF4

    return "blosc_lz4" if getattr(netCDF4, "__has_blosc_support__", False) else "zlib"


def fields_dataset(points: Sequence[PointData]) -> Any:
    """The fields of a group of points as one Dataset with a leading ``point`` dim (in memory)."""
    import numpy as np
    import xarray as xr

    first = points[0]
    data = {
        "point_id": xr.Variable(
            ("point",),
            np.array([p.point_id for p in points], dtype=object),
            {"long_name": "point identity (results/points/index/<id>)"},
        )
    }
    for name, (dims, _, attrs) in first.arrays.items():
        data[name] = xr.Variable(("point",) + tuple(dims), np.stack([p.arrays[name][1] for p in points]), attrs)
    coords = {name: xr.Variable((name,), values, attrs) for name, (values, attrs) in first.coords.items()}
    return xr.Dataset(data, coords=coords)


def fields_encoding(ds: Any, compression: str) -> dict[str, dict[str, Any]]:
    enc: dict[str, dict[str, Any]] = {"point_id": {"dtype": str}}
    for name, var in ds.data_vars.items():
        if name != "point_id" and var.dtype.kind == "f" and var.ndim >= 3:
            enc[name] = {**COMPRESSIONS[compression], "chunksizes": (1,) + var.shape[1:]}
    return enc
