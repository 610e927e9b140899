#!/usr/bin/env bash
# Scheduling and start-up overhead of the simulation jobs, for the thesis-resolution a-b sweep (S2)
# at the default numerics (~3 minutes on 2 cores).
# Runs benchmarks/pipeline_overhead.yaml into a fresh results directory with --cores 2 and
# compares the wall-clock time of the whole run with the simulation time the jobs report
# (sum over jobs / 2 cores).  Usage: bash benchmarks/pipeline_overhead.sh [chunk_size ...]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
for chunk in "${@:-256}"; do
    out="$(mktemp -d "${TMPDIR:-/tmp}/undulate-overhead.XXXXXX")"
    start=$(python -c 'import time; print(time.time())')
    snakemake "$out/sweeps/overhead.nc" --cores 2 --configfile benchmarks/pipeline_overhead.yaml \
        --config results_dir="$out" chunk_size="$chunk" >"$out.log" 2>&1 || { tail -20 "$out.log"; exit 1; }
    end=$(python -c 'import time; print(time.time())')
    python - "$out" "$start" "$chunk" "$end" <<'PY'
import glob, json, os, sys, time
out, start, chunk, end = sys.argv[1], float(sys.argv[2]), sys.argv[3], float(sys.argv[4])
wall = end - start
paths = sorted(glob.glob(f"{out}/chunks/overhead/*.json"))
manifests = [json.load(open(m)) for m in paths]
# the timeline from the files themselves (not from Snakemake's console): a chunk job's work ends when
# its manifest is written and began job_time_s before (after its process start and imports); the
# aggregation ends when the sweep file is written
work_end = [os.stat(p).st_mtime for p in paths]
work_start = [e - m["job_time_s"] for e, m in zip(work_end, manifests)]
aggregated = os.stat(f"{out}/sweeps/overhead.nc").st_mtime
sim = sum(m["sim_time_s"] for m in manifests)
in_job = sum(m["job_time_s"] - m["sim_time_s"] for m in manifests)  # building and writing point files
n = sum(m["n_points"] for m in manifests)
ideal = sim / 2
# the aggregation job, timed again on its own (reads the chunk manifests)
import yaml
import undulate.pipeline  # registers the gait rules
from undulate.pipeline.aggregate import write_aggregate
from undulate.pipeline.sweeps import expand_sweep
config = yaml.safe_load(open("config/config.yaml"))
config.update(yaml.safe_load(open("benchmarks/pipeline_overhead.yaml")))
import xarray  # noqa: F401  (imported inside the aggregation since it needs it: timed below is its work)
tic = time.perf_counter()
write_aggregate(expand_sweep(config, "overhead"), out, f"{out}/sweeps/again.nc", config,
                manifests=sorted(glob.glob(f"{out}/chunks/overhead/*.json")))
aggregate = time.perf_counter() - tic
rest = wall - (sim + in_job) / 2 - aggregate
print(f"chunk_size={chunk}: {n} points in {len(manifests)} jobs; wall {wall:.1f} s, simulation {sim:.1f} s "
      f"(= {ideal:.1f} s on 2 cores); overhead {(wall - ideal) / ideal:.0%} of simulation time:\n"
      f"  point files built and written in the jobs {in_job:.1f} s ({in_job / 2:.1f} s on 2 cores), "
      f"aggregation {aggregate:.1f} s, scheduling + start-up + imbalance {rest:.1f} s ({rest / ideal:.0%})\n"
      f"  timeline: Snakemake's start and DAG + the first job's start-up {min(work_start) - start:.1f} s; "
      f"chunk work {max(work_end) - min(work_start):.1f} s, of which the first and last chunk ended "
      f"{max(work_end) - min(work_end):.1f} s apart; the aggregation job {aggregated - max(work_end):.1f} s "
      f"(its work {aggregate:.1f} s); Snakemake's end {end - aggregated:.1f} s")
PY
    [[ -n "${KEEP:-}" ]] || rm -rf "$out"
done
