#!/usr/bin/env python3
"""Draws an evaluation's figures from its trials.csv (written by vhgrasp-eval).

    python3 plot_eval.py OUT_DIR

fig5.png: success per object and method with Wilson 95 % intervals, one panel per touch count (the paper's
Fig. 5). table1.png: success % per object and touch count for each method, as a heat map (the paper's
Table I). Needs Debian's python3-matplotlib; reads only the CSV.
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def wilson(k, n, z=1.959963984540054):
    if n == 0:
        return 0.0, 1.0
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: plot_eval.py OUT_DIR (the folder holding trials.csv)")
    out = sys.argv[1]
    path = os.path.join(out, "trials.csv")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: no rows")
    objects, methods, touches = [], [], []
    tally = {}
    for r in rows:
        o, m, t = r["object"], r["method"], int(r["touches"])
        for seq, v in ((objects, o), (methods, m), (touches, t)):
            if v not in seq:
                seq.append(v)
        n, k = tally.get((o, m, t), (0, 0))
        tally[(o, m, t)] = (n + 1, k + int(r["success"]))
    touches.sort()
    labels = objects + ["all"]
    for m in methods:
        for t in touches:
            n = sum(tally.get((o, m, t), (0, 0))[0] for o in objects)
            k = sum(tally.get((o, m, t), (0, 0))[1] for o in objects)
            tally[("all", m, t)] = (n, k)

    colours = ["#4c72b0", "#dd8452", "#55a868", "#c44e52"]
    fig, axes = plt.subplots(len(touches), 1, figsize=(min(14, max(8, 0.35 * len(labels) * len(methods) + 2)), 3.6 * len(touches)),
                             squeeze=False)
    width = 0.8 / len(methods)
    for ax, t in zip(axes[:, 0], touches):
        for j, m in enumerate(methods):
            xs, ys, lo, hi = [], [], [], []
            for i, o in enumerate(labels):
                n, k = tally.get((o, m, t), (0, 0))
                if n == 0:
                    continue
                a, b = wilson(k, n)
                p = k / n
                xs.append(i + (j - (len(methods) - 1) / 2) * width)
                ys.append(100 * p)
                lo.append(max(0.0, 100 * (p - a)))
                hi.append(max(0.0, 100 * (b - p)))
            ax.bar(xs, ys, width, yerr=[lo, hi], capsize=2, label=m, color=colours[j % len(colours)])
        ax.set_xticks(range(len(labels)))
        ax.set_xticklabels(labels, rotation=35, ha="right", fontsize=8)
        ax.set_ylim(0, 105)
        ax.set_ylabel("success [%]")
        ax.set_title(f"{t} touch{'es' if t != 1 else ''}: top grasp with P_G >= 0.8 (Wilson 95 % intervals)",
                     fontsize=9)
        ax.legend(fontsize=8)
        ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig5.png"), dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(1, len(methods), figsize=(3.0 + (1.2 + 0.6 * len(touches)) * len(methods),
                                                       0.4 * len(labels) + 1.6), squeeze=False, sharey=True)
    for index, (ax, m) in enumerate(zip(axes[0], methods)):
        grid = []
        for o in labels:
            row = []
            for t in touches:
                n, k = tally.get((o, m, t), (0, 0))
                row.append(100 * k / n if n else float("nan"))
            grid.append(row)
        im = ax.imshow(grid, cmap="RdYlGn", vmin=0, vmax=100, aspect="auto")
        for i, row in enumerate(grid):
            for j, v in enumerate(row):
                if not math.isnan(v):
                    ax.text(j, i, f"{v:.0f}", ha="center", va="center", fontsize=7)
        ax.set_xticks(range(len(touches)))
        ax.set_xticklabels([str(t) for t in touches])
        ax.set_xlabel("touches")
        ax.set_yticks(range(len(labels)))
        if index == 0:
            ax.set_yticklabels(labels, fontsize=7)
        ax.set_title(f"{m}: success [%]", fontsize=9)
    fig.colorbar(im, ax=axes[0].tolist(), shrink=0.8)
    fig.savefig(os.path.join(out, "table1.png"), dpi=110, bbox_inches="tight")
    plt.close(fig)
    print(f"plot_eval: wrote {os.path.join(out, 'fig5.png')} and {os.path.join(out, 'table1.png')}", file=sys.stderr)


if __name__ == "__main__":
    main()
