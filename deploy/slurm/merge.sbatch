#!/usr/bin/env bash
#SBATCH --job-name=brunovsky-merge
#SBATCH --cpus-per-task=1
#
# The merge after the array (submit.sh queues it with --dependency=afterok:<array job>):
# DIR/shard-* -> DIR/sweep.<csv|json>, byte-identical to the unsharded run's -o file.
# The merge refuses shards of another sweep or count left in DIR, and names
# missing or duplicated shards; it then exits 2 and the job fails.
set -euo pipefail
dir=${1:?usage: merge.sbatch DIR}
shopt -s nullglob
for ext in csv json; do
  files=("$dir"/shard-*."$ext")
  if [ ${#files[@]} -gt 0 ]; then
    echo "merging ${#files[@]} shard files on $(hostname)"
    "${BRUNOVSKY:-brunovsky}" sweep merge "${files[@]}" -o "$dir/sweep.$ext"
    head -n 1 "$dir/sweep.$ext"
    exit 0
  fi
done
echo "merge.sbatch: no shard files in $dir" >&2
exit 2
