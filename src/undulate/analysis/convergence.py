"""Convergence analysis of the discretisation (thesis §3.5.2, Figs 3.8 and 3.10).

Relative errors against a reference run (Eq. 3.99)::

    ε_R = |R − R_ref| / |R_ref|,   ε_U = |U − U_ref| / U_ref,   ε_W = |W − W_ref| / W_ref

with R the final centroid, U the mean swimming speed and W the actuation work over the
last period.  On a line of a resolution parameter h (Δt, or 1/N) the errors follow a power
law ε ∝ h^α until they reach a floor set by other error sources (solver tolerances, the
reference's own error); :func:`detect_saturation` splits a line into its power-law part
and its plateau, :func:`fit_power_law` fits the exponent on the power-law part only.

Input contract: an aggregated ``convergence`` dataset with a single dim ``point`` and
variables/coordinates ``dt``, ``N``, ``k``, ``iterate`` (0/1), ``U``, ``W``, ``R_final2``,
``R_final3``, ``status`` and ``is_reference`` along ``point``.  The sweep-level product built on
these functions (fits per BDF order and quantity, saturation levels, runtimes) is
:func:`undulate.analysis.products.chapter3.convergence`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ..model.results import usable as status_usable

__all__ = [
    "METRICS",
    "relative_error",
    "failed_mask",
    "resolution_changed",
    "select_reference",
    "convergence_errors",
    "PowerLawFit",
    "fit_power_law",
    "Saturation",
    "detect_saturation",
    "DEFAULT_BOUNDS",
    "QUANTITIES",
    "point_column",
    "status_labels",
    "convergence_study",
    "RUNTIME_CLOCKS",
    "runtime_study",
]

#: metric name → variables it is computed from
METRICS = {"R": ("R_final2", "R_final3"), "U": ("U",), "W": ("W",)}


def relative_error(value: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """|v − v_ref| / |v_ref|; for vectors (last axis = components) the Euclidean norm is used."""
    value = np.asarray(value, dtype=float)
    reference = np.asarray(reference, dtype=float)
    if reference.ndim == 0:
        return np.abs(value - reference) / np.abs(reference)
    return np.linalg.norm(value - reference, axis=-1) / np.linalg.norm(reference)


def _status_ok(ds) -> np.ndarray:
    """True where the ``status`` variable says the point succeeded (names or CF-flagged codes)."""
    if "status" not in ds.variables:
        return np.ones(ds.sizes["point"], dtype=bool)
    return np.asarray(status_usable(ds["status"]).values).ravel()


def resolution_changed(ds) -> np.ndarray:
    """Points whose run used another Δt or N than requested (``dt_used``/``N_used``, e.g. after a retry)."""
    changed = np.zeros(ds.sizes["point"], dtype=bool)
    for want, used in (("dt", "dt_used"), ("N", "N_used")):
        if want in ds.variables and used in ds.variables:
            w = np.asarray(ds[want].values, dtype=float)
            u = np.asarray(ds[used].values, dtype=float)
            changed |= np.isfinite(u) & ~np.isclose(u, w, rtol=1e-9, atol=0)
    return changed


def failed_mask(ds, variables=("U", "W", "R_final2", "R_final3"), check_resolution: bool = True) -> np.ndarray:
    """Points without a usable result: bad status, any non-finite required number, or (for a
    convergence study) a run that silently used a different Δt/N than its coordinates say."""
    bad = ~_status_ok(ds)
    for v in variables:
        if v in ds.variables:
            bad |= ~np.isfinite(np.asarray(ds[v].values, dtype=float))
    if check_resolution:
        bad |= resolution_changed(ds)
    return bad


def _flag(ds, name: str) -> np.ndarray:
    if name not in ds.variables:
        return np.zeros(ds.sizes["point"], dtype=bool)
    return np.asarray(ds[name].values).astype(bool)


def select_reference(ds, iterate: bool | None = None) -> int:
    """Index along ``point`` of the reference run to use for ``iterate``.

    Uses the reference with the matching ``iterate`` flag if there is one, otherwise the
    single reference (thesis E42: the reference for the no-iteration figure is unstated).
    Without an ``is_reference`` marker the finest run (min Δt, max N, max k, preferring the
    matching ``iterate``) is taken.  Raises ``ValueError`` if the reference failed.
    """
    refs = np.flatnonzero(_flag(ds, "is_reference"))
    if len(refs) == 0:
        dt = np.asarray(ds["dt"].values, dtype=float)
        N = np.asarray(ds["N"].values, dtype=float)
        k = np.asarray(ds["k"].values, dtype=float)
        it_match = np.zeros_like(dt)
        if iterate is not None and "iterate" in ds.variables:
            it_match = (np.asarray(ds["iterate"].values).astype(bool) == bool(iterate)).astype(float)
        order = np.lexsort((-it_match, -k, -N, dt))  # last key is primary: smallest dt first
        refs = order[:1]
    elif len(refs) > 1 and iterate is not None and "iterate" in ds.variables:
        it = np.asarray(ds["iterate"].values).astype(bool)
        matching = [i for i in refs if it[i] == bool(iterate)]
        refs = np.array(matching[:1] or refs[:1])
    ref = int(refs[0])
    if failed_mask(ds)[ref]:
        raise ValueError(f"the reference run (point {ref}) failed; convergence errors are undefined")
    return ref


def convergence_errors(ds, reference: int):
    """Dataset of ε_R, ε_U, ε_W along ``point`` relative to point ``reference`` (NaN where failed)."""
    import xarray as xr

    failed = failed_mask(ds)
    R = np.stack([np.asarray(ds["R_final2"].values, float), np.asarray(ds["R_final3"].values, float)], axis=-1)
    out = {
        "eps_R": relative_error(R, R[reference]),
        "eps_U": relative_error(np.asarray(ds["U"].values, float), float(ds["U"].values[reference])),
        "eps_W": relative_error(np.asarray(ds["W"].values, float), float(ds["W"].values[reference])),
    }
    data = {}
    for name, val in out.items():
        val = np.where(failed, np.nan, val)
        data[name] = ("point", val, {"long_name": f"relative error of {name[4:]} (Eq. 3.99)", "units": "1"})
    res = xr.Dataset(data, coords={c: ds[c] for c in ("dt", "N", "k", "iterate") if c in ds.variables})
    res["failed"] = ("point", failed)
    return res


@dataclass
class PowerLawFit:
    """ε ≈ prefactor · h^slope fitted in log–log space."""

    slope: float
    prefactor: float
    n_points: int
    h_min: float
    h_max: float
    r2: float = float("nan")

    def __call__(self, h):
        return self.prefactor * np.asarray(h, dtype=float) ** self.slope

    def to_dict(self) -> dict:
        return {
            "slope": self.slope,
            "prefactor": self.prefactor,
            "n_points": self.n_points,
            "h_min": self.h_min,
            "h_max": self.h_max,
            "r2": self.r2,
        }


def _valid(h, err):
    h = np.asarray(h, dtype=float)
    err = np.asarray(err, dtype=float)
    ok = np.isfinite(h) & np.isfinite(err) & (h > 0) & (err > 0)
    return h[ok], err[ok]


def fit_power_law(h, err) -> PowerLawFit | None:
    """Least-squares line through (log h, log ε); non-positive/non-finite points are ignored.

    Returns ``None`` with fewer than two usable points.
    """
    h, err = _valid(h, err)
    if len(h) < 2 or np.ptp(np.log(h)) == 0:
        return None
    x, y = np.log(h), np.log(err)
    slope, icpt = np.polyfit(x, y, 1)
    resid = y - (slope * x + icpt)
    ss_tot = np.sum((y - y.mean()) ** 2)
    r2 = 1 - np.sum(resid**2) / ss_tot if ss_tot > 0 else float("nan")
    return PowerLawFit(float(slope), float(np.exp(icpt)), int(len(h)), float(h.min()), float(h.max()), float(r2))


@dataclass
class Saturation:
    """Split of one convergence line into its power-law and plateau parts."""

    power_law: np.ndarray  # boolean mask over the input points (power-law regime)
    plateau: np.ndarray  # boolean mask (saturated regime)
    level: float  # mean error over the plateau (NaN if none)
    fit: PowerLawFit | None = None
    notes: list = field(default_factory=list)

    @property
    def saturated(self) -> bool:
        return bool(self.plateau.any())


def detect_saturation(h, err, min_slope: float = 0.5, knee_factor: float = 3.0) -> Saturation:
    """Find where a convergence line stops following its power law.

    The points are walked from coarse (large h) to fine.  A refinement step whose local
    log–log slope is below ``min_slope`` (the error fell by less than (h_i/h_{i+1})^min_slope,
    or grew) marks the start of the plateau: that point and every finer one are saturated.
    The last point before it (the knee) is moved to the plateau as well if its error is
    within ``knee_factor`` of the plateau's median, since the floor is then already
    reached there.  The saturation level is the arithmetic mean of the plateau errors
    (as the thesis averages "the data points in the saturation regime"), and the power
    law is fitted on the remaining points (needs at least two).

    Non-positive or non-finite errors (e.g. the reference itself, failed points) are
    excluded from both parts.
    """
    h = np.asarray(h, dtype=float)
    err = np.asarray(err, dtype=float)
    usable = np.isfinite(h) & np.isfinite(err) & (h > 0) & (err > 0)
    idx = np.flatnonzero(usable)
    idx = idx[np.argsort(-h[idx])]  # coarse → fine
    power = np.zeros(len(h), dtype=bool)
    plateau = np.zeros(len(h), dtype=bool)
    notes = []
    start = len(idx)
    for j in range(1, len(idx)):
        a, b = idx[j - 1], idx[j]
        local = np.log(err[a] / err[b]) / np.log(h[a] / h[b])
        if local < min_slope:
            start = j
            break
    power[idx[:start]] = True
    plateau[idx[start:]] = True
    if start < len(idx) and start >= 1:
        knee = idx[start - 1]
        med = np.median(err[idx[start:]])
        if err[knee] <= knee_factor * med:
            power[knee] = False
            plateau[knee] = True
            notes.append("knee point assigned to plateau")
    level = float(np.mean(err[plateau])) if plateau.any() else float("nan")
    fit = fit_power_law(h[power], err[power]) if power.sum() >= 2 else None
    if fit is None and power.any():
        notes.append("fewer than two points in the power-law regime; no fit")
    return Saturation(power_law=power, plateau=plateau, level=level, fit=fit, notes=notes)


# ----------------------------------------------------------------------------------------
# the study of one iterate value (Figs 3.8, 3.10) and the runtimes (Fig 3.9)

#: error bounds of §3.5.2 for ε_R, ε_U, ε_W (Eq. 3.99)
DEFAULT_BOUNDS = {"R": 1e-2, "U": 1e-3, "W": 1e-3}
#: the compared quantities, in the order of the product's ``quantity`` dim
QUANTITIES = tuple(METRICS)  # ("R", "U", "W")
#: within this factor of the reference's 1/N the space error measures the reference itself
REFERENCE_RESOLUTION_FACTOR = 2.0
#: a point of the N line whose error is less than this factor above its order's Δt error at Δt_min (the
#: time line's point at (Δt_min, N_max), which differs from the reference only in k) is held at that
#: error: it measures Δt, not N, and is left out of the N fit (Fig 3.8F: k = 2's ε_W stops at 2.6e-7)
TIME_LIMITED_FACTOR = 2.0


def point_column(ds, name, default=None) -> np.ndarray:
    if name in ds.variables:
        return np.asarray(ds[name].values)
    if default is None:
        raise KeyError(f"convergence dataset lacks '{name}'")
    return np.full(ds.sizes["point"], default)


def status_labels(ds) -> np.ndarray:
    return np.array([v.decode() if isinstance(v, bytes) else str(v) for v in np.asarray(ds["status"].values)])


def _finest(values: np.ndarray, other: np.ndarray, largest: bool) -> float:
    """Largest (or smallest) value of ``values`` at which ``other`` takes at least two values."""
    cands = sorted(set(values.tolist()), reverse=largest)
    for v in cands:
        if len(set(other[np.isclose(values, v)].tolist())) >= 2:
            return float(v)
    return float(cands[0])


def _subset_iterate(ds, iterate: bool) -> tuple[np.ndarray, bool]:
    """Mask of points with this iterate flag; (all points, False) when the flag is absent."""
    if "iterate" not in ds.variables:
        return np.ones(ds.sizes["point"], dtype=bool), False
    return np.asarray(ds["iterate"].values).astype(bool) == bool(iterate), True


def _mean_finite(values) -> float:
    values = [v for v in values if math.isfinite(v)]
    return float(np.mean(values)) if values else float("nan")


#: what is stored of each power-law fit (undulate.analysis.convergence.PowerLawFit)
_FIT_FIELDS = ("slope", "prefactor", "n_points", "h_min", "h_max", "r2")


def _fit_key(line: str, name: str) -> str:
    """Variable name of one fit field: ``time_slope``/``space_slope``, else ``<line>_fit_<name>``."""
    return f"{line}_slope" if name == "slope" else f"{line}_fit_{name}"


def _fit_values(fit) -> list[float]:
    """slope, prefactor, n_points, h_min, h_max, r2 of a fit (NaN for no fit)."""
    if fit is None:
        return [float("nan")] * len(_FIT_FIELDS)
    return [float(getattr(fit, name)) for name in _FIT_FIELDS]


def _empty_study(n_point: int, n_k: int, n_N: int, subset: np.ndarray, failed: np.ndarray) -> dict[str, Any]:
    """The result of :func:`convergence_study` before any line is measured: counts, NaN and zero arrays."""
    nan_k_q = np.full((n_k, len(QUANTITIES)), np.nan)
    return {
        "n_points": int(subset.sum()),
        "n_failed": int((failed & subset).sum()),
        "error": np.full((len(QUANTITIES), n_point), np.nan),
        "on_time_line": np.zeros(n_point, np.int8),
        "on_space_line": np.zeros(n_point, np.int8),
        "k_present": np.zeros(n_k, np.int8),
        "reference_point": -1,
        "reference_iterate": -1,
        "reference_R_final": np.full(2, np.nan),
        **{f"reference_{name}": np.nan for name in ("dt", "N", "k", "U", "W")},
        "N_max": np.nan,
        "dt_min": np.nan,
        "n_resolution_changed": 0,
        **{_fit_key("time", name): nan_k_q.copy() for name in _FIT_FIELDS},
        **{_fit_key("space", name): np.full(len(QUANTITIES), np.nan) for name in _FIT_FIELDS},
        "mean_time_slope": np.full(n_k, np.nan),
        "mean_space_slope": np.nan,
        "space_fit_k_min": np.full(len(QUANTITIES), np.nan),
        "saturation": np.full(len(QUANTITIES), np.nan),
        "saturation_n_points": np.zeros(len(QUANTITIES), int),
        "bound_met_time_line": nan_k_q.copy(),
        "bound_met_space_line": np.full(n_N, np.nan),
        "n_failed_time_line": 0,
        "n_failed_space_line": 0,
    }


def _fit_lines(
    out: dict[str, Any],
    errs,
    columns,
    lines,
    ks,
    all_k,
    ref: int,
    failed,
    bounds,
    min_slope: float,
    space_fit_min_k: int,
) -> None:
    """Per quantity and BDF order: the time line's fit, saturation and bounds, the pooled space-line fit."""
    dt, N, k = columns
    for q, m in enumerate(QUANTITIES):
        e = errs[f"eps_{m}"].values
        plateau_e, pooled_h, pooled_e = [], [], []
        for kk in ks:
            ki = all_k.index(kk)
            # time line: ε(Δt) at N_max
            sel = np.flatnonzero(lines["time"] & (k == kk) & ~failed)
            if len(sel):
                hs, es = dt[sel], e[sel]
                sat = detect_saturation(hs, es, min_slope=min_slope)
                if sat.saturated:
                    plateau_e.extend(es[sat.plateau].tolist())
                for name, value in zip(_FIT_FIELDS, _fit_values(sat.fit)):
                    out[_fit_key("time", name)][ki, q] = value
                finite = np.isfinite(es)
                out["bound_met_time_line"][ki, q] = float(np.all(es[finite] <= bounds[m])) if finite.any() else np.nan
            # space line: ε(1/N) at Δt_min, without the points held at this order's Δt error
            sel = np.flatnonzero(lines["space"] & (k == kk) & ~failed)
            if len(sel) and kk >= space_fit_min_k:
                hs, es = 1.0 / N[sel], e[sel]
                usable = hs >= REFERENCE_RESOLUTION_FACTOR * (1.0 / N[ref]) * (1 - 1e-9)
                usable &= ~(es < TIME_LIMITED_FACTOR * _time_error_at_dt_min(e, lines, k == kk, failed))
                if usable.sum() >= 2:
                    sat = detect_saturation(hs[usable], es[usable], min_slope=min_slope)
                    if sat.fit is not None and sat.power_law.sum() >= 2:
                        pooled_h.extend(hs[usable][sat.power_law].tolist())
                        pooled_e.extend(es[usable][sat.power_law].tolist())
                        out["space_fit_k_min"][q] = np.fmin(out["space_fit_k_min"][q], kk)
        if plateau_e:
            out["saturation"][q] = float(np.mean(plateau_e))
            out["saturation_n_points"][q] = len(plateau_e)
        for name, value in zip(_FIT_FIELDS, _fit_values(fit_power_law(pooled_h, pooled_e))):
            out[_fit_key("space", name)][q] = value


def _time_error_at_dt_min(e, lines, order, failed) -> float:
    """An order's error at the crossing of the two lines (Δt_min, N_max): its Δt error at Δt_min, the floor
    its N line cannot fall below (0 where that run failed or is the reference itself)."""
    at = np.flatnonzero(lines["time"] & lines["space"] & order & ~failed)
    return float(e[at[0]]) if len(at) and np.isfinite(e[at[0]]) else 0.0


def _bound_met_space_line(out: dict[str, Any], errs, columns, lines, N_grid, failed, bounds) -> None:
    """Per N of the space line: whether every quantity of every k ≥ 2 meets its bound."""
    dt, N, k = columns
    for i, nn in enumerate(N_grid):
        sel = lines["space"] & np.isclose(N, nn) & ~failed & (k >= 2)
        if sel.any():
            out["bound_met_space_line"][i] = float(
                all(np.all(errs[f"eps_{m}"].values[sel] <= bounds[m]) for m in QUANTITIES)
            )


def _reference(ds, ref: int, ref_iter: int, columns) -> dict[str, Any]:
    """What the study records of its reference run: index, iterate flag, resolution and values."""
    dt, N, k = columns
    return dict(
        reference_point=ref,
        reference_iterate=ref_iter,
        reference_dt=float(dt[ref]),
        reference_N=float(N[ref]),
        reference_k=float(k[ref]),
        reference_U=float(ds["U"].values[ref]),
        reference_W=float(ds["W"].values[ref]),
        reference_R_final=np.array([float(ds["R_final2"].values[ref]), float(ds["R_final3"].values[ref])]),
    )


def convergence_study(
    ds: xr.Dataset, iterate: bool, bounds: Mapping[str, float], min_slope: float = 0.5, space_fit_min_k: int = 2
) -> dict[str, Any]:
    """Errors, power-law fits and saturation of one ``iterate`` value (Fig 3.8: True, Fig 3.10: False).

    Time line: the points at N = N_max (the finest N with at least two Δt); for each BDF order k,
    :func:`~undulate.analysis.convergence.detect_saturation` splits the line ε(Δt) into its power
    law (fitted) and its plateau; the saturation level of a quantity is the mean over the
    plateau points of every k (the thesis averages "the data points in the saturation regime").
    Space line: the points at Δt = Δt_min; the power law ε ∝ (1/N)^β is fitted on the pooled
    power-law points of every k ≥ ``space_fit_min_k`` (k = 1's Δt_min time error is a floor, Fig
    3.8F), leaving out points within a factor 2 of the reference's 1/N, where ε(h) ∝ h^β − h_ref^β
    measures the reference rather than the convergence, and points less than
    :data:`TIME_LIMITED_FACTOR` above their order's Δt error at Δt_min, which measure Δt.

    Returns plain numpy values keyed by the variable names of :func:`convergence`.
    """
    n_point = ds.sizes["point"]
    subset, has_flag = _subset_iterate(ds, iterate)
    failed = failed_mask(ds)
    dt = point_column(ds, "dt").astype(float)
    N = point_column(ds, "N").astype(float)
    k = point_column(ds, "k").astype(int)
    all_k = sorted(set(k.tolist()))
    N_grid = sorted(set(N.tolist()))
    notes = [] if has_flag else ["dataset has no 'iterate' coordinate; all points used"]
    out = _empty_study(n_point, len(all_k), len(N_grid), subset, failed)
    if subset.sum() == 0 or (~failed & subset).sum() == 0:
        out["notes"] = notes + ["no successful points for this iterate value"]
        return out

    try:
        ref = select_reference(ds, iterate if has_flag else None)
    except ValueError as failure:  # the reference failed: no errors, but the runtime study still stands
        out["notes"] = notes + [str(failure)]
        return out
    ref_iter = int(bool(np.asarray(ds["iterate"].values)[ref])) if has_flag else -1
    if has_flag and ref_iter != int(bool(iterate)):
        notes.append(f"no reference with iterate={bool(iterate)}; using the iterate={bool(ref_iter)} reference (E42)")
    errs = convergence_errors(ds, ref)
    ref_flag = np.zeros(n_point, dtype=bool)
    ref_flag[ref] = True
    if "is_reference" in ds.variables:
        ref_flag |= np.asarray(ds["is_reference"].values).astype(bool)
    n_changed = int((resolution_changed(ds) & subset).sum())
    if n_changed:
        notes.append(f"{n_changed} points ran at another dt/N than requested (retry) and were dropped")
    out.update(_reference(ds, ref, ref_iter, (dt, N, k)), n_resolution_changed=n_changed)
    for q, m in enumerate(QUANTITIES):
        out["error"][q, subset] = errs[f"eps_{m}"].values[subset]

    # the finest resolution that still has a line through it (the reference may sit off the grid)
    N_max = _finest(N[subset], dt[subset], largest=True)
    dt_min = _finest(dt[subset], N[subset], largest=False)
    lines = {"time": subset & np.isclose(N, N_max), "space": subset & np.isclose(dt, dt_min, rtol=1e-9, atol=0)}
    out.update(
        N_max=N_max,
        dt_min=dt_min,
        on_time_line=lines["time"].astype(np.int8),
        on_space_line=lines["space"].astype(np.int8),
        n_failed_time_line=int((lines["time"] & failed).sum()),
        n_failed_space_line=int((lines["space"] & failed).sum()),
    )
    ks = sorted(set(k[subset & ~ref_flag].tolist())) or sorted(set(k[subset].tolist()))
    out["k_present"] = np.isin(all_k, ks).astype(np.int8)

    columns = (dt, N, k)
    _fit_lines(out, errs, columns, lines, ks, all_k, ref, failed, bounds, min_slope, space_fit_min_k)
    out["mean_time_slope"] = np.array([_mean_finite(row) for row in out["time_slope"]])
    out["mean_space_slope"] = _mean_finite(out["space_slope"])
    _bound_met_space_line(out, errs, columns, lines, N_grid, failed, bounds)
    out["notes"] = notes
    return out


#: the per-run scalar behind T_run of Fig 3.9, by clock (process CPU seconds preferred)
RUNTIME_CLOCKS = {"cpu": "cpu_time_s", "wall": "wall_time_s"}


def runtime_study(ds: xr.Dataset, T_sim_default: float = 5.0) -> dict[str, Any]:
    """Fig 3.9: runtime per step T_run Δt / T_sim, the runtime exponent γ of T_run ∝ Δt^γ per
    iterate value, the runtime ratio iterate / no iterate at matched (Δt, N, k), the total.

    γ is the pooled least-squares slope of log T_run against log Δt with one offset per (N, k)
    line.  Runtime points fail on status, a non-finite time or a changed resolution.  T_run is the
    process CPU time ``cpu_time_s`` when the sweep records it (independent of how many other jobs share
    the cores), else the wall-clock ``wall_time_s``; ``clock`` says which.
    """
    n = ds.sizes["point"]
    clock = "cpu" if "cpu_time_s" in ds and np.isfinite(np.asarray(ds["cpu_time_s"].values, float)).any() else "wall"
    failed = failed_mask(ds, variables=(RUNTIME_CLOCKS[clock],))
    dt = point_column(ds, "dt").astype(float)
    N = point_column(ds, "N").astype(int)
    k = point_column(ds, "k").astype(int)
    it = point_column(ds, "iterate", default=1).astype(bool)
    wall = np.asarray(ds[RUNTIME_CLOCKS[clock]].values, dtype=float)
    if "T" in ds.variables and ds["T"].ndim == 1:
        T_sim = np.asarray(ds["T"].values, dtype=float)
    elif "T" in ds.attrs:
        T_sim = np.full(n, float(ds.attrs["T"]))
    else:
        T_sim = np.full(n, float(T_sim_default))
    per_step = wall * dt / T_sim
    exponent, median_step = np.full(2, np.nan), np.full(2, np.nan)
    for i, flag in enumerate((True, False)):
        sel = (it == flag) & ~failed
        if sel.sum() >= 2:
            x, y, groups = np.log(dt[sel]), np.log(wall[sel]), N[sel] * 100 + k[sel]
            xc, yc = x.copy(), y.copy()
            for g in np.unique(groups):
                gi = groups == g
                xc[gi] -= x[gi].mean()
                yc[gi] -= y[gi].mean()
            if np.sum(xc * xc) > 0:
                exponent[i] = float(np.sum(xc * yc) / np.sum(xc * xc))
            median_step[i] = float(np.median(per_step[sel]))
    ratios = []
    for i in np.flatnonzero(it & ~failed):
        j = np.flatnonzero(~it & ~failed & np.isclose(dt, dt[i]) & (N == N[i]) & (k == k[i]))
        if len(j):
            ratios.append(wall[i] / wall[j[0]])
    return {
        "runtime_failed": failed.astype(np.int8),
        "wall_time": wall,
        "T_sim": T_sim,
        "time_per_step": per_step,
        "runtime_exponent": exponent,
        "median_time_per_step": median_step,
        "runtime_ratio_median": float(np.median(ratios)) if ratios else float("nan"),
        "total_wall_time": float(np.nansum(wall[~failed])),
        "runtime_n_failed": int(failed.sum()),
        "clock": clock,
    }
