#!/usr/bin/env bash
# End-to-end checks of the command-line tools: outputs, JSON keys, files written, exit codes (design §7).
# Usage: cli_test.sh BIN_DIR DATA_DIR
set -u
bin=$1
data=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
expect_code() {  # expected command...
  local want=$1; shift
  "$@" >"$tmp/out" 2>"$tmp/err"
  local got=$?
  [[ $got == "$want" ]] || fail "exit $got (want $want): $* -- $(head -c 300 "$tmp/err")"
}

scene="$data/scenes/tabletop_box_cylinder.pcd"
expect_code 0 "$bin/vhgrasp-segment" "$scene" --json --out "$tmp/object.pcd"
python3 - "$tmp/out" <<'PY' || fail "vhgrasp-segment --json keys or values"
import json, sys
j = json.load(open(sys.argv[1]))
assert list(j) == ["plane", "T_CW", "object", "clusters", "timings_ms"], list(j)
assert set(j["plane"]) == {"normal", "d"}
assert len(j["T_CW"]) == 4 and all(len(r) == 4 for r in j["T_CW"]) and j["T_CW"][3] == [0, 0, 0, 1]
o = j["object"]
assert set(o) == {"points", "reduced", "bbox_min", "bbox_max", "extent"}
assert o["reduced"] == 100 and o["points"] > 300
assert len(j["clusters"]) == 2 and j["clusters"][0]["points"] >= j["clusters"][1]["points"]
assert all(0.05 < e < 0.15 for e in o["extent"]), o["extent"]
PY
head -c 400 "$tmp/object.pcd" | grep -q "FIELDS x y z normal_x normal_y normal_z" || fail "--out fields"
head -c 400 "$tmp/object.pcd" | grep -q "VIEWPOINT 0 0 0 1 0 0 0" || fail "--out VIEWPOINT"
ls -a "$tmp" | grep -q '\.tmp-' && fail "temporary file left behind"

expect_code 0 "$bin/vhgrasp-segment" "$scene" --cluster 1
grep -q "cluster 1:" "$tmp/out" || fail "--cluster 1 not taken"
expect_code 0 "$bin/vhgrasp-segment" --help
grep -q -- "--plane_distance_m" "$tmp/out" || fail "--help lists options"

expect_code 1 "$bin/vhgrasp-segment" "$scene" --no_such_flag
expect_code 1 "$bin/vhgrasp-segment" "$scene" --voxel_leaf_m -1
grep -q "voxel_leaf_m = -1; must be > 0" "$tmp/err" || fail "option error message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-segment" "$scene" --cluster 9
expect_code 2 "$bin/vhgrasp-segment" "$tmp/missing.pcd"
grep -q "no such file" "$tmp/err" || fail "missing-file message"
printf 'VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nDATA ascii\n1 2 3\n4 x 6\n' >"$tmp/bad.pcd"
expect_code 2 "$bin/vhgrasp-segment" "$tmp/bad.pcd"
grep -q "line 9, column 2 (y)" "$tmp/err" || fail "bad-cell message: $(cat "$tmp/err")"
expect_code 2 "$bin/vhgrasp-segment" "$scene" --out "$tmp/no/such/dir/o.pcd"

# An empty table: exit 3, saying what was found.
expect_code 0 "$bin/vhgrasp-synth" --out "$tmp/synth.pcd" --width 160 --height 120 --fx 131.25 --fy 131.25 \
  --cx 79.5 --cy 59.5
expect_code 3 "$bin/vhgrasp-segment" "$tmp/synth.pcd" --crop_box_C -0.1 -0.1 0 0.1 0.1 0.5
grep -q "S1:" "$tmp/err" || fail "no-object message"

if [[ $failures == 0 ]]; then echo "cli_test: all checks passed"; exit 0; fi
echo "cli_test: $failures check(s) failed"
exit 1
