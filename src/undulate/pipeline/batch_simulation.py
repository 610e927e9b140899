"""Simulating one batch of points and storing it: a point that breaks the batch is isolated.

Failed points (a :class:`SimulationFailure` from the solver, or an exception raised while
simulating one point) are stored too, with NaN scalars and their status and message, so a sweep
always completes and the aggregate knows which points failed.  A *transient* failure
(MemoryError, KeyboardInterrupt, an interrupted write: :data:`TRANSIENT`) is never stored: the
job fails and the point is simulated again by the next run.

When the sweep asks for wave kinematics, they are computed from each batch's fields while those
are in memory, exactly as stored (same precision), and kept in the chunk manifest with the code
fingerprint and options they were computed with; the kinematics job reuses them when both still
match and otherwise recomputes from the stored fields (:func:`.kinematics.chunk_kinematics`).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from ..model.parameters import Parameters
from . import store
from .batch_fields import fields_dataset, group_points
from .job_log import PointProgress, describe, log
from .point_contents import point_data
from .point_views import point_fields
from .store_reuse import manifest_record
from .sweeps import FieldSpec, Point

__all__ = ["TRANSIENT", "simulate_and_store"]

#: exceptions that say nothing about the point (out of memory, an interrupt, a failed write):
#: they end the job instead of being stored as a failed point
TRANSIENT = (MemoryError, KeyboardInterrupt, SystemExit, OSError)


def _takes_progress(simulate: Callable) -> bool:
    import inspect

    try:
        return "progress" in inspect.signature(simulate).parameters
    except (TypeError, ValueError):
        return False


def _call(simulate: Callable, batch: Sequence[Point]) -> list[Any]:
    if _takes_progress(simulate):
        return list(simulate([p.params for p in batch], progress=PointProgress(batch)))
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
            return [None], [describe(exc)]
    results, errors = [], []
    for p in batch:  # isolate the culprit (or split a batch that did not fit in memory)
        try:
            results.append(_call(simulate, [p])[0])
            errors.append(None)
        except TRANSIENT:
            raise
        except Exception as inner:  # noqa: BLE001
            results.append(None)
            errors.append(describe(inner))
    return results, errors


def simulate_and_store(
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
    for group in group_points(data):
        with_fields = [p for p in group if p.arrays]
        fields = fields_dataset(with_fields) if with_fields else None
        stored = store.write_batch(results_dir, group, spec.to_dict(), fields)
        for p in group:
            records[p.point_id] = manifest_record(stored.points[p.point_id])
        if kinematics is not None and fields is not None:
            kin_records.update(_batch_kinematics(stored, fields, kinematics, spec))
    return elapsed


def _batch_kinematics(
    batch: store.Batch, fields: Any, options: Mapping[str, Any], spec: FieldSpec
) -> dict[str, dict[str, Any]]:
    """Kinematics of a just-stored batch from its in-memory fields; {} if the reduction fails
    (the kinematics job then computes them from the stored fields and reports the error)."""
    from .kinematics import kinematics_record

    out = {}
    try:
        for pid, stored in batch.points.items():
            out[pid] = kinematics_record(point_fields(stored, fields), options, spec)
    except Exception as exc:  # noqa: BLE001 - never lose a simulation to an analysis bug
        log.warning(
            "wave kinematics of batch %s failed in memory (%s); the kinematics job recomputes them",
            batch.bid,
            describe(exc),
        )
        return {}
    return out
