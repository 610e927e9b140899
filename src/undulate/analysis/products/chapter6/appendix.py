"""Appendix A products: the geometric model (Fig A.1), the shape grid in water (Fig A.2) and the drag-ratio
fit Kc (Fig A.3).
"""

from __future__ import annotations

from typing import Any, Mapping

import numpy as np
import xarray as xr

from ....model.parameters import PhysicalParameters
from ...defaults import with_defaults
from ...drag_fit import fit_drag_ratio, model_at_viscosities, physical_speed_mm_s, speed_at_kc
from ...experiments import load_speed_data
from ...geometric import geometric_maps, max_transverse_velocity, mean_attack_angle
from ...labels import var_attrs
from ...optima import (
    ShapeSurface,
    mask_failed,
    shape_maps,
    shape_optima,
)
from ...regimes import usable
from .shared import grid_sizes, n_failed, sweep_constant, sweep_parameter

__all__ = ["GEOMETRIC_DEFAULTS", "geometric", "SHAPE_DEFAULTS", "shape_water", "DRAG_DEFAULTS", "drag_fit"]


GEOMETRIC_DEFAULTS = {
    "lam": [0.5, 2.0, 61],
    "c": [0.4, 1.6, 61],
    "example_c": [0.4, 0.8, 1.2, 1.6],
    "example_lam": 1.0,
    "time": 0.0,
    "integration_constant": False,
    "n_s": 401,
    "n_t": 64,
}


def geometric(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Fig A.1: the geometric model (no inputs).

    Options: ``lam``, ``c`` ([start, stop, num] of the maps), ``example_c``/``example_lam``
    (panels A, B), ``time`` (instant of Eq. A.85, or "period" to average over one period; E35),
    ``integration_constant`` (False: Eq. A.84 as printed; True: the exact integral; E35),
    ``n_s``, ``n_t`` (quadrature nodes along the body and over a period).
    Adds checks of the closed forms: ψ̄ − (2/π)c at λ = 1 and 1/2, ψ̄ at (λ, c) = (1, 1.4)
    and the correlation of u2,max with c λ.
    """
    opt = with_defaults(GEOMETRIC_DEFAULTS, options, "geometric")
    lam = np.linspace(*opt["lam"][:2], int(opt["lam"][2]))
    c = np.linspace(*opt["c"][:2], int(opt["c"][2]))
    common = {
        "time": opt["time"],
        "n_s": int(opt["n_s"]),
        "n_t": int(opt["n_t"]),
        "integration_constant": bool(opt["integration_constant"]),
    }
    ds = geometric_maps(lam, c, opt["example_c"], opt["example_lam"], **common)
    whole = np.array([mean_attack_angle(lam_i, c, **common) for lam_i in (1.0, 0.5)])
    deviation = np.degrees(np.max(np.abs(whole - 2 / np.pi * c)))
    product = (ds["lam"] * ds["c"]).values
    u2 = ds["u2_max"].values
    corner = float(ds["u2_max_norm"].isel(lam=-1, c=-1))
    ripple = (ds["psi_mean"].max("lam") - ds["psi_mean"].min("lam")) / ds["psi_mean"].mean("lam")
    small_c = 0.01
    small = np.array(
        [max_transverse_velocity(lam_i, small_c, **common) / (2 * small_c * lam_i) for lam_i in lam[lam <= 2.0]]
    )
    scalars = {
        "psi_whole_wavelength_deviation": (deviation, "max |psi_bar - (2/pi) c| at lambda = 1, 1/2", "deg"),
        "psi_mean_lam1_c14": (
            np.degrees(mean_attack_angle(1.0, 1.4, **common)),
            "psi_bar at lambda = 1, c = 1.4",
            "deg",
        ),
        "u2_corr_c_lam": (np.corrcoef(u2.ravel(), product.ravel())[0, 1], "correlation of u2,max with c lambda", "1"),
        "u2_corner": (corner, "u2,max/max at the top-right corner (largest lambda and c)", "1"),
        "psi_ripple_max": (float(ripple.max()), "largest relative variation of psi_bar along lambda at fixed c", "1"),
        "u2_small_c_ratio": (float(np.mean(small)), "u2,max / (2 c lambda) for c = 0.01 (lambda <= 2)", "1"),
    }
    for name, (value, long_name, units) in scalars.items():
        ds[name] = ((), float(value), var_attrs(long_name, units))
    return ds


SHAPE_DEFAULTS = {"beta": 0.5, "refine": 100}


def shape_water(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Fig A.2: fastest (D16) and most cost-effective (D18) waveform in water (inputs ``S7``, ``fits``).

    Options: ``beta`` = BMR/W_c (0.5; W_c = W* at the characteristic waveform λ_c, A_c of the fits,
    interpolated on the shape grid, E33/E34), ``refine`` (points per axis of the spline grid).
    """
    opt = with_defaults(SHAPE_DEFAULTS, options, "shape_water")
    sweep, fit = mask_failed(inputs["S7"]), inputs["fits"]
    grid = sweep[["U", "W"]].transpose("lam0", "c0")
    surface = ShapeSurface(grid["lam0"].values, grid["c0"].values, {"U": grid["U"].values, "W": grid["W"].values})
    lam_c, A_c = float(fit["wavelength_water"]), float(fit["amplitude_water"])
    c_c = A_c * lam_c / (2 * np.pi)
    W_c = float(surface("W", lam_c, c_c))
    bmr = opt["beta"] * W_c
    optima = shape_optima(grid, "lam0", "c0", levels=(), bmr=bmr, refine=int(opt["refine"]))
    W_max = float(optima["fastest_W"])
    maps = shape_maps(grid, "lam0", "c0", bmr_fraction=bmr / W_max, refine=int(opt["refine"]))
    out = maps.copy()
    out["COT_bmr_rel"].attrs["long_name"] = f"COT/COT_max with BMR = {opt['beta']:g} W_c"
    out["U_rel_grid"] = (grid["U"] / float(optima["fastest_U"])).assign_attrs(var_attrs("U/Umax on the simulated grid"))
    out["status"] = (
        inputs["S7"]["status"]
        .transpose("lam0", "c0")
        .assign_attrs(var_attrs("simulation status of the grid point (0 ok, 1 retried, >= 2 failed)"))
    )
    for key in ("lam0", "c0", "A0", "U", "W", "on_grid_edge"):
        for which in ("fastest", "min"):
            out[f"{which}_{key}"] = optima[f"{which}_{key}"]
    out["fastest_grid_edge"] = optima["fastest_grid_edge"]
    scalars = {
        "lam_c": (lam_c, "characteristic wavelength lambda_c (Fang-Yen fit in water)", "L0"),
        "A_c": (A_c, "characteristic curvature amplitude A_c", "1/L0"),
        "c_c": (c_c, "characteristic shape factor c_c", "1"),
        "W_c": (W_c, "W* at the characteristic waveform", "1"),
        "beta": (opt["beta"], "BMR / W_c", "1"),
        "bmr": (bmr, "BMR* per period", "1"),
        "a": (sweep_constant(sweep, "a"), "a of the shape grid", "1"),
        "b": (sweep_constant(sweep, "b"), "b of the shape grid", "1"),
    }
    for name, (value, long_name, units) in scalars.items():
        out[name] = ((), float(value), var_attrs(long_name, units))
    out.attrs.update(
        grid=grid_sizes(inputs["S7"]), n_failed=n_failed(inputs["S7"]), bmr_normalisation="BMR = beta W_c (E33, E34)"
    )
    return out


DRAG_DEFAULTS = {"level": 0.95}


def drag_fit(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Fig A.3: physical speed against µ per Kc (input ``S10``) and the least-squares Kc against the
    Sznitman and Gagnon speeds (inputs ``sznitman``, ``gagnon``: the data files' Paths).

    Options: ``level`` (confidence level of the Kc range, 0.95).
    """
    opt = with_defaults(DRAG_DEFAULTS, options, "drag_fit")
    sweep = inputs["S10"]
    data = load_speed_data(inputs.get("sznitman"), inputs.get("gagnon"))
    f = sweep_parameter(sweep, "phys_f")
    L0 = sweep_constant(sweep, "phys_L0")
    speed = physical_speed_mm_s(usable(sweep, "U"), f, L0).transpose("Kc", "mu")
    model = model_at_viscosities(speed, data["mu"].values).transpose("Kc", "point")
    result = fit_drag_ratio(sweep["Kc"].values, model.values, data["speed"].values, level=opt["level"])
    out = xr.Dataset(
        coords={
            "Kc": sweep["Kc"],
            "mu": sweep["mu"],
            "point": ("point", np.arange(data.sizes["point"]), var_attrs("measurement")),
            "Kc_fine": ("Kc_fine", result.kc_fine, var_attrs("drag ratio Kc (fit grid)")),
        }
    )
    out["U_mm_s"] = speed.assign_attrs(var_attrs("physical swimming speed U = U* f L0 (Eq. 3.77)", "mm/s"))
    out["f"] = (
        (xr.zeros_like(speed) + f)
        .transpose("Kc", "mu")
        .assign_attrs(var_attrs("undulation frequency (Fang-Yen fit)", "Hz"))
    )
    out["data_mu"] = ("point", data["mu"].values, var_attrs("viscosity of the measurement", "Pa s"))
    out["data_speed"] = ("point", data["speed"].values, var_attrs("measured swimming speed", "mm/s"))
    out["data_study"] = ("point", data["study"].values.astype(str), var_attrs("source study"))
    out["model_at_data"] = model.assign_attrs(var_attrs("model speed interpolated to the measured viscosities", "mm/s"))
    out["U_best_mm_s"] = (
        "mu",
        speed_at_kc(sweep["Kc"].values, speed.values, result.kc_best),
        var_attrs("model speed at the least-squares Kc (interpolated along Kc)", "mm/s"),
    )
    out["residual"] = ("point", result.residuals, var_attrs("model - measured speed at the best Kc", "mm/s"))
    out["ssr"] = ("Kc_fine", result.ssr_fine, var_attrs("sum of squared residuals S(Kc)", "mm2/s2"))
    scalars = {
        "Kc_best": (result.kc_best, "least-squares drag ratio Kc"),
        "Kc_low": (result.kc_low, f"lower end of the {opt['level']:.0%} confidence range"),
        "Kc_high": (result.kc_high, f"upper end of the {opt['level']:.0%} confidence range"),
        "rms": (result.rms, "RMS residual at the best Kc (mm/s)"),
        "Kc_rft": (_rft_drag_ratio(sweep), "Kc of resistive-force theory for the unconfined body (Tab. 6.2)"),
    }
    for name, (value, long_name) in scalars.items():
        out[name] = ((), float(value), var_attrs(long_name))
    out.attrs.update(
        grid=grid_sizes(sweep),
        level=float(opt["level"]),
        n_data=result.n_data,
        at_boundary=int(result.at_boundary),
        range_clipped=int(result.range_clipped),
        n_failed=n_failed(sweep),
        xi=sweep_constant(sweep, "phys_xi"),  # s, the body's viscosity of S10: Fig A.3 names the value it used
    )
    return out


def _rft_drag_ratio(sweep: xr.Dataset) -> float:
    phys = PhysicalParameters(L0=sweep_constant(sweep, "phys_L0"), R=sweep_constant(sweep, "phys_R"))
    return phys.to_dimensionless()["Kc"]
