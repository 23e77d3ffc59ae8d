#!/usr/bin/env bash
# Fault-injection matrix for `cairn run` (issue 14): one small rendered stereo sequence (1 s,
# 0.3 scale), a corrupted copy per row. Each row asserts the exit status, a message and
# that every output present is complete and parseable (summary.json parses and names the
# status, trajectory.txt has only whole 8-column lines, no temporary file is left).
#   cairn_run_fault_matrix_test.sh CAIRN_BINARY
set -euo pipefail
cairn="$1"
work="$(mktemp -d "${TMPDIR:-/tmp}/cairn_faults.XXXXXX")"
trap 'chmod -R u+w "$work" 2>/dev/null; rm -rf "$work"' EXIT
fail() { echo "cairn_run_fault_matrix: $*" >&2; exit 1; }

"$cairn" sim --out "$work/seq" --duration 1 --image-scale 0.3 --force > /dev/null
csv() { echo "$1/mav0/cam0/data.csv"; }
nth_image() { sed -n "$(($2 + 1))p" "$(csv "$1")" | cut -d, -f2 | tr -d '\r'; }

# Every output present in $1 is whole; summary.json (when present) has status $2.
check_outputs() {
  local out="$1" status="$2"
  if [ -d "$out" ] && ls -A "$out" | grep -q -e '\.tmp' -e '\.partial$'; then
    fail "$row: a temporary file was left in $out"
  fi
  if [ -f "$out/summary.json" ]; then
    python3 - "$out/summary.json" "$status" <<'PY' || fail "$row: bad summary.json"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["status"] == sys.argv[2], (s["status"], sys.argv[2])
PY
  fi
  if [ -f "$out/trajectory.txt" ]; then
    awk '!/^#/ && NF != 8 { bad = 1 } END { exit bad }' "$out/trajectory.txt" ||
      fail "$row: trajectory.txt has a partial line"
  fi
}

# row NAME EXPECTED_EXIT MESSAGE_REGEX SUMMARY_STATUS SETUP [EXTRA cairn run ARGS...]
# SETUP is a function run on a fresh copy "$seq" (and the output folder "$out") first.
row() {
  row="$1"; local expected="$2" message="$3" status="$4" setup="$5"; shift 5
  seq="$work/$row/seq"; out="$work/$row/out"
  mkdir -p "$work/$row"; cp -r "$work/seq" "$seq"
  "$setup"
  local rc=0
  "$cairn" run --dataset euroc --path "$seq" --out "$out" --deterministic --quiet "$@" \
    > "$work/$row/log" 2>&1 || rc=$?
  [ "$rc" = "$expected" ] || { cat "$work/$row/log"; fail "$row: exit $rc, expected $expected"; }
  grep -Eq "$message" "$work/$row/log" || { cat "$work/$row/log"; fail "$row: no '$message'"; }
  check_outputs "$out" "$status"
  echo "cairn_run_fault_matrix: $row: exit $rc, '$message'"
}

clean() { :; }
missing_image() { rm "$seq/mav0/cam0/data/$(nth_image "$seq" 3)"; }
corrupt_image() {
  local f="$seq/mav0/cam0/data/$(nth_image "$seq" 3)"
  head -c 100 "$f" > "$f.cut" && mv "$f.cut" "$f"
}
duplicate_timestamp() {
  local f; f="$(csv "$seq")"
  { sed -n '1,4p' "$f"; sed -n '4p' "$f"; sed -n '5,$p' "$f"; } > "$f.new" && mv "$f.new" "$f"
}
out_of_order() {
  local f; f="$(csv "$seq")"
  { sed -n '1,3p' "$f"; sed -n '5p' "$f"; sed -n '4p' "$f"; sed -n '6,$p' "$f"; } > "$f.new"
  mv "$f.new" "$f"
}
# cam0/data.csv cut at a line boundary after 6 rows: cam1's other 15 rows are dropped, reported.
truncated_index() { local f; f="$(csv "$seq")"; head -n 7 "$f" > "$f.new" && mv "$f.new" "$f"; }
# cut inside a row: an error at that line.
cut_mid_line() { local f; f="$(csv "$seq")"; head -c 100 "$f" > "$f.new" && mv "$f.new" "$f"; }
read_only_output() { mkdir -p "$out" && chmod a-w "$out"; }
earlier_run() {
  "$cairn" run --dataset euroc --path "$seq" --out "$out" --deterministic --quiet > /dev/null
  cp "$out/summary.json" "$work/$row/earlier_summary.json"
}

row clean 0 "frames [0-9]+, tracked" complete clean
row missing_image 1 "cam0/data.csv:4: image '.*' does not exist" none missing_image
row corrupt_image 0 "warning: .*cam0/data.csv:4: cannot decode image" complete corrupt_image
row duplicate_timestamp 1 "cam0/data.csv:5: duplicate timestamp" none duplicate_timestamp
row out_of_order 1 "cam0/data.csv:5: non-monotonic timestamp" none out_of_order
row truncated_index 0 "warning: .*cam1/data.csv:8: 15 of 21 rows dropped: outside the time common" complete truncated_index
row cut_mid_line 1 "cam0/data.csv:[0-9]+: " none cut_mid_line
if [ "$(id -u)" != 0 ]; then  # root writes into read-only folders
  row read_only_output 1 "cannot|Permission denied" none read_only_output
fi
# A --force rerun that fails before its first frame (a bad mode) keeps the earlier outputs.
row failing_force_rerun 1 "mono-inertial is not available" complete earlier_run --force --mode mono-inertial
cmp -s "$work/failing_force_rerun/earlier_summary.json" "$work/failing_force_rerun/out/summary.json" ||
  fail "failing_force_rerun: summary.json changed"
# A sequence dark throughout: every image replaced by a black frame of a rendered blackout.
"$cairn" sim --out "$work/dark_seq" --duration 1 --image-scale 0.3 --blackout 0:0.5 --force > /dev/null
dark() {
  local black; black="$work/dark_seq/mav0/cam0/data/$(nth_image "$work/dark_seq" 1)"
  for f in "$seq"/mav0/cam*/data/*.png; do cp "$black" "$f"; done
}
row dark_throughout 1 "no frame was tracked .*fewer than 20 features \(dark, blank or textureless" error dark
# A full disk: files limited to 1 KiB (SIGXFSZ ignored, so writes fail with EFBIG).
row="full_disk"; seq="$work/seq"; out="$work/full_disk/out"; mkdir -p "$work/full_disk"
rc=0
(trap '' XFSZ; ulimit -f 1; "$cairn" run --dataset euroc --path "$seq" --out "$out" \
  --deterministic --quiet) > "$work/full_disk/log" 2>&1 || rc=$?
[ "$rc" != 0 ] || { cat "$work/full_disk/log"; fail "full_disk: exit 0"; }
grep -Eq "File too large|cannot write|write" "$work/full_disk/log" ||
  { cat "$work/full_disk/log"; fail "full_disk: no write error named"; }
if [ -d "$out" ] && ls -A "$out" | grep -q -e '\.tmp' -e '\.partial$'; then fail "full_disk: temporary file left"; fi
[ ! -f "$out/trajectory.txt" ] || awk '!/^#/ && NF != 8 { bad = 1 } END { exit bad }' "$out/trajectory.txt" ||
  fail "full_disk: partial trajectory"
echo "cairn_run_fault_matrix: full_disk: exit $rc, '$(grep -E "File too large|cannot write|write" "$work/full_disk/log" | head -1)'"
echo "cairn_run_fault_matrix: every row passed"
