#!/usr/bin/python3
"""Two vhgrasp-eval runs on the same scenes, compared trial by trial (paired).

Reads BEFORE/trials.csv and AFTER/trials.csv (the same objects, trials, touch counts and seed: the same
scenes, two versions of the code or two option sets) and prints, per method and per object, the successes
before and after and the trials that changed outcome (gained / lost), after the options in which the runs'
config.json differ. For each method over all objects: the
exact two-sided McNemar (sign) test on the changed trials — the chance of a split at least this uneven if the
change made no difference and each changed trial went either way with probability 1/2. Only the methods both
runs have are compared (or those given). A run whose scenes differ (another seed, other objects) is refused:
unpaired trials say nothing about each other.

usage: tools/eval/compare_runs.py BEFORE_DIR AFTER_DIR [--method baseline,oracle]
"""
import csv
import json
import math
import os
import sys


def read(run_dir):
    path = os.path.join(run_dir, "trials.csv")
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"compare_runs: {path}: {e.strerror}")
    need = {"object", "trial", "touches", "method", "success"}
    if not rows or not need <= set(rows[0]):
        sys.exit(f"compare_runs: {path}: expected a vhgrasp-eval trials.csv with columns {sorted(need)}")
    out = {}
    for i, r in enumerate(rows, start=2):
        if r["success"] not in ("0", "1"):
            sys.exit(f"compare_runs: {path}: line {i}: success must be 0 or 1, found '{r['success']}'")
        out[(r["method"], r["object"], r["trial"], r["touches"])] = int(r["success"])
    return out


def mcnemar_p(gained, lost):
    """Exact two-sided sign test: P(a split at least this uneven | n changed trials, p = 1/2)."""
    n, k = gained + lost, min(gained, lost)
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2.0 ** n
    return min(1.0, 2.0 * tail)


def main(argv):
    args, methods = list(argv[1:]), None
    if "--method" in args:
        at = args.index("--method")
        if at + 1 >= len(args):
            sys.exit("compare_runs: --method needs a comma-separated list, e.g. --method baseline")
        methods = args[at + 1].split(",")
        del args[at:at + 2]
    if len(args) != 2 or any(a.startswith("--") for a in args):
        print(__doc__, file=sys.stderr)
        return 1
    before, after = read(args[0]), read(args[1])
    # The methods both runs have (or those asked for): a run with true_mesh added compares with one without.
    shared = sorted({k[0] for k in before} & {k[0] for k in after})
    if not methods and not shared:
        sys.exit("compare_runs: the runs share no method")
    for m in methods or []:
        for name, run in (("BEFORE", before), ("AFTER", after)):
            if not any(k[0] == m for k in run):
                sys.exit(f"compare_runs: {name} ({args[0] if name == 'BEFORE' else args[1]}) has no trials "
                         f"of method '{m}'")
    keep = set(methods or shared)
    before = {k: v for k, v in before.items() if k[0] in keep}
    after = {k: v for k, v in after.items() if k[0] in keep}
    if set(before) != set(after):
        only = sorted(set(before) ^ set(after))[:3]
        sys.exit(f"compare_runs: the runs hold different trials (e.g. {only}): not the same scenes")
    configs = []
    for d in args:
        try:
            configs.append(json.load(open(os.path.join(d, "config.json"))))
        except (OSError, ValueError):
            configs.append(None)
    if all(isinstance(c, dict) for c in configs):
        differ = [f"{k}: {configs[0].get(k)} → {configs[1].get(k)}" for k in sorted(set(configs[0]) | set(configs[1]))
                  if configs[0].get(k) != configs[1].get(k)]
        print("The runs' config.json differ in: " + ("; ".join(differ) if differ else "nothing (the code may)"))
    methods = methods or shared
    for m in methods:
        keys = sorted(k for k in before if k[0] == m)
        if not keys:
            sys.exit(f"compare_runs: no trials of method '{m}'")
        print(f"\n### {m}\n\n| object | before | after | gained | lost |\n|---|---|---|---|---|")
        objects = sorted({k[1] for k in keys})
        tg = tl = tb = ta = 0
        for o in objects:
            ks = [k for k in keys if k[1] == o]
            b, a = sum(before[k] for k in ks), sum(after[k] for k in ks)
            g = sum(1 for k in ks if after[k] > before[k])
            lo = sum(1 for k in ks if after[k] < before[k])
            tg, tl, tb, ta = tg + g, tl + lo, tb + b, ta + a
            print(f"| {o} | {b}/{len(ks)} | {a}/{len(ks)} | {g} | {lo} |")
        print(f"| **all** | {tb}/{len(keys)} | {ta}/{len(keys)} | {tg} | {tl} |")
        print(f"\n{m}: {tb} → {ta} of {len(keys)}; {tg + tl} trials changed ({tg} gained, {tl} lost); "
              f"McNemar exact p = {mcnemar_p(tg, tl):.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
