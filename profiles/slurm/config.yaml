# SLURM profile (needs `pip install -e .[slurm]`, i.e. snakemake-executor-plugin-slurm):
#   snakemake --profile profiles/slurm all_figures
# Every rule declares runtime (minutes) and mem_mb; simulation chunks scale their runtime
# with the number of points (sweeps.<name>.resources.minutes_per_point).  Edit the account
# and partition for your cluster.
executor: slurm
jobs: 100
latency-wait: 60
rerun-incomplete: true
retries: 1
default-resources:
  slurm_account: "your_account"
  slurm_partition: "your_partition"
  runtime: 60
  mem_mb: 4000
  cpus_per_task: 1
set-resources:
  all_figures:
    runtime: 5
