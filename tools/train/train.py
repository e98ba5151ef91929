#!/usr/bin/python3
"""Trains S6's grasp network (tools/nn/vhgrasp_net.py) on vhgrasp-datagen data sets and exports it as .vgnn.

usage: tools/train/train.py --train DIR --validation DIR --out RUN_DIR [--epochs 8] [--batch 64] [--lr 1e-4]
           [--seed 1] [--target soft|success] [--patience 3] [--resume] [--threads 0] [--max_train N]
           [--export MODEL.vgnn] [--quiet]

DIR: a data set folder (its index.json, as vhgrasp-datagen writes it). The shards are memory-mapped, never
loaded whole. Validation is by object: the validation folder must be a `validation` part, the training one a
`train` part, with no object in both. Every epoch writes RUN_DIR/checkpoint.pt (weights, optimizer, RNG
state: --resume continues from it), RUN_DIR/epochs.jsonl (one line per epoch: losses, ROC AUC of success,
accuracy at 0.5, the reliability diagram, and per validation scene the true P_G of the network's first choice
against the baseline's and the best available), RUN_DIR/curves.png and RUN_DIR/reliability.png. Training
stops early when the mean P_G of the network's first choices has not improved for --patience epochs; the best
epoch's weights are kept in RUN_DIR/best.pt and exported (--export, default RUN_DIR/model.vgnn).

Speed: torch runs on as many threads as the process's affinity mask allows (--threads 0); glibc is kept from
returning freed memory to the system (MALLOC_MMAP_MAX_=0, MALLOC_TRIM_THRESHOLD_), which the script sets by
re-executing itself when they are missing. The same seed gives the same weights on the same machine.
Runs with Debian's /usr/bin/python3 (python3-torch, python3-numpy, python3-matplotlib).
"""
import argparse
import datetime
import hashlib
import json
import os
import sys
import time

if os.environ.get("MALLOC_MMAP_MAX_") is None:  # before torch and numpy allocate anything
    env = dict(os.environ, MALLOC_MMAP_MAX_="0", MALLOC_TRIM_THRESHOLD_="100000000000")
    os.execve(sys.executable, [sys.executable] + sys.argv, env)

import numpy as np  # noqa: E402
import torch  # noqa: E402
import torch.nn.functional as F  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "nn"))
from vhgrasp_net import GraspNet, export_vgnn  # noqa: E402

SUCCESS_P_G = 0.8


class DataSet:
    """The samples of one data set folder: memory-mapped arrays per shard, and per sample its shard, row,
    scene, object and baseline score."""

    def __init__(self, folder):
        self.folder = folder
        path = os.path.join(folder, "index.json")
        try:
            self.index = json.load(open(path))
        except (OSError, ValueError) as e:
            raise SystemExit(f"train.py: {path}: cannot read the data set index: {e}")
        if self.index.get("format") != "vhgrasp.dataset/1":
            raise SystemExit(f"train.py: {path}: format is {self.index.get('format')!r}, expected vhgrasp.dataset/1")
        self.spec = json.load(open(os.path.join(folder, "dataset.json")))
        self.views, self.pose, self.p_g = [], [], []
        shard_of, row_of, scene_of, baseline, objects = [], [], [], [], []
        for k, s in enumerate(self.index["shards"]):
            d = os.path.join(folder, s["folder"])
            n = s["samples"]
            if n == 0:
                self.views.append(None), self.pose.append(None), self.p_g.append(None)
                continue
            self.views.append(np.load(os.path.join(d, "views.npy"), mmap_mode="r"))
            self.pose.append(np.load(os.path.join(d, "pose.npy"), mmap_mode="r"))
            self.p_g.append(np.load(os.path.join(d, "p_g.npy"), mmap_mode="r"))
            with open(os.path.join(d, "meta.jsonl")) as f:
                for row, line in enumerate(f):
                    m = json.loads(line)
                    shard_of.append(k), row_of.append(row), scene_of.append(m["scene"])
                    baseline.append(m["baseline_score"]), objects.append(m["object"])
        self.shard = np.asarray(shard_of, dtype=np.int64)
        self.row = np.asarray(row_of, dtype=np.int64)
        self.scene = np.asarray(scene_of, dtype=np.int64)
        self.baseline = np.asarray(baseline, dtype=np.float64)
        self.objects = objects
        self.labels = np.concatenate([p for p in self.p_g if p is not None]).astype(np.float32) if len(self.row) else \
            np.zeros(0, np.float32)

    def __len__(self):
        return len(self.row)

    def batch(self, idx):
        """Views (decoded to the floats S6 computes), pose and P_G of samples idx, as tensors."""
        idx = np.asarray(idx)
        v = np.empty((len(idx), 2, 32, 32, 32), dtype=np.float32)
        p = np.empty((len(idx), 12), dtype=np.float32)
        shards = self.shard[idx]
        for k in np.unique(shards):  # one fancy-indexed read per shard, rows in file order
            at = np.flatnonzero(shards == k)
            rows = self.row[idx[at]]
            order = np.argsort(rows, kind="stable")
            at, rows = at[order], rows[order]
            q = self.views[k][rows]
            v[at, 0] = q[:, 0] * np.float32(1.0 / 127.5) - np.float32(1.0)
            v[at, 1] = q[:, 1] * np.float32(1.0 / 255.0)
            p[at] = self.pose[k][rows]
        return torch.from_numpy(v), torch.from_numpy(p), torch.from_numpy(self.labels[idx])


def roc_auc(scores, positive):
    """Area under the ROC curve (the rank statistic, ties counted half)."""
    pos = int(positive.sum())
    neg = len(positive) - pos
    if pos == 0 or neg == 0:
        return float("nan")
    order = np.argsort(scores, kind="mergesort")
    ranks = np.empty(len(scores))
    s = scores[order]
    i = 0
    while i < len(s):
        j = i
        while j + 1 < len(s) and s[j + 1] == s[i]:
            j += 1
        ranks[order[i:j + 1]] = (i + j) / 2.0 + 1.0
        i = j + 1
    return float((ranks[positive].sum() - pos * (pos + 1) / 2.0) / (pos * neg))


def reliability(pred, p_g, bins=10):
    """Mean predicted and observed P_G per decile of the prediction."""
    out = []
    for b in range(bins):
        lo, hi = b / bins, (b + 1) / bins
        m = (pred >= lo) & ((pred < hi) if b < bins - 1 else (pred <= hi))
        out.append({"bin": [lo, hi], "count": int(m.sum()),
                    "predicted": float(pred[m].mean()) if m.any() else None,
                    "observed": float(p_g[m].mean()) if m.any() else None})
    return out


def first_choices(data, pred):
    """Per validation scene: the true P_G of the network's first choice, of the baseline's and the best."""
    net, base, best = [], [], []
    key = data.shard * 10**9 + data.scene
    order = np.argsort(key, kind="stable")
    k = key[order]
    starts = np.flatnonzero(np.r_[True, k[1:] != k[:-1]])
    ends = np.r_[starts[1:], len(k)]
    for a, b in zip(starts, ends):
        i = order[a:b]
        net.append(data.labels[i[np.argmax(pred[i])]])
        base.append(data.labels[i[np.argmax(data.baseline[i])]])
        best.append(data.labels[i].max())
    net, base, best = (np.asarray(x, dtype=np.float64) for x in (net, base, best))
    return {"scenes": len(net),
            "network_mean_p_g": float(net.mean()), "baseline_mean_p_g": float(base.mean()),
            "best_mean_p_g": float(best.mean()),
            "network_success": float((net >= SUCCESS_P_G).mean()),
            "baseline_success": float((base >= SUCCESS_P_G).mean()),
            "best_success": float((best >= SUCCESS_P_G).mean())}


def constant_bce(mean, labels):
    """The BCE of predicting one value (the training labels' mean) for every sample: what a network must beat."""
    m = min(max(float(mean), 1e-7), 1 - 1e-7)
    y = labels.astype(np.float64)
    return float(-(y * np.log(m) + (1 - y) * np.log(1 - m)).mean())


def evaluate(model, data, batch):
    model.eval()
    preds = []
    with torch.no_grad():
        for a in range(0, len(data), batch):
            v, p, _ = data.batch(np.arange(a, min(a + batch, len(data))))
            preds.append(model(v, p).squeeze(1).numpy())
    pred = np.concatenate(preds) if preds else np.zeros(0)
    y = data.labels.astype(np.float64)
    eps = 1e-7
    pc = np.clip(pred, eps, 1 - eps)
    bce = float(-(y * np.log(pc) + (1 - y) * np.log(1 - pc)).mean())
    success = y >= SUCCESS_P_G
    return pred, {"loss": bce, "auc": roc_auc(pred, success),
                  "accuracy": float(((pred >= 0.5) == success).mean()),
                  "reliability": reliability(pred, y), "first_choice": first_choices(data, pred)}


def plot(run, epochs):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    e = [x["epoch"] for x in epochs]
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].plot(e, [x["train_loss"] for x in epochs], "o-", label="training BCE")
    ax[0].plot(e, [x["validation"]["loss"] for x in epochs], "o-", label="validation BCE")
    ax[0].set_xlabel("epoch"), ax[0].legend(), ax[0].set_title("loss")
    fc = [x["validation"]["first_choice"] for x in epochs]
    ax[1].plot(e, [f["network_success"] for f in fc], "o-", label="network's first choice")
    ax[1].plot(e, [f["baseline_success"] for f in fc], "--", label="baseline's first choice")
    ax[1].plot(e, [f["best_success"] for f in fc], ":", label="best candidate (oracle)")
    ax[1].plot(e, [x["validation"]["auc"] for x in epochs], "s-", label="ROC AUC (success)")
    ax[1].set_xlabel("epoch"), ax[1].set_ylim(0, 1), ax[1].legend(fontsize=8)
    ax[1].set_title("validation scenes: P_G >= 0.8 of the pick")
    fig.tight_layout(), fig.savefig(os.path.join(run, "curves.png"), dpi=100), plt.close(fig)
    best = max(epochs, key=lambda x: x["validation"]["first_choice"]["network_mean_p_g"])
    r = [b for b in best["validation"]["reliability"] if b["count"]]
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    ax.plot([0, 1], [0, 1], "k:", label="perfect")
    ax.plot([b["predicted"] for b in r], [b["observed"] for b in r], "o-", label=f"epoch {best['epoch']}")
    ax.set_xlabel("predicted P_G (decile mean)"), ax.set_ylabel("observed P_G"), ax.legend()
    ax.set_title("reliability, validation")
    fig.tight_layout(), fig.savefig(os.path.join(run, "reliability.png"), dpi=100), plt.close(fig)


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        h.update(f.read())
    return h.hexdigest()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--train", required=True)
    ap.add_argument("--validation", required=True)
    ap.add_argument("--out", required=True, help="run folder: checkpoints, epochs.jsonl, curves")
    ap.add_argument("--epochs", type=int, default=8)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--lr", type=float, default=1e-4)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--target", choices=["soft", "success"], default="soft",
                    help="soft: BCE on P_G itself; success: on P_G >= 0.8")
    ap.add_argument("--patience", type=int, default=3)
    ap.add_argument("--threads", type=int, default=0, help="torch threads (0: the affinity mask's CPUs)")
    ap.add_argument("--max_train", type=int, default=0, help="use only the first N training samples (0: all)")
    ap.add_argument("--export", default="", help="the .vgnn to write (default RUN_DIR/model.vgnn)")
    ap.add_argument("--hand_file", default="", help="the hand file the data was made for (its sha256 goes "
                    "into the model); default: data/hands/HAND.json")
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--same_objects_ok", action="store_true",
                    help="allow validation scenes of the training objects (tests only: validation is by object)")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args()
    if a.epochs < 1 or a.batch < 1 or not (a.lr > 0):
        ap.error("--epochs and --batch must be >= 1 and --lr > 0")
    threads = a.threads or len(os.sched_getaffinity(0))
    torch.set_num_threads(threads)
    os.makedirs(a.out, exist_ok=True)
    train, val = DataSet(a.train), DataSet(a.validation)
    if train.spec["part"] != "train" or val.spec["part"] != "validation":
        raise SystemExit(f"train.py: --train is a {train.spec['part']!r} part and --validation a "
                         f"{val.spec['part']!r} part; expected train and validation")
    shared = sorted(set(o["name"] for o in train.spec["objects"]) & set(o["name"] for o in val.spec["objects"]))
    if shared and not a.same_objects_ok:
        raise SystemExit(f"train.py: objects in both parts: {', '.join(shared)}")
    if train.spec["hand"] != val.spec["hand"]:
        raise SystemExit(f"train.py: the parts are for other hands: {train.spec['hand']} and {val.spec['hand']}")
    if len(train) == 0 or len(val) == 0:
        raise SystemExit("train.py: a part has no samples")
    n_train = min(len(train), a.max_train) if a.max_train > 0 else len(train)
    y = train.labels[:n_train]
    balance = {"samples": int(n_train), "success_fraction": float((y >= SUCCESS_P_G).mean()),
               "mean_p_g": float(y.mean())}
    say = (lambda *x: None) if a.quiet else (lambda *x: print("train.py:", *x, file=sys.stderr, flush=True))
    say(f"{n_train} training samples ({balance['success_fraction']:.1%} with P_G >= 0.8, mean P_G "
        f"{balance['mean_p_g']:.3f}), {len(val)} validation samples, {threads} threads")

    torch.manual_seed(a.seed)
    model = GraspNet()
    # The output starts at the training labels' mean (its bias at their logit), so that the first steps learn
    # what tells grasps apart rather than the base rate.
    with torch.no_grad():
        m = min(max(balance["mean_p_g"], 1e-3), 1 - 1e-3)
        model.fc_out.bias.fill_(float(np.log(m / (1 - m))))
    opt = torch.optim.Adam(model.parameters(), lr=a.lr)
    rng = np.random.default_rng(a.seed)
    epochs, start = [], 1
    ckpt = os.path.join(a.out, "checkpoint.pt")
    log = os.path.join(a.out, "epochs.jsonl")
    if a.resume and os.path.exists(ckpt):
        c = torch.load(ckpt, weights_only=False)
        model.load_state_dict(c["model"]), opt.load_state_dict(c["optimizer"])
        torch.set_rng_state(c["torch_rng"])
        rng.bit_generator.state = c["numpy_rng"]
        epochs, start = c["epochs"], c["epoch"] + 1
        say(f"resumed after epoch {c['epoch']}")
    elif os.path.exists(log):
        os.remove(log)
    best_score = max((e["validation"]["first_choice"]["network_mean_p_g"] for e in epochs), default=-1.0)
    stale = 0 if not epochs else start - 1 - max(epochs, key=lambda e: e["validation"]["first_choice"]
                                                 ["network_mean_p_g"])["epoch"]
    for epoch in range(start, a.epochs + 1):
        if stale >= a.patience:
            say(f"stopping early: no better first choice for {stale} epochs")
            break
        model.train()
        perm = rng.permutation(n_train)
        t0, seen, total = time.time(), 0, 0.0
        last = t0
        for b in range(0, n_train, a.batch):
            idx = perm[b:b + a.batch]
            v, p, g = train.batch(idx)
            target = g if a.target == "soft" else (g >= SUCCESS_P_G).float()
            opt.zero_grad()
            loss = F.binary_cross_entropy(model(v, p).squeeze(1), target)
            loss.backward()
            opt.step()
            seen += len(idx)
            total += float(loss) * len(idx)
            now = time.time()
            if now - last > 10 and not a.quiet:
                rate = seen / (now - t0)
                say(f"epoch {epoch}: {seen}/{n_train} samples, {rate:.0f} samples/s, loss {total / seen:.4f}, "
                    f"ETA {(n_train - seen) / rate / 60:.1f} min")
                last = now
        train_s = time.time() - t0
        _, vm = evaluate(model, val, 256)
        vm["constant_mean_loss"] = constant_bce(y.mean(), val.labels)
        e = {"epoch": epoch, "train_loss": total / seen, "train_samples_per_s": seen / train_s,
             "validation": vm}
        epochs.append(e)
        fc = vm["first_choice"]
        say(f"epoch {epoch}: train BCE {e['train_loss']:.4f} ({e['train_samples_per_s']:.0f} samples/s), "
            f"validation BCE {vm['loss']:.4f} (constant mean {vm['constant_mean_loss']:.4f}), AUC {vm['auc']:.3f}, accuracy {vm['accuracy']:.3f}; first choice "
            f"P_G >= 0.8: network {fc['network_success']:.3f}, baseline {fc['baseline_success']:.3f}, "
            f"best {fc['best_success']:.3f} over {fc['scenes']} scenes")
        if fc["network_mean_p_g"] > best_score:
            best_score, stale = fc["network_mean_p_g"], 0
            torch.save(model.state_dict(), os.path.join(a.out, "best.pt.tmp"))
            os.replace(os.path.join(a.out, "best.pt.tmp"), os.path.join(a.out, "best.pt"))
        else:
            stale += 1
        torch.save({"model": model.state_dict(), "optimizer": opt.state_dict(), "epoch": epoch,
                    "epochs": epochs, "torch_rng": torch.get_rng_state(), "numpy_rng": rng.bit_generator.state},
                   ckpt + ".tmp")
        os.replace(ckpt + ".tmp", ckpt)
        with open(log, "w") as f:
            f.write("".join(json.dumps(x) + "\n" for x in epochs))
        plot(a.out, epochs)

    best = max(epochs, key=lambda e: e["validation"]["first_choice"]["network_mean_p_g"])
    model.load_state_dict(torch.load(os.path.join(a.out, "best.pt")))
    hand = train.spec["hand"]
    hand_file = a.hand_file or os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "data",
                                            "hands", hand["name"] + ".json")
    if os.path.exists(hand_file) and sha256(hand_file) != hand["sha256"]:
        print(f"train.py: warning: {hand_file} is not the hand file the data was made with (sha256 differs)",
              file=sys.stderr)
    provenance = {
        "trained_by": "tools/train/train.py", "date": datetime.date.today().isoformat(),
        "train_index_sha256": sha256(os.path.join(a.train, "index.json")),
        "validation_index_sha256": sha256(os.path.join(a.validation, "index.json")),
        "training_samples": int(n_train), "training_scenes": int(train.index["totals"]["scenes"]),
        "validation_samples": len(val), "validation_scenes": int(val.index["totals"]["scenes"]),
        "training_objects": sorted(o["name"] for o in train.spec["objects"]),
        "validation_objects": sorted(o["name"] for o in val.spec["objects"]),
        "data_code_version": train.spec["code_version"],
        "options": {"epochs": a.epochs, "batch": a.batch, "lr": a.lr, "seed": a.seed, "target": a.target,
                    "dropout": 0.5, "optimizer": "Adam"},
        "label_balance": balance, "best_epoch": best["epoch"],
        "validation": {k: best["validation"][k] for k in ("loss", "auc", "accuracy", "first_choice")}}
    out = a.export or os.path.join(a.out, "model.vgnn")
    export_vgnn(model, out + ".tmp", provenance=provenance, hand=hand["name"], hand_sha256=hand["sha256"])
    os.replace(out + ".tmp", out)
    say(f"best epoch {best['epoch']}: wrote {out}")


if __name__ == "__main__":
    main()
