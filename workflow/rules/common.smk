# Shared helpers: results paths and the lazily expanded sweeps of this config.
# Sweeps are expanded on first use (and cached) so that a job process, which re-parses this
# workflow, only expands the sweep it belongs to.
import math
import os

from snakemake.exceptions import WorkflowError

from undulate.pipeline import sweeps as _sweeps

try:
    _sweeps.check_config(config)
except _sweeps.SweepError as _exc:
    raise WorkflowError(f"invalid configuration: {_exc}") from None

RESULTS = config["results_dir"]
RESOURCES = {
    "figure_runtime": 20,
    "figure_mem_mb": 4000,
    "aggregate_runtime": 60,
    "aggregate_mem_mb": 8000,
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


wildcard_constraints:
    sweep=r"[A-Za-z][A-Za-z0-9_]*",
    chunk=r"\d+-\d+",
    point_id=r"[0-9a-f]{16}",


def draw_figure(name, input, output, params):
    """Run-block body of every figure rule: undulate.figures.make_figure + JSON sidecar."""
    from undulate.pipeline.jobs import run_figure

    outputs = {key: value for key, value in output.items() if key != "sidecar"}
    run_figure(name, dict(input.items()), outputs, config, sidecar=output.sidecar, code_hash=params.code)
    release_job_process()


def release_job_process():
    """End of a `run:` job: let a Snakemake job process exit without idling.

    A job process (one per `run:` job; it re-parses this workflow and schedules just that job)
    leaves the job-rate limiter's re-evaluation timer, a non-daemon 1 s threading.Timer, alive
    after the job has finished, so every job costs an extra second of pure waiting.  Cancelling
    it is harmless there: job completion wakes the scheduler anyway.  Only job processes are
    touched (never the main scheduler); on any surprise it does nothing.
    """
    if not getattr(workflow, "subprocess_exec", False):
        return
    import threading

    for thread in threading.enumerate():
        if isinstance(thread, threading.Timer):
            thread.cancel()
