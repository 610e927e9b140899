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
version, the checksum of the fields file, that every point's stored parameters hash to its id,
and the physical plausibility of the stored scalars (:func:`implausible`).  Anything that fails
raises :class:`CorruptBatch`, which names the file and the command that heals it; the callers
move the batch aside (:func:`quarantine_batch`) and simulate its points again.  Verified
checksums are remembered per process by (path, size, mtime), so a job that reads a batch for
several points hashes it once.

Batches hold points with equal field shapes (one simulate call of equal numerics normally gives
one batch; a call mixing resolutions is split, :func:`group_points`).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from .. import __version__
from ..model.parameters import NUMERICS_VERSION
from ..model.results import SCALAR_KEYS as RESULT_SCALAR_KEYS
from ..model.results import SCALAR_META, USABLE, Status
from .identity import point_id_of
from .io import atomic_links, atomic_path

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
]

FORMAT = "undulate-batch/1"
#: numeric scalars every point record carries (docs/ARCHITECTURE.md), NaN (null) when failed
SCALAR_KEYS = tuple(key for key in RESULT_SCALAR_KEYS if key not in ("status", "message"))
#: the command that moves bad batches aside; the next run then simulates their points again
HEAL_COMMAND = "python -m undulate cache verify {results} (or `snakemake --cores 1 check_cache`), then rerun"
#: the solver declares a run failed above this period energy-balance error (docs/ARCHITECTURE.md)
ENERGY_BALANCE_BOUND = 1.0
#: relative slack of the sign checks (W ≥ 0, D_I ≤ 0, D_F ≤ 0) against round-off in the quadrature
SIGN_TOLERANCE = 1e-9
_BLOCK = 1 << 20


class CorruptBatch(RuntimeError):
    """A stored batch that must not be trusted; ``path`` is its record, the message says how to heal."""

    def __init__(self, path: Path, reason: str, results_dir: Path | None = None):
        self.path, self.reason = Path(path), reason
        results = results_dir or self.path.parent.parent.parent
        super().__init__(f"bad stored batch {self.path}: {reason}; heal with `{HEAL_COMMAND.format(results=results)}`")


class BadIndexLink(CorruptBatch):
    """An index link names a (good) batch that does not hold the point: the link is what is wrong."""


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


def file_digest(path: str | os.PathLike) -> str:
    """blake2b (256 bits) of the file's bytes."""
    h = hashlib.blake2b(digest_size=32)
    with open(path, "rb") as fh:
        while chunk := fh.read(_BLOCK):
            h.update(chunk)
    return h.hexdigest()


_TRAILER = b"blake2b:"


def _bytes_digest(data: bytes) -> bytes:
    return hashlib.blake2b(data, digest_size=32).hexdigest().encode()


def record_bytes(body: Mapping[str, Any]) -> bytes:
    """A batch record as stored: one line of JSON, then ``blake2b:<hex of that line's bytes>``."""
    line = json.dumps(body, sort_keys=True, separators=(",", ":"), allow_nan=False, ensure_ascii=True).encode()
    return line + b"\n" + _TRAILER + _bytes_digest(line) + b"\n"


def _finite_or_none(value: Any) -> float | None:
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


# --------------------------------------------------------------------------- plausibility


def implausible(status: str, scalars: Mapping[str, Any]) -> str | None:
    """Why the stored scalars of a point cannot come from this model, or None.

    For a usable result: U, W, D_I, D_F finite; W ≥ 0 (actuation work), D_I ≤ 0 and D_F ≤ 0
    (dissipation, Eqs. 3.70–3.71), each up to :data:`SIGN_TOLERANCE` of the energy scale; the period
    energy balance |W + D_I + D_F − ΔV| / W (Eq. 3.37), recomputed from the stored numbers, within
    :data:`ENERGY_BALANCE_BOUND`, the bound above which the solver calls a run failed.  A failed
    point must carry no U.
    """

    def get(key: str) -> float:
        value = scalars.get(key)
        return math.nan if value is None else float(value)

    if Status.of(status) not in USABLE:
        return None if not math.isfinite(get("U")) else f"a {status} point carries a finite U = {get('U')}"
    U, W, D_I, D_F = get("U"), get("W"), get("D_I"), get("D_F")
    for name, value in (("U", U), ("W", W), ("D_I", D_I), ("D_F", D_F)):
        if not math.isfinite(value):
            return f"{name} = {value} is not finite"
    scale = abs(W) + abs(D_I) + abs(D_F)
    slack = SIGN_TOLERANCE * scale
    if W < -slack:
        return f"negative actuation work W = {W}"
    if D_I > slack:
        return f"positive internal dissipation D_I = {D_I}"
    if D_F > slack:
        return f"positive fluid dissipation D_F = {D_F}"
    dV = get("V_change")
    if math.isfinite(dV) and W > 0:
        balance = abs(W + D_I + D_F - dV) / W
        if balance > ENERGY_BALANCE_BOUND:
            return f"energy balance |W + D_I + D_F - dV| / W = {balance:.3g} exceeds {ENERGY_BALANCE_BOUND}"
    return None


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


def read_batch(record_path: Path, results_dir: Path | None = None) -> Batch:
    """The verified batch of ``record_path``; raises :class:`CorruptBatch` (or FileNotFoundError)."""
    record_path = Path(record_path)
    stamp = _stamp(record_path)
    cached = _VERIFIED.get(record_path)
    if cached is not None and cached[0][0] == stamp:
        fields_path = cached[1].fields_path
        if fields_path is None or (fields_path.exists() and _stamp(fields_path) == cached[0][1]):
            return cached[1]

    def bad(reason: str) -> CorruptBatch:
        return CorruptBatch(record_path, reason, results_dir)

    raw = record_path.read_bytes()
    if not raw:
        raise bad("empty record")
    line, _, trailer = raw[:-1].rpartition(b"\n") if raw.endswith(b"\n") else (b"", b"", b"")
    if not trailer.startswith(_TRAILER):
        raise bad("record carries no checksum line (truncated or not a batch record)")
    if trailer[len(_TRAILER) :] != _bytes_digest(line):
        raise bad("record checksum mismatch (edited or damaged)")
    try:
        body = json.loads(line.decode("ascii"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise bad(f"record is not JSON ({type(exc).__name__}: {str(exc)[:80]})") from None
    if not isinstance(body, dict):
        raise bad("record is not a JSON object")
    if body.get("format") != FORMAT:
        raise bad(f"format {body.get('format')!r} is not {FORMAT!r}")
    if body.get("numerics_version") != NUMERICS_VERSION:
        raise bad(f"numerics version {body.get('numerics_version')!r} is not {NUMERICS_VERSION!r}")
    bid = record_path.stem
    if body.get("batch") != bid:
        raise bad(f"record names batch {body.get('batch')!r}, not {bid!r}")
    fields_path = None
    fields_stamp = None
    if body.get("fields_file"):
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
        try:
            pid = str(entry["point_id"])
            status = Status.of(entry["status"]).label
            scalars = {k: _finite_or_none(v) for k, v in (entry.get("scalars") or {}).items()}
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
        if row is not None:
            if fields_path is None or not isinstance(row, int) or row < 0 or row in rows:
                raise bad(f"point {pid}: bad row {row!r}")
            rows.add(row)
        batch.points[pid] = StoredPoint(
            pid, row, status, str(entry.get("message", "")), scalars, params, str(entry.get("sweep", "")), batch
        )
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


# --------------------------------------------------------------------------- writing


@dataclass
class PointData:
    """What one finished point gives the store: record entries and (possibly) field arrays."""

    point_id: str
    sweep: str
    params: dict[str, Any]
    status: str
    message: str
    scalars: dict[str, float | None]
    #: name → (dims without `point`, array, attrs); the arrays are already at storage precision
    arrays: dict[str, tuple[tuple[str, ...], Any, dict]] = field(default_factory=dict)
    #: coordinate name → (array, attrs)
    coords: dict[str, tuple[Any, dict]] = field(default_factory=dict)

    def shape_key(self) -> tuple:
        """Points with equal keys can share one fields file."""
        import numpy as np

        return (
            tuple((k, v[0], np.shape(v[1]), str(np.asarray(v[1]).dtype)) for k, v in sorted(self.arrays.items())),
            tuple((k, np.asarray(v[0]).tobytes()) for k, v in sorted(self.coords.items())),
        )


def group_points(points: Sequence[PointData]) -> list[list[PointData]]:
    """Points of one simulate call split into groups of equal field shapes (order kept); points
    without fields (failed, or none asked for) join the first group."""
    groups: dict[tuple, list[PointData]] = {}
    bare = [p for p in points if not p.arrays]
    for p in points:
        if p.arrays:
            groups.setdefault(p.shape_key(), []).append(p)
    out = list(groups.values())
    if not out:
        return [bare] if bare else []
    out[0].extend(bare)
    return out


#: lossless compression of the stored fields, fastest first (docs/CHOICES.md, "Point storage"): LZ4
#: through the blosc HDF5 filter where the netCDF library has it, else zlib; both with byte shuffle
COMPRESSIONS = {
    "blosc_lz4": {"compression": "blosc_lz4", "complevel": 5, "shuffle": True},
    "zlib": {"zlib": True, "complevel": 4, "shuffle": True},
}


def available_compression() -> str:
    """The first of :data:`COMPRESSIONS` this netCDF library can write and read."""
    import netCDF4

    return "blosc_lz4" if getattr(netCDF4, "__has_blosc_support__", False) else "zlib"


def fields_dataset(points: Sequence[PointData]) -> Any:
    """The fields of a group of points as one Dataset with a leading ``point`` dim (in memory)."""
    import numpy as np
    import xarray as xr

    first = points[0]
    data = {
        "point_id": xr.Variable(
            ("point",),
            np.array([p.point_id for p in points], dtype=object),
            {"long_name": "point identity (results/points/index/<id>)"},
        )
    }
    for name, (dims, _, attrs) in first.arrays.items():
        data[name] = xr.Variable(("point",) + tuple(dims), np.stack([p.arrays[name][1] for p in points]), attrs)
    coords = {name: xr.Variable((name,), values, attrs) for name, (values, attrs) in first.coords.items()}
    return xr.Dataset(data, coords=coords)


def _fields_encoding(ds: Any, compression: str) -> dict[str, dict[str, Any]]:
    enc: dict[str, dict[str, Any]] = {"point_id": {"dtype": str}}
    for name, var in ds.data_vars.items():
        if name != "point_id" and var.dtype.kind == "f" and var.ndim >= 3:
            enc[name] = {**COMPRESSIONS[compression], "chunksizes": (1,) + var.shape[1:]}
    return enc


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
            fields_ds.to_netcdf(tmp, engine="netcdf4", encoding=_fields_encoding(fields_ds, compression))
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
                "scalars": {k: _finite_or_none(v) for k, v in p.scalars.items()},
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


# --------------------------------------------------------------------------- point datasets


def point_fields(stored: StoredPoint, fields: Any = None, *, scalars: bool = False) -> Any:
    """The fields of a stored point (its row of the batch's ``fields`` Dataset) with its attrs
    (parameters, status, message, provenance); with ``scalars`` also its 0-d scalars (units,
    long_name).  Without scalars this is what the wave kinematics read."""
    import xarray as xr

    from .io import netcdf_attr

    data, coords = {}, {}
    if fields is not None and stored.row is not None:
        # plain Variables: iterating data_vars or indexing the Dataset builds a DataArray per name
        variables = fields.variables
        for name, var in variables.items():
            if name != "point_id" and name not in fields.coords:
                data[name] = xr.Variable(var.dims[1:], var.values[stored.row], var.attrs)
                for d in var.dims[1:]:
                    if d not in coords and d in fields.coords:
                        coords[d] = variables[d]
    if scalars:
        for key, value in stored.scalars.items():
            units, long_name = SCALAR_META.get(key, ("1", key))
            data[key] = xr.Variable(
                (), math.nan if value is None else float(value), {"units": units, "long_name": long_name}
            )
    ds = xr.Dataset(data, coords=coords)
    attrs = {k: netcdf_attr(v) for k, v in stored.params.items()}
    attrs.update(
        point_id=stored.point_id,
        status=stored.status,
        message=stored.message,
        numerics_version=NUMERICS_VERSION,
        fields=json.dumps(stored.fields_spec),
        computed_for_sweep=stored.sweep,
        created=stored.batch.created,
        batch=stored.batch.bid,
    )
    ds.attrs = attrs
    return ds


def point_dataset(stored: StoredPoint, fields: Any = None) -> Any:
    """The single-point Dataset of a stored point: :func:`point_fields` with its scalars, named as
    in the single-run dataset (docs/ARCHITECTURE.md)."""
    return point_fields(stored, fields, scalars=True)


def open_fields(batch: Batch) -> Any:
    """The fields file of a verified batch, loaded (it passed its checksum, so HDF5 may parse it)."""
    import xarray as xr

    if batch.fields_path is None:
        return None
    if batch.compression == "blosc_lz4" and available_compression() != "blosc_lz4":
        raise RuntimeError(
            f"{batch.fields_path} is compressed with the blosc LZ4 filter, which this netCDF "
            "library lacks; install the environment of workflow/envs/undulate.yaml (netCDF4 wheels "
            "and conda-forge libnetcdf ship the filter)"
        )
    try:
        with xr.open_dataset(batch.fields_path, engine="netcdf4") as ds:
            return ds.load()
    except FileNotFoundError:
        raise
    except Exception as exc:  # noqa: BLE001 - checksummed but unreadable: written by a broken writer
        raise CorruptBatch(
            batch.record_path, f"fields file unreadable ({type(exc).__name__}: {str(exc)[:80]})"
        ) from None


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
