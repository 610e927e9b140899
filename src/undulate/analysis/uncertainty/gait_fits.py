"""Step 1 of the uncertainty: the bootstrap of the Eq. 6.1 gait fits, their intervals, the mean
inflection point log10 µ̄_ip (§6.2) and the fits at µ0 (f_c, λ_c, A_c).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ..fang_yen import QUANTITIES, WATER_VISCOSITY, fits_from_dataset
from .bootstrap import N_PARAMETERS, bootstrap_fit, sigmoid_gradient, sigmoid_rows
from .intervals import percentile_interval, wald_interval, welch_dof

__all__ = ["fits_at_water", "bootstrap_fits"]


def _fit_uncertainty(fit_ds: xr.Dataset, n: int, level: float, rng) -> dict[str, Any]:
    """Step 1a: the parametric bootstrap of each Eq. 6.1 fit, noise level redrawn (:func:`bootstrap_fit`)."""
    fits = fits_from_dataset(fit_ds)
    x = np.log10(fit_ds["mu"].values)
    quantities = list(QUANTITIES)
    estimate = np.array([fits[q].params for q in quantities])
    samples = np.full((n, len(quantities), N_PARAMETERS), np.nan)
    converged = np.zeros((len(quantities), n), bool)
    cov = np.array([np.asarray(fits[q].covariance) for q in quantities])
    residual_sd = np.zeros(len(quantities))
    for i, q in enumerate(quantities):
        boot = bootstrap_fit(x, fit_ds[f"{q}_data"].values, estimate[i], n, rng)
        # every finite refit is kept: the unconverged ones are still walking out along a flat valley
        # (the transition leaving the data), and dropping them would cut the tail they belong to
        samples[:, i] = np.where(np.all(np.isfinite(boot["samples"]), axis=1)[:, None], boot["samples"], np.nan)
        converged[i] = boot["converged"]
        residual_sd[i] = boot["s"]
    return {
        "x": x,
        "quantities": quantities,
        "estimate": estimate,
        "cov": cov,
        "samples": samples,
        "converged": converged,
        "residual_sd": residual_sd,
        "fits": fits,
    }


def _fit_intervals(fit_ds: xr.Dataset, fu: Mapping[str, Any], level: float) -> dict[str, Any]:
    """Step 1b: per-parameter intervals of the Eq. 6.1 fits and the pointwise band of each fitted curve.

    Wald-t (covariance × t on ν = n − 4 dof) beside the bootstrap percentile interval; the band is
    the pointwise percentile of Eq. 6.1 evaluated on the drawing grid ``mu_curve`` for every sample.
    """
    nu = fit_ds.sizes["point"] - N_PARAMETERS
    stderr = np.sqrt(np.einsum("qii->qi", fu["cov"]))
    wald_lo, wald_hi = wald_interval(fu["estimate"], stderr, nu, level)
    boot_lo, boot_hi = percentile_interval(fu["samples"], level, axis=0)
    log_mu_curve = np.log10(fit_ds["mu_curve"].values)
    curves = sigmoid_rows(log_mu_curve, fu["samples"])  # (sample, quantity, mu_curve)
    band_lo, band_hi = percentile_interval(curves, level, axis=0)
    return {
        "nu": nu,
        "stderr": stderr,
        "wald_lo": wald_lo,
        "wald_hi": wald_hi,
        "boot_lo": boot_lo,
        "boot_hi": boot_hi,
        "log_mu_curve": log_mu_curve,
        "band_lo": band_lo,
        "band_hi": band_hi,
    }


def _mean_inflection(fu: Mapping[str, Any], stderr: np.ndarray, nu: int, level: float) -> dict[str, Any]:
    """Step 1c: log10 µ̄_ip, the mean of the three inflection points b of Eq. 6.1 (§6.2), per sample.

    Its covariance interval uses the Welch–Satterthwaite dof of the sum of the three variances.
    """
    estimate, samples, n_q = fu["estimate"], fu["samples"], len(fu["quantities"])
    ip_var = stderr[:, 1] ** 2 / n_q**2
    ip_hat = float(np.mean(estimate[:, 1]))
    ip_dof = welch_dof(ip_var, [nu] * n_q)
    return {
        "samples": np.mean(samples[:, :, 1], axis=1),
        "hat": ip_hat,
        "dof": ip_dof,
        "wald": wald_interval(ip_hat, math.sqrt(ip_var.sum()), ip_dof, level),
    }


def fits_at_water(fu: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Step 1d: f_c, λ_c, A_c, the Eq. 6.1 fits at µ0 (water), per sample, with delta-method standard errors."""
    quantities, estimate, samples, cov, fits = fu["quantities"], fu["estimate"], fu["samples"], fu["cov"], fu["fits"]
    x0 = math.log10(WATER_VISCOSITY)
    return {
        "hat": {q: float(fits[q](x0)) for q in quantities},
        "samples": {q: sigmoid_rows(x0, samples[:, i])[:, 0] for i, q in enumerate(quantities)},
        "stderr": {
            q: float(math.sqrt(sigmoid_gradient(x0, estimate[i]) @ cov[i] @ sigmoid_gradient(x0, estimate[i])))
            for i, q in enumerate(quantities)
        },
    }


def bootstrap_fits(fit_ds: xr.Dataset, n: int, level: float, rng) -> tuple[dict, dict, dict]:
    """Steps 1a–1c: the bootstrap of the fits, their intervals and log10 µ̄_ip (the first draws of ``rng``)."""
    fu = _fit_uncertainty(fit_ds, n, level, rng)
    fi = _fit_intervals(fit_ds, fu, level)
    return fu, fi, _mean_inflection(fu, fi["stderr"], fi["nu"], level)
