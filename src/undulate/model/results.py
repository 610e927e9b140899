"""Simulation results: fields, powers, last-period scalars, and their xarray form."""

from __future__ import annotations

import enum
import sys
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from . import kinematics
from .energetics import last_period_energies, relative_error
from .parameters import NUMERICS_VERSION, Parameters

if TYPE_CHECKING:  # annotations only; xarray is imported where a Dataset is made
    import xarray as xr

__all__ = [
    "RunRecord",
    "SimulationResult",
    "SimulationFailure",
    "SCALAR_KEYS",
    "SCALAR_META",
    "VARIABLE_META",
    "COORD_META",
    "last_period_speed",
    "Status",
    "USABLE",
    "FAILED",
    "USABLE_CODES",
    "STATUS_FLAG_VALUES",
    "STATUS_FLAG_MEANINGS",
    "status_attrs",
    "usable",
]


class Status(enum.IntEnum):
    """The one status vocabulary of a point: its name (``Status.OK.label == "ok"``) and its code.

    The codes are what sweep aggregates store (int8 variable ``status`` with CF ``flag_values`` and
    ``flag_meanings`` from :func:`status_attrs`); names are what point records and single-run
    datasets carry.  ``missing`` (no result yet) and ``absent`` (a cell no sub-grid holds) exist only
    in aggregates.  The codes are pinned by a test: files already written depend on them.
    """

    OK = 0
    RETRIED = 1  # ok after a retry with a smaller time step (``dt_used`` records it)
    DIVERGED = 2
    FAILED = 3
    MISSING = 4
    ABSENT = 5

    @property
    def label(self) -> str:
        return self.name.lower()

    @classmethod
    def of(cls, value: Any) -> "Status":
        """The status named or numbered by ``value`` (a name, a code or a Status); ValueError otherwise."""
        if isinstance(value, cls):
            return value
        if isinstance(value, bytes):
            value = value.decode()
        if isinstance(value, str):
            try:
                return cls[value.strip().upper()]
            except KeyError:
                raise ValueError(f"unknown point status {value!r}; known: {[s.label for s in cls]}") from None
        return cls(int(value))


#: statuses whose point has a valid result
USABLE = frozenset({Status.OK, Status.RETRIED})
#: statuses of a point that was simulated and did not give a result
FAILED = frozenset({Status.DIVERGED, Status.FAILED})
USABLE_CODES = tuple(sorted(int(s) for s in USABLE))
STATUS_FLAG_VALUES = tuple(int(s) for s in Status)
STATUS_FLAG_MEANINGS = " ".join(s.label for s in Status)


def status_attrs() -> dict[str, Any]:
    """CF attributes of an aggregate's int8 ``status`` variable."""
    return {
        "long_name": "simulation status of the sweep point",
        "flag_values": np.array(STATUS_FLAG_VALUES, dtype=np.int8),
        "flag_meanings": STATUS_FLAG_MEANINGS,
    }


def _usable_values(values: Any, attrs: Any = None) -> np.ndarray:
    values = np.asarray(values)
    if values.dtype.kind in "USO":
        names = {s.label for s in USABLE}
        flat = [(v.decode() if isinstance(v, bytes) else str(v)).strip().lower() in names for v in values.ravel()]
        return np.array(flat, dtype=bool).reshape(values.shape)
    codes = list(USABLE_CODES)
    meanings, flags = (attrs or {}).get("flag_meanings"), (attrs or {}).get("flag_values")
    if meanings is not None and flags is not None:  # a file says what its codes mean: read by name
        names = {s.label for s in USABLE}
        codes = [int(v) for v, name in zip(np.atleast_1d(flags), str(meanings).split()) if name in names]
    return np.isin(values, codes)


def usable(obj: Any) -> Any:
    """Whether a point (or each point) has a valid result, read by status name.

    ``obj`` is a Dataset (its ``status`` variable, codes or names, as a bool DataArray; else its
    ``status`` attribute as a bool; neither: True, since nothing says it failed), a DataArray of
    statuses, an array of codes/names, or one name/code/Status.
    """
    # xarray is imported where a Dataset is made: every Snakemake parse imports this module (0.3 s with
    # xarray and pandas), and an object can only be a Dataset once xarray is loaded
    xr = sys.modules.get("xarray")
    if xr is not None and isinstance(obj, xr.Dataset):
        if "status" in obj.variables:
            return usable(obj["status"])
        return usable(obj.attrs["status"]) if "status" in obj.attrs else True
    if xr is not None and isinstance(obj, xr.DataArray):
        return obj.copy(data=_usable_values(obj.values, obj.attrs)).astype(bool).rename("usable")
    if isinstance(obj, (str, bytes, int, np.integer, Status)):
        try:
            return Status.of(obj) in USABLE
        except ValueError:
            return False
    return _usable_values(obj)


SCALAR_KEYS = (
    "U",
    "U_signed",
    "U_pca",
    "W",
    "D_I",
    "D_F",
    "V_change",
    "R_final2",
    "R_final3",
    "power_balance_error",
    "energy_balance_error",
    "wall_time_s",
    "retries",
    "dt_used",
    "N_used",
    "status",
    "message",
    "t_reached",
    "newton_per_step",
    "cpu_time_s",
)


@dataclass(frozen=True)
class RunRecord:
    """What the solver hands over for one finished system: states at the output samples, step
    powers and diagnostics, with the mesh it used (no solver internals)."""

    params: Parameters
    s: np.ndarray  # node positions (N,)
    h_dual: np.ndarray  # dual cell lengths of the interior nodes (N − 2,), for κ = Δθ / h
    q: np.ndarray  # (n_out, 3N) interleaved (r2, r3, θ) per node; the last θ slot is padding
    q_dot: np.ndarray  # (n_out, 3N) time derivatives
    sigma2: np.ndarray  # (n_out, N − 1) shear strain on the edges
    sigma3: np.ndarray  # (n_out, N − 1) stretch strain on the edges
    powers: np.ndarray  # (5, n_steps + 1) rows energetics.POWER_ROWS at every step
    n_steps: int
    every: int  # output samples every `every` steps
    newton_per_step: float  # linear solves per time step of this system (1 = one Newton step)
    wall_time: float
    retries: int
    cpu_time: float = float("nan")  # CPU seconds of this process spent on this system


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
    "cpu_time_s": ("s", "CPU time of the simulating process per simulation (independent of the machine's load)"),
    "retries": ("1", "number of automatic retries with a smaller time step"),
    "dt_used": ("1", "time step Δt / T actually used"),
    "N_used": ("1", "number of nodes actually used"),
    "t_reached": ("1", "simulated time reached t / T"),
    "newton_per_step": ("1", "linear solves per time step (Newton iterations; 1 = one linearised step)"),
}
#: public (units, long_name) of every scalar, the one table the pipeline labels aggregates with
SCALAR_META = dict(_SCALAR_META)
#: (units, long_name) of every field, time series and last-period variable of the single-run dataset
VARIABLE_META = {**_FIELD_META, **_SERIES_META, **_LAST_PERIOD_META}
#: (units, long_name) of the single-run dataset's coordinates
COORD_META = {
    "t": ("1", "time t / T"),
    "s": ("1", "arc length s / L0 (head at 0)"),
    "t_last": ("1", "time t / T within the last period"),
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


class LazyFields(Mapping):
    """The (t, s) fields of a run, each computed from the state history the first time it is read.

    A sweep that stores three of the ten fields (most store r2, r3, kappa) does not pay for the other
    seven: at the default numerics building all ten (κ0 from the wave, edge-to-node means) cost about
    as much as a quarter of the simulation.  A field, once computed, is kept.
    """

    def __init__(self, makers: Mapping[str, Callable[[], np.ndarray]]):
        self._makers = dict(makers)
        self._values: dict[str, np.ndarray] = {}

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self._values:
            self._values[name] = self._makers[name]()
        return self._values[name]

    def __contains__(self, name: object) -> bool:  # Mapping's default would compute the field
        return name in self._makers

    def __iter__(self) -> Iterator[str]:
        return iter(self._makers)

    def __len__(self) -> int:
        return len(self._makers)

    def __reduce__(self):  # pickles (e.g. to another process) as the plain dict of every field
        return (dict, ({name: self[name] for name in self._makers},))


def _edges_to_nodes(x: np.ndarray) -> np.ndarray:
    """Interior nodes take the mean of their two edges; end nodes their one edge."""
    inner = 0.5 * (x[..., 1:] + x[..., :-1])
    return np.concatenate([x[..., :1], inner, x[..., -1:]], axis=-1)


class SimulationResult:
    """A finished simulation: sampled fields, powers, and last-period scalars."""

    status: str = "ok"
    message: str = ""
    last_period: dict | None = None

    def __init__(
        self,
        params: Parameters,
        t: np.ndarray,
        s: np.ndarray,
        fields: Mapping[str, np.ndarray],
        series: dict[str, np.ndarray],
        scalars: dict[str, float],
        wall_time: float,
        retries: int,
    ):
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
    def from_record(cls, rec: RunRecord) -> "SimulationResult":
        params, s = rec.params, rec.s
        N, n_out = len(s), rec.q.shape[0]
        t = np.arange(n_out) * rec.every * params.dt
        q, qd = rec.q, rec.q_dot
        r2, r3 = q[:, 0::3], q[:, 1::3]  # views of the state, not a stacked (n_out, N, 2) copy
        theta = q[:, 2:-1:3]

        def curvature() -> np.ndarray:  # Eq. 3.22 on the dual mesh; zero at the free ends
            kappa = np.zeros((n_out, N))
            kappa[:, 1:-1] = np.diff(theta, axis=1) / rec.h_dual
            return kappa

        fields = LazyFields(
            {
                "r2": lambda: r2,
                "r3": lambda: r3,
                "theta": lambda: _edges_to_nodes(theta),
                "kappa": curvature,
                "kappa0": lambda: _preferred_curvature(params, s, t),
                "sigma2": lambda: _edges_to_nodes(rec.sigma2),
                "sigma3": lambda: _edges_to_nodes(rec.sigma3),
                "u2": lambda: qd[:, 0::3],
                "u3": lambda: qd[:, 1::3],
                "omega": lambda: _edges_to_nodes(qd[:, 2:-1:3]),
            }
        )
        R = kinematics.centroid(r2, r3, s)
        w_dot, d_int, d_fluid, energy, v_dot = rec.powers
        sample = slice(0, None, rec.every)
        series = {
            "R2": R[:, 0],
            "R3": R[:, 1],
            "W_dot": w_dot[sample],
            "D_I_dot": d_int[sample],
            "D_F_dot": d_fluid[sample],
            "V_dot": v_dot[sample],
            "V": energy[sample],
            "power_balance": (v_dot - w_dot - d_int - d_fluid)[sample],
        }
        en = last_period_energies(rec.powers, rec.n_steps, params.dt, rec.every)
        out_first = int(round((params.T - 1.0) / params.dt_report))
        head = np.mean(
            np.stack([r2[out_first:, 0] - r2[out_first:, -1], r3[out_first:, 0] - r3[out_first:, -1]], axis=-1), axis=0
        )
        speeds = last_period_speed(t[out_first:], R[out_first:], head)
        scalars = {
            **speeds,
            "W": en.W,
            "D_I": en.D_I,
            "D_F": en.D_F,
            "V_change": en.V_change,
            "R_final2": float(R[-1, 0]),
            "R_final3": float(R[-1, 1]),
            "power_balance_error": relative_error(en.power_balance_max, en.W, en.D_I, en.D_F),
            "energy_balance_error": relative_error(
                en.W + en.D_I + en.D_F - en.V_change, en.W, en.D_I, en.D_F, en.V_change
            ),
            "wall_time_s": rec.wall_time,
            "retries": rec.retries,
            "dt_used": params.dt,
            "N_used": params.N,
            "t_reached": float(params.T),
            "newton_per_step": rec.newton_per_step,
            "cpu_time_s": rec.cpu_time,
        }
        result = cls(params, t, s, fields, series, scalars, rec.wall_time, rec.retries)
        result.last_period = {**en.accumulated, "t_last": en.t_last}
        return result

    def scalars(self) -> dict[str, Any]:
        out = dict(self._scalars)
        out["status"] = self.status
        out["message"] = self.message
        return out

    def to_dataset(self, fields: bool = True) -> xr.Dataset:
        """The result as an xarray Dataset; ``fields=False`` keeps only the 0-d scalars (cheap)."""
        import xarray as xr

        if not fields:
            data = {
                name: ((), value, dict(zip(("units", "long_name"), _SCALAR_META[name])))
                for name, value in self._scalars.items()
            }
            ds = xr.Dataset(data)
            ds.attrs.update(_provenance(self.requested, self.params, self.status, self.message))
            return ds
        coords = {
            "t": ("t", self.t, dict(zip(("units", "long_name"), COORD_META["t"]))),
            "s": ("s", self.s, dict(zip(("units", "long_name"), COORD_META["s"]))),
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
            coords["t_last"] = (
                "t_last",
                self.last_period["t_last"],
                dict(zip(("units", "long_name"), COORD_META["t_last"])),
            )
            for name, (units, long_name) in _LAST_PERIOD_META.items():
                data[name] = (("t_last",), self.last_period[name], {"units": units, "long_name": long_name})
        ds = xr.Dataset(data, coords=coords)
        ds.attrs.update(_provenance(self.requested, self.params, self.status, self.message))
        return ds


class SimulationFailure:
    """A simulation that diverged or failed; carries its parameters and the time reached."""

    def __init__(
        self,
        params: Parameters,
        status: str,
        message: str,
        t_reached: float,
        wall_time: float = float("nan"),
        retries: int = 0,
        cpu_time: float = float("nan"),
    ):
        self.params = params
        self.status = status
        self.message = message
        self.t_reached = t_reached
        self.wall_time = wall_time
        self.retries = retries
        self.cpu_time = cpu_time

    def scalars(self) -> dict[str, Any]:
        out: dict[str, Any] = {key: float("nan") for key in SCALAR_KEYS}
        out.update(
            status=self.status,
            message=self.message,
            t_reached=self.t_reached,
            wall_time_s=self.wall_time,
            cpu_time_s=self.cpu_time,
            retries=self.retries,
            dt_used=self.params.dt,
            N_used=self.params.N,
        )
        return out

    def to_dataset(self) -> xr.Dataset:
        import xarray as xr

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
    attrs.update(
        undulate_version=__version__,
        numerics_version=NUMERICS_VERSION,
        status=status,
        message=message,
        title="undulate simulation of a planar viscoelastic Cosserat rod in RFT fluid",
    )
    return attrs


def _preferred_curvature(params, s, t) -> np.ndarray:
    """κ0(s, t) of the run (Eqs. 3.68, 3.82), imported when a reader asks for it: the actuation module is
    compiled code, and loading it (numba and its cached kernels, about 2 CPU-s) is wasted on the jobs
    that only read results (analyses, figures)."""
    from .actuation import preferred_curvature

    return preferred_curvature(params, s, t)
