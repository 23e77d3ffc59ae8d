#!/usr/bin/env bash
# clang-tidy with the repository's .clang-tidy over every Cairn source file of a build's
# compile_commands.json (headers through its HeaderFilterRegex); fails on any finding.
#   scripts/check_tidy.sh [BUILD_DIR] [-j JOBS] [--no-cache] [--files REGEX]
# (default: build, -j nproc, every file; --files: only sources whose path matches REGEX)
# Incremental: a file's result is cached under ${CAIRN_TIDY_CACHE:-~/.cache/cairn-clang-tidy},
# keyed by the SHA-256 of the file, of every project header it includes (ninja's dependency log
# of the build), its compile command, .clang-tidy and the clang-tidy version. A fresh machine
# checks everything; afterwards only what a change can affect. Findings are never cached as
# clean: a cached result is replayed, findings included.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build_dir="$root/build"
jobs="$(nproc)"
use_cache=1
files_regex=""
while [ $# -gt 0 ]; do
  case "$1" in
    -j) jobs="$2"; shift 2 ;;
    --no-cache) use_cache=0; shift ;;
    --files) files_regex="$2"; shift 2 ;;
    *) build_dir="$(cd "$1" && pwd)"; shift ;;
  esac
done
tidy="${CLANG_TIDY:-clang-tidy}"
command -v "$tidy" >/dev/null || { echo "check_tidy: $tidy not found (apt-get install clang-tidy)" >&2; exit 1; }
[ -f "$build_dir/compile_commands.json" ] || { echo "check_tidy: no $build_dir/compile_commands.json" >&2; exit 1; }
cache="${CAIRN_TIDY_CACHE:-$HOME/.cache/cairn-clang-tidy}"
mkdir -p "$cache"
work="$(mktemp -d)"
trap '[ -n "${CAIRN_TIDY_KEEP:-}" ] || rm -rf "$work"' EXIT

# One line per source file: "<file>\t<object>\t<sha256 of its compile command>".
python3 - "$root" "$build_dir" "$files_regex" >"$work/files" <<'PY'
import hashlib, json, os, re, sys
root, build, pattern = sys.argv[1], sys.argv[2], sys.argv[3]
for e in json.load(open(os.path.join(build, "compile_commands.json"))):
    f = os.path.realpath(os.path.join(e["directory"], e["file"]))
    rel = f[len(root) + 1:]
    # Generated (in a build folder: build/, build-asan/, ...) or vendored code.
    if not f.startswith(root + "/") or f.startswith(build + "/") or rel.startswith("build"):
        continue
    if rel.startswith("third_party/") or "/third_party/" in rel:
        continue
    if pattern and not re.search(pattern, f):
        continue
    cmd = e.get("command") or " ".join(e["arguments"])
    out = e.get("output") or cmd.split(" -o ")[1].split()[0]
    # Keyed without the checkout's path, so that clones in other folders share the cache.
    key = cmd.replace(root, "@ROOT@")
    print(f"{f}\t{out}\t{hashlib.sha256(key.encode()).hexdigest()}")
PY
# The project headers each object depends on, from ninja's log (empty when not yet built: such a
# file is checked, not cached).
(cd "$build_dir" && ninja -t deps 2>/dev/null) >"$work/deps" || true
version_key="$("$tidy" --version | sha256sum | cut -c1-64)$(sha256sum "$root/.clang-tidy" | cut -c1-64)"

python3 - "$root" "$work/files" "$work/deps" "$build_dir" "$version_key" >"$work/keys" <<'PY'
import hashlib, os, sys
root, files, deps, build, version = sys.argv[1:6]
headers, current = {}, None
for line in open(deps):
    if line and not line[0].isspace():
        current = line.split(":")[0]
        headers[current] = []
    elif current and line.strip():
        p = os.path.realpath(os.path.join(build, line.strip()))
        if p.startswith(root + "/") and "/third_party/" not in p and p.endswith((".h", ".hpp")):
            headers[current].append(p)
digest = {}
def sha(path):
    if path not in digest:
        digest[path] = hashlib.sha256(open(path, "rb").read()).hexdigest()
    return digest[path]
for line in open(files):
    f, obj, cmd = line.rstrip("\n").split("\t")
    h = hashlib.sha256((version + cmd + os.path.relpath(f, root) + sha(f)).encode())
    if obj not in headers:
        print(f"{f}\t-")  # unknown dependencies: always checked
        continue
    for p in sorted(set(headers[obj])):
        if os.path.exists(p):
            h.update((os.path.relpath(p, root) + sha(p)).encode())
    print(f"{f}\t{h.hexdigest()}")
PY

tidy_one() {
  local file="$1" key="$2" out status=0
  if [ "$use_cache" = 1 ] && [ "$key" != - ] && [ -f "$cache/$key" ]; then
    sed "s|@ROOT@|$root|g" "$cache/$key"
    echo hit >>"$work/hits"
    return
  fi
  out="$("$tidy" -p "$build_dir" --quiet "$file" 2>&1)" || status=$?
  out="$(printf '%s\n' "$out" | grep -v "warnings\? generated\|^Suppressed \|-header-filter\|-system-headers" || true)"
  [ -n "$out" ] && printf '%s\n' "$out"
  echo run >>"$work/runs"
  # clang-tidy fails on a compile error (reported as a finding) or a crash (no finding): neither
  # is cached, and a failure without findings fails the check by itself.
  if [ "$status" != 0 ]; then
    printf '%s\t%s\n' "$file" "$status" >>"$work/failed"
    return
  fi
  if [ "$key" != - ]; then
    printf '%s' "${out:+$out
}" | sed "s|$root|@ROOT@|g" >"$cache/$key.$$" && mv "$cache/$key.$$" "$cache/$key"
  fi
}
export -f tidy_one
export tidy build_dir cache work use_cache root
start=$SECONDS
n="$(wc -l <"$work/keys")"
tr '\t' '\n' <"$work/keys" | xargs -d '\n' -n 2 -P "$jobs" bash -c 'tidy_one "$1" "$2"' _ >"$work/log"
# The same header seen from several files is reported once.
findings="$(grep -E '^/.*: (warning|error):' "$work/log" | sort -u || true)"
hits="$( [ -f "$work/hits" ] && wc -l <"$work/hits" || echo 0)"
runs="$( [ -f "$work/runs" ] && wc -l <"$work/runs" || echo 0)"
echo "check_tidy: $n files ($runs checked, $hits cached) in $((SECONDS - start)) s"
if [ -z "$findings" ] && [ -f "$work/failed" ]; then
  cat "$work/log"
  echo "check_tidy: clang-tidy failed without a finding (exit status) on:" >&2
  sed "s|^$root/||" "$work/failed" >&2
  exit 1
fi
if [ -n "$findings" ]; then
  cat "$work/log"
  echo "check_tidy: $(printf '%s\n' "$findings" | wc -l) findings:" >&2
  printf '%s\n' "$findings" | sed "s|^$root/||" >&2
  exit 1
fi
echo "check_tidy: clean"
