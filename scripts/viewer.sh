#!/usr/bin/env bash
# The live viewer in one command: starts stylemotion-server (the default models, a port
# the OS picks) and the viewer's bridge on VIEWER_PORT (default 8080), prints the page's
# address, and stops both on Ctrl-C or when either exits.
#
#   bash scripts/viewer.sh        then open http://127.0.0.1:8080/
#
# Environment: BUILD_DIR (default build), STYLEMOTION_MODELS_DIR (default models/trained),
# VIEWER_PORT (0 picks a free one), SKIP_BUILD=1 to reuse an existing build.
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir="${BUILD_DIR:-build}"
models_dir="${STYLEMOTION_MODELS_DIR:-models/trained}"
[ "${SKIP_BUILD:-0}" = 1 ] || bash scripts/setup.sh
work="$(mktemp -d)"
source tests/server_process.sh
start_server "$work" "$build_dir/server/stylemotion-server" --address=127.0.0.1:0 \
  --models_dir="$models_dir"
# Replaces start_server's trap: stop the server and the bridge, remove the logs.
trap 'kill -TERM $(jobs -p) 2>/dev/null || true; wait 2>/dev/null || true; rm -rf "$work"' EXIT
echo "viewer: stylemotion-server on 127.0.0.1:$port (log $work/server.log)" >&2
node viewer/bridge.js --server="127.0.0.1:$port" --port="${VIEWER_PORT:-8080}" &
wait -n
