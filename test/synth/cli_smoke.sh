#!/bin/sh
# Smoke test of pcl_dgr_synth: exit codes and output layout of a tiny dataset and a tiny sequence.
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
# Sequence mode: usage errors, then a tiny sequence and its 3DMatch/Redwood layout.
"$tool" --sequence --out "$out" --pairs 3 > /dev/null 2>&1; [ $? -eq 2 ] || fail "--pairs with --sequence should exit 2"
"$tool" --out "$out" --loops 2 > /dev/null 2>&1; [ $? -eq 2 ] || fail "--loops without --sequence should exit 2"
"$tool" --sequence --out "$out" --fragments-per-sequence 1 > /dev/null 2>&1; [ $? -eq 2 ] || fail "1 fragment should exit 2"
"$tool" --sequence --out "$out" --loops 0 > /dev/null 2>&1; [ $? -eq 2 ] || fail "--loops 0 should exit 2"
"$tool" --sequence --out /proc/no_such_dir/x --scenes 1 --fragments-per-sequence 2 --frames-per-fragment 2 \
  --width 80 --height 60 --voxel 0.02 --quiet > /dev/null 2>&1; [ $? -eq 1 ] || fail "unwritable sequence output should exit 1"
seq="$out/sequence"
rm -rf "$seq"
"$tool" --sequence --out "$seq" --seed 3 --scenes 1 --fragments-per-sequence 5 --frames-per-fragment 4 \
  --width 80 --height 60 --voxel 0.02 --threads 2 --json > "$out.seq.json" || fail "tiny sequence run failed"
grep -q '"mode":"sequence"' "$out.seq.json" || fail "no sequence JSON summary"
grep -q '"loop_closures":' "$out.seq.json" || fail "no loop closure count in the JSON summary"
[ -f "$seq/PROVENANCE.md" ] || fail "no sequence PROVENANCE.md"
room="$seq/scene_000"
for k in 0 1 2 3 4; do
  [ -f "$room/cloud_bin_$k.ply" ] || fail "no cloud_bin_$k.ply"
done
head -c 200 "$room/cloud_bin_0.ply" | grep -q "format binary_little_endian 1.0" || fail "sequence PLY header"
for f in gt.log gt_overlap.log trajectory.log fragments.txt; do
  [ -f "$room/$f" ] || fail "no $f"
done
[ "$(wc -l < "$room/fragments.txt")" -eq 5 ] || fail "fragments.txt should list 5 files"
while read -r ply; do [ -f "$room/$ply" ] || fail "fragments.txt lists a missing $ply"; done < "$room/fragments.txt"
# trajectory.log: 5 lines per fragment, headers 'k k 5'; gt.log: 5 lines per pair, headers 'i j 5' with i < j.
[ "$(wc -l < "$room/trajectory.log")" -eq 25 ] || fail "trajectory.log should have 5 entries"
awk 'NR % 5 == 1 && ($1 != $2 || $3 != 5) { exit 1 } NR % 5 != 1 && NF != 4 { exit 1 }' "$room/trajectory.log" \
  || fail "trajectory.log format"
[ $(( $(wc -l < "$room/gt.log") % 5 )) -eq 0 ] || fail "gt.log entries have 5 lines"
awk 'NR % 5 == 1 && ($1 >= $2 || $3 != 5) { exit 1 } NR % 5 != 1 && NF != 4 { exit 1 }' "$room/gt.log" || fail "gt.log format"
[ "$(wc -l < "$room/gt_overlap.log")" -eq $(( $(wc -l < "$room/gt.log") / 5 )) ] || fail "gt_overlap.log and gt.log differ"
awk -F, 'NF != 3 || $3 < 0.3 || $3 > 1 { exit 1 }' "$room/gt_overlap.log" || fail "gt_overlap.log format/range"
# Object mode: usage errors, then a tiny object-scan dataset in the pair layout.
"$tool" --objects --out "$out" --voxel 0.01 > /dev/null 2>&1; [ $? -eq 2 ] || fail "--voxel with --objects should exit 2"
"$tool" --out "$out" --views 4 > /dev/null 2>&1; [ $? -eq 2 ] || fail "--views without --objects should exit 2"
"$tool" --objects --out "$out" --min-size 0.5 --max-size 0.2 > /dev/null 2>&1; [ $? -eq 2 ] || fail "bad size range should exit 2"
obj="$out/objects"
rm -rf "$obj"
"$tool" --objects --out "$obj" --seed 4 --scenes 2 --views 4 --pairs 3 --unrelated 2 --width 320 --height 240 \
  --threads 2 --json > "$out.obj.json" || fail "tiny object run failed"
grep -q '"mode":"objects"' "$out.obj.json" || fail "no object JSON summary"
[ -f "$obj/PROVENANCE.md" ] || fail "no object PROVENANCE.md"
[ -f "$obj/fragments/scene_000/frag_000.ply" ] || fail "no object view PLY"
[ -f "$obj/fragments/scene_001/frag_000.info.txt" ] || fail "no object view pose"
awk 'NF != 18 { exit 1 }' "$obj/pairs.txt" || fail "object pairs.txt format"
awk 'NF != 3 || $3 < 0.3 || $3 > 0.95 { exit 1 }' "$obj/overlaps.txt" || fail "object overlaps.txt format/range"
[ "$(wc -l < "$obj/unrelated.txt")" -eq 2 ] || fail "object unrelated.txt should have 2 lines"
while read -r src tgt rest; do
  [ -f "$obj/$src" ] && [ -f "$obj/$tgt" ] || fail "missing file for object pair $src $tgt"
done < "$obj/pairs.txt"
# Street mode: usage errors, then a tiny street LiDAR dataset in the pair layout.
"$tool" --streets --out "$out" --views 4 > /dev/null 2>&1; [ $? -eq 2 ] || fail "--views with --streets should exit 2"
"$tool" --out "$out" --lidar hdl64 > /dev/null 2>&1; [ $? -eq 2 ] || fail "--lidar without --streets should exit 2"
"$tool" --streets --out "$out" --lidar hdl65 > /dev/null 2>&1; [ $? -eq 2 ] || fail "unknown --lidar should exit 2"
"$tool" --streets --out "$out" --min-distance 30 --max-distance 10 > /dev/null 2>&1; [ $? -eq 2 ] || fail "bad distance range should exit 2"
st="$out/streets"
rm -rf "$st"
"$tool" --streets --out "$st" --seed 5 --scenes 1 --pairs 4 --lidar hdl32 --threads 2 --json > "$out.st.json" \
  || fail "tiny street run failed"
grep -q '"mode":"streets"' "$out.st.json" || fail "no street JSON summary"
[ -f "$st/PROVENANCE.md" ] || fail "no street PROVENANCE.md"
awk 'NF != 18 { exit 1 }' "$st/pairs.txt" || fail "street pairs.txt format"
[ "$(wc -l < "$st/pairs.txt")" -eq 4 ] || fail "street pairs.txt should have 4 lines"
awk 'NF != 2 || $1 < 10 || $1 > 30 || ($2 != 0 && $2 != 1) { exit 1 }' "$st/distances.txt" || fail "distances.txt format/range"
while read -r src tgt rest; do
  [ -f "$st/$src" ] && [ -f "$st/$tgt" ] || fail "missing file for street pair $src $tgt"
done < "$st/pairs.txt"
# Street drives: usage errors, then one block's keyframes with gt.log, trajectory and odometry.
"$tool" --streets --sequence --out "$out" --pairs 4 > /dev/null 2>&1; [ $? -eq 2 ] || fail "--pairs with --streets --sequence should exit 2"
"$tool" --streets --out "$out" --odometry-noise 0.1 > /dev/null 2>&1; [ $? -eq 2 ] || fail "--odometry-noise without --sequence should exit 2"
"$tool" --objects --sequence --out "$out" > /dev/null 2>&1; [ $? -eq 2 ] || fail "--objects --sequence should exit 2"
dr="$out/drive"
rm -rf "$dr"
"$tool" --streets --sequence --out "$dr" --seed 5 --scan-spacing 20 --lidar hdl32 --threads 2 --json > "$out.dr.json" \
  || fail "tiny street drive failed"
grep -q '"mode":"street_sequence"' "$out.dr.json" || fail "no street drive JSON summary"
k=$(wc -l < "$dr/scene_000/fragments.txt")
[ "$k" -ge 10 ] || fail "a drive should have at least 10 keyframes at 20 m"
[ "$(wc -l < "$dr/scene_000/trajectory.log")" -eq $((5 * k)) ] || fail "trajectory.log should hold one entry per keyframe"
[ "$(wc -l < "$dr/scene_000/odometry.log")" -eq $((5 * (k - 1))) ] || fail "odometry.log should hold one entry per step"
[ -s "$dr/scene_000/gt.log" ] || fail "no gt.log pairs"
[ -f "$dr/scene_000/cloud_bin_$((k - 1)).ply" ] || fail "missing the last keyframe"
echo "cli smoke test passed"
