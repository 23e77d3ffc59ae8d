#!/usr/bin/env bash
# Checks that the C++ files differ in nothing from what the repo's .clang-format gives.
# With no arguments: the files changed since the merge base with origin/main when that exists,
# else every tracked C++ file.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
if [ $# -gt 0 ]; then
  files=("$@")
else
  base=$(git merge-base HEAD origin/main 2>/dev/null || true)
  if [ -n "$base" ] && [ "$base" != "$(git rev-parse HEAD)" ]; then
    mapfile -t files < <(git diff --name-only --diff-filter=d "$base" -- '*.h' '*.cc' '*.cpp')
  else
    mapfile -t files < <(git ls-files -- '*.h' '*.cc' '*.cpp')
  fi
fi
[ ${#files[@]} -eq 0 ] && { echo "check_format: no C++ files to check"; exit 0; }
clang-format --dry-run --Werror "${files[@]}"
echo "check_format: ${#files[@]} files formatted as .clang-format says"
