#!/usr/bin/env bash
# The live viewer (viewer/: the Node bridge and the three.js page) end to end: the
# real server on ports the OS picks (with /metrics), the bridge on a free port, and
# viewer_test.mjs driving real headless Chromium (/usr/bin/chromium) through
# playwright-core. The viewer's npm packages are installed into viewer/ with
# `npm ci` (the lock file) when missing.
#   viewer_test.sh SERVER_BINARY MODELS_DIR SOURCE_DIR WORK_DIR
# ($STYLEMOTION_MODELS_DIR, when set, replaces MODELS_DIR, as for the other tests;
# STYLEMOTION_UPDATE_DOCS=1 also copies the screenshot to docs/img/viewer_walking.png.)
set -euo pipefail
server_bin="$1" models_dir="${STYLEMOTION_MODELS_DIR:-$2}" source_dir="$3" work="$4"
rm -rf "$work" && mkdir -p "$work"
viewer_dir="$source_dir/viewer"
[ -x /usr/bin/chromium ] || { echo "FAIL: no /usr/bin/chromium (scripts/setup.sh installs it)"; exit 1; }
if [ ! -d "$viewer_dir/node_modules" ]; then
  npm ci --prefix "$viewer_dir" --no-audit --no-fund >"$work/npm.log" 2>&1 ||
    { echo "FAIL: npm ci in $viewer_dir"; cat "$work/npm.log"; exit 1; }
fi

source "$(dirname "$0")/../server_process.sh"
start_server "$work" "$server_bin" --address=127.0.0.1:0 --models_dir="$models_dir" \
  --metrics_address=127.0.0.1:0

pids=("$server_pid")
trap 'kill -TERM "${pids[@]}" 2>/dev/null || true; wait 2>/dev/null || true' EXIT
# start_bridge NAME ARGS...: the bridge in the background; sets viewer_url.
start_bridge() {
  local name="$1"
  shift
  node "$viewer_dir/bridge.js" "$@" --port=0 >"$work/$name.out" 2>"$work/$name.log" &
  local pid=$!
  pids+=("$pid")
  viewer_url=""
  for _ in $(seq 1 100); do
    viewer_url="$(sed -n 's|^viewer on \(http://.*/\)$|\1|p' "$work/$name.out")"
    [ -n "$viewer_url" ] && return 0
    kill -0 "$pid" 2>/dev/null || { echo "FAIL: the bridge exited"; cat "$work/$name.log"; exit 1; }
    sleep 0.1
  done
  echo "FAIL: the bridge never said its port"; cat "$work/$name.log"; exit 1
}
models_of() {  # models_of URL: GET /api/models
  node -e "fetch(process.argv[1] + 'api/models').then(r => r.text()).then(t => console.log(t))" "$1"
}

# Bearer tokens: a bridge with --auth_token_file lists the models of a server
# with --auth_tokens_file; one without one is told UNAUTHENTICATED.
token="viewer-token-0123456789"
mkdir -p "$work/tokens"
echo "viewers $token" >"$work/tokens/tokens.txt"
echo "$token" >"$work/tokens/token.txt"
main_port="$port" main_metrics_port="$metrics_port"
start_server "$work/tokens" "$server_bin" --address=127.0.0.1:0 --models_dir="$models_dir" \
  --auth_tokens_file="$work/tokens/tokens.txt"
pids+=("$server_pid")
trap 'kill -TERM "${pids[@]}" 2>/dev/null || true; wait 2>/dev/null || true' EXIT
start_bridge bridge_token --server="127.0.0.1:$port" --auth_token_file="$work/tokens/token.txt"
with_token="$(models_of "$viewer_url")"
start_bridge bridge_no_token --server="127.0.0.1:$port"
without_token="$(models_of "$viewer_url")"
case "$with_token" in *'"id":"default_hfcrbm"'*) ;; *)
  echo "FAIL: the bridge with a token got: $with_token"; exit 1 ;; esac
case "$without_token" in *'UNAUTHENTICATED'*) ;; *)
  echo "FAIL: the bridge without a token got: $without_token"; exit 1 ;; esac
echo "ok   bearer token through the bridge"
port="$main_port" metrics_port="$main_metrics_port"

start_bridge bridge --server="127.0.0.1:$port"

code=0
timeout 60 node "$(dirname "$0")/viewer_test.mjs" "$viewer_url" \
  "http://127.0.0.1:$metrics_port/metrics" "$viewer_dir" "$work" || code=$?
if [ "$code" != 0 ]; then
  echo "FAIL: viewer_test.mjs exited $code; the bridge's log:"; cat "$work/bridge.log"
  exit 1
fi
if [ "${STYLEMOTION_UPDATE_DOCS:-0}" = 1 ]; then
  cp "$work/viewer_walking.png" "$source_dir/docs/img/viewer_walking.png"
fi
