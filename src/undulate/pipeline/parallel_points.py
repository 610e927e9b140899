"""One job's points over several worker processes: :func:`run_points_in_processes`.

A job Snakemake gives more than one thread (the resimulation of a dependent sweep, which runs alone
at the end of a whole-thesis run) splits its points into interleaved parts and runs
:func:`.jobs.run_points` on each in a forked process.  Nothing else changes: the parts are
disjoint, every point is still simulated and stored under its own lock, and a point gives the
same bits in any batch and any process, so the stored results do not depend on the number of
workers (tests/pipeline/test_parallel_points.py).
"""

from __future__ import annotations

import multiprocessing
import traceback
from typing import Any, Callable, Sequence

__all__ = ["run_points_in_processes", "merge_point_runs"]


def run_points_in_processes(run: Callable[[Sequence[Any]], dict], points: Sequence[Any], workers: int) -> dict:
    """``run(part)`` for ``workers`` interleaved parts of ``points``, each in a forked process, merged
    as one call of ``run(points)`` would report it (:func:`merge_point_runs`).

    Fork: a worker inherits the imported code, the loaded compiled time step and ``run`` itself
    (which may be a closure), so nothing but the results is pickled.  A worker that raises or dies
    makes this raise, naming it, after the others have finished.
    """
    parts = [list(points[i::workers]) for i in range(workers)]
    parts = [part for part in parts if part]
    context = multiprocessing.get_context("fork")
    channels, processes = [], []
    for index, part in enumerate(parts):
        receiver, sender = context.Pipe(duplex=False)
        process = context.Process(target=_worker, args=(run, part, sender), name=f"points-worker-{index}")
        process.start()
        sender.close()
        channels.append(receiver)
        processes.append(process)
    outcomes = []
    for index, (receiver, process) in enumerate(zip(channels, processes)):
        try:
            outcomes.append(receiver.recv())
        except EOFError:
            outcomes.append(("error", f"worker {index} ended without a result"))
        process.join()
        if process.exitcode != 0 and outcomes[-1][0] != "error":
            outcomes[-1] = ("error", f"worker {index} exited with code {process.exitcode}")
    failures = [f"worker {i} of {len(parts)}: {detail}" for i, (kind, detail) in enumerate(outcomes) if kind == "error"]
    if failures:
        raise RuntimeError("simulating the points in worker processes failed:\n" + "\n".join(failures))
    return merge_point_runs(points, [detail for _, detail in outcomes])


def _worker(run, part, sender) -> None:
    try:
        sender.send(("ok", run(part)))
    except BaseException:  # noqa: BLE001  (reported to the parent, which raises)
        sender.send(("error", traceback.format_exc()))
    finally:
        sender.close()


def merge_point_runs(points: Sequence[Any], runs: Sequence[dict]) -> dict:
    """The summaries of :func:`.jobs.run_points` on disjoint parts of ``points`` as one summary: the
    per-point maps in the order of ``points``, the lists joined, the simulation times added."""
    by_point: dict[str, dict] = {}
    merged: dict[str, Any] = {"simulated": [], "cached": [], "quarantined": {}, "sim_time_s": 0.0, "kinematics": {}}
    for result in runs:
        for pid, status in result["points"].items():
            by_point[pid] = {"status": status, "record": result["records"][pid]}
        merged["simulated"] += result["simulated"]
        merged["cached"] += result["cached"]
        merged["quarantined"].update(result["quarantined"])
        merged["sim_time_s"] += result["sim_time_s"]
        merged["kinematics"].update(result["kinematics"])
    ids = [point.point_id for point in points]
    merged["points"] = {pid: by_point[pid]["status"] for pid in ids}
    merged["records"] = {pid: by_point[pid]["record"] for pid in ids}
    return merged
