"""Job time and disk use of a finished pipeline run, per thesis chapter.

Reads what the jobs record themselves: simulation and job time from the chunk manifests, the
kinematics tables' time, the analysis products' `compute_time_s` and the figure sidecars'
`render_time_s`, and the point-file sizes.
These are wall-clock times inside each single-threaded job: CPU time on an idle machine, more on a
loaded one (then take the whole run's CPU from `/usr/bin/time -v snakemake ...`).  Usage: python benchmarks/run_cost.py RESULTS_DIR
"""

from __future__ import annotations

import collections
import glob
import json
import os
import sys

import xarray as xr

import undulate.pipeline  # noqa: F401  (registers the gait rules)
from undulate.pipeline import catalogue


def chapter_of_sweeps() -> dict[str, int]:
    """Each sweep's chapter: the chapter of the first registered output that reads it."""
    out: dict[str, int] = {}
    for item in [*catalogue.ANALYSES, *catalogue.FIGURES]:
        for inp in item.inputs.values():
            if inp.kind in ("sweep", "kinematics"):
                out.setdefault(inp.name, item.chapter)
    out.update({dep.id: dep.chapter for dep in catalogue.DEPENDENT_SWEEPS})
    return out


def main(results: str) -> None:
    chapters = chapter_of_sweeps()
    cpu: dict[int, collections.Counter] = collections.defaultdict(collections.Counter)
    points, disk = collections.Counter(), collections.Counter()
    holders: dict[str, list[int]] = collections.defaultdict(list)  # store batch -> chapter of each point
    for path in glob.glob(f"{results}/chunks/*/*.json"):
        manifest = json.load(open(path))
        ch = chapters.get(manifest["sweep"], 0)
        cpu[ch]["simulation"] += manifest["sim_time_s"]
        cpu[ch]["point files"] += manifest["job_time_s"] - manifest["sim_time_s"]
        points[ch] += manifest["n_points"]
        for record in (manifest.get("records") or {}).values():
            if record.get("batch"):
                holders[record["batch"]].append(ch)
    for batch, chs in holders.items():  # a batch's bytes shared out over the points that use it
        size = sum(os.path.getsize(f) for f in glob.glob(f"{results}/points/batches/{batch}.*"))
        for ch in chs:
            disk[ch] += size / len(chs)
    for path in glob.glob(f"{results}/kinematics/*.nc"):  # the per-sweep kinematics jobs
        with xr.open_dataset(path) as ds:
            sweep = os.path.basename(path)[: -len(".nc")]
            cpu[chapters.get(sweep, 0)]["kinematics"] += float(ds.attrs.get("compute_time_s", 0) or 0)
    for product in catalogue.ANALYSES:
        path = f"{results}/analysis/{product.id}.nc"
        if os.path.exists(path):
            with xr.open_dataset(path) as ds:
                cpu[product.chapter]["analysis"] += float(ds.attrs.get("compute_time_s", 0) or 0)
    for fig in catalogue.FIGURES:
        path = f"{results}/figures/{fig.id}.json"
        if os.path.exists(path):
            cpu[fig.chapter]["figures"] += json.load(open(path))["render_time_s"]
    total = 0.0
    for ch in sorted(cpu):
        seconds = sum(cpu[ch].values())
        total += seconds
        parts = ", ".join(f"{k} {v:.0f} s" for k, v in cpu[ch].items())
        print(
            f"chapter {ch}: {points[ch]} sweep points, {seconds / 60:.1f} job-min ({parts}); "
            f"point files {disk[ch] / 1e6:.0f} MB"
        )
    print(f"total {total / 60:.1f} job-min, {total / 120:.1f} min on 2 cores if perfectly packed")


if __name__ == "__main__":
    main(sys.argv[1])
