#!/usr/bin/env bash
# Calibrates DGRParameters::confidence.model for the shipped model on data of every scale the
# pipeline meets, none of it trained on and none of it evaluated on:
#   - synthetic rooms of seed 4242 (training: seed 1, its validation 1001, the benchmarks 777):
#     300 pairs of 30 rooms at 10-90 % overlap and 60 pairs of fragments of two different rooms;
#   - synthetic objects of seed 4242 (training: seed 11): 240 pairs of 40 objects at 20-95 %
#     overlap and 40 pairs of views of two different objects;
#   - synthetic objects in clutter of seed 4242 (pcl_dgr_synth --objects --clutter 4): 120 pairs of
#     a fused model of an object against a wider view of it on a table among 4 other objects, as
#     in PCL's alignment tutorial;
#   - the real Stanford bunny scans (25 pairs; ../shared/data/stanford_bunny), the real scans the
#     every-scale issue sets aside for calibration (everything of the redkitchen room stays for
#     evaluation).
# Each source is moved by one seeded motion before voxels and features, and also run unmoved. Every
# pair runs with no scale given (--voxel auto: the voxel DGRRegistration reads off the files), and a
# pose is right at RE < 15 deg and TE < 6 working voxels (3DMatch's 0.3 m at 5 cm) at every scale.
# Then the same problems again, for the out-of-domain model (ConfidenceModel::outOfDomainModel()):
# with the network off, and at coarser automatic voxels (12, 18 and 26 voxels across instead of 50);
# scripts/fit_confidence.py fits it on the rows without weights or below 30 voxels across.
# Paste the printed initialiser into ConfidenceModel::defaultModel()
# (pcl_dgr/src/core/registration_confidence.cpp), the second into outOfDomainModel(), and the threshold that
# scripts/choose_min_confidence.py prints (cross-validated on the same problems; 97 % right among
# converged at 10-50 % overlap, and 95 % for each kind of data) into DGRParameters::confidence.min_confidence.
#
# Usage: scripts/calibrate_confidence.sh [BUILD_DIR] [OUT_DIR] [DATA_DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
out="${2:-$build/confidence_calibration}"
data_dir="${3:-../shared/data}"
cmake --build "$build" --target pcl_dgr_synth_tool pcl_dgr_benchmark -j"$(nproc)"
rooms="$out/synthetic_seed4242"
if [ ! -f "$rooms/unrelated.txt" ]; then
  "$build/examples/pcl_dgr_synth" --out "$rooms" --seed 4242 --scenes 30 --pairs 300 --unrelated 60 --quiet
fi
objects="$out/objects_seed4242"
if [ ! -f "$objects/unrelated.txt" ]; then
  "$build/examples/pcl_dgr_synth" --objects --out "$objects" --seed 4242 --scenes 40 --pairs 240 --min-overlap 0.2 \
    --unrelated 40 --quiet
fi
clutter="$out/clutter_seed4242"
if [ ! -f "$clutter/pairs.txt" ]; then
  "$build/examples/pcl_dgr_synth" --objects --clutter 4 --out "$clutter" --seed 4242 --scenes 30 --pairs 120 --min-overlap 0.2 --quiet
fi
[ -f "$data_dir/stanford_bunny/pairs.txt" ] || { echo "no bunny scans at $data_dir/stanford_bunny" >&2; exit 2; }
"$build/examples/pcl_dgr_benchmark" --pairs "$rooms/pairs.txt" --pairs "$rooms/unrelated.txt" --overlaps "$rooms/overlaps.txt" \
  --pairs "$objects/pairs.txt" --pairs "$objects/unrelated.txt" --overlaps "$objects/overlaps.txt" \
  --pairs "$clutter/pairs.txt" --overlaps "$clutter/overlaps.txt" \
  --pairs "$data_dir/stanford_bunny/pairs.txt" \
  --voxel auto --te-threshold-voxels 6 --rotations 1 --seed 4242 --methods dgr --jobs 2 --threads 1 \
  --set confidence.min_confidence=0 --fit-confidence "$out/confidence_model.txt" --out "$out/benchmark" --no-plots
cat "$out/confidence_model.txt"
# Each pair is one unmoved and one moved problem, in the order of the --pairs above.
problems() { echo $(( 2 * $(cat "$@" | grep -cv '^[[:space:]]*\(#\|$\)') )); }
/usr/bin/python3 scripts/choose_min_confidence.py "$out/benchmark/results.csv" \
  --kind "rooms:$(problems "$rooms/pairs.txt" "$rooms/unrelated.txt")" \
  --kind "objects:$(problems "$objects/pairs.txt" "$objects/unrelated.txt")" \
  --kind "clutter:$(problems "$clutter/pairs.txt")" --kind "bunny:$(problems "$data_dir/stanford_bunny/pairs.txt")"

# The out-of-domain model, on the same problems in the same order.
runs=()
for run in unweighted across_12 across_18 across_26; do
  case $run in
  unweighted) settings="weighting.network_min_voxels_across=0,weighting.network_max_voxels_across=0.5" ;;
  *) settings="front_end.automatic_voxels_across=${run#across_}" ;;
  esac
  if [ ! -f "$out/out_of_domain_$run/results.csv" ]; then
    "$build/examples/pcl_dgr_benchmark" --pairs "$rooms/pairs.txt" --pairs "$rooms/unrelated.txt" --overlaps "$rooms/overlaps.txt" \
      --pairs "$objects/pairs.txt" --pairs "$objects/unrelated.txt" --overlaps "$objects/overlaps.txt" \
      --pairs "$clutter/pairs.txt" --overlaps "$clutter/overlaps.txt" \
      --pairs "$data_dir/stanford_bunny/pairs.txt" \
      --voxel auto --te-threshold-voxels 6 --rotations 1 --seed 4242 --methods dgr --jobs 2 --threads 1 \
      --set "confidence.min_confidence=0,$settings" --out "$out/out_of_domain_$run" --no-plots --quiet
  fi
  runs+=("$out/out_of_domain_$run/results.csv")
done
/usr/bin/python3 scripts/fit_confidence.py "${runs[@]}" \
  --kind "rooms:$(problems "$rooms/pairs.txt" "$rooms/unrelated.txt")" \
  --kind "objects:$(problems "$objects/pairs.txt" "$objects/unrelated.txt")" \
  --kind "clutter:$(problems "$clutter/pairs.txt")" --kind "bunny:$(problems "$data_dir/stanford_bunny/pairs.txt")"
