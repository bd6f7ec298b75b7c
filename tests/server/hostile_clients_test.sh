#!/usr/bin/env bash
# The server against hostile clients on loopback (issue 26, section 1), each
# attack bounded in count and time (hostile_client.py speaks raw HTTP/2), while
# real-time sessions stream (stylemotion-loadtest):
#   - 6 connections open Session streams that never send `open`: each
#     connection gets at most --max_streams_per_connection (256), the server at most
#     --max_streams (the rest RESOURCE_EXHAUSTED), and --open_timeout_seconds
#     ends them;
#   - HEADERS + RST_STREAM floods (rapid reset): the connection guard sends
#     GOAWAY and closes each attacking connection;
#   - 32 sockets on /metrics that send nothing: a scrape still answers;
#   - 8 messages of 100 MB at once: the guard closes the connection on the
#     messages' announced length, before gRPC reads them;
#   - the log stays small (per-session lines are rate-limited);
#   - a reload that skips a broken model file counts it.
# Asserts: server RSS under 300 MB throughout and back under 150 MB after, the
# live sessions on time with no errors, the health check answering within 1 s.
#   hostile_clients_test.sh SERVER_BINARY LOADTEST_BINARY MODELS_DIR WORK_DIR
set -euo pipefail
server_bin="$1" loadtest_bin="$2" models_dir="${STYLEMOTION_MODELS_DIR:-$3}" work="$4"
here="$(cd "$(dirname "$0")" && pwd)"
rm -rf "$work" && mkdir -p "$work/models"
cp "$models_dir"/*.smm "$work/models/"

source "$here/../server_process.sh"
start_server "$work" "$server_bin" --address=127.0.0.1:0 --metrics_address=127.0.0.1:0 \
  --models_dir="$work/models" --max_streams=300 --open_timeout_seconds=2
failures=0
fail() { echo "FAIL $*"; failures=$((failures + 1)); }
rss_kib() { sed -n 's/^VmRSS:[[:space:]]*\([0-9]*\).*/\1/p' "/proc/$server_pid/status"; }
metric() {  # metric NAME: its value in a scrape
  /usr/bin/python3 -c "import sys,urllib.request; print(urllib.request.urlopen(sys.argv[1], timeout=5).read().decode())" \
    "http://127.0.0.1:$metrics_port/metrics" | sed -n "s/^$1 //p"
}
# The server's largest RSS while a command runs, sampled every 0.1 s.
peak_file="$work/peak"
watch_rss() {
  echo 0 >"$peak_file"
  while kill -0 "$server_pid" 2>/dev/null; do
    local now
    now="$(rss_kib)"
    [ "${now:-0}" -gt "$(cat "$peak_file")" ] && echo "$now" >"$peak_file"
    sleep 0.1
  done
}
watch_rss &
watcher=$!
trap 'kill "$watcher" 2>/dev/null || true; kill -TERM "$server_pid" 2>/dev/null || true; wait "$server_pid" 2>/dev/null || true' EXIT

# Two live sessions beside the stream attacks (never_open, /metrics).
"$loadtest_bin" --server="127.0.0.1:$port" --sessions=2 --duration_seconds=16 \
  --ramp_seconds=0 --gibbs=10 --style_interval_seconds=2 --json >"$work/live.json" \
  2>"$work/live.err" &
live=$!
sleep 1
live_ok() {  # live_ok JSON: on time, no errors
  /usr/bin/python3 - "$1" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
p99 = r["client_lateness_seconds"]["p99"]
print(f"live sessions: p99 lateness {p99 * 1e3:.1f} ms, {r['frames_delivered']} frames, "
      f"{r['error_count']} errors")
sys.exit(0 if r["meets_latency_target"] and r["error_count"] == 0 else 1)
PY
}

# Health while under attack: answered, and within 1 s.
health_check() {
  /usr/bin/python3 - "127.0.0.1:$port" <<'PY'
import sys, time
import grpc
channel = grpc.insecure_channel(sys.argv[1])
check = channel.unary_unary("/grpc.health.v1.Health/Check",
                            request_serializer=lambda b: b,
                            response_deserializer=lambda b: b)
start = time.monotonic()
reply = check(b"", timeout=5)  # HealthCheckRequest{service: ""}
took = time.monotonic() - start
print(f"health {took:.3f} s {reply.hex()}")
sys.exit(0 if took < 1.0 and reply == b"\x08\x01" else 1)  # SERVING
PY
}

# 1. Streams that never open.
attackers=()
for i in 1 2 3 4 5 6; do
  timeout 30 /usr/bin/python3 "$here/hostile_client.py" never_open "127.0.0.1:$port" 2000 4 \
    >"$work/never_open_$i.out" 2>&1 &
  attackers+=($!)
done
sleep 1.5
open_now="$(metric stylemotion_session_streams_open)"
refused="$(metric stylemotion_session_streams_refused_total)"
echo "never_open: streams open ${open_now}, refused ${refused}"
[ "${open_now:-0}" -le 300 ] || fail "never_open: ${open_now} streams open, over --max_streams=300"
[ "${refused:-0}" -gt 0 ] || fail "never_open: no stream was refused at --max_streams"
health_check >"$work/health1.out" 2>&1 || fail "health during never_open: $(cat "$work/health1.out")"
wait_for_streams() {  # the attack's streams end by the open timeout
  for _ in $(seq 1 50); do
    [ "$(metric stylemotion_session_streams_open)" -le 2 ] && return 0
    sleep 0.1
  done
  return 1
}
sleep 2
wait_for_streams || fail "never_open: $(metric stylemotion_session_streams_open) streams still open 3.5 s later (--open_timeout_seconds=2)"
wait "${attackers[@]}" || true

# 2. Rapid reset (HEADERS + RST_STREAM in batches of 1,000), five connections
# one after another: each gets GOAWAY ENHANCE_YOUR_CALM (11) from the connection
# guard and is closed.
for i in 1 2 3 4 5; do
  timeout 30 /usr/bin/python3 "$here/hostile_client.py" rapid_reset "127.0.0.1:$port" 2 \
    >"$work/rapid_reset_$i.out" 2>&1 || true
  grep -q "goaway=11 closed=True" "$work/rapid_reset_$i.out" ||
    fail "rapid_reset $i: no GOAWAY 11: $(cat "$work/rapid_reset_$i.out")"
done
cat "$work/rapid_reset_1.out"
health_check >"$work/health_rr.out" 2>&1 || fail "health after rapid_reset: $(cat "$work/health_rr.out")"
refused_connections="$(metric stylemotion_connections_refused_total)"
[ "${refused_connections:-0}" -ge 5 ] ||
  fail "stylemotion_connections_refused_total is ${refused_connections}, want >= 5"

# 3. Dangling sockets on /metrics, then a scrape.
/usr/bin/python3 - "$metrics_port" <<'PY' || fail "a scrape with 32 dangling /metrics sockets"
import socket, sys, time, urllib.request
port = int(sys.argv[1])
socks = []
for i in range(32):
    s = socket.create_connection(("127.0.0.1", port))
    if i % 2:
        s.sendall(b"GET /metr")  # half a request
    socks.append(s)
start = time.monotonic()
text = urllib.request.urlopen(f"http://127.0.0.1:{port}/metrics", timeout=5).read()
print(f"scrape with 32 dangling sockets: {time.monotonic() - start:.2f} s")
sys.exit(0 if b"stylemotion_sessions_active" in text else 1)
PY

# 4. Eight 100 MB messages at once: the guard reads each message's announced
# length and closes the connection (GOAWAY 11) before gRPC reads one.
/usr/bin/python3 "$here/hostile_client.py" big_messages "127.0.0.1:$port" 8 100 1 \
  >"$work/big.out" 2>&1 || fail "big_messages client: $(cat "$work/big.out")"
cat "$work/big.out"
grep -q "goaway=11 closed=True" "$work/big.out" || fail "big_messages: no GOAWAY 11"
health_check >"$work/health2.out" 2>&1 || fail "health after big_messages: $(cat "$work/health2.out")"

wait "$live" || fail "the live load test: $(cat "$work/live.err")"
live_ok "$work/live.json" || fail "the live sessions: $(cat "$work/live.json")"

# 5. A reload that skips a broken model file.
echo "not a model" >"$work/models/broken.smm"
kill -HUP "$server_pid"
for _ in $(seq 1 50); do
  [ "$(metric stylemotion_model_files_failed_total)" = 1 ] && break
  sleep 0.1
done
[ "$(metric stylemotion_model_files_failed_total)" = 1 ] ||
  fail "a reload with a broken file: stylemotion_model_files_failed_total is $(metric stylemotion_model_files_failed_total)"

# Memory and the log.
peak="$(cat "$peak_file")"
sleep 6  # the memory trimmer runs every 5 s
after="$(rss_kib)"
echo "server RSS: peak $((peak / 1024)) MiB, after $((after / 1024)) MiB"
[ "$peak" -lt $((300 * 1024)) ] || fail "RSS peak $((peak / 1024)) MiB >= 300 MiB"
[ "$after" -lt $((150 * 1024)) ] || fail "RSS after the attacks $((after / 1024)) MiB >= 150 MiB"
log_bytes="$(wc -c <"$work/server.log")"
echo "server log: $log_bytes bytes"
[ "$log_bytes" -lt 200000 ] || fail "the server log grew to $log_bytes bytes"
[ "$failures" = 0 ] && echo "hostile clients: all checks passed"
exit "$failures"
