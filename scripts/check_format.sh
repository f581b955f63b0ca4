#!/usr/bin/env bash
# Lists the C++ files that differ from .clang-format (clang-format 14, Debian 12) and exits 1 if
# any do; --fix rewrites them in place.
# Usage: scripts/check_format.sh [--fix]
set -euo pipefail
cd "$(dirname "$0")/.."
command -v clang-format > /dev/null || { echo "clang-format not found (apt-get install clang-format)" >&2; exit 2; }
mapfile -t files < <(git ls-files '*.cpp' '*.h' '*.hpp')
if [ "${1:-}" = "--fix" ]; then
  clang-format -i "${files[@]}"
  exit 0
fi
bad=0
for f in "${files[@]}"; do
  if ! clang-format "$f" | cmp -s - "$f"; then
    echo "$f"
    bad=1
  fi
done
[ $bad -eq 0 ] && echo "all ${#files[@]} C++ files follow .clang-format"
exit $bad
