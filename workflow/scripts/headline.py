from undulate.pipeline import entry

entry.headline(list(snakemake.input), snakemake.output.csv, snakemake.output.md, snakemake.log[0])
