"""Jobs of the analysis stage: per-chunk wave kinematics, sweep-level analysis products, dependent
sweeps and the headline table.  Each is one function the workflow calls with plain paths.

* :func:`run_kinematics_sweep` reduces the fields of a sweep's points to the scalars of
  :func:`undulate.analysis.waves.point_kinematics` and lays them over the sweep dims in
  ``results/kinematics/<sweep>.nc`` (one job per sweep, chunks in parallel processes; records
  cached per chunk by :func:`chunk_kinematics`).  These jobs are cached apart from the
  simulation: new analysis code reruns them, never a simulation.
* :func:`run_analysis` opens the named inputs of a registered :class:`~.catalogue.Analysis`,
  calls its compute function and writes ``results/analysis/<id>.nc`` (and ``.csv``) with provenance.
* :func:`run_dependent_sweep` simulates the points an analysis chose (e.g. reruns at off-grid optima).
* :func:`write_headline` concatenates every chapter's headline rows into the table.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

from ..model.results import usable as status_usable
from . import store
from .io import netcdf_attr, read_json, write_json, write_netcdf, write_text
from .jobs import run_points
from .provenance import provenance_attrs, resolve
from .sweeps import Sweep, expand_sweep

if TYPE_CHECKING:  # the registry is imported where it is used: the fingerprints of the kinematics,
    # headline and dependent-sweep jobs follow this module's imports, and an edit of a figure's
    # registry entry must not rerun them (each rule carries its own entry's hash)
    from .catalogue import DependentSweep

__all__ = [
    "run_kinematics_sweep",
    "chunk_kinematics",
    "kinematics_cache_path",
    "kinematics_record",
    "kinematics_fingerprint",
    "run_analysis",
    "run_dependent_sweep",
    "dependent_sweep_config",
    "write_headline",
    "KINEMATICS_TARGET",
    "KINEMATICS_LAYOUT",
]

#: the per-point reduction behind every kinematics job (its code fingerprint decides reruns)
KINEMATICS_TARGET = "undulate.analysis.waves:point_kinematics"
#: what lays the records over a sweep's dims (with KINEMATICS_TARGET, the kinematics job's fingerprint)
KINEMATICS_LAYOUT = "undulate.pipeline.aggregate:write_kinematics"


def kinematics_fingerprint(options: Mapping[str, Any]) -> str:
    """What a kinematics record depends on besides the fields: the reduction's code and its options."""
    from .identity import config_hash
    from .provenance import code_hash

    return f"{code_hash(KINEMATICS_TARGET)}-{config_hash(dict(options))}"


def kinematics_record(ds: Any, options: Mapping[str, Any]) -> dict[str, Any]:
    """``{status, message, scalars}`` of :func:`undulate.analysis.waves.point_kinematics` on one point."""
    status = str(ds.attrs.get("status", "failed"))
    if not status_usable(status):
        return {"status": status, "message": str(ds.attrs.get("message", "")), "scalars": {}}
    values = resolve(KINEMATICS_TARGET)(ds, **options)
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
    from .jobs import chunk_marker_path

    fingerprint = kinematics_fingerprint(options)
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
            records[pid] = kinematics_record(ds, options)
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

    tic = time.perf_counter()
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
    ds = write_kinematics(sweep, ordered, output, KINEMATICS_META, config)
    reused = sum(t["reused"] for t in ordered)
    computed = sum(t["computed"] for t in ordered)
    print(
        f"kinematics of sweep {sweep.name}: {reused + computed} points in {len(ordered)} chunks, {reused} reused, "
        f"{computed} computed from stored fields ({len(pending)} chunks, {max(1, min(workers, len(jobs)))} "
        f"processes); {time.perf_counter() - tic:.2f} s",
        flush=True,
    )
    return ds


def _open(inputs: Mapping[str, str | Path]) -> dict[str, Any]:
    import xarray as xr

    out: dict[str, Any] = {}
    for name, path in inputs.items():
        path = Path(path)
        if path.suffix == ".nc":
            with xr.open_dataset(path) as ds:
                out[name] = ds.load()
        else:
            out[name] = path
    return out


def run_analysis(
    analysis_id: str,
    inputs: Mapping[str, str | Path],
    output: str | Path,
    options: Mapping[str, Any] | None = None,
    config: Mapping[str, Any] | None = None,
    code_hash: str = "",
) -> Any:
    """Compute analysis ``analysis_id`` from its named input files and write it with provenance."""
    tic = time.perf_counter()
    from .catalogue import analysis_product

    product = analysis_product(analysis_id)
    compute = resolve(product.compute)
    ds = compute(_open(inputs), dict(options or {}))
    for name, var in ds.variables.items():
        if name not in ds.dims and "long_name" not in var.attrs:
            raise ValueError(
                f"analysis {analysis_id}: variable {name!r} has no long_name (every variable of an "
                "analysis product carries units and long_name)"
            )
    attrs = {k: netcdf_attr(v) for k, v in ds.attrs.items()}
    attrs.update(provenance_attrs(config))
    attrs.update(
        analysis=analysis_id,
        title=product.title,
        compute=product.compute,
        code_hash=code_hash,
        inputs=", ".join(f"{k}={Path(v).name}" for k, v in inputs.items()),
        options=netcdf_attr(dict(options or {})),
        compute_time_s=round(time.perf_counter() - tic, 3),
    )
    ds.attrs = attrs
    output = Path(output)
    encoding = {name: {"dtype": str} for name, var in ds.variables.items() if var.dtype == object}
    write_netcdf(output, ds, encoding=encoding or None)
    if product.format == "csv":
        frame = ds.to_dataframe() if ds.dims else ds.expand_dims("row").to_dataframe()
        write_text(output.with_suffix(".csv"), frame.to_csv())
    return ds


def dependent_sweep_config(dep: DependentSweep, source: Any, config: Mapping[str, Any]) -> dict[str, Any]:
    """The sweep config of ``dep``: one point per entry of the ``source`` Dataset (dim ``point``)."""
    labels = [str(v) for v in (source["label"].values if "label" in source else range(source.sizes["point"]))]
    overrides = [v for v in source.data_vars if v != "label" and source[v].dims == ("point",)]
    table = {
        label: {
            name: float(source[name].values[i]) for name in overrides if math.isfinite(float(source[name].values[i]))
        }
        for i, label in enumerate(labels)
    }
    spec = {
        "long_name": dep.title,
        "fixed": dict(dep.fixed),
        "layout": "points",
        "fields": dep.fields,
        "aggregate_fields": True,
        "axes": [{"name": "label", "param": None, "values": labels, "long_name": "point chosen by " + dep.source}],
        "derived": [{"rule": "table_lookup", "args": {"key": "label", "table": table}}],
    }
    if dep.preset:
        spec["preset"] = dep.preset
    return {**{k: v for k, v in config.items() if k != "sweeps"}, "sweeps": {dep.id: spec}}


def run_dependent_sweep(
    dep: DependentSweep,
    source_path: str | Path,
    results_dir: str | Path,
    output: str | Path,
    config: Mapping[str, Any],
    *,
    batch_size: int = 64,
    simulator: str | None = None,
) -> Any:
    """Simulate (or reuse from the cache) the points chosen by ``dep.source`` and aggregate them."""
    import xarray as xr

    from .aggregate import write_aggregate

    with xr.open_dataset(source_path) as ds:
        source = ds.load()
    cfg = dependent_sweep_config(dep, source, config)
    sweep = expand_sweep(cfg, dep.id)
    run_points(list(sweep.points), results_dir, sweep.fields, batch_size=batch_size, simulator=simulator)
    return write_aggregate(sweep, results_dir, output, cfg)


def write_headline(tables: Sequence[str | Path], csv_path: str | Path, md_path: str | Path) -> Any:
    """Concatenate the chapters' headline rows into ``headline.csv`` and ``headline.md``."""
    import xarray as xr

    from ..analysis.headline import COLUMNS, concat_tables, render_markdown

    parts = []
    for path in tables:
        with xr.open_dataset(path) as ds:
            parts.append(ds.load())
    table = concat_tables(parts)
    frame = table.to_dataframe()
    columns = [
        c
        for c in (
            "figure",
            "quantity",
            "thesis",
            "thesis_value",
            "reproduced",
            "tolerance",
            "passed",
            "verdict",
            "note",
        )
        if c in frame.columns
    ]
    assert set(COLUMNS) <= set(columns)
    write_text(csv_path, frame[columns].to_csv(index=False))
    write_text(md_path, render_markdown(table))
    return table
