"""Step 2, second order: the S8 (E, ξ) bodies resimulated at µ = µ̄_ip* with each sampled gait.

:func:`second_order_points` lists the runs (the points of the dependent sweep ``S8_resim``) and
:func:`second_order` reads them back, checking that the sweep holds exactly these cases.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np
import xarray as xr

from ...model.results import usable as status_usable
from ..costs import dissipation_share
from ..inference import zero_error_line
from ..regimes import usable
from .bootstrap import sigmoid_rows
from .intervals import beyond, censored_crossing

__all__ = ["POINT_PARAMETERS", "CHECK_LABEL", "GAIT_ORDER", "second_order_points", "second_order"]


#: the physical parameters of a resimulated point, in the order of :func:`resimulation_points`'s variables
POINT_PARAMETERS = ("E", "xi", "mu", "f", "lam0", "A0")


#: the label of the trust-check point among the resimulated points
CHECK_LABEL = "check"


def _case_label(k: int, i: int, j: int) -> str:
    return f"case {k}, E[{i}], xi[{j}]"


def _case_points(
    E: np.ndarray, xi: np.ndarray, mu: np.ndarray, gaits: np.ndarray, cases: Sequence[int]
) -> list[tuple[str, tuple[float, ...]]]:
    """(label, (E, ξ, µ, f, λ0, A0)) of every body of the (E, ξ) grid for each case (µ, gait (f, λ0, A0))."""
    return [
        (_case_label(k, i, j), (float(e), float(z), float(m), float(g[0]), float(g[1]), float(g[2])))
        for k, m, g in zip(cases, mu, gaits)
        for i, e in enumerate(E)
        for j, z in enumerate(xi)
    ]


def _resimulated_share(resim: xr.Dataset, points: Sequence[tuple[str, tuple[float, ...]]]) -> dict[str, Any]:
    """D_I/D of each of ``points`` read from the dependent sweep ``resim`` (NaN for a failed run), the number
    of failed runs and where the points are in the sweep.

    Every point must be in the sweep (by label) with exactly the parameters asked for: the sweep was
    built from the same cases, or the product refuses to mix them.  A parameter that varies over the
    sweep is a coordinate of its aggregate, a constant one an attribute.
    """
    labels = [str(v) for v in resim["label"].values] if "label" in resim.coords or "label" in resim else []
    where = {label: i for i, label in enumerate(labels)}
    missing = [label for label, _ in points if label not in where]
    if missing:
        raise ValueError(
            f"uncertainty: the resimulated sweep {resim.attrs.get('sweep', '')!r} has no point {missing[0]!r} "
            f"({len(missing)} of {len(points)} missing): it was built for other cases; rebuild it"
        )
    index = np.array([where[label] for label, _ in points], dtype=int)
    for column, name in enumerate(POINT_PARAMETERS):
        key = name if name in ("lam0", "A0") else f"phys_{name}"
        column_values = resim[key].values if key in resim.variables else np.full(len(labels), resim.attrs[key])
        stored = np.asarray(column_values, float)[index]
        wanted = np.array([values[column] for _, values in points])
        if not np.array_equal(stored, wanted):
            k = int(np.flatnonzero(stored != wanted)[0])
            raise ValueError(
                f"uncertainty: point {points[k][0]!r} of the resimulated sweep has {name} = {stored[k]!r}, this "
                f"product's case {wanted[k]!r}: it was built from other fits or options; rebuild it"
            )
    ok = np.asarray(status_usable(resim["status"].values[index]), bool)
    D_I, D_F = resim["D_I"].values.astype(float)[index], resim["D_F"].values.astype(float)[index]
    share = np.full(len(points), np.nan)
    share[ok] = dissipation_share(D_I[ok], D_F[ok])
    return {"share": share, "n_failed": int(np.sum(~ok)), "index": index}


def _resim_cost(resim: xr.Dataset | None, index: np.ndarray, n_failed: int) -> dict[str, Any]:
    """The cost of the resimulated runs ``index`` of ``resim``: as simulated (from the store), and the last job's work."""
    n = len(index)

    def total(name: str) -> float:
        if resim is None or not n or name not in resim:
            return 0.0
        return float(np.nansum(resim[name].values.astype(float)[index]))

    cpu = total("cpu_time_s")
    return {
        "n_runs": n,
        "n_failed": n_failed,
        "cpu_s": cpu,
        "wall_s": total("wall_time_s"),
        "cpu_per_run_s": cpu / n if n else math.nan,
        "simulated": int(resim.attrs.get("n_simulated", -1)) if resim is not None else 0,
        "reused": int(resim.attrs.get("n_reused", -1)) if resim is not None else 0,
    }


#: the order of the gait columns of a resimulated case: (f, λ0, A0)
GAIT_ORDER = ("frequency", "wavelength", "amplitude")


def _check_case(sweep: xr.Dataset, fu: Mapping[str, Any], ip_hat: float) -> tuple[float, list[float]]:
    """The trust check's viscosity (the S8 grid µ nearest µ̄_ip) and the nominal Eq. 6.1 gait (f, λ0, A0) there."""
    order = [fu["quantities"].index(q) for q in GAIT_ORDER]
    mu_grid = sweep["mu"].values.astype(float)
    mu_check = float(mu_grid[int(np.argmin(np.abs(np.log10(mu_grid) - ip_hat)))])
    return mu_check, [sigmoid_rows(math.log10(mu_check), fu["estimate"][i])[0] for i in order]


def _second_order_cases(fu: Mapping[str, Any], ip: Mapping[str, Any], n_resim: int) -> dict[str, np.ndarray]:
    """Step 2b cases: the first ``n_resim`` samples, then the nominal fits as the last, each with its target
    log10 µ̄_ip*, its Eq. 6.1 gait (f, λ0, A0) at that viscosity and whether it can be simulated (finite)."""
    params = np.concatenate([fu["samples"][:n_resim], fu["estimate"][None]], axis=0)
    targets = np.concatenate([ip["samples"][:n_resim], [ip["hat"]]])
    usable_case = np.isfinite(targets) & np.all(np.isfinite(params), axis=(1, 2))
    order = [fu["quantities"].index(q) for q in GAIT_ORDER]
    gaits = np.array([[sigmoid_rows(t, p[i])[0] for i in order] for t, p in zip(targets, params)])
    return {"targets": targets, "usable": usable_case, "gaits": gaits}


def second_order_points(
    sweep: xr.Dataset, fu: Mapping[str, Any], ip: Mapping[str, Any], n_resim: int, xi_slice: float, E_slice: float
) -> dict[str, Any]:
    """Every point step 2b simulates: the (E, ξ) bodies of S8 for each usable case at µ = µ̄_ip* with the
    case's gait, then the trust-check point (nominal gait at one S8 grid point); none if ``n_resim = 0``."""
    E_grid, xi_grid = sweep["E"].values.astype(float), sweep["xi"].values.astype(float)
    if not n_resim:
        return {"E_grid": E_grid, "xi_grid": xi_grid, "usable": np.zeros(1, bool), "cases": [], "check": []}
    c = _second_order_cases(fu, ip, n_resim)
    ok = c["usable"]
    cases = _case_points(E_grid, xi_grid, 10.0 ** c["targets"][ok], c["gaits"][ok], np.flatnonzero(ok))
    mu_check, g = _check_case(sweep, fu, ip["hat"])
    check = _case_points(np.array([E_slice]), np.array([xi_slice]), [mu_check], np.array([g]), [0])
    return {
        "E_grid": E_grid,
        "xi_grid": xi_grid,
        "usable": ok,
        "cases": cases,
        "check": [(CHECK_LABEL, check[0][1])],
        "mu_check": mu_check,
    }


def _zero_set_of_share(share: np.ndarray, E_grid, xi_grid, xi_slice: float, E_slice: float) -> dict[str, float]:
    """Step 2b: D_I/D(E, ξ; µ̄_ip*) = ½ solved along E at ξ_slice, along ξ at E_slice and as a line (Fig 6.3).

    The same condition as µ_ip(E, ξ) = µ̄_ip*, solved at the one viscosity that was resimulated.
    """
    iy, ix = int(np.argmin(np.abs(xi_grid - xi_slice))), int(np.argmin(np.abs(E_grid - E_slice)))
    grid = xr.DataArray(share - 0.5, dims=("E", "xi"), coords={"E": E_grid, "xi": xi_grid})
    line = zero_error_line(grid)
    return {
        "log10_E_at_xi": censored_crossing(np.log10(E_grid), share[:, iy], 0.5),
        "log10_xi_at_E": censored_crossing(np.log10(xi_grid), share[ix, :], 0.5),
        "log10_eta": line.log10_eta if len(line.log10_E) else beyond(share, 0.5),
        "slope": line.slope,
    }


def second_order(
    sweep: xr.Dataset,
    resim: xr.Dataset | None,
    fu: Mapping[str, Any],
    ip: Mapping[str, Any],
    n_resim: int,
    xi_slice: float,
    E_slice: float,
) -> dict[str, Any]:
    """Step 2b, second order: the S8 (E, ξ) grid resimulated at µ = µ̄_ip* with the sample's Eq. 6.1 gait.

    Cases are the first ``n_resim`` samples, then the nominal gait as the last; their runs are the
    points of the dependent sweep ``resim`` (:func:`resimulation_points` chose them).  ``n_resim = 0``
    leaves every result NaN and reads nothing.
    """
    pts = second_order_points(sweep, fu, ip, n_resim, xi_slice, E_slice)
    E_grid, xi_grid = pts["E_grid"], pts["xi_grid"]
    resim_out = {k: np.full(n_resim + 1, np.nan) for k in ("log10_E_at_xi", "log10_xi_at_E", "log10_eta", "slope")}
    check_difference = math.nan
    share = np.full((n_resim + 1, len(E_grid), len(xi_grid)), np.nan)
    cost = _resim_cost(None, np.zeros(0, int), 0)
    if n_resim:
        if resim is None:
            raise ValueError("uncertainty: resimulate > 0 needs the resimulated sweep (input 'S8_resim')")
        usable_case = pts["usable"]
        read = _resimulated_share(resim, pts["cases"])
        share[usable_case] = read["share"].reshape(int(usable_case.sum()), len(E_grid), len(xi_grid))
        cost = _resim_cost(resim, read["index"], read["n_failed"])
        check = _resimulated_share(resim, pts["check"])["share"][0]
        s8_share = dissipation_share(usable(sweep, "D_I"), usable(sweep, "D_F")).sel(
            E=E_slice, xi=xi_slice, mu=pts["mu_check"]
        )
        check_difference = float(check - float(s8_share))
        for k in np.flatnonzero(usable_case):
            for key, value in _zero_set_of_share(share[k], E_grid, xi_grid, xi_slice, E_slice).items():
                resim_out[key][k] = value
    return {
        "E_grid": E_grid,
        "xi_grid": xi_grid,
        "resim": resim_out,
        "cost": cost,
        "check_difference": check_difference,
        "share": share,
    }
