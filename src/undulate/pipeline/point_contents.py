"""What the store keeps of one simulated point (:func:`point_data`): status, message, scalars and
the field variables the sweep's :class:`~undulate.pipeline.sweeps.FieldSpec` selects, over its
time window and ``s`` grid, at its storage precision."""

from __future__ import annotations

import math
from typing import Any, Mapping

from ..model.results import COORD_META, FAILED, USABLE, VARIABLE_META, Status
from .batch_fields import PointData
from .store import SCALAR_KEYS
from .sweeps import FieldSpec, Point

__all__ = ["TIME_EPS", "point_data", "fields_as_stored"]

#: tolerance when selecting time windows on the output grid (in periods)
TIME_EPS = 1e-9


def _status_of(result: Any) -> str:
    status = None
    try:
        status = result.scalars().get("status")
    except Exception:  # noqa: BLE001 - a broken result object is itself a failure
        pass
    status = status or getattr(result, "status", None) or "failed"
    return str(status)


def _time_rows(t: Any, spec: FieldSpec) -> Any:
    """The output samples a field spec keeps (window, then every ``spec.dt``): a slice when they
    are evenly spaced (a view, no copy), else an index array."""
    import numpy as np

    rows = np.arange(len(t))
    if spec.window != "all":
        t_end = float(t[-1])
        t_min = t_end - 1.0 if spec.window == "last_period" else float(spec.window)
        rows = rows[t >= t_min - TIME_EPS * max(1.0, t_end)]
    if spec.dt:
        kept = t[rows]
        phase = (kept - kept[-1]) / spec.dt  # keep the last sample and every spec.dt before it
        rows = rows[np.abs(phase - np.round(phase)) < 1e-6]
    if len(rows) > 1 and np.all(np.diff(rows) == rows[1] - rows[0]):
        return slice(int(rows[0]), int(rows[-1]) + 1, int(rows[1] - rows[0]))
    return rows


def _resample_s(values: Any, s: Any, s_new: Any) -> Any:
    """Linear interpolation along the last axis onto ``s_new``; nodes of ``s_new`` that are nodes
    of ``s`` take the stored value itself (a strided view when all of them are)."""
    import numpy as np

    node = np.minimum(np.searchsorted(s, s_new), len(s) - 1)
    on_node = s[node] == s_new
    if on_node.all():
        step = np.diff(node)
        if len(node) > 1 and np.all(step == step[0]) and step[0] > 0:
            return values[..., int(node[0]) : int(node[-1]) + 1 : int(step[0])]
        return values[..., node]
    hi = np.clip(node, 1, len(s) - 1)
    lo = hi - 1
    y_lo = values[..., lo]
    out = (values[..., hi] - y_lo) / (s[hi] - s[lo]) * (s_new - s[lo]) + y_lo
    out[..., on_node] = values[..., node[on_node]]
    return out


def _select_fields(ds: Any, spec: FieldSpec) -> Any:
    """Keep the field variables (anything with dims) ``spec`` asks for, over its window and grid.

    The path for result objects other than :class:`~undulate.model.results.SimulationResult`
    (test doubles); :func:`_result_arrays` does the same on the arrays directly.
    """
    import numpy as np

    field_vars = [name for name, var in ds.data_vars.items() if var.dims]
    if spec.variables == "all":
        keep = field_vars
    else:
        wanted = set(spec.variables)
        missing = wanted - set(ds.data_vars)
        if missing:
            raise KeyError(
                f"the single-run dataset has no variable(s) {sorted(missing)}; available: {sorted(field_vars)}"
            )
        keep = [name for name in field_vars if name in wanted]
    ds = ds[keep]
    if keep and "t" in ds.dims:
        ds = ds.isel(t=_time_rows(np.asarray(ds["t"].values), spec))
    if keep and spec.s_report and "s" in ds.dims and ds.sizes["s"] != spec.s_report:
        ds = ds.interp(s=np.linspace(0.0, 1.0, spec.s_report))
    return ds


def _result_arrays(result: Any, spec: FieldSpec) -> tuple[dict, dict]:
    """(arrays, coords) of :class:`PointData` straight from a SimulationResult's arrays."""
    import numpy as np

    t, s = np.asarray(result.t, dtype=float), np.asarray(result.s, dtype=float)
    # (dims, source mapping): values are read only for the variables kept, so a lazily built field
    # that the sweep does not store is never computed (model.results.LazyFields)
    available: dict[str, tuple[tuple[str, ...], Mapping[str, Any]]] = {}
    for name in result.fields:
        available[name] = (("t", "s"), result.fields)
    for name in result.series:
        available[name] = (("t",), result.series)
    last = result.last_period or {}
    for name in last:
        if name != "t_last":
            available[name] = (("t_last",), last)
    if spec.variables == "all":
        names = list(available)
    else:
        missing = set(spec.variables) - set(available)
        if missing:
            raise KeyError(
                f"the single-run dataset has no variable(s) {sorted(missing)}; available: {sorted(available)}"
            )
        names = [name for name in available if name in set(spec.variables)]
    rows = _time_rows(t, spec)
    s_new = np.linspace(0.0, 1.0, spec.s_report) if spec.s_report and spec.s_report != len(s) else None
    on_ts = [name for name in names if available[name][0] == ("t", "s")]
    resampled = {}
    for name in on_ts:  # rows first (a view), then s
        values = np.asarray(available[name][1][name])[rows]
        resampled[name] = values if s_new is None else _resample_s(values, s, s_new)
    arrays, dims_used = {}, set()
    for name in names:
        dims, source = available[name]
        values = source[name]
        if name in resampled:
            values = resampled[name]
        elif dims[0] == "t":
            values = np.asarray(values)[rows]
        else:
            values = np.asarray(values)
        units, long_name = VARIABLE_META.get(name, ("1", name))
        arrays[name] = (dims, values, {"units": units, "long_name": long_name})
        dims_used.update(dims)
    grids = {"t": t[rows], "s": s if s_new is None else s_new, "t_last": np.asarray(last.get("t_last", []), float)}
    coords = {
        d: (grids[d], dict(zip(("units", "long_name"), COORD_META[d]))) for d in ("t", "s", "t_last") if d in dims_used
    }
    return arrays, coords


def _dataset_arrays(result: Any, spec: FieldSpec) -> tuple[dict, dict]:
    """(arrays, coords) of :class:`PointData` through the result's Dataset (any result object)."""
    import numpy as np

    ds = _select_fields(result.to_dataset(fields=True), spec)
    arrays = {name: (var.dims, np.asarray(var.values), dict(var.attrs)) for name, var in ds.data_vars.items()}
    used = {d for var in ds.data_vars.values() for d in var.dims}
    coords = {d: (np.asarray(ds[d].values), dict(ds[d].attrs)) for d in used if d in ds.coords}
    return arrays, coords


def _scalar_value(scalars: Mapping[str, Any], key: str) -> float:
    try:
        return float(scalars.get(key, math.nan))
    except (TypeError, ValueError):
        return math.nan


def point_data(point: Point, result: Any, spec: FieldSpec, error: str | None) -> PointData:
    """What the store keeps of one simulated point: status, message, scalars, selected fields.

    Fields are kept only for usable results, at the spec's precision (``spec.dtype`` for the 2-d
    fields; time series and last-period energies stay float64, as their small residuals need).
    """
    import numpy as np

    scalars: dict[str, Any] = {}
    if result is not None:
        try:
            scalars = dict(result.scalars())
        except Exception:  # noqa: BLE001 - a broken result object is a failed point
            scalars, error = {}, error or "the result object has no scalars()"
    status = "failed" if error is not None else _status_of(result)
    try:
        known = Status.of(status)
    except ValueError:
        known = Status.FAILED
    arrays: dict = {}
    coords: dict = {}
    if error is None and known in USABLE:
        if spec.wanted:
            if hasattr(result, "fields") and hasattr(result, "series"):
                arrays, coords = _result_arrays(result, spec)
            else:
                arrays, coords = _dataset_arrays(result, spec)
            for name, (dims, values, attrs) in arrays.items():
                dtype = spec.dtype if len(dims) >= 2 and values.dtype.kind == "f" else values.dtype
                arrays[name] = (dims, np.asarray(values, dtype=dtype), attrs)
        message = str(scalars.get("message") or "")
    else:
        if known not in FAILED:  # ok/retried with an error, or missing/absent: a failure to run
            known = Status.FAILED
        if "t_reached" not in scalars and getattr(result, "t_reached", None) is not None:
            scalars["t_reached"] = result.t_reached
        message = error if error is not None else str(scalars.get("message") or getattr(result, "message", "") or "")
    values = {key: _scalar_value(scalars, key) for key in SCALAR_KEYS}
    if known in FAILED:
        values["U"] = math.nan  # a failed point has no speed, whatever a stand-in says
    return PointData(
        point_id=point.point_id,
        sweep=point.sweep,
        params=point.params.to_dict(),
        status=known.label,
        message=message,
        scalars=values,
        arrays=arrays,
        coords=coords,
    )


def fields_as_stored(ds: Any, spec: FieldSpec) -> Any:
    """A stored point's fields (:func:`~undulate.pipeline.point_views.point_fields`) as a file stored
    with ``spec`` holds them: its variables, time window and step, ``s`` grid and precision.

    A point is simulated once and serves every sweep whose field spec its file covers, so the file a
    sweep reads may be finer than the one it would have written (S2's points stored by
    S2_regime_points: every node and output step of the whole run).  What is computed from the fields
    (the wave kinematics) must not depend on which sweep simulated the point first: it reads this
    view, which applies the writer's own selection (:func:`_time_rows`, :func:`_resample_s`, the cast to
    ``spec.dtype``) to what is stored.  On a file stored with ``spec`` itself the view is that file.
    Where ``s`` must be interpolated from a float32 file the view agrees with a file written with
    ``spec`` to float32 rounding only (the writer interpolated the float64 fields).
    """
    import numpy as np
    import xarray as xr

    names = [name for name, var in ds.data_vars.items() if var.dims]
    if spec.variables != "all":
        missing = set(spec.variables) - set(names)
        if missing:
            raise KeyError(f"the stored fields have no variable(s) {sorted(missing)}; stored: {sorted(names)}")
        names = [name for name in names if name in set(spec.variables)]
    t = np.asarray(ds["t"].values, dtype=float) if "t" in ds.coords else None
    rows = _time_rows(t, spec) if t is not None and len(t) else slice(None)
    s = np.asarray(ds["s"].values, dtype=float) if "s" in ds.coords else None
    s_new = None
    if s is not None and spec.s_report and spec.s_report != len(s):
        s_new = np.linspace(0.0, 1.0, spec.s_report)
    data = {}
    for name in names:
        var = ds.variables[name]
        values = np.asarray(var.values)
        if var.dims[0] == "t":
            values = values[rows]
        if s_new is not None and var.dims[-1] == "s":
            values = _resample_s(values, s, s_new)
        if len(var.dims) >= 2 and values.dtype.kind == "f":
            values = values.astype(spec.dtype, copy=False)
        data[name] = xr.Variable(var.dims, values, var.attrs)
    used = {d for var in data.values() for d in var.dims}
    grids = {"t": None if t is None else t[rows], "s": s if s_new is None else s_new}
    coords = {}
    for d in used:
        if d in ds.coords:
            values = grids.get(d)
            coords[d] = xr.Variable((d,), ds[d].values if values is None else values, ds[d].attrs)
    out = xr.Dataset(data, coords=coords)
    out.attrs = dict(ds.attrs)
    return out
