#!/usr/bin/env bash
# The synthetic evaluation sets of the scale table, generated once into BUILD_DIR/scale_table_data
# and shared by every benchmark that reads them (objects, objects in clutter and rooms of seed 777,
# unseen: training uses 1 (rooms) and 11 (objects), validation 1001, calibration 4242).
#
# Usage: scripts/scale_table_data.sh [BUILD_DIR]   (prints the folder; about 1 min the first time)
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build}"
synth="$build/examples/pcl_dgr_synth"
[ -x "$synth" ] || { echo "build pcl_dgr_synth_tool in $build first" >&2; exit 2; }
scratch="$build/scale_table_data"
[ -f "$scratch/objects_s777/pairs.txt" ] ||
  "$synth" --objects --out "$scratch/objects_s777" --seed 777 --scenes 20 --pairs 60 --min-overlap 0.2 --quiet >&2
[ -f "$scratch/clutter_s777/pairs.txt" ] ||
  "$synth" --objects --clutter 4 --out "$scratch/clutter_s777" --seed 777 --scenes 20 --pairs 60 --min-overlap 0.2 --quiet >&2
[ -f "$scratch/rooms_s777/pairs.txt" ] ||
  "$synth" --out "$scratch/rooms_s777" --seed 777 --scenes 6 --pairs 60 --quiet >&2
echo "$scratch"
