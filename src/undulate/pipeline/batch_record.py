"""A batch record's bytes: one line of JSON, then a line ``blake2b:<hex>``, the checksum of the
JSON line's bytes; and the errors that say a stored batch must not be trusted.

:func:`record_body` checks the checksum, the JSON, the format and the numerics version before
any field of the record is believed (:func:`.store.read_batch` checks the rest).
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any, Callable, Mapping

from ..model.parameters import NUMERICS_VERSION
from .io import finite_or_none  # re-exported: the store writes a record's scalars with it

__all__ = [
    "FORMAT",
    "HEAL_COMMAND",
    "CorruptBatch",
    "BadIndexLink",
    "file_digest",
    "record_bytes",
    "record_body",
    "finite_or_none",
]

FORMAT = "undulate-batch/1"
#: the command that moves bad batches aside; the next run then simulates their points again
HEAL_COMMAND = "python -m undulate cache verify {results} (or `snakemake --cores 1 check_cache`), then rerun"
_BLOCK = 1 << 20


class CorruptBatch(RuntimeError):
    """A stored batch that must not be trusted; ``path`` is its record, the message says how to heal."""

    def __init__(self, path: Path, reason: str, results_dir: Path | None = None):
        self.path, self.reason = Path(path), reason
        results = results_dir or self.path.parent.parent.parent
        super().__init__(f"bad stored batch {self.path}: {reason}; heal with `{HEAL_COMMAND.format(results=results)}`")


class BadIndexLink(CorruptBatch):
    """An index link names a (good) batch that does not hold the point: the link is what is wrong."""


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


def record_body(raw: bytes, bad: Callable[[str], CorruptBatch]) -> dict[str, Any]:
    """The JSON object of a record's bytes, its checksum, format and numerics version checked;
    ``bad(reason)`` is the error raised otherwise."""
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
    return body
