"""PyTorch's CPU throughput on the design §5 network, for comparison with the engine (docs/benchmarks.md).

Usage: /usr/bin/python3 tools/nn/bench_torch.py THREADS [BATCH ...]   (first line: torch's SGEMM, the peak)
Run it as tools/nn/bench_vs_torch.sh does: OpenBLAS (libopenblas0-pthread) installed, OPENBLAS_CORETYPE and
OPENBLAS_L2_SIZE unset, MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000 (design §10).
"""
import os
import sys
import time

import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from vhgrasp_net import GraspNet  # noqa: E402

MFLOP_PER_GRASP = 2 * 70.642048


def rate(f, batch, seconds=2.0):
    for _ in range(3):
        f()
    runs, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds or runs < 5:
        f()
        runs += 1
    return batch * runs / (time.perf_counter() - start)


def sgemm_peak(n=2048, seconds=2.0):
    """GFLOP/s of torch's own n × n float32 matrix product: the measured peak the engine is compared with."""
    a, b = torch.randn(n, n), torch.randn(n, n)
    return rate(lambda: torch.mm(a, b), 1, seconds) * 2 * n ** 3 / 1e9


def main():
    threads = int(sys.argv[1])
    batches = [int(b) for b in sys.argv[2:]] or [1, 8, 64, 256]
    torch.set_num_threads(threads)
    print(f"torch sgemm 2048² threads {threads}: {sgemm_peak():6.1f} GFLOP/s (the measured peak)", flush=True)
    model = GraspNet().eval()
    for batch in batches:
        v, p = torch.randn(batch, 2, 32, 32, 32), torch.randn(batch, 12)
        with torch.inference_mode():
            scripted = torch.jit.optimize_for_inference(torch.jit.freeze(torch.jit.trace(model, (v, p))))
            for name, f in (("eager", lambda: model(v, p)), ("torchscript+onednn", lambda: scripted(v, p))):
                r = rate(f, batch)
                print(f"torch {name:19s} threads {threads} batch {batch:3d}: {r:7.0f} grasps/s "
                      f"{r * MFLOP_PER_GRASP / 1000:6.1f} GFLOP/s", flush=True)


if __name__ == "__main__":
    main()
