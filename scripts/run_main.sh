#!/usr/bin/env bash
# The main job: builds StyleMotion, starts stylemotion-server on 127.0.0.1 (a free port)
# with the default models, streams ~15 s of real-time walking whose style changes
# mid-stream (march -> 50/50 march+quickwalk -> quickwalk, 1 s ramps) and records it to
# out/main_job.bvh, stops the server (SIGTERM), and prints where the file is and how to
# stream yourself. The server is stopped on any exit.
#
#   bash scripts/run_main.sh
#
# Environment: BUILD_DIR (default build), STYLEMOTION_MODELS_DIR (default models/trained),
# MAIN_JOB_OUT (default out/main_job.bvh), SKIP_BUILD=1 to reuse an existing build.
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir="${BUILD_DIR:-build}"
models_dir="${STYLEMOTION_MODELS_DIR:-models/trained}"
bvh="${MAIN_JOB_OUT:-out/main_job.bvh}"
model="default_hfcrbm"
server_bin="$build_dir/server/stylemotion-server"
cli="$build_dir/client/stylemotion"

say() { echo "run_main: $*" >&2; }
die() { say "$*"; exit 1; }

if [ "${SKIP_BUILD:-0}" != 1 ]; then
  say "building (scripts/setup.sh)"
  bash scripts/setup.sh
fi
[ -x "$server_bin" ] || die "$server_bin is missing; the build did not produce the server"
[ -x "$cli" ] || die "$cli is missing; the build did not produce the CLI"
compgen -G "$models_dir/*.smm" >/dev/null || die "no models (*.smm) in $models_dir"
mkdir -p "$(dirname "$bvh")"
server_log="$(dirname "$bvh")/main_job_server.log"

server_pid=""
stop_server() {
  [ -n "$server_pid" ] || return 0
  if kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid" 2>/dev/null || true
    for _ in $(seq 1 100); do  # up to 10 s, then SIGKILL
      kill -0 "$server_pid" 2>/dev/null || break
      sleep 0.1
    done
    if kill -0 "$server_pid" 2>/dev/null; then
      say "server did not stop within 10 s; killing it"
      kill -KILL "$server_pid" 2>/dev/null || true
    fi
  fi
  local code=0
  wait "$server_pid" 2>/dev/null || code=$?
  server_pid=""
  return "$code"
}
# The stream runs in the background so that signals reach this script at once. Ctrl-C
# reaches the CLI too (same process group): it closes the session and writes what it has.
# A SIGTERM sent to this script alone is forwarded to it.
cli_pid=""
on_signal() {
  local code="$1" forward="$2"
  if [ -n "$cli_pid" ] && kill -0 "$cli_pid" 2>/dev/null; then
    [ "$forward" = 1 ] && kill -TERM "$cli_pid" 2>/dev/null
    wait "$cli_pid" 2>/dev/null || true
    say "interrupted; whatever was streamed is in $bvh"
  fi
  exit "$code"
}
trap 'stop_server || true' EXIT
trap 'on_signal 130 0' INT
trap 'on_signal 143 1' TERM

port_in_use() { (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }

# Start the server on a free port and wait (bounded) until `stylemotion models` answers.
address=""
for attempt in 1 2 3; do
  port=$((20000 + RANDOM % 40000))
  port_in_use "$port" && continue
  address="127.0.0.1:$port"
  say "starting $server_bin on $address (models from $models_dir, log $server_log)"
  "$server_bin" --address="$address" --models_dir="$models_dir" >"$server_log" 2>&1 &
  server_pid=$!
  ready=0
  for _ in $(seq 1 120); do  # up to ~60 s
    if ! kill -0 "$server_pid" 2>/dev/null; then
      break
    fi
    if "$cli" models --server="$address" --timeout=1s >/dev/null 2>&1; then
      ready=1
      break
    fi
    sleep 0.5
  done
  [ "$ready" = 1 ] && break
  say "server on $address did not become ready (attempt $attempt); last log lines:"
  tail -n 5 "$server_log" >&2 || true
  stop_server || true
  address=""
done
[ -n "$address" ] || die "could not start stylemotion-server; see $server_log"

"$cli" models --server="$address"

say "streaming 15 s of $model in real time, recording to $bvh"
"$cli" stream --server="$address" --model="$model" \
  --style march=1 \
  --at 5s+1s march=0.5,quickwalk=0.5 \
  --at 10s+1s quickwalk=1 \
  --duration=15s --record="$bvh" &
cli_pid=$!
stream_code=0
wait "$cli_pid" || stream_code=$?
cli_pid=""
[ "$stream_code" = 0 ] || die "the stream failed (exit code $stream_code); server log: $server_log"

say "stopping the server (SIGTERM)"
server_code=0
stop_server || server_code=$?
[ "$server_code" = 0 ] || say "server exited with code $server_code (see $server_log)"

frames="$(grep -m1 '^Frames:' "$bvh" | awk '{print $2}')"
bvh_path="$(cd "$(dirname "$bvh")" && pwd)/$(basename "$bvh")"
cat <<MSG

Recorded $frames frames to $bvh_path
  Open it in Blender: File > Import > Motion Capture (.bvh) (metres, Y up).

Watch it live in the browser (style sliders; a click on the floor walks there):
  bash scripts/viewer.sh      then open http://127.0.0.1:8080/

Stream yourself:
  $build_dir/server/stylemotion-server --address=127.0.0.1:50051 --models_dir=$models_dir &
  $build_dir/client/stylemotion models
  $build_dir/client/stylemotion stream --model=$model --style march=1 \\
      --at 5s+1s march=0.5,quickwalk=0.5 --at 10s quickwalk=1 --duration=15s --record=my_walk.bvh
  $build_dir/client/stylemotion bake --model=default_fcrbm --style sadwalk=1 --duration=10s --out=clip.bvh
  (--fast streams as fast as you read, --mode=label|multipath, --seed=N; BVH files are native,
   Unity and Unreal coordinates are for engines reading the stream (README, "From an engine");
   $build_dir/client/stylemotion --help lists every flag; stop the server with kill %1)
MSG
