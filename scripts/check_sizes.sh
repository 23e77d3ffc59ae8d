#!/usr/bin/env bash
# Room sizes (issue 15): fails when a function outside tests/ is longer than MAX_FUNCTION_LINES
# (default 120) or a source file under frontend/ is longer than MAX_FILE_LINES (default 600).
# Function lengths come from universal-ctags (its `end:` field, lambdas not counted separately).
#   scripts/check_sizes.sh [--list N]   (--list: also print the N longest functions)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
max_function="${MAX_FUNCTION_LINES:-120}"
max_file="${MAX_FILE_LINES:-600}"
list=0
[ "${1:-}" = --list ] && list="${2:-20}"
command -v ctags >/dev/null || { echo "check_sizes: universal-ctags is not installed" >&2; exit 2; }

mapfile -t sources < <(git ls-files -- '*.cc' '*.h' | grep -v '^tests/')
lengths="$(ctags --fields=+ne --c++-kinds=f --language-force=C++ -o - "${sources[@]}" 2>/dev/null |
  awk -F'\t' '{ line = 0; end = 0;
    for (i = 4; i <= NF; ++i) { if ($i ~ /^line:/) line = substr($i, 6); if ($i ~ /^end:/) end = substr($i, 5) }
    if (line > 0 && end > 0) print end - line + 1 "\t" $2 ":" line "\t" $1 }' | sort -rn)"
status=0
if [ "$list" != 0 ]; then echo "$lengths" | head -n "$list"; fi
long="$(echo "$lengths" | awk -F'\t' -v m="$max_function" '$1 > m')"
if [ -n "$long" ]; then
  echo "check_sizes: functions over $max_function lines:"; echo "$long"; status=1
fi
for f in $(git ls-files -- 'frontend/*.cc' 'frontend/*.h'); do
  n=$(wc -l < "$f")
  if [ "$n" -gt "$max_file" ]; then echo "check_sizes: $f has $n lines (> $max_file)"; status=1; fi
done
[ "$status" = 0 ] && echo "check_sizes: no function over $max_function lines, no frontend file over $max_file lines"
exit "$status"
