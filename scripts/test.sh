#!/usr/bin/env bash
# The project's test command (README): installs dependencies, builds, runs the whole test suite.
#   scripts/test.sh [--asan]
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/install_deps.sh"
"$root/scripts/build.sh" "$@"
build_dir="$root/build"
for a in "$@"; do [ "$a" = --asan ] && build_dir="$root/build-asan"; done
if [ "${1:-}" = --asan ]; then
  # Any sanitizer report fails the test that produced it.
  export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:abort_on_error=1"
  export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
fi
ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)" --timeout 900
