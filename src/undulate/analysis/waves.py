"""Body-wave kinematics of one run: f, A(s), φ(s), λ(s), ψ and u_T,max (thesis §4.1–4.2, Eqs. 5.4–5.6).

Input is a single-run dataset as the pipeline caches it (``SimulationResult.to_dataset()``): dims ``t``
(time in periods) and ``s`` (arc length / L0, head at 0) and the fields ``kappa`` (κ̄1 L0), ``r2``, ``r3``,
``u2``, ``u3``; ``kappa0`` may be absent and is then rebuilt from the parameters in ``ds.attrs``.  The
stored window may be the whole run, t ≥ 1 or only the last period, sampled every 0.01 or 0.02 periods,
with any number of nodes, in float32 or float64.

Every estimator returns NaN together with a reason (never an invented number) when the quantity does
not exist or the stored window is too short.  Conventions (details and thesis passages in
docs/CHOICES.md; "E#" are its text-vs-code choices):

* body window s ∈ [0.1, 0.9] (thesis §4.1, Eq. 4.4) and body means/standard deviations as window-normalised
  integrals, trapezoid rule over the nodes (Eqs. 4.4–4.6 divided by the window length, E10);
* f: periodogram peak of κ(s, ·) over t ≥ 1 (D9, E17), refined to a least-squares sinusoid fit;
* A(s): time maximum of |κ| over the last period (thesis code, docs/CHOICES.md E14) or the Fourier amplitude at f = 1
  (thesis text, ``estimator="fft"``);
* φ(s): argmax of the Pearson-normalised cross-correlation of κ0 and κ (Eqs. 4.1–4.3, E16) over t ≥ 2,
  positive when κ lags κ0 (E12), wrapped to (−π, π]; its body mean/std on the branch of least spread;
* λ(s): zero-curvature isolines of the last period, aligned, smoothing spline t(s), λ = 1/(dt/ds)
  (Eq. 4.6, D12), anterior mean up to s_cut = 0.5 (code) or 0.7 (text) (E15);
* ψ: cos ψ = t·e_S/|t| with t = −∂s r (tail → head) and e_S the PCA swimming direction of the last
  period (Eqs. 5.4–5.5, D13, E13, E18);
* u_T,max: time mean over the last period of the body maximum of u·e_W (thesis code, D14/E18) or the
  global maximum of Eq. 5.6.

Units: times in periods, lengths in L0, curvature in 1/L0, angles in radians.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
import xarray as xr
from scipy.interpolate import BSpline, splev, splrep
from scipy.signal import fftconvolve
from scipy.spatial import cKDTree

from ..model import kinematics
from ..model.actuation import preferred_curvature
from ..model.parameters import parameters_from_dict
from ..model.results import usable as status_usable
from .defaults import with_defaults

__all__ = [
    "BODY_WINDOW",
    "KINEMATICS_META",
    "KINEMATICS_KEYS",
    "BodyEstimate",
    "PhaseLag",
    "Wavelength",
    "AngleOfAttack",
    "TransverseVelocity",
    "body_stats",
    "frequency",
    "amplitude",
    "curvature_power_spectrum",
    "phase_lag",
    "cross_correlation",
    "wavelength",
    "angle_of_attack",
    "transverse_velocity_max",
    "point_kinematics",
    "kinematics_dataset",
]

# --------------------------------------------------------------------------------------------------
# named constants

#: Body window s ∈ [0.1, 0.9] of every body mean/std (thesis §4.1, Eq. 4.4).
BODY_WINDOW = (0.1, 0.9)
#: The time unit is the undulation period of κ0, so the preferred frequency is f0 = 1 (§3.5).
PERIOD = 1.0
#: Frequency window t ≥ 1 (thesis code, docs/CHOICES.md E17): skips the switch-on ramp of κ0 (E5).
FREQUENCY_START = 1.0
#: A frequency needs at least two periods of data: with fewer the periodogram peak is a
#: few-cycle fit that cannot distinguish f from its neighbours reliably.
MIN_FREQUENCY_SPAN = 2.0
#: Zero-padding factor of the coarse periodogram (bin = 1 / (8 × span)) before the refinement.
FREQUENCY_PADDING = 8
#: The refinement scans ±2 coarse bins in this many steps and interpolates the best one.
FREQUENCY_REFINE_STEPS = 21
#: Phase-lag window t ≥ 2 (thesis code, docs/CHOICES.md E16).
PHASE_START = 2.0
#: Extra lag samples beyond ±half a period, so that a peak at ±π still has two neighbours
#: for the parabolic interpolation.
LAG_MARGIN = 3
#: Wavelength cutoffs: anterior mean over s ≤ 0.5 (thesis code) or s ≤ 0.7 (thesis text, Fig 4.4D);
#: docs/CHOICES.md E15.
S_CUT_CODE = 0.5
S_CUT_TEXT = 0.7
#: Linking distance of zero-curvature points in the (s, t) plane: the thesis code's DBSCAN eps = 0.1
#: (D12), widened on coarse grids to 1.5 × the 90th percentile of the nearest-neighbour distance so
#: that neighbouring points of one isoline stay linked whatever N and λ.
ISOLINE_EPS = 0.1
ISOLINE_EPS_SPACING = 1.5
#: Rising and falling zeros never belong to one isoline; this coordinate offset keeps them apart.
DIRECTION_SEPARATION = 10.0
#: Clusters with fewer points are noise (the thesis code's DBSCAN uses min_samples = 3).
MIN_ISOLINE_POINTS = 3
#: At least this many isolines must survive; a single one cannot be told from a transient.
MIN_ISOLINES = 2
#: RMS scatter (periods) the smoothing spline t(s) may leave; the thesis code's splrep(s=0.001) on its
#: ≈750 points (N = 250, three isolines) corresponds to ≈1e-3 periods.  Fixing the RMS rather than the
#: total keeps the fit independent of N.
SPLINE_RMS = 1e-3
#: dt/ds counts as reversed when it has the opposite sign of its median and exceeds this fraction of
#: |median| (a mere divergence λ → ∞, dt/ds → 0, must not count).
REVERSAL_FRACTION = 0.05
#: Nodes whose curvature amplitude is below this fraction of the body maximum carry no wave
#: (the free ends, where κ = 0 is a boundary condition).
ZERO_AMPLITUDE_FRACTION = 1e-3
#: Smaller curvature (1/L0) is round-off of a rod at rest.
ROUNDOFF_CURVATURE = 1e-12
#: ψ is averaged over the whole body (Eq. 5.5) and u_T is maximised over the whole body (Eq. 5.6).
WHOLE_BODY = (0.0, 1.0)
#: Tolerance on s when selecting window nodes (s may be float32: 0.1 → 0.099999994).
S_TOL = 1e-6
#: Attributes without which κ0 cannot be rebuilt (the mask and ramp settings default to the code's).
GAIT_KEYS = ("A0", "lam0")

#: The keys of point_kinematics (besides "notes") with their units and long names.
KINEMATICS_META: dict[str, tuple[str, str]] = {
    "f": ("1", "undulation frequency f / f0, body mean of the κ periodogram peak (D9)"),
    "A_mean": ("1", "body-mean curvature amplitude Ā L0 over s ∈ [0.1, 0.9] (Eq. 4.5, D11)"),
    "A_std": ("1", "standard deviation σA L0 of the curvature amplitude over s ∈ [0.1, 0.9] (Eq. 4.5)"),
    "phase_lag_mean": ("rad", "body-mean phase lag φ̄ of κ behind κ0 (Eqs. 4.1–4.4, D10)"),
    "phase_lag_std": ("rad", "standard deviation σφ of the phase lag over the body (Eq. 4.4)"),
    "lam_mean": ("1", "anterior mean wavelength λ̄ / L0 up to s_cut (Eq. 4.6, D12)"),
    "lam_std": ("1", "anterior standard deviation σλ / L0 of the wavelength (Eq. 4.6)"),
    "psi_mean": ("rad", "mean angle of attack ψ̄ over body and last period (Eq. 5.5, D13)"),
    "psi_max": ("rad", "time mean over the last period of the body maximum of ψ (D13, E18)"),
    "uT_max": ("1", "maximum transverse centreline velocity u_T,max T / L0 (Eq. 5.6, D14, E18)"),
    "c_mean": ("1", "emergent shape factor c = Ā λ̄ / (2π) (§5.2.2)"),
}
KINEMATICS_KEYS = tuple(KINEMATICS_META)


# --------------------------------------------------------------------------------------------------
# result containers


@dataclass(frozen=True)
class BodyEstimate:
    """A quantity along the body with its body-window mean and standard deviation.

    ``reason`` is None when ``mean`` is a number, otherwise why it is NaN.
    """

    mean: float
    std: float
    profile: xr.DataArray | None
    reason: str | None = None


@dataclass(frozen=True)
class PhaseLag(BodyEstimate):
    """φ(s) (rad) with the cross-correlation map CC(s, lag) (Fig 4.2D) and the peak correlation."""

    cc: xr.DataArray | None = None
    peak_cc: xr.DataArray | None = None
    method: str = ""


@dataclass(frozen=True)
class Wavelength(BodyEstimate):
    """λ(s) (L0) with everything Fig 4.4 plots.

    ``zeros``: zero-curvature points of the last period (variables ``t``, ``s``, ``isoline``; isoline −1
    marks noise or points outside the aligned set); ``aligned``: their aligned times ``t_aligned``;
    ``spline``: the smoothing spline t(s) (a scipy BSpline, times in the reference isoline's frame);
    ``s_cut``: the anterior cutoff used; ``n_isolines``: usable isolines.
    """

    zeros: xr.Dataset | None = None
    spline: BSpline | None = None
    s_cut: float = S_CUT_CODE
    n_isolines: int = 0


@dataclass(frozen=True)
class AngleOfAttack:
    """ψ(s, t) (rad) over the last period, ψ̄ (Eq. 5.5) and ψ_max (time mean of the body max, E18)."""

    mean: float
    max: float
    psi: xr.DataArray | None
    e_S: np.ndarray | None
    reason: str | None = None


@dataclass(frozen=True)
class TransverseVelocity:
    """u_T = u·e_W over the last period and its maximum (Eq. 5.6 / E18)."""

    max: float
    uT: xr.DataArray | None
    e_W: np.ndarray | None
    statistic: str = "time_mean"
    reason: str | None = None


# --------------------------------------------------------------------------------------------------
# input preparation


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


@dataclass(frozen=True)
class _Estimate:
    """What an estimator computes, as plain numbers and arrays: the public functions label them
    (DataArrays, Datasets), :func:`point_kinematics` keeps only the numbers.

    ``values``: the profile along s (or None); ``extra``: the estimator's other arrays.
    """

    mean: float
    std: float
    values: np.ndarray | None = None
    reason: str | None = None
    extra: dict = field(default_factory=dict)

    @classmethod
    def failed(cls, reason: str, values: np.ndarray | None = None, **extra) -> "_Estimate":
        return cls(math.nan, math.nan, values, reason, extra)


# --------------------------------------------------------------------------------------------------
# 5. body-window statistics


def body_stats(values, s, window: tuple[float, float] = BODY_WINDOW, weighting: str = "trapezoid") -> tuple[Any, Any]:
    """Mean and standard deviation of ``values`` (..., ns) over the nodes with s in ``window``.

    ``weighting="trapezoid"``: the window-normalised integrals of Eqs. 4.4–4.6 (their 1/0.8 factor is
    implicit in the thesis, E10), trapezoid rule over the window nodes, so graded or resampled meshes
    give the same answer.  ``weighting="nodes"``: the arithmetic node mean of the thesis code.
    NaN inside the window propagates.  Returns floats for 1-D input, arrays otherwise.
    """
    values = np.asarray(values, dtype=float)
    s = np.asarray(s, dtype=float)
    sel = _window_mask(s, window)
    if not sel.any():
        nan = np.full(values.shape[:-1], np.nan)
        return (float(nan), float(nan)) if values.ndim == 1 else (nan, nan)
    v = values[..., sel]
    if weighting == "trapezoid" and sel.sum() > 1:
        x = s[sel]
        w = np.empty_like(x)
        w[1:-1] = 0.5 * (x[2:] - x[:-2])
        w[0], w[-1] = 0.5 * (x[1] - x[0]), 0.5 * (x[-1] - x[-2])
    elif weighting in ("trapezoid", "nodes"):
        w = np.ones(sel.sum())
    else:
        raise ValueError(f"weighting must be 'trapezoid' or 'nodes', got {weighting!r}")
    w = w / w.sum()
    mean = v @ w
    std = np.sqrt(np.maximum((v - mean[..., None]) ** 2 @ w, 0.0))
    if values.ndim == 1:
        return float(mean), float(std)
    return mean, std


# --------------------------------------------------------------------------------------------------
# 1. undulation frequency (D9)


def frequency(
    ds,
    *,
    t_start: float = FREQUENCY_START,
    window: tuple[float, float] = BODY_WINDOW,
    weighting: str = "trapezoid",
    min_span: float = MIN_FREQUENCY_SPAN,
) -> BodyEstimate:
    """Undulation frequency f(s) (1/period) from the periodogram peak of κ(s, ·) over t ≥ ``t_start``.

    The thesis identifies f as the single line of the κ power spectrum (§4.2, Fig 4.2C; D9).  A coarse
    peak of the Hann-windowed, zero-padded periodogram is refined to the frequency of the
    least-squares sinusoid (with a free mean) near it: unlike the plain periodogram peak, that fit
    is not pulled by the negative-frequency image, so two periods already give f to 1e-4.
    Needs at least ``min_span`` periods of data (NaN with reason otherwise).
    """
    try:
        run = _as_run(ds)
    except _Missing as err:
        return _nan_estimate(str(err))
    est = _frequency(run, t_start, window, weighting, min_span)
    prof = None if est.values is None else _profile(est.values, run.s, "f", "1", _F_LONG_NAME)
    return BodyEstimate(est.mean, est.std, prof, est.reason)


_F_LONG_NAME = "undulation frequency f / f0 (periodogram peak of κ)"


def _frequency(run: _Run, t_start: float, window: tuple[float, float], weighting: str, min_span: float) -> _Estimate:
    """:func:`frequency` on plain arrays (``values`` = f(s))."""
    try:
        kappa = run.field("kappa")
    except _Missing as err:
        return _Estimate.failed(str(err))
    win = run.since(t_start)
    span = run.span(win) + run.dt  # n samples cover n Δt of signal
    if span < min_span - 0.5 * run.dt:
        return _Estimate.failed(
            f"window shorter than {min_span:g} periods (t ≥ {t_start:g} spans {run.span(win):.3g} periods)"
        )
    cols = _window_mask(run.s, window)
    f_s = np.full(len(run.s), np.nan)
    x = kappa[win][:, cols]
    x = x - x.mean(axis=0)
    moving = np.max(np.abs(x), axis=0) > ROUNDOFF_CURVATURE
    if moving.any():
        f_s[np.flatnonzero(cols)[moving]] = _peak_frequency(x[:, moving], run.dt)
    if not moving.all():
        return _Estimate.failed("no undulation: κ ≡ 0 at some body-window nodes", f_s)
    mean, std = body_stats(f_s, run.s, window, weighting)
    return _Estimate(mean, std, f_s)


def _peak_frequency(x: np.ndarray, dt: float) -> np.ndarray:
    """Frequency of the dominant sinusoid in each column of the zero-mean (nt, n) array ``x``."""
    n = x.shape[0]
    span = n * dt
    nfft = int(2 ** math.ceil(math.log2(n * FREQUENCY_PADDING)))
    power = np.abs(np.fft.rfft(x * np.hanning(n)[:, None], n=nfft, axis=0)) ** 2
    freqs = np.fft.rfftfreq(nfft, dt)
    # below one cycle per window there is no oscillation to speak of (what remains of the mean lives there)
    power[freqs < 1.0 / span] = -1.0
    coarse = np.argmax(power, axis=0)
    bin_width = freqs[1]
    tc = (np.arange(n) - 0.5 * (n - 1)) * dt  # centred time: a well-conditioned 3×3 Gram matrix
    out = np.empty(x.shape[1])
    for k in np.unique(coarse):  # few distinct coarse peaks (usually one): vectorised per group
        cols = np.flatnonzero(coarse == k)
        grid = freqs[k] + bin_width * np.linspace(-2.0, 2.0, FREQUENCY_REFINE_STEPS)
        grid = grid[grid > 0]
        xs = x[:, cols]
        # explained variance of the least-squares fit c0 + c1 cos 2πft + c2 sin 2πft at every grid f at
        # once: a stack of (n, 3) bases, its 3×3 Gram matrices and their solves (one call each instead of
        # one per f; each stack item is the same BLAS/LAPACK call on the same data, so the same bits)
        arg = (2 * np.pi * grid)[:, None] * tc
        basis = np.stack([np.ones_like(arg), np.cos(arg), np.sin(arg)], axis=2)
        basis_t = basis.transpose(0, 2, 1)
        proj = basis_t @ xs
        fit = np.sum(proj * np.linalg.solve(basis_t @ basis, proj), axis=1)
        out[cols] = _parabolic_peak(fit, grid[0], grid[1] - grid[0])
    return out


def _parabolic_peak(y: np.ndarray, x0: float, dx: float) -> np.ndarray:
    """Location of the maximum of each column of ``y`` sampled at x0 + i dx (3-point parabola)."""
    i = np.clip(np.argmax(y, axis=0), 1, y.shape[0] - 2)
    c = np.arange(y.shape[1])
    ym, y0, yp = y[i - 1, c], y[i, c], y[i + 1, c]
    denom = ym - 2 * y0 + yp
    with np.errstate(invalid="ignore", divide="ignore"):
        delta = np.where(denom < 0, 0.5 * (ym - yp) / denom, 0.0)
    return x0 + (i + np.clip(delta, -0.5, 0.5)) * dx


# --------------------------------------------------------------------------------------------------
# 2. amplitude (D11, E14)


def amplitude(
    ds,
    *,
    estimator: str = "max",
    window: tuple[float, float] = BODY_WINDOW,
    weighting: str = "trapezoid",
    t_start: float = FREQUENCY_START,
) -> BodyEstimate:
    """Curvature amplitude A(s) (κ L0, same units as A0) and its body mean Ā and std σA (Eq. 4.5).

    ``estimator``:
      * ``"max"`` (default, thesis code, docs/CHOICES.md E14): max over the last period of |κ(s, t)|;
      * ``"max_signed"``: max over the last period of κ(s, t) (the code's literal expression; equal to
        ``"max"`` for a zero-mean oscillation);
      * ``"fft"`` (thesis text §4.2): √(power at f = 1) scaled so that A sin(2πt + ϑ) gives A, i.e.
        2 |Σ κ e^{−2πi t}| / n over the whole periods that end at t_end and lie in t ≥ ``t_start``
        (endpoint excluded, so the f = 1 line sits exactly on a Fourier bin).
    """
    try:
        run = _as_run(ds)
    except _Missing as err:
        return _nan_estimate(str(err))
    est = _amplitude(run, estimator, window, weighting, t_start)
    if est.values is None:
        return _nan_estimate(est.reason)
    prof = _profile(est.values, run.s, "A", "1", _A_LONG_NAMES[estimator])
    return BodyEstimate(est.mean, est.std, prof)


_A_LONG_NAMES = {
    "max": "curvature amplitude A L0 (max over the last period)",
    "max_signed": "curvature amplitude A L0 (max over the last period)",
    "fft": "curvature amplitude A L0 (√ power at f = 1)",
}


def _amplitude(run: _Run, estimator: str, window: tuple[float, float], weighting: str, t_start: float) -> _Estimate:
    """:func:`amplitude` on plain arrays (``values`` = A(s))."""
    try:
        kappa = run.field("kappa")
    except _Missing as err:
        return _Estimate.failed(str(err))
    if estimator in ("max", "max_signed"):
        last = kappa[run.last_period()]
        if run.span(run.last_period()) < PERIOD - 0.5 * run.dt:
            return _Estimate.failed("window shorter than 1 period")
        A_s = np.max(np.abs(last) if estimator == "max" else last, axis=0)
    elif estimator == "fft":
        if not run.whole_periods_sampled:
            return _Estimate.failed(f"Δt = {run.dt:g} does not divide the period; no Fourier bin at f = 1")
        m = _whole_periods(run, t_start)
        if m < 1:
            return _Estimate.failed("window shorter than 1 period")
        n = m * run.samples_per_period
        seg = kappa[len(run.t) - 1 - n : len(run.t) - 1]  # [t_end − m, t_end): m whole periods
        phase = np.exp(-2j * np.pi * run.t[len(run.t) - 1 - n : len(run.t) - 1] / PERIOD)
        A_s = 2.0 * np.abs(phase @ seg) / n
    else:
        raise ValueError(f"estimator must be 'max', 'max_signed' or 'fft', got {estimator!r}")
    mean, std = body_stats(A_s, run.s, window, weighting)
    return _Estimate(mean, std, A_s)


def _whole_periods(run: _Run, t_start: float) -> int:
    """Number of whole periods ending at t_end that lie in t ≥ t_start."""
    return int(math.floor((run.span(run.since(t_start)) + 0.25 * run.dt) / PERIOD))


def curvature_power_spectrum(ds, *, t_start: float = FREQUENCY_START) -> xr.DataArray:
    """Power spectrum P(s, f) of κ over the whole periods in t ≥ ``t_start`` (Figs 4.2C, 4.3A/C).

    Scaled so that a sinusoid of amplitude A at a resolved frequency shows P = A² (√P at f = 1 is the
    ``fft`` amplitude).  Frequencies in 1/period.
    """
    run = _as_run(ds)
    kappa = run.field("kappa")
    m = max(_whole_periods(run, t_start), 1)
    n = min(m * run.samples_per_period, len(run.t) - 1)
    seg = kappa[len(run.t) - 1 - n : len(run.t) - 1]
    spec = np.fft.rfft(seg, axis=0) / n
    spec[1:] *= 2.0
    power = np.abs(spec) ** 2
    return xr.DataArray(
        power.T,
        coords={"s": run.s, "f": np.fft.rfftfreq(n, run.dt)},
        dims=("s", "f"),
        name="power",
        attrs={"units": "1", "long_name": "curvature power |κ̂(s, f)|² L0²"},
    )


# --------------------------------------------------------------------------------------------------
# 3. phase lag (D10, Eqs. 4.1–4.4, E16)


def phase_lag(
    ds,
    *,
    t_start: float = PHASE_START,
    method: str = "auto",
    window: tuple[float, float] = BODY_WINDOW,
    weighting: str = "trapezoid",
) -> PhaseLag:
    """Phase lag φ(s) = 2π Δt_lag^max of κ behind κ0 (rad, in (−π, π], > 0 when κ lags; E12).

    CC(s, Δ) = ⟨κ0'(t) κ'(t + Δ)⟩ / (σκ0 σκ) is Eq. 4.1 with the means removed and normalised by the
    standard deviations of Eqs. 4.2–4.3 of the two segments, so CC ∈ [−1, 1] (docs/CHOICES.md E16).
    Its maximum over one period of lags is located to sub-sample accuracy with a 3-point parabola.

    ``method``:
      * ``"linear"``: κ0 over the latest whole periods of t ≥ ``t_start`` (the code's window; E16),
        κ over the same stretch shifted by each lag Δ ∈ [−½ − margin, ½ + margin] period (Eq. 4.1);
      * ``"circular"``: the circular correlation over exactly the last period — valid because the
        steady state is periodic — used when fewer than ~2 periods are stored at t ≥ ``t_start``;
      * ``"auto"``: linear when possible, otherwise circular.
    The body mean/std (Eq. 4.4) are taken over φ(s) on the branch of least spread (``_tightest_branch``:
    φ(s) unwrapped along s, and independent of the direction of a phase slip), then the mean is wrapped.
    """
    _phase_method(method)
    try:
        run = _as_run(ds)
    except _Missing as err:
        return PhaseLag(math.nan, math.nan, None, str(err))
    est = _phase_lag(run, t_start, method, window, weighting)
    if est.values is None:
        return PhaseLag(math.nan, math.nan, None, est.reason)
    cc, lags, chosen = est.extra["cc"], est.extra["lags"], est.extra["method"]
    cc_da = xr.DataArray(
        cc.T,
        coords={"s": run.s, "lag": lags * run.dt},
        dims=("s", "lag"),
        name="cc",
        attrs={"units": "1", "long_name": "normalised cross-correlation CC(s, Δt_lag) of κ0 and κ"},
    )
    cc_da["lag"].attrs.update(units="1", long_name="time lag Δt_lag / T (κ evaluated at t + Δt_lag)")
    prof = _profile(est.values, run.s, "phase_lag", "rad", "phase lag φ of κ behind κ0, wrapped to (−π, π]")
    peak_da = _profile(est.extra["peak"], run.s, "peak_cc", "1", "maximum of the normalised cross-correlation")
    return PhaseLag(est.mean, est.std, prof, est.reason, cc=cc_da, peak_cc=peak_da, method=chosen)


def _phase_lag(run: _Run, t_start: float, method: str, window: tuple[float, float], weighting: str) -> _Estimate:
    """:func:`phase_lag` on plain arrays (``values`` = φ(s); ``extra``: cc (lag, s), lags, peak, method)."""
    try:
        kappa = run.field("kappa")
        run.check_kappa0()
    except _Missing as err:
        return _Estimate.failed(str(err))
    n_per = run.samples_per_period
    half = n_per // 2
    K = half + LAG_MARGIN
    win = run.since(t_start)
    n_w = len(run.t) - win.start
    if n_w < n_per + 1:
        win = run.last_period()  # t ≥ t_start not stored (short run): the last period is all there is
        n_w = len(run.t) - win.start
    m = (n_w - 2 * K) // n_per
    chosen = method if method != "auto" else ("linear" if m >= 1 else "circular")
    if chosen == "linear" and m < 1:
        return _Estimate.failed("window shorter than 2 periods for the linear correlation")
    if chosen == "circular" and not run.whole_periods_sampled:
        return _Estimate.failed(f"Δt = {run.dt:g} does not divide the period")
    if len(run.t) < n_per + 1:
        return _Estimate.failed("window shorter than 1 period")
    lags = np.arange(-K, K + 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        if chosen == "linear":
            r0 = win.start + _reference_start(n_w, m * n_per, K)
            cc = _linear_cc(kappa[win], run.kappa0(slice(r0, r0 + m * n_per)), K=K)
        else:
            cc = _circular_cc(kappa[-n_per:], run.kappa0(slice(len(run.t) - n_per, None)), lags)
    central = np.abs(lags) <= half
    i_peak = np.argmax(np.where(central[:, None], np.nan_to_num(cc, nan=-np.inf), -np.inf), axis=0)
    valid = np.all(np.isfinite(cc), axis=0)
    lag = np.full(len(run.s), np.nan)
    peak = np.full(len(run.s), np.nan)
    if valid.any():
        c = np.flatnonzero(valid)
        i = i_peak[c]
        ym, y0, yp = cc[i - 1, c], cc[i, c], cc[i + 1, c]
        denom = ym - 2 * y0 + yp
        delta = np.where(denom < 0, 0.5 * (ym - yp) / np.where(denom < 0, denom, 1.0), 0.0)
        delta = np.clip(delta, -0.5, 0.5)
        lag[c] = (lags[i] + delta) * run.dt / PERIOD
        peak[c] = y0 - 0.25 * (ym - yp) * delta
    phi = _wrap(2 * np.pi * lag)
    extra = {"cc": cc, "lags": lags, "peak": peak, "method": chosen}
    sel = _window_mask(run.s, window)
    if not np.all(np.isfinite(phi[sel])):
        return _Estimate.failed("κ or κ0 vanishes at body-window nodes (no correlation)", phi, **extra)
    branch = phi.copy()
    branch[sel] = _tightest_branch(phi[sel], run.s[sel], weighting)
    mean, std = body_stats(branch, run.s, window, weighting)
    return _Estimate(float(_wrap(mean)), std, phi, extra=extra)


def _phase_method(method: str) -> str:
    if method not in ("auto", "linear", "circular"):
        raise ValueError(f"method must be 'auto', 'linear' or 'circular', got {method!r}")
    return method


def _tightest_branch(phi: np.ndarray, s: np.ndarray, weighting: str) -> np.ndarray:
    """φ(s) + 2π n(s) with the integers n(s) chosen so that the body spread of Eq. 4.4 is smallest.

    The lag of maximum correlation is defined only modulo one period, so φ(s) is a set of points on
    the circle.  Unwrapping along s (np.unwrap) is not enough: where the curvature amplitude nearly
    vanishes (the a ≳ 10^3 corner, s ≈ 0.7), φ turns by ≈ π within two nodes, and whether it turns up
    or down flips between neighbouring grid points, moving the posterior body by 2π and φ̄ by ~1.5 rad
    (docs/CHOICES.md, "Phase lag").  Cutting the circle at each of the profile's values in turn and
    keeping the cut of least weighted variance is independent of that direction; for a profile that
    varies by less than π between nodes and spans less than a full turn it is the np.unwrap result.
    """
    x = np.mod(phi, 2 * np.pi)
    cuts = np.unique(x)
    # candidate c: the values below c move up by 2π, so the profile lies in [c, c + 2π)
    branches = np.where(x[None, :] < cuts[:, None], x[None, :] + 2 * np.pi, x[None, :])
    _, spread = body_stats(branches, s, (s[0], s[-1]), weighting)
    return branches[int(np.argmin(np.round(spread, 12)))]


def _wrap(phi):
    """Wrap angles to (−π, π]."""
    return np.pi - np.mod(np.pi - np.asarray(phi, dtype=float), 2 * np.pi)


def _reference_start(n_w: int, n_ref: int, K: int) -> int:
    """Start, within a window of n_w samples, of the κ0 reference of _linear_cc: its latest n_ref
    samples before the margin of K lags."""
    return n_w - K - n_ref


def _linear_cc(kappa: np.ndarray, kappa0_ref: np.ndarray, K: int) -> np.ndarray:
    """CC(k, s) for lags k = −K..K of κ (n_w, ns) against the κ0 reference (n_ref, ns), the samples
    [r0, r0 + n_ref) of the window with r0 = _reference_start."""
    n_w = kappa.shape[0]
    n_ref = kappa0_ref.shape[0]
    r0 = _reference_start(n_w, n_ref, K)  # κ0 reference [r0, r0 + n_ref); κ segments [r0 + k, r0 + k + n_ref)
    ref = kappa0_ref - kappa0_ref.mean(axis=0)
    sd0 = np.sqrt(np.mean(ref**2, axis=0))
    # Σ_n ref[n] κ[i + n] for every start i (a correlation along t only)
    num = fftconvolve(kappa, ref[::-1], mode="valid", axes=0)[r0 - K : r0 + K + 1] / n_ref
    c1 = np.concatenate([np.zeros((1, kappa.shape[1])), np.cumsum(kappa, axis=0)])
    c2 = np.concatenate([np.zeros((1, kappa.shape[1])), np.cumsum(kappa**2, axis=0)])
    starts = r0 + np.arange(-K, K + 1)
    m1 = (c1[starts + n_ref] - c1[starts]) / n_ref
    m2 = (c2[starts + n_ref] - c2[starts]) / n_ref
    sd = np.sqrt(np.maximum(m2 - m1**2, 0.0))
    scale = sd0 * sd
    return np.where(scale > ROUNDOFF_CURVATURE**2, num / scale, np.nan)


def _circular_cc(kappa: np.ndarray, kappa0: np.ndarray, lags: np.ndarray) -> np.ndarray:
    """Circular CC over one period (n samples, endpoint excluded) at integer lags (mod n)."""
    n = kappa.shape[0]
    a = kappa0 - kappa0.mean(axis=0)
    b = kappa - kappa.mean(axis=0)
    num = np.fft.irfft(np.conj(np.fft.rfft(a, axis=0)) * np.fft.rfft(b, axis=0), n=n, axis=0) / n
    scale = np.sqrt(np.mean(a**2, axis=0) * np.mean(b**2, axis=0))
    cc = np.where(scale > ROUNDOFF_CURVATURE**2, num / scale, np.nan)
    return cc[np.mod(lags, n)]


def cross_correlation(ds, s: float = 0.5, **options) -> xr.DataArray:
    """CC(Δt_lag) at body position ``s`` (linear interpolation between nodes; Fig 4.2B)."""
    result = phase_lag(ds, **options)
    if result.cc is None:
        raise ValueError(f"no cross-correlation: {result.reason}")
    out = result.cc.interp(s=s)
    out.attrs.update(result.cc.attrs)
    return out


# --------------------------------------------------------------------------------------------------
# 4. wavelength (D12, Eq. 4.6, Fig 4.4, E15)


def wavelength(
    ds,
    *,
    s_cut: float = S_CUT_CODE,
    window: tuple[float, float] = BODY_WINDOW,
    weighting: str = "trapezoid",
    spline_rms: float = SPLINE_RMS,
) -> Wavelength:
    """Wavelength λ(s) = 1 / (dt/ds) (L0) from the zero-curvature isolines of the last period.

    Steps (Fang-Yen's method as in §4.2, Fig 4.4): (i) zeros of κ in t at every node (linear
    interpolation between samples), with their crossing direction; (ii) isolines = connected
    components of the graph linking zeros of equal direction closer than eps = 0.1 in (s, t) (the code's
    DBSCAN eps, widened on coarse grids; a DBSCAN-like clustering on a cKDTree); components with fewer
    than 3 points are noise;
    (iii) alignment: each isoline is shifted by its mean time offset to the others, estimated jointly
    by least squares (t_p = τ(s_p) + o_isoline); (iv) cubic smoothing spline τ(s) through the
    node means (RMS scatter ``spline_rms`` periods); (v) λ = v / f with v = 1/τ' and f = 1.
    The anterior mean/std run over s ∈ [window[0], s_cut] (default 0.5, thesis code; 0.7 = text; docs/CHOICES.md E15).
    NaN with reason when dt/ds changes sign inside the averaged window [window[0], s_cut] (a reversal
    behind s_cut leaves λ̄ defined, §4.2) or fewer than 2 isolines survive.
    """
    try:
        run = _as_run(ds)
    except _Missing as err:
        return Wavelength(math.nan, math.nan, None, str(err), s_cut=s_cut)
    est = _wavelength(run, s_cut, window, weighting, spline_rms)
    zeros, tck = est.extra.get("zeros"), est.extra.get("tck")
    if zeros is not None:
        zeros = xr.Dataset({name: ("point", values) for name, values in zeros.items()})
        zeros["t"].attrs.update(units="1", long_name="time of zero curvature t / T")
        zeros["s"].attrs.update(units="1", long_name="body position s / L0")
    prof = None
    if est.values is not None:
        prof = _profile(est.values, run.s, "lam", "1", "wavelength λ / L0 = 1 / (dt/ds) of the zero-curvature isolines")
    return Wavelength(
        est.mean,
        est.std,
        prof,
        est.reason,
        zeros=zeros,
        spline=None if tck is None else BSpline(*tck),
        s_cut=s_cut,
        n_isolines=est.extra.get("n_iso", 0),
    )


def _wavelength(run: _Run, s_cut: float, window: tuple[float, float], weighting: str, spline_rms: float) -> _Estimate:
    """:func:`wavelength` on plain arrays (``values`` = λ(s); ``extra``: zeros (dict of arrays over
    the zero-curvature points), tck (the spline t(s)), n_iso)."""
    try:
        kappa = run.field("kappa")
    except _Missing as err:
        return _Estimate.failed(str(err))
    last = run.last_period()
    if run.span(last) < PERIOD - 0.5 * run.dt:
        return _Estimate.failed("window shorter than 1 period")

    def fail(reason, zeros=None, tck=None, prof=None, n_iso=0):
        return _Estimate.failed(reason, prof, zeros=zeros, tck=tck, n_iso=n_iso)

    t_l, k_l = run.t[last], kappa[last]
    amp = np.max(np.abs(k_l), axis=0)
    if amp.max() <= ROUNDOFF_CURVATURE:
        return fail("no undulation: κ ≡ 0 in the last period")
    live = amp > ZERO_AMPLITUDE_FRACTION * amp.max()
    # (i) zero crossings along t at each node; a sample that is exactly zero counts once
    a, b = k_l[:-1], k_l[1:]
    rising = (a < 0) & (b >= 0)
    falling = (a > 0) & (b <= 0)
    i, j = np.nonzero((rising | falling) & live[None, :])
    if len(i) == 0:
        return fail("no zero-curvature points in the last period")
    tz = t_l[i] + (t_l[i + 1] - t_l[i]) * a[i, j] / (a[i, j] - b[i, j])
    direction = np.where(rising[i, j], 1.0, -1.0)
    # (ii) isolines: components of the graph linking points closer than eps in (s, t), rising and
    # falling zeros apart; eps grows with the point spacing on coarse grids
    pts = np.column_stack([run.s[j], tz, DIRECTION_SEPARATION * direction])
    n_p = len(pts)
    tree = cKDTree(pts)
    eps = ISOLINE_EPS
    if n_p > 1 and not _spacing_below(pts, ISOLINE_EPS / ISOLINE_EPS_SPACING):
        nearest = tree.query(pts, k=2)[0][:, 1]
        eps = max(ISOLINE_EPS, ISOLINE_EPS_SPACING * float(np.percentile(nearest, 90)))
    pairs = tree.query_pairs(r=eps, output_type="ndarray")
    label = _components(n_p, pairs[:, 0], pairs[:, 1])
    sizes = np.bincount(label)
    label = np.where(sizes[label] >= MIN_ISOLINE_POINTS, label, -1)
    # (iii) keep the isolines linked through shared nodes to the largest one (offsets need overlap)
    label = _overlapping_set(label, j)
    keep = label >= 0
    iso_ids, iso = np.unique(label[keep], return_inverse=True)
    n_iso = len(iso_ids)

    def zero_points(t_aligned=None, lab=None):
        data = {
            "t": tz,
            "s": run.s[j],
            "direction": direction,
            "isoline": lab if lab is not None else np.full(n_p, -1),
        }
        if t_aligned is not None:
            data["t_aligned"] = t_aligned
        return data

    if n_iso < MIN_ISOLINES:
        return fail(f"fewer than {MIN_ISOLINES} usable isolines ({n_iso})", zeros=zero_points(), n_iso=n_iso)
    jk, tk = j[keep], tz[keep]
    nodes, node = np.unique(jk, return_inverse=True)
    n_nodes = len(nodes)
    tau, offsets = _align(tk, node, iso, n_nodes, n_iso)
    t_aligned = np.full(n_p, np.nan)
    t_aligned[keep] = tk - offsets[iso]
    lab = np.full(n_p, -1)
    lab[keep] = iso
    zeros = zero_points(t_aligned, lab)
    # (iv) smoothing spline through the node means, weighted by the number of points per node
    counts = np.bincount(node, minlength=n_nodes).astype(float)
    s_nodes = run.s[nodes]
    if n_nodes < 4:
        return fail("isolines cover fewer than 4 nodes", zeros=zeros, n_iso=n_iso)
    tck = splrep(s_nodes, tau, w=np.sqrt(counts), k=3, s=counts.sum() * spline_rms**2)
    # (v) λ(s) at the nodes covered by the isolines
    covered = (run.s >= s_nodes[0] - S_TOL) & (run.s <= s_nodes[-1] + S_TOL)
    slope = np.full(len(run.s), np.nan)
    slope[covered] = splev(run.s[covered], tck, der=1)
    with np.errstate(divide="ignore"):
        lam = PERIOD / slope  # v = λ f with f = 1: λ = 1 / (dt/ds)
    # reversal test on a fine grid inside the anterior window [window[0], s_cut] that λ̄ averages: §4.2
    # introduces the cutoff so that λ̄ exists despite a posterior reversal (docs/CHOICES.md, E15)
    lo, hi = max(window[0], s_nodes[0]), min(s_cut, window[1], s_nodes[-1])
    if hi > lo:
        fine = np.linspace(lo, hi, 201)
        d = splev(fine, tck, der=1)
        typical = np.median(d)
        reversed_ = np.sign(typical) * d < -REVERSAL_FRACTION * abs(typical)
        if typical == 0 or reversed_.any():
            where = fine[np.argmax(reversed_)] if reversed_.any() else float("nan")
            return fail(
                f"wave speed reverses sign at s ≈ {where:.2f} (dt/ds changes sign within "
                f"s ∈ [{window[0]:g}, {min(s_cut, window[1]):g}]); no wavelength",
                zeros=zeros,
                tck=tck,
                prof=lam,
                n_iso=n_iso,
            )
    anterior = (window[0], s_cut)
    sel = _window_mask(run.s, anterior)
    if not np.all(np.isfinite(lam[sel])) or not sel.any():
        return fail(
            f"isolines do not cover s ∈ [{anterior[0]:g}, {anterior[1]:g}]",
            zeros=zeros,
            tck=tck,
            prof=lam,
            n_iso=n_iso,
        )
    mean, std = body_stats(lam, run.s, anterior, weighting)
    return _Estimate(mean, std, lam, extra={"zeros": zeros, "tck": tck, "n_iso": n_iso})


#: Above this many zero-curvature points _spacing_below leaves the question to the tree query.
_BRUTE_FORCE_POINTS = 600


def _spacing_below(pts: np.ndarray, spacing: float) -> bool:
    """True when every point's nearest neighbour is certainly closer than ``spacing``.

    Then the 90th percentile of the nearest-neighbour distances (which cannot exceed their maximum)
    is too, and the linking distance is ISOLINE_EPS whatever its exact value: the usual case, and
    the tree query and percentile it skips cost more than the rest of the isoline search.  The
    margin covers the rounding by which these brute-force distances may differ from the tree's.
    """
    if len(pts) > _BRUTE_FORCE_POINTS:
        return False
    largest = 0.0
    # a zero point's nearest neighbour has its crossing direction (the third coordinate, 2 ×
    # DIRECTION_SEPARATION apart otherwise), so the search runs within each direction on (s, t)
    for direction in np.unique(pts[:, 2]):
        s, t = pts[pts[:, 2] == direction, :2].T
        if len(s) < 2:
            return False
        d2 = (s[:, None] - s[None, :]) ** 2 + (t[:, None] - t[None, :]) ** 2
        np.fill_diagonal(d2, np.inf)
        largest = max(largest, float(np.max(np.min(d2, axis=1))))
    return math.sqrt(largest) < spacing * (1 - 1e-9)


def _align(t: np.ndarray, node: np.ndarray, iso: np.ndarray, n_nodes: int, n_iso: int):
    """Least-squares fit of t_p = τ[node_p] + o[iso_p] with o[0] = 0 (isoline 0 is the reference).

    τ is eliminated from the normal equations (τ = node mean of t − o), leaving an n_iso − 1 square
    system for the offsets (its Schur complement), regular because every isoline shares nodes with
    the reference set (_overlapping_set).  Returns (τ per node, o per isoline).
    """
    C = np.zeros((n_nodes, n_iso))
    np.add.at(C, (node, iso), 1.0)  # points of isoline i at node j
    per_node = C.sum(axis=1)
    sum_node = np.bincount(node, weights=t, minlength=n_nodes)
    sum_iso = np.bincount(iso, weights=t, minlength=n_iso)
    schur = np.diag(C.sum(axis=0)) - C.T @ (C / per_node[:, None])
    rhs = sum_iso - C.T @ (sum_node / per_node)
    offsets = np.zeros(n_iso)
    if n_iso > 1:
        offsets[1:] = np.linalg.solve(schur[1:, 1:], rhs[1:])
    tau = (sum_node - C @ offsets) / per_node
    return tau, offsets


def _components(n: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Connected components of the undirected graph on nodes 0 … n−1 with edges u[k]–v[k]: int32 labels
    numbered in the order of each component's smallest node, as scipy's
    ``csgraph.connected_components(directed=False)`` numbers them (the isoline ranking breaks ties
    of size by that order).  Min-label hooking with pointer jumping on the edge arrays: the sparse
    matrix a csgraph call builds costs more than the search on these few hundred points."""
    root = np.arange(n)  # root[x] <= x, in the component of x
    while len(u):
        ru, rv = root[u], root[v]
        if np.array_equal(ru, rv):
            break
        low = np.minimum(ru, rv)
        np.minimum.at(root, ru, low)  # hook each root on the smallest root it is linked to
        np.minimum.at(root, rv, low)
        while True:  # every node straight to its root
            jumped = root[root]
            if np.array_equal(jumped, root):
                break
            root = jumped
    return np.unique(root, return_inverse=True)[1].astype(np.int32)


def _overlapping_set(label: np.ndarray, node: np.ndarray) -> np.ndarray:
    """Relabel isolines 0, 1, … (largest first) keeping only those that share nodes, directly or via
    others, with the largest; the rest become −1.  Offsets between isolines that never cover a common
    node could not be estimated."""
    ok = label >= 0
    if not ok.any():
        return label
    ids, inv, sizes = np.unique(label[ok], return_inverse=True, return_counts=True)
    order = np.argsort(-sizes, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    iso = rank[inv]  # 0 = largest
    n_iso = len(ids)
    node_ids, nd = np.unique(node[ok], return_inverse=True)
    # bipartite graph isolines ↔ nodes
    comp = _components(n_iso + len(node_ids), iso, n_iso + nd)
    out = np.full(len(label), -1)
    out[np.flatnonzero(ok)] = np.where(comp[iso] == comp[0], iso, -1)
    # renumber the surviving isolines consecutively (keeps 0 = largest)
    surv = np.unique(out[out >= 0])
    remap = np.full(n_iso, -1)
    remap[surv] = np.arange(len(surv))
    out[out >= 0] = remap[out[out >= 0]]
    return out


# --------------------------------------------------------------------------------------------------
# 6. angle of attack (Eqs. 5.4–5.5, D13, E13, E18)


def _swimming_axes(run: _Run) -> tuple[np.ndarray, np.ndarray]:
    """e_S (first PCA axis of the last-period centroid path, along the net displacement; docs/CHOICES.md E13) and
    e_W = e1 × e_S (the in-plane perpendicular).  Computed once per run (ψ and u_T both need it)."""
    if "axes" not in run._cache:
        try:
            run._cache["axes"] = _swimming_axes_of(run)
        except _Missing as err:
            run._cache["axes"] = err
    axes = run._cache["axes"]
    if isinstance(axes, _Missing):
        raise _Missing(str(axes))
    return axes


def _swimming_axes_of(run: _Run) -> tuple[np.ndarray, np.ndarray]:
    last = run.last_period()
    R = kinematics.centroid(run.field("r2")[last], run.field("r3")[last], run.s)
    net = R[-1] - R[0]
    spread = np.ptp(R, axis=0).max()
    if not np.all(np.isfinite(R)) or spread <= ROUNDOFF_CURVATURE:
        raise _Missing("the centroid does not move in the last period; no swimming direction")
    t = run.t[last]
    e_S = kinematics.swimming_direction_pca(t, R, t0=float(t[0]), period=float(t[-1] - t[0]))
    if np.linalg.norm(net) <= ROUNDOFF_CURVATURE:
        raise _Missing("no net displacement over the last period; swimming direction undefined")
    return e_S, kinematics.transverse_direction(e_S)


def angle_of_attack(ds, *, window: tuple[float, float] = WHOLE_BODY, weighting: str = "trapezoid") -> AngleOfAttack:
    """ψ(s, t) = arccos(t·e_S / |t|) ∈ [0, π] over the last period (Eq. 5.4, rad).

    The tangent points tail → head, t = −∂s r (the swimmer moves head first, so ψ is small for a
    straight rod), and e_S is the PCA swimming direction (E13).  ψ̄ is the time mean of the body mean
    of |ψ| (Eq. 5.5; |ψ| = ψ here), ψ_max the time mean of the body maximum (thesis code, docs/CHOICES.md E18).
    ``window`` is the body range (Eq. 5.5 integrates over the whole body).
    """
    try:
        run = _as_run(ds)
    except _Missing as err:
        return AngleOfAttack(math.nan, math.nan, None, None, str(err))
    est = _angle_of_attack(run, window, weighting)
    da = None
    if est.values is not None:
        da = xr.DataArray(
            est.values,
            coords={"t": est.extra["t"], "s": run.s},
            dims=("t", "s"),
            name="psi",
            attrs={"units": "rad", "long_name": "angle of attack ψ between tail→head tangent and e_S"},
        )
    return AngleOfAttack(est.mean, est.extra.get("max", math.nan), da, est.extra.get("e_S"), est.reason)


def _angle_of_attack(run: _Run, window: tuple[float, float], weighting: str) -> _Estimate:
    """:func:`angle_of_attack` on plain arrays: ``mean`` = ψ̄, ``values`` = ψ(t, s) over the last
    period; ``extra``: max (ψ_max), t (the times of ψ), e_S."""
    try:
        e_S, _ = _swimming_axes(run)
    except _Missing as err:
        return _Estimate.failed(str(err))
    last = run.last_period()
    r2, r3 = run.field("r2")[last], run.field("r3")[last]
    t2 = -np.gradient(r2, run.s, axis=1)
    t3 = -np.gradient(r3, run.s, axis=1)
    norm = np.hypot(t2, t3)
    with np.errstate(invalid="ignore", divide="ignore"):
        cos_psi = (t2 * e_S[0] + t3 * e_S[1]) / norm
    psi = np.arccos(np.clip(cos_psi, -1.0, 1.0))
    t = run.t[last]
    if not np.all(np.isfinite(psi)):
        return _Estimate.failed("degenerate tangent (zero length) in the last period", psi, t=t, e_S=e_S)
    body_mean, _ = body_stats(np.abs(psi), run.s, window, weighting)
    body_max = np.max(psi[:, _window_mask(run.s, window)], axis=1)
    mean = kinematics.time_average(t, body_mean, t[0], t[-1])
    peak = kinematics.time_average(t, body_max, t[0], t[-1])
    return _Estimate(mean, math.nan, psi, extra={"max": peak, "t": t, "e_S": e_S})


# --------------------------------------------------------------------------------------------------
# 7. transverse velocity (Eq. 5.6, D14, E18)


def transverse_velocity_max(
    ds, *, statistic: str = "time_mean", window: tuple[float, float] = WHOLE_BODY
) -> TransverseVelocity:
    """u_T,max (L0/period) of u_T = u·e_W over the last period, e_W = e1 × e_S (second PCA axis).

    ``statistic="time_mean"`` (thesis code, docs/CHOICES.md E18): time mean of the body maximum of the signed u_T;
    ``statistic="global"`` (Eq. 5.6): maximum over body and period.  The code's second SVD axis has an
    arbitrary sign; e1 × e_S fixes it, and for a periodic, mirror-symmetric gait the time mean of the
    body maximum does not depend on it.
    """
    _uT_statistic(statistic)
    try:
        run = _as_run(ds)
    except _Missing as err:
        return TransverseVelocity(math.nan, None, None, statistic, str(err))
    est = _transverse_velocity_max(run, statistic, window)
    if est.values is None:
        return TransverseVelocity(math.nan, None, None, statistic, est.reason)
    da = xr.DataArray(
        est.values,
        coords={"t": est.extra["t"], "s": run.s},
        dims=("t", "s"),
        name="uT",
        attrs={"units": "1", "long_name": "transverse centreline velocity u·e_W T / L0"},
    )
    return TransverseVelocity(est.mean, da, est.extra["e_W"], statistic)


def _uT_statistic(statistic: str) -> str:
    if statistic not in ("time_mean", "global"):
        raise ValueError(f"statistic must be 'time_mean' or 'global', got {statistic!r}")
    return statistic


def _transverse_velocity_max(run: _Run, statistic: str, window: tuple[float, float]) -> _Estimate:
    """:func:`transverse_velocity_max` on plain arrays: ``mean`` = u_T,max, ``values`` = u_T(t, s)
    over the last period; ``extra``: t (its times), e_W."""
    try:
        _, e_W = _swimming_axes(run)
        last = run.last_period()
        uT = kinematics.project(run.field("u2")[last], run.field("u3")[last], e_W)
    except _Missing as err:
        return _Estimate.failed(str(err))
    t = run.t[last]
    body_max = np.max(uT[:, _window_mask(run.s, window)], axis=1)
    if statistic == "global":
        value = float(np.max(body_max))
    else:
        value = kinematics.time_average(t, body_max, t[0], t[-1])
    return _Estimate(value, math.nan, uT, extra={"t": t, "e_W": e_W})


# --------------------------------------------------------------------------------------------------
# 8. everything for one sweep point

_OPTIONS = {
    "window": BODY_WINDOW,  # body window of f, A, φ and the lower end of the λ window
    "weighting": "trapezoid",  # body_stats weighting
    "frequency_start": FREQUENCY_START,
    "amplitude_estimator": "max",
    "phase_start": PHASE_START,
    "phase_method": "auto",
    "s_cut": S_CUT_CODE,
    "spline_rms": SPLINE_RMS,
    "psi_window": WHOLE_BODY,
    "uT_statistic": "time_mean",
}


def kinematics_options(options: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The options :func:`point_kinematics` uses: ``options`` over the defaults (unknown ones refused)."""
    return with_defaults(_OPTIONS, options, "point_kinematics")


def point_kinematics(ds: xr.Dataset, **options) -> dict[str, Any]:
    """Body-wave kinematics of one run as plain floats (NaN when absent) plus ``notes``.

    Keys: f [1/period], A_mean, A_std [κ L0, like A0], phase_lag_mean, phase_lag_std [rad],
    lam_mean, lam_std [L0], psi_mean, psi_max [rad], uT_max [L0/period], c_mean = Ā λ̄ / (2π) [1],
    and ``notes`` = {key: reason} for every NaN.  Options (defaults): window (0.1, 0.9),
    weighting "trapezoid", frequency_start 1.0, amplitude_estimator "max", phase_start 2.0,
    phase_method "auto", s_cut 0.5, spline_rms 1e-3, psi_window (0, 1), uT_statistic "time_mean".
    Datasets whose ``status`` attribute is not ok/retried give all NaN.
    """
    opt = with_defaults(_OPTIONS, options, "point_kinematics")
    out: dict[str, Any] = {key: math.nan for key in KINEMATICS_KEYS}
    notes: dict[str, str] = {}
    status = ds.attrs.get("status", "ok")  # synthetic datasets carry no status: nothing says they failed
    if not status_usable(status):
        reason = f"simulation status {status!r}" + (f": {ds.attrs['message']}" if ds.attrs.get("message") else "")
        out["notes"] = {key: reason for key in KINEMATICS_KEYS}
        return out
    try:
        run = _Run.from_dataset(ds)
    except _Missing as err:
        out["notes"] = {key: str(err) for key in KINEMATICS_KEYS}
        return out
    window, weighting = tuple(opt["window"]), opt["weighting"]

    def put(keys, values, reason):
        for key, value in zip(keys, values):
            out[key] = float(value)
            if not math.isfinite(out[key]):
                notes[key] = reason or "not finite"

    # the array estimators behind the public functions: the numbers without the labelled profiles
    f = _frequency(run, opt["frequency_start"], window, weighting, MIN_FREQUENCY_SPAN)
    put(("f",), (f.mean,), f.reason)
    A = _amplitude(run, opt["amplitude_estimator"], window, weighting, opt["frequency_start"])
    put(("A_mean", "A_std"), (A.mean, A.std), A.reason)
    phi = _phase_lag(run, opt["phase_start"], _phase_method(opt["phase_method"]), window, weighting)
    put(("phase_lag_mean", "phase_lag_std"), (phi.mean, phi.std), phi.reason)
    lam = _wavelength(run, opt["s_cut"], window, weighting, opt["spline_rms"])
    put(("lam_mean", "lam_std"), (lam.mean, lam.std), lam.reason)
    psi = _angle_of_attack(run, tuple(opt["psi_window"]), weighting)
    put(("psi_mean", "psi_max"), (psi.mean, psi.extra.get("max", math.nan)), psi.reason)
    uT = _transverse_velocity_max(run, _uT_statistic(opt["uT_statistic"]), tuple(opt["psi_window"]))
    put(("uT_max",), (uT.mean,), uT.reason)
    out["c_mean"] = out["A_mean"] * out["lam_mean"] / (2 * np.pi)
    if not math.isfinite(out["c_mean"]):
        notes["c_mean"] = "; ".join(f"{k}: {notes[k]}" for k in ("A_mean", "lam_mean") if k in notes) or "not finite"
    out["notes"] = notes
    return out


def kinematics_dataset(ds: xr.Dataset, **options) -> xr.Dataset:
    """point_kinematics as a Dataset of 0-d variables with units/long_name; notes as a JSON attribute."""
    values = point_kinematics(ds, **options)
    data = {
        key: ((), values[key], {"units": units, "long_name": long_name})
        for key, (units, long_name) in KINEMATICS_META.items()
    }
    out = xr.Dataset(data)
    out.attrs["notes"] = json.dumps(values["notes"], ensure_ascii=False)
    out.attrs["options"] = json.dumps({**_OPTIONS, **options}, default=str)
    return out
