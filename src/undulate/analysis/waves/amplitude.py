"""Curvature amplitude A(s): time maximum of |κ| over the last period (code, E14) or the Fourier
amplitude at f = 1 (text) (Eq. 4.5, D11)."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from .conventions import BODY_WINDOW, FREQUENCY_START, PERIOD
from .estimates import BodyEstimate, _Estimate
from .run import _as_run, _Missing, _nan_estimate, _profile, _Run
from .statistics import body_stats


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
