#!/usr/bin/env bash
# tools/slurm on a real one-node cluster (tests/slurm/cluster.sh): submit.sh's 2-task array over 2 small shards
# and its afterok index job must give the same data set, byte for byte, as one local run (timings.json aside:
# wall times). Skips (exit 77) with the reason when the daemons cannot start.
# Usage: slurm_test.sh BIN_DIR DATA_DIR
set -u
bin=$(realpath "$1")
data=$(realpath "$2")
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
source "$here/cluster.sh"
trap 'cluster_stop "$tmp/cluster"; rm -rf "$tmp"' EXIT
if ! cluster_start "$tmp/cluster" 2>"$tmp/why"; then
  echo "slurm_test: skipped: $(cat "$tmp/why")"
  exit 77
fi
mkdir -p "$tmp/objs"
cp "$data/objects/box_003.ply" "$data/objects/bottle_000.ply" "$tmp/objs/"
opts=(--objects "$tmp/objs" --part train --hand parallel_jaw --hypotheses 4 --perturbations 4
      --scenes_per_shard 2 --touches_max 1 --quiet)
"$bin/vhgrasp-datagen" "${opts[@]}" --shards 0:2 --threads 2 --out "$tmp/local" >/dev/null ||
  { echo "FAIL: the local run"; exit 1; }
cd "$tmp"
ids=$(bash "$here/../../tools/slurm/submit.sh" --cpus 1 --per_task 1 --shards 0:2 \
  --datagen "$bin/vhgrasp-datagen" -- "${opts[@]}" --out "$tmp/slurm") || { echo "FAIL: submit.sh: $ids"; exit 1; }
echo "slurm_test: submitted $ids"
for _ in $(seq 1 360); do
  [[ -z "$(squeue -h 2>/dev/null)" ]] && break
  sleep 0.5
done
failures=0
[[ -z "$(squeue -h 2>/dev/null)" ]] || { echo "FAIL: jobs still queued after 180 s: $(squeue)"; failures=1; }
[[ -s "$tmp/slurm/index.json" ]] || { echo "FAIL: no index.json (the index job did not run): $(cat "$tmp"/vhgrasp-datagen-*.log 2>/dev/null | tail -20)"; failures=1; }
ls "$tmp"/vhgrasp-datagen-*_0.log "$tmp"/vhgrasp-datagen-*_1.log >/dev/null 2>&1 || { echo "FAIL: not two array tasks"; failures=1; }
(cd "$tmp/local" && find . -type f ! -name timings.json | sort) >"$tmp/l"
(cd "$tmp/slurm" && find . -type f ! -name timings.json | sort) >"$tmp/s"
cmp -s "$tmp/l" "$tmp/s" || { echo "FAIL: other files: $(diff "$tmp/l" "$tmp/s" | head)"; failures=1; }
while read -r f; do
  cmp -s "$tmp/local/$f" "$tmp/slurm/$f" || { echo "FAIL: $f differs between the local and the Slurm run"; failures=1; }
done <"$tmp/l"
if [[ $failures == 0 ]]; then echo "slurm_test: the array's shards equal the local run's"; exit 0; fi
exit 1
