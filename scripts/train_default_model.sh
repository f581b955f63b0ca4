#!/usr/bin/env bash
# Reproduces the shipped default inlier model, models/default_inlier_model.pdgr, from nothing but the
# synthetic scene generator: 2000 synthetic indoor pairs (100 rooms, overlap 10-90 %), the small
# network, SGD with the reference's momentum and weight decay, 40 epochs of 100 steps of 4 pairs.
# Validation (never trained on): 120 held-out synthetic pairs from other rooms, and the redkitchen
# 3DMatch pairs with 3 seeded rotations each (a real room the model has never seen).
# Measured: about 35 minutes on 2 cores (README, "Training the default model").
#
# Usage: scripts/train_default_model.sh [BUILD_DIR] [OUT_DIR] [DATA_DIR]
#   BUILD_DIR  a configured build tree (default: build); pcl_dgr_train is built there
#   OUT_DIR    where model.pdgr, checkpoints and training_log.csv go (default: BUILD_DIR/default_model)
#   DATA_DIR   the shared data folder (default: ../shared/data), for the redkitchen validation pairs
# Then: cp OUT_DIR/model.pdgr models/default_inlier_model.pdgr and re-run cmake to embed it.
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
out="${2:-$build/default_model}"
data="${3:-../shared/data}"
[ -f "$build/CMakeCache.txt" ] || cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" --target pcl_dgr_train pcl_dgr_synth_tool -j"$(nproc)"
mkdir -p "$out"
# The training scenes are written once (about 15 minutes) and reused by later runs, whose front end
# may differ; the correspondence cache is stamped with the front end and rebuilt when it changes.
synthetic="$out/synthetic_seed1"
if [ ! -f "$synthetic/pairs.txt" ]; then
  "$build/examples/pcl_dgr_synth" --out "$synthetic" --seed 1 --scenes 100 --pairs 2000 --quiet
fi
validation=()
if [ -f "$data/3dmatch/pairs.txt" ]; then
  validation=(--validation-pairs "$data/3dmatch/pairs.txt" --validation-rotations 3)
else
  echo "note: $data/3dmatch/pairs.txt not found; training without the real validation pairs" >&2
fi
start=$(date +%s)
"$build/examples/pcl_dgr_train" --out "$out" \
  --pairs "$synthetic/pairs.txt" --synthetic-seed 1 \
  --cache "$out/training_correspondences.bin" \
  --validation-synthetic 120 --validation-cache "$out/validation_correspondences.bin" \
  "${validation[@]}" \
  --preset small --optimizer sgd --lr 0.02 --lr-decay 0.99 \
  --epochs 40 --steps-per-epoch 100 --batch 4 --max-correspondences 6000 \
  --bn-recalibration 200 --voxel 0.05 --seed 0
echo "trained in $(( ($(date +%s) - start) / 60 )) min: $out/model.pdgr"
