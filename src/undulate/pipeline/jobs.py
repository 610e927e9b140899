"""Simulation jobs: run a chunk of sweep points through the point store (:mod:`.store`).

A point the store serves is never simulated again (:mod:`.store_reuse`).  The others are
simulated ``batch_size`` at a time; each finished batch is written as one batch of the store
before the next starts, so killing a job loses at most the batch in flight
(:mod:`.batch_simulation`, which also says what happens to a point that fails).

What jobs share is the store: two sweeps (or two invocations, or two cluster jobs) may need the
same point at the same time.  Each point is therefore simulated, written or moved aside only by
the holder of its lock (:mod:`.point_locks`); a job that finds a point locked by another job goes
on with its other points and afterwards waits for that one, then reuses what the other job
stored.  Chunk manifests and aggregates need no lock: each has exactly one writer, the Snakemake
job that declares it.

Before anything is simulated the results directory is checked to be writable
(:func:`.results_dir.ensure_writable`), and the simulator a config names is looked up in the
registry of :mod:`.simulators`.
"""

from __future__ import annotations

import contextlib
import os
import time
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from .. import __version__
from ..model.parameters import NUMERICS_VERSION, Parameters
from ..model.results import FAILED, Status
from . import store
from .batch_simulation import TRANSIENT, simulate_and_store
from .chunking import chunk_marker_path
from .io import remove_stale_parts, write_json
from .job_log import Progress, log
from .point_contents import point_data
from .point_locks import point_lock
from .results_dir import ResultsDirError, check_results_dir, ensure_writable
from .schema import schema_default
from .simulators import (
    DEFAULT_SIMULATOR,
    SIMULATORS,
    UnknownSimulator,
    check_simulator,
    load_simulate_batch,
    register_simulator,
)
from .store import SCALAR_KEYS
from .store_reuse import StoreReuse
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
    "DEFAULT_BATCH_SIZE",
]

#: points per simulate call unless the caller says otherwise (the schema's default of ``sim_batch``)
DEFAULT_BATCH_SIZE: int = schema_default("sim_batch")


class _LockedBatches:
    """The points left to simulate, handed out a batch at a time, each point under its lock.

    A point another process holds is deferred until the job's own points are done, then waited
    for; a point the store serves once its lock is held (another job stored it since the scan)
    joins ``cached`` instead of a batch.
    """

    def __init__(self, todo: Sequence[Point], results_dir: Path, reuse: StoreReuse, batch_size: int, progress):
        self.pending, self.deferred = list(todo), []
        self.results_dir, self.reuse, self.progress = results_dir, reuse, progress
        self.batch_size = max(1, batch_size)
        self.cached: list[str] = []

    @property
    def remaining(self) -> bool:
        return bool(self.pending or self.deferred)

    def next_batch(self, held: contextlib.ExitStack) -> list[Point]:
        """Up to ``batch_size`` points whose locks ``held`` now holds; [] when all were deferred or
        served (the caller releases ``held`` and asks again)."""
        batch: list[Point] = []
        while self.pending and len(batch) < self.batch_size:
            point = self.pending.pop(0)
            if not held.enter_context(point_lock(self.results_dir, point.point_id, blocking=False)):
                self.deferred.append(point)  # another job is on it: come back once our own points are done
            else:
                self._take(point, batch)
        if not batch and not self.pending and self.deferred:
            point = self.deferred.pop(0)
            held.enter_context(point_lock(self.results_dir, point.point_id))  # wait for the other job
            self._take(point, batch)
        return batch

    def _take(self, point: Point, batch: list[Point]) -> None:
        if self.reuse.serves(point, locked=True):  # finished by another job since the scan
            self.cached.append(point.point_id)
            self.progress.add(1)
        else:
            batch.append(point)


def run_points(
    points: Sequence[Point],
    results_dir: str | os.PathLike,
    spec: FieldSpec,
    *,
    simulate_batch: Callable[[list[Parameters]], list[Any]] | None = None,
    retry_failed: bool = False,
    force: bool = False,
    batch_size: int = DEFAULT_BATCH_SIZE,
    simulator: str | None = None,
    kinematics: Mapping[str, Any] | None = None,
    label: str = "points",
    workers: int = 1,
) -> dict[str, Any]:
    """Simulate the points the store cannot serve; store each batch as it finishes.

    Returns ``{"points": {id: status}, "records": {...}, "simulated": [...], "cached": [...],
    "quarantined": {id: why}, "sim_time_s": ..., "kinematics": {id: record}}``.  ``batch_size``
    points are handed to ``simulate_batch`` per call and stored as soon as that call returns
    (1 = never lose more than the point in flight).  A point is simulated only under its lock;
    points another process holds are left for last, then waited for and reused (see the module
    docstring).  ``kinematics``: options of the wave kinematics to compute from each simulated
    batch while it is in memory (None: none).  ``workers`` > 1: the points in that many forked
    processes (:mod:`.parallel_points`), with the same stored results.
    """
    results_dir = Path(results_dir)
    if simulate_batch is None:
        check_simulator(simulator)  # before any work
    ensure_writable(results_dir, "points/batches", "points/index", "locks")
    if workers > 1 and len(points) > 1:
        from .parallel_points import run_points_in_processes

        options = dict(
            simulate_batch=simulate_batch,
            retry_failed=retry_failed,
            force=force,
            batch_size=batch_size,
            simulator=simulator,
            kinematics=kinematics,
            label=label,
        )
        return run_points_in_processes(lambda part: run_points(part, results_dir, spec, **options), points, workers)
    remove_stale_parts(store.batches_dir(results_dir))
    remove_stale_parts(store.index_dir(results_dir))
    reuse = StoreReuse(results_dir, spec, retry_failed=retry_failed, force=force)
    todo: list[Point] = []
    cached: list[str] = []
    for point in points:
        if reuse.serves(point):
            cached.append(point.point_id)
        else:
            todo.append(point)

    simulated: list[str] = []
    sim_time = 0.0
    kin_records: dict[str, dict[str, Any]] = {}
    simulate = None
    progress = Progress(len(todo), label)
    batches = _LockedBatches(todo, results_dir, reuse, batch_size, progress)
    with contextlib.closing(progress), contextlib.ExitStack() as held:
        while batches.remaining:
            batch = batches.next_batch(held)
            if not batch:
                held.close()
                continue
            simulate = simulate or simulate_batch or load_simulate_batch(simulator)
            sim_time += simulate_and_store(batch, simulate, results_dir, spec, reuse.records, kinematics, kin_records)
            simulated.extend(p.point_id for p in batch)
            held.close()  # release this batch's locks: it is stored
            progress.add(len(batch))
    cached.extend(batches.cached)
    return {
        "points": {p.point_id: reuse.records[p.point_id]["status"] for p in points},
        "records": {p.point_id: reuse.records[p.point_id] for p in points},
        "simulated": simulated,
        "cached": cached,
        "quarantined": reuse.quarantined,
        "sim_time_s": sim_time,
        "kinematics": kin_records,
    }


def _status_counts(statuses: Mapping[str, str]) -> dict[str, int]:
    return {
        s.label: sum(1 for v in statuses.values() if v == s.label)
        for s in (Status.OK, Status.RETRIED, Status.DIVERGED, Status.FAILED)
    }


def _chunk_line(sweep: Sweep, chunk: str, outcome: Mapping[str, Any], counts: Mapping[str, int], elapsed: float) -> str:
    """The one-line summary of a chunk job (stdout, the job log, the chunk log)."""
    return (
        f"sweep {sweep.name} chunk {chunk}: {len(outcome['points'])} points, {len(outcome['simulated'])} simulated, "
        f"{len(outcome['cached'])} cached, {len(outcome['quarantined'])} bad stored batches replaced; "
        f"ok {counts['ok']}, retried {counts['retried']}, "
        f"failed {counts['diverged'] + counts['failed']} (diverged {counts['diverged']}); "
        f"simulation {outcome['sim_time_s']:.2f} s of {elapsed:.2f} s"
    )


def _append_chunk_log(log_file: str | os.PathLike, line: str, sweep: Sweep, outcome: Mapping[str, Any]) -> None:
    """The summary line, then one line per replaced bad batch and per failed point, with its coordinates."""
    Path(log_file).parent.mkdir(parents=True, exist_ok=True)
    with open(log_file, "a", encoding="utf-8") as fh:
        fh.write(line + "\n")
        for pid, why in outcome["quarantined"].items():
            fh.write(f"  bad stored batch of point {pid} {sweep.point(pid).coords}: {why}\n")
        for pid, status in outcome["points"].items():
            if Status.of(status) in FAILED:
                fh.write(f"  failed point {pid} {sweep.point(pid).coords}: {outcome['records'][pid]['message']}\n")


def _chunk_manifest(
    sweep: Sweep,
    chunk: str,
    outcome: Mapping[str, Any],
    counts: Mapping[str, int],
    elapsed: float,
    kin_options: Mapping[str, Any] | None,
) -> dict[str, Any]:
    manifest = {
        "sweep": sweep.name,
        "chunk": chunk,
        "n_points": len(outcome["points"]),
        "points": outcome["points"],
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

        fingerprint = kinematics_fingerprint(kin_options, sweep.fields)
        manifest["kinematics"] = {"fingerprint": fingerprint, "records": outcome["kinematics"]}
    return manifest


def run_chunk(
    sweep: Sweep,
    chunk: str,
    results_dir: str | os.PathLike,
    *,
    marker: str | os.PathLike | None = None,
    simulate_batch: Callable[[list[Parameters]], list[Any]] | None = None,
    retry_failed: bool = False,
    batch_size: int = DEFAULT_BATCH_SIZE,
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
    points = [sweep.point(pid) for pid in sweep.chunk_ids(chunk)]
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
    counts = _status_counts(outcome["points"])
    elapsed = time.perf_counter() - tic
    line = _chunk_line(sweep, chunk, outcome, counts, elapsed)
    log.info(line)
    print(line, flush=True)
    if log_file is not None:
        _append_chunk_log(log_file, line, sweep, outcome)
    manifest = _chunk_manifest(sweep, chunk, outcome, counts, elapsed, kin_options)
    write_json(manifest_path, manifest)
    return manifest
