"""Bytes per point file and the error the storage encoding puts into the wave kinematics.

For a few S2 points (regimes I, II, III; fields over t >= 1 every 0.02 periods on 65 nodes, as the
S2 sweep stores them) and one shape-sweep point (last period only), write the point file with
each candidate encoding, read it back, and compare `point_kinematics` with the float64 result.
Usage: python benchmarks/field_storage.py
"""

from __future__ import annotations

import os
import tempfile

import numpy as np
import xarray as xr

import undulate.pipeline  # noqa: F401  (registers the gait rules)
from undulate.analysis.waves import point_kinematics
from undulate.model.parameters import make_parameters
from undulate.model.solver import simulate_batch
from undulate.pipeline import store
from undulate.pipeline.io import netcdf_attr
from undulate.pipeline.jobs import point_data
from undulate.pipeline.sweeps import FieldSpec, Point


def point_encoding(ds, dtype="float32"):
    """The pipeline's encoding of the 2-d fields (store.COMPRESSIONS, the one this netCDF library has)."""
    return {
        k: {"dtype": dtype, **store.COMPRESSIONS[store.available_compression()]}
        for k, v in ds.data_vars.items()
        if v.ndim >= 2
    }


def _point_dataset(point, result, spec):
    """One point's selected fields in float64 with its parameters and status as attrs."""
    data = point_data(
        point, result, FieldSpec(**{**spec.to_dict(), "variables": tuple(spec.variables), "dtype": "float64"}), None
    )
    ds = xr.Dataset(
        {k: (dims, v, a) for k, (dims, v, a) in data.arrays.items()},
        coords={k: (k, v, a) for k, (v, a) in data.coords.items()},
    )
    ds.attrs = {**{k: netcdf_attr(v) for k, v in data.params.items()}, "status": data.status}
    return ds


FIELDS = ("kappa", "r2", "r3", "u2", "u3")
SPECS = {
    "S2 (t >= 1)": FieldSpec(variables=FIELDS, window=1.0, s_report=65, dt=0.02),
    "shape sweeps (last period)": FieldSpec(variables=FIELDS, window="last_period", s_report=65, dt=0.02),
}
ENCODINGS = {
    "float64": lambda ds: {},
    "float32": lambda ds: {k: {"dtype": "float32"} for k, v in ds.data_vars.items() if v.ndim >= 2},
    "float32 + shuffle + LZ4/zlib (pipeline default)": point_encoding,
    "float64 + shuffle + LZ4/zlib (fields_dtype: float64)": lambda ds: point_encoding(ds, "float64"),
}


def main() -> None:
    points = [(1.0, 0.01), (100.0, 0.01), (1e4, 0.001)]
    params = [make_parameters(a=a, b=b, lam0=1.0, c0=1.0) for a, b in points]
    results = simulate_batch(params)
    with tempfile.TemporaryDirectory() as tmp:
        for label, spec in SPECS.items():
            print(f"\n{label}:")
            for name, encoding in ENCODINGS.items():
                sizes, worst = [], {}
                for (a, b), p, result in zip(points, params, results):
                    point = Point(sweep="bench", point_id="0" * 16, coords={"a": a, "b": b}, params=p)
                    ds = _point_dataset(point, result, spec)
                    reference = point_kinematics(ds)
                    path = os.path.join(tmp, "p.nc")
                    ds.to_netcdf(path, encoding=encoding(ds))
                    sizes.append(os.path.getsize(path))
                    with xr.open_dataset(path) as back:
                        got = point_kinematics(back.load())
                    for key, value in reference.items():
                        if key == "notes" or not np.isfinite(value):
                            continue
                        scale = max(abs(value), 1e-12)
                        worst[key] = max(worst.get(key, 0.0), abs(got[key] - value) / scale)
                top = sorted(worst.items(), key=lambda kv: -kv[1])[:3]
                print(
                    f"  {name:38s} {np.mean(sizes) / 1024:7.1f} KB/point;  largest relative change of the "
                    f"kinematics: " + ", ".join(f"{k} {v:.1e}" for k, v in top)
                )


if __name__ == "__main__":
    main()
