#!/usr/bin/env bash
# The whole test suite, from a fresh Debian 12 machine (run as root): install the dependencies,
# build in Release and run every test with ctest, build again with AddressSanitizer and UBSan and
# run the tests under them, then install the library and build and run a downstream consumer
# project against it (find_package(pcl_dgr)), and run the libFuzzer targets (model file, PLY/PCD
# readers) for a fixed number of inputs each.
#
# Options: --no-sanitizers  skip the sanitizer build and the fuzzers (quicker local runs)
# Environment: PCL_DGR_DATA_DIR (default: ../shared/data next to this checkout), JOBS.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
data_dir=${PCL_DGR_DATA_DIR:-$root/../shared/data}
jobs=${JOBS:-$(nproc)}
sanitizers=1
for arg in "$@"; do
  case "$arg" in
    --no-sanitizers) sanitizers=0 ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "test.sh: unknown option '$arg'" >&2; exit 2 ;;
  esac
done

section() { printf '\n===== %s (%s)\n' "$1" "$(date +%T)"; }

section "dependencies"
scripts/install_deps.sh

section "Release build"
cmake -S . -B build-ci -G Ninja -DCMAKE_BUILD_TYPE=Release -DPCL_DGR_DATA_DIR="$data_dir" \
  -DCMAKE_INSTALL_PREFIX="$root/build-ci/install"
cmake --build build-ci -j "$jobs"

section "Release tests"
ctest --test-dir build-ci --output-on-failure --no-tests=error -j "$jobs"

section "install and downstream consumer"
cmake --install build-ci
cmake -S test/consumer -B build-ci/consumer -G Ninja -DCMAKE_PREFIX_PATH="$root/build-ci/install"
cmake --build build-ci/consumer
PCL_DGR_DATA_DIR="$data_dir" build-ci/consumer/pcl_dgr_consumer "$data_dir/stanford_bunny/xyz/bun045.ply" \
  "$data_dir/stanford_bunny/xyz/bun000.ply"
cmake -S test/consumer_tutorial -B build-ci/consumer_tutorial -G Ninja -DCMAKE_PREFIX_PATH="$root/build-ci/install"
cmake --build build-ci/consumer_tutorial
build-ci/consumer_tutorial/tutorial_prerejective "$data_dir"
build-ci/consumer_tutorial/tutorial_dgr "$data_dir" --check-pose
build-ci/consumer_tutorial/tutorial_dgr "$data_dir" --default-registration --pose-only
# Installed tools run from the prefix (install RPATH), not only from the build tree.
build-ci/install/bin/pcl_dgr_register --help > /dev/null
build-ci/install/bin/alignment_dgr "$data_dir/pcl_tutorial/chef.pcd" "$data_dir/pcl_tutorial/rs1.pcd"
cmake -S test/consumer_training -B build-ci/consumer_training -G Ninja -DCMAKE_PREFIX_PATH="$root/build-ci/install"
cmake --build build-ci/consumer_training
build-ci/consumer_training/pcl_dgr_training_consumer
cmake -S test/consumer_multiway -B build-ci/consumer_multiway -G Ninja -DCMAKE_PREFIX_PATH="$root/build-ci/install"
cmake --build build-ci/consumer_multiway
build-ci/consumer_multiway/pcl_dgr_multiway_consumer "$data_dir/3dmatch/fragments/7-scenes-redkitchen/cloud_bin_0.ply" \
  "$data_dir/3dmatch/fragments/7-scenes-redkitchen/cloud_bin_1.ply" "$data_dir/3dmatch/fragments/7-scenes-redkitchen/cloud_bin_4.ply"

if [ "$sanitizers" -eq 1 ]; then
  section "AddressSanitizer + UBSan build"
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPCL_DGR_DATA_DIR="$data_dir" \
    -DPCL_DGR_SANITIZE=address,undefined -DPCL_DGR_BUILD_EXAMPLES=OFF
  cmake --build build-asan -j "$jobs"
  section "tests under AddressSanitizer + UBSan"
  # libgomp's thread pool is intentionally never freed: leak checks would only report that.
  ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build-asan --output-on-failure --no-tests=error -j "$jobs"
fi
if [ "$sanitizers" -eq 1 ]; then
  section "fuzzers (clang, libFuzzer + ASan + UBSan)"
  scripts/fuzz.sh --runs 20000 build-fuzz
fi
section "all tests passed"
