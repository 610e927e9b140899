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
have their own modules, as do the axes (:mod:`.axes`), the derived rules
(:mod:`.derived_registry`), the field selection (:mod:`.field_spec`) and the reading and checking
of a sweep's config entry (:mod:`.sweep_spec`); this module expands a sweep into its points.

Size: a sweep's point count is the product of its axis lengths, checked *before* expansion;
above ``max_points`` (top-level config key, default :data:`DEFAULT_MAX_POINTS`, or per sweep)
the sweep is refused at once, naming the axes and the count.

This module needs only the standard library and the model's parameters (it runs while
Snakemake parses the workflow).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
from dataclasses import dataclass, field
from typing import Any, Mapping

from ..model.parameters import NUMERICS_VERSION, ParameterError, Parameters, make_parameters
from .axes import AXIS_METADATA, DEFAULT_MAX_POINTS, Axis, SweepError, check_param
from .chunking import chunk_buckets, default_n_chunks
from .derived_registry import derived_rules, is_exact, register_derived
from .field_spec import FieldSpec, parse_fields
from .identity import canonical_json, config_hash, point_id, point_id_of, round_float
from .sweep_spec import (
    DEFAULT_CHUNK_SIZE,
    SWEEP_KEYS,
    SubGrid,
    axis_target,
    check_config,
    check_size,
    parse_kinematics,
    parsed_grids,
    scheduling,
    sweep_names,
)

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
    "DEFAULT_MAX_POINTS",
    "SWEEP_KEYS",
    "SweepIndex",
]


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


def _set(overrides: dict[str, Any], param: str, value: Any) -> None:
    # A0 and c0 are alternative spellings of one amplitude: the later one wins.
    if param == "c0":
        overrides.pop("A0", None)
    elif param == "A0":
        overrides.pop("c0", None)
    overrides[param] = value


def _coord_key(value: Any) -> Any:
    return (type(value) is bool, value)


def _sweep_dims(
    spec: Mapping[str, Any], grids: list[SubGrid], key: str
) -> tuple[list[str], dict[str, tuple[str, str]], dict[str, int]]:
    """The sweep's dims (the union of the axis names in order of first appearance, unless ``dims`` declares
    an order), each axis's (units, long_name), and in how many sub-grids each axis is declared."""
    dims: list[str] = []
    axis_meta: dict[str, tuple[str, str]] = {}
    declared_in: dict[str, int] = {}
    for grid in grids:
        for axis in grid.axes:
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
        exact = is_exact(rule_name)
        try:
            extra = rule({**overrides, **coords}, **args)
        except SweepError:
            raise
        except Exception as exc:  # a rule's own error, e.g. a bad argument
            raise SweepError(f"{gkey}.derived.{rule_name}", f"failed at {coords}: {exc}") from exc
        for param, value in extra.items():
            check_param(param, f"{gkey}.derived.{rule_name}")
            if axis_target(param) in axis_targets:
                raise SweepError(
                    f"{gkey}.derived.{rule_name}",
                    f"sets {param!r}, which axis {axis_targets[axis_target(param)]!r} sets: the "
                    "stored coordinate would differ from the simulated value",
                )
            _set(overrides, param, value if exact else round_float(value))


def _grid_point(
    grid: SubGrid, combo: tuple[int, ...], dims: list[str], axis_targets
) -> tuple[dict[str, Any], Any, dict[str, Any]]:
    """The coordinates (in ``dims`` order), the parameters and their resolved dict (what the point id
    hashes) of one combination of a sub-grid's axes.

    A dim that is not an axis of this sub-grid takes its coordinate from the resolved parameter of the
    same name (or ``phys_<dim>``).
    """
    gkey, preset, fixed, axes, derived, origin = grid.key, grid.preset, grid.fixed, grid.axes, grid.derived, grid.origin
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
            coords[dim] = round_float(resolved[source])
    return {d: coords[d] for d in dims}, params, resolved


def _expand_points(name: str, grids: list[SubGrid], dims: list[str]) -> list[Point]:
    """Every point of every sub-grid, in order of first appearance, deduplicated by point id.

    A point several sub-grids share is kept once and names all of them (``grids``); two different
    parameter sets at the same coordinates are an error.
    """
    order: list[str] = []
    seen: dict[str, Point] = {}
    members: dict[str, list[str]] = {}
    cells: dict[tuple, str] = {}
    for grid in grids:
        gname, gkey, axes = grid.name, grid.key, grid.axes
        axis_targets = {axis_target(param): axis.name for axis in axes for param, _ in axis.sets}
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
    spec, grids = parsed_grids(config, name)
    key = f"sweeps.{name}"
    check_size(spec, grids, config, name)
    fields = parse_fields(spec, key)
    kinematics = parse_kinematics(spec, key)
    if kinematics is not None and not fields.wanted:
        raise SweepError(
            f"{key}.kinematics", "the wave kinematics need stored fields; set fields: [kappa, r2, r3, u2, u3]"
        )
    chunk_size, n_chunks = scheduling(spec, config, key)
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
        grid_names=tuple(g.name for g in grids if g.name),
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
