#!/usr/bin/env bash
# Loop-closure benchmark (issue 12): renders the long_loop and aliasing scenarios and a blackout
# variant of the default sequence with `cairn sim`, runs `cairn run` on them (stereo and mono,
# deterministic mode) and prints one table: ATE, final-position drift (the last pose after the
# alignment), the end-point error of the estimate started at the true first pose (`cairn eval
# drift`, eval/drift.h), scale drift (mono), tracked frames, the number of true revisits
# (revisits.csv of `cairn sim`) and the render and run times.
#
#   benchmarks/run_loop_benchmark.sh [BUILD_DIR] [WORK_DIR]
#   env: SCALE (image scale, default 0.5 = 376x240), SCENARIOS (default "long_loop aliasing
#        blackout"), MODES (default "stereo mono"), REUSE=1 (keep sequences already rendered in
#        WORK_DIR), BLACKOUT (default 8:2, START:DURATION seconds of the blackout scenario),
#        BLACKOUT_DURATION (default 20 s of the default procedural sequence)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
work="${2:-$(mktemp -d /tmp/cairn_loop_bench.XXXXXX)}"
scale="${SCALE:-0.5}"
scenarios="${SCENARIOS:-long_loop aliasing blackout}"
modes="${MODES:-stereo mono}"
blackout="${BLACKOUT:-8:2}"
blackout_duration="${BLACKOUT_DURATION:-20}"
cairn="$build/examples/cairn/cairn"
[ -x "$cairn" ] || { echo "no $cairn (build the cairn target)"; exit 1; }
mkdir -p "$work"
rows=()

# Seconds of wall-clock time of a command, its output to a log: seconds LOG COMMAND...
seconds() {
  local log="$1"; shift
  local start end
  start=$(date +%s.%N)
  "$@" > "$log" 2>&1 || { echo "failed: $* (see $log)" >&2; tail -5 "$log" >&2; return 1; }
  end=$(date +%s.%N)
  python3 -c "print(f'{$end - $start:.1f}')"
}

# One table row: name mode sequence_dir run_dir render_s run_s
row() {
  local name="$1" mode="$2" seq="$3" run="$4" render_s="$5" run_s="$6"
  local align=se3
  [ "$mode" = mono ] && align=sim3
  local drift
  drift="$("$cairn" eval drift --gt "$seq/groundtruth.txt" --est "$run/trajectory.txt" \
    --align "$align" --json 2>/dev/null || echo '{}')"
  python3 - "$name" "$mode" "$run/summary.json" "$seq/revisits.csv" "$render_s" "$run_s" \
    "$drift" <<'PY'
import json, sys
name, mode, summary, revisits, render_s, run_s, drift = sys.argv[1:8]
s = json.load(open(summary))
d = json.loads(drift)
nan = float("nan")
ate = s["ate"]["rmse"] if s.get("ate") else nan
n_revisits = sum(1 for line in open(revisits) if line.strip() and not line.startswith("#"))
scale = f"{d['scale_drift_percent']:7.1f}" if mode == "mono" and d else "      -"
print(f"{name:<10} {mode:<6} {s['frames']:>6} {s['tracked_frames']:>7} {s['lost_frames']:>5} "
      f"{ate:>8.3f} {d.get('final_error', nan):>8.3f} {d.get('end_point_error', nan):>8.3f} "
      f"{d.get('end_point_error_percent', nan):>6.2f} {scale} {n_revisits:>4} "
      f"{float(render_s):>8.1f} {float(run_s):>7.1f}")
PY
}

render() {  # name out_dir
  local name="$1" out="$2"
  case "$name" in
    long_loop|aliasing)
      "$cairn" sim --scenario "$name" --out "$out" --image-scale "$scale" --force ;;
    blackout)
      "$cairn" sim --out "$out" --duration "$blackout_duration" --blackout "$blackout" \
        --image-scale "$scale" --force ;;
    *) echo "unknown scenario $name" >&2; return 1 ;;
  esac
}

for name in $scenarios; do
  out="$work/$name"
  if [ "${REUSE:-0}" = 1 ] && [ -f "$out/revisits.csv" ]; then
    echo "reusing $out" >&2
    render_s=nan
  else
    echo "rendering $name (scale $scale) ..." >&2
    render_s="$(seconds "$work/$name.sim.log" render "$name" "$out")"
  fi
  for mode in $modes; do
    echo "  $name $mode ..." >&2
    run_s="$(seconds "$work/$name.$mode.log" "$cairn" run --dataset euroc --path "$out" \
      --mode "$mode" --deterministic --quiet --force --out "$work/$name.$mode")" || continue
    rows+=("$(row "$name" "$mode" "$out" "$work/$name.$mode" "$render_s" "$run_s")")
  done
done

if [ -f "$work/blackout/groundtruth.txt" ]; then  # How far the camera moves in the dark.
  moved="$(python3 - "$work/blackout/groundtruth.txt" "$blackout" <<'PY'
import math, sys
start, duration = map(float, sys.argv[2].split(":"))
rows = [list(map(float, l.split()[:4])) for l in open(sys.argv[1]) if not l.startswith("#")]
t0 = rows[0][0]
inside = [r for r in rows if start <= r[0] - t0 <= start + duration]
print(f"{sum(math.dist(a[1:], b[1:]) for a, b in zip(inside, inside[1:])):.2f}")
PY
)"
  echo "blackout: ${blackout} (START:DURATION s); the camera moves ${moved} m in the dark" >&2
fi

echo
printf "%-10s %-6s %6s %7s %5s %8s %8s %8s %6s %7s %4s %8s %7s\n" scenario mode frames tracked \
  lost "ATE[m]" "final[m]" "endpt[m]" "endpt%" "scale%" revs "render_s" "run_s"
for r in "${rows[@]}"; do echo "$r"; done
echo "(ATE and final: SE(3)-aligned for stereo, Sim(3) for mono; endpt: the estimate started at"
echo " the true first pose, with the start's scale for mono, error of its last pose, and % of the"
echo " path; scale%: change of the Sim(3) scale from the first to the last 10 s; revs: true"
echo " revisits in revisits.csv; render_s and run_s wall-clock seconds; image scale ${scale};"
echo " outputs in $work)"
