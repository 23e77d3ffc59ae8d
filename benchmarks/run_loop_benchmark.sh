#!/usr/bin/env bash
# Loop-closure benchmark (issue 12): renders the long_loop and aliasing scenarios and a blackout
# variant of the default sequence with `cairn sim`, runs `cairn run` on them (stereo and mono,
# deterministic mode) and prints one table: ATE, final-position drift (the last pose after the
# alignment), the end-point error of the estimate started at the true first pose (`cairn eval
# drift`, eval/drift.h), scale drift (mono), tracked frames, the number of true revisits
# (revisits.csv of `cairn sim`) and the render and run times.
#
#   benchmarks/run_loop_benchmark.sh [BUILD_DIR] [WORK_DIR]
# With LOOPS="off on" (the default) every run is made twice: without place recognition, and with
# loop closing (place_recognition: bow with the default vocabulary); the "on" rows add the loops
# accepted / verified and the FALSE loops: accepted loops whose relative pose is off the ground
# truth by more than 0.2 m or 5 degrees (mono: translation scaled by the run's path-length ratio).
#
#   env: SCALE (image scale, default 0.5 = 376x240), SCENARIOS (default "long_loop aliasing
#        blackout"), MODES (default "stereo mono"), LOOPS (default "off on"), REUSE=1 (keep sequences already rendered in
#        WORK_DIR), BLACKOUT (default 8:2, START:DURATION seconds of the blackout scenario),
#        BLACKOUT_DURATION (default 20 s of the default procedural sequence)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
work="${2:-$(mktemp -d /tmp/cairn_loop_bench.XXXXXX)}"
scale="${SCALE:-0.5}"
scenarios="${SCENARIOS:-long_loop aliasing blackout}"
modes="${MODES:-stereo mono}"
loops="${LOOPS:-off on}"
blackout="${BLACKOUT:-8:2}"
blackout_duration="${BLACKOUT_DURATION:-20}"
cairn="$build/examples/cairn/cairn"
[ -x "$cairn" ] || { echo "no $cairn (build the cairn target)"; exit 1; }
mkdir -p "$work"
rows=()
printf 'place_recognition:\n  plugin: bow\n  options:\n    vocabulary: default\n' > "$work/loop.yaml"

# Seconds of wall-clock time of a command, its output to a log: seconds LOG COMMAND...
seconds() {
  local log="$1"; shift
  local start end
  start=$(date +%s.%N)
  "$@" > "$log" 2>&1 || { echo "failed: $* (see $log)" >&2; tail -5 "$log" >&2; return 1; }
  end=$(date +%s.%N)
  python3 -c "print(f'{$end - $start:.1f}')"
}

# One table row: name mode loop sequence_dir run_dir render_s run_s
row() {
  local name="$1" mode="$2" loop="$3" seq="$4" run="$5" render_s="$6" run_s="$7"
  local align=se3
  [ "$mode" = mono ] && align=sim3
  local drift
  drift="$("$cairn" eval drift --gt "$seq/groundtruth.txt" --est "$run/trajectory.txt" \
    --align "$align" --json 2>/dev/null || echo '{}')"
  python3 - "$name" "$mode" "$run/summary.json" "$seq/revisits.csv" "$render_s" "$run_s" \
    "$drift" "$loop" "$run/loops.csv" "$seq/groundtruth.txt" "$run/trajectory.txt" <<'PY'
import bisect, csv, json, math, os, sys
name, mode, summary, revisits, render_s, run_s, drift, loop, loops_csv, gt_path, est_path = sys.argv[1:12]

def read_tum(path):
    rows = [list(map(float, l.split()[:8])) for l in open(path) if l.strip() and not l.startswith("#")]
    return [r[0] for r in rows], rows

def qmul(a, b):  # [x y z w]
    ax, ay, az, aw = a; bx, by, bz, bw = b
    return [aw*bx + ax*bw + ay*bz - az*by, aw*by - ax*bz + ay*bw + az*bx,
            aw*bz + ax*by - ay*bx + az*bw, aw*bw - ax*bx - ay*by - az*bz]

def qinv(q): return [-q[0], -q[1], -q[2], q[3]]

def qrot(q, v):
    return qmul(qmul(q, list(v) + [0.0]), qinv(q))[:3]

def angle_deg(q):
    return math.degrees(2 * math.atan2(math.sqrt(q[0]**2 + q[1]**2 + q[2]**2), abs(q[3])))

def pose_at(times, rows, t):
    i = min(max(bisect.bisect_left(times, t), 0), len(times) - 1)
    if i > 0 and abs(times[i - 1] - t) < abs(times[i] - t): i -= 1
    return rows[i][1:4], rows[i][4:8]

def relative(a, b):  # a^-1 b for (t, q) poses
    (ta, qa), (tb, qb) = a, b
    return qrot(qinv(qa), [tb[k] - ta[k] for k in range(3)]), qmul(qinv(qa), qb)

def path_length(rows):
    return sum(math.dist(p[1:4], q[1:4]) for p, q in zip(rows, rows[1:]))

def false_loops():
    if not os.path.exists(loops_csv): return 0, 0, 0
    gt_t, gt = read_tum(gt_path)
    scale = 1.0
    if mode == "mono":
        est_t, est = read_tum(est_path)
        matched = [gt[min(max(bisect.bisect_left(gt_t, t), 0), len(gt) - 1)] for t in est_t]
        scale = path_length(matched) / max(path_length(est), 1e-9)
    accepted = verified = wrong = 0
    for r in csv.DictReader(open(loops_csv)):
        verified += 1
        if r["accepted"] != "1": continue
        accepted += 1
        t_gt, q_gt = relative(pose_at(gt_t, gt, float(r["match_timestamp"])), pose_at(gt_t, gt, float(r["timestamp"])))
        t_est = [scale * float(r[k]) for k in ("tx", "ty", "tz")]
        q_est = [float(r[k]) for k in ("qx", "qy", "qz", "qw")]
        if math.dist(t_gt, t_est) > 0.2 or angle_deg(qmul(qinv(q_gt), q_est)) > 5.0: wrong += 1
    return accepted, verified, wrong

s = json.load(open(summary))
d = json.loads(drift)
nan = float("nan")
ate = s["ate"]["rmse"] if s.get("ate") else nan
n_revisits = sum(1 for line in open(revisits) if line.strip() and not line.startswith("#"))
scale = f"{d['scale_drift_percent']:7.1f}" if mode == "mono" and d else "      -"
loops = "      -       -"
if loop == "on":
    accepted, verified, wrong = false_loops()
    loops = f"{accepted:>3}/{verified:<3} {wrong:>7}"
print(f"{name:<10} {mode:<6} {loop:<4} {loops} {s['frames']:>6} {s['tracked_frames']:>7} {s['lost_frames']:>5} "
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
    for loop in $loops; do
      echo "  $name $mode loop $loop ..." >&2
      config=()
      [ "$loop" = on ] && config=(--config "$work/loop.yaml")
      run="$work/$name.$mode.loop_$loop"
      run_s="$(seconds "$run.log" "$cairn" run --dataset euroc --path "$out" "${config[@]}" \
        --mode "$mode" --deterministic --quiet --force --out "$run")" || continue
      rows+=("$(row "$name" "$mode" "$loop" "$out" "$run" "$render_s" "$run_s")")
    done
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
printf "%-10s %-6s %-4s %7s %7s %6s %7s %5s %8s %8s %8s %6s %7s %4s %8s %7s\n" scenario mode loop \
  "loops" "false" frames tracked lost "ATE[m]" "final[m]" "endpt[m]" "endpt%" "scale%" revs "render_s" "run_s"
for r in "${rows[@]}"; do echo "$r"; done
echo "(ATE and final: SE(3)-aligned for stereo, Sim(3) for mono; endpt: the estimate started at"
echo " the true first pose, with the start's scale for mono, error of its last pose, and % of the"
echo " path; scale%: change of the Sim(3) scale from the first to the last 10 s; revs: true"
echo " revisits in revisits.csv; loops: accepted/verified candidates; false: accepted loops off"
echo " the ground truth by > 0.2 m or > 5 deg; render_s and run_s wall-clock seconds; image scale ${scale};"
echo " outputs in $work)"
