# Check the whole point cache without simulating: `snakemake --cores 1 check_cache`.
# Reports good, corrupt and orphaned point files (undulate.pipeline.cache); corrupt ones are
# moved to results/quarantine/ and the chunk manifests and sweep aggregates holding them removed,
# so the next run simulates exactly those points again.  The rule has no output file, so it runs every time it
# is asked for; the report is its log and results/logs/check_cache.json.


rule check_cache:
    log:
        results("logs/check_cache.log"),
    conda:
        CONDA_ENV
    threads: 1
    resources:
        runtime=30,
        mem_mb=1000,
    params:
        report=results("logs/check_cache.json"),
    script:
        "../scripts/check_cache.py"
