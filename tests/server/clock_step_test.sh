#!/usr/bin/env bash
# Real-time streams keep their pace when the server's wall clock is stepped
# (NTP, a VM resume, an operator's `date`): libfaketime moves the server's
# CLOCK_REALTIME back 20 s and then forward 90 s while a 4 s stream runs, and
# leaves CLOCK_MONOTONIC alone. The stream must still take about 4 s, with
# every frame on time, and must not be ended as idle (--idle_timeout_seconds,
# 60 s). (Paced by the wall clock, it froze for the 20 s.)
# libfaketime changes only the process's view of the clock, not the kernel's:
# gRPC's own timers, which wait on the kernel's real clock for deadlines read
# from the faked one, spin or lag while the offset stands. That is an artefact
# of the tool, not of a real clock step, and not what this test measures.
#   clock_step_test.sh SERVER_BINARY CLI_BINARY MODELS_DIR WORK_DIR
set -euo pipefail
server_bin="$1" cli_bin="$2" models_dir="${STYLEMOTION_MODELS_DIR:-$3}" work="$4"
faketime_lib="$(ls /usr/lib/*/faketime/libfaketimeMT.so.1 2>/dev/null | head -n 1)"
[ -n "$faketime_lib" ] || { echo "missing libfaketimeMT.so.1 (Debian package libfaketime)"; exit 1; }
rm -rf "$work" && mkdir -p "$work"
offset_file="$work/offset"
echo "+0" >"$offset_file"

source "$(dirname "$0")/../server_process.sh"
# (verify_asan_link_order=0: in a sanitizer build the preload comes before ASan.)
start_server "$work" env LD_PRELOAD="$faketime_lib" FAKETIME_TIMESTAMP_FILE="$offset_file" \
  FAKETIME_NO_CACHE=1 FAKETIME_DONT_FAKE_MONOTONIC=1 \
  ASAN_OPTIONS="${ASAN_OPTIONS:-}:verify_asan_link_order=0" \
  "$server_bin" --address=127.0.0.1:0 --models_dir="$models_dir"

start=$(date +%s.%N)
"$cli_bin" stream --server="127.0.0.1:$port" --model=default_hfcrbm --style march=1 \
  --duration=4s --gibbs=10 --status=false >"$work/cli.out" 2>"$work/cli.err" &
cli_pid=$!
sleep 1
echo "-20" >"$offset_file"  # the server's wall clock jumps back 20 s
sleep 1
echo "+70" >"$offset_file"  # and then 90 s forward, past the idle timeout
status=0
wait "$cli_pid" || status=$?
elapsed=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.2f", b - a }')
cat "$work/cli.out"
[ "$status" -eq 0 ] || { echo "FAIL: the stream ended with $status"; cat "$work/cli.err"; exit 1; }
grep -q "^streamed 120 frames" "$work/cli.out" || { echo "FAIL: not 120 frames"; exit 1; }
# About 4 s: not frozen by the step back, not rushed by the step forward.
awk -v e="$elapsed" 'BEGIN { exit !(e >= 3.8 && e < 7) }' ||
  { echo "FAIL: the 4 s stream took ${elapsed} s"; exit 1; }
# Every frame on time by the server's own account (Frame.lateness_seconds).
max_ms=$(sed -n 's/.*lateness p50 [0-9.]* ms max \([0-9.]*\) ms.*/\1/p' "$work/cli.out")
[ -n "$max_ms" ] || { echo "FAIL: no lateness in the summary"; exit 1; }
awk -v m="$max_ms" 'BEGIN { exit !(m < 500) }' ||
  { echo "FAIL: a frame was ${max_ms} ms late"; exit 1; }
echo "4 s stream across clock steps of -20 s and +90 s: ${elapsed} s, max lateness ${max_ms} ms"
