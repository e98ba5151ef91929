#!/usr/bin/python3
"""The one-view estimate against the paper's (issue 14): vhgrasp-sim on the validation objects.

For every object (the 8 validation YCB scans of data/splits/objects.json and N generated objects of the
validation seeds) and seed, runs `vhgrasp-sim OBJECT --touches 3 --seed S --json` twice: "off", the paper's
estimate (`--free_space off --symmetry off`), and "on", the default options plus those given after `--`; and
collects, after 0, 1 and 3 touches, the mean distance of the true surface's unseen side to the estimate
(unseen_mean_m) and the estimate's volume over the true one (volume_ratio). Writes OUT/free_space_error.csv
and prints markdown tables (per object at 0 touches; means at 0, 1 and 3 touches).

usage: tools/eval/free_space_error.py BUILD_BIN SHARED_DATA OUT_DIR [--seeds 2] [--generated 10]
       [-- vhgrasp-sim options for the "on" runs]
"""
import csv
import json
import os
import pathlib
import subprocess
import sys


def main(argv):
    if len(argv) < 4:
        print(__doc__, file=sys.stderr)
        return 1
    bin_dir, shared, out = pathlib.Path(argv[1]), pathlib.Path(argv[2]), pathlib.Path(argv[3])
    seeds = int(argv[argv.index("--seeds") + 1]) if "--seeds" in argv else 2
    generated = int(argv[argv.index("--generated") + 1]) if "--generated" in argv else 10
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    root = pathlib.Path(__file__).resolve().parents[2]
    out.mkdir(parents=True, exist_ok=True)
    split = json.load(open(root / "data" / "splits" / "objects.json"))
    objects = [(n, "scan", shared / "objects" / (n + ".obj")) for n in split["validation"]]
    gen = out / "gen"
    subprocess.run([str(bin_dir / "vhgrasp-objects"), "--count", str(generated), "--seed",
                    str(split["generated"]["validation_seeds"][0]), "--out", str(gen)], check=True,
                   capture_output=True)
    for o in json.load(open(gen / "manifest.json"))["objects"]:
        objects.append((o["name"], o["kind"], gen / o["file"]))
    rows = []
    csv_path = out / "free_space_error.csv"
    done = {}
    if csv_path.exists():  # resumable: keep what an earlier run measured
        for r in csv.DictReader(open(csv_path)):
            done[(r["object"], r["seed"], r["free_space"], r["touches"])] = r
    for name, kind, path in objects:
        for seed in range(1, seeds + 1):
            for fs in ("off", "on"):
                if (name, str(seed), fs, "0") in done:
                    rows += [r for k, r in done.items() if k[:3] == (name, str(seed), fs)]
                    continue
                run = subprocess.run([str(bin_dir / "vhgrasp-sim"), str(path), "--touches", "3", "--seed", str(seed),
                                      "--json", "--threads", "2"] + (extra if fs == "on" else ["--free_space", "off", "--symmetry", "off"]),
                                     capture_output=True, text=True)
                if run.returncode != 0:
                    print(f"{name} seed {seed} {fs}: exit {run.returncode}: {run.stderr.strip()[:200]}", file=sys.stderr)
                    continue
                j = json.loads(run.stdout)
                for e in j["estimate_error"]:
                    rows.append({"object": name, "kind": kind, "seed": str(seed), "free_space": fs,
                                 "touches": str(e["touches"]), "unseen_mean_m": e["unseen_mean_m"],
                                 "volume_ratio": e["volume_ratio"],
                                 "free_space_points": j["segmented"]["free_space"]})
                tmp = csv_path.with_suffix(".tmp")
                with open(tmp, "w", newline="") as f:
                    w = csv.DictWriter(f, fieldnames=list(rows[0]))
                    w.writeheader()
                    w.writerows(rows)
                os.replace(tmp, csv_path)
                print(f"{name} seed {seed} free_space {fs}: done", file=sys.stderr)

    def mean(vals):
        return sum(vals) / len(vals) if vals else float("nan")

    def pick(touches, fs, key, obj=None, kind=None):
        return [float(r[key]) for r in rows if r["touches"] == str(touches) and r["free_space"] == fs
                and (obj is None or r["object"] == obj) and (kind is None or r["kind"] == kind)]

    print("\n| object | kind | unseen-side error off [mm] | on [mm] | on / off | volume ratio off | on |")
    print("|---|---|---|---|---|---|---|")
    ratios = []
    for name, kind, _ in objects:
        off, on = mean(pick(0, "off", "unseen_mean_m", name)), mean(pick(0, "on", "unseen_mean_m", name))
        vo, vn = mean(pick(0, "off", "volume_ratio", name)), mean(pick(0, "on", "volume_ratio", name))
        ratios.append(on / off if off > 0 else float("nan"))
        print(f"| {name} | {kind} | {off * 1000:.1f} | {on * 1000:.1f} | {on / off:.2f} | {vo:.2f} | {vn:.2f} |")
    print(f"\nMean over the {len(objects)} objects of (error on / error off) at 0 touches: {mean(ratios):.2f}")
    print("\n| touches | unseen-side error off [mm] | on [mm] | volume ratio off | on | boxes: error off | on |")
    print("|---|---|---|---|---|---|---|")
    for t in (0, 1, 3):
        print(f"| {t} | {mean(pick(t, 'off', 'unseen_mean_m')) * 1000:.1f} | {mean(pick(t, 'on', 'unseen_mean_m')) * 1000:.1f} | "
              f"{mean(pick(t, 'off', 'volume_ratio')):.2f} | {mean(pick(t, 'on', 'volume_ratio')):.2f} | "
              f"{mean(pick(t, 'off', 'unseen_mean_m', kind='box')) * 1000:.1f} | "
              f"{mean(pick(t, 'on', 'unseen_mean_m', kind='box')) * 1000:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
