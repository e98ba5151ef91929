"""Parity of the C++ engine with PyTorch: the same random weights and inputs through both agree to 1e-4.

Usage: /usr/bin/python3 tools/nn/torch_parity.py EVAL_BINARY
Exits 77 (CTest's skip code) with a message when python3-torch is not installed.
"""
import os
import subprocess
import sys
import tempfile

try:
    import numpy as np
    import torch
except ImportError as e:  # pragma: no cover - depends on the machine
    print(f"SKIP: torch_parity needs python3-torch and python3-numpy ({e})")
    sys.exit(77)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from vhgrasp_net import GraspNet, export_vgnn  # noqa: E402


def main():
    evaluator = sys.argv[1]
    torch.manual_seed(7)
    model = GraspNet().eval()
    n = 4
    # Voxel channels as the engine sees them: GPIS mean in [-1, 1], scaled distance in [0, 1].
    voxels = torch.cat([torch.rand(n, 1, 32, 32, 32) * 2 - 1, torch.rand(n, 1, 32, 32, 32)], 1)
    pose = torch.randn(n, 12)
    with torch.no_grad():
        logits = model.fc_out(torch.relu(model.fc_joint(torch.cat(
            [torch.relu(model.fc_voxels(torch.flatten(model.pool(torch.relu(model.conv2(torch.relu(
                model.conv1(voxels))))), 1))),
             torch.relu(model.fc_pose2(torch.relu(model.fc_pose1(pose))))], 1)))).numpy()
        prob = model(voxels, pose).numpy()
    failures = 0
    with tempfile.TemporaryDirectory() as tmp:
        vpath, ppath = os.path.join(tmp, "voxels.f32"), os.path.join(tmp, "pose.f32")
        voxels.numpy().astype("<f4").tofile(vpath)
        pose.numpy().astype("<f4").tofile(ppath)
        for output, expected in (("fc_out", logits), ("prob", prob)):
            model_path, out_path = os.path.join(tmp, output + ".vgnn"), os.path.join(tmp, output + ".f32")
            export_vgnn(model, model_path, provenance={"data": "random weights, seed 7"}, output=output)
            subprocess.run([evaluator, model_path, str(n), out_path, vpath, ppath], check=True)
            got = np.fromfile(out_path, dtype="<f4").reshape(expected.shape)
            err = float(np.max(np.abs(got - expected)) / max(float(np.max(np.abs(expected))), 1e-30))
            print(f"{output}: torch {expected.ravel()[:4]}, engine {got.ravel()[:4]}, relative error {err:.2e}")
            if not err <= 1e-4:
                print(f"FAIL: {output} differs by {err:.2e} > 1e-4")
                failures += 1
    print("torch_parity: " + ("passed" if failures == 0 else f"{failures} output(s) differ"))
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
