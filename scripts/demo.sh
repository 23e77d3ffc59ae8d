#!/usr/bin/env bash
# The project's main job (README): installs the dependencies, builds Cairn, then `cairn demo`:
# renders a built-in 30 s stereo sequence with sim/, runs stereo SLAM on it and prints the ATE and
# the timing. Outputs and the trajectory plot go to a new ./cairn_demo/<date-time>/ folder unless
# arguments are given (they go to `cairn demo`, e.g. --out DIR --duration 10).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/install_deps.sh"
"$root/scripts/build.sh"
if [ $# -eq 0 ]; then
  set -- --out "cairn_demo/$(date +%Y%m%d-%H%M%S)"
fi
"$root/build/examples/cairn/cairn" demo "$@"
