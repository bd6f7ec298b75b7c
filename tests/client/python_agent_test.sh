#!/usr/bin/env bash
# The Python package (client/python, installed with pip into a fresh venv over
# Debian's python3-grpcio) and its agent example (examples/agent.py) against the
# real server on a port the OS picks: three moods streamed in real time; a
# course of waypoints walked with a mood change on the way, standing at the last
# (and walking on past it with --walk_on); the asyncio API
# (python_async_check.py); crowds on one stream (python_crowd_check.py); bearer
# tokens against a second server with --auth_tokens_file; resuming through
# three servers while one drains and one is killed. Also:
# an unknown style is a gRPC error (exit 3, NOT_FOUND) and a malformed --mood or
# --waypoint a usage error (exit 2).
#   python_agent_test.sh SERVER_BINARY MODELS_DIR SOURCE_DIR WORK_DIR
# ($STYLEMOTION_MODELS_DIR, when set, replaces MODELS_DIR, as for the other tests.)
set -euo pipefail
server_bin="$1" models_dir="${STYLEMOTION_MODELS_DIR:-$2}" source_dir="$3" work="$4"
rm -rf "$work" && mkdir -p "$work"
source "$(dirname "$0")/python_venv.sh"
install_stylemotion_python "$work" "$source_dir"

source "$(dirname "$0")/../server_process.sh"
start_server "$work" "$server_bin" --address=127.0.0.1:0 --models_dir="$models_dir"

agent() {
  "$venv_python" "$source_dir/client/python/examples/agent.py" \
    --server="127.0.0.1:$port" "$@"
}
failures=0
check() {  # check NAME EXPECTED_EXIT PATTERN -- ARGS...
  local name="$1" want="$2" pattern="$3"
  shift 4
  local code=0
  agent "$@" >"$work/$name.out" 2>&1 || code=$?
  if [ "$code" != "$want" ] || ! grep -q -- "$pattern" "$work/$name.out"; then
    echo "FAIL $name: exit $code (want $want), output:"; cat "$work/$name.out"
    failures=$((failures + 1))
  else
    echo "ok   $name"
  fi
}
# In real time (the server then runs only its lookahead ahead of the reader),
# each mood, sent 1 s early and switched without a ramp, first shows exactly on
# its frame: 1.5 s and 3 s at 30 fps are frames 45 and 90.
check moods 0 "moods reached: 3 of 3" -- --seconds=4 --transition=0 \
  --mood 0:normalwalk=1 --mood 1.5:sadwalk=0.6,normalwalk=0.4 --mood 3:march=1
for shown in "mood at 1.5 s .*: first in frame 45\$" "mood at 3 s .*: first in frame 90\$"; do
  if ! grep -q "$shown" "$work/moods.out" || grep -q "(late:" "$work/moods.out"; then
    echo "FAIL moods: no line '$shown', or an update landed late"
    failures=$((failures + 1))
  fi
done
check unknown_style 3 "NOT_FOUND: open.style" -- --fast --seconds=1 --mood 0:moonwalk=1
check bad_mood 2 "is not SECONDS:STYLE=WEIGHT" -- --fast --mood march=1
# A course of three points (Unity x, z), the mood changing on the way.
check course 0 "waypoints reached: 3 of 3" -- --fast --seconds=40 \
  --mood 0:march=1 --mood 8:sadwalk=0.5,march=0.5 \
  --waypoint=0,4 --waypoint=-3,7 --waypoint=-6,4
if ! grep -q "^standing at the last waypoint" "$work/course.out" ||
   ! grep -q "stopped: standing from frame" "$work/course.out"; then
  echo "FAIL course: it did not stop and stand at the last waypoint"
  failures=$((failures + 1))
fi
check walk_on 0 "waypoints reached: 1 of 1" -- --fast --seconds=10 \
  --mood 0:march=1 --waypoint=0,4 --walk_on
if grep -q "standing" "$work/walk_on.out"; then
  echo "FAIL walk_on: --walk_on stood still"; failures=$((failures + 1))
fi
check bad_waypoint 2 "is not X,Z" -- --fast --mood 0:march=1 --waypoint 1,nan
# The asyncio API: a goal, its acceptance and arrival, a style change, close.
code=0
"$venv_python" "$(dirname "$0")/python_async_check.py" "127.0.0.1:$port" \
  >"$work/async.out" 2>&1 || code=$?
if [ "$code" != 0 ] || ! grep -q "async: arrived" "$work/async.out"; then
  echo "FAIL async: exit $code, output:"; cat "$work/async.out"
  failures=$((failures + 1))
else
  echo "ok   async"
fi
# Crowds: characters added, steered, removed and refused on one stream.
code=0
"$venv_python" "$(dirname "$0")/python_crowd_check.py" "127.0.0.1:$port" \
  >"$work/crowd.out" 2>&1 || code=$?
if [ "$code" != 0 ]; then
  echo "FAIL crowd: exit $code, output:"; cat "$work/crowd.out"
  failures=$((failures + 1))
else
  echo "ok   crowd"
fi
# Bearer tokens: a second server with --auth_tokens_file.
token="python-token-0123456789"
mkdir -p "$work/tokens"
echo "agents $token" >"$work/tokens/tokens.txt"
main_port="$port" main_pid="$server_pid"
start_server "$work/tokens" "$server_bin" --address=127.0.0.1:0 --models_dir="$models_dir" \
  --auth_tokens_file="$work/tokens/tokens.txt"
token_pid="$server_pid"
server_pid="$main_pid"
trap 'kill -TERM "$main_pid" "$token_pid" 2>/dev/null || true; wait 2>/dev/null || true' EXIT
code=0
"$venv_python" "$(dirname "$0")/python_token_check.py" "127.0.0.1:$port" "$token" \
  >"$work/token.out" 2>&1 || code=$?
port="$main_port"
if [ "$code" != 0 ]; then
  echo "FAIL token: exit $code, output:"; cat "$work/token.out"
  failures=$((failures + 1))
else
  echo "ok   token"
fi
if "$venv_python" "$(dirname "$0")/python_schedule_check.py" >"$work/schedule.out" 2>&1; then
  echo "ok   schedule"
else
  echo "FAIL schedule:"; cat "$work/schedule.out"; failures=$((failures + 1))
fi
if "$venv_python" "$(dirname "$0")/python_update_log_check.py" >"$work/update_log.out" 2>&1; then
  echo "ok   update_log"
else
  echo "FAIL update_log:"; cat "$work/update_log.out"; failures=$((failures + 1))
fi
# Resume (issue 26): the agent streams through three servers; the first drains
# (SIGTERM) and the second is killed (SIGKILL) mid-walk. The walk goes on, on
# the next server each time, its moods and course kept, frames never more than
# 250 ms apart.
resume_servers="" resume_pids=()
for name in resume1 resume2; do
  mkdir -p "$work/$name"
  start_server "$work/$name" "$server_bin" --address=127.0.0.1:0 --models_dir="$models_dir"
  resume_servers="${resume_servers}127.0.0.1:$port," resume_pids+=("$server_pid")
done
server_pid="$main_pid" port="$main_port"
trap 'kill -TERM "$main_pid" "$token_pid" "${resume_pids[@]}" 2>/dev/null || true; wait 2>/dev/null || true' EXIT
agent_code=0
"$venv_python" "$source_dir/client/python/examples/agent.py" \
  --server="${resume_servers}127.0.0.1:$main_port" --seconds=9 \
  --mood 0:march=1 --mood 5:sadwalk=0.5,march=0.5 --waypoint=0,6 --walk_on \
  >"$work/resume.out" 2>&1 &
agent_pid=$!
sleep 3 && kill -TERM "${resume_pids[0]}"
sleep 3 && kill -KILL "${resume_pids[1]}"
wait "$agent_pid" || agent_code=$?
gap_ms="$(sed -n 's/^largest gap between frames: \([0-9]*\) ms$/\1/p' "$work/resume.out")"
if [ "$agent_code" != 0 ] || [ "$(grep -c "  resumed on " "$work/resume.out")" != 2 ] ||
   ! grep -q "  resumed on 127.0.0.1:$main_port from frame" "$work/resume.out" ||
   ! grep -q "moods reached: 2 of 2" "$work/resume.out" ||
   [ -z "$gap_ms" ] || [ "$gap_ms" -ge 250 ]; then
  echo "FAIL resume: exit $agent_code, largest gap '$gap_ms' ms, output:"; cat "$work/resume.out"
  failures=$((failures + 1))
else
  echo "ok   resume (largest gap $gap_ms ms)"
fi
cat "$work/moods.out" "$work/course.out"
[ "$failures" = 0 ] && echo "all checks passed"
