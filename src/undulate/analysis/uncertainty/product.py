"""The registry-facing products of the uncertainty: :func:`uncertainty` and its runs, :func:`resimulation_points`.

Both draw from one random stream seeded by the ``seed`` option, in the order of the steps of
:mod:`undulate.analysis.uncertainty`.
"""

from __future__ import annotations

import time
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ..defaults import with_defaults
from ..fang_yen import WATER_VISCOSITY
from ..labels import var_attrs
from .dataset import (
    add_fit_variables,
    add_mu_ip_samples,
    add_nominal_scalars,
    add_propagation_variables,
    add_regime_variables,
    add_resimulation_variables,
    add_table,
    add_transition_variables,
    add_water_variables,
    product_coords,
    run_attrs,
)
from .gait_fits import bootstrap_fits, fits_at_water
from .propagation import propagate_map
from .regime import check_body_constants, regime_bodies, regime_on_map
from .resimulation import POINT_PARAMETERS, second_order, second_order_points
from .transition import amplitude_levels, kc_bootstrap

__all__ = ["UNCERTAINTY_DEFAULTS", "resimulation_points", "uncertainty"]


UNCERTAINTY_DEFAULTS = {
    "samples": 2000,  # bootstrap samples of every fit (and of the speed data)
    "resimulate": 50,  # samples whose gait is resimulated on the S8 (E, xi) grid (0: none)
    "level": 0.95,  # central interval level
    "seed": 20240217,
    "xi_alternative": 5.0e-3,  # Tab 6.1's xi (E6), a systematic row
    "thesis_E": 1.21e5,  # the thesis's body of the characteristic point (E7)
}


def _checked(opt: Mapping[str, Any], what: str) -> tuple[int, int, float]:
    """(samples, resimulate, level) of the options, checked."""
    n, n_resim, level = int(opt["samples"]), int(opt["resimulate"]), float(opt["level"])
    if n < 10 or not 0 < level < 1 or n_resim < 0:
        raise ValueError(f"{what}: need samples >= 10, 0 <= resimulate, 0 < level < 1; got {n}, {n_resim}, {level}")
    return n, min(n_resim, n), level


def resimulation_points(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """The runs of the second order (step 2b) as the points of a dependent sweep (inputs ``fits``,
    ``inference``, ``S8``; the options of :func:`uncertainty`, whose random stream it repeats).

    Dim ``point``: the S8 (E, ξ) bodies at µ = µ̄_ip* with the gait (f, λ0, A0) of each of the first
    ``resimulate`` bootstrap samples and of the nominal fits, then the trust-check point (label
    ``check``); the variables E, xi, mu, f, lam0, A0 are the physical parameters each is simulated
    with (numerics and body constants are S8's: the dependent sweep resolves them as S8's points),
    ``label`` names the point for :func:`uncertainty`.  ``resimulate = 0``: no points.
    """
    opt = with_defaults(UNCERTAINTY_DEFAULTS, options, "uncertainty_resim_points")
    n, n_resim, level = _checked(opt, "uncertainty_resim_points")
    fit_ds, inf, sweep = (inputs[k] for k in ("fits", "inference", "S8"))
    fu, _, ip = bootstrap_fits(fit_ds, n, level, np.random.default_rng(int(opt["seed"])))
    pts = second_order_points(sweep, fu, ip, n_resim, float(inf["xi_slice"]), float(inf["E_slice"]))
    rows = pts["cases"] + pts["check"]
    values = np.array([v for _, v in rows], dtype=float).reshape(len(rows), len(POINT_PARAMETERS))
    meta = {
        "E": ("Young's modulus E", "Pa"),
        "xi": ("relative damping xi", "s"),
        "mu": ("fluid viscosity mu = mu_ip_bar of the case", "Pa s"),
        "f": ("undulation frequency f of the case's Eq. 6.1 fit", "Hz"),
        "lam0": ("preferred wavelength lambda0 of the case's Eq. 6.1 fit", "L0"),
        "A0": ("preferred curvature amplitude A0 of the case's Eq. 6.1 fit", "1/L0"),
    }
    out = xr.Dataset(
        {name: ("point", values[:, i], var_attrs(*meta[name])) for i, name in enumerate(POINT_PARAMETERS)},
        coords={"point": ("point", np.arange(len(rows)), var_attrs("resimulated point"))},
    )
    out["label"] = ("point", np.array([label for label, _ in rows], dtype=str), var_attrs("case and S8 body"))
    out.attrs.update(
        samples=n,
        resimulated=n_resim,
        seed=int(opt["seed"]),
        n_cases=int(pts["usable"].sum()) if n_resim else 0,
        grid_S8="x".join(str(v) for v in (len(pts["E_grid"]), len(pts["xi_grid"]))),
        content="points of the uncertainty's second order: S8 bodies at each case's mu_ip_bar and gait, then 'check'",
    )
    return out


def uncertainty(inputs: Mapping[str, Any], options: Mapping[str, Any]) -> xr.Dataset:
    """Uncertainty of every Chapter 6 conclusion (inputs ``fits``, ``S8``, ``inference``, ``water``, ``drag_fit``,
    ``gait``: the Chapter 6 products and the S8 aggregate; ``S8_resim``: the dependent sweep of
    :func:`resimulation_points`, which may be left out when ``resimulate`` is 0).

    Options (defaults in :data:`UNCERTAINTY_DEFAULTS`): ``samples`` (bootstrap samples), ``resimulate``
    (samples resimulated on the S8 (E, ξ) grid; 0 skips the second order), ``level``, ``seed``,
    ``xi_alternative`` (the systematic ξ row, 0.005 s) and ``thesis_E`` (the fixed body of the thesis's
    characteristic point).  The steps are those of the module docstring, drawn in this order from one
    random stream seeded by ``seed``.
    """
    opt = with_defaults(UNCERTAINTY_DEFAULTS, options, "uncertainty")
    n, n_resim, level = _checked(opt, "uncertainty")
    rng = np.random.default_rng(int(opt["seed"]))
    tic = time.process_time()
    fit_ds, inf, water, drag, gait, sweep = (
        inputs[k] for k in ("fits", "inference", "water", "drag_fit", "gait", "S8")
    )
    # 1. fits: bootstrap, intervals, mean inflection point, the fits at µ0
    fu, fi, ip = bootstrap_fits(fit_ds, n, level, rng)
    at_water = fits_at_water(fu)
    # 2. first order through the S8 map, then second order from the resimulated sweep
    log_ip = inf["log10_mu_ip"].transpose("E", "xi")
    xi_slice, E_slice = float(inf["xi_slice"]), float(inf["E_slice"])
    first = propagate_map(log_ip, ip["samples"], xi_slice, E_slice)
    nominal = propagate_map(log_ip, [ip["hat"]], xi_slice, E_slice)
    second = second_order(sweep, inputs.get("S8_resim"), fu, ip, n_resim, xi_slice, E_slice)
    # 3. regime of the characteristic point
    L0, R = float(sweep.attrs["phys_L0"]), float(sweep.attrs["phys_R"])
    check_body_constants(water, WATER_VISCOSITY, L0, R)
    cases, E_hat = regime_bodies(log_ip, water, first, nominal, ip, opt, xi_slice, L0, R, n)
    regime = regime_on_map(water, cases, E_hat, at_water, L0, R, n)
    # 4. Kc (the same random stream, after the fits) and the gait transition
    kc = kc_bootstrap(drag, fu, n, rng)
    levels = amplitude_levels(gait, fu, n)
    # assemble
    out = xr.Dataset(
        coords=product_coords(fit_ds, inf, water, fu["quantities"], second, list(cases), n, n_resim, level)
    )
    add_fit_variables(out, fit_ds, fu, fi, level)
    add_mu_ip_samples(out, ip["samples"], level)
    add_water_variables(out, at_water)
    add_propagation_variables(out, first, nominal, second["resim"], xi_slice, E_slice, level, n_resim)
    add_resimulation_variables(out, second, ip, inf, log_ip, n_resim)
    add_regime_variables(out, regime, water)
    add_transition_variables(out, kc, levels, drag, gait)
    add_nominal_scalars(out, ip, L0, R)
    add_table(out, level, fi["nu"], ip["dof"])
    out.attrs.update(run_attrs(opt, sweep, fi, ip, second, regime, xi_slice, E_slice, n, n_resim, level, tic))
    return out
