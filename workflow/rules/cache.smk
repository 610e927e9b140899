# Check the whole point cache without simulating: `snakemake --cores 1 check_cache`.
# Reports good, corrupt and orphaned point files (undulate.pipeline.cache); corrupt ones are
# moved to results/quarantine/ and the chunk manifests listing them removed, so the next run
# simulates exactly those points again.  The rule has no output file, so it runs every time it
# is asked for; the report is its log and results/logs/check_cache.json.
#
# Also here (it belongs with the config checks of common.smk): an unwritable results_dir stops
# the run while the workflow parses, with one clear line, before any job or output listing.
from undulate.pipeline.jobs import ResultsDirError, check_results_dir

try:
    check_results_dir(RESULTS)
except ResultsDirError as _exc:
    raise WorkflowError(str(_exc)) from None


rule check_cache:
    log:
        results("logs/check_cache.log"),
    params:
        report=results("logs/check_cache.json"),
    threads: 1
    resources:
        runtime=30,
        mem_mb=1000,
    script:
        "../scripts/check_cache.py"
