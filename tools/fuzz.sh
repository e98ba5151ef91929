#!/usr/bin/env bash
# Builds the libFuzzer targets of the file readers with clang (address + undefined-behaviour sanitizers) and runs
# each for SECONDS (default 30), two at a time, from seed corpora of small valid files. Exits non-zero when any
# finds something (its log's tail is printed; the crashing input is left in build-fuzz/).
#   vgnn_fuzz   the .vgnn model loader (and a forward pass of what loads, when small)
#   text_fuzz   contacts CSV, hand JSON, grasps JSON, truth JSON (the first byte picks the reader)
#   cloud_fuzz  PCD and PLY clouds (the first byte picks the extension)
# Usage: tools/fuzz.sh [SECONDS] [TARGET...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-30}
shift || true
targets=("$@")
[[ ${#targets[@]} -gt 0 ]] || targets=(vgnn_fuzz text_fuzz cloud_fuzz)
out="$root/build-fuzz"
mkdir -p "$out/obj"
# The two Eigen definitions are the sanitized build's (top-level CMakeLists.txt): PCL's libraries are not
# instrumented and allocate with plain malloc and Eigen's class operator new.
flags=(-std=c++20 -O1 -g -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
       -DEIGEN_MALLOC_ALREADY_ALIGNED=1 -DEIGEN_HAS_CXX17_OVERALIGN=0
       -I"$root/include" -I"$root/src" -I/usr/include/eigen3 -isystem /usr/include/pcl-1.13 -pthread)
# The newest header: an object older than it is rebuilt (a changed class layout in a stale object overflowed the
# stack in text_fuzz).
newest_header=$(find "$root/include" "$root/src" "$root/tests/fuzz" -name '*.hpp' -printf '%T@ %p\n' | sort -n | tail -1 |
                cut -d' ' -f2-)
compile() {  # source [extra flags...]
  local src=$1; shift
  local obj="$out/obj/$(basename "${src%.cpp}").o"
  if [[ ! -f "$obj" || "$src" -nt "$obj" || "$0" -nt "$obj" || "$newest_header" -nt "$obj" ]]; then
    clang++ "${flags[@]}" "$@" -c "$src" -o "$obj"
  fi
  echo "$obj"
}
link() {  # name objects... [-l...]
  local name=$1; shift
  clang++ -fsanitize=fuzzer,address,undefined -pthread "$@" -o "$out/$name"
}
core=("$(compile "$root/src/core/error.cpp")" "$(compile "$root/src/io/atomic_write.cpp")"
      "$(compile "$root/src/io/json_read.cpp")")

for t in "${targets[@]}"; do
  mkdir -p "$out/corpus_$t"
  case $t in
    vgnn_fuzz)
      link vgnn_fuzz "${core[@]}" "$(compile "$root/src/core/thread_pool.cpp")" \
        "$(compile "$root/src/nn/tensor.cpp")" "$(compile "$root/src/nn/layers.cpp")" \
        "$(compile "$root/src/nn/network.cpp")" "$(compile "$root/src/nn/vgnn_format.cpp")" \
        "$(compile "$root/src/nn/kernels_portable.cpp" -ffp-contract=fast)" \
        "$(compile "$root/src/nn/kernels_avx2.cpp" -mavx2 -mfma -ffp-contract=fast)" \
        "$(compile "$root/src/nn/kernels_avx512.cpp" -mavx512f -mavx2 -mfma -ffp-contract=fast)" \
        "$(compile "$root/tests/fuzz/vgnn_fuzz.cpp")"
      ;;
    text_fuzz)
      link text_fuzz "${core[@]}" "$(compile "$root/src/core/friction.cpp")" \
        "$(compile "$root/src/core/triangle_mesh.cpp")" "$(compile "$root/src/hand/hand_model.cpp")" \
        "$(compile "$root/src/io/contacts_io.cpp")" "$(compile "$root/src/io/grasps_io.cpp")" \
        "$(compile "$root/tests/fuzz/text_fuzz.cpp")"
      ;;
    cloud_fuzz)
      link cloud_fuzz "${core[@]}" "$(compile "$root/src/core/point_cloud.cpp")" \
        "$(compile "$root/src/io/cloud_io.cpp")" "$(compile "$root/tests/fuzz/cloud_fuzz.cpp")" \
        -lpcl_io -lpcl_common
      ;;
    *) echo "fuzz: unknown target '$t' (vgnn_fuzz, text_fuzz, cloud_fuzz)" >&2; exit 1 ;;
  esac
done

# Seeds: small valid files of every format, written here (no data files needed).
/usr/bin/python3 - "$out" "$root" <<'PY'
import json, struct, sys, os, glob
out, root = sys.argv[1], sys.argv[2]
def put(target, name, data):
    d = os.path.join(out, "corpus_" + target)
    if os.path.isdir(d):
        open(os.path.join(d, name), "wb").write(data if isinstance(data, bytes) else data.encode())
def model(name, header, floats):
    text = json.dumps(header).encode()
    put("vgnn_fuzz", name, b"VGNN" + struct.pack("<IQ", 1, len(text)) + text + struct.pack("<%df" % len(floats), *floats))
conv = {"inputs": [{"name": "x", "shape": [1, 4, 4, 4], "mean": [0.5], "std": [2.0]}],
        "layers": [{"name": "c", "type": "conv3d", "inputs": ["x"], "out_channels": 2, "kernel": 2, "stride": 1,
                    "padding": [1, 0, 0]},
                   {"name": "p", "type": "maxpool3d", "inputs": ["c"], "kernel": 2},
                   {"name": "r", "type": "leaky_relu", "inputs": ["p"], "negative_slope": 0.1},
                   {"name": "f", "type": "flatten", "inputs": ["r"]},
                   {"name": "d", "type": "dense", "inputs": ["f"], "out_features": 1},
                   {"name": "s", "type": "sigmoid", "inputs": ["d"]}], "output": "s"}
model("conv.vgnn", conv, [0.1] * (2 * 8 + 2) + [0.2] * (2 * 2 * 2 * 2 * 2 * 1) + [0.0])
two = {"inputs": [{"name": "a", "shape": [3]}, {"name": "b", "shape": [2]}],
       "layers": [{"name": "j", "type": "concat", "inputs": ["a", "b"]},
                  {"name": "d", "type": "dense", "inputs": ["j"], "out_features": 2, "bias": False},
                  {"name": "o", "type": "dropout", "inputs": ["d"], "p": 0.5}], "output": "o"}
model("dense.vgnn", two, [0.5] * 10)
# The header fields of a model made for a hand (S6 reads them).
model("hand.vgnn", dict(two, hand="armar6", hand_sha256="0" * 64), [0.5] * 10)
# Hostile nesting: every JSON reader bounds it (a too-deep header is a ModelError, not a stack overflow).
deep = "[" * 200 + "]" * 200
put("vgnn_fuzz", "deep.vgnn", b"VGNN" + struct.pack("<IQ", 1, len(deep)) + deep.encode())
# text_fuzz: first byte 0 contacts, 1 hand, 2 grasps, 3 truth.
put("text_fuzz", "contacts.csv", b"\0" + b"x,y,z\n0.05,0.05,0.95\n# a comment\n0.1,0,0.9\n")
put("text_fuzz", "contacts_n.csv", b"\0" + b"x,y,z,nx,ny,nz\n0.05,0.05,0.95,0,0,-1\n")
for path in sorted(glob.glob(os.path.join(root, "data", "hands", "*.json"))):
    put("text_fuzz", os.path.basename(path), b"\1" + open(path, "rb").read())
pose = [[1, 0, 0, 0.1], [0, 1, 0, 0.2], [0, 0, 1, 0.3], [0, 0, 0, 1]]
put("text_fuzz", "grasps.json", b"\2" + json.dumps({"format": "vhgrasp.grasps/1", "frame": "W", "T_CW": pose,
    "grasps": [{"pose": pose, "preshape": "power"}, {"pose": pose}]}).encode())
put("text_fuzz", "truth.json", b"\3" + json.dumps({"format": "vhgrasp.truth/1", "mesh": "o.ply", "scale": 0.5,
    "T_C_object": pose}).encode())
put("text_fuzz", "deep_hand.json", b"\1" + ('{"format": "vhgrasp.hand/1", "name": ' + "[" * 200 + "]" * 200 + "}").encode())
put("text_fuzz", "deep_grasps.json", b"\2" + ('{"format": "vhgrasp.grasps/1", "grasps": ' + "[" * 200 + "]" * 200 + "}").encode())
# cloud_fuzz: first byte 0 PCD, 1 PLY.
head = "VERSION 0.7\nFIELDS x y z normal_x normal_y normal_z label\nSIZE 4 4 4 4 4 4 4\nTYPE F F F F F F U\n" \
       "COUNT 1 1 1 1 1 1 1\nWIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\n"
rows = [(0.1, 0.0, 0.9, 0, 0, -1, 1), (0.0, 0.1, 0.9, 0, 0, -1, 2), (0.1, 0.1, 1.0, 0, 0, -1, 1)]
put("cloud_fuzz", "ascii.pcd", b"\0" + (head + "DATA ascii\n" + "".join(" ".join(map(str, r)) + "\n" for r in rows)).encode())
put("cloud_fuzz", "binary.pcd", b"\0" + (head + "DATA binary\n").encode() +
    b"".join(struct.pack("<6fI", *r) for r in rows))
ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
put("cloud_fuzz", "ascii.ply", b"\1" + (ply + "0 0 1\n0.1 0 1\n0 0.1 1\n").encode())
bply = "ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n"
put("cloud_fuzz", "binary.ply", b"\1" + bply.encode() + struct.pack("<6f", 0, 0, 1, 0.1, 0, 1))
PY

run() {  # target
  local t=$1
  echo "fuzz: running $out/$t for ${seconds}s" >&2
  if ! (cd "$out" && TMPDIR="$out" "./$t" -max_total_time="$seconds" -max_len=4096 -rss_limit_mb=2048 -timeout=10 \
        -print_final_stats=1 "corpus_$t" >"$t.log" 2>&1); then
    echo "fuzz: $t found something:" >&2
    tail -40 "$out/$t.log" >&2
    return 1
  fi
  grep -E "stat::number_of_executed_units|stat::new_units_added" "$out/$t.log" | sed "s/^/fuzz: $t: /" >&2 || true
}
# Two at a time (CI has two cores).
status=0
pids=()
for t in "${targets[@]}"; do
  run "$t" &
  pids+=($!)
  if [[ ${#pids[@]} -ge 2 ]]; then
    wait "${pids[0]}" || status=1
    pids=("${pids[@]:1}")
  fi
done
for p in "${pids[@]}"; do wait "$p" || status=1; done
[[ $status == 0 ]] && echo "fuzz: nothing found" >&2
exit $status
