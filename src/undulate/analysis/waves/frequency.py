"""Undulation frequency f: periodogram peak of κ(s, ·) over t ≥ 1, refined by a sinusoid fit (D9, E17)."""

from __future__ import annotations

import math

import numpy as np

from .conventions import (
    BODY_WINDOW,
    FREQUENCY_PADDING,
    FREQUENCY_REFINE_STEPS,
    FREQUENCY_START,
    MIN_FREQUENCY_SPAN,
    ROUNDOFF_CURVATURE,
)
from .estimates import BodyEstimate, _Estimate
from .run import _as_run, _Missing, _nan_estimate, _profile, _Run, _window_mask
from .statistics import body_stats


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
