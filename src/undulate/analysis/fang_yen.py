"""Sigmoid fits of the C. elegans gait against viscosity (Fang-Yen et al. 2010; thesis §6.2, Eq. 6.1).

Each gait quantity y ∈ {λ/L0, f [Hz], A·L0} is fitted as a function of x = log10(µ / Pa s) by

    y = a / (1 + exp(−c (x − b))) + d,

which is Eq. 6.1 with amplitude a, offset d, slope factor α = −c and inflection point
µ_ip = 10^b Pa s (docs/CHOICES.md E38: the thesis writes a generic log and the opposite sign
of the exponent).  The amplitude fit is seeded with (3.95, 0.12, 2.13, 2.94) as in the thesis
code; λ and f start from scipy's default (all ones), which the quoted parameters depend on.
Standard errors are the square roots of the diagonal of curve_fit's covariance (scaled by the
residual variance, i.e. ``absolute_sigma=False``: the data carry no error bars).
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
import xarray as xr

from .experiments import load_fang_yen

__all__ = [
    "SigmoidFit",
    "QUANTITIES",
    "PARAMETERS",
    "DEFAULT_SEEDS",
    "WATER_VISCOSITY",
    "sigmoid",
    "fit_sigmoid",
    "fit_fang_yen",
    "mean_log10_inflection",
    "gait_at_viscosity",
    "fits_dataset",
]

#: fitted quantity → (column of the data set, units, long name)
QUANTITIES: dict[str, tuple[str, str]] = {
    "wavelength": ("L0", "curvature-wave wavelength lambda"),
    "frequency": ("Hz", "undulation frequency f"),
    "amplitude": ("1/L0", "curvature amplitude A"),
}
PARAMETERS = ("a", "b", "c", "d")
#: initial guesses (None = scipy's default of all ones), as in the thesis code (E38)
DEFAULT_SEEDS: dict[str, tuple[float, ...] | None] = {
    "wavelength": None,
    "frequency": None,
    "amplitude": (3.95, 0.12, 2.13, 2.94),
}
#: µ0, the viscosity of water [Pa s] (§6.2)
WATER_VISCOSITY = 1e-3
_MAX_EVALUATIONS = 20000


def sigmoid(x, a, b, c, d):
    """a / (1 + exp(−c (x − b))) + d (Eq. 6.1 with α = −c and µ_ip = 10^b)."""
    return a / (1.0 + np.exp(-c * (np.asarray(x, dtype=float) - b))) + d


@dataclass(frozen=True)
class SigmoidFit:
    """Least-squares parameters of Eq. 6.1 with their covariance."""

    quantity: str
    a: float
    b: float
    c: float
    d: float
    covariance: tuple[tuple[float, ...], ...]

    def __call__(self, log10_mu):
        return sigmoid(log10_mu, self.a, self.b, self.c, self.d)

    @property
    def params(self) -> tuple[float, float, float, float]:
        return (self.a, self.b, self.c, self.d)

    @property
    def stderr(self) -> tuple[float, ...]:
        """Standard errors of (a, b, c, d)."""
        return tuple(float(np.sqrt(v)) for v in np.diag(np.asarray(self.covariance)))

    @property
    def log10_mu_inflection(self) -> float:
        """log10(µ_ip / Pa s) = b."""
        return self.b


def fit_sigmoid(
    quantity: str, log10_mu: np.ndarray, values: np.ndarray, seed: Sequence[float] | None = None
) -> SigmoidFit:
    """Fit Eq. 6.1 to ``values`` against ``log10_mu``; ``seed`` None starts from scipy's default."""
    # imported here: every workflow job imports this module (the gait rules of the sweep language), few fit
    from scipy.optimize import curve_fit

    params, covariance = curve_fit(
        sigmoid, np.asarray(log10_mu, float), np.asarray(values, float), p0=seed, maxfev=_MAX_EVALUATIONS
    )
    return SigmoidFit(quantity, *map(float, params), covariance=tuple(map(tuple, np.asarray(covariance, float))))


@functools.lru_cache(maxsize=8)
def _fits(path: str | None, seeds: tuple[tuple[str, tuple[float, ...] | None], ...]) -> dict[str, SigmoidFit]:
    data = load_fang_yen(path)
    x = data["log10_mu"].values
    return {q: fit_sigmoid(q, x, data[q].values, seed) for q, seed in seeds}


def fit_fang_yen(
    path: str | os.PathLike | None = None, seeds: Mapping[str, Sequence[float] | None] | None = None
) -> dict[str, SigmoidFit]:
    """Sigmoid fits of wavelength, frequency and amplitude (keys of :data:`QUANTITIES`) against log10 µ.

    ``path`` is the Fang-Yen data file (default: the repository's data/ folder); ``seeds``
    overrides :data:`DEFAULT_SEEDS` per quantity.  Results are cached per (path, seeds).
    """
    merged = {**DEFAULT_SEEDS, **(seeds or {})}
    key = tuple((q, None if merged[q] is None else tuple(float(v) for v in merged[q])) for q in QUANTITIES)
    return dict(_fits(None if path is None else str(Path(path)), key))


def mean_log10_inflection(fits: Mapping[str, SigmoidFit]) -> float:
    """log10 µ̄_ip: the mean of the three inflection points (§6.2, Fig 6.1A dashed line)."""
    return float(np.mean([fits[q].log10_mu_inflection for q in QUANTITIES]))


def gait_at_viscosity(mu: float, path: str | os.PathLike | None = None) -> dict[str, float]:
    """f [Hz], λ0 [L0] and A0 [1/L0] of the fitted C. elegans gait at viscosity ``mu`` [Pa s]."""
    if not mu > 0:
        raise ValueError(f"viscosity must be > 0 Pa s, got {mu!r}")
    fits = fit_fang_yen(path)
    x = float(np.log10(mu))
    return {"f": float(fits["frequency"](x)), "lam0": float(fits["wavelength"](x)), "A0": float(fits["amplitude"](x))}


def fits_dataset(data: xr.Dataset, fits: Mapping[str, SigmoidFit], log10_mu_curve: np.ndarray) -> xr.Dataset:
    """The fits as a Dataset: parameters ± standard errors, inflection points, curves and the data.

    Dims: ``quantity`` (wavelength, frequency, amplitude), ``parameter`` (a, b, c, d),
    ``point`` (the measurements) and ``mu_curve`` (the fitted curves).
    """
    quantities = list(QUANTITIES)
    estimate = np.array([fits[q].params for q in quantities])
    stderr = np.array([fits[q].stderr for q in quantities])
    covariance = np.array([np.asarray(fits[q].covariance) for q in quantities])
    log10_ip = mean_log10_inflection(fits)
    x = np.asarray(log10_mu_curve, dtype=float)
    water = np.log10(WATER_VISCOSITY)
    ds = xr.Dataset(
        {
            "estimate": (
                ("quantity", "parameter"),
                estimate,
                {"units": "1", "long_name": "Eq. 6.1 parameter (units of the quantity for a and d)"},
            ),
            "stderr": (
                ("quantity", "parameter"),
                stderr,
                {"units": "1", "long_name": "standard error of the parameter"},
            ),
            "covariance": (
                ("quantity", "parameter", "parameter_2"),
                covariance,
                {"units": "1", "long_name": "parameter covariance of the least-squares fit"},
            ),
            "log10_mu_ip": ("quantity", estimate[:, 1], {"units": "1", "long_name": "log10(mu_ip / Pa s) of each fit"}),
            "log10_mu_ip_stderr": (
                "quantity",
                stderr[:, 1],
                {"units": "1", "long_name": "standard error of log10 mu_ip"},
            ),
            "log10_mu_ip_mean": (
                (),
                log10_ip,
                {"units": "1", "long_name": "mean inflection point log10(mu_ip_bar / Pa s)"},
            ),
            "log10_mu_ip_mean_stderr": (
                (),
                float(np.sqrt(np.sum(stderr[:, 1] ** 2))) / len(quantities),
                {"units": "1", "long_name": "standard error of log10 mu_ip_bar (independent fits)"},
            ),
            "mu_ip_mean": ((), 10.0**log10_ip, {"units": "Pa s", "long_name": "mean inflection point mu_ip_bar"}),
            "f_at_mu_ip_mean": (
                (),
                float(fits["frequency"](log10_ip)),
                {"units": "Hz", "long_name": "fitted frequency at mu_ip_bar"},
            ),
        },
        coords={
            "quantity": quantities,
            "parameter": list(PARAMETERS),
            "parameter_2": list(PARAMETERS),
            "mu_curve": ("mu_curve", 10.0**x, {"units": "Pa s", "long_name": "fluid viscosity mu"}),
        },
    )
    for q, (units, long_name) in QUANTITIES.items():
        ds[f"{q}_fit"] = xr.Variable("mu_curve", fits[q](x), {"units": units, "long_name": f"fitted {long_name}"})
        ds[f"{q}_data"] = xr.Variable("point", data[q].values, {"units": units, "long_name": f"measured {long_name}"})
        ds[f"{q}_water"] = xr.Variable(
            (), float(fits[q](water)), {"units": units, "long_name": f"fitted {long_name} in water (mu0 = 1e-3 Pa s)"}
        )
    ds["attack_max_data"] = xr.Variable("point", data["attack_max"].values, dict(data["attack_max"].attrs))
    ds = ds.assign_coords(mu=("point", data["mu"].values, dict(data["mu"].attrs)))
    ds["shape_factor_water"] = xr.Variable(
        (),
        float(ds["amplitude_water"] * ds["wavelength_water"] / (2 * np.pi)),
        {"units": "1", "long_name": "shape factor c = A lambda / 2 pi in water"},
    )
    ds.attrs.update({f"data_{k}": v for k, v in data.attrs.items()})
    return ds


def fits_from_dataset(ds: xr.Dataset) -> dict[str, SigmoidFit]:
    """The SigmoidFit objects stored in a :func:`fits_dataset` product (its inverse for the fits)."""
    out = {}
    for q in QUANTITIES:
        est = ds["estimate"].sel(quantity=q).values
        cov = ds["covariance"].sel(quantity=q).values
        out[q] = SigmoidFit(q, *map(float, est), covariance=tuple(map(tuple, cov)))
    return out
