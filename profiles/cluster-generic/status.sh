#!/usr/bin/env bash
# status.sh JOBID -> running | success | failed (the state submit.sh's job left in the spool)
set -euo pipefail
spool="${UNDULATE_CLUSTER_SPOOL:-${TMPDIR:-/tmp}/undulate-cluster}"
if [[ -f "$spool/$1.status" ]]; then cat "$spool/$1.status"; else echo failed; fi
