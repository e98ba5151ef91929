#!/usr/bin/python3
"""A data set's summary as Markdown, from its index.json and the shards' timings.json: what
data/datasets/NAME.md records.

usage: tools/datagen/summarize.py DATASET_DIR
"""
import json
import os
import sys


def main():
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 1
    d = sys.argv[1]
    try:
        index = json.load(open(os.path.join(d, "index.json")))
        spec = json.load(open(os.path.join(d, "dataset.json")))
    except (OSError, ValueError) as e:
        print(f"summarize.py: {d}: {e} (run vhgrasp-datagen --index_only --out {d} first)", file=sys.stderr)
        return 2
    t, b = index["totals"], index["label_balance"]
    wall = stage = 0.0
    stages = {}
    for s in index["shards"]:
        tj = json.load(open(os.path.join(d, s["folder"], "timings.json")))
        wall += tj["wall_s"]
        for k, v in tj["total_ms"].items():
            stages[k] = stages.get(k, 0.0) + v
            stage += v
    print(f"- part `{spec['part']}`, hand `{spec['hand']['name']}` (sha256 {spec['hand']['sha256'][:12]}…), code "
          f"`{spec['code_version']}`, seed {spec['seed']}, {spec['scenes_per_shard']} scenes per shard, touches "
          f"{spec['touches'][0]}–{spec['touches'][1]}")
    print(f"- **{t['shards']} shards, {t['scenes']} scenes, {t['samples']} samples** of "
          f"{t['objects_with_samples']} objects; P_G ≥ {b['success_p_g']}: {b['successes']} "
          f"({100 * b['success_fraction']:.1f} %)")
    print(f"- failed scenes by stage: {index['failed_scenes_by_stage'] or 'none'}")
    print(f"- `dataset.json` sha256 {index['dataset_sha256']}")
    print(f"- shard wall time, summed: {wall / 3600:.2f} h; per scene (ms, summed over stages of the scenes "
          f"run in parallel): " + ", ".join(f"{k} {v / max(t['scenes'], 1):.0f}" for k, v in
                                            sorted(stages.items(), key=lambda kv: -kv[1])))
    print()
    print("| P_G | " + " | ".join(f"{lo:.1f}–{hi:.1f}" for lo, hi in zip(b["histogram_edges"], b["histogram_edges"][1:])) + " |")
    print("|---|" + "---|" * len(b["histogram_counts"]))
    print("| samples | " + " | ".join(str(c) for c in b["histogram_counts"]) + " |")
    print()
    per = index["samples_per_object"]
    print(f"Samples per object ({len(per)}): " + ", ".join(f"{k} {v}" for k, v in sorted(per.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
