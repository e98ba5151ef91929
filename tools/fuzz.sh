#!/usr/bin/env bash
# Builds the libFuzzer target of the .vgnn loader with clang (address + undefined-behaviour sanitizers) and runs
# it for SECONDS (default 30) from a seed corpus of small valid models. Exits non-zero when it finds anything.
# Usage: tools/fuzz.sh [SECONDS]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
seconds=${1:-30}
out="$root/build-fuzz"
mkdir -p "$out/obj" "$out/corpus"
flags=(-std=c++20 -O1 -g -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
       -I"$root/include" -I"$root/src" -pthread)
compile() {  # source [extra flags...]
  local src=$1; shift
  local obj="$out/obj/$(basename "${src%.cpp}").o"
  if [[ ! -f "$obj" || "$src" -nt "$obj" ]]; then clang++ "${flags[@]}" "$@" -c "$src" -o "$obj"; fi
  echo "$obj"
}
objects=(
  "$(compile "$root/src/core/error.cpp")"
  "$(compile "$root/src/io/atomic_write.cpp")"
  "$(compile "$root/src/nn/tensor.cpp")"
  "$(compile "$root/src/nn/layers.cpp")"
  "$(compile "$root/src/nn/network.cpp")"
  "$(compile "$root/src/nn/kernels_portable.cpp" -ffp-contract=fast)"
  "$(compile "$root/src/nn/kernels_avx2.cpp" -mavx2 -mfma -ffp-contract=fast)"
  "$(compile "$root/src/nn/kernels_avx512.cpp" -mavx512f -mavx2 -mfma -ffp-contract=fast)"
  "$(compile "$root/tests/fuzz/vgnn_fuzz.cpp")"
)
clang++ -fsanitize=fuzzer,address,undefined -pthread "${objects[@]}" -o "$out/vgnn_fuzz"
# Seeds: two tiny valid models (a conv net and a two-input dense net), written without torch.
/usr/bin/python3 - "$out/corpus" <<'PY'
import json, struct, sys, os
def model(path, header, floats):
    text = json.dumps(header).encode()
    with open(path, "wb") as f:
        f.write(b"VGNN" + struct.pack("<IQ", 1, len(text)) + text + struct.pack("<%df" % len(floats), *floats))
conv = {"inputs": [{"name": "x", "shape": [1, 4, 4, 4], "mean": [0.5], "std": [2.0]}],
        "layers": [{"name": "c", "type": "conv3d", "inputs": ["x"], "out_channels": 2, "kernel": 2, "stride": 1,
                    "padding": [1, 0, 0]},
                   {"name": "p", "type": "maxpool3d", "inputs": ["c"], "kernel": 2},
                   {"name": "r", "type": "leaky_relu", "inputs": ["p"], "negative_slope": 0.1},
                   {"name": "f", "type": "flatten", "inputs": ["r"]},
                   {"name": "d", "type": "dense", "inputs": ["f"], "out_features": 1},
                   {"name": "s", "type": "sigmoid", "inputs": ["d"]}], "output": "s"}
model(os.path.join(sys.argv[1], "conv.vgnn"), conv, [0.1] * (2 * 8 + 2) + [0.2] * (2 * 2 * 2 * 2 * 2 * 1) + [0.0])
two = {"inputs": [{"name": "a", "shape": [3]}, {"name": "b", "shape": [2]}],
       "layers": [{"name": "j", "type": "concat", "inputs": ["a", "b"]},
                  {"name": "d", "type": "dense", "inputs": ["j"], "out_features": 2, "bias": False},
                  {"name": "o", "type": "dropout", "inputs": ["d"], "p": 0.5}], "output": "o"}
model(os.path.join(sys.argv[1], "dense.vgnn"), two, [0.5] * 10)
PY
echo "fuzz: running $out/vgnn_fuzz for ${seconds}s" >&2
"$out/vgnn_fuzz" -max_total_time="$seconds" -max_len=4096 -rss_limit_mb=2048 -timeout=10 \
  -print_final_stats=1 "$out/corpus" 2>"$out/fuzz.log" || { tail -40 "$out/fuzz.log" >&2; exit 1; }
grep -E "stat::number_of_executed_units|stat::new_units_added" "$out/fuzz.log" >&2 || true
echo "fuzz: nothing found" >&2
