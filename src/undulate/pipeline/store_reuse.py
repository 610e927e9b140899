"""Whether the point store serves a point for a sweep, and what to do with a bad stored batch.

A point the store holds (verified: checksums, identity, plausibility) is never simulated again,
unless it recorded a failure and ``retry_failed`` is set, or it lacks field variables the sweep
now asks for.  A stored point that fails verification (a damaged or edited batch) is moved aside
to ``results/quarantine/`` and simulated again; the job says so on stderr and in its log, naming
the file and the command that checks the whole cache.
"""

from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path
from typing import Any

from ..model.results import FAILED, Status
from . import store
from .job_log import log
from .point_locks import point_lock
from .sweeps import FieldSpec, Point

__all__ = ["StoreReuse", "stored_point_serves", "manifest_record", "heal_hint"]


def stored_point_serves(stored: store.StoredPoint, spec: FieldSpec, retry_failed: bool) -> bool:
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


def manifest_record(stored: store.StoredPoint) -> dict[str, Any]:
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


class StoreReuse:
    """The store's answer, point by point, for one job: which points it serves (their manifest
    records kept in ``records``) and which bad stored batches were replaced (``quarantined``)."""

    def __init__(self, results_dir: Path, spec: FieldSpec, *, retry_failed: bool, force: bool):
        self.results_dir, self.spec = results_dir, spec
        self.retry_failed, self.force = retry_failed, force
        self.records: dict[str, dict[str, Any]] = {}
        self.quarantined: dict[str, str] = {}

    def serves(self, point: Point, locked: bool = False) -> bool:
        """Whether the store serves the point for this sweep (a bad batch is moved aside).

        A bad batch is moved only under the point's lock (never one another job is just
        writing for this point); ``locked``: the caller holds it already (a second lockf fd of
        this process would release it when closed).
        """
        if self.force:
            return False
        try:
            stored = store.lookup(self.results_dir, point.point_id)
        except store.CorruptBatch:
            with point_lock(self.results_dir, point.point_id) if not locked else contextlib.nullcontext():
                stored = self._lookup_or_replace(point)
        if stored is not None and stored_point_serves(stored, self.spec, self.retry_failed):
            self.records[point.point_id] = manifest_record(stored)
            return True
        return False

    def _lookup_or_replace(self, point: Point) -> store.StoredPoint | None:
        """Under the point's lock: the stored point, or None once its bad batch is moved aside (or
        its wrong index link removed) and reported."""
        try:
            return store.lookup(self.results_dir, point.point_id)
        except store.CorruptBatch as bad:
            store.unlink_index(self.results_dir, point.point_id, bad.path.stem)
            if isinstance(bad, store.BadIndexLink):  # the batch is fine, the link was wrong
                action = "its index link was removed"
            else:
                moved = store.quarantine_batch(self.results_dir, bad.path)
                action = f"moved to {', '.join(str(m) for m in moved) or '(already gone)'}"
            self.quarantined[point.point_id] = f"{bad.path.name}: {bad.reason}; {action}"
            message = (
                f"stored point {point.point_id} is bad: {bad.path}: {bad.reason}; {action}, and the "
                f"point is simulated again. Other points of a moved batch are simulated again when "
                f"needed; to check the whole cache run `{heal_hint(self.results_dir)}`"
            )
            log.warning(message)
            print(f"WARNING: {message}", file=sys.stderr, flush=True)
            return None
