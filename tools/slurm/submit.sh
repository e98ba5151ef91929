#!/usr/bin/env bash
# Submits a vhgrasp-datagen run to Slurm: a job array over the shards (tools/slurm/datagen.sbatch, one task per
# PER_TASK shards) and a job that writes the data set's index once every task has succeeded (afterok).
#   tools/slurm/submit.sh [--cpus C] [--per_task N] [--datagen PATH] [--sbatch "EXTRA OPTIONS"] --shards A:B \
#       -- VHGRASP-DATAGEN ARGS (--objects ..., --part ..., --out DIR, ...)
# --out must be given (a folder every node sees). Prints the array's and the index job's ids. Resubmitting
# the same command after a failure makes only the missing shards.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
cpus=2 per_task=1 datagen="$here/../../build/bin/vhgrasp-datagen" shards="" extra=""
while [[ $# -gt 0 ]]; do
  case $1 in
    --cpus) cpus=$2; shift 2 ;;
    --per_task) per_task=$2; shift 2 ;;
    --datagen) datagen=$2; shift 2 ;;
    --sbatch) extra=$2; shift 2 ;;
    --shards) shards=$2; shift 2 ;;
    --) shift; break ;;
    *) echo "submit.sh: unknown option '$1' (see the usage at the top of this file)" >&2; exit 1 ;;
  esac
done
[[ "$shards" =~ ^([0-9]+):([0-9]+)$ ]] || { echo "submit.sh: --shards A:B is required (half-open)" >&2; exit 1; }
first=${BASH_REMATCH[1]} last=${BASH_REMATCH[2]}
((last > first)) || { echo "submit.sh: --shards $shards is empty" >&2; exit 1; }
[[ "$per_task" =~ ^[1-9][0-9]*$ ]] || { echo "submit.sh: --per_task must be a positive integer" >&2; exit 1; }
out=""
args=("$@")
for ((i = 0; i < ${#args[@]}; ++i)); do [[ "${args[i]}" == "--out" ]] && out=${args[i + 1]:-}; done
[[ -n "$out" ]] || { echo "submit.sh: give vhgrasp-datagen's --out (a folder every node sees)" >&2; exit 1; }
[[ -x "$datagen" ]] || { echo "submit.sh: $datagen is not an executable (build it, or pass --datagen)" >&2; exit 2; }
datagen=$(realpath "$datagen")
tasks=$(( (last - first + per_task - 1) / per_task ))
# shellcheck disable=SC2086
array=$(sbatch --parsable $extra --array="0-$((tasks - 1))" --cpus-per-task="$cpus" \
  "$here/datagen.sbatch" "$datagen" "$first" "$last" "$per_task" -- "$@")
array=${array%%;*}
# shellcheck disable=SC2086
index=$(sbatch --parsable $extra --dependency="afterok:$array" --job-name=vhgrasp-datagen-index \
  --output="vhgrasp-datagen-index-%j.log" --wrap="$(printf '%q ' "$datagen" --index_only --out "$out")")
index=${index%%;*}
echo "array $array ($tasks tasks), index $index"
