"""Fig 6.2: C. elegans in water (analysis ``c_elegans_water``): the S6 map, the characteristic point and
the frequency line through it (S6_diag).
"""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ....model.parameters import PhysicalParameters
from ...defaults import with_defaults
from ...inference import crossing
from ...labels import var_attrs
from ...optima import (
    frequency_optima,
    normalised_met,
)
from ...regimes import REGIME_LOWER, REGIME_UPPER, distance_to_contour, regime_map, usable
from .shared import grid_sizes, n_failed, sweep_constant, sweep_parameter

__all__ = ["OBSERVED_BANDS", "WATER_DEFAULTS", "characteristic_point", "water"]


#: observed C. elegans frequency band in water-to-viscous fluids, Fig 6.2B (docs/CHOICES.md E39)
OBSERVED_BANDS = {"fang_yen": (0.169, 1.761), "text": (0.3, 1.76)}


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
    ratio = np.atleast_1d(np.asarray(sweep_parameter(line, "phys_f") / line["x"], dtype=float))
    f_c = float(ratio[0])
    if not np.allclose(ratio, f_c, rtol=1e-9):
        raise ValueError("the frequency line is not f = f_c x (phys_f / x varies)")
    phys = PhysicalParameters(
        **{key: sweep_constant(line, f"phys_{key}") for key in ("E", "xi", "mu", "L0", "R", "poisson")}, f=f_c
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
    out["a_line"] = (line_dims, np.asarray(sweep_parameter(line, "a"), float), var_attrs("a along the frequency line"))
    out["b_line"] = (line_dims, np.asarray(sweep_parameter(line, "b"), float), var_attrs("b along the frequency line"))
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
        grid=grid_sizes(grid, line),
        observed_band=opt["observed_band"],
        n_failed_grid=n_failed(grid),
        n_failed_line=n_failed(line),
        bmr_normalisation="beta = BMR T_c / W_c, W_c = W at f_c (E34)",
    )
    return out
