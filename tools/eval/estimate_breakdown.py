#!/usr/bin/python3
"""Where a one-view estimate is wrong (issue 14): the unseen-side error of one vhgrasp-sim scene, split.

Runs `vhgrasp-sim OBJECT --seed S --out --truth` (0 touches) and `vhgrasp-fuse --scene` on its cloud (the
pipeline's estimate, cut at the table; the same S1 and GPIS options follow after `--` and go to both), then
samples the true mesh (20 000 points, area-weighted, numpy seed 0) and the estimate (200 000), keeps the true
samples the camera cannot see (normal facing away from it, more than 5 mm above the table: vhgrasp-sim's
unseen_mean_m) and measures each one's distance to the nearest estimate sample, signed by the estimate's
outward normal there: "too big" where the estimate covers the true surface (the hidden side bulges out),
"too small" where the true surface lies outside the estimate (a hidden part missed). Prints the mean, that
split, and the share per height band and per facing (up, side, down), next to vhgrasp-sim's own figure (the
two differ by the sampling, typically < 0.5 mm). With --plot, writes OUT/breakdown.png: the true unseen
samples coloured by their distance, over the estimate, seen from above and from the side.

usage: tools/eval/estimate_breakdown.py BUILD_BIN OBJECT_MESH SEED OUT_DIR [--plot] [-- S1/S3 options]
Needs numpy and scipy (python3-numpy, python3-scipy), matplotlib for --plot.
"""
import json
import os
import subprocess
import sys

import numpy as np
from scipy.spatial import cKDTree


def load_mesh(path):
    """Vertices and triangles of an .obj or a .ply (ascii or binary little-endian)."""
    data = open(path, "rb").read()
    if path.lower().endswith(".obj"):
        verts, faces = [], []
        for line in data.decode(errors="ignore").split("\n"):
            s = line.split()
            if not s:
                continue
            if s[0] == "v":
                verts.append([float(x) for x in s[1:4]])
            elif s[0] == "f":
                idx = [int(x.split("/")[0]) - 1 for x in s[1:]]
                faces += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
        return np.array(verts), np.array(faces)
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().split("\n")
    types = {"float": "f4", "float32": "f4", "double": "f8", "float64": "f8", "uchar": "u1", "uint8": "u1",
             "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4"}
    element, vprops, flist = None, [], None
    nv = nf = 0
    for line in header:
        s = line.split()
        if not s:
            continue
        if s[0] == "element":
            element = s[1]
            if element == "vertex":
                nv = int(s[2])
            elif element == "face":
                nf = int(s[2])
        elif s[0] == "property" and element == "vertex":
            vprops.append((s[2], "<" + types[s[1]]))
        elif s[0] == "property" and s[1] == "list" and element == "face":
            flist = (types[s[2]], types[s[3]])
    if "ascii" in header[1]:
        rows = data[end:].decode().split("\n")
        verts = np.array([[float(x) for x in r.split()[:3]] for r in rows[:nv]])
        faces = np.array([[int(x) for x in r.split()[1:4]] for r in rows[nv:nv + nf]])
        return verts, faces
    v = np.frombuffer(data[end:], dtype=np.dtype(vprops), count=nv)
    f = np.frombuffer(data[end + v.nbytes:], dtype=np.dtype([("n", flist[0]), ("i", "<" + flist[1], 3)]), count=nf)
    return np.stack([v["x"], v["y"], v["z"]], 1).astype(float), f["i"].astype(int)


def sample(verts, faces, n, rng):
    """n area-weighted surface samples and their outward normals (the mesh's orientation from its volume)."""
    a, b, c = verts[faces[:, 0]], verts[faces[:, 1]], verts[faces[:, 2]]
    cross = np.cross(b - a, c - a)
    area = np.linalg.norm(cross, axis=1)
    k = rng.choice(len(faces), n, p=area / area.sum())
    u, v = rng.random(n), rng.random(n)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    points = a[k] + u[:, None] * (b[k] - a[k]) + v[:, None] * (c[k] - a[k])
    normals = cross[k] / np.maximum(area[k, None], 1e-30)
    if np.einsum("ij,ij->i", a, np.cross(b, c)).sum() < 0:
        normals = -normals
    return points, normals


def main(argv):
    args = argv[1:argv.index("--")] if "--" in argv else argv[1:]
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    plot = "--plot" in args
    args = [a for a in args if a != "--plot"]
    if len(args) != 4:
        print(__doc__, file=sys.stderr)
        return 1
    bin_dir, mesh, seed, out = args
    os.makedirs(out, exist_ok=True)

    def run(cmd):
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            sys.exit(f"{' '.join(cmd[:2])}: exit {r.returncode}: {r.stderr.strip()[-400:]}")
        return json.loads(r.stdout)

    sim = run([os.path.join(bin_dir, "vhgrasp-sim"), mesh, "--seed", seed, "--out", os.path.join(out, "scene.pcd"),
               "--truth", os.path.join(out, "truth.json"), "--json"] + extra)
    fused = run([os.path.join(bin_dir, "vhgrasp-fuse"), "--scene", os.path.join(out, "scene.pcd"), "--mesh",
                 os.path.join(out, "estimate.ply"), "--json"] + extra)
    truth = json.load(open(os.path.join(out, "truth.json")))
    true_path = truth["mesh"] if os.path.isabs(truth["mesh"]) else os.path.join(out, truth["mesh"])
    T_C_object = np.array(truth["T_C_object"])
    T_WC = np.linalg.inv(np.array(fused["scene"]["T_CW"]))

    def to_w(p_c):
        return p_c @ T_WC[:3, :3].T + T_WC[:3, 3]

    verts, faces = load_mesh(true_path)
    verts = to_w((verts * truth["scale"]) @ T_C_object[:3, :3].T + T_C_object[:3, 3])
    est_verts, est_faces = load_mesh(os.path.join(out, "estimate.ply"))
    est_verts = to_w(est_verts)
    camera = T_WC[:3, 3]
    rng = np.random.default_rng(0)
    p, n = sample(verts, faces, 20000, rng)
    unseen = (p[:, 2] >= 0.005) & (np.einsum("ij,ij->i", n, camera - p) < 0)
    p, n = p[unseen], n[unseen]
    ep, en = sample(est_verts, est_faces, 200000, rng)
    d, i = cKDTree(ep).query(p)
    small = np.einsum("ij,ij->i", p - ep[i], en[i]) > 0  # the true surface outside the estimate
    total = d.sum()
    name = os.path.basename(mesh)
    print(f"{name} seed {seed}: unseen-side error {d.mean() * 1000:.1f} mm (vhgrasp-sim: "
          f"{sim['estimate_error'][0]['unseen_mean_m'] * 1000:.1f} mm) over {len(d)} samples; estimate too big "
          f"{d[~small].sum() / len(d) * 1000:.1f} mm, too small {d[small].sum() / len(d) * 1000:.1f} mm of it")
    print("| part | samples | mean [mm] | too big [mm] | too small [mm] | share of the error |")
    print("|---|---|---|---|---|---|")
    parts = [(f"z {lo * 100:.1f}–{hi * 100:.1f} cm", (p[:, 2] >= lo) & (p[:, 2] < hi))
             for lo, hi in ((0.005, 0.02), (0.02, 0.05), (0.05, 0.10), (0.10, 1.0))]
    parts += [("facing up", n[:, 2] > 0.7), ("facing sideways", np.abs(n[:, 2]) <= 0.7), ("facing down", n[:, 2] < -0.7)]
    for label, m in parts:
        if m.any():
            print(f"| {label} | {m.sum()} | {d[m].mean() * 1000:.1f} | {d[m & ~small].sum() / m.sum() * 1000:.1f} | "
                  f"{d[m & small].sum() / m.sum() * 1000:.1f} | {d[m].sum() / total * 100:.0f} % |")
    if plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, axes = plt.subplots(1, 2, figsize=(14, 7))
        for ax, (a, b, label) in zip(axes, ((0, 1, "from above (x away from the camera)"), (0, 2, "from the side"))):
            ax.scatter(est_verts[:, a], est_verts[:, b], s=1, c="lightsteelblue", label="estimate")
            sc = ax.scatter(p[:, a], p[:, b], s=3, c=d * 1000, cmap="autumn_r", vmin=0, vmax=15,
                            label="true unseen side")
            ax.set_aspect("equal")
            ax.set_title(label)
            ax.legend(loc="upper right", fontsize=8)
        fig.colorbar(sc, ax=axes, label="distance to the estimate [mm]")
        fig.suptitle(f"{name}, seed {seed}: unseen-side error {d.mean() * 1000:.1f} mm")
        fig.savefig(os.path.join(out, "breakdown.png"), dpi=80)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
