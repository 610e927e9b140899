"""Simulation jobs: run a chunk of sweep points, one cached netCDF per point.

``results/points/<point_id>.nc`` is the cache.  A point whose file exists is
never simulated again (unless it recorded a failure and ``retry_failed`` is set,
or it lacks field variables the sweep now asks for).  Each point is written
atomically as soon as it finishes, so killing a job loses at most the points
in flight.  Failed points (a :class:`SimulationFailure` from the solver, or an
exception raised while simulating one point) are written too, with NaN scalars
and their status and message, so a sweep always completes and the aggregate
knows which points are missing.

The solver is ``undulate.solver.simulate_batch``; the environment variable
``UNDULATE_SIMULATE_BATCH=module:function`` substitutes another callable with
the same signature (used by the workflow tests to run the pipeline without the
real solver, and handy for benchmarking the scheduling overhead).
"""

from __future__ import annotations

import importlib
import json
import logging
import math
import os
import time
import traceback
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from .. import __version__
from .io import remove_stale_parts, write_json, write_netcdf
from ..model.parameters import NUMERICS_VERSION, Parameters
from ..model.results import SCALAR_KEYS as RESULT_SCALAR_KEYS
from .sweeps import FieldSpec, Point, Sweep

__all__ = [
    "STATUS_CODES",
    "STATUS_FLAG_MEANINGS",
    "SCALAR_KEYS",
    "point_path",
    "chunk_marker_path",
    "mark_recomputed",
    "run_points",
    "run_chunk",
    "load_simulate_batch",
]

log = logging.getLogger("undulate.jobs")

#: status of a sweep cell in the aggregated netCDF (``flag_values``/``flag_meanings``)
STATUS_CODES = {"ok": 0, "retried": 1, "diverged": 2, "failed": 3, "missing": 4, "absent": 5}
STATUS_FLAG_MEANINGS = " ".join(STATUS_CODES)
FAILED_STATUSES = ("diverged", "failed")

#: numeric scalars every point file carries (ARCHITECTURE.md), NaN when failed
SCALAR_KEYS = tuple(key for key in RESULT_SCALAR_KEYS if key not in ("status", "message"))


def point_path(results_dir: str | os.PathLike, pid: str) -> Path:
    return Path(results_dir) / "points" / f"{pid}.nc"


def chunk_marker_path(results_dir: str | os.PathLike, sweep: str, chunk: str) -> Path:
    return Path(results_dir) / "chunks" / sweep / f"{chunk}.json"


def mark_recomputed(sweeps: Sequence[Sweep], pid: str, results_dir: str | os.PathLike) -> list[Path]:
    """After point ``pid`` was recomputed on its own, drop the aggregates that hold it.

    Aggregates depend on the chunk manifests, not on the 10^4 point files, and Snakemake does
    not rerun a job because a file was changed behind its back; a missing aggregate is rebuilt
    (and its figures redrawn) by the next run, now with the new result.  Returns the removed paths.
    """
    removed = []
    for sweep in sweeps:
        path = Path(results_dir) / "sweeps" / f"{sweep.name}.nc"
        if pid in sweep._by_id and path.exists():
            path.unlink()
            removed.append(path)
    return removed


def load_simulate_batch() -> Callable[[list[Parameters]], list[Any]]:
    override = os.environ.get("UNDULATE_SIMULATE_BATCH")
    if override:
        module, _, attr = override.partition(":")
        return getattr(importlib.import_module(module), attr or "simulate_batch")
    from ..model.solver import simulate_batch  # type: ignore[import-not-found]

    return simulate_batch


# --------------------------------------------------------------------------- point files


def _attr_value(value: Any) -> Any:
    """netCDF attributes take numbers and strings only."""
    if isinstance(value, bool):
        return int(value)
    if value is None:
        return ""
    if isinstance(value, (int, float, str)):
        return value
    if hasattr(value, "item"):
        return value.item()
    return json.dumps(value)


def _status_of(result: Any) -> str:
    status = None
    try:
        status = result.scalars().get("status")
    except Exception:  # noqa: BLE001 - a broken result object is itself a failure
        pass
    status = status or getattr(result, "status", None) or "failed"
    return str(status)


def _select_fields(ds: Any, spec: FieldSpec, params: Parameters) -> Any:
    """Keep 0-d scalars always; keep field variables (anything with dims) only as ``spec`` asks."""
    import numpy as np

    field_vars = [name for name, var in ds.data_vars.items() if var.dims]
    if spec.variables == "all":
        keep = field_vars
    else:
        wanted = set(spec.variables)
        missing = wanted - set(ds.data_vars)
        if missing:
            raise KeyError(f"the single-run dataset has no variable(s) {sorted(missing)}; "
                           f"available: {sorted(field_vars)}")
        keep = [name for name in field_vars if name in wanted]
    ds = ds.drop_vars([name for name in field_vars if name not in keep])
    if keep and spec.window == "last_period" and "t" in ds.dims:
        t_end = float(ds["t"].values[-1])
        ds = ds.sel(t=ds["t"] >= t_end - 1.0 - 1e-9 * max(1.0, t_end))
    if keep and spec.s_report and "s" in ds.dims and ds.sizes["s"] != spec.s_report:
        ds = ds.interp(s=np.linspace(0.0, 1.0, spec.s_report))
    if not keep:
        ds = ds.drop_dims(list(ds.dims))
    return ds


def _scalar_dataset(scalars: Mapping[str, Any]) -> Any:
    import xarray as xr

    data = {}
    for key in SCALAR_KEYS:
        value = scalars.get(key, math.nan)
        try:
            value = float(value)
        except (TypeError, ValueError):
            value = math.nan
        data[key] = xr.Variable((), value)
    return xr.Dataset(data)


def _point_dataset(point: Point, result: Any, spec: FieldSpec, error: str | None) -> Any:
    """The dataset cached for one point: scalars, status, message, parameters, provenance."""
    if error is None and hasattr(result, "to_dataset") and _status_of(result) not in FAILED_STATUSES:
        ds = result.to_dataset(fields=spec.wanted)
        ds = _select_fields(ds, spec, point.params)
        scalars = dict(result.scalars())
        for key, value in _scalar_dataset(scalars).data_vars.items():
            if key not in ds.data_vars:
                ds[key] = value
        status = _status_of(result)
        message = str(scalars.get("message") or "")
    else:
        scalars = {}
        if result is not None:
            try:
                scalars = dict(result.scalars())
            except Exception:  # noqa: BLE001
                scalars = {}
            if "t_reached" not in scalars and getattr(result, "t_reached", None) is not None:
                scalars["t_reached"] = result.t_reached
        ds = _scalar_dataset(scalars)
        status = "failed" if error is not None else _status_of(result)
        if status not in STATUS_CODES or status in ("missing", "absent", "ok", "retried"):
            status = "failed"
        message = error if error is not None else str(scalars.get("message") or getattr(result, "message", "") or "")
    attrs = dict(ds.attrs)
    for key, value in point.params.to_dict().items():
        attrs.setdefault(key, _attr_value(value))
    attrs.update(
        point_id=point.point_id,
        status=status,
        message=message,
        numerics_version=NUMERICS_VERSION,
        undulate_version=__version__,
        fields=json.dumps(spec.to_dict()),
        computed_for_sweep=point.sweep,
        created=datetime.now(timezone.utc).isoformat(timespec="seconds"),
    )
    ds.attrs = {k: _attr_value(v) for k, v in attrs.items()}
    return ds


def _cached_ok(path: Path, spec: FieldSpec, retry_failed: bool) -> bool:
    """Whether ``path`` holds a usable result for a sweep with field spec ``spec``."""
    if not path.exists():
        return False
    if not retry_failed and not spec.wanted:
        return True  # cheap path: existence is enough
    import xarray as xr

    try:
        with xr.open_dataset(path) as ds:
            status = str(ds.attrs.get("status", "failed"))
            if status in FAILED_STATUSES:
                return not retry_failed
            if not spec.wanted:
                return True
            have = json.loads(ds.attrs.get("fields", "{}") or "{}")
            if spec.variables == "all":
                ok_vars = have.get("variables") == "all"
            else:
                ok_vars = set(spec.variables) <= {n for n, v in ds.data_vars.items() if v.dims}
            ok_window = have.get("window") == "all" or have.get("window") == spec.window
            ok_s = spec.s_report is None or have.get("s_report") == spec.s_report
            return bool(ok_vars and ok_window and ok_s)
    except (OSError, ValueError, KeyError):
        return False  # unreadable: recompute (writes are atomic, so this is rare)


def run_points(
    points: Sequence[Point],
    results_dir: str | os.PathLike,
    spec: FieldSpec,
    *,
    simulate_batch: Callable[[list[Parameters]], list[Any]] | None = None,
    retry_failed: bool = False,
    force: bool = False,
    batch_size: int = 64,
) -> dict[str, Any]:
    """Simulate the points without a usable cached file; write one file per point.

    Returns ``{"points": {id: status}, "simulated": [...], "cached": [...], "sim_time_s": ...}``.
    ``batch_size`` points are handed to ``simulate_batch`` per call and written
    as soon as that call returns (1 = never lose more than the point in flight).
    """
    results_dir = Path(results_dir)
    remove_stale_parts(results_dir / "points")
    todo: list[Point] = []
    cached: list[str] = []
    for point in points:
        if not force and _cached_ok(point_path(results_dir, point.point_id), spec, retry_failed):
            cached.append(point.point_id)
        else:
            todo.append(point)
    statuses: dict[str, str] = {}
    sim_time = 0.0
    if todo:
        simulate = simulate_batch or load_simulate_batch()
        for start in range(0, len(todo), max(1, batch_size)):
            batch = todo[start:start + max(1, batch_size)]
            tic = time.perf_counter()
            try:
                results = list(simulate([p.params for p in batch]))
                if len(results) != len(batch):
                    raise RuntimeError(f"simulate_batch returned {len(results)} results for {len(batch)} points")
                errors: list[str | None] = [None] * len(batch)
            except Exception as exc:  # noqa: BLE001 - recorded as a failed point, sweep goes on
                if len(batch) > 1:  # isolate the culprit
                    results, errors = [], []
                    for p in batch:
                        try:
                            results.append(simulate([p.params])[0])
                            errors.append(None)
                        except Exception as inner:  # noqa: BLE001
                            results.append(None)
                            errors.append(_describe(inner))
                else:
                    results, errors = [None], [_describe(exc)]
            sim_time += time.perf_counter() - tic
            for point, result, error in zip(batch, results, errors):
                ds = _point_dataset(point, result, spec, error)
                write_netcdf(point_path(results_dir, point.point_id), ds)
                statuses[point.point_id] = ds.attrs["status"]
    for pid in cached:
        statuses[pid] = _read_status(point_path(results_dir, pid))
    ordered = {p.point_id: statuses[p.point_id] for p in points}
    return {"points": ordered, "simulated": [p.point_id for p in todo], "cached": cached, "sim_time_s": sim_time}


def _describe(exc: BaseException) -> str:
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" at {tb[-1].filename}:{tb[-1].lineno}" if tb else ""
    return f"{type(exc).__name__}: {exc}{where}"


def _read_status(path: Path) -> str:
    import xarray as xr

    with xr.open_dataset(path) as ds:
        return str(ds.attrs.get("status", "failed"))


def run_chunk(
    sweep: Sweep,
    chunk: str,
    results_dir: str | os.PathLike,
    *,
    marker: str | os.PathLike | None = None,
    simulate_batch: Callable[[list[Parameters]], list[Any]] | None = None,
    retry_failed: bool = False,
    batch_size: int = 64,
    log_file: str | os.PathLike | None = None,
) -> dict[str, Any]:
    """Run chunk ``chunk`` of ``sweep`` and write its manifest (the Snakemake output).

    The manifest lists every point of the chunk with its status; it is written
    last, so its presence means every point of the chunk has a result file.
    """
    tic = time.perf_counter()
    ids = sweep.chunk_ids(chunk)
    points = [sweep.point(pid) for pid in ids]
    outcome = run_points(points, results_dir, sweep.fields, simulate_batch=simulate_batch,
                         retry_failed=retry_failed, batch_size=batch_size)
    statuses = outcome["points"]
    counts = {key: sum(1 for s in statuses.values() if s == key) for key in ("ok", "retried", "diverged", "failed")}
    elapsed = time.perf_counter() - tic
    line = (f"sweep {sweep.name} chunk {chunk}: {len(ids)} points, {len(outcome['simulated'])} simulated, "
            f"{len(outcome['cached'])} cached; ok {counts['ok']}, retried {counts['retried']}, "
            f"failed {counts['diverged'] + counts['failed']} (diverged {counts['diverged']}); "
            f"simulation {outcome['sim_time_s']:.2f} s of {elapsed:.2f} s")
    log.info(line)
    print(line, flush=True)
    if log_file is not None:
        Path(log_file).parent.mkdir(parents=True, exist_ok=True)
        with open(log_file, "a", encoding="utf-8") as fh:
            fh.write(line + "\n")
            for pid, status in statuses.items():
                if status in FAILED_STATUSES:
                    fh.write(f"  failed point {pid} {sweep.point(pid).coords}: {_read_message(Path(results_dir), pid)}\n")
    manifest = {
        "sweep": sweep.name,
        "chunk": chunk,
        "n_points": len(ids),
        "points": statuses,
        "simulated": outcome["simulated"],
        "counts": counts,
        "n_failed": counts["diverged"] + counts["failed"],
        "sim_time_s": outcome["sim_time_s"],
        "job_time_s": elapsed,
        "numerics_version": NUMERICS_VERSION,
        "undulate_version": __version__,
        "finished": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }
    write_json(marker or chunk_marker_path(results_dir, sweep.name, chunk), manifest)
    return manifest


def _read_message(results_dir: Path, pid: str) -> str:
    import xarray as xr

    with xr.open_dataset(point_path(results_dir, pid)) as ds:
        return str(ds.attrs.get("message", ""))


# --------------------------------------------------------------------------- figure jobs


def _input_summary(path: str) -> dict[str, Any]:
    import xarray as xr

    info: dict[str, Any] = {"path": str(path)}
    if str(path).endswith(".nc") and Path(path).exists():
        with xr.open_dataset(path) as ds:
            for key in ("sweep", "n_points", "n_ok", "n_failed", "n_missing", "sweep_config_hash",
                        "config_hash", "git_commit", "numerics_version", "undulate_version", "created"):
                if key in ds.attrs:
                    value = ds.attrs[key]
                    info[key] = value.item() if hasattr(value, "item") else value
    return info


def run_figure(
    name: str,
    inputs: Mapping[str, str],
    outputs: Mapping[str, str],
    config: Mapping[str, Any],
    *,
    sidecar: str | os.PathLike,
    code_hash: str = "",
    make_figure: Callable[..., Any] | None = None,
) -> dict[str, Any]:
    """Draw figure ``name`` through ``undulate.figures.make_figure`` and write its JSON sidecar.

    ``inputs`` maps names (sweep names) to aggregated netCDF paths and is passed
    on as a list in that order; ``outputs`` maps formats (``pdf``, ``png``, ``gif``)
    to paths.  ``make_figure(name, inputs, outputs, config)`` draws the images and
    returns a dict of facts (fitted slopes, its own ``n_failed`` …); the sidecar
    written here holds that dict plus, per input, the sweep's point counts
    (``n_points``, ``n_failed``, ``n_missing``) and provenance, the total
    ``n_failed_points`` over the inputs, the code fingerprint and our provenance.
    Every output must exist and be non-empty.
    """
    from .provenance import provenance_attrs

    if make_figure is None:
        from ..figures import make_figure  # type: ignore[no-redef]
    tic = time.perf_counter()
    for path in outputs.values():
        Path(path).parent.mkdir(parents=True, exist_ok=True)
    info = make_figure(name, [str(p) for p in inputs.values()], [str(p) for p in outputs.values()], dict(config))
    missing = [p for p in outputs.values() if not Path(p).is_file() or Path(p).stat().st_size == 0]
    if missing:
        raise RuntimeError(f"figure {name}: make_figure did not write {missing}")
    summaries = {key: _input_summary(path) for key, path in inputs.items()}
    data: dict[str, Any] = dict(info) if isinstance(info, Mapping) else {}
    data.update({
        "figure": name,
        "outputs": {fmt: {"path": str(p), "bytes": Path(p).stat().st_size} for fmt, p in outputs.items()},
        "input_sweeps": summaries,
        "n_failed_points": int(sum(int(s.get("n_failed", 0) or 0) for s in summaries.values())),
        "n_missing_points": int(sum(int(s.get("n_missing", 0) or 0) for s in summaries.values())),
        "code_hash": code_hash,
        "options": dict((config.get("figures") or {}).get(name) or {}),
        "provenance": provenance_attrs(config),
        "render_time_s": round(time.perf_counter() - tic, 3),
    })
    data.setdefault("n_failed", data["n_failed_points"])
    data.pop("config", None)  # the full config is large; its hash is in provenance
    write_json(sidecar, data)
    return data
