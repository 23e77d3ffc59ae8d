#!/usr/bin/env bash
# The project's main job (README). Until the SLAM pipeline lands, it builds Cairn and runs the
# factors micro-benchmarks, which print timing for every residual and the IMU preintegration.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/install_deps.sh"
"$root/scripts/build.sh"
"$root/build/benchmarks/factors/cairn_factors_benchmark" "$@"
