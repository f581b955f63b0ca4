#!/bin/sh
# Every tool answers --version with "NAME VERSION" and exit 0, lists --version in its --help
# (exit 0), and rejects an unknown option with exit 2. The pcl_dgr_* tools also list --json and
# --quiet (the two examples that port PCL's tutorials keep the tutorials' plain output).
# Usage: common_flags.sh TOOL...
set -u
version=$(sed -n 's/^project(pcl_dgr VERSION \([0-9.]*\).*/\1/p' "$(dirname "$0")/../../CMakeLists.txt")
[ -n "$version" ] || { echo "cannot read the project version from CMakeLists.txt" >&2; exit 1; }
status=0
for tool in "$@"; do
  name=$(basename "$tool")
  out=$("$tool" --version 2>&1); rc=$?
  if [ $rc -ne 0 ] || [ "$out" != "$name $version" ]; then
    echo "FAIL $name --version: exit $rc, printed '$out' (want '$name $version')" >&2; status=1
  fi
  help=$("$tool" --help 2>&1); rc=$?
  if [ $rc -ne 0 ]; then
    echo "FAIL $name --help: exit $rc" >&2; status=1
  fi
  flags=--version
  case $name in pcl_dgr_*) flags="--version --json --quiet" ;; esac
  for flag in $flags; do
    if ! printf '%s\n' "$help" | grep -q -- "$flag"; then
      echo "FAIL $name --help does not list $flag" >&2; status=1
    fi
  done
  "$tool" --no-such-option > /dev/null 2>&1; rc=$?
  if [ $rc -ne 2 ]; then
    echo "FAIL $name --no-such-option: exit $rc (want 2)" >&2; status=1
  fi
done
[ $status -eq 0 ] && echo "all $# tools: --version, --help (pcl_dgr_*: listing --json and --quiet) and usage errors as documented"
exit $status
