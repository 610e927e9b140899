"""Which fields a sweep stores (:class:`FieldSpec`), read from its config entry (:func:`parse_fields`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

from .axes import SweepError

__all__ = ["FIELD_DTYPES", "FieldSpec", "parse_fields"]

FIELD_DTYPES = ("float32", "float64")


@dataclass(frozen=True)
class FieldSpec:
    """Which fields a point file keeps, over which window and at which resolution.

    ``window`` is ``"last_period"``, ``"all"`` or a number t_min (keep t ≥ t_min); ``dt``
    sub-samples the stored times (None: every output sample); ``s_report`` resamples s; ``dtype``
    is the precision of the stored 2-d fields, float32 by default, with zlib compression (see
    docs/CHOICES.md, "Field storage").
    """

    variables: tuple[str, ...] | str = ()  # () = none, "all", or names
    window: str | float = "last_period"
    s_report: int | None = None
    dt: float | None = None
    dtype: str = "float32"  # storage precision of the 2-d fields ("float64" keeps every bit)

    @property
    def wanted(self) -> bool:
        return self.variables != ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "variables": self.variables if isinstance(self.variables, str) else list(self.variables),
            "window": self.window,
            "s_report": self.s_report,
            "dt": self.dt,
            "dtype": self.dtype,
        }

    def covers(self, other: "FieldSpec") -> bool:
        """Whether a file stored with this spec holds everything ``other`` asks for."""
        if not other.wanted:
            return True
        if self.variables != "all" and (other.variables == "all" or not set(other.variables) <= set(self.variables)):
            return False
        return (
            _window_start(self.window) <= _window_start(other.window)
            and self.s_report in (None, other.s_report)
            and (self.dt is None or (other.dt is not None and _multiple(other.dt, self.dt)))
            and (self.dtype == "float64" or other.dtype == "float32")
        )


def _window_start(window: str | float) -> float:
    """t_min of a window relative to the run: 'all' = 0, a number = itself, 'last_period' = +inf-ish."""
    if window == "all":
        return 0.0
    if window == "last_period":
        return math.inf
    return float(window)


def _multiple(coarse: float, fine: float) -> bool:
    ratio = coarse / fine
    return abs(ratio - round(ratio)) < 1e-6


def parse_fields(sweep: Mapping[str, Any], key: str) -> FieldSpec:
    """The :class:`FieldSpec` of a sweep's ``fields``, ``fields_window``, ``s_report``, ``fields_dt`` and ``fields_dtype``."""
    spec = sweep.get("fields", "none")
    if spec is None or spec is False or (isinstance(spec, (str, list)) and spec in ("none", [])):
        variables: tuple[str, ...] | str = ()
    elif spec == "all":
        variables = "all"
    elif isinstance(spec, list) and all(isinstance(v, str) for v in spec):
        variables = tuple(spec)
    else:
        raise SweepError(f"{key}.fields", f"expected 'none', 'all' or a list of variable names, got {spec!r}")
    window = sweep.get("fields_window", "all" if variables == "all" else "last_period")
    if window not in ("all", "last_period") and (
        isinstance(window, bool) or not isinstance(window, (int, float)) or not math.isfinite(window) or window < 0
    ):
        raise SweepError(f"{key}.fields_window", f"expected 'all', 'last_period' or a time t_min >= 0, got {window!r}")
    if isinstance(window, int) and not isinstance(window, bool):
        window = float(window)
    s_report = sweep.get("s_report")
    if s_report is not None and (isinstance(s_report, bool) or not isinstance(s_report, int) or s_report < 2):
        raise SweepError(f"{key}.s_report", f"expected an integer >= 2, got {s_report!r}")
    dt = sweep.get("fields_dt")
    if dt is not None and (isinstance(dt, bool) or not isinstance(dt, (int, float)) or not dt > 0):
        raise SweepError(f"{key}.fields_dt", f"expected a time step > 0, got {dt!r}")
    dtype = sweep.get("fields_dtype", "float32")
    if dtype not in FIELD_DTYPES:
        raise SweepError(f"{key}.fields_dtype", f"expected one of {list(FIELD_DTYPES)}, got {dtype!r}")
    return FieldSpec(
        variables=variables, window=window, s_report=s_report, dt=None if dt is None else float(dt), dtype=dtype
    )
