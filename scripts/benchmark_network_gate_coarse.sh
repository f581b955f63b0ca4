#!/usr/bin/env bash
# The lower end of the network's gate: how few voxels across the network still pays. Synthetic
# objects and rooms of seed 4242 (the confidence calibration seed: never trained on and not in the
# scale table), each source moved before voxels and features, at coarser and coarser voxels so that
# the smaller cloud spans 8-50 voxels (objects: the automatic voxel at fewer voxels across; rooms:
# fixed voxels), with the network (its gate opened) and without it (the safeguard unguided), coarse
# to fine off. Chooses DGRParameters::weighting.network_min_voxels_across.
#
# Usage: scripts/benchmark_network_gate_coarse.sh [BUILD_DIR] [OUT_DIR]   (about 2 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
out="${2:-benchmarks/results/network_gate_coarse}"
bench="$build/examples/pcl_dgr_benchmark"
synth="$build/examples/pcl_dgr_synth"
[ -x "$bench" ] && [ -x "$synth" ] || { echo "build pcl_dgr_benchmark and pcl_dgr_synth_tool in $build first" >&2; exit 2; }
objects="$build/gate_data/objects_s4242"
rooms="$build/gate_data/rooms_s4242"
[ -f "$objects/pairs.txt" ] || "$synth" --objects --out "$objects" --seed 4242 --scenes 20 --pairs 60 --min-overlap 0.2 --quiet
[ -f "$rooms/pairs.txt" ] || "$synth" --out "$rooms" --seed 4242 --scenes 6 --pairs 60 --quiet
mkdir -p "$out"
common=(--rotations 1 --no-unrotated --te-threshold-voxels 6 --methods dgr --jobs 2 --threads 1 --seed 0 --no-plots --quiet)
open="front_end.coarse_to_fine=false,weighting.network_min_voxels_across=0,weighting.network_max_voxels_across=1000"
closed="front_end.coarse_to_fine=false,weighting.network_min_voxels_across=0,weighting.network_max_voxels_across=0.5"
for across in 50 20 14 11 8; do
  for gate in network unguided; do
    settings=$open; [ $gate = unguided ] && settings=$closed
    echo "== objects, $gate, $across voxels across" >&2
    "$bench" --pairs "$objects/pairs.txt" "${common[@]}" --voxel auto --set "$settings,front_end.automatic_voxels_across=$across" \
      --out "$out/objects_${gate}_$across" > /dev/null
  done
done
for v in 0.1 0.15 0.2; do
  for gate in network unguided; do
    settings=$open; [ $gate = unguided ] && settings=$closed
    echo "== rooms, $gate, $v m" >&2
    "$bench" --pairs "$rooms/pairs.txt" "${common[@]}" --voxel "$v" --set "$settings" --out "$out/rooms_${gate}_$v" > /dev/null
  done
done
/usr/bin/python3 - "$out" <<'PY' | tee "$out/results.md"
import csv, os, statistics, sys
out = sys.argv[1]
print("| data | gate | problems | voxels across (median) | recall | RE of the right (median, deg) | wrong, converged | right, not converged | DGR / guided / unguided | median time (s) |")
print("|---|---|---|---|---|---|---|---|---|---|")
runs = [n for n in os.listdir(out) if os.path.isfile(os.path.join(out, n, "results.csv"))]
def key(n):
    kind, gate, level = n.split("_")
    return (kind, float(level) if kind == "rooms" else -float(level), gate != "network")
for name in sorted(runs, key=key):
    kind, gate, level = name.split("_")
    rows = [r for r in csv.DictReader(open(os.path.join(out, name, "results.csv"))) if r["method"] == "dgr"]
    right = [r for r in rows if r["success"] == "1"]
    conv = lambda r: r["converged"] == "1"
    paths = (sum(r["path"] == "dgr" for r in rows), sum(r["path"] == "safeguard" and r["unguided"] == "0" for r in rows),
             sum(r["path"] == "safeguard" and r["unguided"] == "1" for r in rows))
    print("| %s | %s | %d | %.0f | %.1f %% | %s | %d | %d | %d / %d / %d | %.3f |" % (
        kind + (" at %s m" % level if kind == "rooms" else ""), gate, len(rows),
        statistics.median(float(r["voxels_across"]) for r in rows), 100.0 * len(right) / len(rows),
        "%.2f" % statistics.median(float(r["re_deg"]) for r in right) if right else "-",
        sum(conv(r) and r["success"] == "0" for r in rows), sum(not conv(r) for r in right), *paths,
        statistics.median(float(r["total_time_s"]) for r in rows)))
PY
