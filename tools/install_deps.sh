#!/usr/bin/env bash
# Installs every Debian 12 package vhgrasp needs to build, test, benchmark and train .
# Idempotent: when everything is already installed it checks with dpkg and exits within a second, quietly.
# Usage: tools/install_deps.sh [--quiet]   (needs root, or sudo, when something is missing)
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake pkg-config ccache clang clang-format libclang-rt-14-dev
  # core libraries
  libeigen3-dev libpcl-dev libfcl-dev libccd-dev libqhull-dev libcgal-dev libassimp-dev
  libnlopt-dev libnlopt-cxx-dev libbullet-dev libembree-dev nlohmann-json3-dev libcli11-dev
  liburdfdom-dev libssl-dev libgtest-dev libgmock-dev libbenchmark-dev
  # PCL's CMake config pulls VTK, whose targets name MPI::MPI_C
  libopenmpi-dev
  # training side: torch on OpenBLAS, not the reference BLAS
  python3 python3-torch python3-numpy libopenblas0-pthread
  # the evaluation's figures (tools/eval/plot_eval.py); nearest neighbours in tools/eval/estimate_breakdown.py
  python3-matplotlib python3-scipy
  # the data generator on a cluster (tools/slurm/, tested on a one-node cluster in CI)
  slurm-wlm munge
  # the Python module and its tests
  pybind11-dev python3-pybind11 python3-dev python3-pytest
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done
if [[ ${#missing[@]} -eq 0 ]]; then
  exit 0
fi

echo "install_deps: installing ${#missing[@]} package(s): ${missing[*]}" >&2
sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "install_deps: not root and no sudo; install as root: ${missing[*]}" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
# Refresh the package lists only when they are missing or older than a day.
if [[ -z "$(find /var/lib/apt/lists -maxdepth 1 -name '*Packages*' -mmin -1440 2>/dev/null | head -1)" ]]; then
  "${sudo_cmd[@]}" apt-get update -qq
fi
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install_deps: done" >&2
