"""What a simulation job tells its log: the job logger, progress lines and exception messages.

A long job is never silent: :class:`Progress` logs the points done of those to simulate (with an
estimate of the time left) every :data:`PROGRESS_INTERVAL` seconds from a timer thread, and
:class:`PointProgress` (the solver's progress callback) the simulated time of the point in flight.
"""

from __future__ import annotations

import logging
import time
import traceback
from typing import TYPE_CHECKING, Sequence

if TYPE_CHECKING:
    from .sweeps import Point

__all__ = ["log", "PROGRESS_INTERVAL", "Progress", "PointProgress", "describe"]

log = logging.getLogger("undulate.jobs")

#: progress lines at least this often (seconds) in long jobs
PROGRESS_INTERVAL = 30.0


class Progress:
    """Progress lines (points done of total, elapsed, estimated remaining) every PROGRESS_INTERVAL s
    while a job simulates, from a timer thread, so a long batch is not silent either."""

    def __init__(self, total: int, label: str):
        import threading

        self.total, self.label, self.done = total, label, 0
        self.start = time.monotonic()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True) if total else None
        if self._thread:
            self._thread.start()

    def _run(self) -> None:
        while not self._stop.wait(PROGRESS_INTERVAL):
            log.info(self.line())

    def line(self) -> str:
        elapsed = time.monotonic() - self.start
        eta = f"about {elapsed / self.done * (self.total - self.done):.0f} s to go" if self.done else "no estimate yet"
        return f"{self.label}: {self.done} of {self.total} points to simulate done, {elapsed:.0f} s elapsed, {eta}"

    def add(self, n: int) -> None:
        self.done += n

    def close(self) -> None:
        self._stop.set()


class PointProgress:
    """The solver's ``progress(index, t_reached, T)`` callback: a line at most every PROGRESS_INTERVAL s
    with the simulated time of the point in flight (long single points are not silent)."""

    def __init__(self, batch: Sequence[Point]):
        self.batch, self.last = batch, time.monotonic()

    def __call__(self, index: int, t_reached: float, T: float) -> None:
        now = time.monotonic()
        if now - self.last >= PROGRESS_INTERVAL:
            self.last = now
            point = self.batch[index] if 0 <= index < len(self.batch) else None
            log.info(
                "point %s (%d of %d in this batch) simulated to t = %.3g of %.3g periods",
                point.point_id if point else "?",
                index + 1,
                len(self.batch),
                t_reached,
                T,
            )


def describe(exc: BaseException) -> str:
    """An exception in one line, with where it was raised (a failed point's message, a log line)."""
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" at {tb[-1].filename}:{tb[-1].lineno}" if tb else ""
    return f"{type(exc).__name__}: {exc}{where}"
