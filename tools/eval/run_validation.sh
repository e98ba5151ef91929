#!/usr/bin/env bash
# The evaluation runs of docs/evaluation.md, on the project's validation objects (data/splits/objects.json): the
# 8 validation YCB scans in ../shared/data/objects and 2 generated objects of validation seed 9001 (10
# objects), with each shipped hand (the five-finger hand, the 8 cm and the 14 cm parallel jaw; methods
# baseline, oracle, true_mesh); the touches sweep on the first 6 of them in that order.
#   tools/eval/run_validation.sh OUT_DIR [BUILD_DIR]
# Resumable: rerun the same command after an interruption. On 2 cores about 4.5 min for the
# five-finger hand, 14 min for each jaw (1 touch, 10 trials), and 23 min for the touches sweep (baseline, 5 trials).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:?usage: run_validation.sh OUT_DIR [BUILD_DIR]}
bin=${2:-$root/build}/bin
# Paths relative to the current folder, so that run.json records no machine's absolute paths.
objects=$(realpath -m --relative-to=. "$root/../shared/data/objects")
split=$(realpath -m --relative-to=. "$root/data/splits/objects.json")
[[ -d "$objects" ]] || { echo "run_validation: $objects not found (the shared YCB scans)" >&2; exit 2; }
mkdir -p "$out"
"$bin/vhgrasp-objects" --count 2 --seed 9001 --out "$out/gen_val" >/dev/null
common=(--objects "$objects" --objects "$out/gen_val/manifest.json" --split "$split"
        --seed 1 --threads 2)
methods=baseline,oracle,true_mesh
/usr/bin/time -f "wall %e s" "$bin/vhgrasp-eval" "${common[@]}" --trials 10 --touches 1 --methods $methods \
  --out "$out/validation_t1" >"$out/validation_t1.log" 2>&1
# The same with each parallel jaw.
for hand in parallel_jaw parallel_jaw_wide; do
  /usr/bin/time -f "wall %e s" "$bin/vhgrasp-eval" "${common[@]}" --trials 10 --touches 1 --methods $methods \
    --hand $hand --out "$out/validation_t1_$hand" >"$out/validation_t1_$hand.log" 2>&1
done
# The first 6 validation scans, by the split's order, as a manifest (the scans are in metres).
/usr/bin/python3 - "$root/data/splits/objects.json" "$objects" "$out/sweep_objects.json" <<'PY'
import json, os, sys
split, objects, out = sys.argv[1:]
names = json.load(open(split))["validation"][:6]
rel = os.path.relpath(objects, os.path.dirname(os.path.abspath(out)))
json.dump({"format": "vhgrasp.objects/1", "objects": [{"name": n, "file": os.path.join(rel, n + ".obj")} for n in names]},
          open(out, "w"), indent=2)
PY
/usr/bin/time -f "wall %e s" "$bin/vhgrasp-eval" --objects "$out/sweep_objects.json" --seed 1 --threads 2 \
  --trials 5 --touches 0,1,2,3,4,5 --methods baseline --out "$out/touches_sweep" >"$out/touches_sweep.log" 2>&1
