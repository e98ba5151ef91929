#!/usr/bin/python3
"""Which stage of the pipeline gives other bits on this machine: a fingerprint per stage, for a few scenes.

The evaluation is deterministic for a seed on one machine whatever the thread count, but two machines may
differ (measured: the same code and Debian packages on an AVX-512 EPYC and on an EPYC without it changed 14 of
100 parallel-jaw trials and 5 of 100 five-finger trials that no change of the code touched).
This runs, for every object given, the tools one after the other on one seeded scene (the validation scans'
evaluation scene of trial 0 is not needed: any seed does) and hashes what each stage wrote:

  sim      vhgrasp-sim OBJECT --seed S --touches 1: the cloud, the touch, the truth file
  S1       vhgrasp-segment on that cloud: the object's points and normals
  S3       vhgrasp-fuse --scene on it with the touch: the estimated mesh
  S4-S5    vhgrasp-plan on it with the touch: every candidate's pose and score (not the timings)
  truth    vhgrasp-quality --truth on the plan's first 3 grasps: contacts, epsilon, P_G
  truth_fixed  vhgrasp-quality --truth on 3 fixed poses around the true object: the ground truth alone

Each stage reads the previous stages' files made here, so the first stage whose hash differs from a reference
(`--reference FILE`, written by `--out FILE` on another machine) is where the machines part; the ones after it
differ because it does. The file also records the code (git describe of this checkout) and the machine: CPU
model, AVX-512, the versions of the C library and of the Debian packages the stages use. References made here:
evaluation/fingerprints/.

usage: tools/eval/fingerprint.py BUILD_BIN SHARED_DATA [--out FILE] [--reference FILE] [--hand armar6]
Exit 0 when every hash matches the reference (or none is given), 3 when some differ, 1 on usage errors.
"""
import hashlib
import json
import pathlib
import platform
import subprocess
import sys
import tempfile

OBJECTS = [("021_bleach_cleanser.obj", 7), ("061_foam_brick.obj", 8), ("026_sponge.obj", 9)]
PACKAGES = ["libc6", "libpcl-dev", "libfcl-dev", "libccd-dev", "libqhull-dev", "libcgal-dev", "libbullet-dev",
            "libembree-dev", "libeigen3-dev", "libflann-dev", "libassimp-dev", "libnlopt-dev", "libgomp1"]


def digest(data):
    return hashlib.sha256(data).hexdigest()[:16]


def file_digest(*paths):
    h = hashlib.sha256()
    for p in paths:
        h.update(pathlib.Path(p).read_bytes())
    return h.hexdigest()[:16]


def run(cmd):
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if r.returncode not in (0, 4):  # 4: no grasp, still a result
        raise RuntimeError(f"{' '.join(map(str, cmd))}: exit {r.returncode}: {r.stderr.strip()[-400:]}")
    return r


def machine():
    info = {"python_platform": platform.platform()}
    try:
        cpu = pathlib.Path("/proc/cpuinfo").read_text()
        model = next((l.split(":", 1)[1].strip() for l in cpu.splitlines() if l.startswith("model name")), "")
        family = next((l.split(":", 1)[1].strip() for l in cpu.splitlines() if l.startswith("cpu family")), "")
        number = next((l.split(":", 1)[1].strip() for l in cpu.splitlines() if l.startswith("model\t")), "")
        flags = next((l.split(":", 1)[1].split() for l in cpu.splitlines() if l.startswith("flags")), [])
        info.update(cpu=model, cpu_family=family, cpu_model=number, avx512f="avx512f" in flags,
                    avx2="avx2" in flags, fma="fma" in flags)
    except OSError:
        pass
    q = subprocess.run(["dpkg-query", "-W", "-f", "${Package} ${Version}\\n"] + PACKAGES, capture_output=True,
                       text=True)
    info["packages"] = dict(l.split(" ", 1) for l in q.stdout.splitlines() if " " in l)
    return info


def fingerprint(bin_dir, objects_dir, hand, tmp):
    out = {}
    for name, seed in OBJECTS:
        mesh = objects_dir / name
        if not mesh.exists():
            print(f"fingerprint: {mesh} not found; skipped", file=sys.stderr)
            continue
        d = tmp / name
        d.mkdir()
        f = {}
        run([bin_dir / "vhgrasp-sim", mesh, "--seed", seed, "--touches", 1, "--out", d / "scene.pcd",
             "--contacts", d / "touch.csv", "--truth", d / "truth.json", "--threads", 2])
        truth = json.loads((d / "truth.json").read_text())
        truth.pop("mesh", None)  # an absolute path
        f["sim"] = digest((d / "scene.pcd").read_bytes() + (d / "touch.csv").read_bytes() +
                          json.dumps(truth, sort_keys=True).encode())
        run([bin_dir / "vhgrasp-segment", d / "scene.pcd", "--out", d / "object.pcd"])
        f["S1"] = file_digest(d / "object.pcd")
        run([bin_dir / "vhgrasp-fuse", "--scene", d / "scene.pcd", "--contacts", d / "touch.csv", "--mesh",
             d / "estimate.ply"])
        f["S3"] = file_digest(d / "estimate.ply")
        run([bin_dir / "vhgrasp-plan", d / "scene.pcd", "--contacts", d / "touch.csv", "--hand", hand, "--out",
             d / "grasps.json", "--threads", 2, "--quiet"])
        grasps = json.loads((d / "grasps.json").read_text()) if (d / "grasps.json").exists() else {"grasps": []}
        kept = [{k: g[k] for k in ("pose", "score", "planner", "preshape", "joints")} for g in grasps["grasps"]]
        f["S4-S5"] = digest(json.dumps(kept, sort_keys=True).encode())
        f["candidates"] = len(kept)
        if kept:
            q = run([bin_dir / "vhgrasp-quality", "--truth", d / "truth.json", "--grasps", d / "grasps.json",
                     "--hand", hand, "--top", 3, "--json", "--quiet", "--threads", 2])
            f["truth"] = digest(json.dumps(json.loads(q.stdout)["grasps"], sort_keys=True).encode())
        # The ground truth alone: three fixed poses in C, 12 cm from the object's centre toward the camera
        # and to each side, pointing at it (whatever the estimate).
        centre = [truth["T_C_object"][r][3] for r in range(3)]
        poses = []
        for side in (-1, 0, 1):
            # Approach (z) toward the object along C's +z (away from the camera), shifted sideways along x.
            poses.append({"pose": [[1, 0, 0, centre[0] + 0.03 * side], [0, 1, 0, centre[1]],
                                   [0, 0, 1, centre[2] - 0.12], [0, 0, 0, 1]]})
        (d / "fixed.json").write_text(json.dumps({"format": "vhgrasp.grasps/1", "frame": "C", "grasps": poses}))
        q = run([bin_dir / "vhgrasp-quality", "--truth", d / "truth.json", "--grasps", d / "fixed.json", "--hand",
                 hand, "--json", "--quiet", "--threads", 2])
        f["truth_fixed"] = digest(json.dumps(json.loads(q.stdout)["grasps"], sort_keys=True).encode())
        out[name] = f
        print(f"{name}: " + ", ".join(f"{k} {v}" for k, v in f.items()), file=sys.stderr)
    return out


def main(argv):
    args = argv[1:]
    if len(args) < 2 or args[0].startswith("-"):
        print(__doc__, file=sys.stderr)
        return 1
    bin_dir, shared = pathlib.Path(args[0]), pathlib.Path(args[1])
    opts = dict(zip(args[2::2], args[3::2]))
    unknown = set(opts) - {"--out", "--reference", "--hand"}
    if unknown or len(args[2:]) % 2:
        print(f"fingerprint: unknown or incomplete options {sorted(unknown) or args[2:]}\n{__doc__}", file=sys.stderr)
        return 1
    hand = opts.get("--hand", "armar6")
    with tempfile.TemporaryDirectory() as tmp:
        stages = fingerprint(bin_dir, shared / "objects", hand, pathlib.Path(tmp))
    git = subprocess.run(["git", "-C", str(pathlib.Path(__file__).resolve().parent), "describe", "--always",
                          "--dirty", "--abbrev=12"], capture_output=True, text=True)
    code = git.stdout.strip() if git.returncode == 0 else "unknown"
    result = {"format": "vhgrasp.fingerprint/1", "code": code, "hand": hand, "machine": machine(),
              "objects": stages}
    if "--out" in opts:
        path = pathlib.Path(opts["--out"])
        tmp_path = path.with_name(path.name + ".tmp")
        tmp_path.write_text(json.dumps(result, indent=1) + "\n")
        tmp_path.replace(path)
        print(f"wrote {path}", file=sys.stderr)
    if "--reference" not in opts:
        return 0
    ref = json.loads(pathlib.Path(opts["--reference"]).read_text())
    if ref.get("hand") != hand:
        print(f"fingerprint: the reference is of hand {ref.get('hand')}, this run of {hand}", file=sys.stderr)
        return 1
    if ref.get("code") != code:
        print(f"code: {ref.get('code')} there, {code} here: a difference may be the code's, not the machine's")
    differ = False
    for name, f in stages.items():
        r = ref["objects"].get(name)
        if r is None:
            print(f"{name}: not in the reference")
            continue
        first = next((k for k in f if k in r and f[k] != r[k]), None)
        differ |= first is not None
        print(f"{name}: " + ("every stage the same" if first is None else
                             f"first differs at {first} (" + ", ".join(
                                 f"{k} {'=' if f[k] == r.get(k) else '≠'}" for k in f) + ")"))
    rm, hm = ref.get("machine", {}), result["machine"]
    for k in sorted(set(rm) | set(hm)):
        if k != "packages" and rm.get(k) != hm.get(k):
            print(f"machine: {k} {rm.get(k)!r} there, {hm.get(k)!r} here")
    for p in sorted(set(rm.get("packages", {})) | set(hm["packages"])):
        if rm.get("packages", {}).get(p) != hm["packages"].get(p):
            print(f"package {p}: {rm.get('packages', {}).get(p)} there, {hm['packages'].get(p)} here")
    return 3 if differ else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
