"""One function per workflow job (called from ``workflow/scripts``; no Snakemake objects in here).

Every function takes plain values (the config mapping, names, paths), sends its output to the
job's log file and writes its outputs atomically.
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from .io import logged
from .sweeps import SweepIndex

__all__ = ["simulate_chunk", "recompute_point", "aggregate", "kinematics_chunk", "aggregate_kinematics",
           "analysis", "dependent_sweep", "headline"]


def _results(config: Mapping[str, Any]) -> str:
    return str(config["results_dir"])


def simulate_chunk(config: Mapping[str, Any], sweep: str, chunk: str, manifest: str, log: str) -> None:
    from .jobs import run_chunk

    with logged(log):
        run_chunk(SweepIndex(config)[sweep], chunk, _results(config), marker=manifest,
                  retry_failed=bool(config["retry_failed"]), batch_size=int(config["sim_batch"]),
                  simulator=config.get("simulator"))


def recompute_point(config: Mapping[str, Any], pid: str, log: str) -> None:
    """Simulate one point again (``snakemake --force results/points/<id>.nc``), dropping stale aggregates."""
    from .jobs import mark_recomputed, run_points

    with logged(log):
        index = SweepIndex(config)
        point = index.find_point(pid)
        run_points([point], _results(config), index[point.sweep].fields, force=True, simulator=config.get("simulator"))
        for path in mark_recomputed([index[name] for name in index.names], pid, _results(config)):
            print(f"removed the stale aggregate {path}; the next run rebuilds it")


def aggregate(config: Mapping[str, Any], sweep: str, manifests: Sequence[str], output: str, log: str) -> None:
    from .aggregate import write_aggregate

    with logged(log):
        write_aggregate(SweepIndex(config)[sweep], _results(config), output, config, manifests=list(manifests))


def kinematics_chunk(config: Mapping[str, Any], sweep: str, chunk: str, output: str, log: str) -> None:
    from .products import run_kinematics_chunk

    with logged(log):
        run_kinematics_chunk(SweepIndex(config)[sweep], chunk, _results(config), output)


def aggregate_kinematics(config: Mapping[str, Any], sweep: str, tables: Sequence[str], output: str, log: str) -> None:
    from ..analysis.waves import KINEMATICS_META
    from .aggregate import write_kinematics

    with logged(log):
        write_kinematics(SweepIndex(config)[sweep], list(tables), output, KINEMATICS_META, config)


def analysis(config: Mapping[str, Any], analysis_id: str, inputs: Mapping[str, str], output: str, log: str,
             code_hash: str = "") -> None:
    from .products import run_analysis

    with logged(log):
        options = (config.get("analysis") or {}).get(analysis_id) or {}
        run_analysis(analysis_id, dict(inputs), output, options, config, code_hash=code_hash)


def dependent_sweep(config: Mapping[str, Any], sweep_id: str, source: str, output: str, log: str) -> None:
    from .catalogue import DEPENDENT_SWEEPS
    from .products import run_dependent_sweep

    dep = next(d for d in DEPENDENT_SWEEPS if d.id == sweep_id)
    with logged(log):
        run_dependent_sweep(dep, source, _results(config), output, config,
                            batch_size=int(config["sim_batch"]), simulator=config.get("simulator"))


def headline(tables: Sequence[str], csv_path: str, md_path: str, log: str) -> None:
    from .products import write_headline

    with logged(log):
        table = write_headline(list(tables), csv_path, md_path)
        print(f"headline table: {int(table['passed'].values.sum())} of {table.sizes['row']} rows pass")
