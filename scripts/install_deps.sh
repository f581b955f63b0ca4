#!/usr/bin/env bash
# Installs the Debian 12 packages pcl_dgr needs to build and test. Run as root (or with sudo).
# Usage: scripts/install_deps.sh [--with-open3d]
#   --with-open3d  also install libopen3d-dev, the optional benchmark-only peer.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libpcl-dev libeigen3-dev libflann-dev libboost-dev libceres-dev
  catch2
  python3 python3-matplotlib
  clang libclang-rt-14-dev
)
for arg in "$@"; do
  case "$arg" in
    --with-open3d) packages+=(libopen3d-dev) ;;
    -h|--help) sed -n '2,4p' "$0"; exit 0 ;;
    *) echo "install_deps.sh: unknown option '$arg'" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps.sh: all packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
