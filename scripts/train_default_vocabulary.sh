#!/usr/bin/env bash
# Trains Cairn's default ORB vocabulary (k = 10, L = 6) from images the project renders itself:
# `cairn sim` over four textured default worlds (seeds 1..4, the built-in procedural trajectory,
# 20 s at 4 Hz: 81 left images each, 324 in all), ORB with 1000 features, the 500 strongest per
# image. The training set is documented in docs/place_recognition.md.
#   scripts/train_default_vocabulary.sh [--cairn BIN] [--out FILE] [--work DIR] [--force]
# Defaults: BIN = build/examples/cairn/cairn, FILE = build/share/cairn/orb_vocabulary.cvoc, DIR a
# temporary folder (removed afterwards). The CMake target cairn_default_vocabulary runs it.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cairn="$root/build/examples/cairn/cairn"
out="$root/build/share/cairn/orb_vocabulary.cvoc"
work=""
force=()
while [ $# -gt 0 ]; do
  case "$1" in
    --cairn) cairn="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --work) work="$2"; shift 2 ;;
    --force) force=(--force); shift ;;
    *) echo "train_default_vocabulary.sh: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ -x "$cairn" ] || { echo "train_default_vocabulary.sh: $cairn not built (scripts/build.sh --target cairn)" >&2; exit 2; }
if [ -e "$out" ] && [ ${#force[@]} -eq 0 ]; then
  echo "train_default_vocabulary.sh: $out exists; pass --force to overwrite it" >&2
  exit 1
fi
cleanup=""
if [ -z "$work" ]; then
  work="$(mktemp -d)"
  cleanup="$work"
fi
trap '[ -n "$cleanup" ] && rm -rf "$cleanup"' EXIT
mkdir -p "$(dirname "$out")"

image_dirs=()
for seed in 1 2 3 4; do
  seq="$work/world_$seed"
  if [ ! -d "$seq/mav0/cam0/data" ]; then
    "$cairn" sim --out "$seq" --seed "$seed" --duration 20 --camera-rate 4 --force >/dev/null
  fi
  image_dirs+=("$seq/mav0/cam0/data")
done
"$cairn" vocab train --images "${image_dirs[@]}" --features orb \
  --feature-option num_features=1000 --max-descriptors 500 --k 10 --levels 6 --seed 0 \
  --out "$out" "${force[@]}"
