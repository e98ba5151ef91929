#!/usr/bin/env bash
# Regenerates data/scenes/ with the project's own renderer. Usage: tools/make_sample_data.sh BUILD_DIR
set -euo pipefail
build=${1:-build}
root=$(cd "$(dirname "$0")/.." && pwd)
"$build/bin/vhgrasp-synth" --out "$root/data/scenes/tabletop_box_cylinder.pcd" --width 320 --height 240 \
  --fx 262.5 --fy 262.5 --cx 159.5 --cy 119.5 --depth_noise_m 0.002 --outlier_fraction 0.01 --seed 1
"$build/bin/vhgrasp-synth" --out "$root/data/scenes/tabletop_box_cylinder_side.pcd" --width 320 --height 240 \
  --fx 262.5 --fy 262.5 --cx 159.5 --cy 119.5 --camera_position_S -0.5 -0.6 0.7 --depth_noise_m 0.002 \
  --outlier_fraction 0.01 --seed 2
# Procedural objects (data/objects/) and simulated head-camera scenes of two of them with two touches each.
rm -f "$root"/data/objects/*.ply "$root/data/objects/manifest.json"
"$build/bin/vhgrasp-objects" --count 6 --seed 6 --max_faces 3000 \
  --kinds box,flat_box,cylinder,bottle,mug,spray_bottle,drill,superquadric --out "$root/data/objects"
for object in bottle_000 drill_001; do
  "$build/bin/vhgrasp-sim" "$root/data/objects/$object.ply" --touches 2 --seed 1 \
    --out "$root/data/scenes/sim_$object.pcd" --contacts "$root/data/scenes/sim_${object}_touches.csv" \
    --truth "$root/data/scenes/sim_${object}_truth.json" >/dev/null
done
