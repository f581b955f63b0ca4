#!/usr/bin/env bash
# The paper's KITTI protocol (RE < 5 deg, TE < 0.6 m, 30 cm voxels, pairs at least 10 m apart) on
# synthetic streets never trained or calibrated on (seed 9001: 4 city blocks driven twice by an
# HDL-64E, 100 pairs 10-30 m apart, 30 % of them revisits in the other direction) and on the real
# Velodyne HDL-32E pair, every source moved before its features; DGR with the outdoor preset
# against the same pipeline with ground-truth weights, PCL's SampleConsensusPrerejective and
# Open3D's RANSAC (1M) and FGR. Then the wall time from files on 2 threads (start-up included for
# pcl_dgr_register), one problem at a time, and recall by distance and by revisit.
#
# Usage: scripts/benchmark_outdoor.sh [BUILD_DIR] [OUT_DIR] [DATA_DIR]   (about 20 min on 2 cores)
# Open3D's methods need the build configured with libopen3d-dev (scripts/install_deps.sh --with-open3d).
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
out="${2:-benchmarks/results/outdoor}"
data="${3:-../shared/data}"
bench="$build/examples/pcl_dgr_benchmark"
synth="$build/examples/pcl_dgr_synth"
[ -x "$bench" ] && [ -x "$synth" ] || { echo "build pcl_dgr_benchmark and pcl_dgr_synth_tool in $build first" >&2; exit 2; }
streets="$build/benchmark_data/streets_s9001"
[ -f "$streets/pairs.txt" ] || "$synth" --streets --out "$streets" --seed 9001 --scenes 4 --pairs 100 --quiet
mkdir -p "$out"
methods=dgr,dgr_oracle,pcl_prerejective
if "$bench" --list-methods | grep -q '^o3d_ransac_1m$'; then methods="$methods,o3d_ransac_1m,o3d_fgr"; fi
common=(--preset outdoor --seed 0 --no-plots --quiet)

echo "== synthetic streets (100 pairs, moved before features)" >&2
"$bench" --pairs "$streets/pairs.txt" --rotations 1 --no-unrotated --methods "$methods" "${common[@]}" \
  --out "$out/streets" > /dev/null
echo "== real HDL-32E pair (unmoved and 8 motions)" >&2
"$bench" --pairs "$data/small_gicp_hdl32/pairs.txt" --rotations 8 --max-translation 20 --methods "$methods" \
  "${common[@]}" --out "$out/real_hdl32" > /dev/null
echo "== from files, 2 threads (first 20 street pairs)" >&2
files_methods=dgr_cli,dgr
if [[ "$methods" == *o3d_ransac_1m* ]]; then files_methods="$files_methods,o3d_ransac_1m"; fi
"$bench" --pairs "$streets/pairs.txt" --rotations 1 --no-unrotated --limit 20 --from-files --threads 2 \
  --methods "$files_methods" "${common[@]}" --out "$out/from_files" > /dev/null

/usr/bin/python3 - "$out" "$streets/distances.txt" <<'PY' | tee "$out/summary.md"
import csv, os, statistics, sys
out, distances = sys.argv[1], sys.argv[2]
dist = [l.split() for l in open(distances)]

def rows(name):
    return list(csv.DictReader(open(os.path.join(out, name, "results.csv"))))

def line(label, rs):
    right = sum(r["success"] == "1" for r in rs)
    conv = [r for r in rs if r["converged"] == "1"]
    wrong_conv = sum(r["success"] != "1" for r in conv)
    guided = sum(r.get("unguided", "0") == "0" and r.get("path", "") in ("dgr", "safeguard") for r in rs)
    t = statistics.median(float(r["time_s"]) for r in rs) if rs else 0.0
    print(f"| {label} | {len(rs)} | {100.0 * right / max(1, len(rs)):.1f} % | {len(conv)} | {wrong_conv} | {t:.3f} |")

for name, title in (("streets", "Synthetic streets, seed 9001 (KITTI protocol)"), ("real_hdl32", "Real HDL-32E pair")):
    print(f"### {title}\n")
    print("| method | problems | recall | converged | wrong, converged | median time excl. features (s) |")
    print("|---|---|---|---|---|---|")
    rs = rows(name)
    for m in dict.fromkeys(r["method"] for r in rs):
        line(m, [r for r in rs if r["method"] == m])
    print()

print("### DGR on the synthetic streets by distance and by revisit\n")
print("| pairs | problems | recall | converged | wrong, converged | median time excl. features (s) |")
print("|---|---|---|---|---|---|")
dgr = [r for r in rows("streets") if r["method"] == "dgr"]
assert len(dgr) == len(dist), "one dgr row per pair, in pairs.txt order"
for lo in (10, 15, 20, 25):
    line(f"{lo}-{lo + 5} m apart", [r for r, d in zip(dgr, dist) if lo <= float(d[0]) < lo + 5])
line("same direction", [r for r, d in zip(dgr, dist) if d[1] == "0"])
line("revisit (other direction)", [r for r, d in zip(dgr, dist) if d[1] == "1"])
paths = {}
for r in dgr:
    paths[r["path"]] = paths.get(r["path"], 0) + 1
print(f"\nPaths: {paths}; weighed by the network (guiding or deciding): "
      f"{sum(r['unguided'] == '0' and r['path'] != 'none' for r in dgr)} of {len(dgr)}.\n")

print("### From files, 2 threads (first 20 street pairs; wall time, reading included)\n")
print("| method | problems | recall | converged | wrong, converged | median wall time (s) |")
print("|---|---|---|---|---|---|")
rs = rows("from_files")
for m in dict.fromkeys(r["method"] for r in rs):
    line(m, [r for r in rs if r["method"] == m])
PY
