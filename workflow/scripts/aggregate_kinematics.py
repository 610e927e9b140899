from undulate.pipeline import entry

entry.aggregate_kinematics(
    snakemake.config, snakemake.wildcards.sweep, list(snakemake.input), snakemake.output[0], snakemake.log[0]
)
