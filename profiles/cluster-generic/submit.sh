#!/usr/bin/env bash
# A stand-in batch system for Snakemake's cluster-generic executor (profiles/cluster-generic).
#   submit.sh JOBSCRIPT   -> prints a job id; the job runs in the background
# Each job gets what a batch node gives it and nothing more:
#   * its own scratch working directory (the jobscript's `cd <workflow dir>` is pointed there;
#     Snakemake's per-job files, .snakemake/scripts and TMPDIR live in it and are deleted after);
#   * a clean environment: `env -i` with only PATH, HOME (= scratch), TMPDIR, PYTHONPATH and the
#     variables named in UNDULATE_CLUSTER_PASS_ENV (e.g. "FAKE_SOLVER_LOG OMP_NUM_THREADS");
#   * the repository's config/ and data/ (read-only, deployed with the code) linked into scratch:
#     the Snakefile's `configfile: config/config.yaml` and the registry's data/ inputs are paths
#     relative to the working directory, so a job without them would silently read another config.
# Shared state is results/ (absolute results_dir) only, plus the job's state file in the spool
# UNDULATE_CLUSTER_SPOOL (default $TMPDIR/undulate-cluster), which status.sh reads like sacct.
set -euo pipefail

jobscript="$1"
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
spool="${UNDULATE_CLUSTER_SPOOL:-${TMPDIR:-/tmp}/undulate-cluster}"
mkdir -p "$spool"
scratch="$(mktemp -d "${UNDULATE_CLUSTER_SCRATCH:-${TMPDIR:-/tmp}}/undulate-job.XXXXXX")"
jobid="$(basename "$scratch" | sed 's/^undulate-job\.//')"
mkdir -p "$scratch/tmp"
ln -s "$repo/config" "$scratch/config"
ln -s "$repo/data" "$scratch/data"

# run in scratch instead of the submitting workflow's directory
sed -E "s#^cd [^&]+ && #cd '$scratch' \&\& #" "$jobscript" > "$scratch/job.sh"
grep -q "^cd '$scratch' && " "$scratch/job.sh" || { echo "submit.sh: unexpected jobscript format" >&2; exit 1; }

pass=()
for name in ${UNDULATE_CLUSTER_PASS_ENV:-}; do
    if [[ -n "${!name:-}" ]]; then pass+=("$name=${!name}"); fi
done

echo running > "$spool/$jobid.status"
(
    if env -i PATH="$(dirname "$(command -v python)"):/usr/bin:/bin" HOME="$scratch" TMPDIR="$scratch/tmp" \
        PYTHONPATH="${PYTHONPATH:-}" "${pass[@]}" /bin/sh "$scratch/job.sh" > "$spool/$jobid.log" 2>&1; then
        state=success
    else
        state=failed
    fi
    [[ -n "${UNDULATE_CLUSTER_KEEP_SCRATCH:-}" ]] || rm -rf "$scratch"
    echo "$state" > "$spool/$jobid.status.part" && mv "$spool/$jobid.status.part" "$spool/$jobid.status"
) < /dev/null > /dev/null 2>&1 &

echo "$jobid"
