from undulate.pipeline import entry

entry.analysis(
    snakemake.config,
    snakemake.params.analysis_id,
    dict(snakemake.input.items()),
    snakemake.output[0],
    snakemake.log[0],
    snakemake.params.code,
)
