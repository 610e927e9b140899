"""The one door of the pipeline configuration: read, typed, checked for meaning, before any job.

:func:`prepare_config` is what the Snakefile runs right after Snakemake has read the configfiles
(and what :func:`load_config` runs for Python callers); every refusal is a :class:`ConfigError`
naming the config key path (``sweeps.S8.axes[0][E].values[0]``) or the file and line:

1. **the files** (:func:`check_configfiles`): each configfile is read again with a loader that
   refuses a key given twice in one mapping (YAML itself keeps the last one silently);
2. **YAML 1.1 exponents** (:func:`check_strings`): PyYAML, and so Snakemake, reads ``1.0e5`` and
   ``1e-3`` as *strings* (a YAML 1.1 float needs a decimal point and a signed exponent).  Such a
   string is refused wherever it appears, with the spelling that works (``1.0e+5``); nothing
   converts it behind the user's back (docs/CHOICES.md, "Configuration");
3. **defaults** (:func:`fill_defaults`): every default of a top-level key and of ``resources``
   comes from ``workflow/schemas/config.schema.yaml`` (the one place they are written);
4. **meaning** (:func:`check_meaning`, then the JSON schema for the rest, :func:`check_schema`):
   the sweeps (:func:`undulate.pipeline.sweeps.check_config`: types, ranges, parameter names, axes that set one parameter twice, derived rules from the
   registry only), stored ``fields`` that name variables a simulation has, and the options of
   ``kinematics``, ``analysis.<id>`` and ``figures.<id>`` against the declarations beside their
   registry entries (:mod:`undulate.pipeline.catalogue`);
5. **size**, per sweep once it is expanded (:func:`check_sweep_resources`): a point whose output
   arrays or run time cannot fit its chunk job's ``mem_mb`` / ``runtime`` is refused before it runs.

No configuration string is ever imported: derived rules are names of the registry
:func:`undulate.pipeline.sweeps.derived_rules`.
"""

from __future__ import annotations

import functools
import math
import os
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from ..model.parameters import Parameters, output_bytes, run_cost
from .options import YAML11_EXPONENT, ConfigError, check_options, exponent_message
from .schema import SCHEMA_PATH, _object_defaults, load_yaml, schema, schema_default
from .sweeps import Sweep, check_config

__all__ = [
    "ConfigError",
    "SCHEMA_PATH",
    "schema",
    "schema_default",
    "fill_defaults",
    "check_configfiles",
    "check_strings",
    "check_meaning",
    "check_schema",
    "prepare_config",
    "load_config",
    "load_yaml",
    "field_variables",
    "sweep_resources",
    "check_sweep_resources",
    "JOB_BASE_MB",
]

#: keys whose values are free text (a number-like string there is meant as text)
_TEXT_KEYS = frozenset({"long_name", "description", "units", "results_dir", "title", "grid_note", "simulator"})

#: resident size of a simulation job before its results (Python, numpy, scipy, xarray, netCDF;
#: measured about 200 MB, README "Memory")
JOB_BASE_MB = 250


def fill_defaults(config: dict[str, Any]) -> dict[str, Any]:
    """Fill, in place, every top-level and ``resources`` default from the schema; returns ``config``."""
    top = schema()
    for name, value in _object_defaults(top).items():
        config.setdefault(name, value)
    resources = top["properties"]["resources"]
    if isinstance(config.get("resources", {}), Mapping):
        config["resources"] = {**_object_defaults(resources), **(config.get("resources") or {})}
    return config


def sweep_resources(config: Mapping[str, Any], name: str) -> dict[str, Any]:
    """``sweeps.<name>.resources`` over the schema's defaults (minutes_per_point, mem_mb)."""
    spec = (config.get("sweeps") or {}).get(name) or {}
    own = spec.get("resources") or {} if isinstance(spec, Mapping) else {}
    return {**_object_defaults(schema()["$defs"]["sweep"]["properties"]["resources"]), **own}


# --------------------------------------------------------------------------- the files


def check_configfiles(paths: Iterable[str | os.PathLike]) -> None:
    """Read every configfile again, strictly (Snakemake's own reading drops repeated keys silently)."""
    for path in paths:
        if Path(path).exists():
            load_yaml(path)


def _merge(base: Any, over: Any) -> Any:
    # Snakemake's update_config: mappings merge key by key, anything else is replaced
    if isinstance(base, Mapping) and isinstance(over, Mapping):
        out = dict(base)
        for key, value in over.items():
            out[key] = _merge(base.get(key), value) if key in base else value
        return out
    return over


def load_config(
    paths: Sequence[str | os.PathLike],
    overrides: Mapping[str, Any] | None = None,
    default_configfile: str | os.PathLike | None = "config/config.yaml",
) -> dict[str, Any]:
    """The config Snakemake would build from ``--configfile paths --config overrides``, checked.

    Like the Snakefile, ``default_configfile`` (relative paths: to the repository) is read first
    and the files are merged over it in order; then :func:`prepare_config`.
    """
    files = []
    if default_configfile is not None:
        default = Path(default_configfile)
        if not default.is_absolute():
            default = SCHEMA_PATH.parents[2] / default
        files.append(default)
    files += [Path(p) for p in paths if Path(p).resolve() not in {f.resolve() for f in files}]
    config: dict[str, Any] = {}
    for path in files:
        data = load_yaml(path) or {}
        if not isinstance(data, Mapping):
            raise ConfigError(str(path), f"a configfile must be a mapping of keys, got {type(data).__name__}")
        config = _merge(config, data)
    config = _merge(config, dict(overrides or {}))
    return prepare_config(config, [])


# --------------------------------------------------------------------------- strings that are numbers


def check_strings(value: Any, path: str = "") -> None:
    """Refuse every YAML 1.1 exponent string (``1.0e5``, ``1e-3``) outside free-text keys."""
    if isinstance(value, Mapping):
        for key, item in value.items():
            if key in _TEXT_KEYS:
                continue
            check_strings(item, f"{path}.{key}" if path else str(key))
    elif isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            # a named list item (an axis, a sub-grid) is addressed as the sweep language does: [i][name]
            name = item.get("name") if isinstance(item, Mapping) else None
            check_strings(item, f"{path}[{i}]" + (f"[{name}]" if isinstance(name, str) else ""))
    elif isinstance(value, str) and YAML11_EXPONENT.match(value.strip()):
        raise ConfigError(path, exponent_message(value))


# --------------------------------------------------------------------------- meaning


@functools.lru_cache(maxsize=1)
def field_variables() -> tuple[str, ...]:
    """Names of the variables with dims a single run's dataset holds (what ``fields`` may list)."""
    from ..model.results import VARIABLE_META

    return tuple(VARIABLE_META)


def _check_fields(spec: Mapping[str, Any], key: str) -> None:
    fields = spec.get("fields")
    if isinstance(fields, list):
        known = field_variables()
        for i, name in enumerate(fields):
            if isinstance(name, str) and name not in known:
                raise ConfigError(
                    f"{key}.fields[{i}]",
                    f"no variable {name!r} in a simulation's result; choose from {', '.join(known)}",
                )


def _check_registry_options(config: Mapping[str, Any]) -> None:
    from . import catalogue

    for section, declared in (("analysis", catalogue.ANALYSIS_OPTIONS), ("figures", catalogue.FIGURE_OPTIONS)):
        given = config.get(section)
        if given is None:
            continue
        if not isinstance(given, Mapping):
            raise ConfigError(section, f"expected a mapping of {section} ids to options, got {given!r}")
        for entry, options in given.items():
            borrowed = (
                catalogue.analysis_product(entry).options_from if section == "analysis" and entry in declared else None
            )
            if borrowed:
                # name the first option given, as every other refused option is named
                culprit = next(iter(options), None) if isinstance(options, Mapping) else None
                raise ConfigError(
                    f"{section}.{entry}" + (f".{culprit}" if culprit is not None else ""),
                    f"this analysis reads the options of analysis.{borrowed}; set them there",
                )
            if entry not in declared:
                raise ConfigError(
                    f"{section}.{entry}",
                    f"no {'analysis' if section == 'analysis' else 'figure'} "
                    f"of that id; known: {', '.join(sorted(declared))}",
                )
            check_options(declared[entry], options, f"{section}.{entry}")


def check_meaning(config: Mapping[str, Any]) -> None:
    """Sweeps, stored fields and every declared option (no expansion; milliseconds)."""
    from .catalogue import KINEMATICS_OPTIONS

    check_config(config)
    for name, spec in (config.get("sweeps") or {}).items():
        if not isinstance(spec, Mapping):
            continue
        key = f"sweeps.{name}"
        _check_fields(spec, key)
        kinematics = spec.get("kinematics")
        if isinstance(kinematics, Mapping):
            check_options(KINEMATICS_OPTIONS, kinematics, f"{key}.kinematics")
    _check_registry_options(config)


def check_schema(config: Mapping[str, Any]) -> None:
    """The JSON schema, with the error's key path (what the checks above do not cover, e.g. ``sim_batch``)."""
    try:
        import jsonschema
    except ImportError:  # Snakemake's validate still runs the schema in the workflow
        return
    validator = jsonschema.Draft202012Validator(schema())
    error = jsonschema.exceptions.best_match(validator.iter_errors(config))
    if error is not None:
        path = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in error.absolute_path).lstrip(".")
        raise ConfigError(path or "(top level)", error.message)


def prepare_config(config: dict[str, Any], configfiles: Iterable[str | os.PathLike] = ()) -> dict[str, Any]:
    """Check ``config`` (in place: defaults filled) as the Snakefile does; returns it."""
    check_configfiles(configfiles)
    if not isinstance(config, Mapping):
        raise ConfigError("", f"the configuration must be a mapping, got {config!r}")
    check_strings(config)
    fill_defaults(config)
    check_meaning(config)
    check_schema(config)
    return config


# --------------------------------------------------------------------------- size of a point against its job


def _mb(nbytes: float) -> float:
    return nbytes / 2**20


def check_sweep_resources(sweep: Sweep, config: Mapping[str, Any], batch: int | None = None) -> None:
    """Refuse a sweep with a point that cannot fit its chunk job (memory or wall time), before it runs.

    Memory: a job holds one batch of ``sim_batch`` results (:func:`undulate.model.parameters.output_bytes`)
    over :data:`JOB_BASE_MB`, against ``sweeps.<name>.resources.mem_mb``.  Time: the fastest
    plausible cost of every point of a chunk (:func:`undulate.model.parameters.run_cost`, a lower
    bound) against the chunk's request ``1.5 x minutes_per_point x points + 5`` minutes.
    """
    resources = sweep_resources(config, sweep.name)
    batch = int(batch if batch is not None else config.get("sim_batch") or schema_default("sim_batch"))
    mem_mb = resources["mem_mb"]
    key = f"sweeps.{sweep.name}"
    worst = max(sweep.points, key=lambda p: output_bytes(p.params), default=None)
    if worst is not None:
        size = _mb(output_bytes(worst.params))
        need = JOB_BASE_MB + min(batch, sweep.chunk_size, len(sweep.points)) * size
        if need > mem_mb:
            raise ConfigError(
                f"{key}.resources.mem_mb",
                _too_big(
                    worst,
                    f"{size:,.0f} MB of output arrays per "
                    f"point, {need:,.0f} MB for a job of {min(batch, len(sweep.points))} at once",
                    mem_mb,
                ),
            )
    for chunk, ids in sweep.chunks().items():
        minutes = sum(run_cost(sweep.point(pid).params) for pid in ids) / 60.0
        allowed = math.ceil(1.5 * resources["minutes_per_point"] * len(ids)) + 5
        if minutes > allowed:
            slow = max((sweep.point(pid) for pid in ids), key=lambda p: run_cost(p.params))
            raise ConfigError(
                f"{key}.resources.minutes_per_point",
                f"chunk {chunk} needs at least {minutes:,.0f} min ({len(ids)} points; the slowest, "
                f"{_describe(slow.params)}, at least {run_cost(slow.params) / 60:,.1f} min) but its job "
                f"asks for {allowed} min; check T, dt and N, or raise minutes_per_point",
            )


def _describe(p: Parameters) -> str:
    return f"N = {p.N}, dt = {p.dt:g}, T = {p.T:g}, dt_report = {p.dt_report:g}"


def _too_big(point, what: str, mem_mb: float) -> str:
    return (
        f"a point ({_describe(point.params)}) does not fit the job's mem_mb = {mem_mb:,}: {what}; "
        "check T, dt_report and N, or raise mem_mb"
    )
