#!/usr/bin/env bash
# Trains the shipped FCGF descriptor network from nothing: synthetic rooms (seed 21, never used
# for evaluation), then hardest-contrastive training at 5 cm with whole-sphere rotations of both
# clouds every step, validated on the redkitchen pairs (never trained on). About 70 min on 2 cores;
# the same seed and thread count give the same model bytes.
#
# Usage: scripts/train_fcgf_model.sh [BUILD_DIR] [OUT_DIR] [DATA_DIR]
# Then: cp OUT_DIR/fcgf/model.pdgr models/default_fcgf_model.pdgr and rebuild (it is embedded).
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
out="${2:-$build/fcgf_model}"
data="${3:-../shared/data}"
[ -f "$build/CMakeCache.txt" ] || cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" --target pcl_dgr_train pcl_dgr_synth_tool -j"$(nproc)"
mkdir -p "$out"
rooms="$out/rooms_s21"
[ -f "$rooms/pairs.txt" ] ||
  "$build/examples/pcl_dgr_synth" --out "$rooms" --seed 21 --scenes 40 --pairs 480 --min-overlap 0.3 \
    --max-points 60000 --quiet
validation=()
[ -f "$data/3dmatch/pairs.txt" ] && validation=(--validation-pairs "$data/3dmatch/pairs.txt")
start=$(date +%s)
"$build/examples/pcl_dgr_train" --features fcgf --out "$out/fcgf" --pairs "$rooms/pairs.txt" "${validation[@]}" \
  --epochs 160 --steps-per-epoch 50 --batch 2 --bn-recalibration 20 --voxel 0.05 --seed 0 --quiet
echo "trained in $(( ($(date +%s) - start) / 60 )) min: $out/fcgf/model.pdgr"
