#!/usr/bin/env bash
# vhgrasp-datagen end to end: a small data set, killed with SIGKILL mid-run and resumed, must equal an
# uninterrupted run file for file (timings.json aside); numpy reads every array memory-mapped; a folder made
# otherwise is refused; a damaged shard is found by the index and remade; bad options are usage errors.
# Usage: datagen_test.sh BIN_DIR DATA_DIR
set -u
bin=$1
data=$2
source "$(dirname "$0")/test_lib.sh"
mkdir -p "$tmp/objs"
cp "$data/objects/box_003.ply" "$data/objects/bottle_000.ply" "$tmp/objs/"
base=(--objects "$tmp/objs" --hypotheses 4 --perturbations 4 --touches_max 1 --threads 2 --quiet)
opts=("${base[@]}" --part train --hand parallel_jaw --scenes_per_shard 2)
same() {  # two data set folders hold the same files, bit for bit, timings.json aside
  (cd "$1" && find . -type f ! -name timings.json | sort) >"$tmp/files1"
  (cd "$2" && find . -type f ! -name timings.json | sort) >"$tmp/files2"
  cmp -s "$tmp/files1" "$tmp/files2" || return 1
  while read -r f; do cmp -s "$1/$f" "$2/$f" || { echo "differs: $f"; return 1; }; done <"$tmp/files1"
}

expect_code 0 "$bin/vhgrasp-datagen" "${opts[@]}" --shards 0:3 --out "$tmp/a"
grep -q "3 complete shards, 6 scenes" "$tmp/out" || fail "datagen summary: $(cat "$tmp/out")"

# SIGKILL once the first shard is in place, then the same command again.
"$bin/vhgrasp-datagen" "${opts[@]}" --shards 0:3 --out "$tmp/b" >/dev/null 2>&1 &
pid=$!
for _ in $(seq 1 600); do [[ -e "$tmp/b/shard-000000/shard.json" ]] && break; sleep 0.05; done
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
[[ -e "$tmp/b/shard-000002" ]] && fail "the killed run had finished everything; the test killed nothing"
expect_code 0 "$bin/vhgrasp-datagen" "${opts[@]}" --shards 0:3 --out "$tmp/b"
same "$tmp/a" "$tmp/b" || fail "a killed and resumed run differs from an uninterrupted one"
ls -a "$tmp/b" | grep -q '^\.tmp-' && fail "a temporary folder was left behind"
expect_code 0 "$bin/vhgrasp-datagen" "${opts[@]}" --shards 0:3 --out "$tmp/b"
same "$tmp/a" "$tmp/b" || fail "a rerun of a complete data set changed it"

# numpy alone reads it, memory-mapped, and the counts agree.
/usr/bin/python3 - "$tmp/a" <<'PY' || fail "numpy reading the shards"
import json, os, sys
import numpy as np
d = sys.argv[1]
index = json.load(open(os.path.join(d, "index.json")))
assert index["format"] == "vhgrasp.dataset/1" and index["totals"]["shards"] == 3, index["totals"]
total = 0
for s in index["shards"]:
    f = os.path.join(d, s["folder"])
    v = np.load(os.path.join(f, "views.npy"), mmap_mode="r")
    p = np.load(os.path.join(f, "pose.npy"), mmap_mode="r")
    g = np.load(os.path.join(f, "p_g.npy"), mmap_mode="r")
    meta = [json.loads(l) for l in open(os.path.join(f, "meta.jsonl"))]
    n = s["samples"]
    assert v.shape == (n, 2, 32, 32, 32) and v.dtype == np.uint8, v.shape
    assert p.shape == (n, 12) and p.dtype == np.float32 and g.shape == (n,) and len(meta) == n
    assert np.all((g >= 0) & (g <= 1)) and np.all(np.isfinite(p))
    assert all(abs(m["p_g"] - float(x)) < 1e-6 for m, x in zip(meta, g))
    # The rotation part of the pose numbers is orthonormal (T_OG's top rows).
    for row in p:
        R = row.reshape(3, 4)[:, :3]
        assert np.allclose(R @ R.T, np.eye(3), atol=1e-4), R
    if n:
        mean = v[:, 0] / 127.5 - 1.0
        assert mean.min() < 0 < mean.max(), (mean.min(), mean.max())  # inside and outside the estimate
    total += n
assert total == index["totals"]["samples"] > 0, total
PY

# Another seed, hand or object into the same folder: refused, naming what differs.
expect_code 2 "$bin/vhgrasp-datagen" "${opts[@]}" --shards 0:3 --out "$tmp/a" --seed 2
grep -qF '"seed" 1 there, 2 here' "$tmp/err" || fail "other seed message: $(cat "$tmp/err")"
expect_code 2 "$bin/vhgrasp-datagen" "${base[@]}" --part train --scenes_per_shard 2 --shards 0:3 --out "$tmp/a" \
  --hand parallel_jaw_wide
grep -qF '"hand"' "$tmp/err" || fail "other hand message: $(cat "$tmp/err")"

# A damaged shard: the index removes it, the rerun remakes it as it was.
printf 'cut' >"$tmp/b/shard-000001/p_g.npy"
expect_code 0 "$bin/vhgrasp-datagen" --index_only --out "$tmp/b"
grep -q "removed 1 damaged shard" "$tmp/out" || fail "index_only on a damaged shard: $(cat "$tmp/out")"
[[ -e "$tmp/b/shard-000001" ]] && fail "the damaged shard was kept"
expect_code 0 "$bin/vhgrasp-datagen" "${opts[@]}" --shards 0:3 --out "$tmp/b"
same "$tmp/a" "$tmp/b" || fail "the remade shard differs"

# Usage and input errors.
expect_code 1 "$bin/vhgrasp-datagen" "${opts[@]}" --shards 3:1 --out "$tmp/c"
grep -q "B < A" "$tmp/err" || fail "--shards 3:1 message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-datagen" --objects "$tmp/objs" --shards 0:1 --out "$tmp/c"
grep -q "\-\-part" "$tmp/err" || fail "missing --part message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-datagen" "${base[@]}" --shards 0:1 --part test --out "$tmp/c"
grep -q "expected train or validation" "$tmp/err" || fail "--part test message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-datagen" "${base[@]}" --part train --shards 0:1 --scenes_per_shard 0 --out "$tmp/c"
grep -q "scenes_per_shard = 0" "$tmp/err" || fail "scenes_per_shard message: $(cat "$tmp/err")"
expect_code 1 "$bin/vhgrasp-datagen" "${opts[@]}" --shards 0:1 --touches_min 4 --out "$tmp/c"
grep -q "touches_min <= touches_max" "$tmp/err" || fail "touches range message: $(cat "$tmp/err")"
expect_code 2 "$bin/vhgrasp-datagen" --objects "$tmp/no_such" --part train --shards 0:1 --out "$tmp/c"
expect_code 1 "$bin/vhgrasp-datagen" "${base[@]}" --shards 0:1 --split "$data/splits/objects.json" \
  --part validation --out "$tmp/c"
grep -q "no validation object" "$tmp/err" || fail "validation part without validation objects: $(cat "$tmp/err")"
expect_code 2 "$bin/vhgrasp-datagen" --index_only --out "$tmp/objs"
grep -q "dataset.json" "$tmp/err" || fail "index_only on a non-data-set folder: $(cat "$tmp/err")"
expect_code 0 "$bin/vhgrasp-datagen" --help
for flag in --objects --objects_resized --split --part --out --shards --scenes_per_shard --touches_min \
  --touches_max --resized_largest_m --index_only --no_index; do
  grep -q -- "$flag" "$tmp/out" || fail "--help lacks $flag"
done

finish datagen_test
