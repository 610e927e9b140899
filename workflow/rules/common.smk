# Shared helpers: results paths, the lazily expanded sweeps of this config and the output registry.
# Sweeps are expanded on first use (and cached), so a job only expands the sweep it belongs to.
import math
import os

from snakemake.exceptions import WorkflowError

from undulate.pipeline import catalogue
from undulate.pipeline import sweeps as _sweeps
from undulate.pipeline.jobs import ResultsDirError, check_results_dir
from undulate.pipeline.products import KINEMATICS_TARGET
from undulate.pipeline.provenance import code_hash

try:
    _sweeps.check_config(config)
except _sweeps.SweepError as _exc:
    raise WorkflowError(f"invalid configuration: {_exc}") from None

RESULTS = config["results_dir"]
# an unwritable results_dir stops the run here, with one line, before any job is listed
try:
    check_results_dir(RESULTS)
except ResultsDirError as _exc:
    raise WorkflowError(str(_exc)) from None
RESOURCES = {
    "figure_runtime": 20,
    "figure_mem_mb": 2000,
    "aggregate_runtime": 30,
    "aggregate_mem_mb": 2000,
    "analysis_runtime": 30,
    "analysis_mem_mb": 2000,
    **config.get("resources", {}),
}
SWEEPS = _sweeps.SweepIndex(config)


def results(*parts):
    return os.path.join(RESULTS, *parts)


def sweep(name):
    """The expanded sweep `name`; configuration errors become WorkflowErrors naming the key."""
    try:
        return SWEEPS[name]
    except _sweeps.SweepError as exc:
        raise WorkflowError(f"invalid configuration: {exc}") from None


def sweep_resources(name):
    return (config["sweeps"][name] or {}).get("resources", {})


def input_paths(inputs):
    """{name: path} of a registry entry's named inputs."""
    return {name: item.path(RESULTS) for name, item in inputs.items()}


# wall-time request of a chunk job: 1.5 x the sweep's estimate per point (default 0.01 min, ten
# times a default-numerics point) plus 5 min of start-up; sweeps at finer numerics set their own
DEFAULT_MINUTES_PER_POINT = 0.01


def _chunk_runtime(wildcards):
    per_point = sweep_resources(wildcards.sweep).get("minutes_per_point", DEFAULT_MINUTES_PER_POINT)
    n = len(sweep(wildcards.sweep).chunk_ids(wildcards.chunk))
    return int(math.ceil(1.5 * per_point * n)) + 5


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


wildcard_constraints:
    sweep="|".join(SWEEPS.names),
    chunk=r"\d+-\d+",
