"""Hash-bucket chunking of a sweep's points into simulation jobs.

Points are assigned to ``n_chunks`` buckets by ``int(id, 16) % n_chunks`` with ``n_chunks`` a
power of two, ``2**ceil(log2(n_points / chunk_size))``.  A point's bucket depends only on its id
and on ``n_chunks``: extending a grid by less than a factor two keeps every old point in its
bucket, so only the buckets that receive new points change (and rerun, simulating only the new
points, since finished points are cached per point).  Only non-empty buckets become jobs.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Sequence

__all__ = ["chunk_buckets", "default_n_chunks", "chunk_marker_path"]

#: chunk names carry at least this many digits, so they sort as numbers
MIN_CHUNK_DIGITS = 3


def chunk_buckets(ids: Sequence[str], n_chunks: int) -> dict[str, list[str]]:
    """``{"<n_chunks>-<bucket>": [ids]}`` for the non-empty buckets, in bucket order."""
    width = max(MIN_CHUNK_DIGITS, len(str(n_chunks - 1)))
    buckets: dict[int, list[str]] = {}
    for pid in ids:
        buckets.setdefault(int(pid, 16) % n_chunks, []).append(pid)
    return {f"{n_chunks}-{b:0{width}d}": buckets[b] for b in sorted(buckets)}


def default_n_chunks(n_points: int, chunk_size: int) -> int:
    """The power of two nearest above ``n_points / chunk_size``."""
    wanted = max(1, math.ceil(n_points / chunk_size))
    return 1 << (wanted - 1).bit_length()


def chunk_marker_path(results_dir: str | os.PathLike, sweep: str, chunk: str) -> Path:
    """The manifest of one simulation chunk, ``results/chunks/<sweep>/<chunk>.json``: the chunk's
    point ids, each point's status and batch, and the kinematics its job computed in memory."""
    return Path(results_dir) / "chunks" / sweep / f"{chunk}.json"
