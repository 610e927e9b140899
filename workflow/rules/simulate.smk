# Simulation jobs.  One job simulates one chunk of a sweep's points and writes one cached file
# per point, results/points/<point_id>.nc; its declared output is only the chunk manifest
# results/chunks/<sweep>/<chunk>.json, written last.  Chunk membership is a hash bucket of the
# point id (undulate.pipeline.sweeps docs), so extending a grid only reruns the chunks that gain points,
# and those simulate only the points without a cached file.  The chunk's point list is a
# params entry, so a changed membership (or field selection) is a rerun trigger; nothing here
# depends on plotting or analysis code.


def _chunk_runtime(wildcards):
    per_point = sweep_resources(wildcards.sweep).get("minutes_per_point", 10)
    n = len(sweep(wildcards.sweep).chunk_ids(wildcards.chunk))
    return int(math.ceil(1.5 * per_point * n)) + 5


rule simulate_chunk:
    output:
        results("chunks/{sweep}/{chunk}.json"),
    log:
        results("logs/chunks/{sweep}/{chunk}.log"),
    params:
        points=lambda wc: sweep(wc.sweep).chunk_ids(wc.chunk),
        fields=lambda wc: sweep(wc.sweep).fields.to_dict(),
        retry_failed=config["retry_failed"],
    threads: 1
    resources:
        runtime=_chunk_runtime,
        mem_mb=lambda wc: sweep_resources(wc.sweep).get("mem_mb", 4000),
    run:
        from undulate.pipeline.jobs import run_chunk

        run_chunk(
            sweep(wildcards.sweep),
            wildcards.chunk,
            RESULTS,
            marker=output[0],
            retry_failed=params.retry_failed,
            batch_size=config["sim_batch"],
            log_file=log[0],
        )
        release_job_process()


# (Re)compute one point on its own, e.g.
#   snakemake --cores 1 --force results/points/<point_id>.nc
# The point ids of a sweep are in the `point_id` variable of results/sweeps/<sweep>.nc.
rule point:
    output:
        results("points/{point_id}.nc"),
    threads: 1
    resources:
        runtime=120,
        mem_mb=4000,
    run:
        from undulate.pipeline.jobs import mark_recomputed, run_points

        try:
            point = SWEEPS.find_point(wildcards.point_id)
        except KeyError as exc:
            raise WorkflowError(str(exc)) from None
        run_points([point], RESULTS, sweep(point.sweep).fields, force=True)
        for path in mark_recomputed([sweep(name) for name in SWEEPS.names], wildcards.point_id, RESULTS):
            print(f"removed the stale aggregate {path}; the next run rebuilds it")
        release_job_process()
