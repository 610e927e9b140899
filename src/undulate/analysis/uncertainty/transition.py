"""Step 4: Kc by least squares on a bootstrap of the pooled speeds (App. A.4.2) and the U/Umax range
of each sampled amplitude fit inside the Fig 6.4 band.
"""

from __future__ import annotations

import math
import warnings
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ..drag_fit import kc_interpolant
from ..inference import crossing
from .bootstrap import sigmoid_rows

__all__ = ["kc_bootstrap", "amplitude_levels"]


def kc_bootstrap(drag: xr.Dataset, fu: Mapping[str, Any], n: int, rng) -> dict[str, np.ndarray]:
    """Step 4a: Kc by least squares (App. A.4.2) on a parametric bootstrap of the pooled speeds.

    Noise redrawn as for the fits (ν = n − 1); the model speed U = U* f L0 (Eq. 3.77) is scaled by
    each frequency sample's f/f̂ (first order in the gait: U* is not resimulated).  ``Kc_noise``: the
    same bootstrap with the nominal model (speeds only).
    """
    kc_grid = drag["Kc"].values.astype(float)
    model = drag["model_at_data"].transpose("Kc", "point").values.astype(float)
    speed = drag["data_speed"].values.astype(float)
    use = np.all(np.isfinite(model), axis=0) & np.isfinite(speed)
    predict = kc_interpolant(np.sort(kc_grid), model[np.argsort(kc_grid)][:, use])
    fine = drag["Kc_fine"].values.astype(float)
    pred = np.asarray(predict(fine))  # (fine, used points)
    centre = np.asarray(predict(float(drag["Kc_best"])))
    n_kc = int(use.sum())
    nu_kc = n_kc - 1
    s_kc = math.sqrt(float(np.sum((centre - speed[use]) ** 2)) / nu_kc)
    sigma = s_kc * np.sqrt(nu_kc / rng.chisquare(nu_kc, n))
    fake = centre[None, :] + sigma[:, None] * rng.standard_normal((n, n_kc))
    log_mu_data = np.log10(drag["data_mu"].values[use])
    fi = fu["quantities"].index("frequency")
    ratio = sigmoid_rows(log_mu_data, fu["samples"][:, fi]) / fu["fits"]["frequency"](log_mu_data)[None, :]
    kc_samples = np.full(n, np.nan)
    kc_noise = np.full(n, np.nan)
    for k in range(n):
        if np.all(np.isfinite(ratio[k])):
            kc_samples[k] = fine[int(np.argmin(np.sum((pred * ratio[k] - fake[k]) ** 2, axis=1)))]
        kc_noise[k] = fine[int(np.argmin(np.sum((pred - fake[k]) ** 2, axis=1)))]
    return {"samples": kc_samples, "noise": kc_noise}


def amplitude_levels(gait: xr.Dataset, fu: Mapping[str, Any], n: int) -> dict[str, np.ndarray]:
    """Step 4b: the U/Umax range of each sample's amplitude fit (Eq. 6.1) inside the Fig 6.4 band.

    At each S9 viscosity the sampled A is located among the amplitudes that reach a given U/Umax level
    (``gait_transition``'s ``opt_A``); the lowest and highest level over µ bound the range.
    """
    levels = gait["level"].values.astype(float)
    opt_A = gait["opt_A"].transpose("mu", "level").values.astype(float)
    log_mu_gait = np.log10(gait["mu"].values)
    ai = fu["quantities"].index("amplitude")
    A_samples = sigmoid_rows(log_mu_gait, fu["samples"][:, ai])
    lev = np.full((n, len(log_mu_gait)), np.nan)
    for k in range(n):
        if np.all(np.isfinite(A_samples[k])):
            lev[k] = [crossing(levels, opt_A[i], A_samples[k, i]) for i in range(len(log_mu_gait))]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        level_low, level_high = np.nanmin(lev, axis=1), np.nanmax(lev, axis=1)
    return {"low": level_low, "high": level_high, "inside_fraction": np.mean(np.isfinite(lev), axis=1)}
