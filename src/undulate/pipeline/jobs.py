"""Simulation jobs: run a chunk of sweep points, one cached netCDF per point.

``results/points/<point_id>.nc`` is the cache.  A point whose file exists is
never simulated again (unless it recorded a failure and ``retry_failed`` is set,
or it lacks field variables the sweep now asks for).  Each point is written
atomically as soon as it finishes, so killing a job loses at most the points
in flight.  Failed points (a :class:`SimulationFailure` from the solver, or an
exception raised while simulating one point) are written too, with NaN scalars
and their status and message, so a sweep always completes and the aggregate
knows which points are missing.

A cached file is *verified* before it is trusted: it must open, carry the point id it is
named by, the current numerics version and parameters that hash to that id.  A file that
fails (truncated by a full disk, empty, copied from another project) is moved aside to
``results/quarantine/`` and the point is simulated again; the chunk log and manifest name it.

What jobs share is the point cache: two sweeps (or two invocations, or two cluster jobs) may
need the same point at the same time.  Each point is therefore simulated, written or moved
aside only by the holder of its lock (``results/locks/<point_id>.lock``, a POSIX ``lockf``
lock, which NFS supports); a job that finds a point locked by another job goes on with its
other points and afterwards waits for that one, then reuses the file the other job wrote.
Per-point locks (not one lock per ``results/``) keep chunk jobs of one run parallel.  Chunk
manifests and aggregates need no lock: each has exactly one writer, the Snakemake job that
declares it.

Before anything is simulated the results directory is checked to be writable
(:func:`ensure_writable`), so a read-only or misnamed ``results/`` fails at once with a clear
:class:`ResultsDirError` rather than after the first batch.

The simulator is ``undulate.model.solver.simulate_batch`` unless the config key ``simulator``
names another ``module:function`` with the same signature (the workflow tests use a fake).

Stored fields are float32 with zlib compression and byte shuffling (docs/CHOICES.md, "Field
storage": the kinematics agree with float64 fields to better than 1e-5 relative).
"""

from __future__ import annotations

import contextlib
import errno
import importlib
import json
import logging
import math
import os
import time
import traceback
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

from .. import __version__
from .io import netcdf_attr, remove_stale_parts, write_json, write_netcdf
from ..model.parameters import NUMERICS_VERSION, Parameters
from ..model.results import SCALAR_KEYS as RESULT_SCALAR_KEYS
from .sweeps import FieldSpec, Point, Sweep

__all__ = [
    "DEFAULT_SIMULATOR",
    "verify_point_file",
    "quarantine",
    "ensure_writable",
    "check_results_dir",
    "ResultsDirError",
    "point_lock",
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

#: numeric scalars every point file carries (docs/ARCHITECTURE.md), NaN when failed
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


DEFAULT_SIMULATOR = "undulate.model.solver:simulate_batch"
#: float32 keeps ~7 significant digits, far below the 1e-3 accuracy of the default numerics
FIELD_COMPRESSION = {"zlib": True, "complevel": 4, "shuffle": True}
#: tolerance when selecting time windows on the output grid (in periods)
TIME_EPS = 1e-9


def load_simulate_batch(simulator: str | None = None) -> Callable[[list[Parameters]], list[Any]]:
    """The ``module:function`` named by ``simulator`` (default: the real solver)."""
    module, _, attr = (simulator or DEFAULT_SIMULATOR).partition(":")
    return getattr(importlib.import_module(module), attr or "simulate_batch")


# --------------------------------------------------------------------------- point files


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
    if keep and "t" in ds.dims and spec.window != "all":
        t_end = float(ds["t"].values[-1])
        t_min = t_end - 1.0 if spec.window == "last_period" else float(spec.window)
        ds = ds.sel(t=ds["t"] >= t_min - TIME_EPS * max(1.0, t_end))
    if keep and spec.dt and "t" in ds.dims:
        t = ds["t"].values
        phase = (t - t[-1]) / spec.dt  # keep the last sample and every spec.dt before it
        ds = ds.isel(t=np.flatnonzero(np.abs(phase - np.round(phase)) < 1e-6))
    if keep and spec.s_report and "s" in ds.dims and ds.sizes["s"] != spec.s_report:
        ds = ds.interp(s=np.linspace(0.0, 1.0, spec.s_report))
    if not keep:
        ds = ds.drop_dims(list(ds.dims))
    return ds


def point_encoding(ds: Any, dtype: str = "float32") -> dict[str, dict[str, Any]]:
    """netCDF encoding of a point file: 2-d fields as ``dtype`` + zlib; time series, scalars, coordinates as they are."""
    # only 2-d fields (t, s) are narrowed: 1-d time series such as the power balance residual
    # (~1e-6 of W) would drown in float32 round-off, and they are small anyway
    return {name: {"dtype": dtype, **FIELD_COMPRESSION} for name, var in ds.data_vars.items()
            if var.ndim >= 2 and var.dtype.kind == "f"}


def _scalar_value(scalars: Mapping[str, Any], key: str) -> float:
    try:
        return float(scalars.get(key, math.nan))
    except (TypeError, ValueError):
        return math.nan


def _scalar_dataset(scalars: Mapping[str, Any]) -> Any:
    import xarray as xr

    return xr.Dataset({key: xr.Variable((), _scalar_value(scalars, key)) for key in SCALAR_KEYS})


def _point_dataset(point: Point, result: Any, spec: FieldSpec, error: str | None) -> Any:
    """The dataset cached for one point: scalars, status, message, parameters, provenance."""
    if error is None and hasattr(result, "to_dataset") and _status_of(result) not in FAILED_STATUSES:
        ds = result.to_dataset(fields=spec.wanted)
        ds = _select_fields(ds, spec, point.params)
        scalars = dict(result.scalars())
        import xarray as xr

        missing = {key: xr.Variable((), _scalar_value(scalars, key)) for key in SCALAR_KEYS if key not in ds.data_vars}
        if missing:  # a real result carries every scalar already; only stand-ins lack some
            ds = ds.assign(missing)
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
        attrs.setdefault(key, netcdf_attr(value))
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
    ds.attrs = {k: netcdf_attr(v) for k, v in attrs.items()}
    return ds


def verify_point_file(path: Path, pid: str | None = None) -> tuple[bool, str, Any]:
    """Check a cached point file; returns ``(good, reason, attrs)``.

    Good means: it opens, its ``point_id`` attribute is its file name, it was written with the
    current numerics version, and its stored parameters hash to that id.
    """
    import xarray as xr

    from ..model.parameters import parameters_from_dict
    from .identity import point_id

    pid = pid or path.stem
    if not path.exists():
        return False, "missing", None
    if path.stat().st_size == 0:
        return False, "empty file", None
    try:
        with xr.open_dataset(path) as ds:
            attrs = dict(ds.attrs)
            scalars = {k: float(v.values) for k, v in ds.data_vars.items() if not v.dims and v.dtype.kind == "f"}
            field_names = [k for k, v in ds.data_vars.items() if v.dims]
    except Exception as exc:  # noqa: BLE001 - any read error means the file cannot be trusted
        return False, f"unreadable ({type(exc).__name__}: {str(exc)[:120]})", None
    if str(attrs.get("point_id", "")) != pid:
        return False, f"holds point {attrs.get('point_id')!r}, not {pid!r}", attrs
    if str(attrs.get("numerics_version", "")) != NUMERICS_VERSION:
        return False, f"numerics version {attrs.get('numerics_version')!r} is not {NUMERICS_VERSION!r}", attrs
    try:
        stored = parameters_from_dict(attrs)
    except Exception as exc:  # noqa: BLE001
        return False, f"stored parameters invalid ({exc})", attrs
    if point_id(stored) != pid:
        return False, "stored parameters do not hash to the file's id", attrs
    attrs["_scalars"] = scalars
    attrs["_fields"] = field_names
    return True, "ok", attrs


def quarantine(results_dir: str | os.PathLike, path: Path) -> Path:
    """Move a bad cached file aside (kept for inspection) so the point counts as missing."""
    target_dir = Path(results_dir) / "quarantine"
    target_dir.mkdir(parents=True, exist_ok=True)
    target = target_dir / f"{path.name}.{datetime.now(timezone.utc).strftime('%Y%m%dT%H%M%S%f')}"
    os.replace(path, target)
    return target


class ResultsDirError(OSError):
    """The results directory cannot be written; raised before any simulation starts."""

    def __str__(self) -> str:  # the message alone, without OSError's "[Errno n]" prefix
        return str(self.strerror)


def ensure_writable(results_dir: str | os.PathLike, *subdirs: str) -> None:
    """Create ``results_dir/<subdir>`` and prove each writable with a probe file, or raise.

    A probe write (not :func:`os.access`) is the only test that also catches read-only mounts,
    a full disk and ``results_dir`` naming a file.
    """
    for sub in subdirs or ("",):
        directory = Path(results_dir) / sub
        try:
            directory.mkdir(parents=True, exist_ok=True)
            with open(directory / f".write-probe.{os.getpid()}", "wb") as fh:
                fh.write(b"probe")
                fh.flush()
                os.fsync(fh.fileno())
            os.unlink(fh.name)
        except OSError as exc:
            raise ResultsDirError(
                exc.errno or errno.EIO,
                f"the results directory {str(results_dir)!r} is not writable ({directory}: "
                f"{type(exc).__name__}: {exc.strerror or exc}); nothing was simulated. Fix its permissions or "
                f"free space, or choose another one with `--config results_dir=DIR`") from None


def check_results_dir(results_dir: str | os.PathLike) -> None:
    """Fail fast (while the workflow parses, creating nothing) if ``results_dir`` cannot be written.

    The nearest existing ancestor must be a writable directory: a ``results_dir`` below a
    regular file, on a read-only mount or without write permission is refused here, before
    Snakemake lists the outputs.
    """
    path = Path(results_dir).absolute()
    existing = path
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    problem = None
    if not existing.is_dir():
        problem = f"{existing} is not a directory"
    elif not os.access(existing, os.W_OK | os.X_OK):
        problem = f"{existing} is not writable by this user (or is on a read-only file system)"
    if problem:
        raise ResultsDirError(errno.EACCES, f"the results directory {str(results_dir)!r} cannot be written: {problem}; "
                                            "nothing was simulated. Choose another one with `--config results_dir=DIR`")


_LOCKS_UNSUPPORTED = False


@contextlib.contextmanager
def point_lock(results_dir: str | os.PathLike, pid: str, *, blocking: bool = True) -> Iterator[bool]:
    """Hold the lock of point ``pid``; yields False (without waiting) if another process holds it.

    POSIX ``lockf`` locks belong to the process and vanish when it dies (``kill -9`` included),
    so a crashed job never leaves a point locked.  On a file system without locking support a
    warning is logged once and the lock is a no-op (atomic writes still prevent corruption; a
    shared point may then be simulated twice).
    """
    global _LOCKS_UNSUPPORTED
    import fcntl

    directory = Path(results_dir) / "locks"
    directory.mkdir(parents=True, exist_ok=True)
    fd = os.open(directory / f"{pid}.lock", os.O_RDWR | os.O_CREAT, 0o666)
    try:
        try:
            fcntl.lockf(fd, fcntl.LOCK_EX if blocking else fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno in (errno.EAGAIN, errno.EACCES):
                yield False
                return
            if exc.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS):
                raise
            if not _LOCKS_UNSUPPORTED:
                log.warning("file locking is not supported under %s (%s); shared points may be simulated twice",
                            directory, exc)
                _LOCKS_UNSUPPORTED = True
        yield True
    finally:
        os.close(fd)  # releases the lock


def _cached_ok(attrs: Mapping[str, Any], spec: FieldSpec, retry_failed: bool) -> bool:
    """Whether a verified file (its ``attrs``) serves a sweep with field spec ``spec``."""
    status = str(attrs.get("status", "failed"))
    if status in FAILED_STATUSES:
        return not retry_failed
    if not spec.wanted:
        return True
    try:
        have = json.loads(attrs.get("fields", "{}") or "{}")
        stored = FieldSpec(variables=have.get("variables") if have.get("variables") == "all"
                           else tuple(have.get("variables") or ()),
                           window=have.get("window", "last_period"), s_report=have.get("s_report"),
                           dt=have.get("dt"), dtype=have.get("dtype", "float32"))
    except (TypeError, ValueError):
        return False
    return stored.covers(spec)


def run_points(
    points: Sequence[Point],
    results_dir: str | os.PathLike,
    spec: FieldSpec,
    *,
    simulate_batch: Callable[[list[Parameters]], list[Any]] | None = None,
    retry_failed: bool = False,
    force: bool = False,
    batch_size: int = 64,
    simulator: str | None = None,
) -> dict[str, Any]:
    """Simulate the points without a usable cached file; write one file per point.

    Returns ``{"points": {id: status}, "records": {...}, "simulated": [...], "cached": [...],
    "quarantined": {id: why}, "sim_time_s": ...}``.  ``batch_size`` points are handed to
    ``simulate_batch`` per call and written as soon as that call returns (1 = never lose more
    than the point in flight).  A point is simulated only under its lock; points another
    process holds are left for last, then waited for and reused (see the module docstring).
    """
    results_dir = Path(results_dir)
    ensure_writable(results_dir, "points", "locks")
    remove_stale_parts(results_dir / "points")
    todo: list[Point] = []
    cached: list[str] = []
    quarantined: dict[str, str] = {}
    records: dict[str, dict[str, Any]] = {}

    def usable(point: Point, locked: bool = False) -> bool:
        """Whether the point has a cached file this sweep can use (a bad one is moved aside).

        A bad file is moved only under the point's lock (never a file another job just wrote);
        ``locked``: the caller holds it already (a second lockf fd of this process would
        release it when closed).
        """
        path = point_path(results_dir, point.point_id)
        if force or not path.exists():
            return False
        good, reason, attrs = verify_point_file(path, point.point_id)
        if not good:
            with point_lock(results_dir, point.point_id) if not locked else contextlib.nullcontext():
                good, reason, attrs = verify_point_file(path, point.point_id)
                if not good and path.exists():
                    moved = quarantine(results_dir, path)
                    quarantined[point.point_id] = f"{path.name}: {reason}; moved to {moved}"
                    log.warning("cached point %s is bad (%s); moved to %s and simulated again", path, reason, moved)
        if good and _cached_ok(attrs, spec, retry_failed):
            records[point.point_id] = _record(attrs)
            return True
        return False

    for point in points:
        if usable(point):
            cached.append(point.point_id)
        else:
            todo.append(point)

    simulated: list[str] = []
    sim_time = 0.0
    pending, deferred = list(todo), []
    simulate = None
    with contextlib.ExitStack() as held:
        while pending or deferred:
            batch: list[Point] = []
            while pending and len(batch) < max(1, batch_size):
                point = pending.pop(0)
                if not held.enter_context(point_lock(results_dir, point.point_id, blocking=False)):
                    deferred.append(point)  # another job is on it: come back once our own points are done
                elif usable(point, locked=True):  # finished by another job since the scan
                    cached.append(point.point_id)
                else:
                    batch.append(point)
            if not batch and not pending and deferred:
                point = deferred.pop(0)
                held.enter_context(point_lock(results_dir, point.point_id))  # wait for the other job
                if usable(point, locked=True):
                    cached.append(point.point_id)
                else:
                    batch.append(point)
            if not batch:
                held.close()
                continue
            simulate = simulate or simulate_batch or load_simulate_batch(simulator)
            sim_time += _simulate_and_write(batch, simulate, results_dir, spec, records)
            simulated.extend(p.point_id for p in batch)
            held.close()  # release this batch's locks: its files are written
    ordered = {p.point_id: records[p.point_id]["status"] for p in points}
    return {"points": ordered, "records": {p.point_id: records[p.point_id] for p in points},
            "simulated": simulated, "cached": cached, "quarantined": quarantined,
            "sim_time_s": sim_time}


def _simulate_and_write(batch: Sequence[Point], simulate: Callable[[list[Parameters]], list[Any]],
                        results_dir: Path, spec: FieldSpec, records: dict[str, dict[str, Any]]) -> float:
    """Simulate one batch (isolating a point whose exception breaks the batch) and write its files."""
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
    elapsed = time.perf_counter() - tic
    for point, result, error in zip(batch, results, errors):
        ds = _point_dataset(point, result, spec, error)
        write_netcdf(point_path(results_dir, point.point_id), ds, encoding=point_encoding(ds, spec.dtype))
        records[point.point_id] = _record({**ds.attrs, "_scalars": {
            k: float(v.values) for k, v in ds.data_vars.items() if not v.dims and v.dtype.kind == "f"}})
    return elapsed


def _record(attrs: Mapping[str, Any]) -> dict[str, Any]:
    """What the chunk manifest keeps of a point: status, message and its scalars (for the aggregate)."""
    scalars = {k: (None if not math.isfinite(v) else v) for k, v in (attrs.get("_scalars") or {}).items()}
    return {"status": str(attrs.get("status", "failed")), "message": str(attrs.get("message", "")), "scalars": scalars}


def _describe(exc: BaseException) -> str:
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" at {tb[-1].filename}:{tb[-1].lineno}" if tb else ""
    return f"{type(exc).__name__}: {exc}{where}"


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
    simulator: str | None = None,
) -> dict[str, Any]:
    """Run chunk ``chunk`` of ``sweep`` and write its manifest (the Snakemake output).

    The manifest lists every point of the chunk with its status; it is written
    last, so its presence means every point of the chunk has a result file.
    """
    tic = time.perf_counter()
    manifest_path = Path(marker or chunk_marker_path(results_dir, sweep.name, chunk))
    ensure_writable(manifest_path.parent)
    ids = sweep.chunk_ids(chunk)
    points = [sweep.point(pid) for pid in ids]
    outcome = run_points(points, results_dir, sweep.fields, simulate_batch=simulate_batch,
                         retry_failed=retry_failed, batch_size=batch_size, simulator=simulator)
    statuses = outcome["points"]
    counts = {key: sum(1 for s in statuses.values() if s == key) for key in ("ok", "retried", "diverged", "failed")}
    elapsed = time.perf_counter() - tic
    line = (f"sweep {sweep.name} chunk {chunk}: {len(ids)} points, {len(outcome['simulated'])} simulated, "
            f"{len(outcome['cached'])} cached, {len(outcome['quarantined'])} bad cached files replaced; ok {counts['ok']}, retried {counts['retried']}, "
            f"failed {counts['diverged'] + counts['failed']} (diverged {counts['diverged']}); "
            f"simulation {outcome['sim_time_s']:.2f} s of {elapsed:.2f} s")
    log.info(line)
    print(line, flush=True)
    if log_file is not None:
        Path(log_file).parent.mkdir(parents=True, exist_ok=True)
        with open(log_file, "a", encoding="utf-8") as fh:
            fh.write(line + "\n")
            for pid, why in outcome["quarantined"].items():
                fh.write(f"  bad cached file of point {pid} {sweep.point(pid).coords}: {why}\n")
            for pid, status in statuses.items():
                if status in FAILED_STATUSES:
                    fh.write(f"  failed point {pid} {sweep.point(pid).coords}: {outcome['records'][pid]['message']}\n")
    manifest = {
        "sweep": sweep.name,
        "chunk": chunk,
        "n_points": len(ids),
        "points": statuses,
        "records": outcome["records"],
        "simulated": outcome["simulated"],
        "quarantined": outcome["quarantined"],
        "counts": counts,
        "n_failed": counts["diverged"] + counts["failed"],
        "sim_time_s": outcome["sim_time_s"],
        "job_time_s": elapsed,
        "numerics_version": NUMERICS_VERSION,
        "undulate_version": __version__,
        "finished": datetime.now(timezone.utc).isoformat(timespec="seconds"),
    }
    write_json(manifest_path, manifest)
    return manifest
