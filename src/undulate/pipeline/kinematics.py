"""The wave-kinematics stage: the scalars of :func:`undulate.analysis.waves.point_kinematics` for
every point of a sweep, cached apart from the simulation so that new analysis code reruns them,
never a simulation.

* :func:`kinematics_record` reduces one point's fields; :func:`kinematics_fingerprint` is what a
  record depends on besides the fields (the reduction's code and options).  Simulation jobs call
  both on the fields still in memory and keep the records in their chunk manifest.
* :func:`chunk_kinematics` gathers one chunk's records: from its cache
  ``results/kinematics/<sweep>/<chunk>.json``, else the manifest, else computed from the store.
* :func:`run_kinematics_sweep` is the job: one per sweep, chunks that need computing in parallel
  processes, records laid over the sweep dims in ``results/kinematics/<sweep>.nc``.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import Any, Mapping

from ..model.results import usable as status_usable
from . import store
from .chunking import chunk_marker_path
from .field_spec import FieldSpec
from .io import read_json, write_json
from .point_contents import fields_as_stored
from .provenance import resolve
from .sweeps import Sweep

__all__ = [
    "run_kinematics_sweep",
    "chunk_kinematics",
    "kinematics_cache_path",
    "kinematics_record",
    "kinematics_fingerprint",
    "KINEMATICS_TARGET",
    "KINEMATICS_LAYOUT",
]


#: the per-point reduction behind every kinematics job (its code fingerprint decides reruns)
KINEMATICS_TARGET = "undulate.analysis.waves.point:point_kinematics"
#: what lays the records over a sweep's dims (with KINEMATICS_TARGET, the kinematics job's fingerprint)
KINEMATICS_LAYOUT = "undulate.pipeline.aggregate:write_kinematics"


def kinematics_fingerprint(options: Mapping[str, Any], spec: FieldSpec) -> str:
    """What a kinematics record depends on besides the point: the reduction's code, its options and the
    field spec of the sweep it is computed for (the view of the fields it reads)."""
    from .identity import config_hash
    from .provenance import code_hash

    return f"{code_hash(KINEMATICS_TARGET)}-{config_hash({'options': dict(options), 'fields': spec.to_dict()})}"


def kinematics_record(ds: Any, options: Mapping[str, Any], spec: FieldSpec) -> dict[str, Any]:
    """``{status, message, scalars}`` of :func:`undulate.analysis.waves.point_kinematics` on one point,
    read through the sweep's field spec (:func:`~undulate.pipeline.point_contents.fields_as_stored`):
    the same numbers whichever sweep's batch stored the point."""
    status = str(ds.attrs.get("status", "failed"))
    if not status_usable(status):
        return {"status": status, "message": str(ds.attrs.get("message", "")), "scalars": {}}
    values = resolve(KINEMATICS_TARGET)(fields_as_stored(ds, spec), **options)
    notes = values.pop("notes", {}) or {}
    scalars = {k: (float(v) if v is not None and math.isfinite(float(v)) else None) for k, v in values.items()}
    return {"status": status, "message": "; ".join(f"{k}: {v}" for k, v in sorted(notes.items())), "scalars": scalars}


def kinematics_cache_path(results_dir: str | Path, sweep: str, chunk: str) -> Path:
    """The kinematics cache of one chunk: ``results/kinematics/<sweep>/<chunk>.json``.

    Written only by :func:`run_kinematics_sweep` (no rule declares it, as no rule declares the
    point store): records with the fingerprint they were computed with and the batch each point's
    fields came from, so a rerun of the sweep's kinematics job recomputes only the points whose
    batch or fingerprint changed.
    """
    return Path(results_dir) / "kinematics" / sweep / f"{chunk}.json"


def _reusable(table: Mapping[str, Any], fingerprint: str, batches: Mapping[str, Any], results_dir, ids) -> dict:
    """The records of ``table`` still valid: same fingerprint, and fields from the batch the store links."""
    if table.get("fingerprint") != fingerprint:
        return {}
    records = table.get("records") or {}
    return {
        pid: records[pid]
        for pid in ids
        if pid in records and batches.get(pid) is not None and batches.get(pid) == store.linked_batch(results_dir, pid)
    }


def chunk_kinematics(
    sweep: Sweep, chunk: str, results_dir: str | Path, options: Mapping[str, Any], *, compute: bool = True
) -> dict[str, Any] | None:
    """Wave kinematics of every point of one chunk: ``{records, options, fingerprint, reused, computed}``.

    Reuses, in this order, the chunk's kinematics cache and the records its simulation job
    computed in memory, each where fingerprint and batch still match; computes the rest from the
    stored fields (one fields file read per batch) and updates the cache.  With ``compute=False``
    returns None instead of computing anything (the caller hands such chunks to worker processes).
    """
    fingerprint = kinematics_fingerprint(options, sweep.fields)
    ids = sweep.chunk_ids(chunk)
    manifest_path = chunk_marker_path(results_dir, sweep.name, chunk)
    manifest = read_json(manifest_path) if manifest_path.exists() else {}
    manifest_batches = {pid: rec.get("batch") for pid, rec in (manifest.get("records") or {}).items()}
    cache_path = kinematics_cache_path(results_dir, sweep.name, chunk)
    cache = read_json(cache_path) if cache_path.exists() else {}
    records = _reusable(cache, fingerprint, cache.get("batches") or {}, results_dir, ids)
    from_manifest = _reusable(manifest.get("kinematics") or {}, fingerprint, manifest_batches, results_dir, ids)
    records.update({pid: rec for pid, rec in from_manifest.items() if pid not in records})
    todo = [pid for pid in ids if pid not in records]
    if todo and not compute:
        return None
    try:
        for pid, ds in store.load_points(results_dir, todo, scalars=False):
            if ds is None:
                raise store.CorruptBatch(
                    store.index_dir(results_dir) / pid, "the point store does not hold this point", Path(results_dir)
                )
            records[pid] = kinematics_record(ds, options, sweep.fields)
    except store.CorruptBatch as bad:
        print(f"ERROR: {bad}", file=sys.stderr, flush=True)
        raise
    records = {pid: records[pid] for pid in ids}
    batches = {pid: store.linked_batch(results_dir, pid) for pid in ids}
    table = {"sweep": sweep.name, "chunk": chunk, "records": records, "options": options, "fingerprint": fingerprint}
    if cache.get("fingerprint") != fingerprint or cache.get("records") != records or cache.get("batches") != batches:
        write_json(cache_path, {**table, "batches": batches})
    return {**table, "reused": len(ids) - len(todo), "computed": len(todo)}


def _chunk_kinematics_job(args: tuple) -> dict[str, Any]:
    return chunk_kinematics(*args)


#: a sweep with fewer points than this recomputes its kinematics in one process: a second one saves at
#: most a few ms a point (store, verify and kinematics together are 2.8 CPU-ms a point in
#: benchmarks/data_path.py on 256 S2 points) and, as a rule asking for two cores, the job waits
#: until no other job is running; on two cores that held the smoke run's kinematics jobs back to its end
#: (S3's ran 188 s into a 200 s run, with its chain of analyses and figures after it)
PARALLEL_FROM_POINTS = 256


def job_threads(n_points: int, workers: int = 2) -> int:
    """The cores a kinematics job asks for: ``workers`` for a sweep of :data:`PARALLEL_FROM_POINTS`
    points or more, else one."""
    return workers if n_points >= PARALLEL_FROM_POINTS else 1


def run_kinematics_sweep(
    sweep: Sweep,
    results_dir: str | Path,
    output: str | Path,
    config: Mapping[str, Any] | None = None,
    *,
    workers: int = 1,
) -> Any:
    """The per-point wave kinematics of ``sweep`` → ``results/kinematics/<sweep>.nc`` (one job per sweep).

    Chunks whose records are all cached are read in this process; the others are computed in
    ``workers`` processes, one chunk at a time each.  A point's record does not depend on which
    process computed it or in which order.
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from ..analysis.waves import KINEMATICS_META
    from .aggregate import write_kinematics

    tic, cpu = time.perf_counter(), time.process_time()
    options = dict(sweep.kinematics or {})
    tables: dict[str, dict[str, Any]] = {}
    pending = []
    for chunk in sweep.chunk_names:
        table = chunk_kinematics(sweep, chunk, results_dir, options, compute=False)
        if table is None:
            pending.append(chunk)
        else:
            tables[chunk] = table
    jobs = [(sweep, chunk, results_dir, options) for chunk in pending]
    if workers > 1 and len(jobs) > 1:
        # fork: the workers inherit the imported code and the expanded sweep instead of rebuilding them
        context = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=context) as pool:
            tables.update(zip(pending, pool.map(_chunk_kinematics_job, jobs)))
    else:
        tables.update(zip(pending, map(_chunk_kinematics_job, jobs)))
    ordered = [tables[chunk] for chunk in sweep.chunk_names]
    reused = sum(t["reused"] for t in ordered)
    computed = sum(t["computed"] for t in ordered)
    # what this job cost (CPU of this process, and wall, which includes its workers); kinematics computed
    # inside the simulation jobs are in their manifests' job time
    # its cost, under names of provenance.COST_ATTRS (what the figure cache does not count as content)
    cost = {
        "compute_time_s": time.process_time() - cpu,
        "wall_time_s": time.perf_counter() - tic,
        "points_reused": reused,
        "points_computed": computed,
    }
    ds = write_kinematics(sweep, ordered, output, KINEMATICS_META, config, attrs=cost)
    print(
        f"kinematics of sweep {sweep.name}: {reused + computed} points in {len(ordered)} chunks, {reused} reused, "
        f"{computed} computed from stored fields ({len(pending)} chunks, {max(1, min(workers, len(jobs)))} "
        f"processes); {time.perf_counter() - tic:.2f} s",
        flush=True,
    )
    return ds
