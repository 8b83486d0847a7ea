#!/usr/bin/env bash
# Submits a sharded brunovsky sweep as a Slurm job array and its merge as a
# job that starts only when every array task succeeded:
#
#   SHARDS=16 deploy/slurm/submit.sh /shared/run1 rmrc --methods jinv,dls --q1=-pi..pi:101 --q2=-pi..pi:101
#
# Result: /shared/run1/sweep.csv; logs in /shared/run1/logs/. If a task
# fails, --kill-on-invalid-dep cancels the merge instead of leaving it pending.
# SUBMIT_WAIT=1 makes this script wait until the merge has finished (and fail
# if it failed). Extra sbatch options (partition, account, time) go in
# SBATCH_PARTITION, SBATCH_ACCOUNT, SBATCH_TIMELIMIT, which sbatch reads itself.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
dir=${1:?usage: submit.sh DIR SWEEP-KIND [SWEEP ARGS...]}
shift
shards=${SHARDS:-4}
mkdir -p "$dir/logs"
dir=$(cd "$dir" && pwd)
marker="$dir/logs/.submitted"
touch "$marker"
sleep 1 # file times have 1 s resolution on some file systems: the merge's file must be newer
array=$(sbatch --parsable --array="0-$((shards - 1))" --export=ALL \
  --output="$dir/logs/%x-%A_%a.log" "$here/sweep.sbatch" "$dir" "$@")
array=${array%%;*}
echo "submitted array job $array ($shards shards)"
wait_flag=()
if [ "${SUBMIT_WAIT:-0}" = 1 ]; then wait_flag=(--wait); fi
merge=$(sbatch --parsable "${wait_flag[@]}" --dependency="afterok:$array" --kill-on-invalid-dep=yes \
  --export=ALL --output="$dir/logs/%x-%j.log" "$here/merge.sbatch" "$dir")
echo "submitted merge job ${merge%%;*} after array job $array: $dir/sweep.*"
if [ "${SUBMIT_WAIT:-0}" = 1 ]; then
  # a failed array task cancels the merge, and `sbatch --wait` then returns 0: check for its file
  for f in "$dir"/sweep.csv "$dir"/sweep.json; do
    if [ "$f" -nt "$marker" ]; then exit 0; fi
  done
  echo "submit.sh: the merge did not run (an array task failed?); see $dir/logs/" >&2
  exit 1
fi
