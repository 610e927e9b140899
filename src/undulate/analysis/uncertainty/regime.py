"""Step 3: the characteristic point (a_c, b_c) of each sample on the S6 regime map (Eqs. 3.56–3.57)."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ...model.parameters import PhysicalParameters
from ..fang_yen import WATER_VISCOSITY
from ..regimes import REGIME_UPPER, distance_to_contour
from .propagation import log10_E_at_xi

__all__ = [
    "characteristic_ab",
    "regime_probability",
    "signed_distance",
    "check_body_constants",
    "regime_bodies",
    "regime_on_map",
]


def characteristic_ab(E, xi, f_c, mu0: float, L0: float, R: float, drag_parallel: float | None = None):
    """(a_c, b_c) = (τ f_c, ξ f_c), τ = µ0 c∥ L0⁴/(E I) (Eqs. 3.56–3.57); ``drag_parallel`` overrides c∥."""
    phys = PhysicalParameters(L0=L0, R=R)
    c_par = phys.drag_parallel if drag_parallel is None else drag_parallel
    E, xi, f_c = (np.asarray(v, float) for v in (E, xi, f_c))
    with np.errstate(divide="ignore"):  # E censored at 0 or inf (beyond the S8 grid) gives a_c = inf or 0
        tau = mu0 * c_par * L0**4 / (E * phys.second_moment)
    return tau * f_c, xi * f_c


def regime_probability(regime_map: xr.Dataset, a, b, upper: float) -> tuple[float, np.ndarray]:
    """P(U/Umax ≥ ``upper``) over the samples (a, b) (bilinear in log10 a, log10 b) and each sample's U/Umax.

    Samples outside the simulated map are NaN and excluded (their number is NaN in the returned U).
    """
    a, b = np.atleast_1d(np.asarray(a, float)), np.atleast_1d(np.asarray(b, float))
    field = regime_map["U_rel"]
    logged = field.assign_coords(a=np.log10(field["a"].values), b=np.log10(field["b"].values))
    with np.errstate(divide="ignore", invalid="ignore"):
        la, lb = np.log10(a), np.log10(b)
    U = logged.interp(a=xr.DataArray(la, dims="s"), b=xr.DataArray(lb, dims="s")).values
    finite = np.isfinite(U)
    return (float(np.mean(U[finite] >= upper)) if finite.any() else math.nan), U


def signed_distance(regime_map: xr.Dataset, a, b, U, upper: float, line: str = "U_upper") -> np.ndarray:
    """Distance (decades in the log10 a–log10 b plane) of each sample to the I|II line, > 0 in regime I."""
    a, b, U = (np.atleast_1d(np.asarray(v, float)) for v in (a, b, U))
    out = np.array(
        [
            distance_to_contour(regime_map, line, math.log10(x), math.log10(y)) if x > 0 and y > 0 else math.nan
            for x, y in zip(a, b)
        ]
    )
    return np.where(np.isfinite(U), np.where(U >= upper, out, -out), np.nan)


def check_body_constants(water: xr.Dataset, mu0: float, L0: float, R: float) -> None:
    """The body constants of S8 must give back the water product's own (a_c, b_c) (Eq. 3.57)."""
    check = np.array(characteristic_ab(float(water["E"]), float(water["xi"]), float(water["f_c"]), mu0, L0, R), float)
    expected = np.array([float(water["a_c"]), float(water["b_c"])])
    if not np.allclose(check, expected, rtol=1e-6):
        raise ValueError(
            f"uncertainty: S8's body constants give (a_c, b_c) = {check}, the water product has "
            f"{expected}: the sweeps disagree on mu0, L0 or R"
        )


def regime_bodies(
    log_ip: xr.DataArray,
    water: xr.Dataset,
    first: Mapping[str, np.ndarray],
    nominal: Mapping[str, np.ndarray],
    ip: Mapping[str, Any],
    opt: Mapping[str, Any],
    xi_slice: float,
    L0: float,
    R: float,
    n: int,
) -> tuple[dict[str, tuple], dict[str, float]]:
    """Step 3a: the bodies (E, ξ, c∥) of the characteristic point, per sample and nominal, one per regime case.

    ``inferred``: ξ of the water product with E solved on the S8 map (Eq. 3.56's τ through E);
    ``thesis_body``: the thesis's fixed E (E7); ``xi_alternative``: Tab 6.1's ξ (E6);
    ``slenderness``: as ``inferred`` with c∥ from E1's other reading of the slenderness.
    Returns ({case: (E samples, ξ samples, c∥ or None, note)}, {case: nominal E}).
    """
    ip_samples, ip_hat = ip["samples"], ip["hat"]
    xi_w = float(water["xi"])
    on_slice = abs(math.log10(xi_w / xi_slice)) < 1e-6
    E_main = (
        10.0 ** first["log10_E_at_xi"]
        if on_slice
        else 10.0 ** np.array([log10_E_at_xi(log_ip, xi_w, t) for t in ip_samples])
    )
    alt_xi = float(opt["xi_alternative"])
    E_alt = 10.0 ** np.array([log10_E_at_xi(log_ip, alt_xi, t) if np.isfinite(t) else np.nan for t in ip_samples])
    # E1's other reading: ln(1/ε) with ε = 2R/L0, i.e. c∥ = 2π/(ln(L0/2R) − ½): the drag of a body of radius 2R
    slender = PhysicalParameters(L0=L0, R=2.0 * R)
    cases = {
        "inferred": (E_main, np.full(n, xi_w), None, f"xi = {xi_w:g} s (E6), E inferred at that xi, f_c sampled"),
        "thesis_body": (
            np.full(n, float(opt["thesis_E"])),
            np.full(n, xi_w),
            None,
            f"E = {float(opt['thesis_E']):g} Pa, xi = {xi_w:g} s fixed (thesis Fig 6.2), f_c sampled",
        ),
        "xi_alternative": (
            E_alt,
            np.full(n, alt_xi),
            None,
            f"xi = {alt_xi:g} s (Tab 6.1, E6), E inferred at that xi, f_c sampled",
        ),
        "slenderness": (
            E_main,
            np.full(n, xi_w),
            slender.drag_parallel,
            "as 'inferred' with c_par from ln(L0/2R) (E1's other reading; map kept at Kc = 1.51)",
        ),
    }
    E_hat_main = 10.0 ** (nominal["log10_E_at_xi"][0] if on_slice else log10_E_at_xi(log_ip, xi_w, ip_hat))
    E_hat = {
        "inferred": E_hat_main,
        "thesis_body": float(opt["thesis_E"]),
        "xi_alternative": 10.0 ** log10_E_at_xi(log_ip, alt_xi, ip_hat),
        "slenderness": E_hat_main,
    }
    return cases, E_hat


def regime_on_map(
    water: xr.Dataset,
    cases: Mapping[str, tuple],
    E_hat: Mapping[str, float],
    at_water: Mapping[str, Any],
    L0: float,
    R: float,
    n: int,
) -> dict[str, Any]:
    """Step 3b: (a_c, b_c) = (τ f_c, ξ f_c) (Eqs. 3.56–3.57) of each sample and case on the S6 regime map.

    P(regime I) = fraction of the on-map samples with U/Umax ≥ the water product's ``upper``, and the
    signed distance (decades, > 0 in regime I) to the I|II line; the same for the nominal point.
    """
    upper = float(water.attrs.get("upper", REGIME_UPPER))
    mu0 = WATER_VISCOSITY
    f_c_samples, f_c_hat = at_water["samples"]["frequency"], at_water["hat"]["frequency"]
    a_s = np.full((len(cases), n), np.nan)
    b_s, U_s, dist_s = a_s.copy(), a_s.copy(), a_s.copy()
    p_I = np.full(len(cases), np.nan)
    a_hat, b_hat, U_hat, d_hat = (np.full(len(cases), np.nan) for _ in range(4))
    for j, (name, (E_c, xi_c, c_par, _)) in enumerate(cases.items()):
        a_s[j], b_s[j] = characteristic_ab(E_c, xi_c, f_c_samples, mu0, L0, R, c_par)
        p_I[j], U_s[j] = regime_probability(water, a_s[j], b_s[j], upper)
        dist_s[j] = signed_distance(water, a_s[j], b_s[j], U_s[j], upper)
        ah, bh = characteristic_ab(E_hat[name], xi_c[0], f_c_hat, mu0, L0, R, c_par)
        a_hat[j], b_hat[j] = float(ah), float(bh)
        _, Uh = regime_probability(water, ah, bh, upper)
        U_hat[j] = Uh[0]
        d_hat[j] = signed_distance(water, ah, bh, Uh, upper)[0]
    return {
        "upper": upper,
        "cases": cases,
        "a_s": a_s,
        "b_s": b_s,
        "U_s": U_s,
        "dist_s": dist_s,
        "p_I": p_I,
        "a_hat": a_hat,
        "b_hat": b_hat,
        "U_hat": U_hat,
        "d_hat": d_hat,
    }
