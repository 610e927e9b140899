"""Per-point locks: each point is simulated, written or moved aside only by the holder of its lock.

Two sweeps (or two invocations, or two cluster jobs) may need the same point at the same time.
The lock is ``results/locks/<point_id>.lock``, a POSIX ``lockf`` lock, which NFS supports.
Per-point locks (not one lock per ``results/``) keep chunk jobs of one run parallel.
"""

from __future__ import annotations

import contextlib
import errno
import os
from pathlib import Path
from typing import Iterator

from .job_log import log

__all__ = ["point_lock"]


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
