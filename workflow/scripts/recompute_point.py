from undulate.pipeline import entry

entry.recompute_point(snakemake.config, snakemake.wildcards.point_id, snakemake.log[0])
