"""One function per workflow job (called from ``workflow/scripts``; no Snakemake objects in here).

Every function takes plain values (the config mapping, names, paths), sends its output to the
job's log file and writes its outputs atomically.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from .io import logged
from .sweeps import SweepIndex

__all__ = [
    "simulate_chunk",
    "aggregate",
    "kinematics_sweep",
    "analysis",
    "dependent_sweep",
    "headline",
]


def _results(config: Mapping[str, Any]) -> str:
    return str(config["results_dir"])


def simulate_chunk(config: Mapping[str, Any], sweep: str, chunk: str, manifest: str, log: str) -> None:
    from .jobs import run_chunk

    with logged(log):
        run_chunk(
            SweepIndex(config)[sweep],
            chunk,
            _results(config),
            marker=manifest,
            retry_failed=bool(config["retry_failed"]),
            batch_size=int(config["sim_batch"]),
            simulator=config.get("simulator"),
        )


def aggregate(config: Mapping[str, Any], sweep: str, manifests: Sequence[str], output: str, log: str) -> None:
    from .aggregate import write_aggregate

    with logged(log):
        write_aggregate(SweepIndex(config)[sweep], _results(config), output, config, manifests=list(manifests))


def kinematics_sweep(config: Mapping[str, Any], sweep: str, output: str, log: str, threads: int = 1) -> None:
    from .kinematics import run_kinematics_sweep

    with logged(log):
        run_kinematics_sweep(SweepIndex(config)[sweep], _results(config), output, config, workers=threads)


def analysis(
    config: Mapping[str, Any], analysis_id: str, inputs: Mapping[str, str], output: str, log: str, code_hash: str = ""
) -> None:
    from .catalogue import analysis_product
    from .products import run_analysis

    with logged(log):
        options = (config.get("analysis") or {}).get(analysis_product(analysis_id).options_id) or {}
        run_analysis(analysis_id, dict(inputs), output, options, config, code_hash=code_hash)


def dependent_sweep(
    config: Mapping[str, Any], sweep_id: str, source: str, output: str, log: str, threads: int = 1
) -> None:
    from .catalogue import DEPENDENT_SWEEPS
    from .products import run_dependent_sweep

    dep = next(d for d in DEPENDENT_SWEEPS if d.id == sweep_id)
    with logged(log):
        run_dependent_sweep(
            dep,
            source,
            _results(config),
            output,
            config,
            batch_size=int(config["sim_batch"]),
            simulator=config.get("simulator"),
            workers=threads,
        )


def headline(tables: Sequence[str], csv_path: str, md_path: str, log: str) -> None:
    from ..analysis.headline import counts_line, verdict_counts
    from .products import write_headline

    with logged(log):
        table = write_headline(list(tables), csv_path, md_path)
        print(f"headline table, {table.sizes['row']} rows: {counts_line(verdict_counts(table['verdict'].values))}")


def uncertainty_table(product: str, csv_path: str, md_path: str, log: str) -> None:
    """``results/tables/uncertainty.{csv,md}`` from the uncertainty product (undulate.analysis.uncertainty)."""
    import xarray as xr

    from ..analysis.uncertainty import render_table
    from .io import write_text

    with logged(log):
        with xr.open_dataset(product) as ds:
            csv_text, md_text = render_table(ds.load())
        write_text(csv_path, csv_text)
        write_text(md_path, md_text)
        print(f"uncertainty table: {csv_text.count(chr(10)) - 1} rows -> {csv_path}")
