"""Validated, immutable parameter sets for the planar undulation experiment.

A :class:`Parameters` object holds everything the solver needs in dimensionless
form (thesis Tab. 4.2), the gait, the actuation masks and the numerics.  Physical
parameters (E, ξ, µ, f, L0, R, Poisson ratio) may be given instead of a, b, g,
Kc, K∥ and p; they are converted with thesis Eqs. 3.27, 3.30, 3.56, 3.57, 3.62
and kept in ``physical`` for provenance.

Build parameter sets with :func:`make_parameters`; it rejects unknown keys,
non-finite or out-of-range values and contradictory inputs with a
:class:`ParameterError` that names the offending parameter.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

__all__ = [
    "ParameterError",
    "Parameters",
    "PhysicalParameters",
    "PRESETS",
    "make_parameters",
    "parameter_names",
    "NUMERICS_VERSION",
    "parameter_kind",
    "output_bytes",
    "run_cost",
]

#: Bumped whenever a change to the discretisation changes results; part of every
#: sweep point's identity so that cached results are invalidated exactly then.
NUMERICS_VERSION = "1"


class ParameterError(ValueError):
    """A parameter is unknown, non-finite, out of range or contradicts another."""

    def __init__(self, name: str, message: str):
        self.name = name
        super().__init__(f"parameter '{name}': {message}")


@dataclass(frozen=True)
class PhysicalParameters:
    """Physical parameters in SI units (thesis Tab. 6.1)."""

    E: float = 1.21e5  # Young's modulus [Pa]
    xi: float = 1e-2  # relative damping ξ = η/E [s]
    mu: float = 1e-3  # fluid viscosity [Pa s]
    f: float = 1.0  # undulation frequency [Hz]
    L0: float = 1130e-6  # body length [m]
    R: float = 32e-6  # maximal radius [m]
    poisson: float = 0.5  # Poisson ratio ϱ

    @property
    def eta(self) -> float:
        """Extensional viscosity η = ξ E [Pa s] (Eq. 3.56)."""
        return self.xi * self.E

    @property
    def drag_parallel(self) -> float:
        """c∥ = 2π / (ln(L0/R) − 1/2) (Eq. 3.30 with docs/CHOICES.md E1)."""
        return 2 * math.pi / (math.log(self.L0 / self.R) - 0.5)

    @property
    def drag_perpendicular(self) -> float:
        """c⊥ = 4π / (ln(L0/R) + 1/2) (Eq. 3.30, E1, E2)."""
        return 4 * math.pi / (math.log(self.L0 / self.R) + 0.5)

    @property
    def second_moment(self) -> float:
        """I = π R⁴ / 4 [m⁴]."""
        return math.pi * self.R**4 / 4

    @property
    def bending_rigidity(self) -> float:
        """B = E I [N m²]."""
        return self.E * self.second_moment

    @property
    def tau(self) -> float:
        """Fluid response time τ = µ c∥ L0⁴ / (E I) [s] (Eq. 3.56)."""
        return self.mu * self.drag_parallel * self.L0**4 / (self.E * self.second_moment)

    def to_dimensionless(self) -> dict[str, float]:
        """a, b, p, g, Kc, Kγ, K∥ (Eqs. 3.27, 3.57, 3.62)."""
        c_par = self.drag_parallel
        return {
            "a": self.tau * self.f,
            "b": self.xi * self.f,
            "p": 1.0 / (2.0 * (1.0 + self.poisson)),
            "g": self.R**2 / (4.0 * self.L0**2),
            "Kc": self.drag_perpendicular / c_par,
            "Kgamma": 4.0,
            "Kpar": math.pi * self.R**2 / (self.L0**2 * c_par),
        }


PHYSICAL_KEYS = tuple(f.name for f in dataclasses.fields(PhysicalParameters))


@dataclass(frozen=True)
class Parameters:
    """Dimensionless model, gait, actuation and numerics parameters.

    Times are in units of the undulation period, lengths in units of L0.
    """

    # model (Tab. 4.2); defaults from the caption of thesis Fig. 4.2
    a: float = 1.0
    b: float = 0.01
    p: float = 1.0 / 3.0
    g: float = 2.0e-4
    Kc: float = 1.51
    Kgamma: float = 4.0
    Kpar: float = 1.22e-3
    # gait (§3.2): κ0 = A0 sin(2π s/λ0 − 2π t), A0 = 2π c0 / λ0
    A0: float = 2 * math.pi
    lam0: float = 1.0
    # actuation masks (Eq. 3.82, E4) and temporal switch-on ramp (E5)
    s_head: float = 0.05
    s_tail: float = 0.95
    mask_width: float = 0.01
    ramp: bool = True
    ramp_time: float = 0.5
    ramp_width: float = 0.1
    # radius shape function φ(s) (E11)
    phi: str = "uniform"
    # numerics
    mesh: str = "uniform"
    N: int = 129
    dt: float = 1e-2
    k: int = 4
    T: float = 5.0
    iterate: bool = True
    newton_tol: float = 1e-7  # |δq|; U, W then agree with a 1e-12 solve to 3e-8 (benchmarks/speed.py)
    max_newton: int = 12
    dt_report: float = 1e-2
    retry: bool = True
    # provenance only: the physical set this was derived from, if any
    physical: PhysicalParameters | None = field(default=None, compare=True)

    @property
    def c0(self) -> float:
        """Shape factor c0 = A0 λ0 / (2π) (§3.2)."""
        return self.A0 * self.lam0 / (2 * math.pi)

    @property
    def q0(self) -> float:
        return 2 * math.pi / self.lam0

    def replace(self, **changes: Any) -> "Parameters":
        """A validated copy with ``changes`` applied (no physical re-derivation)."""
        new = dataclasses.replace(self, **changes)
        _validate(new)
        return new

    def to_dict(self) -> dict[str, Any]:
        """Flat dict of every setting (physical ones prefixed ``phys_``)."""
        out = {name: getattr(self, name) for name in _setting_names()}
        out["c0"] = self.c0
        if self.physical is not None:
            for key in PHYSICAL_KEYS:
                out[f"phys_{key}"] = getattr(self.physical, key)
        return out

    def numerics(self) -> dict[str, Any]:
        return {key: getattr(self, key) for key in NUMERICS_KEYS}


NUMERICS_KEYS = ("mesh", "N", "dt", "k", "T", "iterate", "newton_tol", "max_newton", "dt_report", "retry")
DIMENSIONLESS_KEYS = ("a", "b", "p", "g", "Kc", "Kgamma", "Kpar")
_FIELD_TYPES = {f.name: f.type for f in dataclasses.fields(Parameters)}
_BOOL_KEYS = {"ramp", "iterate", "retry"}
_INT_KEYS = {"N", "k", "max_newton"}
_STR_KEYS = {"phi", "mesh"}
PHI_PROFILES = ("uniform", "spheroid")
MESHES = ("uniform", "graded")

#: Named presets.  ``showcase`` is the caption of thesis Fig. 3.5; ``c_elegans`` is
#: Tab. 6.1 with the code's E = 1.21e5 Pa, ξ = 0.01 s (docs/CHOICES.md E6, E7) at the
#: characteristic water gait of the Fang-Yen fits (f_c = 1.7125 Hz, λ = 1.457, A = 2.945).
PRESETS: dict[str, dict[str, Any]] = {
    "showcase": {
        "E": 1.2e5,
        "xi": 1e-2,
        "poisson": 0.5,
        "L0": 1130e-6,
        "R": 32e-6,
        "mu": 1e-3,
        "f": 1.0,
        "A0": 2 * math.pi,
        "lam0": 1.0,
        "T": 5.0,
    },
    "c_elegans": {
        "E": 1.21e5,
        "xi": 1e-2,
        "poisson": 0.5,
        "L0": 1130e-6,
        "R": 32e-6,
        "mu": 1e-3,
        "f": 1.7125,
        "A0": 2.945,
        "lam0": 1.457,
        "T": 5.0,
    },
}


def parameter_names() -> tuple[str, ...]:
    """Every key :func:`make_parameters` accepts."""
    return (*_setting_names(), "c0", *PHYSICAL_KEYS)


def parameter_kind(name: str) -> str:
    """``"bool"``, ``"int"``, ``"str"`` or ``"float"``: the type a value of parameter ``name`` must have."""
    if name in _BOOL_KEYS:
        return "bool"
    if name in _INT_KEYS:
        return "int"
    if name in _STR_KEYS:
        return "str"
    return "float"


#: float64 arrays of one run with (output time × node) shape at the peak of a simulation: the
#: solver's q and q̇ (3N each) and both strains (N − 1 each) at every report time, plus the ten
#: field variables (r2, r3, θ, κ, κ0, σ2, σ3, u2, u3, ω) the result's Dataset builds from them
_ARRAYS_PER_NODE = 3 + 3 + 1 + 1 + 10
#: per-step series the solver keeps (five powers and energies at every time step)
_SERIES_PER_STEP = 5
#: working arrays per node of the Newton solve (banded Jacobian, residual, BDF history; generous)
_WORK_PER_NODE = 64
#: a lower bound of the CPU time per node and time step: a tenth of the cheapest cost measured with
#: the compiled time step (N = 513, dt = 0.002, no iteration: 0.21 s of CPU for 1000 steps, 4.1e-7 s;
#: N = 129 with iteration: 8.1e-7 s), so only sizes far beyond any job's walltime are refused
RUN_COST_FLOOR_S = 4e-8


def output_bytes(p: "Parameters") -> int:
    """Bytes a simulation of ``p`` allocates for its results (see the constants above); used to
    refuse, before anything is allocated, a run that cannot fit in memory."""
    n_steps = int(round(p.T / p.dt))
    n_out = n_steps // max(1, int(round(p.dt_report / p.dt))) + 1
    return 8 * (n_out * _ARRAYS_PER_NODE * p.N + _SERIES_PER_STEP * (n_steps + 1) + _WORK_PER_NODE * p.N)


def run_cost(p: "Parameters") -> float:
    """A lower bound of the CPU seconds a simulation of ``p`` takes (steps × nodes × the floor)."""
    return (p.T / p.dt) * p.N * RUN_COST_FLOOR_S


@functools.cache
def _known_names() -> frozenset[str]:
    return frozenset(parameter_names())


@functools.cache
def _setting_names() -> tuple[str, ...]:
    """The fields of :class:`Parameters` that :meth:`Parameters.to_dict` lists, in declaration order
    (``dataclasses.fields`` is slow enough to matter when a sweep resolves 10^4 points)."""
    return tuple(f.name for f in dataclasses.fields(Parameters) if f.name != "physical")


def _coerce(name: str, value: Any) -> Any:
    """Convert CLI strings and numpy scalars to the field's type, or raise."""
    if name in _BOOL_KEYS:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in {"true", "1", "yes", "on"}:
            return True
        if isinstance(value, str) and value.lower() in {"false", "0", "no", "off"}:
            return False
        if isinstance(value, (int, float)) and value in (0, 1):
            return bool(value)
        raise ParameterError(name, f"expected a boolean, got {value!r}")
    if name in _STR_KEYS:
        if not isinstance(value, str):
            raise ParameterError(name, f"expected a string, got {value!r}")
        return value
    if isinstance(value, bool):
        raise ParameterError(name, f"expected a number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, f"expected a number, got {value!r}") from None
    if not math.isfinite(number):
        raise ParameterError(name, f"must be finite, got {value!r}")
    if name in _INT_KEYS:
        if number != int(number):
            raise ParameterError(name, f"expected an integer, got {value!r}")
        return int(number)
    return number


def _require(cond: bool, name: str, message: str) -> None:
    if not cond:
        raise ParameterError(name, message)


def _validate(p: Parameters) -> None:
    # plain ifs: a message is formatted only for a failing check (a sweep validates 10^4 points)
    for key in ("a", "g", "Kc", "Kgamma", "lam0", "dt", "T", "dt_report", "newton_tol", "mask_width", "ramp_width"):
        if not getattr(p, key) > 0:
            raise ParameterError(key, f"must be > 0, got {getattr(p, key)!r}")
    for key in ("b", "Kpar"):
        if not getattr(p, key) >= 0:
            raise ParameterError(key, f"must be >= 0, got {getattr(p, key)!r}")
    if not 0 < p.p <= 1:
        raise ParameterError("p", f"must lie in (0, 1], got {p.p!r}")
    if not p.N >= 3:
        raise ParameterError("N", f"need at least 3 nodes, got {p.N!r}")
    if not 1 <= p.k <= 5:
        raise ParameterError("k", f"BDF order must be 1..5, got {p.k!r}")
    if not p.max_newton >= 1:
        raise ParameterError("max_newton", f"must be >= 1, got {p.max_newton!r}")
    if not 0 <= p.s_head < p.s_tail <= 1:
        raise ParameterError("s_head", f"need 0 <= s_head < s_tail <= 1, got {p.s_head}, {p.s_tail}")
    if not p.dt <= p.T:
        raise ParameterError("dt", f"time step {p.dt} exceeds the simulated time T = {p.T}")
    if not (p.T >= 1 and float(p.T).is_integer()):
        raise ParameterError("T", f"need a whole number (>= 1) of periods, got {p.T}")
    periods = 1.0 / p.dt
    if not abs(periods - round(periods)) < 1e-6:
        raise ParameterError("dt", f"1/dt must be a whole number of steps per period, got dt = {p.dt}")
    if not p.dt_report >= p.dt * (1 - 1e-9):
        raise ParameterError("dt_report", f"must be >= dt = {p.dt}, got {p.dt_report}")
    steps = p.dt_report / p.dt
    if not abs(steps - round(steps)) < 1e-6:
        raise ParameterError("dt_report", f"must be a whole multiple of dt = {p.dt}")
    per_report = 1.0 / p.dt_report
    if not abs(per_report - round(per_report)) < 1e-6:
        raise ParameterError(
            "dt_report", f"1/dt_report must be a whole number of samples per period, got {p.dt_report}"
        )
    if p.mesh not in MESHES:
        raise ParameterError("mesh", f"unknown mesh {p.mesh!r}; choose from {MESHES}")
    if p.phi not in PHI_PROFILES:
        raise ParameterError("phi", f"unknown radius profile {p.phi!r}; choose from {PHI_PROFILES}")


def make_parameters(preset: str | None = None, **overrides: Any) -> Parameters:
    """Build a validated :class:`Parameters`.

    ``preset`` names an entry of :data:`PRESETS`; ``overrides`` are any of
    :func:`parameter_names`.  If any physical key is present (from the preset or
    the overrides) the dimensionless model parameters are derived from the full
    physical set (missing physical keys take :class:`PhysicalParameters`'
    defaults); a dimensionless key given explicitly next to physical ones then
    overrides the derived value only if it is not one the given physical keys
    determine, otherwise it is an error.  ``A0`` and ``c0`` are mutually exclusive.
    """
    known = _known_names()
    if preset is not None and preset not in PRESETS:
        raise ParameterError("preset", f"unknown preset {preset!r}; choose from {sorted(PRESETS)}")
    for key in overrides:
        if key not in known:
            close = [n for n in known if n.lower() == key.lower()]
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ParameterError(key, f"unknown parameter{hint}")
    if "A0" in overrides and "c0" in overrides:
        raise ParameterError("c0", "give either A0 or c0, not both")

    values: dict[str, Any] = dict(PRESETS[preset]) if preset else {}
    if "c0" in overrides:
        values.pop("A0", None)
    if "A0" in overrides:
        values.pop("c0", None)
    values.update(overrides)
    values = {key: _coerce(key, value) for key, value in values.items()}

    given_physical = {k: values.pop(k) for k in list(values) if k in PHYSICAL_KEYS}
    physical = None
    if given_physical:
        for key, value in given_physical.items():
            if key == "xi":  # an inviscid body (ξ = 0) is allowed
                _require(value >= 0, key, f"must be >= 0, got {value!r}")
            elif key != "poisson":
                _require(value > 0, key, f"must be > 0, got {value!r}")
        _require(given_physical.get("poisson", 0.5) > -1, "poisson", "must be > -1")
        physical = PhysicalParameters(**given_physical)
        _require(
            physical.L0 > physical.R * math.exp(0.5), "R", "radius too large for slender-body drag (ln(L0/R) <= 1/2)"
        )
        derived = physical.to_dimensionless()
        # which dimensionless values the *given* physical keys determine
        determines = {
            "a": {"E", "mu", "f", "L0", "R"},
            "b": {"xi", "f"},
            "p": {"poisson"},
            "g": {"L0", "R"},
            "Kc": {"L0", "R"},
            "Kpar": {"L0", "R"},
            "Kgamma": set(),
        }
        for key, value in derived.items():
            if key in overrides and determines[key] & set(overrides):
                raise ParameterError(
                    key,
                    f"given directly and derived from physical parameters {sorted(determines[key] & set(overrides))}",
                )
            if key not in overrides:
                values[key] = value

    if "c0" in values:
        c0 = values.pop("c0")
        _require(c0 >= 0, "c0", f"must be >= 0, got {c0!r}")
        lam0 = values.get("lam0", Parameters.lam0)
        _require(lam0 > 0, "lam0", f"must be > 0, got {lam0!r}")
        values["A0"] = 2 * math.pi * c0 / lam0

    if "dt_report" not in values and values.get("dt", Parameters.dt) > Parameters.dt_report:
        values["dt_report"] = values["dt"]
    params = Parameters(**values, physical=physical)
    _validate(params)
    return params


def parameters_from_dict(values: Mapping[str, Any]) -> Parameters:
    """Inverse of :meth:`Parameters.to_dict` (used when reading results back)."""
    plain = {k: v for k, v in values.items() if k in _FIELD_TYPES and k != "physical"}
    phys = {k[5:]: v for k, v in values.items() if k.startswith("phys_")}
    for key in _BOOL_KEYS & plain.keys():
        plain[key] = bool(plain[key])
    for key in _INT_KEYS & plain.keys():
        plain[key] = int(plain[key])
    params = Parameters(**plain, physical=PhysicalParameters(**phys) if phys else None)
    _validate(params)
    return params
