"""Input preparation: one run's fields as float arrays (κ, κ0 rebuilt when absent, r, u) on the
stored window, with the checks that make an estimator return NaN and a reason instead."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from ...model.parameters import parameters_from_dict
from .conventions import GAIT_KEYS, PERIOD, S_TOL
from .estimates import BodyEstimate


class _Missing(Exception):
    """A field or parameter the estimator needs is not in the dataset (carries the reason)."""


@dataclass
class _Run:
    """Float64 arrays of one dataset on a uniform time grid (built once, shared by all estimators)."""

    ds: xr.Dataset
    t: np.ndarray
    s: np.ndarray
    dt: float
    _cache: dict = field(default_factory=dict)
    #: the stored (non-uniform) times when the fields had to be resampled, else None
    _resample_from: np.ndarray | None = None

    @classmethod
    def from_dataset(cls, ds: xr.Dataset) -> "_Run":
        if "t" not in ds.dims or "s" not in ds.dims:
            raise _Missing("no (t, s) fields stored")
        # plain Variables, not ds[...]: a DataArray per access (coords, indexes, attrs copied) costs
        # more than the estimators themselves on a 65-node, 100-step field
        t = np.asarray(_coordinate(ds, "t"), dtype=float)
        s = np.asarray(_coordinate(ds, "s"), dtype=float)
        if len(t) < 3 or len(s) < 3:
            raise _Missing(f"too few samples ({len(t)} times, {len(s)} nodes)")
        steps = np.diff(t)
        dt = float(np.median(steps))
        if not dt > 0:
            raise _Missing("time coordinate is not increasing")
        # float32 times carry ~1e-7 relative rounding; anything beyond 1e-3 of a step is a real
        # non-uniform grid and is resampled linearly onto a uniform one.
        if np.max(np.abs(steps - dt)) > 1e-3 * dt:
            n = int(round((t[-1] - t[0]) / dt)) + 1
            resample = t
        else:
            n, resample = len(t), None
        dt = float(t[-1] - t[0]) / (n - 1)  # the end points are more precise than a float32 step
        run = cls(ds=ds, t=t[0] + dt * np.arange(n), s=s, dt=dt, _resample_from=resample)
        return run

    def field(self, name: str) -> np.ndarray:
        """(nt, ns) float64 array of a stored field."""
        if name not in self._cache:
            if name not in self.ds.variables:
                raise _Missing(f"field {name!r} not stored")
            values = np.asarray(self.ds.variables[name].transpose("t", "s").values, dtype=float)
            if self._resample_from is not None:
                values = _interp_rows(self._resample_from, values, self.t)
            self._cache[name] = values
        return self._cache[name]

    def check_kappa0(self) -> None:
        """Raise _Missing unless κ0 is stored or can be rebuilt from the parameters in the attributes."""
        if "kappa0" in self.ds.variables or "gait" in self._cache:
            return
        missing = [key for key in GAIT_KEYS if key not in self.ds.attrs]
        if missing:  # the defaults would silently invent a gait
            raise _Missing(f"kappa0 not stored and the attrs lack {', '.join(missing)}")
        try:
            self._cache["gait"] = parameters_from_dict(self.ds.attrs)
        except Exception as err:  # missing or invalid attributes: no κ0 to compare with
            raise _Missing(f"kappa0 not stored and not rebuildable from attrs ({err})") from err

    def kappa0(self, rows: slice = slice(None)) -> np.ndarray:
        """κ0(s, t) at the samples ``rows``: stored, or rebuilt from the parameters in the attributes
        (Eqs. 3.68, 3.82).  Rebuilding evaluates κ0 sample by sample, so only the rows an estimator
        uses are computed (the phase lag's reference stretch is a quarter of an S2 window)."""
        self.check_kappa0()
        if "kappa0" in self.ds.variables:
            return self.field("kappa0")[rows]
        # imported here: the actuation kernels are compiled code (about 2 CPU-s to load), and the jobs
        # that import this package for its conventions (figures) never rebuild κ0
        from ...model.actuation import preferred_curvature

        return np.asarray(preferred_curvature(self._cache["gait"], self.s, self.t[rows]), dtype=float)

    # time windows --------------------------------------------------------------------------------
    @property
    def samples_per_period(self) -> int:
        return int(round(PERIOD / self.dt))

    @property
    def whole_periods_sampled(self) -> bool:
        """True when Δt divides the period, so whole periods are whole numbers of samples."""
        return abs(PERIOD / self.dt - self.samples_per_period) < 1e-3

    def since(self, t_start: float) -> slice:
        """Samples with t ≥ t_start (a quarter step of tolerance for float32 times)."""
        return slice(int(np.searchsorted(self.t, t_start - 0.25 * self.dt)), len(self.t))

    def last_period(self) -> slice:
        """Samples of the closed last period [t_end − 1, t_end]."""
        return self.since(self.t[-1] - PERIOD)

    def span(self, window: slice) -> float:
        t = self.t[window]
        return float(t[-1] - t[0]) if len(t) else 0.0


def _coordinate(ds: xr.Dataset, dim: str) -> np.ndarray:
    """Values of coordinate ``dim`` (0, 1, … when the dimension has none, as ``ds[dim]`` gives)."""
    if dim in ds.variables:
        return ds.variables[dim].values
    return np.arange(ds.sizes[dim])


def _interp_rows(t_old: np.ndarray, values: np.ndarray, t_new: np.ndarray) -> np.ndarray:
    """Linear interpolation along axis 0 of (nt, ns) data onto new times."""
    j = np.clip(np.searchsorted(t_old, t_new) - 1, 0, len(t_old) - 2)
    w = ((t_new - t_old[j]) / (t_old[j + 1] - t_old[j]))[:, None]
    return (1 - w) * values[j] + w * values[j + 1]


def _window_mask(s: np.ndarray, window: tuple[float, float]) -> np.ndarray:
    lo, hi = window
    return (s >= lo - S_TOL) & (s <= hi + S_TOL)


def _profile(values: np.ndarray, s: np.ndarray, name: str, units: str, long_name: str) -> xr.DataArray:
    return xr.DataArray(values, coords={"s": s}, dims=("s",), name=name, attrs={"units": units, "long_name": long_name})


def _nan_estimate(reason: str, profile: xr.DataArray | None = None) -> BodyEstimate:
    return BodyEstimate(math.nan, math.nan, profile, reason)


def _as_run(ds) -> _Run:
    return ds if isinstance(ds, _Run) else _Run.from_dataset(ds)
