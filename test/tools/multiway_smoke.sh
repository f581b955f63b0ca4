#!/bin/sh
# Smoke test of pcl_dgr_multiway and multiway_reconstruction on the five real redkitchen fragments:
# exit codes, the JSON layout, every ground-truth pair right, the output files, and a fragment that
# belongs to no scene reported as not placed (exit 3, pose null).
# usage: multiway_smoke.sh PATH_TO_pcl_dgr_multiway PATH_TO_multiway_reconstruction DATA_DIR OUT_DIR
set -u
tool="$1"
example="$2"
data="$3"
out="$4"
fail() { echo "FAIL: $*"; exit 1; }
d="$data/3dmatch"
[ -d "$d/fragments/7-scenes-redkitchen" ] || fail "no redkitchen fragments under $d (set PCL_DGR_DATA_DIR)"
full="$d/fragments/7-scenes-redkitchen"
low="$d/fragments_voxel0.025/7-scenes-redkitchen"
rm -rf "$out"; mkdir -p "$out"

"$tool" --help > /dev/null || fail "--help should exit 0"
"$tool" > /dev/null 2>&1; [ $? -eq 2 ] || fail "no input should exit 2"
"$tool" "$full/cloud_bin_0.ply" > /dev/null 2>&1; [ $? -eq 2 ] || fail "one fragment should exit 2"
"$tool" "$full/cloud_bin_0.ply" /no/such.ply > /dev/null 2>&1; [ $? -eq 1 ] || fail "a missing file should exit 1"
"$tool" "$full/cloud_bin_0.ply" "$full/cloud_bin_1.ply" --optimizer magic > /dev/null 2>&1; [ $? -eq 2 ] || fail "bad optimizer should exit 2"
printf 'ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nproperty float y\nproperty float z\nend_header\n' > "$out/empty.ply"
"$tool" "$full/cloud_bin_0.ply" "$out/empty.ply" > /dev/null 2>&1; [ $? -eq 1 ] || fail "an empty cloud should exit 1"

"$tool" "$full/cloud_bin_0.ply" "$full/cloud_bin_1.ply" "$full/cloud_bin_4.ply" "$low/cloud_bin_5.ply" "$low/cloud_bin_6.ply" \
  --gt-log "$d/benchmarks/3DMatch/7-scenes-redkitchen/gt.log" --json --threads 2 \
  --trajectory "$out/trajectory.log" --save-fused "$out/fused.ply" > "$out/run.json" || fail "redkitchen run failed"
grep -q '"success": true' "$out/run.json" || fail "not every fragment placed"
grep -q '"gt_pairs_success": 9' "$out/run.json" || fail "not all 9 gt.log pairs within 15 deg / 0.3 m"
grep -q '"edges": \[' "$out/run.json" || fail "no edges in the JSON"
[ "$(wc -l < "$out/trajectory.log")" -eq 25 ] || fail "trajectory.log should hold 5 entries of 5 lines"
[ -s "$out/fused.ply" ] || fail "no fused cloud"

# Odometry from the caller: a bad index is a usage error, candidates need it, a good edge is used.
printf '0 7 5\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n' > "$out/bad_odometry.log"
"$tool" "$full/cloud_bin_0.ply" "$full/cloud_bin_1.ply" --odometry "$out/bad_odometry.log" > /dev/null 2>&1
[ $? -eq 2 ] || fail "an odometry entry outside the fragments should exit 2"
"$tool" "$full/cloud_bin_0.ply" "$full/cloud_bin_1.ply" --odometry-candidates 2 > /dev/null 2>&1
[ $? -eq 2 ] || fail "--odometry-candidates without --odometry should exit 2"
head -5 "$d/benchmarks/3DMatch/7-scenes-redkitchen/gt.log" > "$out/odometry.log" # the true (0, 1) pose
"$tool" "$full/cloud_bin_0.ply" "$full/cloud_bin_1.ply" "$full/cloud_bin_4.ply" --odometry "$out/odometry.log" \
  --gt-log "$d/benchmarks/3DMatch/7-scenes-redkitchen/gt.log" --json --threads 2 > "$out/odometry.json" ||
  fail "the run with odometry failed"
grep -q '"odometry": true' "$out/odometry.json" || fail "the odometry edge is not in the JSON"
grep -q '"gt_pairs_success": 3' "$out/odometry.json" || fail "not all 3 gt.log pairs right with odometry"

# A cloud of random points matches nothing: reported, not placed at the identity.
awk 'BEGIN { srand(7); print "ply\nformat ascii 1.0\nelement vertex 20000\nproperty float x\nproperty float y\nproperty float z\nend_header";
             for (i = 0; i < 20000; ++i) printf "%f %f %f\n", 3 * rand(), 3 * rand(), 3 * rand() }' > "$out/scatter.ply"
"$tool" "$full/cloud_bin_0.ply" "$full/cloud_bin_1.ply" "$out/scatter.ply" --json --threads 2 > "$out/scatter.json"
[ $? -eq 3 ] || fail "an unplaceable fragment should exit 3"
grep -q 'null\]' "$out/scatter.json" || fail "the unplaced fragment's pose should be null"

printf '%s\n' "$full/cloud_bin_0.ply" "$full/cloud_bin_1.ply" "$full/cloud_bin_4.ply" > "$out/fragments.txt"
"$example" --scene "$out" --png "$out/top.png" --threads 2 2> /dev/null || fail "multiway_reconstruction failed"
head -c 8 "$out/top.png" | od -An -c | grep -q 'P   N   G' || fail "top.png is not a PNG"
echo "multiway smoke test passed"
