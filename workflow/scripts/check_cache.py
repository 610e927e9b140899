from undulate.pipeline.cache import check_cache_job

check_cache_job(snakemake.config, snakemake.log[0], snakemake.params.report)
