#!/usr/bin/env bash
# `cairn run` under SIGINT and SIGTERM: the first signal stops the input, the run drains, writes
# every output whole (summary.json status "interrupted") and exits 128 + signal.
#   cairn_run_interrupt_test.sh CAIRN_BINARY
set -euo pipefail
cairn="$1"
work="$(mktemp -d "${TMPDIR:-/tmp}/cairn_interrupt.XXXXXX")"
trap 'rm -rf "$work"' EXIT
fail() { echo "cairn_run_interrupt: $*" >&2; exit 1; }

"$cairn" sim --out "$work/seq" --duration 12 --image-scale 0.3 > /dev/null
for sig in INT TERM; do
  out="$work/out_$sig"
  log="$work/log_$sig"
  # Fed at camera rate, the run lasts the 12 s of the sequence (sanitizer builds drop frames).
  "$cairn" run --dataset euroc --path "$work/seq" --out "$out" --realtime-rate 1 --quiet \
    > "$log" 2>&1 &
  pid=$!
  for _ in $(seq 100); do grep -q "^cairn run:" "$log" && break; sleep 0.1; done
  sleep 3
  kill -s "$sig" "$pid"
  status=0
  wait "$pid" || status=$?
  expected=$((128 + $(kill -l "$sig")))
  [ "$status" = "$expected" ] || { cat "$log"; fail "SIG$sig: exit status $status, expected $expected"; }
  grep -q "interrupted after" "$log" || { cat "$log"; fail "SIG$sig: no interrupt message"; }
  python3 - "$out/summary.json" <<'PY' || fail "SIG$sig: bad summary.json"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["status"] == "interrupted", s["status"]
assert 0 < s["frames"] < 241, s["frames"]
PY
  awk '!/^#/ && NF != 8 { bad = 1 } END { exit bad }' "$out/trajectory.txt" ||
    fail "SIG$sig: trajectory.txt has a partial line"
  [ "$(grep -vc '^#' "$out/trajectory.txt")" -gt 0 ] || fail "SIG$sig: empty trajectory"
  if ls "$out" | grep -q -e '\.tmp\.' -e '\.partial$'; then fail "SIG$sig: a temporary file was left"; fi
  [ "$(grep -c ',ok,' "$out/frames.csv")" -gt 0 ] || fail "SIG$sig: frames.csv lists no tracked frame"
done
echo "cairn_run_interrupt: SIGINT and SIGTERM drained and wrote every output"
