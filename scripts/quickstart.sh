#!/usr/bin/env bash
# The main job, from a fresh Debian 12 machine (run as root): install the dependencies, build
# pcl_dgr, and register a real 3DMatch pair from the shared data with the default pipeline,
# printing the pose, its error against the ground truth, the path taken and the time per stage.
#
# Environment: PCL_DGR_DATA_DIR (default: ../shared/data next to this checkout), BUILD_DIR
# (default: build), JOBS (default: all cores).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
data_dir=${PCL_DGR_DATA_DIR:-$root/../shared/data}
build_dir=${BUILD_DIR:-build}
jobs=${JOBS:-$(nproc)}

scripts/install_deps.sh
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release -DPCL_DGR_DATA_DIR="$data_dir"
cmake --build "$build_dir" -j "$jobs" --target pcl_dgr_register

pairs="$data_dir/3dmatch/pairs.txt"
if [ ! -f "$pairs" ]; then
  echo "quickstart.sh: the shared data is missing ($pairs); set PCL_DGR_DATA_DIR" >&2
  exit 1
fi
src="$data_dir/3dmatch/fragments/7-scenes-redkitchen/cloud_bin_1.ply"
tgt="$data_dir/3dmatch/fragments/7-scenes-redkitchen/cloud_bin_0.ply"
echo "Registering $(basename "$src") onto $(basename "$tgt") (redkitchen, 3DMatch)"
"$build_dir/examples/pcl_dgr_register" "$src" "$tgt" --gt-pairs "$pairs" --quiet
