#!/usr/bin/env bash
# Acceptance benchmark of the visual SLAM pipeline (issue 5): renders sequences along EuRoC
# ground-truth trajectories with `cairn sim`, runs `cairn run` on them (stereo, RGB-D, mono;
# deterministic mode) and on the real-image data, and prints one table.
#
#   benchmarks/run_slam_benchmark.sh [BUILD_DIR] [WORK_DIR]
#   env: DURATION (s, default 60), SCALE (image scale, default 1 = 752x480), SEQUENCES,
#        REUSE=1 (keep sequences already rendered in WORK_DIR),
#        MODES (default "stereo rgbd mono"), DATA (default ../shared/data next to the source)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$here/build}"
work="${2:-$(mktemp -d /tmp/cairn_slam_bench.XXXXXX)}"
data="${DATA:-$here/../shared/data}"
duration="${DURATION:-60}"
scale="${SCALE:-1}"
sequences="${SEQUENCES:-MH_01_easy V1_02_medium V2_02_medium}"
modes="${MODES:-stereo rgbd mono}"
cairn="$build/examples/cairn/cairn"
[ -x "$cairn" ] || { echo "no $cairn (build the cairn target)"; exit 1; }
mkdir -p "$work"
rows=()

row() {  # name mode summary.json [extra]
  python3 - "$@" <<'PY'
import json, sys
name, mode, path = sys.argv[1:4]
extra = sys.argv[4] if len(sys.argv) > 4 else ""
s = json.load(open(path))
ate = s["ate"]["rmse"] if s.get("ate") else float("nan")
g = lambda k: s.get(k, float("nan"))
print(f"{name:<22} {mode:<7} {s['frames']:>6} {s['tracked_frames']:>7} {s['lost_frames']:>5} "
      f"{s['keyframes']:>4} {g('keyframes_per_minute'):>6.1f} {ate:>9.4f} "
      f"{s['median_tracking_ms']:>8.2f} {s['p95_tracking_ms']:>8.2f} "
      f"{s['median_smoother_ms']:>9.2f} {s['p95_smoother_ms']:>8.2f} "
      f"{g('median_smoother_cpu_ms'):>8.2f} {g('p95_smoother_cpu_ms'):>8.2f} "
      f"{g('smoother_cpu_seconds_per_minute'):>8.2f}  {extra}")
PY
}

for seq in $sequences; do
  gt="$data/euroc_tumvi_groundtruth_openvins/euroc_mav/$seq.txt"
  out="$work/$seq"
  if [ "${REUSE:-0}" = 1 ] && [ -f "$out/groundtruth.txt" ]; then
    echo "reusing $out" >&2
  else
    echo "rendering $seq (${duration} s, scale $scale) ..." >&2
    "$cairn" sim --out "$out" --trajectory "$gt" --duration "$duration" --depth --force \
      --image-scale "$scale" > "$work/$seq.sim.log"
  fi
  for mode in $modes; do
    echo "  $seq $mode ..." >&2
    if [ "$mode" = rgbd ]; then
      "$cairn" run --dataset tum --path "$out/rgbd" --mode rgbd --deterministic --quiet --force \
        --calibration "$out/rgbd/rig.yaml" \
        --out "$work/$seq.$mode" > "$work/$seq.$mode.log"
    else
      "$cairn" run --dataset euroc --path "$out" --mode "$mode" --deterministic --quiet --force \
        --out "$work/$seq.$mode" > "$work/$seq.$mode.log"
    fi
    rows+=("$(row "$seq(sim)" "$mode" "$work/$seq.$mode/summary.json")")
  done
done

micro="$data/euroc_v1_01_easy_micro"
if [ -d "$micro" ]; then
  echo "  euroc_v1_01_easy_micro stereo ..." >&2
  "$cairn" run --dataset euroc --path "$micro" --mode stereo --deterministic --quiet --force \
    --ground-truth "$micro/groundtruth/V1_01_easy_vicon2gt.csv" --out "$work/micro" \
    > "$work/micro.log"
  rows+=("$(row "V1_01_micro(real)" stereo "$work/micro/summary.json")")
fi

kitti="$data/kitti_odometry_00_first_frames"
if [ -d "$kitti" ]; then
  # The folder holds frames 0-5 and 100-119: stream indices 6..25 are frames 100-119.
  echo "  kitti 00 frames 100-119 mono ..." >&2
  "$cairn" run --dataset kitti --path "$kitti" --mode mono --deterministic --quiet --force \
    --calibration "$kitti/gtsam_VO_calibration00.txt" --times "$kitti/times_00.txt" \
    --ground-truth "$kitti/poses_00.txt" --first 6 --frames 20 --out "$work/kitti" \
    > "$work/kitti.log" || true
  if [ -f "$work/kitti/summary.json" ]; then
    rel="$(python3 - "$work/kitti/trajectory.txt" "$kitti/poses_00.txt" "$kitti/times_00.txt" <<'PY'
import math, sys
def qmat(x, y, z, w):
    return [[1-2*(y*y+z*z), 2*(x*y-z*w), 2*(x*z+y*w)], [2*(x*y+z*w), 1-2*(x*x+z*z), 2*(y*z-x*w)],
            [2*(x*z-y*w), 2*(y*z+x*w), 1-2*(x*x+y*y)]]
def mul(A, B): return [[sum(A[i][k]*B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
def tr(A): return [list(r) for r in zip(*A)]
def mv(A, v): return [sum(A[i][k]*v[k] for k in range(3)) for i in range(3)]
def angle(R): return math.degrees(math.acos(max(-1, min(1, (R[0][0]+R[1][1]+R[2][2]-1)/2))))
def rel(Ta, Tb):  # Ta^-1 Tb
    Ra, ta = Ta; Rb, tb = Tb
    RaT = tr(Ra); return mul(RaT, Rb), mv(RaT, [tb[i]-ta[i] for i in range(3)])
est = {}
for line in open(sys.argv[1]):
    if line.startswith('#') or not line.strip(): continue
    v = list(map(float, line.split())); est[round(v[0], 3)] = (qmat(*v[4:8]), v[1:4])
times = [float(l) for l in open(sys.argv[3]) if l.strip()]
gt = {}
for i, line in enumerate(open(sys.argv[2])):
    v = list(map(float, line.split()))
    gt[round(times[i], 3)] = ([v[0:3], v[4:7], v[8:11]], [v[3], v[7], v[11]])
ts = sorted(t for t in est if t in gt)
rot, direction = [], []
for a, b in zip(ts, ts[1:]):
    Re, te = rel(est[a], est[b]); Rg, tg = rel(gt[a], gt[b])
    rot.append(angle(mul(tr(Rg), Re)))
    ne, ng = math.sqrt(sum(x*x for x in te)), math.sqrt(sum(x*x for x in tg))
    if ne > 0 and ng > 0:
        c = sum(te[i]*tg[i] for i in range(3)) / (ne*ng)
        direction.append(math.degrees(math.acos(max(-1, min(1, c)))))
med = lambda v: sorted(v)[len(v)//2] if v else float('nan')
print(f"rel.rot median {med(rot):.3f} deg, trans.dir median {med(direction):.3f} deg ({len(rot)} pairs)")
PY
)"
    rows+=("$(row "KITTI00_100-119(real)" mono "$work/kitti/summary.json" "$rel")")
  fi
fi

echo
printf "%-22s %-7s %6s %7s %5s %4s %6s %9s %8s %8s %9s %8s %8s %8s %8s  %s\n" sequence mode frames \
  tracked lost kfs "kf/min" "ATE[m]" "trk_med" "trk_p95" "smooth_ms" "sm_p95" "cpu_med" "cpu_p95" \
  "cpu_s/min" "notes"
for r in "${rows[@]}"; do echo "$r"; done
echo "(ATE: SE(3)-aligned for stereo/RGB-D, Sim(3) for mono; tracking ms per frame; smoother ms per"
echo " keyframe, wall (median, p95) and thread CPU (median, p95); cpu_s/min: smoother CPU seconds per"
echo " minute of sequence; deterministic mode; duration ${duration} s, image scale ${scale}; outputs in $work)"
