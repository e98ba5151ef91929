#!/usr/bin/env bash
# The engine and PyTorch side by side on the design §5 network, in one run on this machine (docs/benchmarks.md).
# Usage: tools/nn/bench_vs_torch.sh [BUILD_DIR]   (build with -DVHGRASP_BUILD_BENCHMARKS=ON)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
build=${1:-$root/build}
for threads in 1 2; do
  cpus=$([[ $threads == 1 ]] && echo 1 || echo 0,1)
  taskset -c "$cpus" "$build/bin/vhgrasp-bench" --benchmark_filter="BM_NetworkForward/batch:[0-9]+/threads:$threads/" \
    --benchmark_repetitions=5 --benchmark_report_aggregates_only=true 2>/dev/null | grep median
  # The torch configuration design §10 describes; these variables are unset for this command only.
  env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE MALLOC_MMAP_MAX_=0 MALLOC_TRIM_THRESHOLD_=100000000000 \
    OMP_NUM_THREADS="$threads" taskset -c "$cpus" /usr/bin/python3 "$root/tools/nn/bench_torch.py" "$threads" 2>&1 |
    grep -v Warning
done
