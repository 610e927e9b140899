from undulate.pipeline import entry

entry.simulate_chunk(
    snakemake.config, snakemake.wildcards.sweep, snakemake.wildcards.chunk, snakemake.output[0], snakemake.log[0]
)
