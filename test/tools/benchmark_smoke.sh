#!/bin/sh
# Smoke test of pcl_dgr_benchmark: exit codes, and one real redkitchen pair through DGR (with the
# shipped model, so the classifier table must appear) and uniform weights.
# usage: benchmark_smoke.sh PATH_TO_pcl_dgr_benchmark DATA_DIR OUT_DIR
set -u
tool="$1"
data="$2"
out="$3"
fail() { echo "FAIL: $*"; exit 1; }
[ -f "$data/3dmatch/pairs.txt" ] || fail "no $data/3dmatch/pairs.txt (set PCL_DGR_DATA_DIR)"

"$tool" --help > /dev/null || fail "--help should exit 0"
"$tool" > /dev/null 2>&1; [ $? -eq 2 ] || fail "no input should exit 2"
"$tool" --pairs "$data/3dmatch/pairs.txt" --methods nonsense > /dev/null 2>&1; [ $? -eq 2 ] || fail "unknown method should exit 2"
"$tool" --pairs "$data/3dmatch/pairs.txt" --rotations x > /dev/null 2>&1; [ $? -eq 2 ] || fail "bad number should exit 2"
"$tool" --pairs /no/such/pairs.txt > /dev/null 2>&1; [ $? -eq 1 ] || fail "missing pair list should exit 1"

rm -rf "$out"
"$tool" --pairs "$data/3dmatch/pairs.txt" --limit 1 --methods dgr,dgr_uniform --no-plots --threads 2 --json \
  --out "$out" > "$out.json" || fail "run failed"
grep -q '"method": *"dgr"' "$out.json" || fail "no dgr summary in the JSON"
grep -q '"classifier"' "$out.json" || fail "no classifier metrics for dgr"
grep -q '"recall"' "$out.json" || fail "no recall"
[ -s "$out/results.md" ] || fail "no results.md"
grep -q "ROC AUC" "$out/results.md" || fail "no classifier table in results.md"
[ "$(wc -l < "$out/results.csv")" -eq 3 ] || fail "results.csv should have a header and 2 rows"

# From files (the outdoor preset on the real Velodyne pair): --json is JSON there too.
rm -rf "$out.files"
"$tool" --pairs "$data/small_gicp_hdl32/pairs.txt" --preset outdoor --from-files --methods dgr --no-plots --threads 2 \
  --json --out "$out.files" > "$out.files.json" || fail "from-files run failed"
head -c 1 "$out.files.json" | grep -q '\[' || fail "--from-files --json should print a JSON array"
grep -q '"method": *"dgr"' "$out.files.json" || fail "no dgr summary in the from-files JSON"
grep -q '"recall": *1' "$out.files.json" || fail "the real HDL-32E pair should be right from files"
echo "benchmark smoke test passed"
