"""The point store: one file pair per simulated batch, an index point id → batch, checksums first.

Layout under ``results/points/``::

    batches/<batch>.json   the batch record: per point its id, row, status, message, scalars and
                           resolved parameters, plus the field spec, numerics version and the
                           blake2b checksum and size of the fields file; one line of JSON followed
                           by a line ``blake2b:<hex>``, the checksum of the JSON line's bytes
    batches/<batch>.nc     the stored fields of the batch's points, a ``point`` dim first
                           (float32 + zlib + shuffle by default); absent when nothing was asked for
    index/<point id>       a symbolic link whose target is the batch id that holds the point

A point's identity is still the hash of its resolved parameters (:mod:`.identity`), so a point
computed by one sweep is found by every other through the index.  Both batch files are written
atomically (:func:`.io.atomic_path`) before the index links (:func:`.io.atomic_links`); a
``kill -9`` leaves at most a batch without links, whose points count as missing and are simulated
again.  Re-simulating a point writes a new batch and moves its link; the old row is no longer
reachable.

Nothing here trusts a file it did not just write.  :func:`read_batch` checks, in this order and
before any HDF5/netCDF code sees a byte: the record's own checksum, its format and numerics
version (:func:`.batch_record.record_body`), the checksum of the fields file, that every point's
stored parameters hash to its id, and the physical plausibility of the stored scalars
(:func:`.plausibility.implausible`).  Anything that fails raises :class:`CorruptBatch`, which
names the file and the command that heals it; the callers move the batch aside
(:func:`quarantine_batch`) and simulate its points again.  Verified checksums are remembered per
process by (path, size, mtime), so a job that reads a batch for several points hashes it once.

Batches hold points with equal field shapes (one simulate call of equal numerics normally gives
one batch; a call mixing resolutions is split, :func:`.batch_fields.group_points`).  A stored
point is read as a Dataset through :mod:`.point_views`.
"""

from __future__ import annotations

import hashlib
import os
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

from .. import __version__
from ..model.parameters import NUMERICS_VERSION
from ..model.results import SCALAR_KEYS as RESULT_SCALAR_KEYS
from ..model.results import Status
from .batch_fields import COMPRESSIONS, PointData, available_compression, fields_dataset, fields_encoding, group_points
from .batch_record import (
    FORMAT,
    HEAL_COMMAND,
    BadIndexLink,
    CorruptBatch,
    file_digest,
    finite_or_none,
    record_body,
    record_bytes,
)
from .identity import point_id_of
from .io import atomic_links, atomic_path
from .plausibility import ENERGY_BALANCE_BOUND, implausible
from .point_views import open_fields, point_dataset, point_fields

__all__ = [
    "FORMAT",
    "SCALAR_KEYS",
    "HEAL_COMMAND",
    "CorruptBatch",
    "BadIndexLink",
    "StoredPoint",
    "Batch",
    "PointData",
    "batches_dir",
    "index_dir",
    "record_bytes",
    "batch_paths",
    "lookup",
    "read_batch",
    "write_batch",
    "implausible",
    "quarantine_batch",
    "point_dataset",
    "point_fields",
    "load_points",
    "file_digest",
    "new_batch_id",
    "unlink_index",
    "linked_batch",
    "open_fields",
    "ENERGY_BALANCE_BOUND",
    "group_points",
    "fields_dataset",
    "COMPRESSIONS",
    "available_compression",
]

#: numeric scalars every point record carries (docs/ARCHITECTURE.md), NaN (null) when failed
SCALAR_KEYS = tuple(key for key in RESULT_SCALAR_KEYS if key not in ("status", "message"))


def batches_dir(results_dir: str | os.PathLike) -> Path:
    return Path(results_dir) / "points" / "batches"


def index_dir(results_dir: str | os.PathLike) -> Path:
    return Path(results_dir) / "points" / "index"


def batch_paths(results_dir: str | os.PathLike, bid: str) -> tuple[Path, Path]:
    """(record, fields file) of batch ``bid``."""
    base = batches_dir(results_dir)
    return base / f"{bid}.json", base / f"{bid}.nc"


def new_batch_id(point_ids: Sequence[str]) -> str:
    """A fresh id: the hash of the ids, this process and the time (two writes never collide)."""
    seed = f"{','.join(point_ids)}|{os.uname().nodename}|{os.getpid()}|{time.time_ns()}"
    return hashlib.blake2b(seed.encode(), digest_size=8).hexdigest()


# --------------------------------------------------------------------------- reading


@dataclass(frozen=True)
class StoredPoint:
    """One verified point record of a batch."""

    point_id: str
    row: int | None  # its row in the fields file, None without fields
    status: str
    message: str
    scalars: dict[str, float | None]
    params: dict[str, Any]
    sweep: str
    batch: "Batch" = field(repr=False, compare=False, hash=False)

    @property
    def fields_spec(self) -> dict[str, Any]:
        return self.batch.fields_spec


@dataclass
class Batch:
    """A verified batch record (its fields file checksummed, not opened)."""

    bid: str
    record_path: Path
    fields_path: Path | None
    fields_spec: dict[str, Any]
    created: str
    points: dict[str, StoredPoint]
    compression: str | None = None


#: verified batches of this process: record path → ((size, mtime_ns) of record and fields file, Batch)
_VERIFIED: dict[Path, tuple[tuple, Batch]] = {}


def _stamp(path: Path) -> tuple[int, int]:
    st = path.stat()
    return st.st_size, st.st_mtime_ns


def _still_verified(record_path: Path, stamp: tuple[int, int]) -> Batch | None:
    """The batch this process verified, if neither of its files changed since."""
    cached = _VERIFIED.get(record_path)
    if cached is not None and cached[0][0] == stamp:
        fields_path = cached[1].fields_path
        if fields_path is None or (fields_path.exists() and _stamp(fields_path) == cached[0][1]):
            return cached[1]
    return None


def _checked_fields_file(
    record_path: Path, body: Mapping[str, Any], bad: Callable[[str], CorruptBatch]
) -> tuple[Path | None, tuple[int, int] | None]:
    """(path, stamp) of the record's fields file, its name, size and checksum checked; (None, None)
    for a batch without fields."""
    if not body.get("fields_file"):
        return None, None
    bid = record_path.stem
    fields_path = record_path.parent / str(body["fields_file"])
    if fields_path.name != f"{bid}.nc":
        raise bad(f"fields file {fields_path.name!r} is not {bid}.nc")
    if not fields_path.exists():
        raise bad(f"fields file {fields_path.name} is missing")
    fields_stamp = _stamp(fields_path)
    if fields_stamp[0] != body.get("fields_size"):
        raise bad(f"fields file has {fields_stamp[0]} bytes, the record says {body.get('fields_size')}")
    if file_digest(fields_path) != body.get("fields_blake2b"):
        raise bad(f"fields file {fields_path.name} checksum mismatch (damaged or replaced)")
    return fields_path, fields_stamp


def _stored_point(entry: Any, batch: Batch, bad: Callable[[str], CorruptBatch]) -> StoredPoint:
    """One point entry of a record, its identity and plausibility checked (its row is checked by
    the caller, against the other rows)."""
    try:
        pid = str(entry["point_id"])
        status = Status.of(entry["status"]).label
        scalars = {k: finite_or_none(v) for k, v in (entry.get("scalars") or {}).items()}
        params = dict(entry["params"])
        row = entry.get("row")
        # a 64-bit match means the dict is what a validated Parameters set resolved to
        if point_id_of(params) != pid:
            raise bad(f"point {pid}: stored parameters do not hash to its id")
    except CorruptBatch:
        raise
    except Exception as exc:  # noqa: BLE001 - any malformed entry means the record cannot be trusted
        raise bad(f"malformed point entry ({type(exc).__name__}: {str(exc)[:80]})") from None
    why = implausible(status, scalars)
    if why:
        raise bad(f"point {pid} is physically implausible: {why}")
    return StoredPoint(
        pid, row, status, str(entry.get("message", "")), scalars, params, str(entry.get("sweep", "")), batch
    )


def read_batch(record_path: Path, results_dir: Path | None = None) -> Batch:
    """The verified batch of ``record_path``; raises :class:`CorruptBatch` (or FileNotFoundError)."""
    record_path = Path(record_path)
    stamp = _stamp(record_path)
    cached = _still_verified(record_path, stamp)
    if cached is not None:
        return cached

    def bad(reason: str) -> CorruptBatch:
        return CorruptBatch(record_path, reason, results_dir)

    body = record_body(record_path.read_bytes(), bad)
    bid = record_path.stem
    if body.get("batch") != bid:
        raise bad(f"record names batch {body.get('batch')!r}, not {bid!r}")
    fields_path, fields_stamp = _checked_fields_file(record_path, body, bad)
    batch = Batch(
        bid=bid,
        record_path=record_path,
        fields_path=fields_path,
        fields_spec=dict(body.get("fields_spec") or {}),
        created=str(body.get("created", "")),
        points={},
        compression=body.get("compression"),
    )
    rows: set[int] = set()
    for entry in body.get("points") or []:
        stored = _stored_point(entry, batch, bad)
        row = stored.row
        if row is not None:
            if fields_path is None or not isinstance(row, int) or row < 0 or row in rows:
                raise bad(f"point {stored.point_id}: bad row {row!r}")
            rows.add(row)
        batch.points[stored.point_id] = stored
    if rows and rows != set(range(len(rows))):
        raise bad("rows are not 0..n-1")
    _VERIFIED[record_path] = ((stamp, fields_stamp), batch)
    return batch


def linked_batch(results_dir: str | os.PathLike, pid: str) -> str | None:
    """The batch id the index names for ``pid`` (unverified), or None."""
    try:
        return os.path.basename(os.readlink(index_dir(results_dir) / pid))
    except OSError:
        return None


def lookup(results_dir: str | os.PathLike, pid: str) -> StoredPoint | None:
    """The verified stored point ``pid``, or None if the store has none (no link, or a dangling one).

    A batch that exists but fails verification raises :class:`CorruptBatch`.
    """
    try:
        bid = os.readlink(index_dir(results_dir) / pid)
    except (FileNotFoundError, NotADirectoryError):
        return None
    except OSError as exc:  # not a link (a foreign file in the index): the point is not stored
        if exc.errno == 22:  # EINVAL
            return None
        raise
    record_path, _ = batch_paths(results_dir, os.path.basename(bid))
    try:
        batch = read_batch(record_path, Path(results_dir))
    except FileNotFoundError:
        return None  # its batch was moved aside: the point is missing
    stored = batch.points.get(pid)
    if stored is None:
        raise BadIndexLink(
            record_path, f"the index sends point {pid} here but the batch does not hold it", Path(results_dir)
        )
    return stored


def unlink_index(results_dir: str | os.PathLike, pid: str, bid: str | None = None) -> bool:
    """Remove the index link of ``pid`` (only if it still names ``bid``, when given)."""
    path = index_dir(results_dir) / pid
    try:
        if bid is not None and os.path.basename(os.readlink(path)) != bid:
            return False
        path.unlink()
        return True
    except (FileNotFoundError, OSError):
        return False


def quarantine_batch(results_dir: str | os.PathLike, record_path: Path) -> list[Path]:
    """Move a batch's files to ``results/quarantine/`` (kept for inspection); returns where they went."""
    target_dir = Path(results_dir) / "quarantine"
    target_dir.mkdir(parents=True, exist_ok=True)
    stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%S%f")
    moved = []
    record_path = Path(record_path)
    for path in (record_path, record_path.with_suffix(".nc")):
        if path.exists():
            target = target_dir / f"{path.name}.{stamp}"
            os.replace(path, target)
            moved.append(target)
    _VERIFIED.pop(record_path, None)
    return moved


def write_batch(
    results_dir: str | os.PathLike, points: Sequence[PointData], fields_spec: Mapping[str, Any], fields_ds: Any = None
) -> Batch:
    """Write one batch (fields file, record, index links) and return it, verified by construction.

    ``fields_ds`` is :func:`fields_dataset` of the points with fields (rows in that order); the
    points without arrays (failed, or no fields asked for) get no row.
    """
    results_dir = Path(results_dir)
    bid = new_batch_id([p.point_id for p in points])
    record_path, fields_path = batch_paths(results_dir, bid)
    body: dict[str, Any] = {
        "format": FORMAT,
        "batch": bid,
        "numerics_version": NUMERICS_VERSION,
        "undulate_version": __version__,
        "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "fields_spec": dict(fields_spec),
        "fields_file": None,
        "fields_size": None,
        "fields_blake2b": None,
        "compression": None,
        "points": [],
    }
    rows: dict[str, int] = {}
    if fields_ds is not None:
        rows = {str(pid): i for i, pid in enumerate(fields_ds["point_id"].values)}
        compression = available_compression()
        with atomic_path(fields_path) as tmp:
            fields_ds.to_netcdf(tmp, engine="netcdf4", encoding=fields_encoding(fields_ds, compression))
            digest, size = file_digest(tmp), tmp.stat().st_size
        body.update(fields_file=fields_path.name, fields_size=size, fields_blake2b=digest, compression=compression)
    for p in points:
        body["points"].append(
            {
                "point_id": p.point_id,
                "row": rows.get(p.point_id),
                "status": p.status,
                "message": p.message,
                "sweep": p.sweep,
                "scalars": {k: finite_or_none(v) for k, v in p.scalars.items()},
                "params": p.params,
            }
        )
    with atomic_path(record_path) as tmp:
        tmp.write_bytes(record_bytes(body))
    atomic_links(index_dir(results_dir), {p.point_id: bid for p in points})
    # what read_batch would return, without reading back what was just written
    batch = Batch(
        bid=bid,
        record_path=record_path,
        fields_path=fields_path if fields_ds is not None else None,
        fields_spec=dict(fields_spec),
        created=body["created"],
        points={},
        compression=body["compression"],
    )
    for entry in body["points"]:
        batch.points[entry["point_id"]] = StoredPoint(
            entry["point_id"],
            entry["row"],
            entry["status"],
            entry["message"],
            entry["scalars"],
            entry["params"],
            entry["sweep"],
            batch,
        )
    stamps = (_stamp(record_path), _stamp(fields_path) if batch.fields_path else None)
    _VERIFIED[record_path] = (stamps, batch)
    return batch


def load_points(
    results_dir: str | os.PathLike, pids: Iterable[str], *, scalars: bool = True
) -> Iterable[tuple[str, Any]]:
    """``(pid, Dataset or None)`` for each point (:func:`point_dataset`, or :func:`point_fields`
    without ``scalars``); fields files are opened once per batch.

    None: the store has no such point.  A bad batch raises :class:`CorruptBatch`.
    """
    view = point_dataset if scalars else point_fields
    by_batch: dict[str, list[StoredPoint]] = {}
    missing = []
    for pid in pids:
        stored = lookup(results_dir, pid)
        if stored is None:
            missing.append(pid)
        else:
            by_batch.setdefault(stored.batch.bid, []).append(stored)
    for pid in missing:
        yield pid, None
    for group in by_batch.values():
        fields = open_fields(group[0].batch) if any(s.row is not None for s in group) else None
        for stored in group:
            yield stored.point_id, view(stored, fields)
