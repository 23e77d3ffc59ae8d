#!/usr/bin/env bash
# Installs the Debian 12 packages that Cairn's build, tests and benchmarks need. Idempotent: does
# nothing when everything is present. Works as root or through sudo.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache clang clang-format clang-tidy universal-ctags
  libeigen3-dev libceres-dev libsuitesparse-dev libopencv-dev libopengv-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libyaml-cpp-dev libcli11-dev libfmt-dev nlohmann-json3-dev
  python3-onnx python3-numpy
  python3-torch python3-pil  # scripts/export_alike.py (ALIKE real weights, benchmark models)
)
# scripts/install_onnxruntime.sh fetches ONNX Runtime with `npm pack`; Debian's nodejs lacks npm
# (a NodeSource nodejs bundles it, and conflicts with Debian's npm package).
command -v npm >/dev/null 2>&1 || packages+=(npm)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#packages[@]} packages present"
  exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
  sudo=()
elif command -v sudo >/dev/null 2>&1; then
  sudo=(sudo)
else
  echo "install_deps: need root or sudo to install: ${missing[*]}" >&2
  exit 1
fi
echo "install_deps: installing ${missing[*]}"
"${sudo[@]}" apt-get update -qq
DEBIAN_FRONTEND=noninteractive "${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
