"""One netCDF per sweep, built from the cached per-point files.

Layout of ``results/sweeps/<sweep>.nc`` for a grid sweep:

- dims and coordinates = the sweep axes, in declared order (``units``, ``long_name``);
  a sweep that is a union of sub-grids spans the outer product of their
  coordinates, and cells no sub-grid contains have status ``absent``.  With
  ``layout: points`` there is one dim ``point`` instead, the axes are coordinates
  along it, ``in_<grid>`` flags each sub-grid's points and ``is_reference`` marks
  the points of a sub-grid named ``reference``;
- parameters that vary across the sweep without being an axis (e.g. ``a``, ``b``
  on a frequency diagonal) are extra coordinates over the dims; parameters that
  are constant are global attributes under their own names (``T``, ``lam0``, …);
- every scalar of :data:`undulate.pipeline.store.SCALAR_KEYS` (and any other 0-d variable
  the point files carry) as a float variable over the sweep dims, NaN where the
  point failed, is missing or absent (for failed points the bookkeeping scalars
  ``wall_time_s``, ``retries``, ``t_reached``, ``dt_used``, ``N_used`` are kept);
- ``status`` (int8, CF ``flag_values``/``flag_meanings``: ok retried diverged failed
  missing absent), ``message`` and ``point_id`` (strings) over the sweep dims;
- field variables the sweep stores, with their own dims (``t``, ``s``) after the
  sweep dims;
- global attributes: provenance (config hash, sweep config hash, undulate version,
  numerics version, git commit, creation time), ``n_points``, ``n_ok``,
  ``n_failed``, ``n_missing`` and the sweep's own ``attrs``.

For a single-point sweep (no axes, e.g. the showcase) the aggregate is that
point's full dataset with the same provenance attributes added.

Scalars come from the chunk manifests (each lists its points' status and scalars), so building
the aggregate of a 1,891-point sweep reads a handful of JSON files, not 1,891 netCDF files, and
never holds the fields of a big sweep in memory.  Fields are copied in only for sweeps that set
``aggregate_fields`` (small example sweeps), one point file at a time.  The same grid layout
serves the per-point wave kinematics (:func:`kinematics_dataset`).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any, Mapping

from ..model.results import FAILED, USABLE, Status, status_attrs
from ..model.results import SCALAR_META as RESULT_SCALAR_META
from . import store
from .io import read_json, write_netcdf
from .provenance import provenance_attrs
from .store import SCALAR_KEYS
from .sweeps import AXIS_METADATA, Sweep

__all__ = [
    "aggregate_sweep",
    "write_aggregate",
    "kinematics_dataset",
    "write_kinematics",
    "status_names",
    "SCALAR_META",
    "BOOKKEEPING",
    "load_point_datasets",
]

#: scalars kept for failed points too (they describe the attempt, not the physics)
BOOKKEEPING = frozenset({"wall_time_s", "retries", "t_reached", "dt_used", "N_used"})

#: (units, long_name) of every scalar: the model's one table
SCALAR_META = RESULT_SCALAR_META


def status_names(codes: Any) -> Any:
    """Map status codes (array or scalar) back to names."""
    import numpy as np

    names = np.array([s.label for s in Status], dtype=object)
    return names[np.asarray(codes, dtype=int)]


def _sweep_attrs(sweep: Sweep, config: Mapping[str, Any] | None) -> dict[str, Any]:
    attrs: dict[str, Any] = dict(provenance_attrs(config))
    attrs["sweep"] = sweep.name
    attrs["sweep_long_name"] = sweep.long_name
    attrs["sweep_config_hash"] = sweep.config_hash
    attrs["fields"] = json.dumps(sweep.fields.to_dict())
    for key, value in sweep.attrs.items():
        if isinstance(value, bool):
            value = int(value)
        if not isinstance(value, (int, float, str)):
            value = json.dumps(value)
        attrs[key] = value
    return attrs


def load_point_datasets(results_dir: Path, pids) -> dict[str, Any]:
    """{pid: single-point Dataset} of the stored points among ``pids`` (loud on a bad batch)."""
    import sys

    try:
        return {pid: ds for pid, ds in store.load_points(results_dir, pids) if ds is not None}
    except store.CorruptBatch as bad:
        print(f"ERROR: {bad}", file=sys.stderr, flush=True)
        raise


def _layout(sweep: Sweep):
    """(dims, shape, {point id: cell index}) of the aggregate of ``sweep``."""
    if sweep.layout == "points":
        return ["point"], (len(sweep.points),), {p.point_id: (i,) for i, p in enumerate(sweep.points)}
    dims = list(sweep.dims)
    shape = tuple(len(sweep.coords[d]) for d in dims)
    index = {d: {(type(v) is bool, v): i for i, v in enumerate(sweep.coords[d])} for d in dims}
    cells = {p.point_id: tuple(index[d][(type(p.coords[d]) is bool, p.coords[d])] for d in dims) for p in sweep.points}
    return dims, shape, cells


def _as_array(values: list) -> Any:
    import numpy as np

    if all(isinstance(v, bool) for v in values):
        return np.array(values, dtype=bool)
    return np.array(values)


def _coordinates(sweep: Sweep, dims: list[str], shape: tuple[int, ...], cells: dict, attrs: dict) -> dict:
    """Sweep coordinates, plus varying non-axis parameters as coordinates (constant ones go to attrs)."""
    import numpy as np
    import xarray as xr

    coords: dict[str, Any] = {}
    if sweep.layout == "points":
        coords["point"] = xr.Variable("point", np.arange(len(sweep.points)), attrs={"long_name": "sweep point index"})
        for d in sweep.dims:
            units, long_name = sweep.dim_meta.get(d, ("1", d))
            coords[d] = xr.Variable(
                "point", _as_array([p.coords[d] for p in sweep.points]), attrs={"units": units, "long_name": long_name}
            )
        for g in sweep.grid_names:
            coords[f"in_{g}"] = xr.Variable(
                "point",
                np.array([g in p.grids for p in sweep.points]),
                attrs={"long_name": f"point belongs to sub-grid {g!r}"},
            )
        if "reference" in sweep.grid_names:
            coords["is_reference"] = coords["in_reference"].copy()
            coords["is_reference"].attrs = {"long_name": "reference run (sub-grid 'reference')"}
    else:
        for d in dims:
            units, long_name = sweep.dim_meta.get(d, ("1", d))
            coords[d] = xr.Variable(d, _as_array(list(sweep.coords[d])), attrs={"units": units, "long_name": long_name})
    resolved = [p.params.to_dict() for p in sweep.points]
    for key in resolved[0] if resolved else {}:
        values = [r.get(key) for r in resolved]
        if all(v == values[0] for v in values):
            value = values[0]
            attrs.setdefault(key, int(value) if isinstance(value, bool) else value)
        elif key not in coords and all(isinstance(v, (int, float)) for v in values):
            array = np.full(shape, np.nan)
            for point, value in zip(sweep.points, values):
                array[cells[point.point_id]] = float(value)
            units, long_name = AXIS_METADATA.get(key.removeprefix("phys_"), ("1", key))
            coords[key] = xr.Variable(dims, array, attrs={"units": units, "long_name": long_name})
    return coords


def grid_dataset(
    sweep: Sweep,
    records: Mapping[str, Mapping[str, Any]],
    meta: Mapping[str, tuple[str, str]],
    attrs: dict,
    keys: tuple[str, ...] = (),
    keep_failed: frozenset = frozenset(),
) -> Any:
    """Scalars of ``records`` ({point id: {status, message, scalars}}) laid out over the sweep dims.

    Points without a record are ``missing``; cells no sub-grid holds are ``absent``.  Scalars of
    failed points are NaN except the ``keep_failed`` bookkeeping ones.
    """
    import numpy as np
    import xarray as xr

    dims, shape, cells = _layout(sweep)
    status = np.full(shape, Status.ABSENT, dtype=np.int8)
    message = np.full(shape, "", dtype=object)
    pids = np.full(shape, "", dtype=object)
    values: dict[str, np.ndarray] = {k: np.full(shape, np.nan) for k in keys}
    for point in sweep.points:
        cell = cells[point.point_id]
        pids[cell] = point.point_id
        record = records.get(point.point_id)
        if record is None:
            status[cell] = Status.MISSING
            message[cell] = "no result"
            continue
        try:
            code = Status.of(record.get("status", "failed"))
        except ValueError:
            code = Status.FAILED
        status[cell] = code
        message[cell] = str(record.get("message", ""))
        failed = code in FAILED
        for key, value in (record.get("scalars") or {}).items():
            if key not in values:
                values[key] = np.full(shape, np.nan)
            if (not failed or key in keep_failed) and value is not None:
                values[key][cell] = float(value)
    coords = _coordinates(sweep, dims, shape, cells, attrs)
    data = {
        k: xr.Variable(dims, v, attrs=dict(zip(("units", "long_name"), meta.get(k, ("1", k)))))
        for k, v in values.items()
    }
    data["status"] = xr.Variable(dims, status, attrs=status_attrs())
    data["message"] = xr.Variable(dims, message.astype(str), attrs={"long_name": "failure message or notes"})
    data["point_id"] = xr.Variable(
        dims, pids.astype(str), attrs={"long_name": "point identity (results/points/index/<id>)"}
    )
    out = xr.Dataset(data, coords=coords)
    in_sweep = status != Status.ABSENT
    attrs.update(
        layout=sweep.layout,
        n_points=int(in_sweep.sum()),
        n_ok=int(np.isin(status, [int(s) for s in USABLE]).sum()),
        n_failed=int(np.isin(status, [int(s) for s in FAILED]).sum()),
        n_missing=int((status == Status.MISSING).sum()),
    )
    out.attrs = {k: (json.dumps(v) if not isinstance(v, (int, float, str)) else v) for k, v in attrs.items()}
    return out


def _records_from_manifests(manifests) -> dict[str, dict[str, Any]]:
    records: dict[str, dict[str, Any]] = {}
    for path in manifests:
        records.update(read_json(path).get("records") or {})
    return records


def _records_from_points(sweep: Sweep, results_dir: Path) -> dict[str, dict[str, Any]]:
    records = {}
    for point in sweep.points:
        stored = store.lookup(results_dir, point.point_id)
        if stored is not None:
            records[point.point_id] = {"status": stored.status, "message": stored.message, "scalars": stored.scalars}
    return records


def _add_fields(out: Any, sweep: Sweep, results_dir: Path) -> Any:
    """Copy the stored fields of every usable point into ``out`` (small sweeps only)."""
    import numpy as np
    import xarray as xr

    dims, shape, cells = _layout(sweep)
    fields: dict[str, np.ndarray] = {}
    template: dict[str, Any] = {}
    field_coords: dict[str, Any] = {}
    datasets = load_point_datasets(results_dir, [p.point_id for p in sweep.points])
    for point in sweep.points:
        ds = datasets.get(point.point_id)
        if ds is None or Status.of(ds.attrs.get("status", "failed")) not in USABLE:
            continue
        for key, var in ds.data_vars.items():
            if not var.dims:
                continue
            if key not in fields:
                template[key] = var
                fields[key] = np.full(shape + var.shape, np.nan, dtype=np.float64)
                for d in var.dims:
                    if d in ds.coords and d not in field_coords:
                        field_coords[d] = ds[d]
            elif var.shape != template[key].shape:
                raise ValueError(
                    f"sweep {sweep.name}: field {key!r} of point {point.point_id} has shape "
                    f"{var.shape}, others {template[key].shape}; set s_report/fields_window"
                )
            fields[key][cells[point.point_id]] = var.values
    data = {
        key: xr.Variable(dims + list(template[key].dims), values, attrs=dict(template[key].attrs))
        for key, values in fields.items()
    }
    return out.assign_coords({d: v.variable for d, v in field_coords.items()}).assign(data)


def aggregate_sweep(
    sweep: Sweep, results_dir: str | os.PathLike, config: Mapping[str, Any] | None = None, manifests=None
) -> Any:
    """The aggregated :class:`xarray.Dataset` of ``sweep``.

    Scalars come from the chunk ``manifests`` if given (the pipeline's way), else from the point
    files in ``results_dir/points``.
    """
    import xarray as xr

    results_dir = Path(results_dir)
    attrs = _sweep_attrs(sweep, config)

    if sweep.is_single:
        point = sweep.points[0]
        ds = load_point_datasets(results_dir, [point.point_id]).get(point.point_id)
        if ds is not None:
            status = str(ds.attrs.get("status", "failed"))
        else:
            ds = xr.Dataset({k: xr.Variable((), math.nan) for k in SCALAR_KEYS})
            status = "missing"
        ds.attrs.update(attrs)
        ds.attrs.update(
            point_id=point.point_id,
            status=status,
            n_points=1,
            n_ok=int(Status.of(status) in USABLE),
            n_failed=int(Status.of(status) in FAILED),
            n_missing=int(status == Status.MISSING.label),
        )
        for key, (units, long_name) in SCALAR_META.items():
            if key in ds and "units" not in ds[key].attrs:
                ds[key].attrs.update(units=units, long_name=long_name)
        return ds

    records = _records_from_manifests(manifests) if manifests is not None else _records_from_points(sweep, results_dir)
    out = grid_dataset(sweep, records, SCALAR_META, attrs, keys=SCALAR_KEYS, keep_failed=BOOKKEEPING)
    if sweep.aggregate_fields:
        out = _add_fields(out, sweep, results_dir)
    return out


def write_aggregate(
    sweep: Sweep,
    results_dir: str | os.PathLike,
    target: str | os.PathLike,
    config: Mapping[str, Any] | None = None,
    manifests=None,
) -> Any:
    """Aggregate ``sweep`` and write it atomically to ``target``; returns the dataset."""
    ds = aggregate_sweep(sweep, results_dir, config, manifests=manifests)
    encoding = {name: {"dtype": str} for name in ("message", "point_id") if name in ds}
    write_netcdf(target, ds, encoding=encoding or None)
    return ds


def kinematics_dataset(
    sweep: Sweep, tables, meta: Mapping[str, tuple[str, str]], config: Mapping[str, Any] | None = None
) -> Any:
    """The per-point wave kinematics of ``sweep`` over its dims, from its chunk tables
    (``{"records": …, "options": …}`` mappings, or paths of JSON files holding them)."""
    # imported here, not at the top: the estimators and the scipy they need take 0.5 s to import
    # (with xarray already loaded), which the aggregation job, one per sweep, never uses (the
    # kinematics job's fingerprint holds them through KINEMATICS_TARGET)
    from ..analysis.waves import kinematics_options

    attrs = _sweep_attrs(sweep, config)
    attrs["content"] = "per-point wave kinematics (undulate.analysis.waves.point_kinematics)"
    records: dict[str, dict[str, Any]] = {}
    used: set[str] = set()
    for table in tables:
        if not isinstance(table, Mapping):
            table = read_json(table)
        records.update(table.get("records") or {})
        used.add(json.dumps(kinematics_options(table.get("options")), sort_keys=True, default=str))
    if len(used) > 1:  # one sweep, one configuration: chunks computed with other options are stale
        raise ValueError(f"{sweep.name}: kinematics chunk tables were computed with different options: {sorted(used)}")
    if used:  # what the maps' λ̄ cutoff, amplitude estimator, … were (analysis.products.chapter4.wave_maps reads s_cut)
        attrs["kinematics_options"] = used.pop()
    return grid_dataset(sweep, records, meta, attrs, keys=tuple(meta))


def write_kinematics(
    sweep: Sweep,
    tables,
    target: str | os.PathLike,
    meta: Mapping[str, tuple[str, str]],
    config: Mapping[str, Any] | None = None,
    attrs: Mapping[str, Any] | None = None,
) -> Any:
    ds = kinematics_dataset(sweep, tables, meta, config)
    ds.attrs.update(attrs or {})
    write_netcdf(target, ds, encoding={name: {"dtype": str} for name in ("message", "point_id")})
    return ds
