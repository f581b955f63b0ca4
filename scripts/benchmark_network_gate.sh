#!/usr/bin/env bash
# How far beyond its training clouds (35-50 voxels across) the network still pays: the synthetic
# rooms of seed 777 (never trained on) at finer and finer voxels, so that they span 35 to 117
# voxels, with the network (its gate opened) and without it (the safeguard unguided), coarse to
# fine off so that the pose is found at the voxel named. Chooses DGRParameters::weighting.network_max_voxels_across.
#
# Usage: scripts/benchmark_network_gate.sh [BUILD_DIR] [OUT_DIR]   (about 25 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
out="${2:-benchmarks/results/network_gate}"
bench="$build/examples/pcl_dgr_benchmark"
synth="$build/examples/pcl_dgr_synth"
[ -x "$bench" ] && [ -x "$synth" ] || { echo "build pcl_dgr_benchmark and pcl_dgr_synth_tool in $build first" >&2; exit 2; }
rooms="$(scripts/scale_table_data.sh "$build")/rooms_s777"
mkdir -p "$out"
common=(--pairs "$rooms/pairs.txt" --rotations 1 --no-unrotated --te-threshold-voxels 6 --methods dgr --jobs 2
        --threads 1 --seed 0 --no-plots)
for v in 0.05 0.035 0.025 0.02 0.015; do
  echo "== network, $v m" >&2
  "$bench" "${common[@]}" --voxel "$v" --set front_end.coarse_to_fine=false,weighting.network_max_voxels_across=1000 \
    --out "$out/network_$v" > /dev/null
done
for v in 0.025 0.015; do
  echo "== unguided, $v m" >&2
  "$bench" "${common[@]}" --voxel "$v" --set front_end.coarse_to_fine=false,weighting.network_min_voxels_across=0,weighting.network_max_voxels_across=1 \
    --out "$out/unguided_$v" > /dev/null
done
/usr/bin/python3 - "$out" <<'PY' | tee "$out/results.md"
import csv, os, statistics, sys
out = sys.argv[1]
print("| run | problems | voxels across (median) | recall | DGR-decided | median time (s) |")
print("|---|---|---|---|---|---|")
runs = [n for n in os.listdir(out) if n.split("_")[0] in ("network", "unguided")]
for name in sorted(runs, key=lambda n: (n.split("_")[0] != "network", -float(n.split("_")[1]))):
    path = os.path.join(out, name, "results.csv")
    if not os.path.isfile(path):
        continue
    rows = [r for r in csv.DictReader(open(path)) if r["method"] == "dgr"]
    right = sum(r["success"] == "1" for r in rows)
    print("| %s | %d | %.0f | %.1f %% | %d | %.2f |" % (
        name.replace("_", " at ") + " m", len(rows), statistics.median(float(r["voxels_across"]) for r in rows),
        100.0 * right / len(rows), sum(r["path"] == "dgr" for r in rows),
        statistics.median(float(r["total_time_s"]) for r in rows)))
PY
