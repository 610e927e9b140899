"""Fig 6.4: fastest and optimal waveforms against µ beside the measured gait (analysis ``gait_transition``)."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ...defaults import with_defaults
from ...fang_yen import fits_from_dataset
from ...inference import crossing
from ...labels import var_attrs
from ...optima import (
    SPEED_LEVELS,
    mask_failed,
    shape_optima,
)
from .shared import grid_sizes, n_failed

__all__ = ["GAIT_DEFAULTS", "gait_transition"]


GAIT_DEFAULTS = {"levels": list(SPEED_LEVELS), "waveform": "preferred", "data_levels": [0.3, 0.65]}


#: kinematics carried to the optima (angles in rad, emergent waveform)
_CARRY = ("psi_max", "psi_mean", "lam_mean", "A_mean")


def _level_of(values_over_levels: np.ndarray, levels: np.ndarray, target: float) -> float:
    """The speed level at which a quantity of the optimal waveforms equals ``target`` (NaN outside the band)."""
    return crossing(levels, values_over_levels, level=target)


def _add_optimal_waveforms(out: xr.Dataset, optima: xr.Dataset, waveform: str) -> None:
    """The fastest and optimal waveforms (wavelength, amplitude, angles of attack) against µ, and their COT."""
    lam_key, amp_key = ("lam0", "A0") if waveform == "preferred" else ("lam_mean", "A_mean")
    deg = np.degrees
    for prefix, dims in (("fastest", ("mu",)), ("opt", ("mu", "level"))):
        out[f"{prefix}_lam"] = (
            optima[f"{prefix}_{lam_key}"]
            .transpose(*dims)
            .assign_attrs(var_attrs(f"{prefix} waveform: wavelength ({waveform})", "L0"))
        )
        out[f"{prefix}_A"] = (
            optima[f"{prefix}_{amp_key}"]
            .transpose(*dims)
            .assign_attrs(var_attrs(f"{prefix} waveform: curvature amplitude ({waveform})", "1/L0"))
        )
        out[f"{prefix}_psi_max"] = deg(optima[f"{prefix}_psi_max"].transpose(*dims)).assign_attrs(
            var_attrs(f"{prefix} waveform: peak angle of attack psi_max", "deg")
        )
        out[f"{prefix}_psi_mean"] = deg(optima[f"{prefix}_psi_mean"].transpose(*dims)).assign_attrs(
            var_attrs(f"{prefix} waveform: mean angle of attack psi_bar", "deg")
        )
    out["fastest_U"] = optima["fastest_U"].assign_attrs(var_attrs("U* of the fastest waveform", "L0/period"))
    out["fastest_on_grid_edge"] = optima["fastest_on_grid_edge"]
    out["fastest_grid_edge"] = optima["fastest_grid_edge"]
    out["opt_COT_rel"] = (
        optima["opt_COT_rel"].transpose("mu", "level").assign_attrs(var_attrs("COT_opt / COT_max (no BMR)"))
    )


def _add_fang_yen(out: xr.Dataset, fit: xr.Dataset, log_mu: np.ndarray) -> None:
    """The Eq. 6.1 fits on the S9 viscosities and the measured ψ_max (Fang-Yen)."""
    fitted = fits_from_dataset(fit)
    out["lam_fit"] = ("mu", fitted["wavelength"](log_mu), var_attrs("Fang-Yen fit of the wavelength", "L0"))
    out["A_fit"] = ("mu", fitted["amplitude"](log_mu), var_attrs("Fang-Yen fit of the curvature amplitude", "1/L0"))
    out["f_fit"] = ("mu", fitted["frequency"](log_mu), var_attrs("Fang-Yen fit of the frequency", "Hz"))
    out["psi_max_data"] = ("point", fit["attack_max_data"].values, var_attrs("measured psi_max (Fang-Yen)", "deg"))
    out["mu_data"] = ("point", fit["mu"].values, var_attrs("viscosity of the measurement", "Pa s"))


def _add_levels_of_data(out: xr.Dataset, fit: xr.Dataset, sweep: xr.Dataset, levels: np.ndarray) -> np.ndarray:
    """At which speed level the worm's measured waveform sits on the optimal band: the amplitude fit at each S9
    µ and each measured ψ_max inside the S9 µ range.  Returns which data points are inside that range."""
    log_mu = np.log10(sweep["mu"].values)
    opt_A = out["opt_A"].values
    out["level_of_A_fit"] = (
        "mu",
        [_level_of(opt_A[i], levels, out["A_fit"].values[i]) for i in range(len(log_mu))],
        var_attrs("U/Umax at which A_opt equals the experimental amplitude fit"),
    )
    psi_opt = out["opt_psi_max"].values
    inside = (fit["mu"].values >= sweep["mu"].values.min()) & (fit["mu"].values <= sweep["mu"].values.max())
    levels_psi = np.full(fit.sizes["point"], np.nan)
    for k in np.flatnonzero(inside):
        at_mu = [np.interp(np.log10(fit["mu"].values[k]), log_mu, psi_opt[:, j]) for j in range(len(levels))]
        levels_psi[k] = _level_of(np.array(at_mu), levels, float(fit["attack_max_data"].values[k]))
    out["level_of_psi_data"] = (
        "point",
        levels_psi,
        var_attrs("U/Umax at which psi_max,opt equals the measured psi_max"),
    )
    return inside


def _gait_scalars(out: xr.Dataset, levels: np.ndarray, data_levels) -> dict[str, tuple[float, str]]:
    """The numbers of the Fig 6.4 statements: band widths, the fits against the bands, angles and levels."""
    opt_A, lam_opt, levels_psi = out["opt_A"].values, out["opt_lam"].values, out["level_of_psi_data"].values
    band_lo, band_hi = np.nanmin(lam_opt, axis=1), np.nanmax(lam_opt, axis=1)
    A_lo, A_hi = np.nanmin(opt_A, axis=1), np.nanmax(opt_A, axis=1)
    in_data_levels = (levels >= data_levels[0] - 1e-9) & (levels <= data_levels[1] + 1e-9)
    gaps = np.diff(out["opt_COT_rel"].values, axis=1)
    return {
        "lam_band_rel_width": (
            np.nanmean((band_hi - band_lo) / ((band_hi + band_lo) / 2)),
            "mean relative width of the lambda_opt band",
        ),
        "A_band_rel_width": (np.nanmean((A_hi - A_lo) / ((A_hi + A_lo) / 2)), "mean relative width of the A_opt band"),
        "lam_fit_rms_to_band": (
            float(np.sqrt(np.nanmean((np.clip(out["lam_fit"].values, band_lo, band_hi) - out["lam_fit"].values) ** 2))),
            "RMS distance of the lambda fit from the lambda_opt band (L0)",
        ),
        "lam_max_minus_fit_mu0": (
            float(out["fastest_lam"].values[0] - out["lam_fit"].values[0]),
            "lambda_max - lambda_fit at the lowest viscosity (L0)",
        ),
        "lam_max_ratio": (
            float(out["fastest_lam"].values[-1] / out["fastest_lam"].values[0]),
            "lambda_max at the highest / lowest viscosity",
        ),
        "fastest_psi_max_min": (float(np.nanmin(out["fastest_psi_max"].values)), "minimum over mu of psi_max,fastest"),
        "fastest_psi_mean_mean": (float(np.nanmean(out["fastest_psi_mean"].values)), "mean over mu of psi_bar,fastest"),
        "opt_psi_mean_low": (
            float(np.nanmin(out["opt_psi_mean"].values[:, in_data_levels])),
            "minimum psi_bar,opt over mu for the data speed levels",
        ),
        "opt_psi_mean_high": (
            float(np.nanmax(out["opt_psi_mean"].values[:, in_data_levels])),
            "maximum psi_bar,opt over mu for the data speed levels",
        ),
        "level_A_low": (
            float(np.nanmin(out["level_of_A_fit"].values)) if np.isfinite(out["level_of_A_fit"]).any() else math.nan,
            "lowest U/Umax of the experimental amplitude",
        ),
        "level_A_high": (
            float(np.nanmax(out["level_of_A_fit"].values)) if np.isfinite(out["level_of_A_fit"]).any() else math.nan,
            "highest U/Umax of the experimental amplitude",
        ),
        "level_psi_low": (
            float(np.nanmin(levels_psi)) if np.isfinite(levels_psi).any() else math.nan,
            "lowest U/Umax of the measured psi_max",
        ),
        "level_psi_high": (
            float(np.nanmax(levels_psi)) if np.isfinite(levels_psi).any() else math.nan,
            "highest U/Umax of the measured psi_max",
        ),
        "cot_gap_ratio": (
            float(np.nanmean(gaps[:, 0] / gaps[:, -1])) if gaps.shape[1] else math.nan,
            "COT_rel gap between the two slowest levels / between the two fastest",
        ),
    }


def gait_transition(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Fig 6.4: fastest (D16) and optimal (D17) waveforms against µ (inputs ``S9``, ``S9_kin``, ``fits``).

    Options: ``levels`` (U/Umax of the optimal waveforms, 0.3 … 0.9), ``waveform`` ("preferred":
    λ0, A0 of the grid, default; "emergent": the measured λ̄, Ā at those preferred waveforms),
    ``data_levels`` (the thesis's speed range [0.3, 0.65] of the ψ̄ statement).
    """
    opt = with_defaults(GAIT_DEFAULTS, options, "gait_transition")
    if opt["waveform"] not in ("preferred", "emergent"):
        raise ValueError(f"waveform must be 'preferred' or 'emergent', got {opt['waveform']!r}")
    sweep, kin, fit = inputs["S9"], inputs["S9_kin"], inputs["fits"]
    fields = xr.Dataset({"U": sweep["U"], "W": sweep["W"], **{k: kin[k] for k in _CARRY}, "status": sweep["status"]})
    fields = mask_failed(fields).drop_vars("status").transpose("mu", "lam0", "c0")
    levels = np.asarray(opt["levels"], float)
    optima = shape_optima(fields, "lam0", "c0", carry=_CARRY, levels=levels, bmr=0.0)
    out = xr.Dataset(
        coords={
            "mu": sweep["mu"],
            "level": ("level", levels, var_attrs("speed level U/Umax")),
            "point": ("point", np.arange(fit.sizes["point"]), var_attrs("Fang-Yen data point")),
        }
    )
    _add_optimal_waveforms(out, optima, opt["waveform"])
    _add_fang_yen(out, fit, np.log10(sweep["mu"].values))
    inside = _add_levels_of_data(out, fit, sweep, levels)
    for name, (value, long_name) in _gait_scalars(out, levels, opt["data_levels"]).items():
        out[name] = ((), float(value), var_attrs(long_name))
    out.attrs.update(
        grid=grid_sizes(sweep),
        waveform=opt["waveform"],
        n_failed=n_failed(sweep),
        n_levels_missing=int((~np.isfinite(out["opt_lam"].values)).sum()),
        n_psi_data_outside_band=int((inside & ~np.isfinite(out["level_of_psi_data"].values)).sum()),
    )
    return out
