#!/usr/bin/env bash
# Runs the libFuzzer targets of fuzz/ and prints executions per target.
#   fuzz/run_fuzzers.sh [--seconds S] [--build-dir DIR] [ENTRY_POINT...]
# Builds cairn_fuzz_<entry point> in build-fuzz/ (clang++, ASan+UBSan, CAIRN_BUILD_FUZZERS=ON),
# writes the generated seed corpus (cairn_fuzz_seeds, from build/ when built there) plus fuzz/corpus/<entry point>/ into
# DIR/corpus/<entry point>/, runs each target for S seconds (default 60) in one process (one job), and prints
# "entry point, executions, exec/s, crashes". Crash inputs are left in DIR/crashes/<entry point>/;
# copy a fixed one into fuzz/corpus/<entry point>/ so the replay test keeps checking it.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
seconds=60
build_dir="$root/build-fuzz"
entries=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) seconds="$2"; shift 2 ;;
    --build-dir) build_dir="$2"; shift 2 ;;
    *) entries+=("$1"); shift ;;
  esac
done
if ! [ "$seconds" -ge 1 ] 2>/dev/null; then
  echo "run_fuzzers.sh: --seconds must be a positive integer (libFuzzer reads 0 as no limit)" >&2
  exit 2
fi
all=(euroc_index euroc_imu tumvi_index tum_index kitti_times sensor_yaml imu_yaml kalibr_camchain
     rig_yaml kitti_calib trajectory_tum trajectory_kitti trajectory_euroc g2o bal config vocabulary)
[ ${#entries[@]} -eq 0 ] && entries=("${all[@]}")

export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=1
vocabulary_args=()
if [ -f "$root/build/share/cairn/orb_vocabulary.cvoc" ]; then
  vocabulary_args+=("-DCAIRN_VOCABULARY_SOURCE=$root/build/share/cairn/orb_vocabulary.cvoc")
fi
CC=clang CXX=clang++ cmake -S "$root" -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCAIRN_ENABLE_ASAN=ON -DCAIRN_BUILD_FUZZERS=ON -DCAIRN_BUILD_TESTS=OFF \
  -DCAIRN_BUILD_BENCHMARKS=OFF -DCAIRN_BUILD_EXAMPLES=OFF "${vocabulary_args[@]}" >/dev/null
# The seed writer of the ordinary build when there is one (it links everything; building it here
# would instrument system/ and plugins/ even for the readers' fuzzers).
seeds="$root/build/fuzz/cairn_fuzz_seeds"
targets=()
[ -x "$seeds" ] || { seeds="$build_dir/fuzz/cairn_fuzz_seeds"; targets+=(cairn_fuzz_seeds); }
for e in "${entries[@]}"; do targets+=("cairn_fuzz_$e"); done
cmake --build "$build_dir" -j "$(nproc)" --target "${targets[@]}"

work="$build_dir/fuzz_run"
rm -rf "$work/corpus"
mkdir -p "$work/corpus" "$work/crashes" "$work/logs"
"$seeds" "$work/corpus"
export ASAN_OPTIONS="detect_leaks=0:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:${UBSAN_OPTIONS:-}"
printf "%-18s %12s %10s %8s\n" "entry point" executions "exec/s" crashes
status=0
for e in "${entries[@]}"; do
  corpus="$work/corpus/$e"
  [ -d "$root/fuzz/corpus/$e" ] && cp "$root/fuzz/corpus/$e"/* "$corpus"/ 2>/dev/null || true
  mkdir -p "$work/crashes/$e"
  log="$work/logs/$e.log"
  rc=0
  "$build_dir/fuzz/cairn_fuzz_$e" -max_total_time="$seconds" -max_len=4096 \
    -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$work/crashes/$e/" \
    "$corpus" >"$log" 2>&1 || rc=$?
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -1)
  crashes=$(find "$work/crashes/$e" -type f | wc -l)
  printf "%-18s %12s %10s %8s\n" "$e" "${execs:-?}" "${rate:-?}" "$crashes"
  if [ "$rc" -ne 0 ] || [ "$crashes" -ne 0 ]; then status=1; fi
done
exit $status
