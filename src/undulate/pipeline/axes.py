"""Sweep axes: parsing of one axis of the sweep language into its values (see undulate.pipeline.sweeps).

An axis has a ``name`` and exactly one of ``values``, ``linspace``, ``logspace`` (log10 exponents)
or ``step`` (inclusive of ``stop``), and optionally ``param`` / ``paired`` (which parameters it sets),
``units`` and ``long_name``.  Its length is checked against ``max_points`` before any value is made,
so a typo such as ``num: 100000`` is refused at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable, Mapping

from ..model.parameters import parameter_kind, parameter_names
from .identity import round_float
from .options import YAML11_EXPONENT, ConfigError, check_option, exponent_message, flag, integer, real, text

__all__ = [
    "SweepError",
    "Axis",
    "AXIS_METADATA",
    "DEFAULT_MAX_POINTS",
    "parse_axis",
    "check_param",
    "number",
    "check_value",
    "AMPLITUDE",
]


def _schema_default(key: str) -> Any:
    from .schema import schema_default

    return schema_default(key)


#: refuse sweeps larger than this (the thesis's largest, S4, has 7,200 points); the value is the
#: schema's default of ``max_points``
DEFAULT_MAX_POINTS: int = _schema_default("max_points")

#: the parameters that set one amplitude (c0 = A0 λ0 / 2π): two axes may not set both
AMPLITUDE = frozenset({"A0", "c0"})

#: (units, long_name) of every parameter that may be a sweep axis.
AXIS_METADATA: dict[str, tuple[str, str]] = {
    "a": ("1", "dimensionless fluid response time a = tau/T"),
    "b": ("1", "dimensionless internal damping time b = xi/T"),
    "p": ("1", "shear-to-Young modulus ratio p"),
    "g": ("1", "dimensionless second moment g = I/(A L0^2)"),
    "Kc": ("1", "drag anisotropy Kc = c_perp/c_par"),
    "Kgamma": ("1", "rotational drag ratio K_gamma"),
    "Kpar": ("1", "rotational drag K_par"),
    "A0": ("1", "preferred curvature amplitude A0 (units of 1/L0)"),
    "c0": ("1", "shape factor c0 = A0 lam0/(2 pi)"),
    "lam0": ("1", "preferred wavelength lam0 (units of L0)"),
    "N": ("1", "number of nodes N"),
    "dt": ("period", "time step dt"),
    "k": ("1", "backward-difference order k"),
    "T": ("period", "simulated time T"),
    "iterate": ("1", "Newton iteration to convergence (Picard on) flag"),
    "dt_report": ("period", "output interval"),
    "ramp": ("1", "temporal switch-on ramp flag"),
    "s_head": ("1", "head mask position"),
    "s_tail": ("1", "tail mask position"),
    "mask_width": ("1", "mask width"),
    "E": ("Pa", "Young's modulus E"),
    "xi": ("s", "relative damping xi = eta/E"),
    "mu": ("Pa s", "fluid viscosity mu"),
    "f": ("Hz", "undulation frequency f"),
    "L0": ("m", "body length L0"),
    "R": ("m", "maximal body radius R"),
    "poisson": ("1", "Poisson ratio"),
}

_RANGE_KINDS = ("values", "linspace", "logspace", "step")
AXIS_KEYS = set(_RANGE_KINDS) | {"name", "param", "paired", "units", "long_name"}

#: a sweep definition is invalid; ``key`` is the config path of the culprit (one error class for
#: every configuration refusal, :class:`undulate.pipeline.options.ConfigError`)
SweepError = ConfigError


@dataclass(frozen=True)
class Axis:
    name: str
    values: tuple[Any, ...]
    sets: tuple[tuple[str, Any], ...]  # (param, factor | tuple of values)
    units: str
    long_name: str

    def assignments(self, index: int) -> Iterable[tuple[str, Any]]:
        value = self.values[index]
        for param, how in self.sets:
            if how is None:
                yield param, value
            elif isinstance(how, tuple):
                yield param, how[index]
            else:
                yield param, _round(how * value)


_round = round_float


def number(value: Any, key: str) -> float:
    if isinstance(value, str) and YAML11_EXPONENT.match(value.strip()):
        raise SweepError(key, exponent_message(value))
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SweepError(key, f"expected a number, got {value!r}")
    if not math.isfinite(value):
        raise SweepError(key, f"must be finite, got {value!r}")
    return float(value)


def _range_values(spec: Mapping[str, Any], key: str, limit: int = DEFAULT_MAX_POINTS) -> tuple[Any, ...]:
    kinds = [kind for kind in _RANGE_KINDS if kind in spec]
    if len(kinds) != 1:
        if "paired" in spec and not kinds and _paired_length(spec.get("paired"), key) is not None:
            return tuple(range(_paired_length(spec["paired"], key)))
        raise SweepError(key, f"an axis needs exactly one of {list(_RANGE_KINDS)}, got {kinds or 'none'}")
    kind = kinds[0]
    rng = spec[kind]
    rkey = f"{key}.{kind}"
    if kind == "values":
        if not isinstance(rng, list):
            raise SweepError(rkey, f"expected a list, got {rng!r}")
        if not rng:
            raise SweepError(rkey, "empty list of values")
        values = tuple(_round(v) for v in rng)
    else:
        if not isinstance(rng, Mapping):
            raise SweepError(rkey, f"expected a mapping, got {rng!r}")
        need = ("start", "stop", "step") if kind == "step" else ("start", "stop", "num")
        extra = set(rng) - set(need)
        if extra:
            raise SweepError(f"{rkey}.{sorted(extra)[0]}", f"unknown key; {kind} takes {list(need)}")
        missing = [n for n in need if n not in rng]
        if missing:
            raise SweepError(f"{rkey}.{missing[0]}", "missing")
        start = number(rng["start"], f"{rkey}.start")
        stop = number(rng["stop"], f"{rkey}.stop")
        if start > stop:
            raise SweepError(
                rkey,
                f"inverted range: start = {start} > stop = {stop} (list the values explicitly for a decreasing axis)",
            )
        if kind == "step":
            step = number(rng["step"], f"{rkey}.step")
            if step <= 0:
                raise SweepError(f"{rkey}.step", f"must be > 0, got {step}")
            count = int(math.floor((stop - start) / step + 1e-9)) + 1
            if count > limit:
                raise SweepError(rkey, f"{count:,} values exceed max_points = {limit:,}")
            raw = [start + i * step for i in range(count)]
            ints = all(isinstance(rng[n], int) and not isinstance(rng[n], bool) for n in need)
            values = tuple(int(round(v)) for v in raw) if ints else tuple(_round(v) for v in raw)
        else:
            num = rng["num"]
            if isinstance(num, bool) or not isinstance(num, int):
                raise SweepError(f"{rkey}.num", f"expected an integer, got {num!r}")
            if num < 1:
                raise SweepError(f"{rkey}.num", f"empty range: num must be >= 1, got {num}")
            if num > limit:
                raise SweepError(f"{rkey}.num", f"{num:,} values exceed max_points = {limit:,}")
            if num > 1 and start == stop:
                raise SweepError(rkey, f"empty range: start == stop = {start} with num = {num}")
            if num == 1:
                raw = [start]
            else:
                raw = [start + (stop - start) * i / (num - 1) for i in range(num)]
                raw[-1] = stop
            if kind == "logspace":
                raw = [10.0**v for v in raw]
            values = tuple(_round(v) for v in raw)
    if len(set(map(_hashable, values))) != len(values):
        raise SweepError(rkey, f"duplicate values {list(values)}")
    return values


def _hashable(v: Any) -> Any:
    return (type(v) is bool, v)


def _paired_length(paired: Any, key: str) -> int | None:
    if not isinstance(paired, Mapping):
        return None
    lengths = {len(v) for v in paired.values() if isinstance(v, list)}
    if len(lengths) > 1:
        raise SweepError(f"{key}.paired", f"paired value lists differ in length: {sorted(lengths)}")
    return lengths.pop() if lengths else None


_KNOWN = frozenset(parameter_names())


def check_param(name: Any, key: str) -> str:
    if not isinstance(name, str) or name not in _KNOWN:
        close = [n for n in _KNOWN if isinstance(name, str) and n.lower() == name.lower()]
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise SweepError(key, f"unknown parameter {name!r}{hint}")
    return name


#: the option kind each parameter type must have in a config (typed, never parsed from strings)
_PARAMETER_OPTIONS = {"bool": flag(), "str": text(), "int": integer(), "float": real()}


def check_value(param: str, value: Any, key: str) -> Any:
    """A parameter's value from the config must already have its type: numbers are numbers (not
    strings), booleans are booleans (not "false"), integers are integers."""
    check_option(_PARAMETER_OPTIONS[parameter_kind(param)], value, key)
    return value


def parse_axis(spec: Any, key: str, limit: int = DEFAULT_MAX_POINTS) -> Axis:
    if not isinstance(spec, Mapping):
        raise SweepError(key, f"an axis must be a mapping, got {spec!r}")
    unknown = set(spec) - AXIS_KEYS
    if unknown:
        raise SweepError(f"{key}.{sorted(unknown)[0]}", f"unknown axis key; allowed: {sorted(AXIS_KEYS)}")
    name = spec.get("name")
    if not isinstance(name, str) or not name:
        raise SweepError(f"{key}.name", "every axis needs a name")
    key = f"{key}[{name}]"
    values = _range_values(spec, key, limit)
    sets: list[tuple[str, Any]] = []
    if "param" in spec:
        if spec["param"] is not None:
            sets.append((check_param(spec["param"], f"{key}.param"), None))
    elif "paired" not in spec:
        if name in _KNOWN:
            sets.append((name, None))
    paired = spec.get("paired") or {}
    if not isinstance(paired, Mapping):
        raise SweepError(f"{key}.paired", f"expected a mapping parameter -> factor or list, got {paired!r}")
    for param, how in paired.items():
        pkey = f"{key}.paired.{param}"
        check_param(param, pkey)
        if isinstance(how, list):
            if len(how) != len(values):
                raise SweepError(pkey, f"{len(how)} values for an axis of length {len(values)}")
            for i, value in enumerate(how):
                check_value(param, value, f"{pkey}[{i}]")
            sets.append((param, tuple(_round(v) for v in how)))
        else:
            factor = number(how, pkey)
            bad = [v for v in values if isinstance(v, bool) or not isinstance(v, (int, float))]
            if bad:
                raise SweepError(pkey, f"a factor needs numeric axis values, got {bad[0]!r}")
            sets.append((param, factor))
    if name in _KNOWN and not any(p == name and (how is None or how == 1) for p, how in sets):
        # the aggregate's coordinate `name` would not hold the simulated `name`: wrong data
        raise SweepError(
            f"{key}.name",
            f"an axis named after the parameter {name!r} must set it "
            f"(it sets {[p for p, _ in sets] or 'nothing'}); rename the axis",
        )
    for param, how in sets:
        if how is None:
            for i, value in enumerate(values):
                check_value(param, value, f"{key}.values[{i}]")
    if name in ("N", "k") and any(s[0] == name and s[1] is None for s in sets):
        for v in values:
            if isinstance(v, bool) or not isinstance(v, int) or v <= 0:
                raise SweepError(f"{key}.values", f"{name} must be a positive integer, got {v!r}")
    default_units, default_long = AXIS_METADATA.get(sets[0][0] if len(sets) == 1 else name, ("1", name))
    units = spec.get("units", default_units)
    long_name = spec.get("long_name", default_long if (len(sets) == 1 or name in AXIS_METADATA) else name)
    return Axis(name=name, values=values, sets=tuple(sets), units=str(units), long_name=str(long_name))
