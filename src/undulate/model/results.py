"""Simulation results: fields, powers, last-period scalars, and their xarray form."""

from __future__ import annotations

from typing import Any

import numpy as np
import xarray as xr
from scipy.integrate import cumulative_trapezoid

from . import kinematics
from .actuation import preferred_curvature
from .parameters import NUMERICS_VERSION, Parameters

__all__ = ["SimulationResult", "SimulationFailure", "SCALAR_KEYS", "last_period_speed"]

SCALAR_KEYS = (
    "U", "U_signed", "U_pca", "W", "D_I", "D_F", "V_change", "R_final2", "R_final3",
    "power_balance_error", "energy_balance_error", "wall_time_s", "retries", "dt_used", "N_used",
    "status", "message", "t_reached",
)

_FIELD_META = {
    "r2": ("1", "centreline position, e2 component r2 / L0"),
    "r3": ("1", "centreline position, e3 component r3 / L0"),
    "theta": ("rad", "frame angle θ about e1"),
    "kappa": ("1", "body curvature κ̄1 L0"),
    "kappa0": ("1", "preferred curvature κ0 L0"),
    "sigma2": ("1", "shear strain σ̄2"),
    "sigma3": ("1", "stretch strain σ̄3"),
    "u2": ("1", "centreline velocity, e2 component u2 T / L0"),
    "u3": ("1", "centreline velocity, e3 component u3 T / L0"),
    "omega": ("1", "angular velocity ω1 T"),
}
_SERIES_META = {
    "R2": ("1", "centroid, e2 component R2 / L0 (Eq. 3.44)"),
    "R3": ("1", "centroid, e3 component R3 / L0 (Eq. 3.44)"),
    "W_dot": ("1", "actuation power Ẇ* (Eq. 3.72)"),
    "D_I_dot": ("1", "internal dissipation rate Ḋ*_I (Eq. 3.70)"),
    "D_F_dot": ("1", "fluid dissipation rate Ḋ*_F (Eq. 3.71)"),
    "V_dot": ("1", "rate of elastic energy V̇* (Eq. 3.69)"),
    "V": ("1", "elastic potential energy V* (Eq. 3.69)"),
    "power_balance": ("1", "power balance residual V̇* − Ẇ* − Ḋ*_I − Ḋ*_F (Eq. 3.36)"),
}
_LAST_PERIOD_META = {
    "W_last": ("1", "actuation work W*(T − 1, t) accumulated at every time step (Eq. 3.98)"),
    "D_I_last": ("1", "internal dissipation D*_I(T − 1, t) accumulated at every time step"),
    "D_F_last": ("1", "fluid dissipation D*_F(T − 1, t) accumulated at every time step"),
    "V_change_last": ("1", "elastic energy change V*(t) − V*(T − 1)"),
}
_SCALAR_META = {
    "U": ("1", "mean swimming speed U* over the last period (Eq. 3.76, e_S from Eq. 3.46)"),
    "U_signed": ("1", "U* signed: positive when swimming towards the head"),
    "U_pca": ("1", "U* along the first principal axis of the last-period centroid path (thesis code, E13)"),
    "W": ("1", "actuation work W* over the last period (Eq. 3.73)"),
    "D_I": ("1", "internal dissipated energy D*_I over the last period (Eq. 3.73)"),
    "D_F": ("1", "fluid dissipated energy D*_F over the last period (Eq. 3.73)"),
    "V_change": ("1", "change of elastic energy V*(T) − V*(T − 1)"),
    "R_final2": ("1", "final centroid, e2 component"),
    "R_final3": ("1", "final centroid, e3 component"),
    "power_balance_error": ("1", "max |V̇ − Ẇ − Ḋ| over the last period / mean Ẇ (W* over one period)"),
    "energy_balance_error": ("1", "|W + D_I + D_F − ΔV| / W over the last period (Eq. 3.37)"),
    "wall_time_s": ("s", "wall-clock time per simulation"),
    "retries": ("1", "number of automatic retries with a smaller time step"),
    "dt_used": ("1", "time step Δt / T actually used"),
    "N_used": ("1", "number of nodes actually used"),
    "t_reached": ("1", "simulated time reached t / T"),
}


def last_period_speed(t: np.ndarray, R: np.ndarray, head_direction: np.ndarray) -> dict[str, float]:
    """U* (Eq. 3.76 with e_S of Eq. 3.46), its signed version and the PCA variant (E13).

    ``t``, ``R`` cover the last period only (R has shape (len(t), 2)); the sign is
    positive when the net displacement points along ``head_direction``.
    """
    period = float(t[-1] - t[0])
    dR = R[-1] - R[0]
    if not np.any(dR):
        return {"U": 0.0, "U_signed": 0.0, "U_pca": 0.0}
    e_S = kinematics.swimming_direction(t, R, t0=float(t[0]), period=period)
    U = float(np.dot(dR, e_S)) / period  # = ∫ ∂tR·e_S dt / T
    sign = 1.0 if np.dot(dR, head_direction) >= 0 else -1.0
    e_pca = kinematics.swimming_direction_pca(t, R, t0=float(t[0]), period=period)
    U_pca = kinematics.time_average(t, kinematics.time_derivative(t, R) @ e_pca, float(t[0]), float(t[-1]))
    return {"U": U, "U_signed": sign * U, "U_pca": U_pca}


#: Energies below this are round-off of a rod at rest (energies are O(1e-4 … 1e4) otherwise).
ROUNDOFF_ENERGY = 1e-14


def _relative(error: float, *scales: float) -> float:
    """|error| relative to the largest of ``scales`` (W normally); 0 for a motionless rod."""
    scale = max(abs(x) for x in scales)
    return float(abs(error) / scale) if scale > ROUNDOFF_ENERGY else 0.0


def _edges_to_nodes(x: np.ndarray) -> np.ndarray:
    """Interior nodes take the mean of their two edges; end nodes their one edge."""
    inner = 0.5 * (x[..., 1:] + x[..., :-1])
    return np.concatenate([x[..., :1], inner, x[..., -1:]], axis=-1)


class SimulationResult:
    """A finished simulation: sampled fields, powers, and last-period scalars."""

    status: str = "ok"
    message: str = ""
    last_period: dict | None = None

    def __init__(self, params: Parameters, t: np.ndarray, s: np.ndarray, fields: dict[str, np.ndarray],
                 series: dict[str, np.ndarray], scalars: dict[str, float], wall_time: float, retries: int):
        self.params = params
        self.requested = params
        self.t, self.s = t, s
        self.fields, self.series = fields, series
        self._scalars = scalars
        self.wall_time, self.retries = wall_time, retries

    @property
    def U(self) -> float:
        return self._scalars["U"]

    @property
    def W(self) -> float:
        return self._scalars["W"]

    @property
    def energy_balance_error(self) -> float:
        return self._scalars["energy_balance_error"]

    @classmethod
    def from_raw(cls, params: Parameters, integ, raw: dict, i: int, wall_time: float, retries: int):
        N, every, dt = integ.N, raw["every"], integ.dt
        n_out = raw["q"].shape[0]
        t = np.arange(n_out) * every * dt
        s = integ.s_node
        q = raw["q"][:, i]
        qd = raw["q_dot"][:, i]
        r = np.stack([q[:, 0::3], q[:, 1::3]], axis=-1)
        theta = q[:, 2:-1:3]
        kappa = np.zeros((n_out, N))
        kappa[:, 1:-1] = np.diff(theta, axis=1) / integ.mesh.h_dual
        fields = {
            "r2": r[..., 0], "r3": r[..., 1],
            "theta": _edges_to_nodes(theta),
            "kappa": kappa,
            "kappa0": preferred_curvature(params, s, t),
            "sigma2": _edges_to_nodes(raw["sigma2"][:, i]),
            "sigma3": _edges_to_nodes(raw["sigma3"][:, i]),
            "u2": qd[:, 0::3], "u3": qd[:, 1::3],
            "omega": _edges_to_nodes(qd[:, 2:-1:3]),
        }
        R = kinematics.centroid(r[..., 0], r[..., 1], s)
        w_dot, d_int, d_fluid, energy, v_dot = (raw["powers"][j, :, i] for j in range(5))
        balance = v_dot - w_dot - d_int - d_fluid
        sample = slice(0, None, every)
        series = {
            "R2": R[:, 0], "R3": R[:, 1],
            "W_dot": w_dot[sample], "D_I_dot": d_int[sample], "D_F_dot": d_fluid[sample],
            "V_dot": v_dot[sample], "V": energy[sample], "power_balance": balance[sample],
        }
        # last period t ∈ [T − 1, T], integrated at every step (Eq. 3.73)
        n_steps = raw["n_steps"]
        first = n_steps - int(round(1.0 / dt))
        window = slice(first, n_steps + 1)
        t_steps = np.arange(first, n_steps + 1) * dt
        # energies accumulated since T − 1 at every step (Eq. 3.98); their final values are W, D_I, D_F
        accumulated = {name: cumulative_trapezoid(rate[window], dx=dt, initial=0.0)
                       for name, rate in (("W_last", w_dot), ("D_I_last", d_int), ("D_F_last", d_fluid))}
        W, D_I, D_F = (float(accumulated[name][-1]) for name in ("W_last", "D_I_last", "D_F_last"))
        dV = float(energy[n_steps] - energy[first])
        every_last = np.arange(0, n_steps - first + 1, every)
        last_period = {name: values[every_last] for name, values in accumulated.items()}
        last_period["V_change_last"] = energy[window][every_last] - energy[first]
        last_period["t_last"] = t_steps[every_last]
        out_first = int(round((params.T - 1.0) / params.dt_report))
        head = np.mean(r[out_first:, 0, :] - r[out_first:, -1, :], axis=0)
        speeds = last_period_speed(t[out_first:], R[out_first:], head)
        scalars = {
            **speeds, "W": W, "D_I": D_I, "D_F": D_F, "V_change": dV,
            "R_final2": float(R[-1, 0]), "R_final3": float(R[-1, 1]),
            "power_balance_error": _relative(np.max(np.abs(balance[window])), W, D_I, D_F),
            "energy_balance_error": _relative(W + D_I + D_F - dV, W, D_I, D_F, dV),
            "wall_time_s": wall_time, "retries": retries, "dt_used": params.dt, "N_used": params.N,
            "t_reached": float(params.T),
        }
        result = cls(params, t, s, fields, series, scalars, wall_time, retries)
        result.last_period = last_period
        return result

    def scalars(self) -> dict[str, Any]:
        out = dict(self._scalars)
        out["status"] = self.status
        out["message"] = self.message
        return out

    def to_dataset(self, fields: bool = True) -> xr.Dataset:
        """The result as an xarray Dataset; ``fields=False`` keeps only the 0-d scalars (cheap)."""
        if not fields:
            data = {name: ((), value, dict(zip(("units", "long_name"), _SCALAR_META[name])))
                    for name, value in self._scalars.items()}
            ds = xr.Dataset(data)
            ds.attrs.update(_provenance(self.requested, self.params, self.status, self.message))
            return ds
        coords = {
            "t": ("t", self.t, {"units": "1", "long_name": "time t / T"}),
            "s": ("s", self.s, {"units": "1", "long_name": "arc length s / L0 (head at 0)"}),
        }
        data = {}
        for name, values in self.fields.items():
            units, long_name = _FIELD_META[name]
            data[name] = (("t", "s"), values, {"units": units, "long_name": long_name})
        for name, values in self.series.items():
            units, long_name = _SERIES_META[name]
            data[name] = (("t",), values, {"units": units, "long_name": long_name})
        for name, value in self._scalars.items():
            units, long_name = _SCALAR_META[name]
            data[name] = ((), value, {"units": units, "long_name": long_name})
        if self.last_period:
            coords["t_last"] = ("t_last", self.last_period["t_last"],
                                {"units": "1", "long_name": "time t / T within the last period"})
            for name, (units, long_name) in _LAST_PERIOD_META.items():
                data[name] = (("t_last",), self.last_period[name], {"units": units, "long_name": long_name})
        ds = xr.Dataset(data, coords=coords)
        ds.attrs.update(_provenance(self.requested, self.params, self.status, self.message))
        return ds


class SimulationFailure:
    """A simulation that diverged or failed; carries its parameters and the time reached."""

    def __init__(self, params: Parameters, status: str, message: str, t_reached: float,
                 wall_time: float = float("nan"), retries: int = 0):
        self.params = params
        self.status = status
        self.message = message
        self.t_reached = t_reached
        self.wall_time = wall_time
        self.retries = retries

    def scalars(self) -> dict[str, Any]:
        out: dict[str, Any] = {key: float("nan") for key in SCALAR_KEYS}
        out.update(status=self.status, message=self.message, t_reached=self.t_reached,
                   wall_time_s=self.wall_time, retries=self.retries, dt_used=self.params.dt,
                   N_used=self.params.N)
        return out

    def to_dataset(self) -> xr.Dataset:
        data = {}
        for name, value in self.scalars().items():
            if name in ("status", "message"):
                continue
            units, long_name = _SCALAR_META[name]
            data[name] = ((), value, {"units": units, "long_name": long_name})
        ds = xr.Dataset(data)
        ds.attrs.update(_provenance(self.params, self.params, self.status, self.message))
        ds.attrs["t_reached"] = self.t_reached
        return ds


def _provenance(requested: Parameters, used: Parameters, status: str, message: str) -> dict[str, Any]:
    from .. import __version__

    attrs: dict[str, Any] = {}
    for key, value in requested.to_dict().items():
        attrs[key] = int(value) if isinstance(value, bool) else value
    for key in ("dt", "dt_report", "iterate", "max_newton"):
        value = getattr(used, key)
        attrs[f"{key}_used"] = int(value) if isinstance(value, bool) else value
    attrs.update(undulate_version=__version__, numerics_version=NUMERICS_VERSION, status=status, message=message,
                 title="undulate simulation of a planar viscoelastic Cosserat rod in RFT fluid")
    return attrs
