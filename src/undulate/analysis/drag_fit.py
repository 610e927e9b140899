"""Least-squares fit of the drag-coefficient ratio Kc to measured C. elegans speeds (App. A.4.2, Fig A.3).

The model speed is simulated on a (Kc, µ) grid with the gait of the Fang-Yen fits at each µ
(sweep S10) and converted to physical units, U = U*·f·L0 (Eq. 3.77, in mm/s).  For a trial Kc
the model curve is interpolated to the viscosities of the measurements (Sznitman et al. 2010 and
Gagnon et al., pooled) — linearly in log10 µ, and along Kc by a cubic spline (linearly with fewer
than four Kc values) — and the sum of squared residuals

    S(Kc) = Σ_i (U_model(Kc, µ_i) − U_i)²

is minimised over the simulated Kc range.  The confidence range is the set of Kc whose S lies
below S_min (1 + F_{1, n−1}(level) / (n − 1)) (the usual profile F-test for one parameter with the
residual variance estimated from the fit itself; n data points).  A best Kc on the boundary of
the simulated range is flagged, as is a confidence range that reaches a boundary.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize_scalar
from scipy.stats import f as f_distribution

__all__ = ["DragFit", "physical_speed_mm_s", "model_at_viscosities", "speed_at_kc", "residual_sum", "fit_drag_ratio"]

M_TO_MM = 1e3
#: how far (decades of µ) outside the simulated range a measurement may lie and still be used
EDGE_DECADES = 0.05
_FINE_POINTS = 701
_MIN_SPLINE_POINTS = 4


def physical_speed_mm_s(U_star, f_hz, L0_m):
    """U = U*·f·L0 (Eq. 3.77) in mm/s, from the dimensionless speed (L0 per period); keeps DataArrays."""
    return U_star * f_hz * (float(L0_m) * M_TO_MM)


def model_at_viscosities(
    speed: xr.DataArray, mu_data: np.ndarray, mu_dim: str = "mu", edge_decades: float = EDGE_DECADES
) -> xr.DataArray:
    """The model speed of every grid row interpolated linearly in log10 µ to ``mu_data`` (dim ``point``).

    A measurement up to ``edge_decades`` outside the simulated µ range takes the edge value
    (Sznitman's first point lies at 0.97 mPa s, just below water's 1 mPa s, where U is flat in µ);
    farther out it is NaN (never extrapolated).
    """
    log_mu = np.log10(speed[mu_dim].values)
    order = np.argsort(log_mu)
    target = np.log10(np.asarray(mu_data, dtype=float))
    lo, hi = log_mu.min() - edge_decades, log_mu.max() + edge_decades
    reachable = (target >= lo) & (target <= hi)

    def _row(values):
        values = np.asarray(values, dtype=float)[order]
        finite = np.isfinite(values)
        if finite.sum() < 2:
            return np.full(target.shape, np.nan)
        out = np.interp(target, log_mu[order][finite], values[finite])
        return np.where(reachable, out, np.nan)

    return xr.apply_ufunc(
        _row,
        speed,
        input_core_dims=[[mu_dim]],
        output_core_dims=[["point"]],
        vectorize=True,
        dask_gufunc_kwargs={"output_sizes": {"point": len(target)}},
    )


def kc_interpolant(kc: np.ndarray, model: np.ndarray):
    """Callable Kc → model speeds at the data points (cubic spline along Kc, or linear)."""
    if len(kc) >= _MIN_SPLINE_POINTS:
        spline = CubicSpline(kc, model, axis=0)
        return lambda k: spline(k)
    return lambda k: np.array([np.interp(k, kc, model[:, j]) for j in range(model.shape[1])]).T


def speed_at_kc(kc: np.ndarray, values: np.ndarray, kc_value: float) -> np.ndarray:
    """Rows ``values[kc, …]`` interpolated along Kc to ``kc_value`` (the interpolation of the fit)."""
    kc = np.asarray(kc, dtype=float)
    order = np.argsort(kc)
    values = np.asarray(values, dtype=float)[order]
    flat = values.reshape(len(kc), -1)
    return np.asarray(kc_interpolant(kc[order], flat)(float(kc_value))).reshape(values.shape[1:])


def residual_sum(model: np.ndarray, data: np.ndarray) -> np.ndarray:
    """Σ (model − data)² over the last axis."""
    return np.sum((np.asarray(model) - np.asarray(data)) ** 2, axis=-1)


@dataclass(frozen=True)
class DragFit:
    kc_best: float
    kc_low: float
    kc_high: float
    ssr_min: float
    rms: float
    n_data: int
    level: float
    kc_fine: np.ndarray
    ssr_fine: np.ndarray
    residuals: np.ndarray  # model − data at kc_best, per data point
    at_boundary: bool
    range_clipped: bool


def fit_drag_ratio(kc: np.ndarray, model: np.ndarray, data: np.ndarray, level: float = 0.95) -> DragFit:
    """Best Kc and its confidence range from model speeds ``model[kc, point]`` and measured ``data[point]``.

    Data points where any model value is NaN (viscosity outside the simulated range, a failed
    run) are left out; ``n_data`` counts those used.
    """
    kc = np.asarray(kc, dtype=float)
    model = np.asarray(model, dtype=float)
    data = np.asarray(data, dtype=float)
    order = np.argsort(kc)
    kc, model = kc[order], model[order]
    usable = np.all(np.isfinite(model), axis=0) & np.isfinite(data)
    n = int(usable.sum())
    if n < 2 or len(kc) < 2:
        raise ValueError(f"need >= 2 usable data points and >= 2 Kc values, got {n} and {len(kc)}")
    predict = kc_interpolant(kc, model[:, usable])
    fine = np.linspace(kc[0], kc[-1], _FINE_POINTS)
    ssr = residual_sum(predict(fine), data[usable])
    i = int(np.argmin(ssr))
    lo, hi = fine[max(i - 1, 0)], fine[min(i + 1, len(fine) - 1)]
    best = minimize_scalar(
        lambda k: float(residual_sum(predict(k), data[usable])),
        bounds=(lo, hi),
        method="bounded",
        options={"xatol": 1e-6},
    )
    kc_best, ssr_min = float(best.x), float(best.fun)
    if ssr[i] < ssr_min:  # the refinement never does worse than the grid
        kc_best, ssr_min = float(fine[i]), float(ssr[i])
    threshold = ssr_min * (1.0 + f_distribution.ppf(level, 1, n - 1) / (n - 1))
    inside = fine[ssr <= threshold]
    residuals = np.full(data.shape, np.nan)
    residuals[usable] = predict(kc_best) - data[usable]
    span = kc[-1] - kc[0]
    return DragFit(
        kc_best=kc_best,
        kc_low=float(inside.min()),
        kc_high=float(inside.max()),
        ssr_min=ssr_min,
        rms=float(np.sqrt(ssr_min / n)),
        n_data=n,
        level=float(level),
        kc_fine=fine,
        ssr_fine=ssr,
        residuals=residuals,
        at_boundary=bool(min(kc_best - kc[0], kc[-1] - kc_best) < 1e-3 * span),
        range_clipped=bool(inside.min() <= kc[0] or inside.max() >= kc[-1]),
    )
