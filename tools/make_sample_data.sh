#!/usr/bin/env bash
# Regenerates data/scenes/ with the project's own renderer. Usage: tools/make_sample_data.sh BUILD_DIR
set -euo pipefail
build=${1:-build}
root=$(cd "$(dirname "$0")/.." && pwd)
"$build/bin/vhgrasp-synth" --out "$root/data/scenes/tabletop_box_cylinder.pcd" --width 320 --height 240 \
  --fx 262.5 --fy 262.5 --cx 159.5 --cy 119.5 --depth_noise_m 0.002 --outlier_fraction 0.01 --seed 1
"$build/bin/vhgrasp-synth" --out "$root/data/scenes/tabletop_box_cylinder_side.pcd" --width 320 --height 240 \
  --fx 262.5 --fy 262.5 --cx 159.5 --cy 119.5 --camera_position_W -0.5 -0.6 0.7 --depth_noise_m 0.002 \
  --outlier_fraction 0.01 --seed 2
