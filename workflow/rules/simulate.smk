from undulate.pipeline import jobs as _jobs

# Simulation jobs.  One job simulates one chunk of a sweep's points into the point store
# (undulate.pipeline.store: results/points/batches/<batch>.{json,nc}, one pair per simulated batch,
# and the index results/points/index/<point_id>); no rule declares those files, they are written
# only through the store under per-point locks.  The declared output is the chunk manifest
# results/chunks/<sweep>/<chunk>.json, written last, which also lists every point's status and
# scalars (the aggregate reads those instead of the store).  To simulate points again:
#   python -m undulate cache forget <results_dir> <point_id> ...   (then run the call it prints)
# Chunk membership is a hash bucket of the point id (undulate.pipeline.chunking), so extending a
# grid only reruns the chunks that gain points, and those simulate only the points the store
# does not hold.  The
# chunk's point list is a params entry, so a changed membership (or field selection) is a rerun
# trigger; nothing here depends on analysis or plotting code.


# the simulator is a registered name (undulate.pipeline.simulators.SIMULATORS); a config cannot import code
try:
    _jobs.check_simulator(config.get("simulator"))
except _jobs.UnknownSimulator as _exc:
    raise WorkflowError(f"invalid configuration: {_exc}") from None


rule simulate_chunk:
    output:
        results("chunks/{sweep}/{chunk}.json"),
    log:
        results("logs/chunks/{sweep}/{chunk}.log"),
    priority: AHEAD_OF_FIGURES
    conda:
        CONDA_ENV
    threads: 1
    resources:
        runtime=_chunk_runtime,
        mem_mb=lambda wc: sweep_resources(wc.sweep)["mem_mb"],
    params:
        points=lambda wc: sweep(wc.sweep).chunk_ids(wc.chunk),
        fields=lambda wc: sweep(wc.sweep).fields,
        retry_failed=config["retry_failed"],
    script:
        "../scripts/simulate_chunk.py"
