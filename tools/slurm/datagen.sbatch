#!/usr/bin/env bash
# One task of a vhgrasp-datagen job array: task i makes shards [FIRST + i*PER_TASK, FIRST + (i+1)*PER_TASK)
# (clipped to LAST) with SLURM_CPUS_PER_TASK threads, without the index (the dependent index job writes it).
#   sbatch --array=0-(T-1) --cpus-per-task=C tools/slurm/datagen.sbatch DATAGEN FIRST LAST PER_TASK -- ARGS...
# ARGS are vhgrasp-datagen's own (--objects, --part, --out, ...), the same for every task. tools/slurm/submit.sh
# computes T and submits the array and the index job.
#SBATCH --job-name=vhgrasp-datagen
#SBATCH --output=vhgrasp-datagen-%A_%a.log
set -euo pipefail
datagen=$1 first=$2 last=$3 per_task=$4
shift 4
[[ "${1:-}" == "--" ]] && shift
task=${SLURM_ARRAY_TASK_ID:?not run as a Slurm array task}
a=$((first + task * per_task))
b=$((a + per_task))
((b > last)) && b=$last
((a >= b)) && { echo "datagen.sbatch: task $task has no shard (shards $first:$last, $per_task per task)"; exit 0; }
exec "$datagen" "$@" --shards "$a:$b" --threads "${SLURM_CPUS_PER_TASK:-1}" --no_index
