# Per-sweep aggregation, results/sweeps/<sweep>.nc, from the chunk manifests (not the 10^4 point
# files, so the DAG stays small), and the per-point analysis stage: wave kinematics per chunk,
# results/kinematics/<sweep>/<chunk>.json, cached apart from the simulation (the rule's code
# fingerprint reruns them when the analysis changes; no simulation depends on it), aggregated
# into results/kinematics/<sweep>.nc.


rule aggregate_sweep:
    input:
        _chunk_files("chunks", "json"),
    output:
        results("sweeps/{sweep}.nc"),
    log:
        results("logs/sweeps/{sweep}.log"),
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


rule kinematics_chunk:
    input:
        results("chunks/{sweep}/{chunk}.json"),
    output:
        results("kinematics/{sweep}/{chunk}.json"),
    log:
        results("logs/kinematics/{sweep}/{chunk}.log"),
    conda:
        CONDA_ENV
    threads: 1
    resources:
        runtime=RESOURCES["analysis_runtime"],
        mem_mb=RESOURCES["analysis_mem_mb"],
    params:
        # the reduction itself: run_kinematics_chunk resolves it by name, which an import scan cannot follow
        code=lambda wc: code_hash(KINEMATICS_TARGET),
        options=lambda wc: sweep(wc.sweep).kinematics,
    script:
        "../scripts/kinematics_chunk.py"


rule aggregate_kinematics:
    input:
        _chunk_files("kinematics", "json"),
    output:
        results("kinematics/{sweep}.nc"),
    log:
        results("logs/kinematics/{sweep}.log"),
    conda:
        CONDA_ENV
    threads: 1
    resources:
        runtime=RESOURCES["aggregate_runtime"],
        mem_mb=RESOURCES["aggregate_mem_mb"],
    script:
        "../scripts/aggregate_kinematics.py"


rule all_sweeps:
    input:
        [results("sweeps", f"{name}.nc") for name in SWEEPS.names],
