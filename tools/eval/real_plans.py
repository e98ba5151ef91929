#!/usr/bin/python3
"""vhgrasp-plan on the one-view real captures in ../shared/data, 0 touches: how often is a grasp found?

For every labelled scene (mosd_learn/*.pcd, mosd_test45.pcd) the first --max_clusters clusters S1 lists, and
for the grabber frame its cardboard box, runs `vhgrasp-plan SCENE --cluster I --json` with
default options plus any given after `--`, and counts exit 0 (>= 1 grasp after S5) against exit 4 (none) and
other exits. Prints a markdown table per scene group and the planner of each top grasp.

usage: tools/eval/real_plans.py BUILD_BIN SHARED_DATA [--max_clusters 4] [-- vhgrasp-plan options]
"""
import json
import pathlib
import re
import subprocess
import sys
import time


def main(argv):
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 1
    bin_dir, shared = pathlib.Path(argv[1]), pathlib.Path(argv[2])
    rest = argv[3:]
    extra = rest[rest.index("--") + 1:] if "--" in rest else []
    rest = rest[:rest.index("--")] if "--" in rest else rest
    max_clusters = int(rest[rest.index("--max_clusters") + 1]) if "--max_clusters" in rest else 4
    scenes = sorted((shared / "scenes" / "mosd_learn").glob("*.pcd"), key=lambda p: int(re.sub(r"\D", "", p.name)))
    scenes.append(shared / "scenes" / "mosd_test45.pcd")
    jobs = []
    for scene in scenes:
        seg = subprocess.run([str(bin_dir / "vhgrasp-segment"), str(scene), "--json"] + [
            a for a in extra if a.startswith("--segmentation") or a in ("euclidean", "lccp")],
                             capture_output=True, text=True)
        if seg.returncode != 0:
            jobs.append((scene.name, -1))
            continue
        clusters = json.loads(seg.stdout)["clusters"]
        for i in range(min(len(clusters), max_clusters)):
            jobs.append((scene.name, i))
    grabber = shared / "scenes" / "pcl_grabber_frame_20121214T142255.814212.pcd"
    # The cardboard box (13.6 × 11.1 × 23.4 cm, 833 downsampled points): cluster 3 with LCCP, 4 with Euclidean.
    jobs.append((grabber.name, 4 if "euclidean" in extra else 3))
    counts = {"found": 0, "none": 0, "other": 0}
    lines = []
    seconds = []
    for name, cluster in jobs:
        path = (shared / "scenes" / "mosd_learn" / name) if name.startswith("learn") else (shared / "scenes" / name)
        if cluster < 0:
            counts["other"] += 1
            lines.append(f"| {name} | — | S1 failed | | |")
            continue
        start = time.monotonic()
        run = subprocess.run([str(bin_dir / "vhgrasp-plan"), str(path), "--cluster", str(cluster), "--json",
                              "--threads", "2"] + extra, capture_output=True, text=True)
        seconds.append(time.monotonic() - start)
        if run.returncode == 0:
            counts["found"] += 1
            g = json.loads(run.stdout)
            top = g["grasps"][0]
            lines.append(f"| {name} | {cluster} | found | {top['planner']} | {len(g['grasps'])} shown |")
        elif run.returncode == 4:
            counts["none"] += 1
            lines.append(f"| {name} | {cluster} | no grasp (exit 4) | | |")
        else:
            counts["other"] += 1
            lines.append(f"| {name} | {cluster} | exit {run.returncode}: {run.stderr.strip()[-120:]} | | |")
        print(f"{name} cluster {cluster}: exit {run.returncode}", file=sys.stderr)
    print("| scene | cluster | result | top grasp's planner | |")
    print("|---|---|---|---|---|")
    print("\n".join(lines))
    total = sum(counts.values())
    seconds.sort()
    print(f"\n{counts['found']} of {total} objects got >= 1 grasp ({100.0 * counts['found'] / total:.0f} %); "
          f"{counts['none']} none (exit 4), {counts['other']} other; median {seconds[len(seconds) // 2]:.1f} s per plan")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
