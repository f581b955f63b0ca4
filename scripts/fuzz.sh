#!/usr/bin/env bash
# Builds the libFuzzer targets with Debian's clang and runs each on its seed corpus: the model-file
# loader (fuzz_model_file) and the PLY/PCD readers (fuzz_cloud_file).
#
# Usage: scripts/fuzz.sh [--runs N | --seconds S] [BUILD_DIR]
#   --runs N     inputs per fuzzer (default 20000; what scripts/test.sh runs)
#   --seconds S  run each fuzzer for S seconds instead
# A finding makes the fuzzer exit non-zero and leave crash-* files in BUILD_DIR/fuzz-findings.
set -euo pipefail
cd "$(dirname "$0")/.."
limit=(-runs=20000)
build=build-fuzz
while [ $# -gt 0 ]; do
  case "$1" in
    --runs) limit=(-runs="$2"); shift 2 ;;
    --seconds) limit=(-max_total_time="$2"); shift 2 ;;
    -h|--help) sed -n '2,8p' "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option '$1'" >&2; exit 2 ;;
    *) build="$1"; shift ;;
  esac
done
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ not found (scripts/install_deps.sh installs it)" >&2; exit 1; }
cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DPCL_DGR_BUILD_FUZZERS=ON -DPCL_DGR_BUILD_TESTS=OFF -DPCL_DGR_BUILD_EXAMPLES=OFF -DPCL_DGR_USE_OPENMP=OFF >/dev/null
cmake --build "$build" --target fuzz_model_file fuzz_model_file_seeds fuzz_cloud_file fuzz_cloud_file_seeds
findings="$build/fuzz-findings"
mkdir -p "$findings"
for target in model_file cloud_file; do
  corpus="$build/corpus_$target"
  mkdir -p "$corpus"
  "$build/test/fuzz/fuzz_${target}_seeds" "$corpus" >/dev/null
  echo "fuzz_$target: ${limit[*]} on $(ls "$corpus" | wc -l) corpus files"
  set +e
  "$build/test/fuzz/fuzz_$target" "${limit[@]}" -rss_limit_mb=2048 -malloc_limit_mb=1024 -print_final_stats=1 \
    -artifact_prefix="$findings/$target-" "$corpus" > "$findings/$target.log" 2>&1
  status=$?
  set -e
  grep -E "^(stat::number_of_executed_units|stat::peak_rss_mb|==[0-9]+==ERROR|SUMMARY)" "$findings/$target.log" || true
  if [ "$status" -ne 0 ]; then
    echo "fuzz.sh: fuzz_$target found a problem (exit $status); see $findings" >&2
    tail -30 "$findings/$target.log" >&2
    exit 1
  fi
done
echo "fuzz.sh: no findings"
