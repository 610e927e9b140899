"""Fig 6.3: E and ξ inferred from the internal/fluid dissipation transition (analysis ``material_inference``)."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ...costs import dissipation_share
from ...defaults import with_defaults
from ...inference import monotone_fraction, solve_slice, transition_points, zero_error_line
from ...labels import var_attrs
from ...regimes import usable
from .shared import grid_sizes, n_failed, nearest_on_grid, sweep_constant

__all__ = ["INFERENCE_DEFAULTS", "inference"]


INFERENCE_DEFAULTS = {
    "mu_ip_method": "linear",
    "slice_xi": 1e-2,
    "slice_E": 1e5,
    "example_E": 10**5.2,
    "example_xi": 10**-1.8,
    "reference_E": 1.21e5,
}


def _inference_scalars(
    sweep: xr.Dataset, opt: Mapping[str, Any], log_ip: xr.DataArray, line, target: float, slices, example
) -> dict[str, tuple[float, str, str]]:
    """The numbers of Fig 6.3: E and ξ on the slices, the zero-error line and η, the panel-F body, monotonicity.

    ``slices`` = (ξ_slice, E_slice, log10 E there, log10 ξ there); ``example`` = (iE, iξ) of the panel-F body.
    """
    xi_slice, E_slice, log_E_fit, log_xi_fit = slices
    iE, ixi = example
    second_moment = math.pi * sweep_constant(sweep, "phys_R") ** 4 / 4  # I = π R⁴/4
    return {
        "log10_mu_ip_bar": (target, "experimental mean inflection log10 mu_ip_bar (Fig 6.1)", "1"),
        "xi_slice": (xi_slice, "xi of panels A and C", "s"),
        "E_slice": (E_slice, "E of panels B and D", "Pa"),
        "log10_E_at_xi": (log_E_fit, "log10 E with mu_ip = mu_ip_bar at xi_slice", "1"),
        "log10_xi_at_E": (log_xi_fit, "log10 xi with mu_ip = mu_ip_bar at E_slice", "1"),
        "B_at_xi": (10**log_E_fit * second_moment, "bending rigidity B = E I of that E", "N m2"),
        "slope": (line.slope, "slope of the zero-error line log10 xi = m log10 E + k", "1"),
        "slope_stderr": (line.slope_stderr, "standard error of the slope", "1"),
        "intercept": (line.intercept, "intercept k of the zero-error line", "1"),
        "intercept_stderr": (line.intercept_stderr, "standard error of the intercept", "1"),
        "log10_eta": (line.log10_eta, "log10 eta of the constant-eta line (slope -1)", "1"),
        "log10_eta_stderr": (line.log10_eta_stderr, "standard error of log10 eta", "1"),
        "log10_eta_spread": (line.log10_eta_spread, "standard deviation of log10 E + log10 xi on the line", "1"),
        "eta": (10**line.log10_eta, "internal viscosity eta = xi E on the zero-error line", "Pa s"),
        "B_tilde": (10**line.log10_eta * second_moment, "internal damping coefficient B~ = eta I", "N m2 s"),
        "reference_E": (opt["reference_E"], "Young's modulus from the measured B (thesis choice)", "Pa"),
        "log10_xi_at_reference_E": (
            line.log10_eta - math.log10(opt["reference_E"]),
            "log10 xi = log10 eta - log10 E at reference_E",
            "1",
        ),
        "example_E": (float(sweep["E"].values[iE]), "E of the panel-F example", "Pa"),
        "example_xi": (float(sweep["xi"].values[ixi]), "xi of the panel-F example", "s"),
        "example_log10_mu_ip": (float(log_ip.isel(E=iE, xi=ixi)), "log10 mu_ip of the example", "1"),
        "monotone_in_E": (monotone_fraction(log_ip, "E"), "fraction of E steps that move mu_ip right", "1"),
        "monotone_in_xi": (monotone_fraction(log_ip, "xi"), "fraction of xi steps that move mu_ip right", "1"),
        "second_moment": (second_moment, "second moment of area I = pi R^4 / 4", "m4"),
    }


def inference(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Fig 6.3: E/ξ inference from D_I/D(µ) (inputs ``S8`` and ``fits``).

    Options: ``mu_ip_method`` ("linear" in log10 µ between grid points, default, or "logistic";
    E40), ``slice_xi`` (panel A, 1e-2 s), ``slice_E`` (panel B, 1e5 Pa; E7), ``example_E``,
    ``example_xi`` (panel F; the nearest grid body is used), ``reference_E`` (the Young's modulus
    the thesis picks from B = 9.5e-14 N m², 1.21e5 Pa, at which ξ follows from η).
    """
    opt = with_defaults(INFERENCE_DEFAULTS, options, "inference")
    sweep, fit = inputs["S8"], inputs["fits"]
    share = dissipation_share(usable(sweep, "D_I"), usable(sweep, "D_F")).transpose("E", "xi", "mu")
    log_ip = transition_points(share, "mu", method=opt["mu_ip_method"])
    target = float(fit["log10_mu_ip_mean"])
    error = (log_ip - target).assign_attrs(var_attrs("log error log10 mu_ip - log10 mu_ip_bar"))
    line = zero_error_line(error)
    xi_slice = nearest_on_grid(sweep["xi"], opt["slice_xi"], "slice_xi")
    E_slice = nearest_on_grid(sweep["E"], opt["slice_E"], "slice_E")
    log_E, log_xi = np.log10(sweep["E"].values), np.log10(sweep["xi"].values)
    log_E_fit = solve_slice(log_E, log_ip.sel(xi=xi_slice).values, target)
    log_xi_fit = solve_slice(log_xi, log_ip.sel(E=E_slice).values, target)
    # the Fig 6.3F example: the grid body nearest to the requested one
    iE = int(np.argmin(np.abs(log_E - np.log10(opt["example_E"]))))
    ixi = int(np.argmin(np.abs(log_xi - np.log10(opt["example_xi"]))))

    out = xr.Dataset(
        coords={
            "E": sweep["E"],
            "xi": sweep["xi"],
            "mu": sweep["mu"],
            "manifold_point": (
                "manifold_point",
                np.arange(len(line.log10_E)),
                var_attrs("point of the zero-error line"),
            ),
        }
    )
    out["D_I_share"] = share.assign_attrs(var_attrs("internal share of the dissipation D_I/D (D5)"))
    out["log10_mu_ip"] = log_ip
    out["log_error"] = error
    out["share_at_xi"] = share.sel(xi=xi_slice, drop=True).assign_attrs(var_attrs(f"D_I/D at xi = {xi_slice:g} s"))
    out["share_at_E"] = share.sel(E=E_slice, drop=True).assign_attrs(var_attrs(f"D_I/D at E = {E_slice:g} Pa"))
    out["log10_mu_ip_at_xi"] = log_ip.sel(xi=xi_slice, drop=True).assign_attrs(
        var_attrs(f"log10 mu_ip at xi = {xi_slice:g} s")
    )
    out["log10_mu_ip_at_E"] = log_ip.sel(E=E_slice, drop=True).assign_attrs(
        var_attrs(f"log10 mu_ip at E = {E_slice:g} Pa")
    )
    out["example_share"] = ("mu", share.isel(E=iE, xi=ixi).values, var_attrs("D_I/D of the example body (panel F)"))
    out["line_log10_E"] = ("manifold_point", line.log10_E, var_attrs("log10 E of the zero-error points"))
    out["line_log10_xi"] = ("manifold_point", line.log10_xi, var_attrs("log10 xi of the zero-error points"))
    scalars = _inference_scalars(
        sweep, opt, log_ip, line, target, (xi_slice, E_slice, log_E_fit, log_xi_fit), (iE, ixi)
    )
    for name, (value, long_name, units) in scalars.items():
        out[name] = ((), float(value), var_attrs(long_name, units))
    out.attrs.update(
        grid=grid_sizes(sweep),
        mu_ip_method=opt["mu_ip_method"],
        n_failed=n_failed(sweep),
        n_no_crossing=int((~np.isfinite(log_ip.values)).sum()),
    )
    return out
