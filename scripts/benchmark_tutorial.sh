#!/usr/bin/env bash
# PCL's alignment tutorial pair (chef in rs1) with the tutorial's settings, SampleConsensusPrerejective
# against DGRRegistration in the same run: the same program (test/tutorial/tutorial_alignment.cpp)
# built once per aligner class, run alternately REPEATS times. Prints a Markdown table (median
# align() time, pose distance to the reference) and writes it to OUT/results.md.
# Usage: scripts/benchmark_tutorial.sh [BUILD_DIR (default build)] [REPEATS (default 5)] [OUT (default benchmarks/results/pcl_tutorial)]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
repeats=${2:-5}
out=${3:-benchmarks/results/pcl_tutorial}
data_dir=${PCL_DGR_DATA_DIR:-$(pwd)/../shared/data}
for b in prerejective dgr; do
  [ -x "$build/test/tutorial_alignment_$b" ] || { echo "benchmark_tutorial.sh: build $build/test/tutorial_alignment_$b first" >&2; exit 2; }
done
mkdir -p "$out"
log=$(mktemp)
for ((i = 0; i < repeats; ++i)); do
  for b in prerejective dgr; do
    "$build/test/tutorial_alignment_$b" "$data_dir" 2>/dev/null | grep '^aligner' | sed "s/^/$b: /" >> "$log" || true
  done
done
python3 - "$log" "$out/results.md" "$repeats" <<'PY'
import re, statistics, sys
rows = {}
for line in open(sys.argv[1]):
    m = re.match(r"(\w+): aligner (\S+): converged (\d), rotation error ([\d.]+) deg, centroid error ([\d.]+) m, inliers (\d+)/(\d+), ([\d.]+) s", line)
    if m:
        rows.setdefault(m.group(1), []).append(m.groups())
out = ["PCL's tutorial pair (chef.pcd in rs1.pcd), the tutorial's preparation and setters, %s runs each, alternating;" % sys.argv[3],
       "pose distance to the reference of pairs.txt (rotation; translation at the object's centroid).", "",
       "| aligner | converged | rotation error (deg) | centroid error (mm) | inliers | align() median (s) | min (s) |",
       "|---|---|---|---|---|---|---|"]
for key in ("prerejective", "dgr"):
    r = rows.get(key, [])
    if not r:
        continue
    t = [float(x[7]) for x in r]
    conv = sum(int(x[2]) for x in r)
    rot = sorted(float(x[3]) for x in r)
    cen = sorted(1000 * float(x[4]) for x in r)
    out.append("| %s | %d/%d | %.2f-%.2f | %.1f-%.1f | %s | %.3f | %.3f |" % (r[0][1], conv, len(r), rot[0], rot[-1], cen[0], cen[-1],
               "/".join(sorted({x[5] for x in r})) + " of " + r[0][6], statistics.median(t), min(t)))
if "prerejective" in rows and "dgr" in rows:
    sp = statistics.median(float(x[7]) for x in rows["prerejective"]) / statistics.median(float(x[7]) for x in rows["dgr"])
    out += ["", "DGRRegistration is %.1fx faster (median align() time)." % sp]
text = "\n".join(out) + "\n"
open(sys.argv[2], "w").write(text)
print(text)
PY
rm -f "$log"
