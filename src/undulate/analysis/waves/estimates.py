"""What the estimators return: labelled body estimates (public) and the plain-number estimate
every estimator computes first (package-internal)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import xarray as xr
from scipy.interpolate import BSpline

from .conventions import S_CUT_CODE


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
