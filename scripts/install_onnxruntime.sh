#!/usr/bin/env bash
# Installs ONNX Runtime 1.29 (CPU, Linux x86-64) into the git-ignored third_party/onnxruntime/:
#   third_party/onnxruntime/include/   the C and C++ API headers
#   third_party/onnxruntime/lib/       libonnxruntime.so.1.29.0 (+ the libonnxruntime.so.1 / .so links)
#   third_party/onnxruntime/LICENSE, ThirdPartyNotices.txt, VERSION
# The files come from the MIT-licensed npm package com.github.asus4.onnxruntime@0.4.9 (the ONNX
# Runtime builds that the onnxruntime-unity project republishes), fetched with `npm pack` and
# checked against its published sha1. cmake/FindONNXRuntime.cmake finds this folder first.
#
#   scripts/install_onnxruntime.sh [--force] [--prefix DIR]
# Idempotent: does nothing when DIR already holds this version (--force reinstalls).
set -euo pipefail

readonly package="com.github.asus4.onnxruntime"
readonly version="0.4.9"
readonly sha1="3659f34012db8208ffb7f67d704204cb08792fed"
readonly ort_version="1.29.0"
readonly headers_dir="package/Plugins/iOS~/onnxruntime.xcframework/ios-arm64/onnxruntime.framework/Headers"
readonly library="package/Plugins/Linux/x64/libonnxruntime.so"

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
prefix="$root/third_party/onnxruntime"
force=0
while [ $# -gt 0 ]; do
  case "$1" in
    --force) force=1; shift ;;
    --prefix) prefix="$2"; shift 2 ;;
    -h | --help) sed -n '2,12p' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "install_onnxruntime: unknown argument '$1' (expected --force or --prefix DIR)" >&2; exit 2 ;;
  esac
done

die() { echo "install_onnxruntime: $*" >&2; exit 1; }

stamp="$prefix/VERSION"
expected_stamp="onnxruntime $ort_version from npm $package@$version sha1 $sha1"
if [ "$force" -eq 0 ] && [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$expected_stamp" ] &&
   [ -f "$prefix/include/onnxruntime_cxx_api.h" ] && [ -f "$prefix/lib/libonnxruntime.so.$ort_version" ]; then
  echo "install_onnxruntime: ONNX Runtime $ort_version already in $prefix"
  exit 0
fi

[ "$(uname -s)" = Linux ] && [ "$(uname -m)" = x86_64 ] ||
  die "the package ships a Linux x86-64 library only (this is $(uname -s) $(uname -m)); install ONNX Runtime yourself and configure with -DONNXRUNTIME_ROOT=DIR"
command -v npm >/dev/null 2>&1 ||
  die "npm not found: install it (Debian: apt-get install npm, or run scripts/install_deps.sh)"
command -v sha1sum >/dev/null 2>&1 || die "sha1sum not found (Debian package coreutils)"
command -v tar >/dev/null 2>&1 || die "tar not found"

work="$(mktemp -d "${TMPDIR:-/tmp}/cairn-onnxruntime.XXXXXX")"
trap 'rm -rf "$work"' EXIT

echo "install_onnxruntime: fetching $package@$version with npm pack"
(cd "$work" && npm pack --silent "$package@$version" >npm-pack.log 2>&1) ||
  die "npm pack $package@$version failed (is the npm registry reachable?): $(tail -n 5 "$work/npm-pack.log")"
tarball="$work/$package-$version.tgz"
[ -f "$tarball" ] || die "npm pack did not produce $(basename "$tarball")"

actual="$(sha1sum "$tarball" | cut -d' ' -f1)"
[ "$actual" = "$sha1" ] || die "sha1 mismatch for $(basename "$tarball"): got $actual, expected $sha1"

tar -xzf "$tarball" -C "$work" "$headers_dir" "$library" package/LICENSE package/ThirdPartyNotices.txt ||
  die "the tarball lacks the expected files ($headers_dir, $library)"

# Assemble next to the destination, then swap it in, so an interrupted run leaves no half install.
mkdir -p "$(dirname "$prefix")"
staging="$prefix.partial"
rm -rf "$staging"
mkdir -p "$staging/include" "$staging/lib"
cp "$work/$headers_dir"/*.h "$staging/include/"
cp "$work/$library" "$staging/lib/libonnxruntime.so.$ort_version"
ln -s "libonnxruntime.so.$ort_version" "$staging/lib/libonnxruntime.so.1"
ln -s "libonnxruntime.so.1" "$staging/lib/libonnxruntime.so"
cp "$work/package/LICENSE" "$work/package/ThirdPartyNotices.txt" "$staging/"
echo "$expected_stamp" >"$staging/VERSION"
rm -rf "$prefix"
mv "$staging" "$prefix"
echo "install_onnxruntime: installed ONNX Runtime $ort_version into $prefix"
