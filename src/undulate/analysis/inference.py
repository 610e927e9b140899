"""Inference of the C. elegans material parameters E and ξ from the gait transition (thesis §6.2, Fig 6.3).

For each body (E, ξ) the internal share of the dissipation D_I/D (D5,
:func:`undulate.analysis.costs.dissipation_share`) falls from 1 in water to
0 in viscous fluids as µ grows, along the fitted gait.  Its crossing of ½ is the model's
transition point µ_ip (D22).  Matching µ_ip to the experimental µ̄_ip (the mean inflection of
the Fang-Yen fits, Eq. 6.1) selects the bodies whose energy budget switches from internal to
fluid dominance where the worm's gait changes.

* :func:`crossing` finds where a sampled curve crosses a level, by linear interpolation between
  the two grid points that bracket the first crossing (docs/CHOICES.md E40; the thesis does not
  say how it interpolates), or from a logistic fit to the whole curve (``method="logistic"``).
* :func:`transition_points` applies it along µ for every (E, ξ); the log error
  log10 µ_ip − log10 µ̄_ip follows.
* :func:`zero_error_line` locates, for every E of the grid, the ξ where the log error vanishes
  and fits a straight line log10 ξ = m log10 E + k to these points (ordinary least squares with
  standard errors), and the constant-η line log10 ξ = log10 η − log10 E (slope fixed at −1,
  log10 η the mean of log10 E + log10 ξ along the points, with its standard error).  A slope
  m ≈ −1 is the thesis's finding that the zero-error manifold is a line of constant η = ξ E.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr
from scipy.optimize import curve_fit

__all__ = [
    "CROSSING_METHODS",
    "crossing",
    "transition_points",
    "solve_slice",
    "ZeroErrorLine",
    "zero_error_line",
    "monotone_fraction",
]

CROSSING_METHODS = ("linear", "logistic")
_MIN_LOGISTIC_POINTS = 4


def _logistic(x, x0, width):
    return 1.0 / (1.0 + np.exp((x - x0) / width))


def crossing(x: np.ndarray, y: np.ndarray, level: float = 0.5, method: str = "linear") -> float:
    """The x where the curve y(x) first crosses ``level`` (NaN if it never does).

    ``linear``: between the first bracketing pair of finite samples (in increasing x).
    ``logistic``: the midpoint of y = 1/(1 + exp((x − x0)/w)) fitted to the finite samples
    (meaningful only for a share falling from 1 to 0 and ``level`` = ½; NaN if the curve never
    crosses the level, so a fit does not extrapolate a transition the data do not show).
    """
    if method not in CROSSING_METHODS:
        raise ValueError(f"method must be one of {CROSSING_METHODS}, got {method!r}")
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    order = np.argsort(x)
    x, y = x[order], y[order]
    finite = np.isfinite(y) & np.isfinite(x)
    x, y = x[finite], y[finite]
    if len(x) < 2:
        return np.nan
    above = y - level
    brackets = np.flatnonzero((above[:-1] * above[1:] <= 0) & (above[:-1] != above[1:]))
    if not len(brackets):
        return np.nan
    if method == "logistic":
        if len(x) < _MIN_LOGISTIC_POINTS or level != 0.5:
            raise ValueError("the logistic crossing needs >= 4 points and level 0.5")
        j = brackets[0]
        guess = (x[j] + x[j + 1]) / 2
        (x0, _), _ = curve_fit(_logistic, x, y, p0=(guess, 0.3), maxfev=10000)
        return float(x0)
    j = brackets[0]
    return float(x[j] + (level - y[j]) * (x[j + 1] - x[j]) / (y[j + 1] - y[j]))


def transition_points(share: xr.DataArray, dim: str = "mu", level: float = 0.5, method: str = "linear") -> xr.DataArray:
    """log10 µ_ip (µ in the units of coordinate ``dim``) where ``share`` crosses ``level`` along ``dim``."""
    log_mu = np.log10(share[dim].values)
    out = xr.apply_ufunc(lambda y: crossing(log_mu, y, level, method), share, input_core_dims=[[dim]], vectorize=True)
    return out.rename(f"log10_{dim}_ip").assign_attrs(
        units="1", long_name=f"log10 of the transition viscosity mu_ip (D_I/D = {level:g})", method=method
    )


def solve_slice(log10_axis: np.ndarray, log10_mu_ip: np.ndarray, target: float) -> float:
    """The log10 axis value (e.g. log10 E along a fixed-ξ slice) at which log10 µ_ip equals ``target``."""
    return crossing(log10_axis, log10_mu_ip, level=target)


def monotone_fraction(values: xr.DataArray, dim: str) -> float:
    """Fraction of finite neighbouring pairs along ``dim`` that increase (1 = monotone increasing)."""
    steps = values.diff(dim).values
    steps = steps[np.isfinite(steps)]
    return float(np.mean(steps > 0)) if steps.size else np.nan


@dataclass(frozen=True)
class ZeroErrorLine:
    """The zero-error manifold of the log-error map (Fig 6.3E)."""

    log10_E: np.ndarray  # the grid E values with a zero crossing along ξ
    log10_xi: np.ndarray  # the crossing ξ of each
    slope: float
    slope_stderr: float
    intercept: float  # log10 ξ at log10 E = 0 of the free line
    intercept_stderr: float
    log10_eta: float  # constant-η line (slope −1): log10 η = mean(log10 E + log10 ξ)
    log10_eta_stderr: float
    log10_eta_spread: float  # standard deviation of log10 E + log10 ξ along the points


def zero_error_line(log_error: xr.DataArray, E_dim: str = "E", xi_dim: str = "xi") -> ZeroErrorLine:
    """Fit the zero set of ``log_error`` (over E and ξ, values in Pa and s) by a line in log–log axes."""
    err = log_error.transpose(E_dim, xi_dim)
    log_E = np.log10(err[E_dim].values)
    log_xi = np.log10(err[xi_dim].values)
    points = [(le, crossing(log_xi, row, level=0.0)) for le, row in zip(log_E, err.values)]
    points = np.array([p for p in points if np.isfinite(p[1])], dtype=float).reshape(-1, 2)
    n = len(points)
    nan = float("nan")
    if n == 0:
        return ZeroErrorLine(np.zeros(0), np.zeros(0), nan, nan, nan, nan, nan, nan, nan)
    x, y = points[:, 0], points[:, 1]
    eta = x + y
    log10_eta = float(np.mean(eta))
    eta_spread = float(np.std(eta, ddof=1)) if n > 1 else nan
    eta_stderr = eta_spread / np.sqrt(n) if n > 1 else nan
    if n < 3:  # a line through two points has no residual to estimate its uncertainty from
        slope = float((y[-1] - y[0]) / (x[-1] - x[0])) if n == 2 else nan
        intercept = float(y[0] - slope * x[0]) if n == 2 else nan
        return ZeroErrorLine(x, y, slope, nan, intercept, nan, log10_eta, eta_stderr, eta_spread)
    design = np.column_stack([x, np.ones(n)])
    coef, residual, _, _ = np.linalg.lstsq(design, y, rcond=None)
    sigma2 = float(residual[0]) / (n - 2) if residual.size else float(np.sum((design @ coef - y) ** 2)) / (n - 2)
    cov = sigma2 * np.linalg.inv(design.T @ design)
    return ZeroErrorLine(
        x,
        y,
        float(coef[0]),
        float(np.sqrt(cov[0, 0])),
        float(coef[1]),
        float(np.sqrt(cov[1, 1])),
        log10_eta,
        eta_stderr,
        eta_spread,
    )
