# Cluster-generic profile (needs `pip install -e .[cluster]`, snakemake-executor-plugin-cluster-generic):
#   snakemake --profile profiles/cluster-generic all_figures --configfile config/smoke.yaml \
#       --config results_dir=/shared/abs/path/results
# submit.sh mimics a batch system: every job runs as a separate process in its own scratch
# directory with a clean environment; results/ (give an absolute results_dir on the shared file
# system) is the only state the jobs share.  Replace the two commands by your scheduler's
# (e.g. `qsub -terse ...` and a qstat wrapper) to run on a real cluster; see docs/CLUSTER.md.
# Run from the repository root (the commands are relative to it).
executor: cluster-generic
cluster-generic-submit-cmd: "profiles/cluster-generic/submit.sh"
cluster-generic-status-cmd: "profiles/cluster-generic/status.sh"
jobs: 4
latency-wait: 10
max-status-checks-per-second: 5
rerun-incomplete: true
retries: 1
default-resources:
  runtime: 60
  mem_mb: 4000
set-resources:
  all_figures:
    runtime: 5
