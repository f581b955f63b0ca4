#!/usr/bin/env bash
# Whether hasConverged() tells the truth where the network does not weigh the correspondences or
# the clouds are coarse: the evaluation sets of the scale table (real redkitchen, tutorial and
# Velodyne pairs; synthetic objects, clutter and rooms of seed 777; none calibrated on) with the
# network off, and at automatic voxels 12, 18 and 26 voxels across instead of 50, each with the
# out-of-domain confidence model (the default) and with the network's model in its place (the
# behaviour before it: --set confidence.out_of_domain_model=network).
#
# Usage: scripts/benchmark_confidence_domain.sh [BUILD_DIR] [OUT_DIR] [DATA_DIR]   (about 10 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
out="${2:-benchmarks/results/confidence_domain}"
data="${3:-../shared/data}"
bench="$build/examples/pcl_dgr_benchmark"
synth="$build/examples/pcl_dgr_synth"
[ -x "$bench" ] && [ -x "$synth" ] || { echo "build pcl_dgr_benchmark and pcl_dgr_synth_tool in $build first" >&2; exit 2; }
scratch=$(scripts/scale_table_data.sh "$build")
mkdir -p "$out"
declare -A sets=(
  [redkitchen]="--pairs $data/3dmatch/pairs.txt --rotations 3 --te-threshold-voxels 6"
  [pcl_tutorial]="--pairs $data/pcl_tutorial/pairs.txt --rotations 7 --te-threshold-voxels 6"
  [velodyne]="--pairs $data/small_gicp_hdl32/pairs.txt --rotations 7 --re-threshold 5 --te-threshold 0.6"
  [objects]="--pairs $scratch/objects_s777/pairs.txt --rotations 1 --no-unrotated --te-threshold-voxels 6"
  [clutter]="--pairs $scratch/clutter_s777/pairs.txt --rotations 1 --no-unrotated --te-threshold-voxels 6"
  [rooms]="--pairs $scratch/rooms_s777/pairs.txt --rotations 1 --no-unrotated --te-threshold-voxels 6"
)
for name in redkitchen pcl_tutorial velodyne objects clutter rooms; do
  for run in unweighted across_12 across_18 across_26; do
    case $run in
    unweighted) settings="weighting.network_min_voxels_across=0,weighting.network_max_voxels_across=0.5" ;;
    *) settings="front_end.automatic_voxels_across=${run#across_}" ;;
    esac
    for model in out_of_domain network; do
      dir="$out/$name/${run}_$model"
      [ -f "$dir/results.csv" ] && continue
      echo "== $name, $run, $model model" >&2
      # shellcheck disable=SC2086
      "$bench" ${sets[$name]} --voxel auto --methods dgr --jobs 2 --threads 1 --seed 0 --no-plots --quiet \
        --set "$settings,confidence.out_of_domain_model=$model" --out "$dir" > /dev/null
    done
  done
done
/usr/bin/python3 - "$out" <<'PY' | tee "$out/results.md"
import csv, os, statistics, sys
out = sys.argv[1]
print("| data | run | problems | voxels across (median) | recall | out-of-domain model: wrong, converged | right, converged | network model: wrong, converged | right, converged |")
print("|---|---|---|---|---|---|---|---|---|")
total = {"ood": [0, 0], "net": [0, 0], "right": 0, "problems": 0}
for name in ["redkitchen", "pcl_tutorial", "velodyne", "objects", "clutter", "rooms"]:
    for run in ["unweighted", "across_26", "across_18", "across_12"]:
        cells = []
        for model in ["out_of_domain", "network"]:
            path = os.path.join(out, name, "%s_%s" % (run, model), "results.csv")
            rows = [r for r in csv.DictReader(open(path)) if r["method"] == "dgr"]
            wrong = sum(r["converged"] == "1" and r["success"] == "0" for r in rows)
            right = sum(r["converged"] == "1" and r["success"] == "1" for r in rows)
            cells.append((rows, wrong, right))
            key = "ood" if model == "out_of_domain" else "net"
            total[key][0] += wrong; total[key][1] += right
        rows = cells[0][0]
        recall = sum(r["success"] == "1" for r in rows)
        total["right"] += recall; total["problems"] += len(rows)
        print("| %s | %s | %d | %.0f | %.1f %% | %d | %d of %d | %d | %d of %d |" % (
            name, run.replace("_", " "), len(rows), statistics.median(float(r["voxels_across"]) for r in rows),
            100.0 * recall / len(rows), cells[0][1], cells[0][2], recall, cells[1][1], cells[1][2], recall))
print("| all | | %d | | %.1f %% | %d | %d of %d | %d | %d of %d |" % (
    total["problems"], 100.0 * total["right"] / total["problems"], total["ood"][0], total["ood"][1], total["right"],
    total["net"][0], total["net"][1], total["right"]))
PY
