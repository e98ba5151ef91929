"""The design §5 network in PyTorch (the training side of vhgrasp) and its export to the engine's .vgnn file.

VoxNet-like voxel branch: conv(5, stride 2, 32) → ReLU → conv(3, 1, 32) → ReLU → maxpool 2 → FC 128 → ReLU;
pose branch: FC 64 → ReLU → FC 64 → ReLU; concat → FC 128 → ReLU → dropout 0.5 → FC 1 → sigmoid = P_G.
Layer names match the C++ engine's graph (tests/nn/design_network.hpp builds the same graph in C++).
Run with Debian's /usr/bin/python3 (python3-torch).
"""
import json
import struct

import torch
from torch import nn

VOXEL_SHAPE = (2, 32, 32, 32)
POSE_FEATURES = 12


class GraspNet(nn.Module):
    def __init__(self):
        super().__init__()
        self.conv1 = nn.Conv3d(2, 32, 5, stride=2)
        self.conv2 = nn.Conv3d(32, 32, 3, stride=1)
        self.pool = nn.MaxPool3d(2)
        self.fc_voxels = nn.Linear(6912, 128)
        self.fc_pose1 = nn.Linear(POSE_FEATURES, 64)
        self.fc_pose2 = nn.Linear(64, 64)
        self.fc_joint = nn.Linear(192, 128)
        self.drop = nn.Dropout(0.5)
        self.fc_out = nn.Linear(128, 1)

    def forward(self, voxels, pose):
        v = torch.relu(self.conv1(voxels))
        v = torch.relu(self.conv2(v))
        v = torch.flatten(self.pool(v), 1)
        v = torch.relu(self.fc_voxels(v))
        p = torch.relu(self.fc_pose1(pose))
        p = torch.relu(self.fc_pose2(p))
        j = torch.relu(self.fc_joint(torch.cat([v, p], 1)))
        return torch.sigmoid(self.fc_out(self.drop(j)))


def _conv(name, source, module):
    return {"name": name, "type": "conv3d", "inputs": [source], "out_channels": module.out_channels,
            "kernel": list(module.kernel_size), "stride": list(module.stride), "padding": list(module.padding),
            "bias": module.bias is not None}


def _dense(name, source, module):
    return {"name": name, "type": "dense", "inputs": [source], "out_features": module.out_features,
            "bias": module.bias is not None}


def _simple(name, kind, sources, **extra):
    return dict({"name": name, "type": kind, "inputs": sources}, **extra)


def export_vgnn(model, path, provenance=None, output="prob", hand=None, hand_sha256=None):
    """Writes model as a .vgnn file: magic, version 1, header length, JSON header, float32 weights. output names
    the layer whose value the engine returns (\"prob\", or \"fc_out\" for the logit); hand and hand_sha256
    name the hand the network was trained for and the hash of its hand file (S6 refuses a model of another
    hand)."""
    m = model.eval()
    layers = [
        _conv("conv1", "voxels", m.conv1), _simple("relu1", "relu", ["conv1"]),
        _conv("conv2", "relu1", m.conv2), _simple("relu2", "relu", ["conv2"]),
        _simple("pool", "maxpool3d", ["relu2"], kernel=[2, 2, 2], stride=[2, 2, 2], padding=[0, 0, 0]),
        _simple("flat", "flatten", ["pool"]),
        _dense("fc_voxels", "flat", m.fc_voxels), _simple("relu3", "relu", ["fc_voxels"]),
        _dense("fc_pose1", "pose", m.fc_pose1), _simple("relu4", "relu", ["fc_pose1"]),
        _dense("fc_pose2", "relu4", m.fc_pose2), _simple("relu5", "relu", ["fc_pose2"]),
        _simple("joined", "concat", ["relu3", "relu5"]),
        _dense("fc_joint", "joined", m.fc_joint), _simple("relu6", "relu", ["fc_joint"]),
        _simple("drop", "dropout", ["relu6"], p=m.drop.p),
        _dense("fc_out", "drop", m.fc_out), _simple("prob", "sigmoid", ["fc_out"]),
    ]
    header = {"format": "vhgrasp.vgnn/1",
              "inputs": [{"name": "voxels", "shape": list(VOXEL_SHAPE)}, {"name": "pose", "shape": [POSE_FEATURES]}],
              "layers": layers, "output": output, "provenance": provenance or {}}
    if hand is not None:
        header["hand"] = hand
        header["hand_sha256"] = hand_sha256 or ""
    weights = bytearray()
    for module in (m.conv1, m.conv2, m.fc_voxels, m.fc_pose1, m.fc_pose2, m.fc_joint, m.fc_out):
        for tensor in (module.weight, module.bias):
            weights += tensor.detach().to(torch.float32).contiguous().numpy().astype("<f4").tobytes()
    text = json.dumps(header).encode("utf-8")
    with open(path, "wb") as f:
        f.write(b"VGNN" + struct.pack("<IQ", 1, len(text)) + text + bytes(weights))
