#!/usr/bin/env bash
# Reproduces the shipped default inlier model, models/default_inlier_model.pdgr, from nothing but the
# synthetic scene generator: 2000 synthetic indoor pairs (100 rooms, overlap 10-90 %), the small
# network, SGD with the reference's momentum and weight decay, 40 epochs of 100 steps of 4 pairs.
# Validation (never trained on): 120 held-out synthetic pairs from other rooms, and the redkitchen
# 3DMatch pairs with 3 seeded rotations each (a real room the model has never seen).
# Measured: about 35 minutes on 2 cores (docs/training.md).
# Then scripts/train_default_model.sh's second stage, --every-scale, fine-tunes that model on rooms
# and synthetic objects at the voxel read off each pair (the shipped model since the every-scale
# work): 800 room pairs (40 rooms of seed 1) and 1600 object pairs (200 objects of seed 11), 15
# epochs of 100 steps of 4 pairs at lr 0.005 (6.5 minutes of training; the data about 12 more).
#
# Usage: scripts/train_default_model.sh [--every-scale] [BUILD_DIR] [OUT_DIR] [DATA_DIR]
#   --every-scale  only the second stage, from models/default_inlier_model.pdgr as the first stage
#                  left it (git show 543ed58:models/default_inlier_model.pdgr)
#   BUILD_DIR  a configured build tree (default: build); pcl_dgr_train is built there
#   OUT_DIR    where model.pdgr, checkpoints and training_log.csv go (default: BUILD_DIR/default_model)
#   DATA_DIR   the shared data folder (default: ../shared/data), for the redkitchen validation pairs
# Then: cp OUT_DIR/model.pdgr models/default_inlier_model.pdgr and re-run cmake to embed it.
set -euo pipefail
cd "$(dirname "$0")/.."
every_scale=0
if [ "${1:-}" = "--every-scale" ]; then every_scale=1; shift; fi
build="${1:-build}"
out="${2:-$build/default_model}"
data="${3:-../shared/data}"
[ -f "$build/CMakeCache.txt" ] || cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release
cmake --build "$build" --target pcl_dgr_train pcl_dgr_synth_tool -j"$(nproc)"
mkdir -p "$out"
if [ "$every_scale" = 1 ]; then
  base="$out/first_stage.pdgr"
  [ -f "$base" ] || git show 543ed58:models/default_inlier_model.pdgr > "$base"
  rooms="$out/rooms_seed1_40"
  [ -f "$rooms/pairs.txt" ] || "$build/examples/pcl_dgr_synth" --out "$rooms" --seed 1 --scenes 40 --pairs 800 --quiet
  objects="$out/objects_seed11"
  [ -f "$objects/pairs.txt" ] ||
    "$build/examples/pcl_dgr_synth" --objects --out "$objects" --seed 11 --scenes 200 --pairs 1600 --min-overlap 0.2 --quiet
  validation_objects="$out/objects_seed1001"
  [ -f "$validation_objects/pairs.txt" ] ||
    "$build/examples/pcl_dgr_synth" --objects --out "$validation_objects" --seed 1001 --scenes 20 --pairs 100 --min-overlap 0.2 --quiet
  start=$(date +%s)
  "$build/examples/pcl_dgr_train" --out "$out/every_scale" --init "$base" \
    --pairs "$rooms/pairs.txt" --pairs "$objects/pairs.txt" --pairs-scale auto \
    --validation-pairs "$data/3dmatch/pairs.txt" --validation-pairs "$validation_objects/pairs.txt" --validation-rotations 1 \
    --preset small --optimizer sgd --lr 0.005 --lr-decay 0.97 --epochs 15 --steps-per-epoch 100 --batch 4 \
    --max-correspondences 6000 --bn-recalibration 200 --voxel 0.05 --seed 0
  echo "fine-tuned in $(( ($(date +%s) - start) / 60 )) min: $out/every_scale/model.pdgr"
  exit 0
fi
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
