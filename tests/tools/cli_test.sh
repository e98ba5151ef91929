#!/usr/bin/env bash
# End-to-end checks of the command-line tools: outputs, JSON keys, files written, exit codes (design §7).
# Usage: cli_test.sh BIN_DIR DATA_DIR
set -u
bin=$1
data=$2
source "$(dirname "$0")/test_lib.sh"

scene="$data/scenes/tabletop_box_cylinder.pcd"
expect_code 0 "$bin/vhgrasp-segment" "$scene" --json --out "$tmp/object.pcd"
cp "$tmp/out" "$tmp/segment.json"
python3 - "$tmp/out" <<'PY' || fail "vhgrasp-segment --json keys or values"
import json, sys
j = json.load(open(sys.argv[1]))
assert list(j) == ["plane", "T_CW", "object", "planes", "clusters", "chosen_cluster", "counts", "notes",
                   "timings_ms"], list(j)
assert j["chosen_cluster"] == 0 and j["counts"]["input"] >= j["counts"]["finite"] >= j["counts"]["cropped"] > 0
assert j["counts"]["clusters"] >= len(j["clusters"]) and j["counts"]["completion"] == j["object"]["completion"]
assert any(n.startswith("symmetry:") for n in j["notes"]), j["notes"]
table = [p for p in j["planes"] if p["table"]]
assert len(table) == 1 and table[0]["rests_on"] == -1 and table[0]["inliers"] > 1000, j["planes"]
assert set(j["plane"]) == {"normal", "d"}
assert len(j["T_CW"]) == 4 and all(len(r) == 4 for r in j["T_CW"]) and j["T_CW"][3] == [0, 0, 0, 1]
o = j["object"]
assert set(o) == {"points", "reduced", "free_space", "completion", "bbox_min", "bbox_max", "extent"}
assert o["reduced"] == 100 and o["points"] > 300 and o["free_space"] > 100 and o["completion"] > 0, o
assert "symmetry" in j["timings_ms"] and "free_space_rays" in j["timings_ms"], j["timings_ms"]
assert len(j["clusters"]) == 2 and j["clusters"][0]["points"] >= j["clusters"][1]["points"]
assert all(0.05 < e < 0.15 for e in o["extent"]), o["extent"]
PY
head -c 400 "$tmp/object.pcd" | grep -q "FIELDS x y z normal_x normal_y normal_z" || fail "--out fields"
# Without what S1 prepares for the GPIS beyond the paper's: no free space, no completion, neither step timed.
expect_code 0 "$bin/vhgrasp-segment" "$scene" --json --free_space off --symmetry off
python3 - "$tmp/out" <<'PY' || fail "vhgrasp-segment --free_space off --symmetry off"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["object"]["free_space"] == 0 and j["object"]["completion"] == 0, j["object"]
assert "symmetry" not in j["timings_ms"] and "free_space_rays" not in j["timings_ms"], j["timings_ms"]
PY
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
printf 'VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nPOINTS 2\nDATA ascii\n1 2 3\n4 x 6\n' >"$tmp/bad.pcd"
expect_code 2 "$bin/vhgrasp-segment" "$tmp/bad.pcd"
grep -q "line 10, column 2 (y)" "$tmp/err" || fail "bad-cell message: $(cat "$tmp/err")"
expect_code 2 "$bin/vhgrasp-segment" "$scene" --out "$tmp/no/such/dir/o.pcd"
# The S1 options are one list, shared by vhgrasp-segment and vhgrasp-plan; bad values name the option.
expect_code 1 "$bin/vhgrasp-segment" "$scene" --segmentation watershed
grep -q "expected 'euclidean' or 'lccp'" "$tmp/err" || fail "--segmentation message"
expect_code 1 "$bin/vhgrasp-plan" "$scene" --support_fraction 0
grep -q "support_fraction = 0" "$tmp/err" || fail "--support_fraction message"
expect_code 1 "$bin/vhgrasp-segment" "$scene" --up_C nan 0 0
grep -q "must be finite" "$tmp/err" || fail "--up_C nan message"
# A negative seed was read as 2^64 - 1; now it is a usage error, in every tool that takes one.
expect_code 1 "$bin/vhgrasp-plan" "$scene" --seed -1
grep -q "must be an integer in \[0, " "$tmp/err" || fail "--seed -1 message (plan)"
expect_code 1 "$bin/vhgrasp-objects" --seed -5 --out "$tmp/neg"
grep -q "must be an integer in \[0, " "$tmp/err" || fail "--seed -5 message (objects)"
for tool in vhgrasp-segment vhgrasp-plan; do
  "$bin/$tool" --help | grep -q -- "--lccp_seed_resolution_m" || fail "$tool --help lacks the shared S1 options"
done
# --hand's help names every shipped hand file, and each name is taken as --hand.
hand_names=$(cd "$data/hands" && LC_ALL=C ls *.json | sed 's/\.json$//')
hands=$(echo "$hand_names" | paste -sd, | sed 's/,/, /g')
for tool in vhgrasp-plan vhgrasp-eval vhgrasp-quality; do
  "$bin/$tool" --help | grep -qF "a shipped hand ($hands) or a hand file" || fail "$tool --help: shipped hands ($hands)"
done
for hand in $hand_names; do
  expect_code 0 "$bin/vhgrasp-plan" "$scene" --hand "$hand" --top 1 --json
  grep -q "\"hand\": \"$hand\"" "$tmp/out" || fail "--hand $hand: the grasps file names another hand"
done
# --labels: a cloud without a label field is refused; with one, every labelled object is scored.
expect_code 2 "$bin/vhgrasp-segment" "$scene" --labels
grep -q "no integer field 'label'" "$tmp/err" || fail "--labels without labels"

# Image sizes, principal points and camera positions out of range are usage errors, not late "empty cloud"s.
expect_code 1 "$bin/vhgrasp-synth" --out "$tmp/huge.pcd" --width 100000 --height 100000
grep -q "PinholeCamera::kMaxSidePx" "$tmp/err" || fail "vhgrasp-synth --width message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-synth" --out "$tmp/huge.pcd" --cx 1e30
grep -q "principal point" "$tmp/err" || fail "vhgrasp-synth --cx message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-synth" --out "$tmp/huge.pcd" --camera_position_W inf 0 0  # the flag's old name
grep -q "camera_position_S" "$tmp/err" || fail "vhgrasp-synth --camera_position_W message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-synth" --out "$tmp/huge.pcd" --look_at_S 0 0 1e9
grep -q "look_at_S" "$tmp/err" || fail "vhgrasp-synth --look_at_S message: $(cat "$tmp/err")"
[[ ! -e "$tmp/huge.pcd" ]] || fail "vhgrasp-synth wrote a cloud on a usage error"
# Object counts and indices are bounded: no DBL_MAX in the message, no int overflow.
expect_code 1 "$bin/vhgrasp-objects" --count -1 --out "$tmp/neg"
grep -q "1.79769" "$tmp/err" && fail "vhgrasp-objects --count -1 message prints DBL_MAX: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-objects" --first 2147483647 --count 2 --out "$tmp/neg"

# An empty table: exit 3, saying what was found.
expect_code 0 "$bin/vhgrasp-synth" --out "$tmp/synth.pcd" --width 160 --height 120 --fx 131.25 --fy 131.25 \
  --cx 79.5 --cy 59.5
expect_code 3 "$bin/vhgrasp-segment" "$tmp/synth.pcd" --crop_box_C -0.1 -0.1 0 0.1 0.1 0.5
grep -q "S1:" "$tmp/err" || fail "no-object message"

# vhgrasp-fuse on the segmented object, with a touch.
printf 'x,y,z\n0.05,0.05,0.95\n' >"$tmp/touch.csv"
expect_code 0 "$bin/vhgrasp-fuse" "$tmp/object.pcd" --contacts "$tmp/touch.csv" --json --mesh "$tmp/mesh.ply" \
  --resolution_m 0.006
python3 - "$tmp/out" <<'PY' || fail "vhgrasp-fuse --json keys or values"
import json, sys
j = json.load(open(sys.argv[1]))
assert list(j) == ["observations", "kernel", "hyperparameters", "timings_ms", "mesh"], list(j)
assert j["observations"]["visual_points"] == 100 and j["observations"]["tactile_points"] == 1
assert j["kernel"] == "thin_plate"
m = j["mesh"]
assert set(m) == {"vertices", "faces", "watertight", "components", "area_m2", "volume_m3"}
assert m["watertight"] is True and m["components"] == 1 and m["volume_m3"] > 0
PY
head -c 300 "$tmp/mesh.ply" | grep -q "property float variance" || fail "mesh PLY lacks the variance"
# --scene: S1 first, then the pipeline's one-view estimate, cut at the table and, with --free_space and
# --symmetry on (the defaults), bounded by the free space and completed by symmetry: its volume is smaller than
# the paper's (both off), and no vertex is below the table.
for fs in on off; do
  expect_code 0 "$bin/vhgrasp-fuse" --scene "$scene" --free_space "$fs" --symmetry "$fs" --json \
    --mesh "$tmp/scene_$fs.ply" --resolution_m 0.006
  cp "$tmp/out" "$tmp/scene_$fs.json"
done
python3 - "$tmp/scene_on.json" "$tmp/scene_off.json" "$tmp/scene_on.ply" "$tmp/segment.json" <<'PY' ||
import json, struct, sys
on, off = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert (on["scene"]["free_space"], on["scene"]["symmetry"], off["scene"]["free_space"]) == ("on", "on", "off")
assert on["scene"]["chosen_cluster"] == 0 and on["scene"]["clusters"] == 2, on["scene"]
assert any(n.startswith("symmetry:") for n in on["scene"]["notes"]) and len(on["scene"]["T_CW"]) == 4
assert on["observations"]["free_space_points"] > 0 and off["observations"]["free_space_points"] == 0
assert on["observations"]["completion_points"] > 0 and off["observations"]["completion_points"] == 0
assert 0 < on["mesh"]["volume_m3"] < off["mesh"]["volume_m3"], (on["mesh"], off["mesh"])
data = open(sys.argv[3], "rb").read()
end = data.index(b"end_header\n") + len(b"end_header\n")
head = data[:end].decode().split("\n")
n = int(next(l for l in head if l.startswith("element vertex")).split()[2])
props = [l.split()[2] for l in head[head.index(next(l for l in head if l.startswith("element vertex"))) + 1:]
         if l.startswith("property float")]
assert "binary_little_endian" in head[1] and props[:3] == ["x", "y", "z"], head
plane = json.load(open(sys.argv[4]))["plane"]
lowest = min(sum(a * b for a, b in zip(plane["normal"], struct.unpack_from("<3f", data, end + 4 * len(props) * i)))
             + plane["d"] for i in range(n))
assert lowest > -0.002, lowest
PY
  fail "vhgrasp-fuse --scene: free space, volumes or the table cut"
expect_code 1 "$bin/vhgrasp-fuse" "$tmp/object.pcd" --scene "$scene"
expect_code 1 "$bin/vhgrasp-fuse" --json
printf 'x,y,z\n0.05,oops,0.95\n' >"$tmp/bad.csv"
expect_code 2 "$bin/vhgrasp-fuse" "$tmp/object.pcd" --contacts "$tmp/bad.csv"
grep -q "line 2, column 2 (y)" "$tmp/err" || fail "bad contacts message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-fuse" "$tmp/object.pcd" --kernel rbf
# The fit's size is bounded up front: outside points, and observation rows (a touch file of 4000 rows).
expect_code 1 "$bin/vhgrasp-fuse" "$tmp/object.pcd" --outside_points 1000000000
grep -q "outside_points = 1000000000; must be in \[0, 1000\]" "$tmp/err" || fail "--outside_points bound message"
python3 -c "
print('x,y,z')
for i in range(4000): print(f'{0.05 + 2e-4 * (i % 64)},{0.05 + 2e-4 * (i // 64)},0.95')" >"$tmp/many.csv"
expect_code 2 "$bin/vhgrasp-fuse" "$tmp/object.pcd" --contacts "$tmp/many.csv"
grep -q "more than the 4000 a fit takes" "$tmp/err" || fail "observation rows bound message"
# All points identical: no surface, exit 2 naming the file.
printf 'VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 3\nHEIGHT 1\nPOINTS 3\nDATA ascii\n0 0 1\n0 0 1\n0 0 1\n' >"$tmp/same.pcd"
expect_code 2 "$bin/vhgrasp-fuse" "$tmp/same.pcd"
grep -q "same.pcd: 3 point(s) and none with an estimable normal" "$tmp/err" ||
  fail "identical-points message: $(cat "$tmp/err")"
printf 'VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n0 0 1\n' >"$tmp/one.pcd"
expect_code 2 "$bin/vhgrasp-fuse" "$tmp/one.pcd"
grep -q "one.pcd: 1 point(s) and none" "$tmp/err" || fail "one-point message: $(cat "$tmp/err")"
printf 'VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 5\nHEIGHT 1\nPOINTS 5\nDATA ascii\n0 0 1\n0.01 0 1\n0.02 0 1\n0.03 0 1\n0.04 0 1\n' >"$tmp/line.pcd"
expect_code 2 "$bin/vhgrasp-fuse" "$tmp/line.pcd"
grep -q "line.pcd: 5 point(s) and none" "$tmp/err" || fail "collinear-points message: $(cat "$tmp/err")"
# A grid beyond the documented range is a usage error before any work; GPIS options too.
expect_code 1 "$bin/vhgrasp-fuse" "$tmp/object.pcd" --resolution_m 10 --mesh "$tmp/coarse.ply"
grep -q "resolution_m = 10; must be in \[0.0005, 0.1\] m" "$tmp/err" || fail "coarse grid message: $(cat "$tmp/err")"
[[ ! -e "$tmp/coarse.ply" ]] || fail "vhgrasp-fuse wrote a mesh"
expect_code 1 "$bin/vhgrasp-fuse" "$tmp/object.pcd" --resolution_m 1e-6
expect_code 1 "$bin/vhgrasp-fuse" "$tmp/object.pcd" --gradient_slope 1e308
grep -q "gradient_slope = 1e+308" "$tmp/err" || fail "gradient_slope range: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-fuse" "$tmp/object.pcd" --visual_noise_m 1e308
expect_code 1 "$bin/vhgrasp-fuse" "$tmp/object.pcd" --touch_targets -1
# A byte-order mark before the contacts' header is skipped; a touch 1e30 m away names its line.
printf '\xef\xbb\xbfx,y,z\r\n0.05,0.05,0.95\r\n' >"$tmp/bom.csv"
expect_code 0 "$bin/vhgrasp-fuse" "$tmp/object.pcd" --contacts "$tmp/bom.csv"
printf 'x,y,z\n1e30,0,0\n' >"$tmp/far.csv"
expect_code 2 "$bin/vhgrasp-fuse" "$tmp/object.pcd" --contacts "$tmp/far.csv"
grep -q "far.csv: line 2" "$tmp/err" || fail "far touch message: $(cat "$tmp/err")"
# A cloud without normals gets them estimated.
python3 - "$tmp/plain.pcd" <<'PY'
import math, random, sys
random.seed(1)
pts = []
while len(pts) < 300:  # the half of a 4 cm sphere facing a sensor at x = -0.5 m
    u = [random.gauss(0, 1) for _ in range(3)]
    n = math.sqrt(sum(c * c for c in u))
    u = [c / n for c in u]
    if u[0] < 0:
        pts.append([0.04 * c for c in u])
with open(sys.argv[1], "w") as f:
    f.write("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH %d\nHEIGHT 1\n" % len(pts))
    f.write("VIEWPOINT -0.5 0 0 1 0 0 0\nPOINTS %d\nDATA ascii\n" % len(pts))
    for p in pts:
        f.write("%.6f %.6f %.6f\n" % tuple(p))
PY
expect_code 0 "$bin/vhgrasp-fuse" "$tmp/plain.pcd" --json
python3 -c "import json,sys; j=json.load(open(sys.argv[1])); assert j['observations']['normals_estimated'] and j['mesh']['watertight'] and j['mesh']['volume_m3'] > 0" "$tmp/out" \
  || fail "fuse of a cloud without normals"

# vhgrasp-quality: the parallel jaw across a 5 cm cube, in the object frame and mapped through a truth file.
cat >"$tmp/cube.obj" <<'OBJ'
v -0.025 -0.025 0.001
v 0.025 -0.025 0.001
v -0.025 0.025 0.001
v 0.025 0.025 0.001
v -0.025 -0.025 0.051
v 0.025 -0.025 0.051
v -0.025 0.025 0.051
v 0.025 0.025 0.051
f 1 3 4 2
f 5 6 8 7
f 1 2 6 5
f 2 4 8 6
f 4 3 7 8
f 3 1 5 7
OBJ
echo '{"format": "vhgrasp.grasps/1", "frame": "object", "grasps": [{"pose": [[1,0,0,0],[0,1,0,0],[0,0,1,0.02],[0,0,0,1]]}, {"pose": [[1,0,0,0.5],[0,1,0,0],[0,0,1,0.02],[0,0,0,1]]}]}' >"$tmp/grasps.json"
echo '{"format": "vhgrasp.grasps/1", "frame": "C", "grasps": [{"pose": [[1,0,0,0.1],[0,1,0,0.2],[0,0,1,0.32],[0,0,0,1]]}]}' >"$tmp/grasps_C.json"
echo '{"format": "vhgrasp.truth/1", "mesh": "cube.obj", "scale": 1.0, "T_C_object": [[1,0,0,0.1],[0,1,0,0.2],[0,0,1,0.3],[0,0,0,1]]}' >"$tmp/truth.json"
expect_code 0 "$bin/vhgrasp-quality" "$tmp/cube.obj" --grasps "$tmp/grasps.json" --hand parallel_jaw --perturbations 10 --json \
  --export "$tmp/quality.glb"
head -c 4 "$tmp/quality.glb" | grep -q glTF || fail "--export wrote no glb"
# Progress into a log (stderr is a file here): plain lines ending in a newline, the last "2 / 2"; --quiet: none.
grep -q $'\r' "$tmp/err" && fail "vhgrasp-quality progress redraws into a log"
grep -q "^vhgrasp-quality: grasps 2 / 2" "$tmp/err" || fail "vhgrasp-quality progress: $(cat "$tmp/err")"
python3 - "$tmp/out" <<'PY' || fail "vhgrasp-quality --json keys or values"
import json, sys
g = json.load(open(sys.argv[1]))["grasps"]
assert len(g) == 2
keys = ["contacts", "contact_count", "force_closure", "epsilon", "p_g", "starts_in_collision", "stop_reason",
        "approach_distance_m", "preshape", "mu", "contact_model"]
assert list(g[0]) == keys, list(g[0])
assert g[0]["force_closure"] and g[0]["contact_count"] >= 6 and g[0]["p_g"] >= 0.8 and g[0]["contact_model"] == "soft_finger"
assert not g[1]["force_closure"] and g[1]["contact_count"] == 0 and g[1]["p_g"] == 0
assert g[0]["stop_reason"] == "object" and g[1]["stop_reason"] == "overshoot", (g[0]["stop_reason"], g[1]["stop_reason"])
assert g[0]["preshape"] == "open"
PY
cp "$tmp/out" "$tmp/object_frame.json"
# The same cube with every face turned inward: loaded as vhgrasp-sim and vhgrasp-eval load a true mesh (faces
# turned outward), so it is scored the same.
sed -E 's/^f ([0-9]+) ([0-9]+) ([0-9]+) ([0-9]+)$/f \4 \3 \2 \1/' "$tmp/cube.obj" >"$tmp/inward.obj"
cmp -s "$tmp/cube.obj" "$tmp/inward.obj" && fail "the test's face flip changed nothing"
expect_code 0 "$bin/vhgrasp-quality" "$tmp/inward.obj" --grasps "$tmp/grasps.json" --hand parallel_jaw --perturbations 10 --json
python3 - "$tmp/out" "$tmp/object_frame.json" <<'PY' || fail "an inward-facing closed cube is not scored as the cube"
import json, sys
a, b = (json.load(open(p))["grasps"] for p in sys.argv[1:])
assert [(g["force_closure"], g["p_g"], g["contact_count"]) for g in a] == [(g["force_closure"], g["p_g"], g["contact_count"]) for g in b], (a, b)
PY
expect_code 0 "$bin/vhgrasp-quality" "$tmp/cube.obj" --grasps "$tmp/grasps_C.json" --truth "$tmp/truth.json" \
  --hand parallel_jaw --perturbations 10 --json
python3 - "$tmp/out" "$tmp/object_frame.json" <<'PY' || fail "vhgrasp-quality --truth mapping"
import json, sys
a = json.load(open(sys.argv[1]))["grasps"][0]
b = json.load(open(sys.argv[2]))["grasps"][0]
assert a["contact_count"] == b["contact_count"] and abs(a["epsilon"] - b["epsilon"]) < 1e-9 and a["p_g"] == b["p_g"]
PY
expect_code 2 "$bin/vhgrasp-quality" "$tmp/cube.obj" --grasps "$tmp/grasps_C.json" --hand parallel_jaw
grep -q 'need --truth' "$tmp/err" || fail "frame C without truth message"
expect_code 2 "$bin/vhgrasp-quality" "$tmp/cube.obj" --grasps "$tmp/grasps.json" --hand no_such_hand
echo '{"format": "vhgrasp.grasps/1", "frame": "object", "grasps": [{"pose": [[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}]}' >"$tmp/bad_grasps.json"
expect_code 2 "$bin/vhgrasp-quality" "$tmp/cube.obj" --grasps "$tmp/bad_grasps.json"
grep -q 'grasps\[0\].pose' "$tmp/err" || fail "bad pose message: $(cat "$tmp/err")"
sed 's#vhgrasp.grasps/1#vhgrasp.grasps/9#' "$tmp/grasps.json" >"$tmp/grasps_v9.json"
expect_code 2 "$bin/vhgrasp-quality" "$tmp/cube.obj" --grasps "$tmp/grasps_v9.json"
grep -q 'grasps_v9.json: format' "$tmp/err" || fail "unknown grasps format message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-quality" "$tmp/cube.obj" --grasps "$tmp/grasps.json" --top -1
grep -q -- '--top' "$tmp/err" || fail "--top -1 message: $(cat "$tmp/err")"

# vhgrasp-plan end to end on the sample scene: the grasps file of design §6, a glb, exit codes.
expect_code 0 "$bin/vhgrasp-plan" "$scene" --hypotheses 4 --top 3 --json --out "$tmp/plan.json" \
  --export "$tmp/plan.glb" --method baseline
python3 - "$tmp/out" "$tmp/plan.json" <<'PY' || fail "vhgrasp-plan --json / --out keys or values"
import json, sys
shown, written = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
for j in (shown, written):
    assert list(j) == ["format", "frame", "hand", "scorer", "T_CW", "grasps", "grasps_W", "timings_ms",
                       "report"], list(j)
    assert j["format"] == "vhgrasp.grasps/1" and j["frame"] == "C" and j["hand"] == "armar6"
    assert j["scorer"] == "baseline", j["scorer"]
    assert len(j["grasps"]) == len(j["grasps_W"]) >= 1
    keys = ["rank", "score", "baseline_score", "network_p_g", "planner", "preshape", "quality", "pose", "position",
            "quaternion_wxyz", "approach", "joints", "contacts"]
    for g in j["grasps"] + j["grasps_W"]:
        assert list(g) == keys, list(g)
        assert g["planner"] in ("skeleton", "surface", "top") and len(g["contacts"]) >= 1
        assert g["baseline_score"] == g["quality"] == g["score"] and g["network_p_g"] is None
    scores = [g["score"] for g in j["grasps"]]
    assert scores == sorted(scores, reverse=True) and [g["rank"] for g in j["grasps"]] == list(range(1, len(scores) + 1))
    assert set(j["timings_ms"]) >= {"S1", "S2", "S3", "S4_mesh", "S5", "S6", "S7"}
assert len(shown["grasps"]) <= 3 and len(written["grasps"]) >= len(shown["grasps"])
PY
head -c 4 "$tmp/plan.glb" | grep -q glTF || fail "vhgrasp-plan --export is not a glb"
# assimp reads the glb back (vhgrasp-quality loads it as a mesh).
echo '{"format": "vhgrasp.grasps/1", "frame": "object", "grasps": [{"pose": [[1,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]]}]}' >"$tmp/far.json"
expect_code 0 "$bin/vhgrasp-quality" "$tmp/plan.glb" --grasps "$tmp/far.json" --perturbations 1
expect_code 0 "$bin/vhgrasp-plan" "$scene" --hypotheses 2 --planners surface
grep -q "rank  score" "$tmp/out" || fail "vhgrasp-plan table"
grep -q "S4_surface" "$tmp/out" || fail "vhgrasp-plan timings"
# The second look: asked always (more candidates than any plan keeps), the note says what it found.
expect_code 0 "$bin/vhgrasp-plan" "$scene" --hypotheses 2 --planners surface --retry_below_candidates 100000
grep -q "note: .*a second look with free space at the object's foot ([0-9]* points; S1 again" "$tmp/out" ||
  fail "vhgrasp-plan second look note: $(cat "$tmp/out")"
grep -q "retry" "$tmp/out" || fail "vhgrasp-plan second look timing: $(cat "$tmp/out")"
expect_code 1 "$bin/vhgrasp-plan" "$scene" --retry_below_candidates -1
grep -qF "retry_below_candidates = -1; must be in [0, 100000]" "$tmp/err" ||
  fail "retry_below_candidates message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-plan" "$scene" --retry_foot_points 6000
grep -qF "retry_foot_points = 6000; must be in [0, 5000]" "$tmp/err" ||
  fail "retry_foot_points message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-plan" "$scene" --method dnn --hand parallel_jaw
grep -q "has no shipped model" "$tmp/err" || fail "dnn refusal message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-plan" "$scene" --planners sideways
expect_code 1 "$bin/vhgrasp-segment" "$scene" --object_leaf_m 1e-13
grep -q "object_leaf_m = 1e-13; must be 0 (keeps every point) or at least 1e-6 m" "$tmp/err" ||
  fail "object_leaf_m message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-plan" "$scene" --max_closings 0
grep -q "max_closings = 0; must be >= 1" "$tmp/err" || fail "max_closings message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-plan" "$scene" --extra_closings -1
grep -q "extra_closings = -1; must be >= 0" "$tmp/err" || fail "extra_closings message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-eval" --objects "$tmp" --out "$tmp/eval_bad" --enough_grasps -2
grep -q "enough_grasps = -2; must be >= 0" "$tmp/err" || fail "enough_grasps message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-plan" "$scene" --top_fraction 2
grep -q "top_fraction = 2; must be in \[0, 1\]" "$tmp/err" || fail "top_fraction message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-plan" "$scene" --top_tilt_max_deg 70
grep -q "top_tilt_max_deg = 70; must be in \[0, 60\]" "$tmp/err" || fail "top_tilt_max_deg message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-plan" "$scene" --symmetry maybe
grep -q "symmetry" "$tmp/err" || fail "symmetry message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-plan" "$scene" --refine_fraction 2
grep -q "refine_fraction" "$tmp/err" || fail "refine_fraction message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-segment" "$scene" --merge_hanging maybe
grep -q "merge_hanging" "$tmp/err" || fail "merge_hanging message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-plan" "$scene" --merge_overhang maybe
grep -q "merge_overhang" "$tmp/err" || fail "merge_overhang message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-segment" "$scene" --overhang_max_gap_m 0
grep -q "overhang_max_gap_m = 0; must be in (0, 0.5\]" "$tmp/err" || fail "overhang_max_gap_m message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-plan" "$scene" --adaptive_top_fraction maybe
grep -q "adaptive_top_fraction" "$tmp/err" || fail "adaptive_top_fraction message: $(cat "$tmp/err")"
# Option values beyond their documented ranges are usage errors naming the option, before any work.
expect_code 1 "$bin/vhgrasp-plan" "$scene" --interval_m 1e-12
grep -q "interval_m = 1e-12; must be in \[0.001, 0.2\]" "$tmp/err" || fail "interval_m range: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-segment" "$scene" --outlier_neighbors 2000000000
grep -q "outlier_neighbors = 2000000000; must be in \[1, 1000\]" "$tmp/err" || fail "outlier_neighbors range: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-plan" "$scene" --min_quality inf
grep -q "min_quality = inf" "$tmp/err" || fail "min_quality inf: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-plan" "$scene" --seed 18446744073709551616
grep -q "must be an integer in \[0, 18446744073709551615\]" "$tmp/err" || fail "seed 2^64: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-plan" "$scene" --preshapes fist
grep -q "no preshape 'fist' (known: open, power, precision)" "$tmp/err" || fail "preshapes message: $(cat "$tmp/err")"
expect_code 4 "$bin/vhgrasp-plan" "$scene" --hypotheses 2 --max_attempts 20 --min_quality 1
grep -q "no feasible grasp: S4 kept 0" "$tmp/err" || fail "no-grasp message: $(cat "$tmp/err")"
expect_code 3 "$bin/vhgrasp-plan" "$tmp/synth.pcd" --crop_box_C -0.1 -0.1 0 0.1 0.1 0.5
expect_code 3 "$bin/vhgrasp-fuse" --scene "$tmp/synth.pcd" --crop_box_C -0.1 -0.1 0 0.1 0.1 0.5
grep -q "S1:" "$tmp/err" || fail "vhgrasp-plan no-object message"
expect_code 2 "$bin/vhgrasp-plan" "$tmp/missing.pcd"

# vhgrasp-score: the design network (constant weights, written without torch) on the plan's grasps.
python3 - "$tmp/net.vgnn" <<'PY' || fail "writing a test model"
import json, struct, sys
from array import array
def conv(n, i, c, k, s): return {"name": n, "type": "conv3d", "inputs": [i], "out_channels": c, "kernel": k, "stride": s}
def dense(n, i, f): return {"name": n, "type": "dense", "inputs": [i], "out_features": f}
def op(n, t, i, **kw): return dict({"name": n, "type": t, "inputs": i}, **kw)
layers = [conv("conv1", "voxels", 32, 5, 2), op("r1", "relu", ["conv1"]), conv("conv2", "r1", 32, 3, 1),
          op("r2", "relu", ["conv2"]), op("pool", "maxpool3d", ["r2"], kernel=2), op("flat", "flatten", ["pool"]),
          dense("fv", "flat", 128), op("r3", "relu", ["fv"]), dense("fp", "pose", 64), op("r4", "relu", ["fp"]),
          op("cat", "concat", ["r3", "r4"]), dense("fo", "cat", 1), op("prob", "sigmoid", ["fo"])]
sizes = [32*2*125, 32, 32*32*27, 32, 128*6912, 128, 64*12, 64, 1*192, 1]
h = json.dumps({"inputs": [{"name": "voxels", "shape": [2, 32, 32, 32]}, {"name": "pose", "shape": [12]}],
                "layers": layers, "output": "prob"}).encode()
with open(sys.argv[1], "wb") as f:
    f.write(b"VGNN" + struct.pack("<IQ", 1, len(h)) + h + array("f", [0.001] * sum(sizes)).tobytes())
PY
expect_code 0 "$bin/vhgrasp-score" "$tmp/net.vgnn" --grasps "$tmp/plan.json" --object "$tmp/object.pcd" --json
python3 - "$tmp/out" "$tmp/plan.json" <<'PY' || fail "vhgrasp-score --json keys or values"
import json, sys
j, plan = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
assert list(j) == ["model", "frame_axes", "object_centre", "grasps"], list(j)
assert j["frame_axes"] == "W" and len(j["grasps"]) == len(plan["grasps"])
assert all(0.0 < g["p_g"] < 1.0 for g in j["grasps"])
PY
head -c 100 "$tmp/net.vgnn" > "$tmp/cut.vgnn"
# Many grasps are scored in bounded batches of 64 (20 000 views at once were 5 GB): the same scores as few.
/usr/bin/python3 - "$tmp/plan.json" "$tmp/many.json" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
j["grasps"] = (j["grasps"] * (130 // len(j["grasps"]) + 1))[:130]
json.dump(j, open(sys.argv[2], "w"))
PY
expect_code 0 "$bin/vhgrasp-score" "$tmp/net.vgnn" --grasps "$tmp/many.json" --object "$tmp/object.pcd" --json
cp "$tmp/out" "$tmp/many_scores.json"
expect_code 0 "$bin/vhgrasp-score" "$tmp/net.vgnn" --grasps "$tmp/plan.json" --object "$tmp/object.pcd" --json
/usr/bin/python3 - "$tmp/many_scores.json" "$tmp/out" <<'PY' || fail "vhgrasp-score: batched scores differ"
import json, sys
many, few = (json.load(open(p))["grasps"] for p in sys.argv[1:])
assert len(many) == 130
for i, g in enumerate(many):
    assert g["p_g"] == few[i % len(few)]["p_g"], (i, g["p_g"], few[i % len(few)]["p_g"])
PY
expect_code 2 "$bin/vhgrasp-score" "$tmp/cut.vgnn" --grasps "$tmp/plan.json" --object "$tmp/object.pcd"
grep -q "layer '(header)'" "$tmp/err" || fail "truncated model message: $(cat "$tmp/err")"
expect_code 2 "$bin/vhgrasp-score" "$tmp/none.vgnn" --grasps "$tmp/plan.json" --object "$tmp/object.pcd"
expect_code 2 "$bin/vhgrasp-score" "$tmp" --grasps "$tmp/plan.json" --object "$tmp/object.pcd"
grep -q "is a folder" "$tmp/err" || fail "folder as a model message: $(cat "$tmp/err")"
# A negative thread count is a usage error (fuse and score took it).
expect_code 1 "$bin/vhgrasp-score" "$tmp/net.vgnn" --grasps "$tmp/plan.json" --object "$tmp/object.pcd" --threads -1
expect_code 1 "$bin/vhgrasp-fuse" "$tmp/object.pcd" --threads -1
# The same option, the same check and exit code in both tools (score blamed the cloud, exit 2).
for tool in vhgrasp-score vhgrasp-fuse; do
  args=("$tmp/object.pcd")
  [[ $tool == vhgrasp-score ]] && args=("$tmp/net.vgnn" --grasps "$tmp/plan.json" --object "$tmp/object.pcd")
  expect_code 1 "$bin/$tool" "${args[@]}" --reduced_points 0
  grep -q -- "--reduced_points" "$tmp/err" || fail "$tool --reduced_points 0 message: $(cat "$tmp/err")"
done

# S2 on a captured object: where to touch next.
expect_code 0 "$bin/vhgrasp-fuse" "$tmp/object.pcd" --touch_targets 2 --json
python3 - "$tmp/out" <<'PY' || fail "vhgrasp-fuse --touch_targets"
import json, math, sys
t = json.load(open(sys.argv[1]))["touch_targets"]
assert len(t) == 2 and t[0]["variance"] >= t[1]["variance"]
assert all(abs(math.hypot(*x["approach"]) - 1) < 1e-9 for x in t)
PY

# vhgrasp-objects: a seeded set with a manifest; the same seed makes the same files.
expect_code 0 "$bin/vhgrasp-objects" --count 3 --seed 2 --kinds cylinder,box --out "$tmp/objs"
tail -1 "$tmp/err" | grep -q "^vhgrasp-objects: objects 3 / 3" || fail "vhgrasp-objects progress: $(cat "$tmp/err")"
python3 - "$tmp/objs/manifest.json" <<'PY' || fail "vhgrasp-objects manifest"
import json, os, sys
m = json.load(open(sys.argv[1]))
assert m["format"] == "vhgrasp.objects/1" and m["seed"] == 2 and len(m["objects"]) == 3
for o in m["objects"]:
    assert list(o) == ["name", "kind", "index", "file", "dimensions_m", "extent_m", "volume_m3", "faces"], list(o)
    assert o["kind"] in ("cylinder", "box") and o["name"].startswith(o["kind"] + "_")
    assert os.path.exists(os.path.join(os.path.dirname(sys.argv[1]), o["file"]))
    assert 0.02 <= max(o["extent_m"]) <= 0.25 and o["volume_m3"] > 0
PY
expect_code 0 "$bin/vhgrasp-objects" --count 1 --seed 2 --kinds cylinder,box --out "$tmp/objs_again"
first=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['objects'][0]['file'])" "$tmp/objs/manifest.json")
cmp -s "$tmp/objs/$first" "$tmp/objs_again/$first" || fail "vhgrasp-objects: same seed, different mesh"
expect_code 1 "$bin/vhgrasp-objects" --count 2 --kinds teapot --out "$tmp/objs_bad"
grep -q "teapot" "$tmp/err" || fail "bad kind message"

# vhgrasp-sim: cloud, contacts and truth; bit-identical for a seed; planned on and scored against the truth.
obj="$tmp/objs/$first"
expect_code 0 "$bin/vhgrasp-sim" "$obj" --touches 2 --seed 3 --out "$tmp/sim.pcd" --contacts "$tmp/sim.csv" \
  --truth "$tmp/sim_truth.json" --json --error_samples 200
python3 - "$tmp/out" "$tmp/sim_truth.json" "$tmp/sim.csv" <<'PY' || fail "vhgrasp-sim --json, truth or contacts"
import json, sys
j = json.load(open(sys.argv[1]))
assert list(j) == ["object", "placement", "camera", "T_C_object", "T_CW", "segmented", "symmetry_planes", "touches",
                   "estimate_error", "timings_ms", "notes"], list(j)
assert j["camera"]["points"] > 10000 and j["segmented"]["reduced"] == 100
# The symmetry completion tried the best plane and the one at right angles: vertical, unit normals; the
# completion has points only when one was used.
planes = j["symmetry_planes"]
assert len(planes) == 2 and all(set(p) == {"normal_W", "offset_m", "violation_fraction", "used"} for p in planes)
assert all(abs(sum(x * x for x in p["normal_W"]) - 1) < 1e-9 and p["normal_W"][2] == 0 for p in planes), planes
assert abs(sum(a * b for a, b in zip(planes[0]["normal_W"], planes[1]["normal_W"]))) < 1e-9, planes
assert (j["segmented"]["completion"] > 0) == any(p["used"] for p in planes), (j["segmented"], planes)
made = [t for t in j["touches"] if t["touched"]]
assert 1 <= len(made) <= 2 and all(t["result"] == "touched" for t in made)
assert [e["touches"] for e in j["estimate_error"]] == list(range(len(made) + 1))
t = json.load(open(sys.argv[2]))
assert t["format"] == "vhgrasp.truth/1" and t["scale"] == 1.0 and t["T_C_object"] == j["T_C_object"]
# The table plane in C, n up: the camera (C's origin) stands above it.
n, d = t["table_C"][:3], t["table_C"][3]
assert abs(sum(x * x for x in n) - 1.0) < 1e-9 and 0.1 < d < 3.0, t["table_C"]
lines = open(sys.argv[3]).read().split()
assert lines[0] == "x,y,z" and len(lines) == 1 + len(made), lines
PY
head -c 400 "$tmp/sim.pcd" | grep -q "VIEWPOINT 0 0 0 1 0 0 0" || fail "vhgrasp-sim --out VIEWPOINT"
expect_code 0 "$bin/vhgrasp-sim" "$obj" --touches 2 --seed 3 --out "$tmp/sim2.pcd" --threads 1 --error_samples 0
cmp -s "$tmp/sim.pcd" "$tmp/sim2.pcd" || fail "vhgrasp-sim: same seed, different cloud"
expect_code 0 "$bin/vhgrasp-plan" "$tmp/sim.pcd" --contacts "$tmp/sim.csv" --out "$tmp/sim_plan.json" --top 3
expect_code 0 "$bin/vhgrasp-quality" "$obj" --grasps "$tmp/sim_plan.json" --truth "$tmp/sim_truth.json" \
  --perturbations 5 --json --top 3
python3 - "$tmp/out" <<'PY' || fail "vhgrasp-quality on a simulated scene's truth"
import json, sys
j = json.load(open(sys.argv[1]))
g = j["grasps"]
assert j["table"] is True and 1 <= len(g) <= 3 and all(0.0 <= x["p_g"] <= 1.0 for x in g)
PY
cp "$tmp/out" "$tmp/quality_with_mesh.json"
expect_code 0 "$bin/vhgrasp-quality" "$obj" --grasps "$tmp/sim_plan.json" --truth "$tmp/sim_truth.json" \
  --perturbations 5 --json --top 3 --table off
python3 -c 'import json, sys; assert json.load(open(sys.argv[1]))["table"] is False' "$tmp/out" ||
  fail "vhgrasp-quality --table off"
expect_code 1 "$bin/vhgrasp-quality" "$obj" --grasps "$tmp/sim_plan.json" --truth "$tmp/sim_truth.json" --table maybe
# Without OBJECT_MESH the truth's mesh is used (the same result); another mesh than the truth's is refused.
expect_code 0 "$bin/vhgrasp-quality" --grasps "$tmp/sim_plan.json" --truth "$tmp/sim_truth.json" \
  --perturbations 5 --json --top 3 --quiet
[[ -s "$tmp/err" ]] && fail "vhgrasp-quality --quiet printed: $(cat "$tmp/err")"
cmp -s "$tmp/out" "$tmp/quality_with_mesh.json" || fail "vhgrasp-quality: the truth's mesh gives another result"
expect_code 2 "$bin/vhgrasp-quality" "$tmp/cube.obj" --grasps "$tmp/sim_plan.json" --truth "$tmp/sim_truth.json"
grep -q "sim_truth.json: mesh: names" "$tmp/err" || fail "vhgrasp-quality truth mesh message: $(cat "$tmp/err")"
# tools/eval/estimate_breakdown.py: its own sampling of the true surface and of the estimate (numpy, scipy)
# must give vhgrasp-sim's unseen-side error (the library's exact point-to-mesh distances) within 1 mm, and
# its too-big and too-small parts must add up to it.
if /usr/bin/python3 -c "import numpy, scipy" 2>/dev/null; then
  expect_code 0 /usr/bin/python3 "$(dirname "$0")/../../tools/eval/estimate_breakdown.py" "$bin" "$obj" 3 \
    "$tmp/breakdown"
  /usr/bin/python3 - "$tmp/out" <<'PY' || fail "estimate_breakdown: $(head -c 300 "$tmp/out")"
import re, sys
line = open(sys.argv[1]).read().split("\n")[0]
m = re.search(r"unseen-side error ([0-9.]+) mm \(vhgrasp-sim: ([0-9.]+) mm\).*too big ([0-9.]+) mm, too small "
              r"([0-9.]+) mm", line)
assert m, line
mine, sim, big, small = map(float, m.groups())
assert sim > 0 and abs(mine - sim) <= 1.0 and abs(big + small - mine) <= 0.11, line
PY
else
  echo "cli_test: estimate_breakdown.py skipped: python3-numpy / python3-scipy not installed"
fi
expect_code 2 "$bin/vhgrasp-sim" "$tmp/missing.obj"
expect_code 1 "$bin/vhgrasp-sim" "$obj" --segmentation watershed
grep -q "segmentation 'watershed': expected 'euclidean' or 'lccp'" "$tmp/err" ||
  fail "vhgrasp-sim --segmentation message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-sim" "$obj" --distance_min_m 1e308 --distance_max_m 1e308
grep -q "distance_max_m <= 100 m" "$tmp/err" || fail "camera distance bound: $(cat "$tmp/err")"
# Malformed binary PLY meshes (truncated, vertex or face counts that disagree with the data, a face list length of
# 255, a face index past the vertices) are an input error naming the file, never a crash in assimp.
python3 - "$data/objects/box_003.ply" "$tmp" <<'PY' || fail "making malformed PLY files"
import re, struct, sys
d = open(sys.argv[1], "rb").read()
end = d.index(b"end_header\n") + len(b"end_header\n")
head, body = d[:end].decode(), d[end:]
nv = int(re.search(r"element vertex (\d+)", head).group(1))
nf = int(re.search(r"element face (\d+)", head).group(1))
assert "property float z" in head and "property list uchar int vertex_indices" in head
first_face = nv * 12
out = lambda name, h, b: open(f"{sys.argv[2]}/{name}.ply", "wb").write(h.encode() + bytes(b))
out("bad_truncated", head, body[: len(body) // 2])
out("bad_vertices", head.replace(f"element vertex {nv}", f"element vertex {nv // 2}"), body)
out("bad_faces", head.replace(f"element face {nf}", f"element face {nf + 100}"), body)
b = bytearray(body); b[first_face] = 255
out("bad_list", head, b)
b = bytearray(body); b[first_face + 1 : first_face + 5] = struct.pack("<i", 999999)
out("bad_index", head, b)
PY
for bad in bad_truncated bad_vertices bad_faces bad_list bad_index; do
  expect_code 2 "$bin/vhgrasp-sim" "$tmp/$bad.ply"
  grep -q "$bad.ply" "$tmp/err" || fail "vhgrasp-sim $bad message: $(cat "$tmp/err")"
  expect_code 2 "$bin/vhgrasp-quality" "$tmp/$bad.ply" --grasps "$tmp/grasps.json" --hand parallel_jaw
done
printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n120 0 0\n0 90 0\n3 0 1 2\n' > "$tmp/mm.ply"
expect_code 2 "$bin/vhgrasp-sim" "$tmp/mm.ply"
grep -q "millimetres" "$tmp/err" || fail "vhgrasp-sim unit message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-sim" "$obj" --touches 30
# A scale that makes the object kilometres wide is refused before the scene is made (it failed late, "empty").
expect_code 1 "$bin/vhgrasp-sim" "$obj" --scale_min 1 --scale_max 1e6 --seed 2
grep -q "m across at scale" "$tmp/err" || fail "vhgrasp-sim --scale_max 1e6 message: $(cat "$tmp/err")"
# A mesh that cannot rest on a table (one triangle: a flat hull) is an input error naming the file, exit 2.
printf 'ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n0.1 0 0\n0 0.09 0\n3 0 1 2\n' > "$tmp/triangle.ply"
expect_code 2 "$bin/vhgrasp-sim" "$tmp/triangle.ply"
grep -q "triangle.ply: .*flat" "$tmp/err" || fail "vhgrasp-sim flat mesh message: $(cat "$tmp/err")"
# vhgrasp-quality: a mesh without volume names the file (exit 2); the truth's mesh is used or checked.
echo '{"format": "vhgrasp.grasps/1", "frame": "object", "grasps": [{"pose": [[1,0,0,0],[0,1,0,0],[0,0,1,0.02],[0,0,0,1]]}]}' >"$tmp/g_obj.json"
expect_code 2 "$bin/vhgrasp-quality" "$tmp/triangle.ply" --grasps "$tmp/g_obj.json"
grep -q "triangle.ply: the mesh encloses no volume" "$tmp/err" || fail "vhgrasp-quality no-volume message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-sim" "$obj" --noise kinect

# vhgrasp-quality: each grasp's preshape is used and checked; the perturbation count is bounded (exit 1).
echo '{"format": "vhgrasp.grasps/1", "frame": "object", "grasps": [{"pose": [[1,0,0,0],[0,1,0,0],[0,0,1,0.5],[0,0,0,1]], "preshape": "fist"}]}' >"$tmp/fist.json"
expect_code 2 "$bin/vhgrasp-quality" "$tmp/cube.obj" --grasps "$tmp/fist.json" --perturbations 3
grep -q "grasps\[0\].preshape" "$tmp/err" || fail "vhgrasp-quality preshape message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-quality" "$tmp/cube.obj" --grasps "$tmp/fist.json" --perturbations 1000000000
grep -q "perturbations = 1000000000" "$tmp/err" || fail "vhgrasp-quality perturbations message: $(cat "$tmp/err")"

# vhgrasp-eval: a one-trial evaluation, resumed; its files; bad options and inputs.
mkdir -p "$tmp/eval_objs" && cp "$obj" "$tmp/eval_objs/"
expect_code 0 "$bin/vhgrasp-eval" --objects "$tmp/eval_objs" --trials 1 --touches 0 --hypotheses 4 \
  --perturbations 5 --hand parallel_jaw --out "$tmp/eval"
grep -q "| \*\*all\*\* |" "$tmp/out" || fail "vhgrasp-eval prints the summary: $(head -c 300 "$tmp/out")"
python3 - "$tmp/eval" "$data" <<'PY' || fail "vhgrasp-eval files"
import csv, json, os, subprocess, sys
d = sys.argv[1]
rows = list(csv.DictReader(open(os.path.join(d, "trials.csv"))))
assert list(rows[0]) == ["object", "trial", "touches", "method", "success", "p_g", "score", "hypotheses", "after_s5",
                         "failure_stage", "failure_reason", "good_fraction", "after_s5_skeleton",
                         "after_s5_surface", "after_s5_top", "second_look"], list(rows[0])
assert [r["method"] for r in rows] == ["baseline", "oracle"], rows
assert float(rows[1]["p_g"]) >= float(rows[0]["p_g"])
run = json.load(open(os.path.join(d, "run.json")))
assert run["format"] == "vhgrasp.eval_run/1" and run["trials_run"] == 1 and run["hand"] == "parallel_jaw"
# The code version is the commit the tools were built from (taken at build time, not at configure time).
try:
    head = subprocess.run(["git", "-C", os.path.dirname(os.path.abspath(sys.argv[2])), "describe", "--always",
                           "--abbrev=12"], capture_output=True, text=True, check=True).stdout.strip()
except (OSError, subprocess.CalledProcessError):
    head = ""  # not a git checkout: the project version alone
assert run["code_version"].startswith("0.") and head in run["code_version"], (run["code_version"], head)
assert os.path.getsize(os.path.join(d, "timings.csv")) > 0 and os.path.exists(os.path.join(d, "summary.md"))
PY
if /usr/bin/python3 -c "import matplotlib" 2>/dev/null; then
  [[ -s "$tmp/eval/fig5.png" && -s "$tmp/eval/table1.png" ]] || fail "vhgrasp-eval figures missing"
fi
cp "$tmp/eval/trials.csv" "$tmp/eval_first.csv"
expect_code 0 "$bin/vhgrasp-eval" --objects "$tmp/eval_objs" --trials 1 --touches 0 --hypotheses 4 \
  --perturbations 5 --hand parallel_jaw --out "$tmp/eval" --no_plots
grep -q "0 trials run, 1 resumed" "$tmp/err" || fail "vhgrasp-eval resume: $(cat "$tmp/err")"
cmp -s "$tmp/eval/trials.csv" "$tmp/eval_first.csv" || fail "vhgrasp-eval: the resumed run changed trials.csv"
# An output folder whose name holds quotes and a command: the plotter gets it as one argument, no shell runs it.
odd="$tmp/q'; touch PWNED; '"
cp -r "$tmp/eval" "$odd"
(cd "$tmp" && "$bin/vhgrasp-eval" --objects "$tmp/eval_objs" --trials 1 --touches 0 --hypotheses 4 \
  --perturbations 5 --hand parallel_jaw --out "$odd" >"$tmp/out" 2>"$tmp/err") || fail "vhgrasp-eval --out with quotes: $(cat "$tmp/err")"
[[ -e "$tmp/PWNED" ]] && fail "vhgrasp-eval ran a command from its --out path"
if /usr/bin/python3 -c "import matplotlib" 2>/dev/null; then
  [[ -s "$odd/fig5.png" ]] || fail "vhgrasp-eval: no figures in a folder whose name has quotes: $(cat "$tmp/err")"
fi
# A thread the system refuses (a memory limit, 1024 threads) is an error with a message, not an abort. The
# sanitizers' shadow memory does not start under ulimit -v: Release binaries only.
if ! ldd "$bin/vhgrasp-plan" | grep -q libasan; then
  (ulimit -v 3000000; "$bin/vhgrasp-plan" "$scene" --threads 1024 --hypotheses 2 >"$tmp/out" 2>"$tmp/err")
  code=$?
  [[ $code == 2 ]] || fail "1024 threads under ulimit -v: exit $code (want 2): $(head -c 300 "$tmp/err")"
  grep -q "the system refuses more threads" "$tmp/err" || fail "refused thread message: $(head -c 300 "$tmp/err")"
fi
# An output that is an input, or a special file, is refused; nothing is replaced.
cp "$scene" "$tmp/in.pcd"
ln -sf "$tmp/in.pcd" "$tmp/link.pcd"
sum_before=$(md5sum <"$tmp/in.pcd")
expect_code 1 "$bin/vhgrasp-segment" "$tmp/in.pcd" --out "$tmp/in.pcd"
grep -q "is the input" "$tmp/err" || fail "output = input message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-segment" "$tmp/in.pcd" --out "$tmp/link.pcd"
expect_code 1 "$bin/vhgrasp-sim" "$obj" --truth "$obj"
[[ "$(md5sum <"$tmp/in.pcd")" == "$sum_before" ]] || fail "an input was overwritten"
mkfifo "$tmp/fifo.pcd"
expect_code 2 "$bin/vhgrasp-segment" "$tmp/in.pcd" --out "$tmp/fifo.pcd"
grep -q "not a regular file" "$tmp/err" || fail "FIFO output message: $(cat "$tmp/err")"
[[ -p "$tmp/fifo.pcd" ]] || fail "the FIFO was replaced"
ln -sf /dev/null "$tmp/null.pcd"
expect_code 2 "$bin/vhgrasp-segment" "$tmp/in.pcd" --out "$tmp/null.pcd"
[[ -c /dev/null && -L "$tmp/null.pcd" ]] || fail "/dev/null or the link to it was replaced"
# Devices and folders as inputs are refused at once, naming what they are; a pipe is read (--contacts <(...)).
expect_code 2 "$bin/vhgrasp-plan" "$scene" --hand /dev/zero
grep -q "/dev/zero: is a device" "$tmp/err" || fail "--hand /dev/zero: $(cat "$tmp/err")"
expect_code 2 "$bin/vhgrasp-plan" "$scene" --hand "$tmp"
grep -q "is a folder" "$tmp/err" || fail "--hand FOLDER: $(cat "$tmp/err")"
expect_code 2 "$bin/vhgrasp-quality" "$tmp/cube.obj" --grasps /dev/zero
grep -q "is a device" "$tmp/err" || fail "--grasps /dev/zero: $(cat "$tmp/err")"
expect_code 2 "$bin/vhgrasp-score" /dev/zero --grasps "$tmp/plan.json" --object "$tmp/object.pcd"
grep -q "is a device" "$tmp/err" || fail "vgnn /dev/zero: $(cat "$tmp/err")"
expect_code 0 "$bin/vhgrasp-fuse" "$tmp/object.pcd" --contacts <(printf 'x,y,z\n0.05,0.05,0.95\n')
# No C++ source of the project starts a shell.
src_root="$(dirname "$0")/../.."
if grep -rnE '\b(std::)?(system|popen)[[:space:]]*\(' "$src_root/src" "$src_root/tools" --include='*.cpp' --include='*.hpp' >"$tmp/shell_calls"; then
  fail "system()/popen() in the sources: $(cat "$tmp/shell_calls")"
fi
# tools/eval/compare_runs.py: a run against itself changes nothing; 8 trials all gained give the exact sign
# test's p = 2 / 2^8; runs of other scenes are refused.
compare="$(dirname "$0")/../../tools/eval/compare_runs.py"
# tools/eval/fingerprint.py: usage and unknown options are exit 1 with the usage text.
expect_code 1 python3 "$(dirname "$0")/../../tools/eval/fingerprint.py"
grep -q "usage: tools/eval/fingerprint.py" "$tmp/err" || fail "fingerprint usage: $(cat "$tmp/err")"
expect_code 1 python3 "$(dirname "$0")/../../tools/eval/fingerprint.py" "$bin" "$tmp" --colour red
grep -q "unknown or incomplete options" "$tmp/err" || fail "fingerprint options: $(cat "$tmp/err")"
expect_code 0 python3 "$compare" "$tmp/eval" "$tmp/eval"
grep -q "0 trials changed (0 gained, 0 lost); McNemar exact p = 1.000" "$tmp/out" || fail "compare_runs self: $(cat "$tmp/out")"
mkdir -p "$tmp/cmp_a" "$tmp/cmp_b" "$tmp/cmp_c"
python3 - "$tmp" <<'PY' || fail "compare_runs fixtures"
import sys
head = "object,trial,touches,method,success\n"
for d, s in (("cmp_a", 0), ("cmp_b", 1)):
    open(f"{sys.argv[1]}/{d}/trials.csv", "w").write(head + "".join(f"box,{t},0,baseline,{s}\n" for t in range(8)))
open(f"{sys.argv[1]}/cmp_c/trials.csv", "w").write(head + "ball,0,0,baseline,1\n")
PY
expect_code 0 python3 "$compare" "$tmp/cmp_a" "$tmp/cmp_b"
grep -q "0 → 8 of 8; 8 trials changed (8 gained, 0 lost); McNemar exact p = 0.008" "$tmp/out" ||
  fail "compare_runs p-value: $(cat "$tmp/out")"
expect_code 1 python3 "$compare" "$tmp/cmp_a" "$tmp/cmp_c"
grep -q "not the same scenes" "$tmp/err" || fail "compare_runs other scenes: $(cat "$tmp/err")"
# A run with true_mesh rows added compares on the methods both have; asked for true_mesh, the run without
# it is named.
mkdir -p "$tmp/cmp_d"
{ cat "$tmp/cmp_b/trials.csv"; for t in 0 1 2 3 4 5 6 7; do echo "box,$t,0,true_mesh,1"; done; } > "$tmp/cmp_d/trials.csv"
expect_code 0 python3 "$compare" "$tmp/cmp_a" "$tmp/cmp_d"
grep -q "0 → 8 of 8; 8 trials changed" "$tmp/out" || fail "compare_runs shared methods: $(cat "$tmp/out")"
grep -q "true_mesh" "$tmp/out" && fail "compare_runs compared a method one run lacks: $(cat "$tmp/out")"
expect_code 1 python3 "$compare" "$tmp/cmp_a" "$tmp/cmp_d" --method true_mesh
grep -q "has no trials of method 'true_mesh'" "$tmp/err" || fail "compare_runs missing method: $(cat "$tmp/err")"
expect_code 2 "$bin/vhgrasp-eval" --objects "$tmp/eval_objs" --trials 1 --touches 0 --seed 9 --out "$tmp/eval"
grep -q "other options" "$tmp/err" || fail "vhgrasp-eval other-options message: $(cat "$tmp/err")"
# The message names each option that differs, the folder's value first.
grep -qF '"seed" 1 there, 9 here' "$tmp/err" || fail "vhgrasp-eval: the differing options: $(cat "$tmp/err")"
grep -qF '"hand" "parallel_jaw" there, "armar6" here' "$tmp/err" || fail "vhgrasp-eval: the hand: $(cat "$tmp/err")"
expect_code 2 "$bin/vhgrasp-eval" --objects "$tmp/eval_objs" --trials 1 --touches 0 --free_space_rows 300 --out "$tmp/eval"
grep -qF '"free_space_rows" 400 there, 300 here' "$tmp/err" || fail "vhgrasp-eval: the free space rows: $(cat "$tmp/err")"
expect_code 2 "$bin/vhgrasp-eval" --objects "$tmp/eval_objs" --trials 1 --touches 0 --retry_below_candidates 0 --out "$tmp/eval"
grep -qF '"retry_below_candidates" 1 there, 0 here' "$tmp/err" || fail "vhgrasp-eval: the second look: $(cat "$tmp/err")"
# Every option that changes a row, and the hand by its content: a same-named hand file with another mu.
expect_code 2 "$bin/vhgrasp-eval" --objects "$tmp/eval_objs" --trials 1 --touches 0 --hypotheses 4 \
  --perturbations 5 --hand parallel_jaw --out "$tmp/eval" --refine_fraction 0.2
grep -qF '"refine_fraction" 0.5 there, 0.2 here' "$tmp/err" || fail "vhgrasp-eval: refine_fraction: $(cat "$tmp/err")"
mkdir -p "$tmp/otherhand"
sed 's/"mu": 0.5/"mu": 0.05/' "$data/hands/parallel_jaw.json" >"$tmp/otherhand/parallel_jaw.json"
cmp -s "$data/hands/parallel_jaw.json" "$tmp/otherhand/parallel_jaw.json" && fail "the test's hand edit changed nothing"
expect_code 2 "$bin/vhgrasp-eval" --objects "$tmp/eval_objs" --trials 1 --touches 0 --hypotheses 4 \
  --perturbations 5 --hand "$tmp/otherhand/parallel_jaw.json" --out "$tmp/eval"
grep -qF '"hand_sha256"' "$tmp/err" || fail "vhgrasp-eval: a same-named hand of other content resumed: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-eval" --objects "$tmp/eval_objs" --free_space_rows 2000 --out "$tmp/e2"
grep -qF "free_space_rows = 2000; must be in [0, 1000]" "$tmp/err" || fail "vhgrasp-eval rows: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-eval" --objects "$tmp/eval_objs" --free_space_foot_points -3 --out "$tmp/e2"
grep -qF "free_space_foot_points = -3" "$tmp/err" || fail "vhgrasp-eval foot points: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-eval" --objects "$tmp/eval_objs" --touches 1,x --out "$tmp/e2"
expect_code 1 "$bin/vhgrasp-eval" --objects "$tmp/eval_objs" --methods baseline,psychic --out "$tmp/e2"
grep -q "expected baseline, dnn, oracle or true_mesh" "$tmp/err" || fail "vhgrasp-eval methods: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-eval" --objects "$tmp/eval_objs" --methods dnn --hand parallel_jaw --out "$tmp/e2"
grep -q "no trained network" "$tmp/err" || fail "vhgrasp-eval dnn refusal: $(cat "$tmp/err")"
expect_code 2 "$bin/vhgrasp-eval" --objects "$tmp/no_such_folder" --out "$tmp/e2"
expect_code 1 "$bin/vhgrasp-eval" --objects "$tmp/eval_objs" --split "$data/splits/objects.json" --out "$tmp/e2"
grep -q "no validation object" "$tmp/err" || fail "vhgrasp-eval split message: $(cat "$tmp/err")"

finish cli_test
