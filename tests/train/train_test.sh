#!/usr/bin/env bash
# tools/train/train.py end to end on a tiny data set made by vhgrasp-datagen here: 3 epochs must beat the
# constant mean's BCE on held-out scenes of the training objects; --resume continues from the checkpoint to the
# same weights; the exported .vgnn carries the hand and gives, through the C++ engine, the outputs PyTorch gives.
# Skipped (77) without python3-torch. Usage: train_test.sh BIN_DIR DATA_DIR NN_EVAL
set -u
bin=$1
data=$2
nn_eval=$3
root=$(cd "$(dirname "$0")/../.." && pwd)
/usr/bin/python3 -c "import torch, numpy" 2>/dev/null || { echo "train_test: skipped: no python3-torch"; exit 77; }
source "$root/tests/tools/test_lib.sh"
mkdir -p "$tmp/objs"
cp "$data/objects/box_003.ply" "$data/objects/bottle_000.ply" "$tmp/objs/"
gen=(--objects "$tmp/objs" --hand armar6 --hypotheses 12 --perturbations 8 --scenes_per_shard 4 --touches_max 1
     --threads 2 --quiet)
"$bin/vhgrasp-datagen" "${gen[@]}" --part train --seed 1 --shards 0:3 --out "$tmp/train" >/dev/null ||
  { echo "FAIL: datagen train"; exit 1; }
"$bin/vhgrasp-datagen" "${gen[@]}" --part validation --seed 2 --shards 0:1 --out "$tmp/val" >/dev/null ||
  { echo "FAIL: datagen validation"; exit 1; }
export OMP_NUM_THREADS=2
train=(/usr/bin/python3 "$root/tools/train/train.py" --train "$tmp/train" --validation "$tmp/val" --batch 16
       --lr 3e-3 --seed 3 --patience 10 --same_objects_ok --quiet)
"${train[@]}" --epochs 3 --out "$tmp/run" || fail "train.py"
/usr/bin/python3 - "$tmp/run" <<'PY' || fail "3 epochs did not beat the constant mean on held-out scenes"
import json, sys
epochs = [json.loads(l) for l in open(sys.argv[1] + "/epochs.jsonl")]
assert len(epochs) == 3, len(epochs)
best = min(e["validation"]["loss"] for e in epochs)
const = epochs[-1]["validation"]["constant_mean_loss"]
print(f"train_test: best validation BCE {best:.4f}, constant mean {const:.4f}")
assert best < const, (best, const)
fc = epochs[-1]["validation"]["first_choice"]
assert fc["scenes"] >= 2 and 0 <= fc["network_mean_p_g"] <= fc["best_mean_p_g"] <= 1, fc
PY
for f in curves.png reliability.png checkpoint.pt best.pt model.vgnn; do
  [[ -s "$tmp/run/$f" ]] || fail "train.py wrote no $f"
done
# Resumed after 2 epochs, the third gives the same weights as the uninterrupted run.
"${train[@]}" --epochs 2 --out "$tmp/resumed" || fail "train.py 2 epochs"
"${train[@]}" --epochs 3 --out "$tmp/resumed" --resume || fail "train.py --resume"
/usr/bin/python3 - "$tmp/run" "$tmp/resumed" <<'PY' || fail "--resume gave other weights"
import sys, torch
a = torch.load(sys.argv[1] + "/checkpoint.pt", weights_only=False)["model"]
b = torch.load(sys.argv[2] + "/checkpoint.pt", weights_only=False)["model"]
assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a), "weights differ"
PY
# The exported model: the hand it was made for, and the engine's outputs against PyTorch's on one input.
/usr/bin/python3 - "$tmp/run/model.vgnn" "$root" <<'PY' || fail "exported model header"
import json, struct, sys
raw = open(sys.argv[1], "rb").read()
n = struct.unpack("<Q", raw[8:16])[0]
h = json.loads(raw[16:16 + n])
assert h["hand"] == "armar6" and len(h["hand_sha256"]) == 64, (h.get("hand"), h.get("hand_sha256"))
p = h["provenance"]
assert p["training_samples"] > 0 and p["validation_samples"] > 0 and "first_choice" in p["validation"], p
PY
# The trained weights through the C++ engine give what PyTorch gives (real views of the validation data).
/usr/bin/python3 - "$tmp/run" "$tmp/val" "$root" "$nn_eval" <<'PY' || fail "engine against PyTorch on the trained model"
import glob, os, subprocess, sys
import numpy as np, torch
run, val, root, nn_eval = sys.argv[1:]
sys.path.insert(0, os.path.join(root, "tools", "nn"))
from vhgrasp_net import GraspNet
model = GraspNet()
model.load_state_dict(torch.load(os.path.join(run, "best.pt")))
model.eval()
shard = sorted(glob.glob(os.path.join(val, "shard-*")))[0]
q = np.load(os.path.join(shard, "views.npy"))[:8]
v = np.empty(q.shape, np.float32)
v[:, 0] = q[:, 0] / np.float32(127.5) - 1
v[:, 1] = q[:, 1] / np.float32(255.0)
p = np.load(os.path.join(shard, "pose.npy"))[:8].astype(np.float32)
with torch.no_grad():
    want = model(torch.from_numpy(v), torch.from_numpy(p)).numpy().ravel()
v.astype("<f4").tofile(run + "/v.f32")
p.astype("<f4").tofile(run + "/p.f32")
subprocess.run([nn_eval, os.path.join(run, "model.vgnn"), str(len(p)), run + "/o.f32", run + "/v.f32", run + "/p.f32"],
               check=True)
got = np.fromfile(run + "/o.f32", dtype="<f4")
err = float(np.max(np.abs(got - want)))
print(f"train_test: engine against PyTorch on the trained model: max |difference| {err:.2e}")
assert err <= 1e-5, err
PY
finish train_test
