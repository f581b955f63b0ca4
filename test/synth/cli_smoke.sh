#!/bin/sh
# Smoke test of pcl_dgr_synth: exit codes and output layout of a tiny dataset.
# usage: cli_smoke.sh PATH_TO_pcl_dgr_synth OUT_DIR
set -u
tool="$1"
out="$2"
fail() { echo "FAIL: $*"; exit 1; }

"$tool" --help > /dev/null || fail "--help should exit 0"
"$tool" > /dev/null 2>&1; [ $? -eq 2 ] || fail "missing --out should exit 2"
"$tool" --out "$out" --pairs nope > /dev/null 2>&1; [ $? -eq 2 ] || fail "bad number should exit 2"
"$tool" --out "$out" --min-overlap 0.8 --max-overlap 0.2 > /dev/null 2>&1; [ $? -eq 2 ] || fail "bad range should exit 2"
"$tool" --out "$out" --bogus > /dev/null 2>&1; [ $? -eq 2 ] || fail "unknown option should exit 2"
"$tool" --out /proc/no_such_dir/x --scenes 1 --fragments-per-scene 2 --frames-per-fragment 2 --pairs 1 \
  --width 80 --height 60 --voxel 0.02 --quiet > /dev/null 2>&1; [ $? -eq 1 ] || fail "unwritable output should exit 1"

rm -rf "$out"
"$tool" --out "$out" --seed 3 --scenes 1 --fragments-per-scene 4 --frames-per-fragment 3 --pairs 3 \
  --min-overlap 0.1 --max-overlap 0.9 --width 160 --height 120 --voxel 0.015 --threads 2 --json > "$out.json" \
  || fail "tiny run failed"
grep -q '"pairs":' "$out.json" || fail "no JSON summary"
[ -f "$out/PROVENANCE.md" ] || fail "no PROVENANCE.md"
[ -f "$out/fragments/scene_000/frag_000.ply" ] || fail "no fragment PLY"
[ -f "$out/fragments/scene_000/frag_000.info.txt" ] || fail "no fragment pose"
head -c 200 "$out/fragments/scene_000/frag_000.ply" | grep -q "format binary_little_endian 1.0" || fail "PLY header"
[ -s "$out/pairs.txt" ] || fail "pairs.txt empty"
# 2 paths + 16 numbers per line; overlaps.txt has 3 fields per line.
awk 'NF != 18 { exit 1 }' "$out/pairs.txt" || fail "pairs.txt format"
awk 'NF != 3 || $3 < 0.1 || $3 > 0.9 { exit 1 }' "$out/overlaps.txt" || fail "overlaps.txt format/range"
[ "$(wc -l < "$out/pairs.txt")" -eq "$(wc -l < "$out/overlaps.txt")" ] || fail "pairs/overlaps line counts differ"
while read -r src tgt rest; do
  [ -f "$out/$src" ] && [ -f "$out/$tgt" ] || fail "missing file for pair $src $tgt"
done < "$out/pairs.txt"
echo "cli smoke test passed"
