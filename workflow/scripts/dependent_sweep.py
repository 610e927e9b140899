from undulate.pipeline import entry

entry.dependent_sweep(
    snakemake.config,
    snakemake.params.sweep_id,
    snakemake.input[0],
    snakemake.output[0],
    snakemake.log[0],
    threads=snakemake.threads,
)
