#!/bin/sh
# pcl_dgr_feature_benchmark end to end on one real pair: both descriptors reported (the FCGF
# model ships with the library), usage errors exit 2.
# Usage: feature_benchmark_smoke.sh TOOL DATA_DIR OUT_DIR
set -u
tool=$1 data=$2 out=$3
fail() { echo "FAIL: $*" >&2; exit 1; }
"$tool" > /dev/null 2>&1; [ $? -eq 2 ] || fail "no input should exit 2"
"$tool" --pairs "$data/3dmatch/pairs.txt" --descriptors sift > /dev/null 2>&1; [ $? -eq 2 ] || fail "an unknown descriptor should exit 2"
rm -rf "$out"
"$tool" --pairs "$data/3dmatch/pairs.txt" --limit 1 --rotations 1 --out "$out" --quiet --json > "$out.json" ||
  fail "run on one redkitchen pair failed"
for d in fpfh fcgf; do
  grep -q "| all | $d | 2 |" "$out/results.md" || fail "results.md has no '$d' row over both problems"
done
[ "$(wc -l < "$out/results.csv")" -eq 5 ] || fail "results.csv should hold a header and 4 rows"
grep -q '"feature_match_recall"' "$out.json" || fail "--json lacks feature_match_recall"
echo "feature benchmark: usage errors, both descriptors, csv and json as documented"
