#!/usr/bin/python3
"""vhgrasp-plan, as a user runs it, on scenes from vhgrasp-sim: is there a grasp, does any hold, does the top one?

For every validation scan of data/splits/objects.json and seed: `vhgrasp-sim OBJECT --seed S --touches T
--out scene.pcd --contacts touches.csv --truth truth.json`, then `vhgrasp-plan scene.pcd --contacts touches.csv
--out grasps.json` with default options (plus any given after `--`), then `vhgrasp-quality --grasps grasps.json
--truth truth.json --json` on every grasp the plan returns (P_G over 30 perturbed executions on the true mesh,
the ground truth of vhgrasp-eval). Prints a markdown row per scene and issue 16's counts: scenes with a grasp
(plan exit 0; exit 4 is "no grasp"), with >= 20 grasps, where some grasp has P_G >= 0.8 (the oracle), and where
the top one does (the baseline's pick). Files go to OUT/ (kept: rerun reuses the scenes).

usage: tools/eval/sim_plans.py BUILD_BIN SHARED_DATA OUT [--seeds 2] [--touches 1] [-- vhgrasp-plan options]
"""
import json
import pathlib
import subprocess
import sys


def main(argv):
    if len(argv) < 4:
        print(__doc__, file=sys.stderr)
        return 1
    bin_dir, shared, out = pathlib.Path(argv[1]), pathlib.Path(argv[2]), pathlib.Path(argv[3])
    rest = argv[4:]
    extra = rest[rest.index("--") + 1:] if "--" in rest else []
    rest = rest[:rest.index("--")] if "--" in rest else rest
    seeds = int(rest[rest.index("--seeds") + 1]) if "--seeds" in rest else 2
    touches = int(rest[rest.index("--touches") + 1]) if "--touches" in rest else 1
    root = pathlib.Path(__file__).resolve().parents[2]
    split = json.load(open(root / "data" / "splits" / "objects.json"))
    out.mkdir(parents=True, exist_ok=True)
    print("| object | seed | touches made | plan | candidates | top planner | top P_G | best P_G |")
    print("|---|---|---|---|---|---|---|---|")
    scenes = with_grasp = with_20 = held = oracle = 0
    for name in split["validation"]:
        for seed in range(1, seeds + 1):
            stem = f"{name}.seed{seed}"
            scene, contacts, truth = (out / (stem + s) for s in (".pcd", ".csv", ".truth.json"))
            if not (scene.exists() and contacts.exists() and truth.exists()):
                sim = subprocess.run([str(bin_dir / "vhgrasp-sim"), str(shared / "objects" / (name + ".obj")),
                                      "--seed", str(seed), "--touches", str(touches), "--out", str(scene),
                                      "--contacts", str(contacts), "--truth", str(truth), "--error_samples", "0"],
                                     capture_output=True, text=True)
                if sim.returncode != 0:
                    print(f"{name} seed {seed}: vhgrasp-sim exit {sim.returncode}: {sim.stderr.strip()[:200]}",
                          file=sys.stderr)
                    continue
            scenes += 1
            made = max(0, sum(1 for line in open(contacts) if line.strip() and not line.startswith("x")))
            grasps = out / (stem + ".grasps.json")
            plan = subprocess.run([str(bin_dir / "vhgrasp-plan"), str(scene), "--contacts", str(contacts),
                                   "--out", str(grasps)] + extra, capture_output=True, text=True)
            if plan.returncode != 0:
                what = "no grasp (exit 4)" if plan.returncode == 4 else f"exit {plan.returncode}"
                print(f"| {name} | {seed} | {made} | {what} | 0 | | | |")
                continue
            with_grasp += 1
            g = json.load(open(grasps))
            with_20 += len(g["grasps"]) >= 20
            q = subprocess.run([str(bin_dir / "vhgrasp-quality"), "--grasps", str(grasps), "--truth", str(truth),
                                "--hand", g.get("hand", "armar6"), "--json"], capture_output=True, text=True)
            if q.returncode != 0:
                print(f"{name} seed {seed}: vhgrasp-quality exit {q.returncode}: {q.stderr.strip()[:200]}",
                      file=sys.stderr)
                continue
            scored = json.loads(q.stdout)["grasps"]
            p_g = scored[0]["p_g"]  # the file's order: the plan's ranking
            best = max(x["p_g"] for x in scored)
            held += p_g >= 0.8
            oracle += best >= 0.8
            print(f"| {name} | {seed} | {made} | found | {len(g['grasps'])} | {g['grasps'][0]['planner']} | "
                  f"{p_g:.2f} | {best:.2f} |")
    print(f"\n{scenes} scenes: {with_grasp} with a grasp, {with_20} with >= 20; some grasp holds (P_G >= 0.8) in "
          f"{oracle}, the top one in {held}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
