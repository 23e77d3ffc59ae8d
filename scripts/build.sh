#!/usr/bin/env bash
# Configures and builds Cairn with Ninja (and ccache when present).
#   scripts/build.sh [--asan | --tsan] [--build-dir DIR] [--target T]... [extra cmake args...]
# --asan: AddressSanitizer + UBSan in build-asan/; --tsan: ThreadSanitizer in build-tsan/ (both
# RelWithDebInfo for ASan; TSan instruments CAIRN_TSAN_TARGETS at -O1 -g1). --target (repeatable) builds only those targets (default: all).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="$root/build"
asan=OFF
tsan=OFF
cmake_args=()
targets=()
while [ $# -gt 0 ]; do
  case "$1" in
    --asan) asan=ON; build_dir="$root/build-asan"; shift ;;
    --tsan) tsan=ON; build_dir="$root/build-tsan"; shift ;;
    --build-dir) build_dir="$2"; shift 2 ;;
    --target) targets+=(--target "$2"); shift 2 ;;
    *) cmake_args+=("$1"); shift ;;
  esac
done
if [ "$asan" = ON ] && [ "$tsan" = ON ]; then
  echo "build.sh: --asan and --tsan are mutually exclusive" >&2
  exit 2
fi
# ccache hits across clones in different folders.
export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=1
build_type=Release
# TSan: Release, the instrumented targets add -O1 -g1 (cmake/CairnHelpers.cmake).
if [ "$asan" = ON ]; then build_type=RelWithDebInfo; fi
# Sanitizer builds copy the Release build's default vocabulary instead of training their own.
if [ "$build_dir" != "$root/build" ] && [ -f "$root/build/share/cairn/orb_vocabulary.cvoc" ]; then
  cmake_args+=("-DCAIRN_VOCABULARY_SOURCE=$root/build/share/cairn/orb_vocabulary.cvoc")
fi
cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE="$build_type" \
  -DCAIRN_ENABLE_ASAN="$asan" -DCAIRN_ENABLE_TSAN="$tsan" "${cmake_args[@]}"
cmake --build "$build_dir" -j "$(nproc)" "${targets[@]}"
