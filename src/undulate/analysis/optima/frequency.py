"""Frequency optima (D19) and the physical COT bookkeeping with a BMR (D20/D21, Eqs. 5.2, 5.8, 4.13)."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
import xarray as xr
from scipy.interpolate import CubicSpline
from scipy.optimize import minimize_scalar

from .. import costs
from .slices import map_slices

__all__ = ["normalised_cot", "normalised_met", "frequency_optima"]


def normalised_cot(U, W, *, f_rel=1.0, mu_rel=1.0, beta: float = 0.0, U_ref=1.0, W_ref=1.0):
    """Physical COT relative to a reference gait (Eqs. 5.2, 5.8 with the BMR; docs/CHOICES.md D20/D21).

    U, W are the dimensionless U*, W*; f_rel = f/f_ref, mu_rel = µ/µ_ref; β = BMR·T_ref/W_ref.
    Work per period scales as µ f W*, so W/W_ref = mu_rel·f_rel·W*/W*_ref, and the basal cost of
    one period is BMR·T = β W_ref/f_rel; the distance per period is U* L0.  Hence

        COT/COT_ref = [mu_rel f_rel W*/W*_ref + β/f_rel] / [(U*/U*_ref)(1 + β)],

    which is Eq. 5.2 (mu_rel = 1) and Eq. 5.8 (f_rel from the adaptation) for β = 0.
    """
    work = mu_rel * f_rel * (W / W_ref)
    return costs.cot(work, U / U_ref, beta / f_rel) / costs.cot(1.0, 1.0, beta)


def normalised_met(W, *, f_rel=1.0, mu_rel=1.0, beta: float, W_ref=1.0):
    """MET = 1 + power/BMR (Eq. 4.13) with power/BMR = mu_rel f_rel² (W*/W*_ref)/β (D20 bookkeeping)."""
    return costs.met(mu_rel * f_rel**2 * (W / W_ref), beta)


def _interior_extremum(log_f: np.ndarray, values: np.ndarray, kind: str) -> tuple[float, str]:
    """Refined extremum of ``values`` over ``log_f``: cubic spline, bounded search around the sample extremum."""
    ok = np.isfinite(values)
    if ok.sum() < 2:
        return math.nan, "fewer than two finite points on the frequency line"
    lf, v = log_f[ok], values[ok]
    k = int(np.argmax(v) if kind == "max" else np.argmin(v))
    spline = CubicSpline(lf, v) if len(v) >= 4 else None
    sign = -1.0 if kind == "max" else 1.0
    if k in (0, len(v) - 1):
        # a sampled extremum on a line end may still be an interior one between the end and its neighbour:
        # the spline's slope at the end points back into the line there (Fig 6.2's f_max)
        inner = k + 1 if k == 0 else k - 1
        slope = float(spline(lf[k], 1)) if spline is not None else 0.0
        if spline is None or sign * slope * (lf[k] - lf[inner]) <= 0:
            return float(10 ** lf[k]), f"{kind} at the {'lower' if k == 0 else 'upper'} end of the frequency line"
        bounds = (min(lf[k], lf[inner]), max(lf[k], lf[inner]))
    elif spline is None:  # three points: the vertex of the parabola through them
        a, b, _ = np.polyfit(lf[k - 1 : k + 2], v[k - 1 : k + 2], 2)
        return float(10 ** np.clip(-b / (2 * a), lf[k - 1], lf[k + 1])), ""
    else:
        bounds = (lf[k - 1], lf[k + 1])
    res = minimize_scalar(lambda t: sign * float(spline(t)), bounds=bounds, method="bounded", options={"xatol": 1e-8})
    return float(10**res.x), ""


def _log_spline_at(log_f, values, at):
    ok = np.isfinite(values)
    if ok.sum() < 2:
        return math.nan
    lf, v = log_f[ok], values[ok]
    if len(v) >= 4:
        return float(CubicSpline(lf, v, extrapolate=False)(at))
    return float(np.interp(at, lf, v, left=np.nan, right=np.nan))


def _min_cost_on_line(lf, f, u, w, mu, speed, betas, U_c: float, W_c: float) -> dict[str, np.ndarray]:
    """D19/D20 for each β along one sorted frequency line: COT/COT_c, its refined minimum f_min and there
    the speed and MET."""
    cot = np.stack([normalised_cot(u, w, f_rel=f, mu_rel=mu, beta=b, U_ref=U_c, W_ref=W_c) for b in betas])
    f_min, reasons, speed_at_min, met_at_min = [], [], [], []
    for row in cot:
        fm, why = _interior_extremum(lf, row, "min")
        f_min.append(fm)
        reasons.append(why)
        speed_at_min.append(_log_spline_at(lf, speed, math.log10(fm)) if np.isfinite(fm) else math.nan)
    for b, fm in zip(betas, f_min):
        w_at = _log_spline_at(lf, w, math.log10(fm)) if np.isfinite(fm) else math.nan
        mu_at = _log_spline_at(lf, mu, math.log10(fm)) if np.isfinite(fm) else math.nan
        met_at_min.append(float(normalised_met(w_at, f_rel=fm, mu_rel=mu_at, beta=b, W_ref=W_c)) if b > 0 else math.inf)
    return {
        "cot": cot,
        "f_min": np.array(f_min),
        "reasons": reasons,
        "speed_at_min": np.array(speed_at_min),
        "met_at_min": np.array(met_at_min),
    }


def _frequency_line(sub: xr.Dataset, dim: str, betas: np.ndarray, mu_rel) -> xr.Dataset:
    """f_max, f_min(β) and the normalised COT of one frequency line (the slice of :func:`frequency_optima`)."""
    f = sub["f_rel"].values
    order = np.argsort(f)
    f, u, w = f[order], sub["U"].values[order], sub["W"].values[order]
    mu = sub["_mu_rel"].values[order] if "_mu_rel" in sub else np.full_like(f, float(mu_rel))
    lf = np.log10(f)
    U_c, W_c = _log_spline_at(lf, u, 0.0), _log_spline_at(lf, w, 0.0)
    speed = f * u / U_c
    f_max, reason_max = _interior_extremum(lf, speed, "max")
    speed_at_max = _log_spline_at(lf, speed, math.log10(f_max)) if np.isfinite(f_max) else math.nan
    low = _min_cost_on_line(lf, f, u, w, mu, speed, betas, U_c, W_c)
    f_min = low["f_min"]
    inverse = np.argsort(order)
    return xr.Dataset(
        {
            "U_phys_rel": (
                dim,
                speed[inverse],
                {"units": "1", "long_name": "physical speed U/U_c = (f/f_c)(U*/U*_c)"},
            ),
            "COT_rel": (
                ("beta", dim),
                low["cot"][:, inverse],
                {"units": "1", "long_name": "COT/COT_c (Eq. 5.2 with BMR)"},
            ),
            "f_max": ((), f_max, {"units": "1", "long_name": "f_max/f_c (maximum physical speed, D19)"}),
            "U_max_rel": ((), speed_at_max, {"units": "1", "long_name": "U_max/U_c"}),
            "f_max_reason": ((), np.array(reason_max, dtype=object), {"units": "", "long_name": "note on f_max"}),
            "f_max_on_line_end": (
                (),
                np.int8(bool(reason_max)),
                {
                    "units": "1",
                    "long_name": "1 if f_max sits on an end of the frequency line (the maximum may lie beyond)",
                },
            ),
            "f_min": ("beta", f_min, {"units": "1", "long_name": "f_min/f_c (minimum COT with BMR, D19)"}),
            "f_min_rel": ("beta", f_min / f_max, {"units": "1", "long_name": "f_min/f_max"}),
            "U_at_f_min": (
                "beta",
                low["speed_at_min"] / speed_at_max,
                {"units": "1", "long_name": "U/U_max at f_min"},
            ),
            "MET_at_f_min": ("beta", low["met_at_min"], {"units": "1", "long_name": "MET at f_min (Eq. 4.13)"}),
            "f_min_reason": (
                "beta",
                np.array(low["reasons"], dtype=object),
                {"units": "", "long_name": "note on f_min"},
            ),
            "U_c": ((), U_c, {"units": "L0/period", "long_name": "U*_c at f = f_c"}),
            "W_c": ((), W_c, {"units": "1", "long_name": "W*_c at f = f_c"}),
        }
    ).assign_coords({k: v for k, v in sub.coords.items() if dim not in v.dims and k != dim})


def frequency_optima(
    U: xr.DataArray,
    W: xr.DataArray,
    f_rel: xr.DataArray,
    betas: Sequence[float],
    *,
    dim: str | None = None,
    mu_rel: xr.DataArray | float = 1.0,
) -> xr.Dataset:
    """f_max, f_min(β) and the normalised COT along a frequency line (D19, D20), vectorised over other dims.

    ``U``, ``W`` (dimensionless U*, W*) and ``f_rel`` = f/f_c share the frequency dim ``dim``; the
    reference gait is f_rel = 1 (interpolated in log f if it is not a sample).  The physical speed
    per body length is U = U* f (Eq. 3.77), so U/U_c = f_rel U*/U*_c.  f_max maximises U, f_min(β)
    minimises COT/COT_c with the BMR β = BMR·T_c/W_c (:func:`normalised_cot`); both are refined by
    a cubic spline in log f.  An extremum at an end of the line is reported there, with a reason.
    """
    dim = dim or f_rel.dims[0]
    betas = np.asarray(betas, float)
    ds = xr.Dataset({"U": U, "W": W, "f_rel": f_rel * xr.ones_like(U)})
    if isinstance(mu_rel, xr.DataArray):
        ds["_mu_rel"] = mu_rel * xr.ones_like(U)
    out = map_slices(ds, (dim,), lambda sub: _frequency_line(sub, dim, betas, mu_rel))
    return out.assign_coords({dim: ds[dim], "beta": ("beta", betas, {"units": "1", "long_name": "BMR T_c/W_c"})})
