from undulate.pipeline import entry

entry.aggregate(
    snakemake.config, snakemake.wildcards.sweep, list(snakemake.input), snakemake.output[0], snakemake.log[0]
)
