#!/usr/bin/env bash
# The label shift of a ground-truth change (issue 13): the current planners' candidates for 10 generated objects
# (validation seed 9002), one simulated scene each with 1 touch, labelled by two builds' vhgrasp-quality
# (P_G, N = 30, each build's defaults); prints per object the candidates with P_G >= 0.8 under each, and the totals.
#   tools/eval/label_shift.sh OLD_BIN NEW_BIN OUT_DIR
# OLD_BIN: the bin folder of the build before the change (e.g. a worktree of f1b406b^ built with
# `cmake --build build --target vhgrasp_quality`); NEW_BIN: this build's (scenes and plans come from it).
# Resumable: finished files are kept. About 8 min on 2 cores.
set -euo pipefail
old=$(realpath "${1:?usage: label_shift.sh OLD_BIN NEW_BIN OUT_DIR}")
new=$(realpath "${2:?usage: label_shift.sh OLD_BIN NEW_BIN OUT_DIR}")
out=${3:?usage: label_shift.sh OLD_BIN NEW_BIN OUT_DIR}
mkdir -p "$out"
cd "$out"
[[ -f gen/manifest.json ]] || "$new/vhgrasp-objects" --count 10 --seed 9002 --out gen >/dev/null
for f in gen/*.ply; do
  n=$(basename "$f" .ply)
  if [[ ! -f $n.grasps.json ]]; then
    "$new/vhgrasp-sim" "$f" --touches 1 --seed 1 --out "$n.pcd" --contacts "$n.csv" --truth "$n.truth.json" >"$n.sim.log" 2>&1
    "$new/vhgrasp-plan" "$n.pcd" --contacts "$n.csv" --out "$n.grasps.json" --threads 2 >"$n.plan.log" 2>&1 ||
      echo "$n: vhgrasp-plan exit $? (no candidates)"
  fi
  [[ -f $n.grasps.json ]] || continue
  for v in old new; do
    bin=$new
    [[ $v == old ]] && bin=$old
    if [[ ! -f $n.$v.json ]]; then
      "$bin/vhgrasp-quality" "$f" --truth "$n.truth.json" --grasps "$n.grasps.json" --json --threads 2 \
        >"$n.$v.json.tmp" 2>"$n.$v.err"
      mv "$n.$v.json.tmp" "$n.$v.json"
    fi
  done
done
/usr/bin/python3 - <<'PY'
import glob, json
total = {"old": [0, 0], "new": [0, 0]}
print("| object | candidates | P_G >= 0.8, old | new |\n|---|---|---|---|")
for f in sorted(glob.glob("*.new.json")):
    name = f[: -len(".new.json")]
    good = {}
    for v in ("old", "new"):
        grasps = json.load(open(f"{name}.{v}.json"))["grasps"]
        good[v] = sum(1 for g in grasps if g["p_g"] >= 0.8)
        total[v][0] += good[v]
        total[v][1] += len(grasps)
    print(f"| {name} | {len(grasps)} | {good['old']} | {good['new']} |")
print("| **all** | {} | {} ({:.1f} %) | {} ({:.1f} %) |".format(
    total["new"][1], total["old"][0], 100.0 * total["old"][0] / max(1, total["old"][1]),
    total["new"][0], 100.0 * total["new"][0] / max(1, total["new"][1])))
PY
