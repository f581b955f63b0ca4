#!/usr/bin/env bash
# Calibrates DGRParameters::confidence_model for the shipped model: generates synthetic pairs of 30
# rooms that neither training (seed 1), its validation (seed 1001) nor the benchmark (seed 777) use,
# 300 pairs at 10-90 % overlap and 60 pairs of fragments of two different rooms, runs the default
# pipeline on them (each source under one seeded motion, applied before voxels and features, and
# unmoved) and fits the logistic model to right/wrong poses. Paste the printed initialiser into
# ConfidenceModel::defaultModel() (pcl_dgr/src/core/registration_confidence.cpp), and the threshold
# that scripts/choose_min_confidence.py prints (cross-validated on the same problems) into
# DGRParameters::min_confidence.
#
# Usage: scripts/calibrate_confidence.sh [BUILD_DIR] [OUT_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
out="${2:-$build/confidence_calibration}"
cmake --build "$build" --target pcl_dgr_synth_tool pcl_dgr_benchmark -j"$(nproc)"
data="$out/synthetic_seed4242"
if [ ! -f "$data/unrelated.txt" ]; then
  "$build/examples/pcl_dgr_synth" --out "$data" --seed 4242 --scenes 30 --pairs 300 --unrelated 60 --quiet
fi
"$build/examples/pcl_dgr_benchmark" --pairs "$data/pairs.txt" --pairs "$data/unrelated.txt" \
  --overlaps "$data/overlaps.txt" --rotations 1 --seed 4242 --methods dgr --jobs 2 --threads 1 \
  --set min_confidence=0 --fit-confidence "$out/confidence_model.txt" --out "$out/benchmark" --no-plots
cat "$out/confidence_model.txt"
scripts/choose_min_confidence.py "$out/benchmark/results.csv"
