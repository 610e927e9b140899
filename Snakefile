# undulate: Snakemake workflow reproducing the figures of Deutz (2024).
# Thin entry point: all logic lives in the `undulate` package; rules in workflow/rules/ are
# generated from the output registry undulate.pipeline.catalogue.
#   snakemake --cores 2 all_figures                              # thesis resolution
#   snakemake --cores 2 all_figures --configfile config/smoke.yaml
from snakemake.exceptions import WorkflowError
from snakemake.utils import min_version, validate

from undulate.pipeline.config import ConfigError, prepare_config

min_version("9.0")


configfile: "config/config.yaml"


# the one door (undulate.pipeline.config): the files again, strictly (repeated keys), YAML 1.1
# exponent strings, the schema's defaults, then every value's type, range and meaning
try:
    prepare_config(config, workflow.configfiles)
except ConfigError as _exc:
    raise WorkflowError(f"invalid configuration: {_exc}") from None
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


# every figure and video of the registry, plus the headline table
rule all_figures:
    default_target: True
    input:
        FIGURE_TARGETS,
        rules.headline.output,
