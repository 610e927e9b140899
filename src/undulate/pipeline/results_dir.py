"""The results directory a job writes: checked writable before anything is simulated.

:func:`check_results_dir` runs while the workflow parses (creating nothing);
:func:`ensure_writable` runs in a job before its first simulation, so a read-only or misnamed
``results/`` fails at once with a clear :class:`ResultsDirError` rather than after the first batch.
"""

from __future__ import annotations

import errno
import os
from pathlib import Path

__all__ = ["ResultsDirError", "ensure_writable", "check_results_dir"]


class ResultsDirError(OSError):
    """The results directory cannot be written; raised before any simulation starts."""

    def __str__(self) -> str:  # the message alone, without OSError's "[Errno n]" prefix
        return str(self.strerror)


def ensure_writable(results_dir: str | os.PathLike, *subdirs: str) -> None:
    """Create ``results_dir/<subdir>`` and prove each writable with a probe file, or raise.

    A probe write (not :func:`os.access`) is the only test that also catches read-only mounts,
    a full disk and ``results_dir`` naming a file.
    """
    for sub in subdirs or ("",):
        directory = Path(results_dir) / sub
        try:
            directory.mkdir(parents=True, exist_ok=True)
            with open(directory / f".write-probe.{os.getpid()}", "wb") as fh:
                fh.write(b"probe")
                fh.flush()
                os.fsync(fh.fileno())
            os.unlink(fh.name)
        except OSError as exc:
            raise ResultsDirError(
                exc.errno or errno.EIO,
                f"the results directory {str(results_dir)!r} is not writable ({directory}: "
                f"{type(exc).__name__}: {exc.strerror or exc}); nothing was simulated. Fix its permissions or "
                f"free space, or choose another one with `--config results_dir=DIR`",
            ) from None


def check_results_dir(results_dir: str | os.PathLike) -> None:
    """Fail fast (while the workflow parses, creating nothing) if ``results_dir`` cannot be written.

    The nearest existing ancestor must be a writable directory: a ``results_dir`` below a
    regular file, on a read-only mount or without write permission is refused here, before
    Snakemake lists the outputs.
    """
    path = Path(results_dir).absolute()
    existing = path
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    problem = None
    if not existing.is_dir():
        problem = f"{existing} is not a directory"
    elif not os.access(existing, os.W_OK | os.X_OK):
        problem = f"{existing} is not writable by this user (or is on a read-only file system)"
    if problem:
        raise ResultsDirError(
            errno.EACCES,
            f"the results directory {str(results_dir)!r} cannot be written: {problem}; "
            "nothing was simulated. Choose another one with `--config results_dir=DIR`",
        )
