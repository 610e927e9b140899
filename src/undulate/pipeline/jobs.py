"""Simulation jobs: run a chunk of sweep points through the point store (:mod:`.store`).

A point the store holds (verified: checksums, identity, plausibility) is never simulated again,
unless it recorded a failure and ``retry_failed`` is set, or it lacks field variables the sweep
now asks for.  The others are simulated ``batch_size`` at a time; each finished batch is written
as one batch of the store before the next starts, so killing a job loses at most the batch in
flight.  Failed points (a :class:`SimulationFailure` from the solver, or an exception raised
while simulating one point) are stored too, with NaN scalars and their status and message, so a
sweep always completes and the aggregate knows which points failed.  A *transient* failure
(MemoryError, KeyboardInterrupt, an interrupted write: :data:`TRANSIENT`) is never stored: the
job fails and the point is simulated again by the next run.

A stored point that fails verification (a damaged or edited batch) is moved aside to
``results/quarantine/`` and simulated again; the job says so on stderr and in its log, naming
the file and the command that checks the whole cache.

What jobs share is the store: two sweeps (or two invocations, or two cluster jobs) may need the
same point at the same time.  Each point is therefore simulated, written or moved aside only by
the holder of its lock (``results/locks/<point_id>.lock``, a POSIX ``lockf`` lock, which NFS
supports); a job that finds a point locked by another job goes on with its other points and
afterwards waits for that one, then reuses what the other job stored.  Per-point locks (not one
lock per ``results/``) keep chunk jobs of one run parallel.  Chunk manifests and aggregates need
no lock: each has exactly one writer, the Snakemake job that declares it.

Before anything is simulated the results directory is checked to be writable
(:func:`ensure_writable`), so a read-only or misnamed ``results/`` fails at once with a clear
:class:`ResultsDirError` rather than after the first batch.

The simulator is chosen by name from :data:`SIMULATORS`: ``undulate.model.solver:simulate_batch``
(the default), or another name registered with :func:`register_simulator` (the tests' fake solver
registers itself).  A config string is only ever looked up, never imported: a name that is not
registered is refused before anything runs.  Modules that register simulators are imported only
when the operator names them in the environment variable ``UNDULATE_PLUGINS`` (comma-separated).

When the sweep asks for wave kinematics, they are computed from each batch's fields while those
are in memory, exactly as stored (same precision), and kept in the chunk manifest with the code
fingerprint and options they were computed with; the kinematics job reuses them when both still
match and otherwise recomputes from the stored fields (:func:`.kinematics.chunk_kinematics`).
"""

from __future__ import annotations

import contextlib
import errno
import importlib
import logging
import math
import os
import sys
import time
import traceback
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Iterator, Mapping, Sequence

from .. import __version__
from ..model.parameters import NUMERICS_VERSION, Parameters
from ..model.results import COORD_META, FAILED, USABLE, VARIABLE_META, Status
from . import store
from .chunking import chunk_marker_path
from .io import remove_stale_parts, write_json
from .store import SCALAR_KEYS
from .sweeps import FieldSpec, Point, Sweep

__all__ = [
    "DEFAULT_SIMULATOR",
    "ensure_writable",
    "check_results_dir",
    "ResultsDirError",
    "point_lock",
    "SCALAR_KEYS",
    "TRANSIENT",
    "point_data",
    "run_points",
    "run_chunk",
    "load_simulate_batch",
    "register_simulator",
    "check_simulator",
    "UnknownSimulator",
    "SIMULATORS",
]

log = logging.getLogger("undulate.jobs")

#: exceptions that say nothing about the point (out of memory, an interrupt, a failed write):
#: they end the job instead of being stored as a failed point
TRANSIENT = (MemoryError, KeyboardInterrupt, SystemExit, OSError)
#: progress lines at least this often (seconds) in long jobs
PROGRESS_INTERVAL = 30.0


DEFAULT_SIMULATOR = "undulate.model.solver:simulate_batch"
#: registered simulators by name; None = the package's own solver, imported on first use
SIMULATORS: dict[str, Callable[[list[Parameters]], list[Any]] | None] = {DEFAULT_SIMULATOR: None}
#: environment variable naming modules (comma-separated) that register simulators when imported
PLUGIN_ENV = "UNDULATE_PLUGINS"
#: tolerance when selecting time windows on the output grid (in periods)
TIME_EPS = 1e-9


class UnknownSimulator(ValueError):
    """A config names a simulator nobody registered (nothing was imported)."""


def register_simulator(name: str, function: Callable[[list[Parameters]], list[Any]]) -> None:
    """Make ``function`` (the signature of ``simulate_batch``) choosable as config ``simulator: name``."""
    SIMULATORS[name] = function


def _import_plugins() -> None:
    for module in filter(None, (m.strip() for m in os.environ.get(PLUGIN_ENV, "").split(","))):
        importlib.import_module(module)


def check_simulator(name: str | None) -> str:
    """The simulator name a config chose, if registered; :class:`UnknownSimulator` otherwise."""
    name = name or DEFAULT_SIMULATOR
    if name not in SIMULATORS:
        _import_plugins()
    if name not in SIMULATORS:
        raise UnknownSimulator(
            f"config key simulator: {name!r} is not a registered simulator (registered: "
            f"{sorted(SIMULATORS)}); a config names a simulator, it never imports one"
        )
    return name


def load_simulate_batch(simulator: str | None = None) -> Callable[[list[Parameters]], list[Any]]:
    """The simulator registered as ``simulator`` (default: the real solver)."""
    function = SIMULATORS[check_simulator(simulator)]
    if function is None:
        from ..model.solver import simulate_batch

        function = simulate_batch
    return function


# --------------------------------------------------------------------------- what a point stores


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


def point_data(point: Point, result: Any, spec: FieldSpec, error: str | None) -> store.PointData:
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
    return store.PointData(
        point_id=point.point_id,
        sweep=point.sweep,
        params=point.params.to_dict(),
        status=known.label,
        message=message,
        scalars=values,
        arrays=arrays,
        coords=coords,
    )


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
                f"free space, or choose another one with `--config results_dir=DIR`",
            ) from None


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
        raise ResultsDirError(
            errno.EACCES,
            f"the results directory {str(results_dir)!r} cannot be written: {problem}; "
            "nothing was simulated. Choose another one with `--config results_dir=DIR`",
        )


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
                log.warning(
                    "file locking is not supported under %s (%s); shared points may be simulated twice", directory, exc
                )
                _LOCKS_UNSUPPORTED = True
        yield True
    finally:
        os.close(fd)  # releases the lock


def _cached_ok(stored: store.StoredPoint, spec: FieldSpec, retry_failed: bool) -> bool:
    """Whether a verified stored point serves a sweep with field spec ``spec``."""
    if Status.of(stored.status) in FAILED:
        return not retry_failed
    if not spec.wanted:
        return True
    have = stored.fields_spec
    try:
        variables = have.get("variables")
        kept = FieldSpec(
            variables=variables if variables == "all" else tuple(variables or ()),
            window=have.get("window", "last_period"),
            s_report=have.get("s_report"),
            dt=have.get("dt"),
            dtype=have.get("dtype", "float32"),
        )
    except (TypeError, ValueError, AttributeError):
        return False
    return stored.row is not None and kept.covers(spec)


def _record(stored: store.StoredPoint) -> dict[str, Any]:
    """What the chunk manifest keeps of a point: status, message, scalars (for the aggregate), where it is."""
    return {
        "status": stored.status,
        "message": stored.message,
        "scalars": dict(stored.scalars),
        "batch": stored.batch.bid,
        "row": stored.row,
    }


def heal_hint(results_dir: str | os.PathLike) -> str:
    return store.HEAL_COMMAND.format(results=results_dir)


class _Progress:
    """Progress lines (points done of total, elapsed, estimated remaining) every PROGRESS_INTERVAL s
    while a job simulates, from a timer thread, so a long batch is not silent either."""

    def __init__(self, total: int, label: str):
        import threading

        self.total, self.label, self.done = total, label, 0
        self.start = time.monotonic()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True) if total else None
        if self._thread:
            self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(PROGRESS_INTERVAL):
            log.info(self.line())

    def line(self) -> str:
        elapsed = time.monotonic() - self.start
        eta = f"about {elapsed / self.done * (self.total - self.done):.0f} s to go" if self.done else "no estimate yet"
        return f"{self.label}: {self.done} of {self.total} points to simulate done, {elapsed:.0f} s elapsed, {eta}"

    def add(self, n: int) -> None:
        self.done += n

    def close(self) -> None:
        self._stop.set()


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
    kinematics: Mapping[str, Any] | None = None,
    label: str = "points",
) -> dict[str, Any]:
    """Simulate the points the store cannot serve; store each batch as it finishes.

    Returns ``{"points": {id: status}, "records": {...}, "simulated": [...], "cached": [...],
    "quarantined": {id: why}, "sim_time_s": ..., "kinematics": {id: record}}``.  ``batch_size``
    points are handed to ``simulate_batch`` per call and stored as soon as that call returns
    (1 = never lose more than the point in flight).  A point is simulated only under its lock;
    points another process holds are left for last, then waited for and reused (see the module
    docstring).  ``kinematics``: options of the wave kinematics to compute from each simulated
    batch while it is in memory (None: none).
    """
    results_dir = Path(results_dir)
    if simulate_batch is None:
        check_simulator(simulator)  # before any work
    ensure_writable(results_dir, "points/batches", "points/index", "locks")
    remove_stale_parts(store.batches_dir(results_dir))
    remove_stale_parts(store.index_dir(results_dir))
    todo: list[Point] = []
    cached: list[str] = []
    quarantined: dict[str, str] = {}
    records: dict[str, dict[str, Any]] = {}
    kin_records: dict[str, dict[str, Any]] = {}

    def usable(point: Point, locked: bool = False) -> bool:
        """Whether the store serves the point for this sweep (a bad batch is moved aside).

        A bad batch is moved only under the point's lock (never one another job is just
        writing for this point); ``locked``: the caller holds it already (a second lockf fd of
        this process would release it when closed).
        """
        if force:
            return False
        try:
            stored = store.lookup(results_dir, point.point_id)
        except store.CorruptBatch:
            with point_lock(results_dir, point.point_id) if not locked else contextlib.nullcontext():
                try:
                    stored = store.lookup(results_dir, point.point_id)
                except store.CorruptBatch as bad:
                    store.unlink_index(results_dir, point.point_id, bad.path.stem)
                    if isinstance(bad, store.BadIndexLink):  # the batch is fine, the link was wrong
                        action = "its index link was removed"
                    else:
                        moved = store.quarantine_batch(results_dir, bad.path)
                        action = f"moved to {', '.join(str(m) for m in moved) or '(already gone)'}"
                    quarantined[point.point_id] = f"{bad.path.name}: {bad.reason}; {action}"
                    message = (
                        f"stored point {point.point_id} is bad: {bad.path}: {bad.reason}; {action}, and the "
                        f"point is simulated again. Other points of a moved batch are simulated again when "
                        f"needed; to check the whole cache run `{heal_hint(results_dir)}`"
                    )
                    log.warning(message)
                    print(f"WARNING: {message}", file=sys.stderr, flush=True)
                    stored = None
        if stored is not None and _cached_ok(stored, spec, retry_failed):
            records[point.point_id] = _record(stored)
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
    progress = _Progress(len(todo), label)
    with contextlib.closing(progress), contextlib.ExitStack() as held:
        while pending or deferred:
            batch: list[Point] = []
            while pending and len(batch) < max(1, batch_size):
                point = pending.pop(0)
                if not held.enter_context(point_lock(results_dir, point.point_id, blocking=False)):
                    deferred.append(point)  # another job is on it: come back once our own points are done
                elif usable(point, locked=True):  # finished by another job since the scan
                    cached.append(point.point_id)
                    progress.add(1)
                else:
                    batch.append(point)
            if not batch and not pending and deferred:
                point = deferred.pop(0)
                held.enter_context(point_lock(results_dir, point.point_id))  # wait for the other job
                if usable(point, locked=True):
                    cached.append(point.point_id)
                    progress.add(1)
                else:
                    batch.append(point)
            if not batch:
                held.close()
                continue
            simulate = simulate or simulate_batch or load_simulate_batch(simulator)
            sim_time += _simulate_and_store(batch, simulate, results_dir, spec, records, kinematics, kin_records)
            simulated.extend(p.point_id for p in batch)
            held.close()  # release this batch's locks: it is stored
            progress.add(len(batch))
    ordered = {p.point_id: records[p.point_id]["status"] for p in points}
    return {
        "points": ordered,
        "records": {p.point_id: records[p.point_id] for p in points},
        "simulated": simulated,
        "cached": cached,
        "quarantined": quarantined,
        "sim_time_s": sim_time,
        "kinematics": kin_records,
    }


class _PointProgress:
    """The solver's ``progress(index, t_reached, T)`` callback: a line at most every PROGRESS_INTERVAL s
    with the simulated time of the point in flight (long single points are not silent)."""

    def __init__(self, batch: Sequence[Point]):
        self.batch, self.last = batch, time.monotonic()

    def __call__(self, index: int, t_reached: float, T: float) -> None:
        now = time.monotonic()
        if now - self.last >= PROGRESS_INTERVAL:
            self.last = now
            point = self.batch[index] if 0 <= index < len(self.batch) else None
            log.info(
                "point %s (%d of %d in this batch) simulated to t = %.3g of %.3g periods",
                point.point_id if point else "?",
                index + 1,
                len(self.batch),
                t_reached,
                T,
            )


def _takes_progress(simulate: Callable) -> bool:
    import inspect

    try:
        return "progress" in inspect.signature(simulate).parameters
    except (TypeError, ValueError):
        return False


def _call(simulate: Callable, batch: Sequence[Point]) -> list[Any]:
    if _takes_progress(simulate):
        return list(simulate([p.params for p in batch], progress=_PointProgress(batch)))
    return list(simulate([p.params for p in batch]))


def _simulate(batch: Sequence[Point], simulate: Callable[[list[Parameters]], list[Any]]) -> tuple[list, list]:
    """Results and error messages of one batch, isolating a point whose exception breaks the batch.

    A transient exception (:data:`TRANSIENT`) is not a property of a point: it propagates.
    """
    try:
        results = _call(simulate, batch)
        if len(results) != len(batch):
            raise RuntimeError(f"simulate_batch returned {len(results)} results for {len(batch)} points")
        return results, [None] * len(batch)
    except TRANSIENT:
        if len(batch) == 1 or not isinstance(sys.exc_info()[1], MemoryError):
            raise
        # a batch too big for memory: each point alone may fit (if not, its MemoryError ends the job)
    except Exception as exc:  # noqa: BLE001 - recorded as a failed point, sweep goes on
        if len(batch) == 1:
            return [None], [_describe(exc)]
    results, errors = [], []
    for p in batch:  # isolate the culprit (or split a batch that did not fit in memory)
        try:
            results.append(_call(simulate, [p])[0])
            errors.append(None)
        except TRANSIENT:
            raise
        except Exception as inner:  # noqa: BLE001
            results.append(None)
            errors.append(_describe(inner))
    return results, errors


def _simulate_and_store(
    batch: Sequence[Point],
    simulate: Callable[[list[Parameters]], list[Any]],
    results_dir: Path,
    spec: FieldSpec,
    records: dict[str, dict[str, Any]],
    kinematics: Mapping[str, Any] | None,
    kin_records: dict[str, dict[str, Any]],
) -> float:
    """Simulate one batch and store it (one store batch per group of equal field shapes)."""
    tic = time.perf_counter()
    results, errors = _simulate(batch, simulate)
    elapsed = time.perf_counter() - tic
    data = [point_data(point, result, spec, error) for point, result, error in zip(batch, results, errors)]
    for group in store.group_points(data):
        with_fields = [p for p in group if p.arrays]
        fields = store.fields_dataset(with_fields) if with_fields else None
        stored = store.write_batch(results_dir, group, spec.to_dict(), fields)
        for p in group:
            records[p.point_id] = _record(stored.points[p.point_id])
        if kinematics is not None and fields is not None:
            kin_records.update(_batch_kinematics(stored, fields, kinematics))
    return elapsed


def _batch_kinematics(batch: store.Batch, fields: Any, options: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Kinematics of a just-stored batch from its in-memory fields; {} if the reduction fails
    (the kinematics job then computes them from the stored fields and reports the error)."""
    from .kinematics import kinematics_record

    out = {}
    try:
        for pid, stored in batch.points.items():
            out[pid] = kinematics_record(store.point_fields(stored, fields), options)
    except Exception as exc:  # noqa: BLE001 - never lose a simulation to an analysis bug
        log.warning(
            "wave kinematics of batch %s failed in memory (%s); the kinematics job recomputes them",
            batch.bid,
            _describe(exc),
        )
        return {}
    return out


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

    The manifest lists every point of the chunk with its status, scalars and batch; it is
    written last, so its presence means every point of the chunk is stored.  For sweeps with
    kinematics it also holds those of the points simulated here (``kinematics``: code
    fingerprint, options, records).
    """
    tic = time.perf_counter()
    manifest_path = Path(marker or chunk_marker_path(results_dir, sweep.name, chunk))
    ensure_writable(manifest_path.parent)
    ids = sweep.chunk_ids(chunk)
    points = [sweep.point(pid) for pid in ids]
    kin_options = dict(sweep.kinematics) if sweep.kinematics is not None else None
    outcome = run_points(
        points,
        results_dir,
        sweep.fields,
        simulate_batch=simulate_batch,
        retry_failed=retry_failed,
        batch_size=batch_size,
        simulator=simulator,
        kinematics=kin_options,
        label=f"sweep {sweep.name} chunk {chunk}",
    )
    statuses = outcome["points"]
    counts = {
        s.label: sum(1 for v in statuses.values() if v == s.label)
        for s in (Status.OK, Status.RETRIED, Status.DIVERGED, Status.FAILED)
    }
    elapsed = time.perf_counter() - tic
    line = (
        f"sweep {sweep.name} chunk {chunk}: {len(ids)} points, {len(outcome['simulated'])} simulated, "
        f"{len(outcome['cached'])} cached, {len(outcome['quarantined'])} bad stored batches replaced; "
        f"ok {counts['ok']}, retried {counts['retried']}, "
        f"failed {counts['diverged'] + counts['failed']} (diverged {counts['diverged']}); "
        f"simulation {outcome['sim_time_s']:.2f} s of {elapsed:.2f} s"
    )
    log.info(line)
    print(line, flush=True)
    if log_file is not None:
        Path(log_file).parent.mkdir(parents=True, exist_ok=True)
        with open(log_file, "a", encoding="utf-8") as fh:
            fh.write(line + "\n")
            for pid, why in outcome["quarantined"].items():
                fh.write(f"  bad stored batch of point {pid} {sweep.point(pid).coords}: {why}\n")
            for pid, status in statuses.items():
                if Status.of(status) in FAILED:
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
    if kin_options is not None and outcome["kinematics"]:
        from .kinematics import kinematics_fingerprint

        manifest["kinematics"] = {"fingerprint": kinematics_fingerprint(kin_options), "records": outcome["kinematics"]}
    write_json(manifest_path, manifest)
    return manifest
