# Per-sweep aggregation, results/sweeps/<sweep>.nc, from the chunk manifests (not the 10^4 point
# files, so the DAG stays small), and the per-point analysis stage: the wave kinematics of a
# sweep, results/kinematics/<sweep>.nc, one job per sweep (fewer jobs: each costs seconds of
# start-up), cached apart from the simulation (the rule's code fingerprint reruns it when the
# analysis changes; no simulation depends on it).  The job keeps one record cache per chunk,
# results/kinematics/<sweep>/<chunk>.json (written only by this job, like the point store by the
# simulations), so a grid extension recomputes only the points whose fields are new.


rule aggregate_sweep:
    input:
        _chunk_files("chunks", "json"),
    output:
        results("sweeps/{sweep}.nc"),
    log:
        results("logs/sweeps/{sweep}.log"),
    priority: AHEAD_OF_FIGURES
    conda:
        CONDA_ENV
    threads: 1
    resources:
        runtime=RESOURCES["aggregate_runtime"],
        mem_mb=RESOURCES["aggregate_mem_mb"],
    params:
        sweep_hash=lambda wc: sweep(wc.sweep).config_hash,
    script:
        "../scripts/aggregate.py"


rule kinematics_sweep:
    input:
        _chunk_files("chunks", "json"),
    output:
        results("kinematics/{sweep}.nc"),
    log:
        results("logs/kinematics/{sweep}.log"),
    priority: AHEAD_OF_FIGURES
    conda:
        CONDA_ENV
    # chunks that need computing run in this many processes (scaled down to --cores): two for a large
    # sweep, one for a small one (a two-core job waits for both cores)
    threads: _kinematics_threads
    resources:
        runtime=RESOURCES["analysis_runtime"],
        mem_mb=RESOURCES["analysis_mem_mb"],
    params:
        # the reduction (run_kinematics_sweep resolves it by name, which an import scan cannot
        # follow) and the layout of its records over the sweep dims
        code=deferred_code_hash(KINEMATICS_TARGET, KINEMATICS_LAYOUT),
        options=lambda wc: sweep(wc.sweep).kinematics,
    script:
        "../scripts/kinematics_sweep.py"


rule all_sweeps:
    input:
        [results("sweeps", f"{name}.nc") for name in SWEEPS.names],
