# Shared helpers: results paths, the sweeps of this config and the output registry.
# A sweep is read on first use from its plan (undulate.pipeline.sweep_plan: chunks and point ids,
# kept under results/sweeps/plans/ per configuration and code), expanded only when it has none.
import math
import os

from snakemake.exceptions import WorkflowError

from undulate.pipeline import catalogue
from undulate.pipeline import config as _config
from undulate.pipeline import sweeps as _sweeps
from undulate.pipeline.jobs import ResultsDirError, check_results_dir
from undulate.pipeline.kinematics import KINEMATICS_LAYOUT, KINEMATICS_TARGET, job_threads
from undulate.pipeline.provenance import deferred_code_hash
from undulate.pipeline.sweep_plan import SweepPlans

# the configuration was checked by the Snakefile (undulate.pipeline.config.prepare_config); each
# sweep's points are checked against their job's resources when the sweep is expanded
RESULTS = config["results_dir"]
# an unwritable results_dir stops the run here, with one line, before any job is listed
try:
    check_results_dir(RESULTS)
except ResultsDirError as _exc:
    raise WorkflowError(str(_exc)) from None
RESOURCES = config["resources"]  # with the schema's defaults filled in
SWEEPS = SweepPlans(
    config,
    os.path.join(RESULTS, "sweeps", "plans"),
    check=lambda expanded: _config.check_sweep_resources(expanded, config),
)


def results(*parts):
    return os.path.join(RESULTS, *parts)


def sweep(name):
    """The plan of sweep `name`; configuration errors become WorkflowErrors naming the key."""
    try:
        return SWEEPS[name]
    except _sweeps.SweepError as exc:
        raise WorkflowError(f"invalid configuration: {exc}") from None


def sweep_resources(name):
    """The sweep's resources over the schema's defaults (minutes_per_point, mem_mb)."""
    return _config.sweep_resources(config, name)


def input_paths(inputs):
    """{name: path} of a registry entry's named inputs."""
    return {name: item.path(RESULTS) for name, item in inputs.items()}


def base_sweep_param(dep):
    """{"base": spec} of the config sweep whose preset and fixed parameters a dependent sweep's points
    take (a rerun trigger of its rule), or {} for one without a base."""
    return {"base": (config.get("sweeps") or {}).get(dep.base)} if dep.base else {}


# wall-time request of a chunk job: 1.5 x the sweep's estimate per point (the schema's default is
# ten times a default-numerics point) plus 5 min of start-up; sweeps at finer numerics set their own
def _chunk_runtime(wildcards):
    per_point = sweep_resources(wildcards.sweep)["minutes_per_point"]
    n = len(sweep(wildcards.sweep).chunk_ids(wildcards.chunk))
    return int(math.ceil(1.5 * per_point * n)) + 5


def _kinematics_threads(wildcards):
    """Cores of a sweep's kinematics job (undulate.pipeline.kinematics.job_threads, by its points)."""
    return job_threads(sweep(wildcards.sweep).n_points)


def _chunk_files(folder, ext):
    def inputs(wildcards):
        s = sweep(wildcards.sweep)
        return [results(folder, s.name, f"{chunk}.{ext}") for chunk in s.chunk_names]

    return inputs


def figure_outputs(fig):
    """The registry's file layout, with the JSON sidecar under the output name `sidecar`."""
    return {("sidecar" if fmt == "json" else fmt): path for fmt, path in fig.outputs(RESULTS).items()}


FIGURE_TARGETS = [path for fig in catalogue.FIGURES for path in figure_outputs(fig).values()]

CONDA_ENV = "../envs/undulate.yaml"
# Job order on few cores: a job that is not a drawing (simulation, aggregation, analysis, dependent
# sweep, table) runs before any drawing that is ready at the same time (figure rules keep the default
# 0), so the chains of analyses and dependent sweeps start as early as they can and the figure jobs,
# which nothing but the report waits for, fill the cores at the end instead of leaving one idle.
AHEAD_OF_FIGURES = 1


wildcard_constraints:
    sweep="|".join(SWEEPS.names),
    chunk=r"\d+-\d+",
