"""One run's motion and energy budget (thesis §3.5.1, Figs 3.5–3.7, Video 3.1).

* :func:`clean_showcase` drops the time samples with a non-finite centreline (and says which);
* :func:`centroid_kinematics`: centroid, swimming direction and speed U (Eqs. 3.44–3.47);
* :func:`field_maxima`: the largest strains and curvatures along the body;
* :func:`energy_balance`: the power balance Ẇ + Ḋ − V̇ and the energy balance W + D − ΔV over the
  last period (Eq. 3.98), from the solver's step-resolution energies when the run stores them.

The product that merges them is :func:`undulate.analysis.products.chapter3.showcase_energy`; its
input contract is described there.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from ..model import kinematics
from ..model.quadrature import cumulative_trapezoid
from ..model.results import usable as status_usable

__all__ = ["clean_showcase", "centroid_kinematics", "field_maxima", "energy_balance", "COMPONENTS", "KYMOGRAM_FIELDS"]

#: lab-frame components of the centroid and velocities
COMPONENTS = ("e2", "e3")
#: the (t, s) fields whose maxima Fig 3.7 reports
KYMOGRAM_FIELDS = ("kappa", "kappa0", "sigma2", "sigma3")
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


def _energies_last_period(ds: xr.Dataset, t, W_dot, D_dot, V_dot, V, win) -> tuple:
    """(t, W, D, ΔV, where ΔV comes from) accumulated over the last period (the window ``win`` of ``t``)."""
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
        W = cumulative_trapezoid(W_dot[win], tw)
        D = cumulative_trapezoid(D_dot[win], tw)
        if V is not None and np.isfinite(V[win]).all():
            dV = V[win] - V[win][0]
            dV_source = "V"
        else:
            dV = cumulative_trapezoid(V_dot[win], tw)
            dV_source = "integral of V_dot"
    return tw, W, D, dV, dV_source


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

    tw, W, D, dV, dV_source = _energies_last_period(ds, t, W_dot, D_dot, V_dot, V, win)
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
