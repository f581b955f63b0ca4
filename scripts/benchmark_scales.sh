#!/usr/bin/env bash
# The scale table: every dataset from objects at millimetres to a street at decimetres, each run
# with NO scale option (pcl_dgr_benchmark --voxel auto: each pair at the voxel DGRRegistration
# reads off its two files, and every peer at that voxel with its settings scaled to it), against
# PCL's SampleConsensusPrerejective and Open3D RANSAC (1M); then pcl_dgr_register from the files
# with no option at all (start-up included). Sources are moved before voxels and features.
# Success: RE < 15 deg and TE < 6 working voxels (3DMatch's 15 deg / 0.3 m at 5 cm) everywhere but
# the Velodyne pair, which uses KITTI's 5 deg / 0.6 m.
#
# Usage: scripts/benchmark_scales.sh [BUILD_DIR] [OUT_DIR] [DATA_DIR]
# Writes OUT_DIR/<dataset>/{results.md,results.csv}, OUT_DIR/<dataset>_cli/... and OUT_DIR/results.md.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
out="${2:-benchmarks/results/scales}"
data="${3:-../shared/data}"
bench="$build/examples/pcl_dgr_benchmark"
synth="$build/examples/pcl_dgr_synth"
[ -x "$bench" ] && [ -x "$synth" ] || { echo "build pcl_dgr_benchmark and pcl_dgr_synth_tool in $build first" >&2; exit 2; }
[ -d "$data/stanford_bunny" ] || { echo "no data at $data" >&2; exit 2; }
mkdir -p "$out"
scratch=$(scripts/scale_table_data.sh "$build")

methods="dgr,pcl_prerejective,o3d_ransac_1m"
common=(--voxel auto --methods "$methods" --jobs 2 --threads 1 --seed 0 --no-plots)
run() { # name, then the inputs and criteria
  local name="$1"; shift
  echo "== $name" >&2
  "$bench" "$@" "${common[@]}" --out "$out/$name" > /dev/null
  "$bench" "$@" --voxel auto --from-files --methods dgr_cli --threads 2 --seed 0 --no-plots --out "$out/${name}_cli" > /dev/null
}
objects=(--te-threshold-voxels 6)
run bunny --pairs "$data/stanford_bunny/pairs.txt" --rotations 2 "${objects[@]}"
run pcl_tutorial --pairs "$data/pcl_tutorial/pairs.txt" --rotations 7 "${objects[@]}"
run redkitchen --pairs "$data/3dmatch/pairs.txt" --rotations 3 "${objects[@]}"
run synthetic_objects --pairs "$scratch/objects_s777/pairs.txt" --rotations 1 --no-unrotated "${objects[@]}"
run synthetic_clutter --pairs "$scratch/clutter_s777/pairs.txt" --rotations 1 --no-unrotated "${objects[@]}"
run synthetic_rooms --pairs "$scratch/rooms_s777/pairs.txt" --rotations 1 --no-unrotated "${objects[@]}"
run velodyne --pairs "$data/small_gicp_hdl32/pairs.txt" --rotations 7 --re-threshold 5 --te-threshold 0.6
scripts/summarize_scales.py "$out" bunny pcl_tutorial redkitchen synthetic_objects synthetic_clutter synthetic_rooms velodyne | tee "$out/results.md"
