"""A sweep's config entry read and checked, before any point is expanded: its sub-grids (axes,
fixed parameters, preset, derived rules, where each parameter was set), its size against
``max_points``, its kinematics and scheduling options (:func:`check_config` checks every sweep).

This module needs only the standard library and the model's parameters (it runs while
Snakemake parses the workflow).
"""

from __future__ import annotations

import math
from typing import Any, Mapping, NamedTuple

from ..model.parameters import PRESETS
from .axes import AMPLITUDE, DEFAULT_MAX_POINTS, Axis, SweepError, check_param, check_value, parse_axis
from .derived_registry import parse_derived
from .field_spec import parse_fields

__all__ = [
    "DEFAULT_CHUNK_SIZE",
    "SWEEP_KEYS",
    "SubGrid",
    "axis_target",
    "parsed_grids",
    "check_size",
    "parse_kinematics",
    "scheduling",
    "check_config",
    "sweep_names",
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
_GRID_KEYS = {"name", "preset", "fixed", "axes", "derived"}


class SubGrid(NamedTuple):
    """One sub-grid of a sweep as parsed (the whole sweep when it declares ``axes``)."""

    name: str  # "" for a sweep without ``grids``
    key: str  # its config key path, for messages
    preset: Any
    fixed: dict[str, Any]  # numerics, then the sweep's and the sub-grid's fixed parameters
    axes: list[Axis]
    derived: list  # (rule, args, name) of the sweep's rules, then the sub-grid's
    origin: dict[str, str]  # parameter -> the config key that set it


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


def parsed_grids(config: Mapping[str, Any], name: str) -> tuple[Mapping[str, Any], list[SubGrid]]:
    """The config entry of sweep ``name`` and its sub-grids, each checked (axes, fixed, preset, derived)."""
    spec = _sweep_config(config, name)
    key = f"sweeps.{name}"
    numerics = _parse_fixed(config.get("numerics"), "numerics")
    fixed = _parse_fixed(spec.get("fixed"), f"{key}.fixed")
    preset = _check_preset(spec.get("preset"), f"{key}.preset")
    derived = parse_derived(spec.get("derived"), f"{key}.derived")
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
        gderived = derived + parse_derived(grid.get("derived"), f"{gkey}.derived") if grid["name"] else derived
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
        grids.append(SubGrid(grid["name"], gkey, gpreset, gfixed, axes, gderived, origin))
    return spec, grids


def axis_target(param: str) -> str:
    """What a parameter sets, A0 and c0 being one amplitude (two axes may not set one target)."""
    return "A0/c0" if param in AMPLITUDE else param


def _check_axis_targets(axes: list[Axis], key: str) -> None:
    """Two axes may not set one parameter (directly, through ``param``/``paired``, or A0 beside c0):
    the later would win, the grid collapse and a stored coordinate differ from what was simulated."""
    owner: dict[str, tuple[str, str]] = {}
    for axis in axes:
        for param, _ in axis.sets:
            target = axis_target(param)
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


def check_size(spec: Mapping[str, Any], grids: list[SubGrid], config: Mapping[str, Any], name: str) -> int:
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


def parse_kinematics(spec: Mapping[str, Any], key: str) -> dict[str, Any] | None:
    """The options of the sweep's wave kinematics ({} for ``true``), None when it asks for none."""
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
        spec, grids = parsed_grids(config, name)
        check_size(spec, grids, config, name)
        parse_fields(spec, f"sweeps.{name}")
        parse_kinematics(spec, f"sweeps.{name}")
        scheduling(spec, config, f"sweeps.{name}")


def scheduling(spec: Mapping[str, Any], config: Mapping[str, Any], key: str) -> tuple[int, int | None]:
    """(chunk_size, n_chunks) of a sweep, checked; n_chunks None: chosen from the point count."""
    chunk_size = spec.get("chunk_size", config.get("chunk_size", DEFAULT_CHUNK_SIZE))
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise SweepError(f"{key}.chunk_size", f"expected a positive integer, got {chunk_size!r}")
    n_chunks = spec.get("n_chunks")
    if n_chunks is not None and (isinstance(n_chunks, bool) or not isinstance(n_chunks, int) or n_chunks < 1):
        raise SweepError(f"{key}.n_chunks", f"expected a positive integer, got {n_chunks!r}")
    return chunk_size, n_chunks


def sweep_names(config: Mapping[str, Any]) -> list[str]:
    return list((config.get("sweeps") or {}).keys())
