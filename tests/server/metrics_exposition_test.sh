#!/usr/bin/env bash
# /metrics read by the reference parser: the Python Prometheus client's
# (Debian's python3-prometheus-client), after a real-time stream with a timed
# style schedule from the stylemotion CLI and a short load test that sends
# untimed style updates. Every family must parse, histograms must be well formed
# (cumulative buckets, +Inf = count) and the counts must follow the streams: a
# lateness per real-time frame, a first frame per session, a delay per untimed
# update that reached a frame.
#   metrics_exposition_test.sh SERVER_BINARY CLI_BINARY LOADTEST_BINARY MODELS_DIR WORK_DIR
# ($STYLEMOTION_MODELS_DIR, when set, replaces MODELS_DIR, as for the other tests.)
set -euo pipefail
server_bin="$1" cli_bin="$2" loadtest_bin="$3" models_dir="${STYLEMOTION_MODELS_DIR:-$4}" work="$5"
rm -rf "$work" && mkdir -p "$work"

source "$(dirname "$0")/../server_process.sh"
start_server "$work" "$server_bin" --address=127.0.0.1:0 --metrics_address=127.0.0.1:0 \
  --models_dir="$models_dir"

"$cli_bin" stream --server="127.0.0.1:$port" --model=default_hfcrbm --style march=1 \
  --at 0.5s quickwalk=1 --duration=1s --gibbs=10 >"$work/cli.out" 2>"$work/cli.err" ||
  { echo "the stream failed:"; cat "$work/cli.err"; exit 1; }
"$loadtest_bin" --server="127.0.0.1:$port" --sessions=1 --duration_seconds=2 \
  --ramp_seconds=0 --style_interval_seconds=0.3 --gibbs=10 --json >"$work/loadtest.json" \
  2>"$work/loadtest.err" || { echo "the load test failed:"; cat "$work/loadtest.err"; exit 1; }

/usr/bin/python3 - "$metrics_port" "$work/loadtest.json" <<'PY'
import json
import math
import sys
import urllib.request

from prometheus_client.parser import text_string_to_metric_families

url = f"http://127.0.0.1:{sys.argv[1]}/metrics"
text = urllib.request.urlopen(url, timeout=10).read().decode()
families = {f.name: f for f in text_string_to_metric_families(text)}
failures = []

def check(ok, what):
    if not ok:
        failures.append(what)

# The parser drops a counter's _total suffix from the family name.
for name, kind in [("stylemotion_sessions_active", "gauge"),
                   ("stylemotion_frames_generated", "counter"),
                   ("stylemotion_events_dropped", "counter"),
                   ("stylemotion_step_seconds", "histogram"),
                   ("stylemotion_frame_lateness_seconds", "histogram"),
                   ("stylemotion_time_to_first_frame_seconds", "histogram"),
                   ("stylemotion_style_update_delay_seconds", "histogram")]:
    family = families.get(name)
    check(family is not None, f"{name} missing")
    if family is not None:
        check(family.type == kind, f"{name} is {family.type}, not {kind}")

def histogram(name):
    buckets, count, total = [], None, None
    for s in families[name].samples:
        if s.name == name + "_bucket":
            buckets.append((float(s.labels["le"]), s.value))
        elif s.name == name + "_count":
            count = s.value
        elif s.name == name + "_sum":
            total = s.value
    bounds = [b for b, _ in buckets]
    values = [v for _, v in buckets]
    check(bounds == sorted(bounds) and math.isinf(bounds[-1]),
          f"{name}: bounds not increasing to +Inf: {bounds}")
    check(values == sorted(values), f"{name}: buckets not cumulative: {values}")
    check(values[-1] == count, f"{name}: +Inf bucket {values[-1]} != count {count}")
    check(total is not None and total >= 0, f"{name}: bad sum {total}")
    return count, total

load = json.load(open(sys.argv[2]))
delivered = 30 + load["frames_delivered"]  # the CLI's 30, the load test's
frames = families["stylemotion_frames_generated"].samples[0].value
check(frames >= delivered, f"frames generated {frames} < {delivered} delivered")
lateness, _ = histogram("stylemotion_frame_lateness_seconds")
check(lateness == delivered,
      f"frame lateness counted {lateness} frames, {delivered} delivered")
first, first_sum = histogram("stylemotion_time_to_first_frame_seconds")
check(first == 2 and 0 < first_sum < 10, f"time to first frame: {first}, {first_sum}")
steps, _ = histogram("stylemotion_step_seconds")
check(steps >= 30, f"{steps} steps for {delivered} frames")
# The CLI's keys are timed, so not counted; the load test's updates are.
delays, delay_sum = histogram("stylemotion_style_update_delay_seconds")
acks = load["style_updates_acknowledged"]
check(1 <= delays <= acks, f"{delays} style delays for {acks} acknowledged updates")
check(0 < delay_sum < 5 * delays, f"style delay sum {delay_sum} for {delays}")

for f in failures:
    print("FAIL", f)
print(f"{len(families)} families parsed; {len(failures)} failures")
sys.exit(1 if failures else 0)
PY
