#!/usr/bin/env bash
# The project's training data for the five-finger hand (armar6), on one machine: the data set that
# data/datasets/armar6_v1.md describes, made by a generator built from one pinned commit outside the work
# tree, so that work landing meanwhile never mixes two codes in one data set.
#   tools/datagen/generate.sh [--commit REV] [--threads N] [train|validation|all]   (default: all)
# Resumable: rerun the same command after an interruption (or in a later session on the same machine) and it
# makes only the missing shards. The data set goes to ${XDG_CACHE_HOME:-~/.cache}/vhgrasp/datasets/; the
# pinned source, build and install to .../vhgrasp/src/REV, .../vhgrasp/build/REV and .../vhgrasp/install/REV. Needs ../shared/data beside the
# checkout (the YCB and KIT scans).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
commit=$(git -C "$root" rev-parse HEAD) threads=0 what=all
# The commit the recorded data set was made with (data/datasets/armar6_v1.md); --commit overrides.
pinned_file="$root/data/datasets/armar6_v1.commit"
[[ -f "$pinned_file" ]] && commit=$(cat "$pinned_file")
while [[ $# -gt 0 ]]; do
  case $1 in
    --commit) commit=$(git -C "$root" rev-parse "$2"); shift 2 ;;
    --threads) threads=$2; shift 2 ;;
    train|validation|all) what=$1; shift ;;
    *) echo "generate.sh: unknown argument '$1' (see the usage at the top of this file)" >&2; exit 1 ;;
  esac
done
cache=${XDG_CACHE_HOME:-$HOME/.cache}/vhgrasp
shared=$(cd "$root/.." && pwd)/shared/data
[[ -d "$shared/objects_train" ]] || { echo "generate.sh: $shared/objects_train not found" >&2; exit 2; }
src=$cache/src/$commit build=$cache/build/$commit prefix=$cache/install/$commit
if [[ ! -e "$src/.git" ]]; then
  mkdir -p "$cache/src"
  git -C "$root" worktree add --detach "$src" "$commit" >&2
fi
# Installed (not run from the build tree), so that its library is this commit's whatever is rebuilt later.
if [[ ! -x "$prefix/bin/vhgrasp-datagen" ]]; then
  echo "generate.sh: building vhgrasp at $commit in $build, installing into $prefix" >&2
  cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=Release -DVHGRASP_BUILD_TESTS=OFF >/dev/null
  cmake --build "$build" -j "$(nproc)"
  cmake --install "$build" --prefix "$prefix" >/dev/null
fi
bin=$prefix/bin
# Validation: the 8 validation scans and vhgrasp-eval's 2 generated validation objects (seed 9001).
gen_val=$cache/datasets/objects_seed9001
[[ -f "$gen_val/manifest.json" ]] || "$bin/vhgrasp-objects" --count 2 --seed 9001 --out "$gen_val" >/dev/null
# Training: the split's training scans of ../shared/data/objects (a manifest: that folder holds the
# validation scans too), the 42 YCB scans and the 121 KIT scans (resized) of objects_train.
ycb_train=$cache/datasets/objects_ycb_train.json
/usr/bin/python3 - "$src/data/splits/objects.json" "$shared/objects" "$ycb_train" <<'PY'
import json, os, sys
split, folder, out = sys.argv[1:]
names = [n for n in json.load(open(split))["train"] if os.path.exists(os.path.join(folder, n + ".obj"))]
objs = [{"name": n, "file": os.path.join(folder, n + ".obj")} for n in names]
tmp = out + ".tmp"
json.dump({"format": "vhgrasp.objects/1", "objects": objs}, open(tmp, "w"), indent=2)
os.replace(tmp, out)
PY
common=(--hand armar6 --split "$src/data/splits/objects.json" --scenes_per_shard 25 --touches_min 0
        --touches_max 5 --threads "$threads")
run() {  # name, shards, args...
  local name=$1 shards=$2
  shift 2
  local out=$cache/datasets/$name
  mkdir -p "$out"
  echo "generate.sh: $name shards $shards -> $out ($(date -u +%FT%TZ))" >&2
  /usr/bin/time -f "wall %e s" "$bin/vhgrasp-datagen" "${common[@]}" --shards "$shards" --out "$out" "$@" \
    2>>"$out/generate.log"
}
if [[ $what == validation || $what == all ]]; then
  run armar6_v1_validation 0:12 --part validation --seed 2 --objects "$shared/objects" \
    --objects "$gen_val/manifest.json"
fi
if [[ $what == train || $what == all ]]; then
  run armar6_v1_train 0:120 --part train --seed 1 --objects "$ycb_train" \
    --objects "$shared/objects_train/ycb" --objects_resized "$shared/objects_train/kit"
fi
