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

node "$viewer_dir/bridge.js" --server="127.0.0.1:$port" --port=0 \
  >"$work/bridge.out" 2>"$work/bridge.log" &
bridge_pid=$!
trap 'kill -TERM "$bridge_pid" "$server_pid" 2>/dev/null || true; wait 2>/dev/null || true' EXIT
viewer_url=""
for _ in $(seq 1 100); do
  viewer_url="$(sed -n 's|^viewer on \(http://.*/\)$|\1|p' "$work/bridge.out")"
  [ -n "$viewer_url" ] && break
  kill -0 "$bridge_pid" 2>/dev/null || { echo "FAIL: the bridge exited"; cat "$work/bridge.log"; exit 1; }
  sleep 0.1
done
[ -n "$viewer_url" ] || { echo "FAIL: the bridge never said its port"; cat "$work/bridge.log"; exit 1; }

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
