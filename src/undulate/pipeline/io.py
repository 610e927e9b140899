"""Atomic file writes: a reader never sees a half-written result.

Every writer here writes to a temporary file in the *same directory* as the
target (so that the final :func:`os.replace` is a rename within one file
system), flushes and fsyncs it, renames it over the target and fsyncs the
directory.  If the process dies (even with ``kill -9``) before the rename, the
target is untouched; what may remain is a hidden temporary file named
``.<target name>.<host>.<pid>.<random>.part`` that no pipeline step ever reads
(:func:`remove_stale_parts` deletes those whose writer is gone).

xarray and the figure code are imported lazily so that importing this module
(done while Snakemake parses the workflow) stays cheap.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import socket
import tempfile
from pathlib import Path
from typing import Any, Callable, Iterator

__all__ = [
    "atomic_path",
    "atomic_links",
    "write_json",
    "write_netcdf",
    "save_figure",
    "write_text",
    "read_json",
    "remove_stale_parts",
    "PART_SUFFIX",
]

PART_SUFFIX = ".part"


def _host() -> str:
    return socket.gethostname().replace(".", "-") or "host"


def _fsync_dir(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:  # pragma: no cover - e.g. platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(target: str | os.PathLike, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path beside ``target``; on success it atomically becomes ``target``.

    The caller writes the complete file to the yielded path (by any means).  On
    an exception the temporary file is removed and ``target`` is left as it was.
    ``suffix`` is appended to the temporary name for writers that infer the
    format from the extension (matplotlib); the name still ends in ``.part``
    before that suffix is added, so ``*.nc``-style globs never match it unless
    the suffix itself is ``.nc`` — pass the suffix only where needed.
    """
    target = Path(target)
    directory = target.parent
    directory.mkdir(parents=True, exist_ok=True)
    prefix = f".{target.name}.{_host()}.{os.getpid()}."
    fd, tmp_name = tempfile.mkstemp(prefix=prefix, suffix=PART_SUFFIX + suffix, dir=directory)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        _fsync_file(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600; results are for everyone to read
        os.replace(tmp, target)
        _fsync_dir(directory)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def atomic_links(directory: str | os.PathLike, links: dict[str, str]) -> None:
    """Create or replace symbolic links ``directory/<name>`` → ``target``, each atomically.

    Each link is made under a temporary ``.part`` name and renamed over ``name`` (a reader sees the
    old link or the new one, never none); the directory is fsynced once for all of them.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    prefix = f".{_host()}.{os.getpid()}."
    for name, target in links.items():
        tmp = directory / f".{name}{prefix}{os.urandom(4).hex()}{PART_SUFFIX}"
        os.symlink(target, tmp)
        try:
            os.replace(tmp, directory / name)
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
            raise
    _fsync_dir(directory)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _json_default(obj: Any) -> Any:
    # numpy scalars/arrays and paths, without importing numpy here
    if hasattr(obj, "tolist"):
        return obj.tolist()
    if hasattr(obj, "item"):
        return obj.item()
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    if isinstance(obj, (set, frozenset)):
        return sorted(obj)
    raise TypeError(f"cannot serialise {type(obj).__name__} to JSON")


def finite_or_none(value: Any) -> float | None:
    """A scalar (a number or a 0-d array) as JSON stores it: a finite float, else None (JSON null)."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def clean_nonfinite(obj: Any) -> Any:
    """Replace NaN/inf by None so the JSON is standard (strict parsers reject NaN)."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: clean_nonfinite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean_nonfinite(v) for v in obj]
    return obj


def netcdf_attr(value: Any) -> Any:
    """A netCDF attribute value: numbers and strings as they are, booleans as 0/1, None as "",
    numpy scalars as Python numbers, anything else as JSON (NaN as null)."""
    if hasattr(value, "tolist"):  # numpy scalars and arrays
        value = value.tolist()
    if isinstance(value, bool):
        return int(value)
    if value is None:
        return ""
    if isinstance(value, (int, float, str)):
        return value
    return json.dumps(clean_nonfinite(value))


def write_json(target: str | os.PathLike, data: Any, *, indent: int | None = 2) -> Path:
    """Atomically write ``data`` as JSON (NaN/inf become ``null``)."""
    data = json.loads(json.dumps(data, default=_json_default))  # normalise numpy types first
    text = json.dumps(clean_nonfinite(data), indent=indent, sort_keys=False, allow_nan=False)
    return write_text(target, text + "\n")


def write_text(target: str | os.PathLike, text: str) -> Path:
    """Atomically write a text file."""
    with atomic_path(target) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(target)


def read_json(path: str | os.PathLike) -> Any:
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


def write_netcdf(target: str | os.PathLike, dataset: Any, **kwargs: Any) -> Path:
    """Atomically write an :class:`xarray.Dataset` to netCDF (netCDF4 engine by default)."""
    kwargs.setdefault("engine", "netcdf4")
    with atomic_path(target) as tmp:
        dataset.to_netcdf(tmp, **kwargs)
    return Path(target)


def save_figure(target: str | os.PathLike, figure: Any, **kwargs: Any) -> Path:
    """Atomically save a matplotlib figure; the format comes from ``target``'s extension."""
    target = Path(target)
    kwargs.setdefault("format", target.suffix.lstrip(".") or None)
    with atomic_path(target) as tmp:
        figure.savefig(tmp, **kwargs)
    return target


def write_with(target: str | os.PathLike, writer: Callable[[Path], None], suffix: str = "") -> Path:
    """Atomically create ``target`` with an arbitrary ``writer(tmp_path)`` (e.g. an animation)."""
    with atomic_path(target, suffix=suffix) as tmp:
        writer(tmp)
    return Path(target)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # pragma: no cover - exists, owned by someone else
        return True
    return True


def remove_stale_parts(directory: str | os.PathLike) -> int:
    """Delete temporary ``*.part*`` files in ``directory`` left by dead writers on this host.

    Files written by live processes, or by processes on other hosts (a cluster
    node may still be writing), are left alone.  Returns the number removed.
    """
    directory = Path(directory)
    if not directory.is_dir():
        return 0
    host = _host()
    removed = 0
    for entry in directory.iterdir():
        name = entry.name
        if not (name.startswith(".") and PART_SUFFIX in name):
            continue
        # .<target>.<host>.<pid>.<random>.part[suffix]
        stem = name[: name.index(PART_SUFFIX)]
        pieces = stem.rsplit(".", 3)
        if len(pieces) != 4:
            continue
        _, part_host, part_pid, _ = pieces
        if part_host != host or not part_pid.isdigit() or _pid_alive(int(part_pid)):
            continue
        with contextlib.suppress(FileNotFoundError):
            entry.unlink()
            removed += 1
    return removed


@contextlib.contextmanager
def logged(path: str | os.PathLike | None) -> Iterator[None]:
    """Send the ``undulate`` loggers, stdout and stderr of a job to its log file (no-op for None)."""
    if path is None:
        yield
        return
    import logging

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a", encoding="utf-8") as fh:
        handler = logging.StreamHandler(fh)
        handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
        logger = logging.getLogger("undulate")
        logger.addHandler(handler)
        level = logger.level
        logger.setLevel(logging.INFO)
        try:
            with contextlib.redirect_stdout(fh), contextlib.redirect_stderr(fh):
                yield
        except BaseException:
            import traceback

            traceback.print_exc(file=fh)
            raise
        finally:
            logger.removeHandler(handler)
            logger.setLevel(level)
