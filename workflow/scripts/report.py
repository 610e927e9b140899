from undulate.figures.report import build_report
from undulate.pipeline.catalogue import FIGURES

build_report(
    FIGURES,
    snakemake.params.results_dir,
    snakemake.output.html,
    headline=snakemake.input.headline,
    uncertainty=snakemake.input.uncertainty,
    log=snakemake.log[0],
)
