#!/usr/bin/env bash
# Loop closure for LiDAR mapping: DGRMultiwayRegistration over synthetic drives never trained or
# calibrated on (seed 9101: 3 city blocks, each driven around twice by an HDL-64E, the second lap
# reversed in the other lane, a keyframe every 8 m), the drifting odometry given as certain edges
# (as given, or refined by registering its pairs too), loop candidates from the odometry's estimate
# or from the mean FPFH, and DGR alone with no odometry. Reports the ATE (RMSE of the keyframe positions after a rigid alignment), the KITTI
# rule (5 deg / 0.6 m) on every ground-truth pair within 15 m and on every registered edge, and
# the time from files on 2 threads.
#
# Usage: scripts/benchmark_loop_closure.sh [BUILD_DIR] [OUT_DIR]   (about 13 min on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
out="${2:-benchmarks/results/loop_closure}"
bench="$build/examples/pcl_dgr_multiway_benchmark"
synth="$build/examples/pcl_dgr_synth"
[ -x "$bench" ] && [ -x "$synth" ] || { echo "build pcl_dgr_multiway_benchmark and pcl_dgr_synth_tool in $build first" >&2; exit 2; }
drives="$build/benchmark_data/drives_s9101"
[ -f "$drives/scene_002/odometry.log" ] ||
  "$synth" --streets --sequence --out "$drives" --seed 9101 --scenes 3 --scan-spacing 8 --quiet
scenes=(--scene "$drives/scene_000" --scene "$drives/scene_001" --scene "$drives/scene_002")
common=(--preset outdoor --success kitti --threads 2 --seed 0 --quiet)
mkdir -p "$out"

echo "== odometry given, 3 candidates per keyframe from its estimate (within 30 m)" >&2
"$bench" "${scenes[@]}" "${common[@]}" --odometry --window 1 --loop-candidates 0 --odometry-candidates 3 \
  --methods odometry,dgr_multiway,dgr_least_squares --out "$out/odometry_candidates" > /dev/null
echo "== the same, odometry refined: its pairs registered too, the odometry at a tenth of its weight" >&2
"$bench" "${scenes[@]}" "${common[@]}" --odometry --refine-odometry --window 1 --loop-candidates 0 \
  --odometry-candidates 3 --methods dgr_multiway,dgr_least_squares --out "$out/refined_odometry" > /dev/null
echo "== odometry given, 6 candidates per keyframe by mean FPFH" >&2
"$bench" "${scenes[@]}" "${common[@]}" --odometry --window 1 --loop-candidates 6 --odometry-candidates 0 \
  --methods dgr_multiway --out "$out/descriptor_candidates" > /dev/null
echo "== no odometry: DGR registers the neighbours (window 3) and 6 mean-FPFH candidates" >&2
"$bench" "${scenes[@]}" "${common[@]}" --window 3 --loop-candidates 6 \
  --methods dgr_multiway,dgr_least_squares --out "$out/no_odometry" > /dev/null

/usr/bin/python3 - "$out" "$drives" <<'PY' | tee "$out/summary.md"
import csv, os, sys
out, drives = sys.argv[1], sys.argv[2]
print("| setting | method | scene | keyframes | ATE RMSE (m) | ATE max (m) | gt pairs right (5 deg / 0.6 m) "
      "| registered | registered right / wrong | wrong kept | time (s) |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for setting in ("odometry_candidates", "refined_odometry", "descriptor_candidates", "no_odometry"):
    for r in csv.DictReader(open(os.path.join(out, setting, "results.csv"))):
        print(f"| {setting} | {r['method']} | {r['scene']} | {r['fragments']} | {float(r['ate_rmse_m']):.3f} | "
              f"{float(r['ate_max_m']):.3f} | {r['gt_success']}/{r['gt_pairs']} | {r['pairs_registered']} | "
              f"{r['registered_right']} / {r['registered_wrong']} | {r['kept_wrong']} | {float(r['seconds']):.1f} |")
# How many revisits (ground-truth pairs across the laps) each candidate policy registered.
print()
print("| setting | scene | revisits (gt pairs across laps) | registered | registered right and kept |")
print("|---|---|---|---|---|")
for setting in ("odometry_candidates", "refined_odometry", "descriptor_candidates", "no_odometry"):
    for scene in sorted(os.listdir(drives)):
        edges = os.path.join(out, setting, scene + "_edges.csv")
        if not os.path.exists(edges):
            continue
        rev = {(int(a), int(b)) for a, b, r in (l.split() for l in open(os.path.join(drives, scene, "revisits.txt")))
               if r == "1"}
        reg, good = set(), set()
        for e in csv.DictReader(open(edges)):
            key = (int(e["i"]), int(e["j"]))
            if e["registered"] == "1" and key in rev:
                reg.add(key)
                if e["kept"] == "1" and float(e["re_deg"]) < 5 and float(e["te_m"]) < 0.6:
                    good.add(key)
        print(f"| {setting} | {scene} | {len(rev)} | {len(reg)} | {len(good)} |")
PY
