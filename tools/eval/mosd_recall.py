#!/usr/bin/python3
"""S1 against mOSD's ground-truth labels: object recall, splits and merges per scene category.

Runs `vhgrasp-segment SCENE --labels --json --segmentation S` on every labelled scene under
SHARED/scenes (mosd_learn/learn*.pcd and mosd_test45.pcd) for each segmentation given and prints a markdown
table per category (the mOSD learn set's: learn 0-16 boxes, 17-24 stacked boxes, 25-32 occluded objects,
33-44 cylindric objects; test45 is a mixed scene of 7 objects). An object is recalled when a cluster
overlaps its labelled points with IoU >= 0.5 (objects of >= 1000 points; object = label // 10).

usage: tools/eval/mosd_recall.py BUILD_BIN SHARED_DATA [--segmentation euclidean,lccp] [-- extra options]
"""
import json
import pathlib
import re
import subprocess
import sys
import time


def category(name):
    m = re.match(r"learn(\d+)\.pcd$", name)
    if not m:
        return "mixed (test45)"
    n = int(m.group(1))
    if n <= 16:
        return "boxes"
    if n <= 24:
        return "stacked boxes"
    if n <= 32:
        return "occluded"
    return "cylindric"


def main(argv):
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 1
    tool = pathlib.Path(argv[1]) / "vhgrasp-segment"
    shared = pathlib.Path(argv[2])
    methods = ["euclidean", "lccp"]
    extra = []
    rest = argv[3:]
    if "--" in rest:
        extra = rest[rest.index("--") + 1:]
        rest = rest[:rest.index("--")]
    if len(rest) == 2 and rest[0] == "--segmentation":
        methods = rest[1].split(",")
    scenes = sorted((shared / "scenes" / "mosd_learn").glob("learn*.pcd"),
                    key=lambda p: int(re.sub(r"\D", "", p.name)))
    test45 = shared / "scenes" / "mosd_test45.pcd"
    if test45.exists():
        scenes.append(test45)
    if not scenes:
        print(f"no labelled scenes under {shared / 'scenes'}", file=sys.stderr)
        return 2
    order = ["boxes", "stacked boxes", "occluded", "cylindric", "mixed (test45)"]
    for method in methods:
        totals = {}
        seconds = []
        for scene in scenes:
            start = time.monotonic()
            run = subprocess.run([str(tool), str(scene), "--labels", "--json", "--segmentation", method] + extra,
                                 capture_output=True, text=True)
            seconds.append(time.monotonic() - start)
            t = totals.setdefault(category(scene.name), {"scenes": 0, "objects": 0, "recalled": 0, "split": 0,
                                                         "merged": 0, "failed": 0})
            t["scenes"] += 1
            if run.returncode != 0:
                t["failed"] += 1
                print(f"{scene.name}: exit {run.returncode}: {run.stderr.strip()}", file=sys.stderr)
                continue
            labels = json.loads(run.stdout)["labels"]
            for key in ("recalled", "split", "merged"):
                t[key] += labels[key]
            t["objects"] += labels["objects_scored"]
        seconds.sort()
        print(f"\n### --segmentation {method} (median {seconds[len(seconds) // 2]:.2f} s per scene, "
              f"{len(scenes)} scenes)\n")
        print("| category | scenes | objects | recalled | recall | split | merged | S1 failed |")
        print("|---|---|---|---|---|---|---|---|")
        all_t = {"scenes": 0, "objects": 0, "recalled": 0, "split": 0, "merged": 0, "failed": 0}
        for name in order:
            if name not in totals:
                continue
            t = totals[name]
            for k in all_t:
                all_t[k] += t[k]
            recall = 100.0 * t["recalled"] / t["objects"] if t["objects"] else 0.0
            print(f"| {name} | {t['scenes']} | {t['objects']} | {t['recalled']} | {recall:.0f} % | {t['split']} | "
                  f"{t['merged']} | {t['failed']} |")
        recall = 100.0 * all_t["recalled"] / all_t["objects"] if all_t["objects"] else 0.0
        print(f"| all | {all_t['scenes']} | {all_t['objects']} | {all_t['recalled']} | {recall:.0f} % | "
              f"{all_t['split']} | {all_t['merged']} | {all_t['failed']} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
