"""Chapter 3 analysis products: the showcase run (Figs 3.5–3.7, Video 3.1) and the convergence and
runtime study (Figs 3.8–3.10).

Two sweep-level products, registered in ``undulate.pipeline.catalogue.chapter3``:

* :func:`showcase_energy` (``results/analysis/showcase_energy.nc``) — from the single-run
  ``showcase`` aggregate: centroid kinematics (Eqs. 3.44–3.47), strain and curvature maxima, the
  power balance Ẇ + Ḋ − V̇ and the energy balance W + D − ΔV over the last period (Eq. 3.98).
* :func:`convergence` (``results/analysis/convergence.nc``) — from the ``convergence`` aggregate:
  relative errors against the reference run (Eq. 3.99), power-law slopes in Δt per BDF order
  and in N, saturation levels, error-bound checks and the solver's runtime exponents.

Headline variables (what the Chapter 3 rows of the headline table read)
========================================================================
``showcase_energy`` (scalars):
  ``U`` mean speed U* over the last period (L0 f); ``power_residual_max`` max |Ẇ + Ḋ − V̇| / avg Ẇ
  over the last period; ``energy_residual_max`` max |W + D − ΔV| / W(T) over the last period;
  ``V_change`` ΔV over the last period and ``V_change_relative`` = ΔV / W.
``convergence`` (dims ``iterate`` = [1, 0] (Picard iteration on / off), ``quantity`` = [R, U, W],
``k`` = the BDF orders of the study):
  ``time_slope(k, quantity, iterate)`` slope of log ε against log Δt on the N = N_max line;
  ``mean_time_slope(k, iterate)`` its mean over R, U, W (thesis 1.00 for k = 1, 2.06 for k = 2 in the
  text, 2.08 in the caption: docs/CHOICES.md E37);
  ``space_slope(quantity, iterate)`` slope of log ε against log(1/N) on the Δt = Δt_min line, pooled
  over k ≥ ``space_fit_min_k``; ``mean_space_slope(iterate)`` its mean (thesis 2.18);
  ``saturation(quantity, iterate)`` mean error on the plateaus of the Δt lines (thesis 2.81e-4,
  1.71e-5, 5.32e-8 for R, U, W; NaN where no line saturates);
  ``runtime_ratio_median`` median runtime iterate / no iterate at matched (Δt, N, k) (thesis: skipping
  the iteration is at least 10 % faster), ``runtime_exponent(iterate)`` γ of T_run ∝ Δt^γ.
A failed reference run leaves the errors and fits of that iterate value NaN (``reference_point`` = −1,
the reason in the notes); the runtime variables are computed regardless.

Options (``config["analysis"][id]``)
====================================
``showcase_energy``: ``period`` (1.0, the undulation period in units of T; the analysis window is
the last period of the run).
``convergence``: ``bounds`` ({R: 1e-2, U: 1e-3, W: 1e-3}, the error bounds of §3.5.2),
``min_slope`` (0.5, local slope below which a refinement step counts as saturated),
``space_fit_min_k`` (2, smallest BDF order pooled into the space fit), ``T_sim`` (5.0, simulated
periods when the aggregate carries neither a ``T`` variable nor attribute).

Input contracts
===============
``showcase``: ONE single-run dataset as written by ``SimulationResult.to_dataset()``: dims ``t``
(unit T, t = 0 included) and ``s`` (N nodes on [0, 1], unit L0); fields (t, s) ``r2``, ``r3``,
``kappa``, ``kappa0``, ``sigma2``, ``sigma3`` and optionally ``u2``, ``u3`` (else recomputed
from r); time series (t) ``W_dot``, ``D_I_dot``, ``D_F_dot``, ``V_dot`` and optionally ``V``;
optionally the solver's step-resolution energies ``W_last``, ``D_I_last``, ``D_F_last``,
``V_change_last`` over ``t_last``; optional scalars ``U``, ``U_pca``, ``W``, … and attr ``status``.
Time samples with a non-finite centreline are dropped (and counted), as are samples with
non-finite powers for the balances.

``convergence``: ONE aggregate with a single dim ``point`` and, along it, ``dt``, ``N``, ``k``,
``iterate`` (0/1 or bool; absent = one kind), ``is_reference`` (absent = the finest run is the
reference), ``U``, ``W``, ``R_final2``, ``R_final3``, ``wall_time_s``, ``status`` (strings or
integer codes, see :func:`undulate.analysis.convergence.failed_mask`) and optionally ``T``.  A
point is failed if its status is not ok/retried, a required number is non-finite or it ran at
another Δt/N than requested; failed points get NaN errors and are counted.
"""

from __future__ import annotations

import json
import math
from typing import Any, Mapping

import numpy as np
import xarray as xr
from scipy.integrate import cumulative_trapezoid

from ..model import kinematics
from ..model.results import usable as status_usable
from . import convergence as conv

__all__ = [
    "DEFAULT_BOUNDS",
    "clean_showcase",
    "centroid_kinematics",
    "field_maxima",
    "energy_balance",
    "showcase_energy",
    "convergence_study",
    "runtime_study",
    "convergence",
]

#: error bounds of §3.5.2 for ε_R, ε_U, ε_W (Eq. 3.99)
DEFAULT_BOUNDS = {"R": 1e-2, "U": 1e-3, "W": 1e-3}
QUANTITIES = tuple(conv.METRICS)  # ("R", "U", "W")
COMPONENTS = ("e2", "e3")
KYMOGRAM_FIELDS = ("kappa", "kappa0", "sigma2", "sigma3")
#: within this factor of the reference's 1/N the space error measures the reference itself
REFERENCE_RESOLUTION_FACTOR = 2.0
#: tolerance of "D never increases" relative to |D(T)|
MONOTONE_RTOL = 1e-12
#: time-window tolerance (same as undulate.model.kinematics.time_average)
WINDOW_ATOL = 1e-9


def _var(dims, values, units: str, long_name: str, **attrs) -> tuple:
    return dims, values, {"units": units, "long_name": long_name, **attrs}


def _scalar(ds, name) -> float:
    """A finite scalar variable of ``ds``, NaN when absent, not a scalar or non-finite."""
    if name in ds.variables and ds[name].ndim == 0:
        value = float(ds[name].values)
        return value if math.isfinite(value) else float("nan")
    return float("nan")


# ----------------------------------------------------------------------------------------
# showcase run (Figs 3.5–3.7, Video 3.1)


def clean_showcase(ds: xr.Dataset) -> tuple[xr.Dataset, int, list[str]]:
    """Drop time samples with a non-finite centreline; return (dataset, n_dropped, notes)."""
    notes = []
    status = str(ds.attrs.get("status", "ok"))
    missing = [v for v in ("r2", "r3") if v not in ds.variables]
    if missing:
        raise ValueError(f"showcase dataset has no centreline fields {missing} (run status: {status})")
    if not status_usable(status):
        notes.append(f"run status: {status}")
    finite = np.isfinite(ds["r2"].values).all(axis=ds["r2"].get_axis_num("s")) & np.isfinite(ds["r3"].values).all(
        axis=ds["r3"].get_axis_num("s")
    )
    n_drop = int((~finite).sum())
    if n_drop:
        ds = ds.isel(t=np.flatnonzero(finite))
        notes.append(f"{n_drop} time samples with non-finite centreline dropped")
    if ds.sizes["t"] < 3:
        raise ValueError("showcase dataset has fewer than 3 finite time samples")
    return ds, n_drop, notes


def _velocity_fields(ds) -> tuple[np.ndarray, np.ndarray]:
    """Centreline velocity (u2, u3) over (t, s): stored, or differentiated from r in time."""
    if "u2" in ds and "u3" in ds:
        return ds["u2"].transpose("t", "s").values, ds["u3"].transpose("t", "s").values
    t = ds["t"].values
    return (
        kinematics.time_derivative(t, ds["r2"].transpose("t", "s").values),
        kinematics.time_derivative(t, ds["r3"].transpose("t", "s").values),
    )


def _nearest(t: np.ndarray, value: float) -> int:
    return int(np.argmin(np.abs(t - value)))


def centroid_kinematics(ds: xr.Dataset, period: float = 1.0) -> xr.Dataset:
    """Fig 3.5 / Video 3.1: centroid R(t) (Eq. 3.44), midpoint, U(t) = e_S·∂tR (Eq. 3.45), mean U
    over the last period (Eq. 3.47), e_T·∂tR and e_T·u(s) at the onset and middle of that period.

    ``ds`` is a cleaned single-run dataset (:func:`clean_showcase`).
    """
    kin = kinematics.from_dataset(ds, period=period)
    t = kin.t
    t0, t1 = kin.window
    u2, u3 = _velocity_fields(ds)
    uT = kin.transverse_velocity(u2, u3)
    snapshots = [_nearest(t, t0), _nearest(t, t0 + 0.5 * period)]
    in_window = (t >= t0 - WINDOW_ATOL) & (t <= t1 + WINDOW_ATOL)
    UT_max_abs = float(np.max(np.abs(kin.UT_t[in_window])))
    angle = float(np.degrees(np.arccos(np.clip(kin.e_S @ kin.e_S_pca, -1, 1))))
    v = "L0 T-1"  # velocities in units of L0 f
    data = {
        "R": _var(("t", "component"), kin.R, "L0", "centroid R(t) (Eq. 3.44)"),
        "midpoint": _var(("t", "component"), kin.midpoint, "L0", "body midpoint r(0.5, t)"),
        "U_t": _var("t", kin.U_t, v, "instantaneous speed U(t) = e_S·dR/dt (Eq. 3.45)"),
        "UT_t": _var("t", kin.UT_t, v, "transverse centroid velocity e_T·dR/dt"),
        "uT_snapshot": _var(("snapshot", "s"), uT[snapshots], v, "transverse centreline velocity e_T·u(s, t)"),
        "t_snapshot": _var("snapshot", t[snapshots], "T", "sample time of the centreline velocity snapshot"),
        "period": _var((), float(period), "T", "undulation period (analysis window length)"),
        "window_start": _var((), t0, "T", "start of the analysis window (last period)"),
        "window_end": _var((), t1, "T", "end of the analysis window"),
        "U": _var((), kin.U, v, "mean swimming speed U* over the last period (Eq. 3.47)"),
        "U_pca": _var((), kin.U_pca, v, "mean speed along the principal axis of R (PCA direction)"),
        "U_dataset": _var((), _scalar(ds, "U"), v, "mean speed U as reported by the run dataset (NaN: absent)"),
        "U_pca_dataset": _var((), _scalar(ds, "U_pca"), v, "PCA mean speed reported by the run dataset (NaN: absent)"),
        "e_S": _var("component", kin.e_S, "1", "swimming direction e_S over the last period (Eq. 3.46)"),
        "e_S_pca": _var("component", kin.e_S_pca, "1", "swimming direction from the principal axis of R"),
        "angle_eS_vs_pca": _var((), angle, "degree", "angle between e_S and the PCA direction"),
        "UT_max_abs": _var((), UT_max_abs, v, "max |e_T·dR/dt| over the last period"),
        "UT_mean": _var((), kinematics.time_average(t, kin.UT_t, t0, t1), v, "mean e_T·dR/dt over the last period"),
        "UT_max_abs_over_U": _var((), UT_max_abs / kin.U, "1", "max |e_T·dR/dt| over the last period / U*"),
        "uT_max_abs": _var((), float(np.max(np.abs(uT[snapshots]))), v, "max |e_T·u(s, t)| over both snapshots"),
    }
    coords = {
        "t": _var("t", t, "T", "time"),
        "s": _var("s", kin.s, "L0", "arc length"),
        "component": _var("component", list(COMPONENTS), "", "lab-frame component"),
        "snapshot": _var("snapshot", ["onset", "mid-period"], "", "snapshot within the last period"),
    }
    return xr.Dataset(data, coords=coords)


def field_maxima(ds: xr.Dataset) -> xr.Dataset:
    """Fig 3.6: max |·| and the count of non-finite values of κ̄, κ0, σ̄2, σ̄3 over (t, s), and the
    ratio max(σ̄2, σ̄3) / max(κ̄, κ0) (the strains are orders of magnitude below the curvature)."""
    fields = {name: ds[name].transpose("t", "s").values for name in KYMOGRAM_FIELDS}
    max_abs = [float(np.nanmax(np.abs(np.where(np.isfinite(f), f, np.nan)))) for f in fields.values()]
    bad = [int((~np.isfinite(f)).sum()) for f in fields.values()]
    maxima = dict(zip(KYMOGRAM_FIELDS, max_abs))
    curvature = max(maxima["kappa"], maxima["kappa0"])
    strain = max(maxima["sigma2"], maxima["sigma3"])
    return xr.Dataset(
        {
            "field_max_abs": _var("field", max_abs, "1", "max |field| over the run (curvatures in units of 1/L0)"),
            "field_non_finite": _var("field", bad, "1", "number of non-finite field values"),
            "max_strain_over_max_curvature": _var(
                (), strain / curvature if curvature else float("nan"), "1", "max(|σ2|, |σ3|) / max(|κ|, |κ0|) L0"
            ),
        },
        coords={"field": _var("field", list(KYMOGRAM_FIELDS), "", "kymogram field")},
    )


def energy_balance(ds: xr.Dataset, period: float = 1.0) -> tuple[xr.Dataset, list[str]]:
    """Fig 3.7: powers, the power-balance residual (Ẇ + Ḋ − V̇) / avg Ẇ over the run, and the
    energies W, D, ΔV accumulated from t = T − 1 with the energy-balance residual
    (W + D − ΔV) / W(T) (Eq. 3.98).  Returns (dataset, notes)."""
    notes = []
    t = ds["t"].values.astype(float)
    W_dot = ds["W_dot"].values.astype(float)
    D_dot = ds["D_I_dot"].values.astype(float) + ds["D_F_dot"].values.astype(float)
    V_dot = ds["V_dot"].values.astype(float)
    finite = np.isfinite(W_dot) & np.isfinite(D_dot) & np.isfinite(V_dot)
    n_bad = int((~finite).sum())
    if n_bad:
        notes.append(f"{n_bad} time samples with non-finite powers dropped")
    t, W_dot, D_dot, V_dot = t[finite], W_dot[finite], D_dot[finite], V_dot[finite]
    V = ds["V"].values.astype(float)[finite] if "V" in ds else None
    t0 = float(t[-1] - period)
    win = t >= t0 - WINDOW_ATOL
    mean_W_dot = kinematics.time_average(t, W_dot, t0, t[-1])
    resid_p = (W_dot + D_dot - V_dot) / mean_W_dot

    if "W_last" in ds:
        # accumulated by the solver at every time step: the residual is the scheme's, not the
        # quadrature error of integrating the coarser output samples
        tw = ds["t_last"].values.astype(float)
        W = ds["W_last"].values.astype(float)
        D = ds["D_I_last"].values.astype(float) + ds["D_F_last"].values.astype(float)
        dV = ds["V_change_last"].values.astype(float)
        dV_source = "solver, every time step"
    else:  # datasets without the solver's step-resolution energies: integrate the output samples
        tw = t[win]
        W = cumulative_trapezoid(W_dot[win], tw, initial=0.0)
        D = cumulative_trapezoid(D_dot[win], tw, initial=0.0)
        if V is not None and np.isfinite(V[win]).all():
            dV = V[win] - V[win][0]
            dV_source = "V"
        else:
            dV = cumulative_trapezoid(V_dot[win], tw, initial=0.0)
            dV_source = "integral of V_dot"
    resid_e = (W + D - dV) / W[-1]

    e = "1"  # energies and powers are dimensionless (thesis §3.4)
    data = {
        "W_dot": _var("t_power", W_dot, e, "actuation power dW/dt"),
        "D_dot": _var("t_power", D_dot, e, "dissipation rate dD/dt = dD_I/dt + dD_F/dt"),
        "V_dot": _var("t_power", V_dot, e, "rate of change of the elastic energy dV/dt"),
        "power_residual": _var("t_power", resid_p, "1", "power-balance residual (dW/dt + dD/dt - dV/dt) / avg dW/dt"),
        "mean_W_dot_last_period": _var((), mean_W_dot, e, "mean actuation power over the last period"),
        "power_residual_max": _var(
            (), float(np.max(np.abs(resid_p[win]))), "1", "max |power-balance residual| over the last period"
        ),
        "power_residual_max_after_first_period": _var(
            (),
            float(np.max(np.abs(resid_p[t >= t[0] + period]))),
            "1",
            "max |power-balance residual| after the first period",
        ),
        "W_t": _var("t_energy", W, e, "actuation work W(t) accumulated over the last period"),
        "D_t": _var("t_energy", D, e, "dissipated energy D(t) = D_I + D_F accumulated over the last period"),
        "V_change_t": _var("t_energy", dV, e, "elastic energy change ΔV(t) over the last period", source=dV_source),
        "energy_residual": _var("t_energy", resid_e, "1", "energy-balance residual (W + D - ΔV) / W(T) (Eq. 3.98)"),
        "energy_residual_max": _var(
            (), float(np.max(np.abs(resid_e))), "1", "max |energy-balance residual| over the last period"
        ),
        "energy_residual_final": _var((), float(resid_e[-1]), "1", "energy-balance residual at t = T"),
        "energy_window_start": _var((), t0, "T", "start T - 1 of the energy accumulation"),
        "W": _var((), float(W[-1]), e, "actuation work over the last period"),
        "D": _var((), float(D[-1]), e, "dissipated energy D_I + D_F over the last period (<= 0)"),
        "V_change": _var((), float(dV[-1]), e, "elastic energy change ΔV over the last period", source=dV_source),
        "V_change_relative": _var((), float(dV[-1] / W[-1]), "1", "ΔV / W over the last period"),
        "D_monotone_decreasing": _var(
            (),
            np.int8(np.all(np.diff(D) <= MONOTONE_RTOL * abs(D[-1]))),
            "1",
            "1 if D(t) never increases over the last period, else 0",
        ),
        "D_dot_max": _var((), float(np.max(D_dot)), e, "max dD/dt over the run (<= 0 expected)"),
        "n_non_finite_power_samples": _var((), n_bad, "1", "time samples with non-finite powers, dropped"),
    }
    for name in ("W", "D_I", "D_F", "V_change", "power_balance_error", "energy_balance_error"):
        data[f"{name}_dataset"] = _var((), _scalar(ds, name), e, f"{name} as reported by the run dataset (NaN: absent)")
    coords = {
        "t_power": _var("t_power", t, "T", "time (samples with finite powers)"),
        "t_energy": _var("t_energy", tw, "T", "time over the last period"),
    }
    return xr.Dataset(data, coords=coords, attrs={"delta_V_source": dV_source}), notes


def showcase_energy(inputs: Mapping[str, Any], options: dict) -> xr.Dataset:
    """Analysis ``showcase_energy``: everything Figs 3.5–3.7 and Video 3.1 show of the showcase run.

    Merges :func:`centroid_kinematics`, :func:`field_maxima` and :func:`energy_balance` of the
    cleaned run.  Attrs ``sample_notes`` and ``power_notes`` are JSON lists of what was dropped.
    """
    period = float(options.get("period", 1.0))
    ds, n_drop, notes = clean_showcase(inputs["showcase"])
    energy, power_notes = energy_balance(ds, period)
    out = xr.merge([centroid_kinematics(ds, period), field_maxima(ds), energy], combine_attrs="override")
    out["n_dropped_samples"] = _var((), n_drop, "1", "time samples with a non-finite centreline, dropped")
    out.attrs = {
        "delta_V_source": energy.attrs["delta_V_source"],
        "sample_notes": json.dumps(notes),
        "power_notes": json.dumps(notes + power_notes),
    }
    return out


# ----------------------------------------------------------------------------------------
# convergence (Figs 3.8, 3.10) and runtime (Fig 3.9)


def _coord(ds, name, default=None) -> np.ndarray:
    if name in ds.variables:
        return np.asarray(ds[name].values)
    if default is None:
        raise KeyError(f"convergence dataset lacks '{name}'")
    return np.full(ds.sizes["point"], default)


def _status_labels(ds) -> np.ndarray:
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
    measures the reference rather than the convergence.

    Returns plain numpy values keyed by the variable names of :func:`convergence`.
    """
    n_point = ds.sizes["point"]
    subset, has_flag = _subset_iterate(ds, iterate)
    failed = conv.failed_mask(ds)
    dt = _coord(ds, "dt").astype(float)
    N = _coord(ds, "N").astype(float)
    k = _coord(ds, "k").astype(int)
    all_k = sorted(set(k.tolist()))
    N_grid = sorted(set(N.tolist()))
    notes = [] if has_flag else ["dataset has no 'iterate' coordinate; all points used"]
    nan_k_q = np.full((len(all_k), len(QUANTITIES)), np.nan)
    out: dict[str, Any] = {
        "n_points": int(subset.sum()),
        "n_failed": int((failed & subset).sum()),
        "error": np.full((len(QUANTITIES), n_point), np.nan),
        "on_time_line": np.zeros(n_point, np.int8),
        "on_space_line": np.zeros(n_point, np.int8),
        "k_present": np.zeros(len(all_k), np.int8),
        "reference_point": -1,
        "reference_iterate": -1,
        "reference_R_final": np.full(2, np.nan),
        **{f"reference_{name}": np.nan for name in ("dt", "N", "k", "U", "W")},
        "N_max": np.nan,
        "dt_min": np.nan,
        "n_resolution_changed": 0,
        **{_fit_key("time", name): nan_k_q.copy() for name in _FIT_FIELDS},
        **{_fit_key("space", name): np.full(len(QUANTITIES), np.nan) for name in _FIT_FIELDS},
        "mean_time_slope": np.full(len(all_k), np.nan),
        "mean_space_slope": np.nan,
        "saturation": np.full(len(QUANTITIES), np.nan),
        "saturation_n_points": np.zeros(len(QUANTITIES), int),
        "bound_met_time_line": nan_k_q.copy(),
        "bound_met_space_line": np.full(len(N_grid), np.nan),
        "n_failed_time_line": 0,
        "n_failed_space_line": 0,
    }
    if subset.sum() == 0 or (~failed & subset).sum() == 0:
        out["notes"] = notes + ["no successful points for this iterate value"]
        return out

    try:
        ref = conv.select_reference(ds, iterate if has_flag else None)
    except ValueError as failure:  # the reference failed: no errors, but the runtime study still stands
        out["notes"] = notes + [str(failure)]
        return out
    ref_iter = int(bool(np.asarray(ds["iterate"].values)[ref])) if has_flag else -1
    if has_flag and ref_iter != int(bool(iterate)):
        notes.append(f"no reference with iterate={bool(iterate)}; using the iterate={bool(ref_iter)} reference (E42)")
    errs = conv.convergence_errors(ds, ref)
    ref_flag = np.zeros(n_point, dtype=bool)
    ref_flag[ref] = True
    if "is_reference" in ds.variables:
        ref_flag |= np.asarray(ds["is_reference"].values).astype(bool)
    n_changed = int((conv.resolution_changed(ds) & subset).sum())
    if n_changed:
        notes.append(f"{n_changed} points ran at another dt/N than requested (retry) and were dropped")
    out.update(
        reference_point=ref,
        reference_iterate=ref_iter,
        reference_dt=float(dt[ref]),
        reference_N=float(N[ref]),
        reference_k=float(k[ref]),
        reference_U=float(ds["U"].values[ref]),
        reference_W=float(ds["W"].values[ref]),
        reference_R_final=np.array([float(ds["R_final2"].values[ref]), float(ds["R_final3"].values[ref])]),
        n_resolution_changed=n_changed,
    )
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

    for q, m in enumerate(QUANTITIES):
        e = errs[f"eps_{m}"].values
        plateau_e, pooled_h, pooled_e = [], [], []
        for kk in ks:
            ki = all_k.index(kk)
            # time line: ε(Δt) at N_max
            sel = np.flatnonzero(lines["time"] & (k == kk) & ~failed)
            if len(sel):
                hs, es = dt[sel], e[sel]
                sat = conv.detect_saturation(hs, es, min_slope=min_slope)
                if sat.saturated:
                    plateau_e.extend(es[sat.plateau].tolist())
                for name, value in zip(_FIT_FIELDS, _fit_values(sat.fit)):
                    out[_fit_key("time", name)][ki, q] = value
                finite = np.isfinite(es)
                out["bound_met_time_line"][ki, q] = float(np.all(es[finite] <= bounds[m])) if finite.any() else np.nan
            # space line: ε(1/N) at Δt_min
            sel = np.flatnonzero(lines["space"] & (k == kk) & ~failed)
            if len(sel) and kk >= space_fit_min_k:
                hs, es = 1.0 / N[sel], e[sel]
                usable = hs >= REFERENCE_RESOLUTION_FACTOR * (1.0 / N[ref]) * (1 - 1e-9)
                if usable.sum() >= 2:
                    sat = conv.detect_saturation(hs[usable], es[usable], min_slope=min_slope)
                    if sat.fit is not None and sat.power_law.sum() >= 2:
                        pooled_h.extend(hs[usable][sat.power_law].tolist())
                        pooled_e.extend(es[usable][sat.power_law].tolist())
        if plateau_e:
            out["saturation"][q] = float(np.mean(plateau_e))
            out["saturation_n_points"][q] = len(plateau_e)
        for name, value in zip(_FIT_FIELDS, _fit_values(conv.fit_power_law(pooled_h, pooled_e))):
            out[_fit_key("space", name)][q] = value
    out["mean_time_slope"] = np.array([_mean_finite(row) for row in out["time_slope"]])
    out["mean_space_slope"] = _mean_finite(out["space_slope"])
    for i, nn in enumerate(N_grid):
        sel = lines["space"] & np.isclose(N, nn) & ~failed & (k >= 2)
        if sel.any():
            out["bound_met_space_line"][i] = float(
                all(np.all(errs[f"eps_{m}"].values[sel] <= bounds[m]) for m in QUANTITIES)
            )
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
    failed = conv.failed_mask(ds, variables=(RUNTIME_CLOCKS[clock],))
    dt = _coord(ds, "dt").astype(float)
    N = _coord(ds, "N").astype(int)
    k = _coord(ds, "k").astype(int)
    it = _coord(ds, "iterate", default=1).astype(bool)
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


#: units and long names of the variables of :func:`convergence`, with their dims
_CONVERGENCE_VARS = {
    "error": (
        ("iterate", "quantity", "point"),
        "1",
        "relative error against the reference of the point's iterate value (Eq. 3.99; NaN: failed)",
    ),
    "on_time_line": (("iterate", "point"), "1", "1 if the point is on the time line N = N_max"),
    "on_space_line": (("iterate", "point"), "1", "1 if the point is on the space line dt = dt_min"),
    "k_present": (("iterate", "k"), "1", "1 if BDF order k has non-reference points"),
    "n_points": (("iterate",), "1", "points with this iterate value"),
    "n_failed": (("iterate",), "1", "failed points with this iterate value"),
    "reference_point": (("iterate",), "1", "index along point of the reference run"),
    "reference_iterate": (("iterate",), "1", "iterate flag of the reference run (-1: dataset has none)"),
    "reference_dt": (("iterate",), "T", "time step of the reference run"),
    "reference_N": (("iterate",), "1", "number of nodes of the reference run"),
    "reference_k": (("iterate",), "1", "BDF order of the reference run"),
    "reference_U": (("iterate",), "L0 T-1", "mean speed U of the reference run"),
    "reference_W": (("iterate",), "1", "work W of the reference run"),
    "reference_R_final": (("iterate", "component"), "L0", "final centroid of the reference run"),
    "N_max": (("iterate",), "1", "N of the time line (finest N with at least two dt)"),
    "dt_min": (("iterate",), "T", "dt of the space line (finest dt with at least two N)"),
    "n_resolution_changed": (("iterate",), "1", "points run at another dt/N than requested (dropped)"),
    "time_slope": (("iterate", "k", "quantity"), "1", "slope of log error vs log dt on the time line"),
    "time_fit_prefactor": (("iterate", "k", "quantity"), "1", "prefactor C of error = C dt^slope"),
    "time_fit_n_points": (("iterate", "k", "quantity"), "1", "points in the time power-law fit"),
    "time_fit_h_min": (("iterate", "k", "quantity"), "T", "smallest dt in the time fit"),
    "time_fit_h_max": (("iterate", "k", "quantity"), "T", "largest dt in the time fit"),
    "time_fit_r2": (("iterate", "k", "quantity"), "1", "coefficient of determination of the time fit"),
    "mean_time_slope": (("iterate", "k"), "1", "mean over R, U, W of the time slopes of BDF order k"),
    "space_slope": (
        ("iterate", "quantity"),
        "1",
        "slope of log error vs log(1/N) on the space line, pooled over k >= space_fit_min_k",
    ),
    "space_fit_prefactor": (("iterate", "quantity"), "1", "prefactor C of error = C (1/N)^slope"),
    "space_fit_n_points": (("iterate", "quantity"), "1", "points in the pooled space fit"),
    "space_fit_h_min": (("iterate", "quantity"), "1", "smallest 1/N in the space fit"),
    "space_fit_h_max": (("iterate", "quantity"), "1", "largest 1/N in the space fit"),
    "space_fit_r2": (("iterate", "quantity"), "1", "coefficient of determination of the space fit"),
    "mean_space_slope": (("iterate",), "1", "mean over R, U, W of the space slopes"),
    "saturation": (("iterate", "quantity"), "1", "saturation level: mean error on the plateaus of the time lines"),
    "saturation_n_points": (("iterate", "quantity"), "1", "plateau points averaged into the saturation level"),
    "bound_met_time_line": (
        ("iterate", "k", "quantity"),
        "1",
        "1 if every finite error of the time line of k is within the bound, 0 if not",
    ),
    "bound_met_space_line": (
        ("iterate", "N_grid"),
        "1",
        "1 if every error at this N on the space line (k >= 2) is within its bound",
    ),
    "n_failed_time_line": (("iterate",), "1", "failed points on the time line"),
    "n_failed_space_line": (("iterate",), "1", "failed points on the space line"),
}


def convergence(inputs: Mapping[str, Any], options: dict) -> xr.Dataset:
    """Analysis ``convergence``: Figs 3.8 (iterate = 1), 3.10 (iterate = 0) and 3.9 (runtime).

    Dims: ``point`` (the sweep's points, coordinates ``dt``, ``N``, ``k``, ``point_iterate``,
    ``is_reference``), ``iterate`` = [1, 0], ``quantity`` = [R, U, W], ``k`` (BDF orders),
    ``N_grid`` (the N values), ``component`` = [e2, e3], ``status`` (status labels of the sweep).
    The variables of one iterate value are those of :func:`convergence_study`, the runtime ones
    those of :func:`runtime_study`; attr ``notes_iterate_<1|0>`` is a JSON list of notes.
    """
    ds = inputs["convergence"]
    if "point" not in ds.dims:
        raise ValueError("convergence dataset must have a 'point' dimension")
    bounds = {**DEFAULT_BOUNDS, **options.get("bounds", {})}
    min_slope = float(options.get("min_slope", 0.5))
    space_fit_min_k = int(options.get("space_fit_min_k", 2))
    studies = [convergence_study(ds, flag, bounds, min_slope, space_fit_min_k) for flag in (True, False)]
    data = {
        name: (dims, np.stack([np.asarray(study[name]) for study in studies]), {"units": units, "long_name": ln})
        for name, (dims, units, ln) in _CONVERGENCE_VARS.items()
    }

    statuses = _status_labels(ds) if "status" in ds.variables else np.array([], dtype=str)
    labels = sorted(set(statuses.tolist()))
    iterate = _coord(ds, "iterate", default=1).astype(bool)
    if "iterate" in ds.variables:
        subsets = [iterate == flag for flag in (True, False)]
    else:
        subsets = [np.ones(ds.sizes["point"], bool)] * 2
    data["status_count"] = (
        ("iterate", "status"),
        np.array([[int((statuses[sub] == lab).sum()) for lab in labels] for sub in subsets], dtype=int).reshape(
            2, len(labels)
        ),
        {"units": "1", "long_name": "points per status with this iterate value"},
    )
    data["status_count_all"] = (
        "status",
        np.array([int((statuses == lab).sum()) for lab in labels], dtype=int),
        {"units": "1", "long_name": "points per status over the whole sweep"},
    )
    data["bound"] = ("quantity", [bounds[m] for m in QUANTITIES], {"units": "1", "long_name": "error bound (§3.5.2)"})

    runtime = runtime_study(ds, float(options.get("T_sim", 5.0)))
    runtime_meta = {
        "runtime_failed": ("point", "1", "1 if the point has no usable runtime"),
        "wall_time": ("point", "s", f"runtime T_run of the run ({runtime['clock']} seconds)"),
        "T_sim": ("point", "T", "simulated time T_sim"),
        "time_per_step": ("point", "s", "runtime per time step T_run dt / T_sim"),
        "runtime_exponent": ("iterate", "1", "runtime exponent gamma of T_run ∝ dt^gamma (pooled over N, k)"),
        "median_time_per_step": ("iterate", "s", "median runtime per step"),
        "runtime_ratio_median": ((), "1", "median runtime ratio iterate / no iterate at matched (dt, N, k)"),
        "total_wall_time": ((), "s", f"total runtime of the successful runs ({runtime['clock']} seconds)"),
        "runtime_n_failed": ((), "1", "points without a usable runtime"),
    }
    for name, (dims, units, ln) in runtime_meta.items():
        data[name] = (dims, runtime[name], {"units": units, "long_name": ln})

    all_k = sorted(set(_coord(ds, "k").astype(int).tolist()))
    coords = {
        "iterate": (
            "iterate",
            [1, 0],
            {"units": "1", "long_name": "Picard iteration (1: on, Fig 3.8; 0: off, Fig 3.10)"},
        ),
        "quantity": ("quantity", list(QUANTITIES), {"units": "", "long_name": "compared quantity (R, U, W)"}),
        "k": ("k", all_k, {"units": "1", "long_name": "BDF order"}),
        "N_grid": (
            "N_grid",
            sorted(set(_coord(ds, "N").astype(float).tolist())),
            {"units": "1", "long_name": "number of nodes N"},
        ),
        "component": ("component", list(COMPONENTS), {"units": "", "long_name": "lab-frame component"}),
        "status": ("status", labels, {"units": "", "long_name": "status label of the sweep"}),
        "dt": ("point", _coord(ds, "dt").astype(float), {"units": "T", "long_name": "time step"}),
        "N": ("point", _coord(ds, "N").astype(int), {"units": "1", "long_name": "number of nodes"}),
        "k_point": ("point", _coord(ds, "k").astype(int), {"units": "1", "long_name": "BDF order of the run"}),
        "point_iterate": (
            "point",
            iterate.astype(np.int8),
            {"units": "1", "long_name": "Picard iteration of the run (1: on; all 1 without the flag)"},
        ),
        "failed": (
            "point",
            conv.failed_mask(ds).astype(np.int8),
            {"units": "1", "long_name": "1 if the point has no usable result for the errors"},
        ),
    }
    attrs = {
        "has_iterate_flag": int("iterate" in ds.variables),
        "runtime_clock": runtime["clock"],
        **{f"notes_iterate_{flag}": json.dumps(study["notes"]) for flag, study in zip((1, 0), studies)},
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)
