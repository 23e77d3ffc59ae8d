#!/usr/bin/env bash
# Configures and builds Cairn with Ninja (and ccache when present).
#   scripts/build.sh [--asan] [--build-dir DIR] [extra cmake args...]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="$root/build"
asan=OFF
cmake_args=()
while [ $# -gt 0 ]; do
  case "$1" in
    --asan) asan=ON; build_dir="$root/build-asan"; shift ;;
    --build-dir) build_dir="$2"; shift 2 ;;
    *) cmake_args+=("$1"); shift ;;
  esac
done
# ccache hits across clones in different folders.
export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=1
build_type=Release
[ "$asan" = ON ] && build_type=RelWithDebInfo
cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE="$build_type" \
  -DCAIRN_ENABLE_ASAN="$asan" "${cmake_args[@]}"
cmake --build "$build_dir" -j "$(nproc)"
