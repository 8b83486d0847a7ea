#!/usr/bin/env bash
#SBATCH --job-name=brunovsky-sweep
#SBATCH --array=0-3
#SBATCH --cpus-per-task=1
#
# One shard of a brunovsky sweep per array task. Submit with submit.sh (which
# sets the array size and queues the merge after it), or by hand:
#
#   sbatch --array=0-3 sweep.sbatch DIR rmrc --methods jinv,dls --q1=-pi..pi:9 --q2=-pi..pi:9
#
# DIR must be shared by all nodes. `--shard auto` turns SLURM_ARRAY_TASK_ID,
# _MIN, _STEP and _COUNT into the shard k/n (any single range `A-B[:S]` works;
# a list such as `--array=1,3,8` is refused), and `-o` writes
# DIR/shard-<task id>.<csv|json> atomically, behind a header naming the sweep,
# the shard and the count. $BRUNOVSKY names the binary (default: brunovsky on PATH).
set -euo pipefail
dir=${1:?usage: sweep.sbatch DIR SWEEP-KIND [SWEEP ARGS...]}
shift
ext=csv
for a in "$@"; do
  if [ "$a" = json ] || [ "$a" = --format=json ]; then ext=json; fi
done
out="$dir/shard-${SLURM_ARRAY_TASK_ID:?not inside a Slurm array task}.$ext"
echo "array task $SLURM_ARRAY_TASK_ID (ids $SLURM_ARRAY_TASK_MIN-${SLURM_ARRAY_TASK_MAX:-?}:${SLURM_ARRAY_TASK_STEP:-1}," \
  "$SLURM_ARRAY_TASK_COUNT tasks) of job ${SLURM_ARRAY_JOB_ID:-?} on $(hostname)"
"${BRUNOVSKY:-brunovsky}" sweep "$@" --shard auto --threads "${SLURM_CPUS_PER_TASK:-1}" --quiet -o "$out"
head -n 1 "$out"
