"""Chapter 6 and Appendix A analysis products: C. elegans (thesis §6.2, App. A.3–A.4).

Registry-facing compute functions, ``compute(inputs, options) -> xr.Dataset`` (see
``undulate.pipeline.catalogue.chapter6`` for their ids and inputs):

* :func:`fits` — Fig 6.1: the sigmoid fits of Eq. 6.1 with standard errors and µ̄_ip;
* :func:`water` — Fig 6.2: the water map (S6) with its regime lines, the characteristic
  operating point from the physical parameters, f_max, f_min(β), the β upper bound and the
  MET lower bound along the frequency line (S6_diag);
* :func:`inference` — Fig 6.3: D_I/D(µ) per body (S8), µ_ip, the log-error map and the
  constant-η manifold;
* :func:`gait_transition` — Fig 6.4: fastest and optimal waveforms against µ (S9) with the
  angles of attack at them and the experimental fits;
* :func:`geometric` — Fig A.1 (analytic);
* :func:`shape_water` — Fig A.2: fastest and most cost-effective waveform in water (S7);
* :func:`drag_fit` — Fig A.3: speed against µ per Kc (S10) and the least-squares Kc.

Their headline rows: :mod:`undulate.analysis.expectations.chapter6` and ``.appendix``.

Options are documented per function with their defaults (docs/CHOICES.md, Chapter 6 lists the
choices and the thesis passages behind them); unknown options are an error.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ...model.parameters import PhysicalParameters
from ...model.results import usable as status_usable
from ..costs import dissipation_share
from ..defaults import with_defaults
from ..drag_fit import fit_drag_ratio, model_at_viscosities, physical_speed_mm_s, speed_at_kc
from ..experiments import load_fang_yen, load_speed_data
from ..fang_yen import fit_fang_yen, fits_dataset, fits_from_dataset
from ..geometric import geometric_maps, max_transverse_velocity, mean_attack_angle
from ..inference import crossing, monotone_fraction, solve_slice, transition_points, zero_error_line
from ..labels import var_attrs
from ..optima import SPEED_LEVELS, ShapeSurface, frequency_optima, mask_failed, normalised_met, shape_maps, shape_optima
from ..regimes import REGIME_LOWER, REGIME_UPPER, distance_to_contour, regime_map, usable

__all__ = ["fits", "water", "inference", "gait_transition", "geometric", "shape_water", "drag_fit", "OBSERVED_BANDS"]

#: observed C. elegans frequency band in water-to-viscous fluids, Fig 6.2B (docs/CHOICES.md E39)
OBSERVED_BANDS = {"fang_yen": (0.169, 1.761), "text": (0.3, 1.76)}
#: how far (decades) a requested slice (ξ = 1e-2, E = 1e5, the Fig 6.3F example) may lie from a grid row
SLICE_TOLERANCE_DECADES = 0.05


def _parameter(ds: xr.Dataset, name: str) -> xr.DataArray | float:
    """A parameter of a sweep aggregate: its coordinate when it varies, its attribute when constant."""
    if name in ds.coords or name in ds.data_vars:
        return ds[name]
    if name in ds.attrs:
        return float(ds.attrs[name])
    raise KeyError(f"the sweep {ds.attrs.get('sweep', '')!r} has no parameter {name!r} (coordinate or attribute)")


def _constant(ds: xr.Dataset, name: str) -> float:
    value = _parameter(ds, name)
    if isinstance(value, xr.DataArray):
        values = np.unique(np.round(value.values[np.isfinite(value.values)], 12))
        if len(values) != 1:
            raise ValueError(f"parameter {name!r} varies across the sweep ({values[:4]} …); expected one value")
        return float(values[0])
    return float(value)


def _nearest(coord: xr.DataArray, value: float, what: str) -> float:
    logs = np.log10(coord.values.astype(float))
    j = int(np.argmin(np.abs(logs - np.log10(value))))
    if abs(logs[j] - np.log10(value)) > SLICE_TOLERANCE_DECADES:
        raise ValueError(f"{what} = {value:g} is not on the grid (nearest {coord.values[j]:g})")
    return float(coord.values[j])


def _grid(*sweeps: xr.Dataset) -> str:
    """The grid sizes of the sweeps, e.g. "S9 21x16x17" (headline notes name the resolution they used)."""
    return ", ".join(f"{ds.attrs.get('sweep', 'sweep')} " + "x".join(str(n) for n in ds["U"].shape) for ds in sweeps)


def _n_failed(ds: xr.Dataset) -> int:
    return int((~status_usable(ds["status"])).sum()) if "status" in ds else 0


# ============================================================================ Fig 6.1

FITS_DEFAULTS = {"seeds": None, "log10_mu_range": [-3.5, 1.7], "n_curve": 261}


def fits(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Fig 6.1: the Eq. 6.1 fits of the Fang-Yen data (input ``data``: the data file's Path).

    Options: ``seeds`` ({quantity: [a, b, c, d] or null}; default: the thesis code's, E38),
    ``log10_mu_range`` and ``n_curve`` (the µ grid of the drawn curves).
    Adds the sigmoid fractions (y − d)/a of λ and A (Fig 6.1B on axes spanning each transition)
    and the viscosity at which the two fractions meet.
    """
    opt = with_defaults(FITS_DEFAULTS, options, "fits")
    path = inputs.get("data")
    fitted = fit_fang_yen(path, opt["seeds"])
    lo, hi = opt["log10_mu_range"]
    ds = fits_dataset(load_fang_yen(path), fitted, np.linspace(lo, hi, int(opt["n_curve"])))
    x = np.log10(ds["mu_curve"].values)
    fractions = {}
    for q in ("wavelength", "amplitude"):
        fit = fitted[q]
        fractions[q] = (fit(x) - fit.d) / fit.a
        ds[f"{q}_fraction"] = (
            "mu_curve",
            fractions[q],
            var_attrs(f"{q} fit as a fraction of its transition, (y - d)/a"),
        )
    # where the transitions of λ and A meet (Fig 6.1B: "the curves cross near that line")
    log10_cross = crossing(x, fractions["wavelength"] - fractions["amplitude"], level=0.0)
    ds["log10_mu_cross"] = ((), log10_cross, var_attrs("log10(mu / Pa s) where the lambda and A fractions are equal"))
    ds["f_at_cross"] = ((), float(fitted["frequency"](log10_cross)), var_attrs("fitted frequency there", "Hz"))
    ds.attrs["seeds"] = str(opt["seeds"])
    return ds


# ============================================================================ Fig 6.2

WATER_DEFAULTS = {
    "beta": 0.5,
    "beta_range": [-2.0, 1.0],
    "n_beta": 61,
    "observed_band": "fang_yen",
    "upper": REGIME_UPPER,
    "lower": REGIME_LOWER,
}


def characteristic_point(line: xr.Dataset) -> dict[str, float]:
    """(a_c, b_c, f_c, …) of C. elegans in water from the physical parameters of the frequency line.

    The line S6_diag sets f = f_c·x with the preset's E, ξ, µ0, L0, R (docs/CHOICES.md E6: ξ = 0.01 s
    by default, 0.005 s with the sweep's ``fixed: {xi: 5.0e-3}``), so f_c = f/x and
    a_c = τ f_c, b_c = ξ f_c (Eqs. 3.56–3.57).
    """
    ratio = np.atleast_1d(np.asarray(_parameter(line, "phys_f") / line["x"], dtype=float))
    f_c = float(ratio[0])
    if not np.allclose(ratio, f_c, rtol=1e-9):
        raise ValueError("the frequency line is not f = f_c x (phys_f / x varies)")
    phys = PhysicalParameters(
        **{key: _constant(line, f"phys_{key}") for key in ("E", "xi", "mu", "L0", "R", "poisson")}, f=f_c
    )
    dimless = phys.to_dimensionless()
    return {
        "a_c": dimless["a"],
        "b_c": dimless["b"],
        "f_c": f_c,
        "E": phys.E,
        "xi": phys.xi,
        "mu": phys.mu,
        "L0": phys.L0,
    }


def _interp_map(field: xr.DataArray, a: float, b: float) -> float:
    """Bilinear interpolation of a field over (log10 a, log10 b)."""
    logged = field.assign_coords(a=np.log10(field["a"].values), b=np.log10(field["b"].values))
    return float(logged.interp(a=np.log10(a), b=np.log10(b)))


def water(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Fig 6.2: C. elegans frequency modulation in water (inputs ``S6``, ``S6_diag``).

    Options: ``beta`` (BMR·T_c/W_c of panel C, 0.5 after Laranjeiro), ``beta_range`` (log10) and
    ``n_beta`` (panel D), ``observed_band`` ("fang_yen" [0.169, 1.761] Hz or "text" [0.3, 1.76] Hz,
    E39), ``upper``/``lower`` (regime thresholds, E21).
    """
    opt = with_defaults(WATER_DEFAULTS, options, "water")
    grid, line = inputs["S6"], inputs["S6_diag"]
    regimes = regime_map(grid, upper=opt["upper"], lower=opt["lower"])
    point = characteristic_point(line)
    U_max_grid = float(regimes.attrs["U_max"])

    betas = np.unique(np.concatenate([np.logspace(*opt["beta_range"], int(opt["n_beta"])), [opt["beta"]]]))
    U, W = usable(line, "U"), usable(line, "W")
    x = line["x"]
    freq = frequency_optima(U, W, x, betas, dim="x")
    f_c = point["f_c"]
    f_min = freq["f_min"].values
    # the BMR bound: the β at which the cheapest frequency is the observed one, f_min = f_c (§6.2)
    beta_max = 10 ** crossing(np.log10(betas), np.log10(f_min), level=0.0)
    met_min = float(normalised_met(1.0, f_rel=1.0, beta=beta_max)) if np.isfinite(beta_max) else math.nan
    i_beta = int(np.argmin(np.abs(betas - opt["beta"])))
    band = OBSERVED_BANDS[opt["observed_band"]]

    out = regimes.copy()
    line_dims = ("x",)
    out = out.assign_coords(
        x=("x", x.values, var_attrs("frequency relative to f_c, f/f_c")),
        beta=("beta", betas, var_attrs("BMR T_c / W_c")),
    )
    out["f_line"] = (line_dims, x.values * f_c, var_attrs("undulation frequency f", "Hz"))
    out["a_line"] = (line_dims, np.asarray(_parameter(line, "a"), float), var_attrs("a along the frequency line"))
    out["b_line"] = (line_dims, np.asarray(_parameter(line, "b"), float), var_attrs("b along the frequency line"))
    out["U_line"] = (line_dims, U.values, var_attrs("swimming speed U* on the frequency line", "L0/period"))
    out["U_line_rel"] = (line_dims, U.values / U_max_grid, var_attrs("U*/U*max (U*max of the a-b map)"))
    out["U_body_line"] = (
        line_dims,
        U.values * x.values * f_c,
        var_attrs("physical speed per body length U* f (Eq. 3.77)", "L0/s"),
    )
    out["COT_rel_line"] = (("beta", "x"), freq["COT_rel"].values, var_attrs("COT/COT_c with the BMR (Eq. 5.2, D20)"))
    out["f_min_beta"] = ("beta", f_min * f_c, var_attrs("f_min: frequency of minimum COT (D19)", "Hz"))
    scalars = {
        "a_c": (point["a_c"], "characteristic a_c = tau f_c (Eq. 3.57)", "1"),
        "b_c": (point["b_c"], "characteristic b_c = xi f_c (Eq. 3.57)", "1"),
        "f_c": (f_c, "characteristic frequency f_c in water", "Hz"),
        "xi": (point["xi"], "relative damping xi of the frequency line (E6)", "s"),
        "E": (point["E"], "Young's modulus E of the frequency line", "Pa"),
        "f_max": (float(freq["f_max"]) * f_c, "f_max: frequency of maximum physical speed (D19)", "Hz"),
        "beta_panel": (float(betas[i_beta]), "BMR T_c/W_c of panel C", "1"),
        "f_min": (f_min[i_beta] * f_c, "f_min at the panel-C beta", "Hz"),
        "beta_max": (beta_max, "upper bound of BMR T_c/W_c: f_min = f_c", "1"),
        "MET_min": (met_min, "lower bound of the MET at f_c: 1 + 1/beta_max (Eq. 4.13)", "1"),
        "U_rel_c": (_interp_map(regimes["U_rel"], point["a_c"], point["b_c"]), "U*/U*max at (a_c, b_c)", "1"),
        "distance_c_upper": (
            distance_to_contour(regimes, "U_upper", math.log10(point["a_c"]), math.log10(point["b_c"])),
            "distance of (a_c, b_c) to the I|II boundary (decades)",
            "1",
        ),
        "observed_f_low": (band[0], "lower end of the observed frequency band (E39)", "Hz"),
        "observed_f_high": (band[1], "upper end of the observed frequency band (E39)", "Hz"),
    }
    for name, (value, long_name, units) in scalars.items():
        out[name] = ((), float(value), var_attrs(long_name, units))
    out["f_max_reason"] = ((), str(freq["f_max_reason"].values), var_attrs("note on f_max"))
    out["f_max_on_line_end"] = ((), int(freq["f_max_on_line_end"]), var_attrs("1 if f_max sits on an end of the line"))
    out["f_min_reason"] = ((), str(freq["f_min_reason"].values[i_beta]), var_attrs("note on f_min at the panel-C beta"))
    out.attrs.update(
        grid=_grid(grid, line),
        observed_band=opt["observed_band"],
        n_failed_grid=_n_failed(grid),
        n_failed_line=_n_failed(line),
        bmr_normalisation="beta = BMR T_c / W_c, W_c = W at f_c (E34)",
    )
    return out


# ============================================================================ Fig 6.3

INFERENCE_DEFAULTS = {
    "mu_ip_method": "linear",
    "slice_xi": 1e-2,
    "slice_E": 1e5,
    "example_E": 10**5.2,
    "example_xi": 10**-1.8,
    "reference_E": 1.21e5,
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
    xi_slice = _nearest(sweep["xi"], opt["slice_xi"], "slice_xi")
    E_slice = _nearest(sweep["E"], opt["slice_E"], "slice_E")
    log_E, log_xi = np.log10(sweep["E"].values), np.log10(sweep["xi"].values)
    log_E_fit = solve_slice(log_E, log_ip.sel(xi=xi_slice).values, target)
    log_xi_fit = solve_slice(log_xi, log_ip.sel(E=E_slice).values, target)
    # the Fig 6.3F example: the grid body nearest to the requested one
    iE = int(np.argmin(np.abs(log_E - np.log10(opt["example_E"]))))
    ixi = int(np.argmin(np.abs(log_xi - np.log10(opt["example_xi"]))))
    second_moment = math.pi * _constant(sweep, "phys_R") ** 4 / 4  # I = π R⁴/4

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
    scalars = {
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
    for name, (value, long_name, units) in scalars.items():
        out[name] = ((), float(value), var_attrs(long_name, units))
    out.attrs.update(
        grid=_grid(sweep),
        mu_ip_method=opt["mu_ip_method"],
        n_failed=_n_failed(sweep),
        n_no_crossing=int((~np.isfinite(log_ip.values)).sum()),
    )
    return out


# ============================================================================ Fig 6.4

GAIT_DEFAULTS = {"levels": list(SPEED_LEVELS), "waveform": "preferred", "data_levels": [0.3, 0.65]}
#: kinematics carried to the optima (angles in rad, emergent waveform)
_CARRY = ("psi_max", "psi_mean", "lam_mean", "A_mean")


def _level_of(values_over_levels: np.ndarray, levels: np.ndarray, target: float) -> float:
    """The speed level at which a quantity of the optimal waveforms equals ``target`` (NaN outside the band)."""
    return crossing(levels, values_over_levels, level=target)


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
    fitted = fits_from_dataset(fit)
    log_mu = np.log10(sweep["mu"].values)
    lam_key, amp_key = ("lam0", "A0") if opt["waveform"] == "preferred" else ("lam_mean", "A_mean")

    out = xr.Dataset(
        coords={
            "mu": sweep["mu"],
            "level": ("level", levels, var_attrs("speed level U/Umax")),
            "point": ("point", np.arange(fit.sizes["point"]), var_attrs("Fang-Yen data point")),
        }
    )
    deg = np.degrees
    for prefix, dims in (("fastest", ("mu",)), ("opt", ("mu", "level"))):
        out[f"{prefix}_lam"] = (
            optima[f"{prefix}_{lam_key}"]
            .transpose(*dims)
            .assign_attrs(var_attrs(f"{prefix} waveform: wavelength ({opt['waveform']})", "L0"))
        )
        out[f"{prefix}_A"] = (
            optima[f"{prefix}_{amp_key}"]
            .transpose(*dims)
            .assign_attrs(var_attrs(f"{prefix} waveform: curvature amplitude ({opt['waveform']})", "1/L0"))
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
    out["lam_fit"] = ("mu", fitted["wavelength"](log_mu), var_attrs("Fang-Yen fit of the wavelength", "L0"))
    out["A_fit"] = ("mu", fitted["amplitude"](log_mu), var_attrs("Fang-Yen fit of the curvature amplitude", "1/L0"))
    out["f_fit"] = ("mu", fitted["frequency"](log_mu), var_attrs("Fang-Yen fit of the frequency", "Hz"))
    out["psi_max_data"] = ("point", fit["attack_max_data"].values, var_attrs("measured psi_max (Fang-Yen)", "deg"))
    out["mu_data"] = ("point", fit["mu"].values, var_attrs("viscosity of the measurement", "Pa s"))

    # at which speed level the worm's measured waveform sits on the optimal band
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
    lam_opt = out["opt_lam"].values
    band_lo, band_hi = np.nanmin(lam_opt, axis=1), np.nanmax(lam_opt, axis=1)
    A_lo, A_hi = np.nanmin(opt_A, axis=1), np.nanmax(opt_A, axis=1)
    in_data_levels = (levels >= opt["data_levels"][0] - 1e-9) & (levels <= opt["data_levels"][1] + 1e-9)
    gaps = np.diff(out["opt_COT_rel"].values, axis=1)
    scalars = {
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
    for name, (value, long_name) in scalars.items():
        out[name] = ((), float(value), var_attrs(long_name))
    out.attrs.update(
        grid=_grid(sweep),
        waveform=opt["waveform"],
        n_failed=_n_failed(sweep),
        n_levels_missing=int((~np.isfinite(out["opt_lam"].values)).sum()),
        n_psi_data_outside_band=int((inside & ~np.isfinite(levels_psi)).sum()),
    )
    return out


# ============================================================================ Fig A.1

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


# ============================================================================ Fig A.2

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
        "a": (_constant(sweep, "a"), "a of the shape grid", "1"),
        "b": (_constant(sweep, "b"), "b of the shape grid", "1"),
    }
    for name, (value, long_name, units) in scalars.items():
        out[name] = ((), float(value), var_attrs(long_name, units))
    out.attrs.update(
        grid=_grid(inputs["S7"]), n_failed=_n_failed(inputs["S7"]), bmr_normalisation="BMR = beta W_c (E33, E34)"
    )
    return out


# ============================================================================ Fig A.3

DRAG_DEFAULTS = {"level": 0.95}


def drag_fit(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Fig A.3: physical speed against µ per Kc (input ``S10``) and the least-squares Kc against the
    Sznitman and Gagnon speeds (inputs ``sznitman``, ``gagnon``: the data files' Paths).

    Options: ``level`` (confidence level of the Kc range, 0.95).
    """
    opt = with_defaults(DRAG_DEFAULTS, options, "drag_fit")
    sweep = inputs["S10"]
    data = load_speed_data(inputs.get("sznitman"), inputs.get("gagnon"))
    f = _parameter(sweep, "phys_f")
    L0 = _constant(sweep, "phys_L0")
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
        grid=_grid(sweep),
        level=float(opt["level"]),
        n_data=result.n_data,
        at_boundary=int(result.at_boundary),
        range_clipped=int(result.range_clipped),
        n_failed=_n_failed(sweep),
        xi=_constant(sweep, "phys_xi"),  # s, the body's viscosity of S10: Fig A.3 names the value it used
    )
    return out


def _rft_drag_ratio(sweep: xr.Dataset) -> float:
    phys = PhysicalParameters(L0=_constant(sweep, "phys_L0"), R=_constant(sweep, "phys_R"))
    return phys.to_dimensionless()["Kc"]
