"""Phase lag φ(s) of κ behind κ0: argmax of the normalised cross-correlation (Eqs. 4.1–4.4, D10, E12, E16)."""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from .conventions import BODY_WINDOW, LAG_MARGIN, PERIOD, PHASE_START, ROUNDOFF_CURVATURE
from .estimates import PhaseLag, _Estimate
from .run import _as_run, _Missing, _profile, _Run, _window_mask
from .statistics import body_stats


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
    num = _correlate_in_time(kappa, ref)[r0 - K : r0 + K + 1] / n_ref
    c1 = np.concatenate([np.zeros((1, kappa.shape[1])), np.cumsum(kappa, axis=0)])
    c2 = np.concatenate([np.zeros((1, kappa.shape[1])), np.cumsum(kappa**2, axis=0)])
    starts = r0 + np.arange(-K, K + 1)
    m1 = (c1[starts + n_ref] - c1[starts]) / n_ref
    m2 = (c2[starts + n_ref] - c2[starts]) / n_ref
    sd = np.sqrt(np.maximum(m2 - m1**2, 0.0))
    scale = sd0 * sd
    return np.where(scale > ROUNDOFF_CURVATURE**2, num / scale, np.nan)


def _correlate_in_time(kappa: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """Σ_n ref[n, s] κ[i + n, s] for every start i = 0 … n_w − n_ref: the fully overlapping part of the
    correlation along t, each s apart, by FFTs zero-padded to a fast length ≥ n_w + n_ref − 1.

    The same transforms, lengths and products as scipy.signal.fftconvolve(κ, ref[::-1], "valid",
    axes=0), so the same bits for n_ref ≥ 2 (tests/analysis/test_waves.py), without importing
    scipy.signal, which cost each kinematics job 0.6 CPU-s."""
    from scipy import fft

    n_w, n_ref = kappa.shape[0], ref.shape[0]
    size = fft.next_fast_len(n_w + n_ref - 1, True)
    product = fft.rfftn(kappa, [size], axes=[0]) * fft.rfftn(ref[::-1], [size], axes=[0])
    return fft.irfftn(product, [size], axes=[0])[n_ref - 1 : n_w]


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
