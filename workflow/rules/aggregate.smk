# Per-sweep aggregation: results/sweeps/<sweep>.nc from the cached point files.  Inputs are the
# sweep's chunk manifests (not the 10^4 point files), so the DAG stays small.


def _chunk_manifests(wildcards):
    s = sweep(wildcards.sweep)
    return [results("chunks", s.name, f"{chunk}.json") for chunk in s.chunk_names]


rule aggregate_sweep:
    input:
        _chunk_manifests,
    output:
        results("sweeps/{sweep}.nc"),
    params:
        sweep_hash=lambda wc: sweep(wc.sweep).config_hash,
    threads: 1
    resources:
        runtime=RESOURCES["aggregate_runtime"],
        mem_mb=RESOURCES["aggregate_mem_mb"],
    run:
        from undulate.pipeline.aggregate import write_aggregate

        write_aggregate(sweep(wildcards.sweep), RESULTS, output[0], config)
        release_job_process()


rule all_sweeps:
    input:
        [results("sweeps", f"{name}.nc") for name in SWEEPS.names],
