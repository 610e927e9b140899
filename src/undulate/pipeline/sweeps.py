"""Sweeps as configuration: expansion into points, point identity and chunking.

A *sweep* (one entry of ``config["sweeps"]``) declares

``preset``
    optional :data:`undulate.model.parameters.PRESETS` name;
``fixed``
    parameters common to every point (any :func:`~undulate.model.parameters.parameter_names`
    key, physical ones included);
``axes``
    a list of axes, expanded as a cartesian product **in declared order** (the
    last axis varies fastest).  Each axis has a ``name`` (the coordinate name in
    the aggregated netCDF) and exactly one of

    - ``values: [..]`` (explicit list),
    - ``linspace: {start, stop, num}``,
    - ``logspace: {start, stop, num}`` (start/stop are log10 exponents),
    - ``step: {start, stop, step}`` (inclusive of ``stop``, like ``[start:step:stop]``).

    By default an axis sets the parameter of the same name (``mu``, ``E``, ``xi``,
    ``f`` are physical; the dimensionless ones are then derived).  ``param: other``
    sets another parameter, ``param: null`` makes a pure coordinate (consumed by a
    derived rule), and ``paired: {p: factor, q: [v0, v1, ..]}`` moves several
    parameters together along the one axis: a number is a factor on the axis
    value (``(a, b) = (a_c, b_c)·x``), a list gives one value per axis entry;
``grids``
    instead of ``axes``: a list of sub-grids ``{name, fixed, axes, derived}``
    whose union is the sweep (e.g. the two 1-D convergence lines).  Points
    produced by several sub-grids are simulated once;
``derived``
    ``[{rule: name, args: {..}}]`` per-point rules applied after the axes, in
    order; each is a function registered with :func:`register_derived` that maps
    the point (coordinates over fixed parameters) to parameter overrides.  ``rule``
    is a *name* of that registry, never an import path (a config is data: no
    string of it is ever imported); ``args`` must be parameters of the function.
    A rule may not override a parameter an axis sets (the stored coordinate
    would then differ from what was simulated).  Values a rule sets are rounded
    to the 12 digits of the point identity, except for a rule registered with
    ``exact=True`` (``table_lookup_exact``: a dependent sweep's points that must
    be simulated as an analysis computed them);
``fields``
    ``none`` (scalars only, default), ``all`` (the whole single-run dataset) or a
    list of variable names; ``fields_window`` (``last_period`` | ``all``) and
    ``s_report`` (resample fields onto that many nodes; required if N varies);
``layout``
    ``grid`` (default: the aggregate's dims are the axes, the outer product of
    all sub-grids) or ``points`` (one dim ``point``; the axes are coordinates along
    it, with a boolean ``in_<grid>`` per sub-grid — compact for unions of lines);
``chunk_size``, ``n_chunks``, ``dims``, ``attrs``, ``long_name``, ``resources``
    scheduling and metadata (see below and docs in config/config.yaml).

Identity (:mod:`undulate.pipeline.identity`) and chunking (:mod:`undulate.pipeline.chunking`)
have their own modules.

Size: a sweep's point count is the product of its axis lengths, checked *before* expansion;
above ``max_points`` (top-level config key, default :data:`DEFAULT_MAX_POINTS`, or per sweep)
the sweep is refused at once, naming the axes and the count.

This module needs only the standard library and the model's parameters (it runs while
Snakemake parses the workflow).
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import itertools
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

from ..model.parameters import NUMERICS_VERSION, PRESETS, ParameterError, Parameters, make_parameters
from .axes import AMPLITUDE, AXIS_METADATA, DEFAULT_MAX_POINTS, Axis, SweepError, check_param, check_value, parse_axis
from .chunking import chunk_buckets, default_n_chunks
from .identity import canonical_json, config_hash, point_id, point_id_of, round_float
from .options import YAML11_EXPONENT, exponent_message

_round = round_float

__all__ = [
    "SweepError",
    "Axis",
    "Point",
    "Sweep",
    "FieldSpec",
    "register_derived",
    "derived_rules",
    "canonical_json",
    "point_id",
    "expand_sweep",
    "check_config",
    "sweep_names",
    "chunk_buckets",
    "AXIS_METADATA",
    "DEFAULT_CHUNK_SIZE",
]


def _schema_default(key: str) -> Any:
    from .schema import schema_default

    return schema_default(key)


#: points per chunk job unless the config says otherwise (the schema's default of ``chunk_size``)
DEFAULT_CHUNK_SIZE: int = _schema_default("chunk_size")

SWEEP_KEYS = {
    "preset",
    "fixed",
    "axes",
    "grids",
    "derived",
    "fields",
    "fields_window",
    "s_report",
    "chunk_size",
    "n_chunks",
    "dims",
    "attrs",
    "long_name",
    "description",
    "resources",
    "layout",
    "fields_dt",
    "fields_dtype",
    "kinematics",
    "aggregate_fields",
    "max_points",
}
FIELD_DTYPES = ("float32", "float64")
_GRID_KEYS = {"name", "preset", "fixed", "axes", "derived"}


# --------------------------------------------------------------------------- derived rules

DerivedRule = Callable[..., Mapping[str, Any]]
_DERIVED: dict[str, DerivedRule] = {}
#: rules whose values are set as returned, not rounded to the identity's digits
_EXACT: set[str] = set()


def register_derived(name: str, *, exact: bool = False) -> Callable[[DerivedRule], DerivedRule]:
    """Register ``fn(point, **args) -> {param: value}`` as derived rule ``name``.

    ``point`` maps the point's coordinates and the parameters set so far (fixed,
    axes, earlier rules; coordinates win on a name clash) to values.  The rule
    returns parameter overrides, rounded to the 12 digits of the point identity
    unless ``exact``.  Other modules (e.g. ``undulate.analysis``) may register
    further rules at import time; a config can only name registered rules.
    """

    def decorator(fn: DerivedRule) -> DerivedRule:
        _DERIVED[name] = fn
        (_EXACT.add if exact else _EXACT.discard)(name)
        return fn

    return decorator


@register_derived("table_lookup")
def table_lookup(point: Mapping[str, Any], key: str, table: Mapping[str, Mapping[str, Any]]) -> Mapping[str, Any]:
    """Parameters listed per value of coordinate ``key`` (the points of a dependent sweep)."""
    value = str(point.get(key))
    if value not in table:
        raise ValueError(f"table_lookup: no entry for {key} = {value!r}; entries: {sorted(table)}")
    return dict(table[value])


@register_derived("table_lookup_exact", exact=True)
def table_lookup_exact(point: Mapping[str, Any], key: str, table: Mapping[str, Mapping[str, Any]]) -> Mapping[str, Any]:
    """:func:`table_lookup` whose values are simulated as given (a dependent sweep with ``exact``)."""
    return table_lookup(point, key, table)


def derived_rules() -> dict[str, DerivedRule]:
    return dict(_DERIVED)


def _lookup_rule(name: Any, key: str) -> DerivedRule:
    # a name of the registry only: a config string is never imported
    if isinstance(name, str) and name in _DERIVED:
        return _DERIVED[name]
    hint = " (a config names registered rules, it cannot import code)" if isinstance(name, str) and ":" in name else ""
    raise SweepError(key, f"unknown derived rule {name!r}{hint}; registered: {', '.join(sorted(_DERIVED))}")


def _check_rule_args(rule: DerivedRule, args: Mapping[str, Any], key: str, name: str) -> None:
    """``args`` are keyword parameters of the rule (after ``point``) and none it needs is missing."""
    params = list(inspect.signature(rule).parameters.values())[1:]
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return
    known = [p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)]
    for arg in args:
        if arg not in known:
            raise SweepError(
                f"{key}.args.{arg}",
                f"derived rule {name!r} takes no argument {arg!r}; it takes {', '.join(known) or 'none'}",
            )
    missing = [p.name for p in params if p.default is p.empty and p.name in known and p.name not in args]
    if missing:
        raise SweepError(f"{key}.args", f"derived rule {name!r} needs {', '.join(missing)}")
    for arg, value in args.items():
        if isinstance(value, str) and YAML11_EXPONENT.match(value.strip()):
            raise SweepError(f"{key}.args.{arg}", exponent_message(value))


# --------------------------------------------------------------------------- data classes


@dataclass(frozen=True)
class FieldSpec:
    """Which fields a point file keeps, over which window and at which resolution.

    ``window`` is ``"last_period"``, ``"all"`` or a number t_min (keep t ≥ t_min); ``dt``
    sub-samples the stored times (None: every output sample); ``s_report`` resamples s; ``dtype``
    is the precision of the stored 2-d fields, float32 by default, with zlib compression (see
    docs/CHOICES.md, "Field storage").
    """

    variables: tuple[str, ...] | str = ()  # () = none, "all", or names
    window: str | float = "last_period"
    s_report: int | None = None
    dt: float | None = None
    dtype: str = "float32"  # storage precision of the 2-d fields ("float64" keeps every bit)

    @property
    def wanted(self) -> bool:
        return self.variables != ()

    def to_dict(self) -> dict[str, Any]:
        return {
            "variables": self.variables if isinstance(self.variables, str) else list(self.variables),
            "window": self.window,
            "s_report": self.s_report,
            "dt": self.dt,
            "dtype": self.dtype,
        }

    def covers(self, other: "FieldSpec") -> bool:
        """Whether a file stored with this spec holds everything ``other`` asks for."""
        if not other.wanted:
            return True
        if self.variables != "all" and (other.variables == "all" or not set(other.variables) <= set(self.variables)):
            return False
        return (
            _window_start(self.window) <= _window_start(other.window)
            and self.s_report in (None, other.s_report)
            and (self.dt is None or (other.dt is not None and _multiple(other.dt, self.dt)))
            and (self.dtype == "float64" or other.dtype == "float32")
        )


def _window_start(window: str | float) -> float:
    """t_min of a window relative to the run: 'all' = 0, a number = itself, 'last_period' = +inf-ish."""
    if window == "all":
        return 0.0
    if window == "last_period":
        return math.inf
    return float(window)


def _multiple(coarse: float, fine: float) -> bool:
    ratio = coarse / fine
    return abs(ratio - round(ratio)) < 1e-6


@dataclass(frozen=True)
class Point:
    sweep: str
    point_id: str
    coords: dict[str, Any]
    params: Parameters
    grid: str = ""  # first sub-grid that produced the point
    grids: tuple[str, ...] = ()  # every sub-grid that contains it


@dataclass(frozen=True)
class Sweep:
    name: str
    dims: tuple[str, ...]
    coords: dict[str, tuple[Any, ...]]
    dim_meta: dict[str, tuple[str, str]]
    points: tuple[Point, ...]
    fields: FieldSpec
    chunk_size: int
    n_chunks: int
    attrs: dict[str, Any]
    config_hash: str
    long_name: str = ""
    layout: str = "grid"
    grid_names: tuple[str, ...] = ()
    kinematics: dict[str, Any] | None = None  # options of the per-point wave kinematics; None = not analysed
    aggregate_fields: bool = False  # copy stored fields into the aggregate (small sweeps only)
    _by_id: dict[str, Point] = field(default_factory=dict, repr=False, compare=False)

    def __post_init__(self) -> None:
        self._by_id.update({p.point_id: p for p in self.points})

    @property
    def point_ids(self) -> list[str]:
        return [p.point_id for p in self.points]

    def point(self, pid: str) -> Point:
        return self._by_id[pid]

    @property
    def is_single(self) -> bool:
        return len(self.points) == 1 and not self.dims

    @functools.cached_property
    def _chunks(self) -> dict[str, list[str]]:
        return chunk_buckets(self.point_ids, self.n_chunks)

    def chunks(self) -> dict[str, list[str]]:
        """``{chunk name: [point ids]}`` for the non-empty buckets (see module doc)."""
        return {name: list(ids) for name, ids in self._chunks.items()}

    def chunk_ids(self, chunk: str) -> list[str]:
        """Point ids of one chunk (KeyError naming the sweep if there is no such chunk)."""
        try:
            return list(self._chunks[chunk])
        except KeyError:
            raise KeyError(
                f"sweep {self.name!r} has no chunk {chunk!r}; it has {len(self._chunks)} chunks "
                f"of {self.n_chunks} buckets"
            ) from None

    @property
    def chunk_names(self) -> list[str]:
        return list(self._chunks)


def _parse_fixed(fixed: Any, key: str) -> dict[str, Any]:
    if fixed is None:
        return {}
    if not isinstance(fixed, Mapping):
        raise SweepError(key, f"expected a mapping of parameters, got {fixed!r}")
    for name, value in fixed.items():
        check_param(name, f"{key}.{name}")
        if name == "N" and (isinstance(value, bool) or not isinstance(value, int) or value <= 0):
            raise SweepError(f"{key}.N", f"must be a positive integer, got {value!r}")
        check_value(name, value, f"{key}.{name}")
    if AMPLITUDE <= set(fixed):
        raise SweepError(f"{key}.c0", "give either A0 or c0, not both (c0 = A0 lam0 / 2 pi)")
    return dict(fixed)


def _parse_derived(spec: Any, key: str) -> list[tuple[DerivedRule, dict[str, Any], str]]:
    if spec is None:
        return []
    if not isinstance(spec, list):
        raise SweepError(key, f"expected a list of {{rule, args}}, got {spec!r}")
    out = []
    for i, item in enumerate(spec):
        ikey = f"{key}[{i}]"
        if not isinstance(item, Mapping) or "rule" not in item:
            raise SweepError(ikey, "each derived entry needs a 'rule'")
        extra = set(item) - {"rule", "args"}
        if extra:
            raise SweepError(f"{ikey}.{sorted(extra)[0]}", "unknown key; allowed: rule, args")
        args = item.get("args") or {}
        if not isinstance(args, Mapping):
            raise SweepError(f"{ikey}.args", f"expected a mapping, got {args!r}")
        rule = _lookup_rule(item["rule"], f"{ikey}.rule")
        _check_rule_args(rule, args, ikey, item["rule"])
        out.append((rule, dict(args), item["rule"]))
    return out


def _parse_fields(sweep: Mapping[str, Any], key: str) -> FieldSpec:
    spec = sweep.get("fields", "none")
    if spec is None or spec is False or (isinstance(spec, (str, list)) and spec in ("none", [])):
        variables: tuple[str, ...] | str = ()
    elif spec == "all":
        variables = "all"
    elif isinstance(spec, list) and all(isinstance(v, str) for v in spec):
        variables = tuple(spec)
    else:
        raise SweepError(f"{key}.fields", f"expected 'none', 'all' or a list of variable names, got {spec!r}")
    window = sweep.get("fields_window", "all" if variables == "all" else "last_period")
    if window not in ("all", "last_period") and (
        isinstance(window, bool) or not isinstance(window, (int, float)) or not math.isfinite(window) or window < 0
    ):
        raise SweepError(f"{key}.fields_window", f"expected 'all', 'last_period' or a time t_min >= 0, got {window!r}")
    if isinstance(window, int) and not isinstance(window, bool):
        window = float(window)
    s_report = sweep.get("s_report")
    if s_report is not None and (isinstance(s_report, bool) or not isinstance(s_report, int) or s_report < 2):
        raise SweepError(f"{key}.s_report", f"expected an integer >= 2, got {s_report!r}")
    dt = sweep.get("fields_dt")
    if dt is not None and (isinstance(dt, bool) or not isinstance(dt, (int, float)) or not dt > 0):
        raise SweepError(f"{key}.fields_dt", f"expected a time step > 0, got {dt!r}")
    dtype = sweep.get("fields_dtype", "float32")
    if dtype not in FIELD_DTYPES:
        raise SweepError(f"{key}.fields_dtype", f"expected one of {list(FIELD_DTYPES)}, got {dtype!r}")
    return FieldSpec(
        variables=variables, window=window, s_report=s_report, dt=None if dt is None else float(dt), dtype=dtype
    )


# --------------------------------------------------------------------------- expansion


def _set(overrides: dict[str, Any], param: str, value: Any) -> None:
    # A0 and c0 are alternative spellings of one amplitude: the later one wins.
    if param == "c0":
        overrides.pop("A0", None)
    elif param == "A0":
        overrides.pop("c0", None)
    overrides[param] = value


def _sweep_config(config: Mapping[str, Any], name: str) -> Mapping[str, Any]:
    sweeps = config.get("sweeps") or {}
    if name not in sweeps:
        raise SweepError(f"sweeps.{name}", f"no such sweep; defined: {sorted(sweeps)}")
    spec = sweeps[name]
    if spec is None:
        spec = {}
    if not isinstance(spec, Mapping):
        raise SweepError(f"sweeps.{name}", f"expected a mapping, got {spec!r}")
    unknown = set(spec) - SWEEP_KEYS
    if unknown:
        raise SweepError(f"sweeps.{name}.{sorted(unknown)[0]}", f"unknown sweep key; allowed: {sorted(SWEEP_KEYS)}")
    return spec


def _grids(spec: Mapping[str, Any], key: str) -> list[dict[str, Any]]:
    if "grids" in spec:
        if "axes" in spec:
            raise SweepError(f"{key}.grids", "give either 'axes' or 'grids', not both")
        grids = spec["grids"]
        if not isinstance(grids, list) or not grids:
            raise SweepError(f"{key}.grids", "expected a non-empty list of sub-grids")
        out = []
        names = set()
        for i, grid in enumerate(grids):
            gkey = f"{key}.grids[{i}]"
            if not isinstance(grid, Mapping):
                raise SweepError(gkey, f"expected a mapping, got {grid!r}")
            unknown = set(grid) - _GRID_KEYS
            if unknown:
                raise SweepError(f"{gkey}.{sorted(unknown)[0]}", f"unknown sub-grid key; allowed: {sorted(_GRID_KEYS)}")
            gname = str(grid.get("name", f"grid{i}"))
            if gname in names:
                raise SweepError(f"{gkey}.name", f"duplicate sub-grid name {gname!r}")
            names.add(gname)
            out.append({"name": gname, "key": f"{key}.grids[{gname}]", **grid})
        return out
    return [{"name": "", "key": key, "axes": [] if spec.get("axes") is None else spec["axes"]}]


def _check_preset(preset: Any, key: str) -> Any:
    if preset is not None and preset not in PRESETS:
        raise SweepError(key, f"unknown preset {preset!r}; choose from {sorted(PRESETS)}")
    return preset


def _parsed_grids(config: Mapping[str, Any], name: str):
    spec = _sweep_config(config, name)
    key = f"sweeps.{name}"
    numerics = _parse_fixed(config.get("numerics"), "numerics")
    fixed = _parse_fixed(spec.get("fixed"), f"{key}.fixed")
    preset = _check_preset(spec.get("preset"), f"{key}.preset")
    derived = _parse_derived(spec.get("derived"), f"{key}.derived")
    grids = []
    for grid in _grids(spec, key):
        gkey = grid["key"]
        axes_spec = [] if grid.get("axes") is None else grid["axes"]
        if not isinstance(axes_spec, list):
            raise SweepError(f"{gkey}.axes", f"expected a list of axes, got {axes_spec!r}")
        axes = [parse_axis(a, f"{gkey}.axes[{i}]", _max_points(spec, config)) for i, a in enumerate(axes_spec)]
        seen = set()
        for axis in axes:
            if axis.name in seen:
                raise SweepError(f"{gkey}.axes", f"axis {axis.name!r} declared twice")
            seen.add(axis.name)
        _check_axis_targets(axes, gkey)
        gfixed = (
            {**numerics, **fixed, **_parse_fixed(grid.get("fixed"), f"{gkey}.fixed")}
            if grid["name"]
            else {**numerics, **fixed}
        )
        gpreset = _check_preset(grid.get("preset", preset), f"{gkey}.preset")
        gderived = derived + _parse_derived(grid.get("derived"), f"{gkey}.derived") if grid["name"] else derived
        for axis in axes:
            if not axis.sets and not gderived:
                raise SweepError(
                    f"{gkey}.axes[{axis.name}]",
                    f"axis {axis.name!r} sets no parameter "
                    "(not a parameter name, no 'param'/'paired') and no derived rule uses it",
                )
        origin = {**{n: f"numerics.{n}" for n in numerics}, **{n: f"{key}.fixed.{n}" for n in fixed}}
        if grid["name"]:
            origin.update({n: f"{gkey}.fixed.{n}" for n in (grid.get("fixed") or {})})
        origin.update(
            {param: f"{gkey}.axes[{i}][{axis.name}]" for i, axis in enumerate(axes) for param, _ in axis.sets}
        )
        grids.append((grid["name"], gkey, gpreset, gfixed, axes, gderived, origin))
    return spec, grids


def _target(param: str) -> str:
    return "A0/c0" if param in AMPLITUDE else param


def _check_axis_targets(axes: list[Axis], key: str) -> None:
    """Two axes may not set one parameter (directly, through ``param``/``paired``, or A0 beside c0):
    the later would win, the grid collapse and a stored coordinate differ from what was simulated."""
    owner: dict[str, tuple[str, str]] = {}
    for axis in axes:
        for param, _ in axis.sets:
            target = _target(param)
            if target in owner and owner[target][0] != axis.name:
                other, other_param = owner[target]
                raise SweepError(
                    f"{key}.axes[{axis.name}]",
                    f"sets {param!r}, which axis {other!r} already sets (as {other_param!r}); one parameter, one axis",
                )
            owner[target] = (axis.name, param)


def _max_points(spec: Mapping[str, Any], config: Mapping[str, Any]) -> int:
    limit = spec.get("max_points", config.get("max_points", DEFAULT_MAX_POINTS))
    return limit if isinstance(limit, int) and not isinstance(limit, bool) and limit > 0 else DEFAULT_MAX_POINTS


def _check_size(spec: Mapping[str, Any], grids: list, config: Mapping[str, Any], name: str) -> int:
    """The number of grid cells of the sweep, refused above ``max_points`` before any expansion."""
    limit = spec.get("max_points", config.get("max_points", DEFAULT_MAX_POINTS))
    key = f"sweeps.{name}.max_points" if "max_points" in spec else "max_points"
    if isinstance(limit, bool) or not isinstance(limit, int) or limit < 1:
        raise SweepError(key, f"expected a positive integer, got {limit!r}")
    total = 0
    shapes = []
    for gname, _, _, _, axes, _, _ in grids:
        count = math.prod(len(axis.values) for axis in axes)
        total += count
        shapes.append((gname, [(axis.name, len(axis.values)) for axis in axes]))
    if total > limit:
        described = "; ".join((f"{g}: " if g else "") + " x ".join(f"{n} ({k})" for n, k in axes) for g, axes in shapes)
        raise SweepError(
            f"sweeps.{name}",
            f"{total:,} points ({described}) exceed max_points = {limit:,}; check the axis sizes or raise {key}",
        )
    return total


def _parse_kinematics(spec: Mapping[str, Any], key: str) -> dict[str, Any] | None:
    value = spec.get("kinematics", False)
    if value is False or value is None:
        return None
    if value is True:
        return {}
    if isinstance(value, Mapping):
        return dict(value)
    raise SweepError(f"{key}.kinematics", f"expected true, false or a mapping of options, got {value!r}")


def check_config(config: Mapping[str, Any]) -> None:
    """Structural check of every sweep (fast, no expansion); raises :class:`SweepError`."""
    _parse_fixed(config.get("numerics"), "numerics")
    chunk = config.get("chunk_size", DEFAULT_CHUNK_SIZE)
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise SweepError("chunk_size", f"expected a positive integer, got {chunk!r}")
    for name in sweep_names(config):
        spec, grids = _parsed_grids(config, name)
        _check_size(spec, grids, config, name)
        _parse_fields(spec, f"sweeps.{name}")
        _parse_kinematics(spec, f"sweeps.{name}")
        _sched(spec, config, f"sweeps.{name}")


def _sched(spec: Mapping[str, Any], config: Mapping[str, Any], key: str) -> tuple[int, int | None]:
    chunk_size = spec.get("chunk_size", config.get("chunk_size", DEFAULT_CHUNK_SIZE))
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise SweepError(f"{key}.chunk_size", f"expected a positive integer, got {chunk_size!r}")
    n_chunks = spec.get("n_chunks")
    if n_chunks is not None and (isinstance(n_chunks, bool) or not isinstance(n_chunks, int) or n_chunks < 1):
        raise SweepError(f"{key}.n_chunks", f"expected a positive integer, got {n_chunks!r}")
    return chunk_size, n_chunks


def sweep_names(config: Mapping[str, Any]) -> list[str]:
    return list((config.get("sweeps") or {}).keys())


def _coord_key(value: Any) -> Any:
    return (type(value) is bool, value)


def _sweep_dims(
    spec: Mapping[str, Any], grids: list, key: str
) -> tuple[list[str], dict[str, tuple[str, str]], dict[str, int]]:
    """The sweep's dims (the union of the axis names in order of first appearance, unless ``dims`` declares
    an order), each axis's (units, long_name), and in how many sub-grids each axis is declared."""
    dims: list[str] = []
    axis_meta: dict[str, tuple[str, str]] = {}
    declared_in: dict[str, int] = {}
    for _, _, _, _, axes, _, _ in grids:
        for axis in axes:
            if axis.name not in dims:
                dims.append(axis.name)
                axis_meta[axis.name] = (axis.units, axis.long_name)
            declared_in[axis.name] = declared_in.get(axis.name, 0) + 1
    if "dims" in spec:
        wanted = spec["dims"]
        if not isinstance(wanted, list) or sorted(map(str, wanted)) != sorted(dims):
            raise SweepError(f"{key}.dims", f"must be a permutation of the axes {dims}, got {wanted!r}")
        dims = [str(d) for d in wanted]
    return dims, axis_meta, declared_in


def _apply_derived(derived: list, overrides: dict[str, Any], coords: dict[str, Any], gkey: str, axis_targets) -> None:
    """Set what the sub-grid's derived rules compute at one combination of its axes into ``overrides``.

    A rule may not set a parameter an axis sets: the stored coordinate would then differ from the
    simulated value.
    """
    for rule, args, rule_name in derived:
        exact = rule_name in _EXACT
        try:
            extra = rule({**overrides, **coords}, **args)
        except SweepError:
            raise
        except Exception as exc:  # a rule's own error, e.g. a bad argument
            raise SweepError(f"{gkey}.derived.{rule_name}", f"failed at {coords}: {exc}") from exc
        for param, value in extra.items():
            check_param(param, f"{gkey}.derived.{rule_name}")
            if _target(param) in axis_targets:
                raise SweepError(
                    f"{gkey}.derived.{rule_name}",
                    f"sets {param!r}, which axis {axis_targets[_target(param)]!r} sets: the "
                    "stored coordinate would differ from the simulated value",
                )
            _set(overrides, param, value if exact else _round(value))


def _grid_point(
    grid: tuple, combo: tuple[int, ...], dims: list[str], axis_targets
) -> tuple[dict[str, Any], Any, dict[str, Any]]:
    """The coordinates (in ``dims`` order), the parameters and their resolved dict (what the point id
    hashes) of one combination of a sub-grid's axes.

    A dim that is not an axis of this sub-grid takes its coordinate from the resolved parameter of the
    same name (or ``phys_<dim>``).
    """
    _, gkey, preset, fixed, axes, derived, origin = grid
    coords: dict[str, Any] = {}
    overrides = dict(fixed)
    for axis, index in zip(axes, combo):
        coords[axis.name] = axis.values[index]
        for param, value in axis.assignments(index):
            _set(overrides, param, value)
    _apply_derived(derived, overrides, coords, gkey, axis_targets)
    try:
        params = make_parameters(preset, **overrides)
    except ParameterError as exc:
        where = f" at {coords}" if coords else ""
        source = origin.get(exc.name) or (f"{gkey}.preset" if preset else f"{gkey}.{exc.name}")
        raise SweepError(source, f"{exc}{where}") from None
    resolved = params.to_dict()
    for dim in dims:
        if dim not in coords:
            source = dim if dim in resolved else f"phys_{dim}"
            if source not in resolved:
                raise SweepError(gkey, f"sub-grid has no axis {dim!r} and {dim!r} is not a parameter")
            coords[dim] = _round(resolved[source])
    return {d: coords[d] for d in dims}, params, resolved


def _expand_points(name: str, grids: list, dims: list[str]) -> list[Point]:
    """Every point of every sub-grid, in order of first appearance, deduplicated by point id.

    A point several sub-grids share is kept once and names all of them (``grids``); two different
    parameter sets at the same coordinates are an error.
    """
    order: list[str] = []
    seen: dict[str, Point] = {}
    members: dict[str, list[str]] = {}
    cells: dict[tuple, str] = {}
    for grid in grids:
        gname, gkey, axes = grid[0], grid[1], grid[4]
        axis_targets = {_target(param): axis.name for axis in axes for param, _ in axis.sets}
        for combo in itertools.product(*[range(len(a.values)) for a in axes]):
            coords, params, resolved = _grid_point(grid, combo, dims, axis_targets)
            pid = point_id_of(resolved)
            cell = tuple(_coord_key(coords[d]) for d in dims)
            if cell in cells and cells[cell] != pid:
                raise SweepError(
                    gkey,
                    f"two different parameter sets share the coordinates {coords}; add an axis that tells them apart",
                )
            cells[cell] = pid
            if pid in seen:
                if gname not in members[pid]:
                    members[pid].append(gname)
                continue
            seen[pid] = Point(sweep=name, point_id=pid, coords=coords, params=params, grid=gname)
            members[pid] = [gname]
            order.append(pid)
    return [dataclasses.replace(seen[pid], grids=tuple(members[pid])) for pid in order]


def _sweep_coords(
    points: list[Point], dims: list[str], sort_all: bool, declared_in: Mapping[str, int]
) -> dict[str, tuple[Any, ...]]:
    """Each dim's distinct coordinate values, in order of first appearance; sorted where sub-grids (or
    repeated declarations) contribute to the axis, so that their union is ordered."""
    coords_out: dict[str, tuple[Any, ...]] = {}
    for dim in dims:
        values: list[Any] = []
        keys: set = set()
        for p in points:
            k = _coord_key(p.coords[dim])
            if k not in keys:
                keys.add(k)
                values.append(p.coords[dim])
        if sort_all or declared_in.get(dim, 0) != 1:
            try:
                values.sort()
            except TypeError:
                pass
        coords_out[dim] = tuple(values)
    return coords_out


def expand_sweep(config: Mapping[str, Any], name: str) -> Sweep:
    """Expand sweep ``name`` of ``config`` into its points (deterministic, deduplicated)."""
    spec, grids = _parsed_grids(config, name)
    key = f"sweeps.{name}"
    _check_size(spec, grids, config, name)
    fields = _parse_fields(spec, key)
    kinematics = _parse_kinematics(spec, key)
    if kinematics is not None and not fields.wanted:
        raise SweepError(
            f"{key}.kinematics", "the wave kinematics need stored fields; set fields: [kappa, r2, r3, u2, u3]"
        )
    chunk_size, n_chunks = _sched(spec, config, key)
    dims, axis_meta, declared_in = _sweep_dims(spec, grids, key)
    points = _expand_points(name, grids, dims)
    coords_out = _sweep_coords(points, dims, sort_all=len(grids) > 1, declared_in=declared_in)

    if fields.wanted and fields.s_report is None and len({p.params.N for p in points}) > 1:
        raise SweepError(
            f"{key}.s_report",
            "N varies across the sweep and fields are stored: set s_report to resample fields onto a common grid",
        )
    if n_chunks is None:
        n_chunks = default_n_chunks(len(points), chunk_size)
    attrs = dict(spec.get("attrs") or {})
    layout = spec.get("layout", "grid")
    if layout not in ("grid", "points"):
        raise SweepError(f"{key}.layout", f"expected 'grid' or 'points', got {layout!r}")
    return Sweep(
        name=name,
        dims=tuple(dims),
        coords=coords_out,
        dim_meta=axis_meta,
        points=tuple(points),
        fields=fields,
        chunk_size=chunk_size,
        n_chunks=n_chunks,
        attrs=attrs,
        config_hash=config_hash(
            {"sweep": spec, "numerics": config.get("numerics") or {}, "numerics_version": NUMERICS_VERSION}
        ),
        long_name=str(spec.get("long_name", name)),
        layout=layout,
        grid_names=tuple(g[0] for g in grids if g[0]),
        kinematics=kinematics,
        aggregate_fields=bool(spec.get("aggregate_fields", len(points) == 1 and not dims)),
    )


class SweepIndex:
    """Lazy, cached expansion of the sweeps of one config (used by the Snakefile)."""

    def __init__(self, config: Mapping[str, Any]):
        self.config = config
        self._cache: dict[str, Sweep] = {}

    def __getitem__(self, name: str) -> Sweep:
        if name not in self._cache:
            self._cache[name] = expand_sweep(self.config, name)
        return self._cache[name]

    @property
    def names(self) -> list[str]:
        return sweep_names(self.config)

    def find_point(self, pid: str) -> Point:
        """The point with id ``pid`` in any sweep (expands sweeps until found)."""
        for name in self.names:
            sweep = self[name]
            if pid in sweep._by_id:
                return sweep.point(pid)
        raise KeyError(f"no sweep of this config has a point {pid!r}")
