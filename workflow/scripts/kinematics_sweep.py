from undulate.pipeline import entry

entry.kinematics_sweep(
    snakemake.config, snakemake.wildcards.sweep, snakemake.output[0], snakemake.log[0], threads=snakemake.threads
)
