# undulate: Snakemake workflow reproducing the figures of Deutz (2024).
# Thin entry point: all logic lives in the `undulate` package; rules in workflow/rules/ are
# generated from the output registry undulate.pipeline.catalogue.
#   snakemake --cores 2 all_figures                              # thesis resolution
#   snakemake --cores 2 all_figures --configfile config/smoke.yaml
from snakemake.utils import min_version, validate

min_version("9.0")


configfile: "config/config.yaml"


validate(config, "workflow/schemas/config.schema.yaml")


include: "workflow/rules/common.smk"
include: "workflow/rules/simulate.smk"
include: "workflow/rules/aggregate.smk"
include: "workflow/rules/analysis.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/report.smk"
include: "workflow/rules/cache.smk"


localrules:
    all_figures,
    all_sweeps,


# every figure and video of the registry, plus the headline and uncertainty tables
rule all_figures:
    default_target: True
    input:
        FIGURE_TARGETS,
        rules.headline.output,
        rules.uncertainty_table.output,
