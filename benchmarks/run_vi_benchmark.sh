#!/usr/bin/env bash
# Visual-inertial benchmark (issue 13): renders sequences along EuRoC ground-truth trajectories
# with `cairn sim` (synthetic IMU at EuRoC noise, from imu0/sensor.yaml's densities), runs
# `cairn run` on them in stereo and stereo-inertial (deterministic mode), and prints one table:
# ATE (SE(3)), the IMU initialisation (method, time after the first frame, gravity error), the
# final biases, tracking and smoother medians. Also:
#  - V1_01_easy rendered along its ground truth and paired with its REAL 145 s IMU recording
#    (`cairn sim --imu-from`, ../shared/data/euroc_v1_01_easy_micro/mav0/imu0/data.csv);
#  - a blackout variant of MH_01 (BLACKOUT, default 30:1.5 = 1.5 s of black frames at 30 s):
#    inertial-only frames, lost frames, relocalisations, the position error at the end of the
#    blackout;
#  - the real MicroEuroc start (95 real stereo frames + real IMU, nearly at rest).
#
#   benchmarks/run_vi_benchmark.sh [BUILD_DIR] [WORK_DIR]
#   env: DURATION (s, default 60), SCALE (image scale, default 1 = 752x480), SEQUENCES (default
#        "MH_01_easy V1_02_medium V2_02_medium V2_03_difficult"), REAL_IMU=0 (skip V1_01 with the
#        real IMU), REUSE=1 (keep sequences already rendered in WORK_DIR), DATA (default
#        ../shared/data next to the source)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
work="${2:-$(mktemp -d /tmp/cairn_vi_bench.XXXXXX)}"
data="${DATA:-$here/../shared/data}"
duration="${DURATION:-60}"
scale="${SCALE:-1}"
sequences="${SEQUENCES:-MH_01_easy V1_02_medium V2_02_medium V2_03_difficult}"
blackout="${BLACKOUT:-30:1.5}"
cairn="$build/examples/cairn/cairn"
[ -x "$cairn" ] || { echo "no $cairn (build the cairn target)"; exit 1; }
mkdir -p "$work"
rows=()

row() {  # name mode summary.json
  python3 - "$@" <<'PY'
import json, sys
name, mode, path = sys.argv[1:4]
s = json.load(open(path))
ate = s["ate"]["rmse"] if s.get("ate") else float("nan")
imu = s.get("inertial") or {}
init = "-"
if imu.get("initialized"):
    g = imu.get("gravity_error_deg")
    init = f"{imu['method']}@{imu['initialized_after']:.2f}s"
    init += f" g {g:.3f}deg" if g is not None else ""
    init += f" bg {max(abs(x) for x in imu['gyro_bias']):.4f} ba {max(abs(x) for x in imu['accel_bias']):.3f}"
elif imu:
    init = "not initialised"
extra = ""
if s.get("inertial_only_frames", 0) > 0:
    extra = (f" inertial-only {s['inertial_only_frames']} end-err "
             f"{s.get('inertial_only_end_error', float('nan')):.3f} m")
print(f"{name:<26} {mode:<16} {s['frames']:>6} {s['tracked_frames']:>7} {s['lost_frames']:>5} "
      f"{s['relocalizations']:>5} {ate:>8.4f} {s['median_tracking_ms']:>7.2f} "
      f"{s['median_smoother_ms']:>8.2f}  {init}{extra}")
PY
}

run() {  # name folder mode [extra cairn run args]
  local name="$1" folder="$2" mode="$3"
  shift 3
  echo "  $name $mode ..." >&2
  "$cairn" run --dataset euroc --path "$folder" --mode "$mode" --deterministic --quiet --force \
    --out "$work/$name.$mode" "$@" > "$work/$name.$mode.log"
  rows+=("$(row "$name" "$mode" "$work/$name.$mode/summary.json")")
}

render() {  # name trajectory [extra cairn sim args]
  local name="$1" gt="$2"
  shift 2
  if [ "${REUSE:-0}" = 1 ] && [ -f "$work/$name/groundtruth.txt" ]; then
    echo "reusing $work/$name" >&2
    return
  fi
  echo "rendering $name ..." >&2
  "$cairn" sim --out "$work/$name" --trajectory "$gt" --force --image-scale "$scale" "$@" \
    > "$work/$name.sim.log"
}

gt_dir="$data/euroc_tumvi_groundtruth_openvins/euroc_mav"
for seq in $sequences; do
  render "$seq" "$gt_dir/$seq.txt" --duration "$duration"
  for mode in stereo stereo-inertial; do run "$seq(sim)" "$work/$seq" "$mode"; done
done

render "MH_01_blackout" "$gt_dir/MH_01_easy.txt" --duration "$duration" --blackout "$blackout"
for mode in stereo stereo-inertial; do run "MH_01_blackout(sim)" "$work/MH_01_blackout" "$mode"; done

micro="$data/euroc_v1_01_easy_micro"
if [ "${REAL_IMU:-1}" = 1 ] && [ -d "$micro" ]; then
  render "V1_01_real_imu" "$gt_dir/V1_01_easy.txt" --imu-from "$micro/mav0/imu0/data.csv"
  for mode in stereo stereo-inertial; do run "V1_01_real_imu(sim)" "$work/V1_01_real_imu" "$mode"; done
fi
if [ -d "$micro" ]; then
  for mode in stereo stereo-inertial; do
    run "MicroEuroc(real)" "$micro" "$mode" \
      --ground-truth "$micro/groundtruth/V1_01_easy_vicon2gt_tum.txt"
  done
fi

echo
echo "stereo vs stereo-inertial (SE(3)-aligned ATE, deterministic; images $scale x 752x480)"
printf "%-26s %-16s %6s %7s %5s %5s %8s %7s %8s  %s\n" sequence mode frames tracked lost reloc \
  "ATE[m]" "trk[ms]" "smo[ms]" "IMU init (method@s, gravity error, |bias| max)"
for r in "${rows[@]}"; do echo "$r"; done
echo "outputs in $work"
