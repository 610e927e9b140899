"""Jobs of the analysis stage: sweep-level analysis products, dependent sweeps and the headline
table.  Each is one function the workflow calls with plain paths (the wave kinematics of the
points, the stage before, are :mod:`.kinematics`).

* :func:`run_analysis` opens the named inputs of a registered :class:`~.catalogue.Analysis`,
  calls its compute function and writes ``results/analysis/<id>.nc`` (and ``.csv``) with provenance.
* :func:`run_dependent_sweep` simulates the points an analysis chose (e.g. reruns at off-grid optima).
* :func:`write_headline` concatenates every chapter's headline rows into the table.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence

from .io import netcdf_attr, write_netcdf, write_text
from .jobs import DEFAULT_BATCH_SIZE, run_points
from .provenance import provenance_attrs, resolve
from .sweeps import expand_sweep

if TYPE_CHECKING:  # the registry is imported where it is used: the fingerprints of the kinematics,
    # headline and dependent-sweep jobs follow this module's imports, and an edit of a figure's
    # registry entry must not rerun them (each rule carries its own entry's hash)
    from .catalogue import DependentSweep

__all__ = [
    "run_analysis",
    "run_dependent_sweep",
    "dependent_sweep_config",
    "write_headline",
]


def _open(inputs: Mapping[str, str | Path]) -> dict[str, Any]:
    import xarray as xr

    out: dict[str, Any] = {}
    for name, path in inputs.items():
        path = Path(path)
        if path.suffix == ".nc":
            with xr.open_dataset(path) as ds:
                out[name] = ds.load()
        else:
            out[name] = path
    return out


def run_analysis(
    analysis_id: str,
    inputs: Mapping[str, str | Path],
    output: str | Path,
    options: Mapping[str, Any] | None = None,
    config: Mapping[str, Any] | None = None,
    code_hash: str = "",
) -> Any:
    """Compute analysis ``analysis_id`` from its named input files and write it with provenance."""
    tic = time.perf_counter()
    from .catalogue import analysis_product

    product = analysis_product(analysis_id)
    compute = resolve(product.compute)
    ds = compute(_open(inputs), dict(options or {}))
    for name, var in ds.variables.items():
        if name not in ds.dims and "long_name" not in var.attrs:
            raise ValueError(
                f"analysis {analysis_id}: variable {name!r} has no long_name (every variable of an "
                "analysis product carries units and long_name)"
            )
    attrs = {k: netcdf_attr(v) for k, v in ds.attrs.items()}
    attrs.update(provenance_attrs(config))
    attrs.update(
        analysis=analysis_id,
        title=product.title,
        compute=product.compute,
        code_hash=code_hash,
        inputs=", ".join(f"{k}={Path(v).name}" for k, v in inputs.items()),
        options=netcdf_attr(dict(options or {})),
        compute_time_s=round(time.perf_counter() - tic, 3),
    )
    ds.attrs = attrs
    output = Path(output)
    encoding = {name: {"dtype": str} for name, var in ds.variables.items() if var.dtype == object}
    write_netcdf(output, ds, encoding=encoding or None)
    if product.format == "csv":
        frame = ds.to_dataframe() if ds.dims else ds.expand_dims("row").to_dataframe()
        write_text(output.with_suffix(".csv"), frame.to_csv())
    return ds


def _base_spec(dep: DependentSweep, config: Mapping[str, Any]) -> tuple[str | None, dict[str, Any]]:
    """(preset, fixed) of ``dep``: its own, over those of the config sweep ``dep.base`` if it names one."""
    if not dep.base:
        return dep.preset, dict(dep.fixed)
    base = (config.get("sweeps") or {}).get(dep.base)
    if not isinstance(base, Mapping):
        raise KeyError(f"dependent sweep {dep.id}: its base sweep {dep.base!r} is not in the config's sweeps")
    if "grids" in base:
        raise ValueError(
            f"dependent sweep {dep.id}: its base sweep {dep.base!r} has sub-grids, whose presets and fixed "
            "parameters differ; name a sweep with one grid"
        )
    return dep.preset or base.get("preset"), {**dict(base.get("fixed") or {}), **dict(dep.fixed)}


def dependent_sweep_config(dep: DependentSweep, source: Any, config: Mapping[str, Any]) -> dict[str, Any]:
    """The sweep config of ``dep``: one point per entry of the ``source`` Dataset (dim ``point``)."""
    labels = [str(v) for v in (source["label"].values if "label" in source else range(source.sizes["point"]))]
    overrides = [v for v in source.data_vars if v != "label" and source[v].dims == ("point",)]
    table = {
        label: {
            name: float(source[name].values[i]) for name in overrides if math.isfinite(float(source[name].values[i]))
        }
        for i, label in enumerate(labels)
    }
    preset, fixed = _base_spec(dep, config)
    spec = {
        "long_name": dep.title,
        "fixed": fixed,
        "layout": "points",
        "fields": dep.fields,
        "aggregate_fields": dep.fields not in (None, False, "none", []),
        "axes": [{"name": "label", "param": None, "values": labels, "long_name": "point chosen by " + dep.source}],
        "derived": [
            {"rule": "table_lookup_exact" if dep.exact else "table_lookup", "args": {"key": "label", "table": table}}
        ],
    }
    if preset:
        spec["preset"] = preset
    if dep.fields_dtype:
        spec["fields_dtype"] = dep.fields_dtype
    return {**{k: v for k, v in config.items() if k != "sweeps"}, "sweeps": {dep.id: spec}}


def run_dependent_sweep(
    dep: DependentSweep,
    source_path: str | Path,
    results_dir: str | Path,
    output: str | Path,
    config: Mapping[str, Any],
    *,
    batch_size: int = DEFAULT_BATCH_SIZE,
    simulator: str | None = None,
    workers: int = 1,
) -> Any:
    """Simulate (or reuse from the cache) the points chosen by ``dep.source`` and aggregate them,
    in ``workers`` processes (the job's threads).

    The aggregate's attributes ``n_simulated`` and ``n_reused`` say how many points this job
    simulated and how many the point store served; a source without points gives an aggregate
    without points, and nothing is simulated.
    """
    import dataclasses

    import xarray as xr

    from .aggregate import write_aggregate

    with xr.open_dataset(source_path) as ds:
        source = ds.load()
    if not source.sizes.get("point", 0):
        return _empty_dependent(dep, output, config)
    cfg = dependent_sweep_config(dep, source, config)
    sweep = expand_sweep(cfg, dep.id)
    done = run_points(
        list(sweep.points), results_dir, sweep.fields, batch_size=batch_size, simulator=simulator, workers=workers
    )
    work = {
        "n_simulated": len(done["simulated"]),
        "n_reused": len(done["cached"]),
        "simulation_time_s": round(float(done["sim_time_s"]), 3),
    }
    sweep = dataclasses.replace(sweep, attrs={**sweep.attrs, **work})
    return write_aggregate(sweep, results_dir, output, cfg)


def _empty_dependent(dep: DependentSweep, output: str | Path, config: Mapping[str, Any]) -> Any:
    """The aggregate of a dependent sweep whose source chose no points (dim ``point`` of length 0)."""
    import numpy as np
    import xarray as xr

    ds = xr.Dataset(coords={"point": ("point", np.arange(0), {"long_name": "sweep point index"})})
    ds.attrs = {k: netcdf_attr(v) for k, v in provenance_attrs(config).items()}
    ds.attrs.update(
        sweep=dep.id,
        sweep_long_name=dep.title,
        layout="points",
        n_points=0,
        n_ok=0,
        n_failed=0,
        n_missing=0,
        n_simulated=0,
        n_reused=0,
        simulation_time_s=0.0,
    )
    write_netcdf(output, ds)
    return ds


def write_headline(tables: Sequence[str | Path], csv_path: str | Path, md_path: str | Path) -> Any:
    """Concatenate the chapters' headline rows into ``headline.csv`` and ``headline.md``."""
    import xarray as xr

    from ..analysis.headline import COLUMNS, concat_tables, render_markdown

    parts = []
    for path in tables:
        with xr.open_dataset(path) as ds:
            parts.append(ds.load())
    table = concat_tables(parts)
    frame = table.to_dataframe()
    columns = [
        c
        for c in (
            "figure",
            "quantity",
            "thesis",
            "thesis_value",
            "reproduced",
            "tolerance",
            "passed",
            "verdict",
            "note",
        )
        if c in frame.columns
    ]
    assert set(COLUMNS) <= set(columns)
    write_text(csv_path, frame[columns].to_csv(index=False))
    write_text(md_path, render_markdown(table))
    return table
