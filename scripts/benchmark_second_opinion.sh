#!/usr/bin/env bash
# The second opinion (DGRParameters::safeguard.second_opinion) off and on, on the same problems:
# synthetic rooms at 10-30 % overlap (seed 1357, with the oracle), rooms of seed 777 (10-90 %),
# the redkitchen pairs, synthetic objects, and synthetic streets (seed 9001, outdoor preset);
# every source moved before its features.
#
# Usage: scripts/benchmark_second_opinion.sh [BUILD_DIR] [OUT_DIR]   (about 8 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
out="${2:-benchmarks/results/second_opinion}"
bench="$build/examples/pcl_dgr_benchmark"
synth="$build/examples/pcl_dgr_synth"
data="${PCL_DGR_DATA_DIR:-../shared/data}"
[ -x "$bench" ] && [ -x "$synth" ] || { echo "build pcl_dgr_benchmark and pcl_dgr_synth_tool in $build first" >&2; exit 2; }
low="$build/low_overlap_data/rooms_s1357"
[ -f "$low/pairs.txt" ] || "$synth" --out "$low" --seed 1357 --scenes 24 --fragments-per-scene 14 --pairs 160 \
  --min-overlap 0.1 --max-overlap 0.3 --quiet
streets="$build/benchmark_data/streets_s9001"
[ -f "$streets/pairs.txt" ] || "$synth" --streets --out "$streets" --seed 9001 --scenes 4 --pairs 100 --quiet
scratch=$(scripts/scale_table_data.sh "$build")
mkdir -p "$out"
# Two jobs of one thread each: the poses do not depend on either.
common=(--jobs 2 --threads 1 --seed 0 --no-plots --quiet)
run() { # NAME METHODS INPUT...
  local name=$1 methods=$2; shift 2
  for variant in off on; do
    local alternatives=0
    [ "$variant" = on ] && alternatives=3
    echo "== $name, second opinion $variant" >&2
    "$bench" "$@" --methods "$methods" --set "safeguard.second_opinion.alternatives=$alternatives" "${common[@]}" \
      --out "$out/${name}_$variant" > /dev/null
  done
}
run low dgr,dgr_oracle --pairs "$low/pairs.txt" --overlaps "$low/overlaps.txt" --rotations 1 --no-unrotated --voxel 0.05
run rooms dgr --pairs "$scratch/rooms_s777/pairs.txt" --overlaps "$scratch/rooms_s777/overlaps.txt" --rotations 1 \
  --no-unrotated --voxel 0.05
run redkitchen dgr --pairs "$data/3dmatch/pairs.txt" --rotations 3 --voxel 0.05
run objects dgr --pairs "$scratch/objects_s777/pairs.txt" --rotations 1 --no-unrotated --te-threshold-voxels 6 --voxel auto
run streets dgr --pairs "$streets/pairs.txt" --rotations 1 --no-unrotated --preset outdoor
names="second opinion off,second opinion on (default)"
{
  echo "## Synthetic rooms at 10-30 % overlap (seed 1357, 160 pairs, moved)"
  echo
  /usr/bin/python3 scripts/summarize_low_overlap.py --names "$names" "$out/low_off" "$out/low_on"
  for set in rooms redkitchen objects streets; do
    echo
    echo "## $set"
    echo
    /usr/bin/python3 scripts/summarize_low_overlap.py --no-oracle --names "$names" "$out/${set}_off" "$out/${set}_on"
  done
} | tee "$out/results.md"
