#!/usr/bin/env bash
# Low overlap: the default pipeline against its oracle (the same FPFH correspondences with
# ground-truth weights) on synthetic rooms at 10-30 % overlap (seed 1357, never trained on), each
# source moved before features, with the support of the true pose and of the estimate per
# problem; then the ablation of compatibility consensus (compatibility_consensus=true) there, on
# the rooms of seed 777 (10-90 %), the redkitchen pairs and the synthetic objects.
#
# Usage: scripts/benchmark_low_overlap.sh [BUILD_DIR] [OUT_DIR]   (about 20 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
out="${2:-benchmarks/results/low_overlap}"
bench="$build/examples/pcl_dgr_benchmark"
synth="$build/examples/pcl_dgr_synth"
data="${PCL_DGR_DATA_DIR:-../shared/data}"
[ -x "$bench" ] && [ -x "$synth" ] || { echo "build pcl_dgr_benchmark and pcl_dgr_synth_tool in $build first" >&2; exit 2; }
low="$build/low_overlap_data/rooms_s1357"
[ -f "$low/pairs.txt" ] || "$synth" --out "$low" --seed 1357 --scenes 24 --fragments-per-scene 14 --pairs 160 \
  --min-overlap 0.1 --max-overlap 0.3 --quiet
scratch=$(scripts/scale_table_data.sh "$build")
rooms="$scratch/rooms_s777"
objects="$scratch/objects_s777"
mkdir -p "$out"
common=(--jobs 1 --threads 1 --seed 0 --no-plots)
run() { # NAME METHODS SETTINGS INPUT...
  local name=$1 methods=$2 settings=$3; shift 3
  echo "== $name" >&2
  "$bench" "$@" --methods "$methods" ${settings:+--set "$settings"} "${common[@]}" --out "$out/$name" > /dev/null
}
for variant in default compatibility; do
  settings=""
  [ "$variant" = compatibility ] && settings="safeguard.compatibility.enabled=true"
  run "low_$variant" dgr,dgr_oracle "$settings" --pairs "$low/pairs.txt" --overlaps "$low/overlaps.txt" --rotations 1 --no-unrotated --voxel 0.05
  run "rooms_$variant" dgr "$settings" --pairs "$rooms/pairs.txt" --overlaps "$rooms/overlaps.txt" --rotations 1 --no-unrotated --voxel 0.05
  run "redkitchen_$variant" dgr "$settings" --pairs "$data/3dmatch/pairs.txt" --rotations 3 --voxel 0.05
  run "objects_$variant" dgr "$settings" --pairs "$objects/pairs.txt" --rotations 1 --no-unrotated --te-threshold-voxels 6 --voxel auto
done
{
  echo "## Synthetic rooms at 10-30 % overlap (seed 1357, 160 pairs, moved)"
  echo
  /usr/bin/python3 scripts/summarize_low_overlap.py "$out/low_default" "$out/low_compatibility"
  for set in rooms redkitchen objects; do
    echo
    echo "## $set: compatibility consensus off and on"
    echo
    /usr/bin/python3 scripts/summarize_low_overlap.py --no-oracle "$out/${set}_default" "$out/${set}_compatibility"
  done
} | tee "$out/results.md"
