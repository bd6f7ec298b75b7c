#!/usr/bin/env bash
# The Python agent example (client/python/stylemotion_agent.py) against the real
# server: stubs generated with protoc's Python back end and Debian's
# grpc_python_plugin, a server on a port the OS picks, three moods streamed
# in real time. Also: an unknown style is a gRPC error (exit 3, NOT_FOUND) and a
# malformed --mood a usage error (exit 2).
#   python_agent_test.sh SERVER_BINARY MODELS_DIR SOURCE_DIR WORK_DIR
# ($STYLEMOTION_MODELS_DIR, when set, replaces MODELS_DIR, as for the other tests.)
set -euo pipefail
server_bin="$1" models_dir="${STYLEMOTION_MODELS_DIR:-$2}" source_dir="$3" work="$4"
python=/usr/bin/python3  # Debian's, which python3-grpcio serves
rm -rf "$work" && mkdir -p "$work/py"
protoc -I "$source_dir/proto" --python_out="$work/py" --grpc_python_out="$work/py" \
  --plugin=protoc-gen-grpc_python="$(command -v grpc_python_plugin)" \
  stylemotion/v1/animation.proto

source "$(dirname "$0")/../server_process.sh"
start_server "$work" "$server_bin" --address=127.0.0.1:0 --models_dir="$models_dir"

agent() {
  PYTHONPATH="$work/py" "$python" "$source_dir/client/python/stylemotion_agent.py" \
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
cat "$work/moods.out"
[ "$failures" = 0 ] && echo "3 passed, 0 failed"
