#!/usr/bin/env bash
# Descriptors side by side: FPFH against the shipped FCGF on the redkitchen pairs of the 3DMatch
# and 3DLoMatch gt.logs (the fragments we have), the redkitchen pair list, and synthetic rooms at
# 10-30 % overlap (seed 1357, never trained on); every source moved before voxels and features
# (unmoved + 1 seeded motion). Feature-match recall and inlier ratio at 10 cm / 5 %, time per cloud,
# and registration recall of the DGR pipeline with each descriptor.
#
# Usage: scripts/benchmark_features.sh [BUILD_DIR] [OUT_DIR]   (about 10 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
out="${2:-benchmarks/results/features}"
data="${PCL_DGR_DATA_DIR:-../shared/data}"
bench="$build/examples/pcl_dgr_feature_benchmark"
synth="$build/examples/pcl_dgr_synth"
[ -x "$bench" ] && [ -x "$synth" ] || { echo "build pcl_dgr_feature_benchmark and pcl_dgr_synth_tool in $build first" >&2; exit 2; }
low="$build/low_overlap_data/rooms_s1357"
[ -f "$low/pairs.txt" ] || "$synth" --out "$low" --seed 1357 --scenes 24 --fragments-per-scene 14 --pairs 160 \
  --min-overlap 0.1 --max-overlap 0.3 --quiet
kitchen="$data/3dmatch/fragments/7-scenes-redkitchen"
"$bench" --3dmatch "$kitchen" --gt-log "$data/3dmatch/benchmarks/3DMatch/7-scenes-redkitchen/gt.log" \
  --3dmatch "$kitchen" --gt-log "$data/3dmatch/benchmarks/3DLoMatch/7-scenes-redkitchen/gt.log" \
  --pairs "$data/3dmatch/pairs.txt" --pairs "$low/pairs.txt" \
  --rotations 1 --seed 0 --voxel 0.05 --quiet --out "$out"
