# Simulation jobs.  One job simulates one chunk of a sweep's points and writes one cached file
# per point, results/points/<point_id>.nc; its declared output is only the chunk manifest
# results/chunks/<sweep>/<chunk>.json, written last, which also lists every point's status and
# scalars (the aggregate reads those instead of the point files).  Chunk membership is a hash
# bucket of the point id (undulate.pipeline.chunking), so extending a grid only reruns the chunks
# that gain points, and those simulate only the points without a verified cached file.  The
# chunk's point list is a params entry, so a changed membership (or field selection) is a rerun
# trigger; nothing here depends on analysis or plotting code.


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
        mem_mb=lambda wc: sweep_resources(wc.sweep)["mem_mb"],
    conda:
        CONDA_ENV
    script:
        "../scripts/simulate_chunk.py"


# (Re)compute one point on its own, e.g.
#   snakemake --cores 1 --force results/points/<point_id>.nc
# The point ids of a sweep are in the `point_id` variable of results/sweeps/<sweep>.nc.
rule point:
    output:
        results("points/{point_id}.nc"),
    log:
        results("logs/points/{point_id}.log"),
    threads: 1
    resources:
        runtime=120,
        mem_mb=2000,
    conda:
        CONDA_ENV
    script:
        "../scripts/recompute_point.py"
