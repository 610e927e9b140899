from undulate.pipeline import entry

entry.uncertainty_table(snakemake.input[0], snakemake.output.csv, snakemake.output.md, snakemake.log[0])
