#!/usr/bin/env bash
# A sharded brunovsky sweep with GNU parallel, on this machine or (with
# PARALLEL_HOSTS=host1,host2 and DIR on a shared file system) on several:
#
#   SHARDS=8 deploy/parallel.sh out/run1 rmrc --methods jinv,dls --q1=-pi..pi:101 --q2=-pi..pi:101
#
# The line that matters, for use on its own:
#
#   parallel -q --halt now,fail=1 brunovsky sweep rmrc ... --shard {}/8 --threads 1 --quiet -o out/shard-{}.csv ::: $(seq 0 7)
#   brunovsky sweep merge out/shard-*.csv -o out/sweep.csv
#
# (-q quotes the arguments, so `--targets "0,1;1,1"` survives the shell.)
set -euo pipefail
dir=${1:?usage: parallel.sh DIR SWEEP-KIND [SWEEP ARGS...]}
shift
n=${SHARDS:-4}
bin=${BRUNOVSKY:-brunovsky}
hosts=()
if [ -n "${PARALLEL_HOSTS:-}" ]; then hosts=(-S "$PARALLEL_HOSTS"); fi
mkdir -p "$dir"
parallel -q --halt now,fail=1 "${hosts[@]}" -j "${JOBS:-$n}" \
  "$bin" sweep "$@" --shard "{}/$n" --threads 1 --quiet -o "$dir/shard-{}.csv" ::: $(seq 0 $((n - 1)))
"$bin" sweep merge "$dir"/shard-*.csv -o "$dir/sweep.csv"
echo "parallel.sh: $n shards merged into $dir/sweep.csv"
