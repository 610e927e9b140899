"""The uncertainty product assembled: its coordinates, the variables of each step and its attributes."""

from __future__ import annotations

import math
import time
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ...model.parameters import PhysicalParameters
from ..fang_yen import PARAMETERS, QUANTITIES, WATER_VISCOSITY
from ..labels import var_attrs
from .intervals import percentile_interval
from .table import table_rows

__all__ = [
    "STEP_SLOPE",
    "product_coords",
    "add_fit_variables",
    "add_mu_ip_samples",
    "add_water_variables",
    "add_propagation_variables",
    "add_resimulation_variables",
    "add_regime_variables",
    "add_transition_variables",
    "add_nominal_scalars",
    "add_table",
    "run_attrs",
]


#: |c| (per decade of µ) above which a refit is a step between two data points (counted, kept)
STEP_SLOPE = 20.0


def product_coords(
    fit_ds, inf, water, quantities, second, case_names, n: int, n_resim: int, level: float
) -> dict[str, Any]:
    """The coordinates of the product: fit axes, samples, the S8 (E, ξ) grid, regime cases, the S6 map."""
    return {
        "quantity": ("quantity", quantities, var_attrs("fitted gait quantity")),
        "parameter": (
            "parameter",
            list(PARAMETERS),
            var_attrs("Eq. 6.1 parameter (a amplitude, b log10 mu_ip, c slope, d offset)"),
        ),
        "sample": ("sample", np.arange(n), var_attrs("bootstrap sample")),
        "resample": (
            "resample",
            np.arange(n_resim + 1),
            var_attrs("resimulated case (the first samples, then the nominal gait as the last)"),
        ),
        "point": ("point", np.arange(fit_ds.sizes["point"]), var_attrs("Fang-Yen data point")),
        "mu": ("point", fit_ds["mu"].values, var_attrs("fluid viscosity of the measurement", "Pa s")),
        "mu_curve": fit_ds["mu_curve"],
        "E": ("E", second["E_grid"], var_attrs("Young's modulus E (S8 grid)", "Pa")),
        "xi": ("xi", second["xi_grid"], var_attrs("relative damping xi (S8 grid)", "s")),
        "regime_case": ("regime_case", case_names, var_attrs("body of the characteristic point")),
        "a": water["a"],
        "b": water["b"],
        "manifold_point": inf["manifold_point"],
        "bound": ("bound", ["low", "high"], var_attrs(f"ends of the central {level:.0%} interval")),
    }


def add_fit_variables(out: xr.Dataset, fit_ds, fu, fi, level: float) -> None:
    """Step 1 into the product: data, Eq. 6.1 estimates, both intervals, bootstrap samples and bands."""
    quantities, samples, fits, nu = fu["quantities"], fu["samples"], fu["fits"], fi["nu"]
    qp = ("quantity", "parameter")
    out["data"] = (
        ("quantity", "point"),
        np.array([fit_ds[f"{q}_data"].values for q in quantities]),
        var_attrs("measured gait quantity (units of the quantity)"),
    )
    out["estimate"] = (qp, fu["estimate"], var_attrs("least-squares Eq. 6.1 parameter"))
    out["stderr"] = (qp, fi["stderr"], var_attrs("standard error from the fit covariance"))
    out["wald_low"] = (qp, fi["wald_lo"], var_attrs(f"lower end, covariance x t_{nu} ({level:.0%})"))
    out["wald_high"] = (qp, fi["wald_hi"], var_attrs(f"upper end, covariance x t_{nu} ({level:.0%})"))
    out["boot_low"] = (qp, fi["boot_lo"], var_attrs(f"lower end, parametric bootstrap percentile ({level:.0%})"))
    out["boot_high"] = (qp, fi["boot_hi"], var_attrs(f"upper end, parametric bootstrap percentile ({level:.0%})"))
    out["boot_sd"] = (qp, np.nanstd(samples, axis=0, ddof=1), var_attrs("standard deviation of the bootstrap samples"))
    out["residual_sd"] = ("quantity", fu["residual_sd"], var_attrs("residual standard deviation s = sqrt(RSS/(n-4))"))
    out["n_converged"] = ("quantity", fu["converged"].sum(axis=1), var_attrs("converged bootstrap refits"))
    out["n_step_like"] = (
        "quantity",
        np.sum(np.abs(samples[:, :, 2]) > STEP_SLOPE, axis=0),
        var_attrs(f"refits with |c| > {STEP_SLOPE:g} per decade (a step between two data points)"),
    )
    out["param_samples"] = (("sample", "quantity", "parameter"), samples, var_attrs("bootstrap Eq. 6.1 parameters"))
    out["fit_curve"] = (
        ("quantity", "mu_curve"),
        np.array([fits[q](fi["log_mu_curve"]) for q in quantities]),
        var_attrs("fitted curve (units of the quantity)"),
    )
    out["band_low"] = (
        ("quantity", "mu_curve"),
        fi["band_lo"],
        var_attrs(f"pointwise {level:.0%} band of the fit, lower"),
    )
    out["band_high"] = (
        ("quantity", "mu_curve"),
        fi["band_hi"],
        var_attrs(f"pointwise {level:.0%} band of the fit, upper"),
    )


def add_mu_ip_samples(out: xr.Dataset, ip_samples: np.ndarray, level: float) -> None:
    """Step 1c into the product: the log10 µ̄_ip samples, their interval and the range drawn by ext6."""
    out["log10_mu_ip_samples"] = ("sample", ip_samples, var_attrs("log10(mu_ip_bar / Pa s) of each sample"))
    out["log10_mu_ip_interval"] = (
        "bound",
        list(percentile_interval(ip_samples, level)),
        var_attrs(f"log10 mu_ip_bar, bootstrap {level:.0%} interval"),
    )
    out["log10_mu_ip_view"] = (
        "bound",
        list(np.quantile(ip_samples[np.isfinite(ip_samples)], [0.005, 0.98])),
        var_attrs("log10 mu_ip_bar range that holds 97.5 % of the samples (for drawing)"),
    )
    out["log10_mu_ip_beyond_view"] = (
        (),
        float(np.mean(ip_samples > float(out["log10_mu_ip_view"][1]))),
        var_attrs("fraction of the samples above that range"),
    )


def add_water_variables(out: xr.Dataset, at_water: Mapping[str, Any]) -> None:
    """Step 1d into the product: f_c, λ_c, A_c (fits at µ0), their samples and delta-method errors."""
    for q, name in (("frequency", "f_c"), ("wavelength", "lam_c"), ("amplitude", "A_c")):
        units = QUANTITIES[q][0]
        out[f"{name}_samples"] = (
            "sample",
            at_water["samples"][q],
            var_attrs(f"{name} = fit at mu0 of each sample", units),
        )
        out[name] = ((), at_water["hat"][q], var_attrs(f"{name}: fit at mu0 = {WATER_VISCOSITY:g} Pa s", units))
        out[f"{name}_stderr"] = ((), at_water["stderr"][q], var_attrs(f"delta-method standard error of {name}", units))


def add_propagation_variables(
    out: xr.Dataset, first, nominal, resim, xi_slice: float, E_slice: float, level: float, n_resim: int
) -> None:
    """Step 2 into the product: first-order, nominal and resimulated E, ξ, η, their intervals and the paired shift.

    The direct solve at µ̄_ip and the map's interpolation along µ differ already for the nominal gait
    (a method offset); the gait's own second-order effect is the paired shift beyond it.
    """
    for key, long_name in (
        ("log10_E_at_xi", f"log10(E / Pa) at xi = {xi_slice:g} s"),
        ("log10_xi_at_E", f"log10(xi / s) at E = {E_slice:g} Pa"),
        ("log10_eta", "log10(eta / Pa s) of the constant-eta line"),
        ("slope", "free slope of the zero-error line"),
    ):
        out[f"first_{key}"] = (
            "sample",
            first[key],
            var_attrs(f"{long_name}, first order (S8 map of the nominal gait)"),
        )
        out[f"nominal_{key}"] = ((), nominal[key][0], var_attrs(f"{long_name}, nominal"))
        out[f"resim_{key}"] = ("resample", resim[key], var_attrs(f"{long_name}, resimulated with the sample's gait"))
        out[f"first_{key}_interval"] = (
            "bound",
            list(percentile_interval(first[key], level)),
            var_attrs(f"{long_name}, first order, {level:.0%} interval"),
        )
        out[f"resim_{key}_interval"] = (
            "bound",
            list(percentile_interval(resim[key][:n_resim], level)),
            var_attrs(f"{long_name}, resimulated, {level:.0%} interval"),
        )
        paired_first = first[key][:n_resim]
        out[f"paired_first_{key}"] = (
            "resample",
            np.concatenate([paired_first, nominal[key]]),
            var_attrs(f"{long_name}, first order for the resimulated cases"),
        )
        # the first-order interval on the resimulated samples alone: the like-for-like partner of the
        # resimulated one (over all samples an end can be open where the subsample's is not)
        out[f"paired_first_{key}_interval"] = (
            "bound",
            list(percentile_interval(paired_first, level)),
            var_attrs(f"{long_name}, first order, the resimulated samples only, {level:.0%} interval"),
        )
        for name, values in (("first", first[key]), ("paired_first", paired_first), ("resim", resim[key][:n_resim])):
            out[f"{name}_{key}_beyond_high"] = (
                (),
                int(np.isposinf(values).sum()),
                var_attrs(
                    f"{long_name}, {name.replace('_', ' ')}: number of samples beyond the grid's high end (+inf)"
                ),
            )
        offset = resim[key][-1] - nominal[key][0] if n_resim else math.nan
        with np.errstate(invalid="ignore"):
            diff = resim[key][:n_resim] - paired_first - offset
        diff = diff[np.isfinite(diff)]
        out[f"method_offset_{key}"] = (
            (),
            float(offset),
            var_attrs(f"direct minus map solve at the nominal gait, {long_name}"),
        )
        out[f"second_order_shift_{key}"] = (
            (),
            float(np.mean(diff)) if diff.size else math.nan,
            var_attrs(f"mean of resimulated minus first order minus the method offset, {long_name}"),
        )
        out[f"second_order_shift_sd_{key}"] = (
            (),
            float(np.std(diff, ddof=1)) if diff.size > 1 else math.nan,
            var_attrs(f"sd of resimulated minus first order, {long_name}"),
        )


def add_resimulation_variables(out: xr.Dataset, second, ip, inf, log_ip, n_resim: int) -> None:
    """Step 2b into the product: the resimulated shares and targets, the trust check, the nominal S8 map."""
    out["resim_log10_mu_ip"] = (
        "resample",
        np.concatenate([ip["samples"][:n_resim], [ip["hat"]]]),
        var_attrs("log10 mu_ip_bar of the resimulated case"),
    )
    out["resim_share"] = (
        ("resample", "E", "xi"),
        second["share"],
        var_attrs("D_I/D at mu = mu_ip_bar* with the case's gait"),
    )
    out["resim_check_difference"] = (
        (),
        second["check_difference"],
        var_attrs("resimulated minus S8 D_I/D at one grid body and viscosity (nominal gait)"),
    )
    out["log10_mu_ip_map"] = log_ip.assign_attrs(var_attrs("log10 mu_ip of the nominal gait (S8)"))
    out["line_log10_E"] = inf["line_log10_E"]
    out["line_log10_xi"] = inf["line_log10_xi"]


def add_regime_variables(out: xr.Dataset, regime: Mapping[str, Any], water: xr.Dataset) -> None:
    """Step 3 into the product: (a_c, b_c) samples, P(regime I), distances, and the S6 map with its lines."""
    rc, U_s, upper = ("regime_case", "sample"), regime["U_s"], regime["upper"]
    out["a_c_samples"] = (rc, regime["a_s"], var_attrs("a_c = tau f_c of each sample"))
    out["b_c_samples"] = (rc, regime["b_s"], var_attrs("b_c = xi f_c of each sample"))
    out["U_rel_samples"] = (rc, U_s, var_attrs("U*/U*max at (a_c, b_c) on the S6 map"))
    out["distance_samples"] = (
        rc,
        regime["dist_s"],
        var_attrs("signed distance to the I|II line (> 0 in regime I)", "decades"),
    )
    out["P_regime_I"] = (
        "regime_case",
        regime["p_I"],
        var_attrs(f"probability of regime I (U/Umax >= {upper:g}) among the samples on the S6 map"),
    )
    out["off_map_fraction"] = (
        "regime_case",
        np.mean(~np.isfinite(U_s), axis=1),
        var_attrs("fraction of (a_c, b_c) samples outside the S6 map (left out of P)"),
    )
    out["a_c"] = ("regime_case", regime["a_hat"], var_attrs("a_c of the nominal fits"))
    out["b_c"] = ("regime_case", regime["b_hat"], var_attrs("b_c of the nominal fits"))
    out["U_rel_c"] = ("regime_case", regime["U_hat"], var_attrs("U*/U*max at the nominal (a_c, b_c)"))
    out["distance_c"] = (
        "regime_case",
        regime["d_hat"],
        var_attrs("signed distance of the nominal point to the I|II line", "decades"),
    )
    out["regime_case_note"] = (
        "regime_case",
        [c[3] for c in regime["cases"].values()],
        var_attrs("how the body is chosen"),
    )
    out["U_rel"] = water["U_rel"]
    for name in str(water.attrs.get("contour_lines", "")).split():
        for suffix in ("x", "y", "segment"):
            out[f"{name}_{suffix}"] = water[f"{name}_{suffix}"]
    out.attrs["contour_lines"] = water.attrs.get("contour_lines", "")


def add_transition_variables(out: xr.Dataset, kc, levels, drag: xr.Dataset, gait: xr.Dataset) -> None:
    """Step 4 into the product: the Kc samples beside the F-test range, the U/Umax range of the measured A."""
    out["Kc_samples"] = (
        "sample",
        kc["samples"],
        var_attrs("least-squares Kc of each bootstrap (speeds and frequency fit)"),
    )
    out["Kc_noise_samples"] = ("sample", kc["noise"], var_attrs("least-squares Kc of each bootstrap (speeds only)"))
    for name in ("Kc_best", "Kc_low", "Kc_high"):
        out[name] = ((), float(drag[name]), var_attrs(f"{name} of the drag-ratio fit (profile F-test)"))
    out["level_A_low_samples"] = (
        "sample",
        levels["low"],
        var_attrs("lowest U/Umax of the sample's amplitude fit in the band"),
    )
    out["level_A_high_samples"] = (
        "sample",
        levels["high"],
        var_attrs("highest U/Umax of the sample's amplitude fit in the band"),
    )
    out["inside_band_fraction"] = (
        "sample",
        levels["inside_fraction"],
        var_attrs("fraction of the S9 viscosities where the amplitude fit lies in the band"),
    )
    for name in ("level_A_low", "level_A_high"):
        out[name] = ((), float(gait[name]), var_attrs(f"{name} of the nominal fit (gait_transition)"))


def add_nominal_scalars(out: xr.Dataset, ip: Mapping[str, Any], L0: float, R: float) -> None:
    """The nominal log10 µ̄_ip with its covariance interval (Welch dof), and I = π R⁴/4 for B̃ = η I."""
    ip_wald, ip_dof = ip["wald"], ip["dof"]
    out["log10_mu_ip_mean"] = ((), ip["hat"], var_attrs("log10 mu_ip_bar of the nominal fits"))
    out["log10_mu_ip_wald_low"] = ((), float(ip_wald[0]), var_attrs(f"covariance x t (Welch dof {ip_dof:.1f}), lower"))
    out["log10_mu_ip_wald_high"] = ((), float(ip_wald[1]), var_attrs(f"covariance x t (Welch dof {ip_dof:.1f}), upper"))
    out["second_moment"] = ((), PhysicalParameters(L0=L0, R=R).second_moment, var_attrs("I = pi R^4 / 4", "m4"))


def add_table(out: xr.Dataset, level: float, nu: int, ip_dof: float) -> None:
    """The rows of :func:`table_rows` stored as ``row_*`` variables (read back by :func:`render_table`)."""
    rows = table_rows(out, level=level, nu=nu, ip_dof=ip_dof)
    for key in rows[0]:
        values = [r[key] for r in rows]
        out[f"row_{key}"] = ("row", values, var_attrs(f"uncertainty table: {key}"))


def run_attrs(opt, sweep, fi, ip, second, regime, xi_slice, E_slice, n, n_resim, level, tic) -> dict[str, Any]:
    """The product's attributes: the options used, the dofs, the S8 grid and numerics, and the cost of the run."""
    cost = second["cost"]
    return dict(
        level=level,
        samples=n,
        resimulated=n_resim,
        seed=int(opt["seed"]),
        dof_fit=fi["nu"],
        dof_mu_ip_welch=ip["dof"],
        xi_slice=xi_slice,
        E_slice=E_slice,
        upper=regime["upper"],
        grid_S8="x".join(str(v) for v in sweep["U"].shape),
        resim_runs=int(cost["n_runs"]),
        resim_failed=int(cost["n_failed"]),
        resim_cpu_s=round(cost["cpu_s"], 2),
        resim_wall_s=round(cost["wall_s"], 2),
        resim_cpu_per_run_s=round(cost["cpu_per_run_s"], 4),
        resim_simulated=int(cost["simulated"]),
        resim_reused=int(cost["reused"]),
        cpu_time_s=round(time.process_time() - tic, 2),
        method_fit="parametric bootstrap, noise level redrawn (s^2 nu / chi2_nu), batched Levenberg-Marquardt refits",
        numerics=f"N={sweep.attrs.get('N')}, dt={sweep.attrs.get('dt')}, k={sweep.attrs.get('k')}",
    )
