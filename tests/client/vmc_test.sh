#!/usr/bin/env bash
# `stylemotion vmc` against the real server and an independent VMC receiver
# (vmc_check.js, on the npm `osc` package, installed into the build tree on
# first use): 3 s of real-time frames, each a bundle of every Unity humanoid
# bone; world positions rebuilt from them match the server's within 1 mm.
# Also: a target that is not host:port is a usage error (exit 2).
#   vmc_test.sh SERVER_BINARY CLI_BINARY MODELS_DIR WORK_DIR
set -euo pipefail
server_bin="$1" cli="$2" models_dir="${STYLEMOTION_MODELS_DIR:-$3}" work="$4"
here="$(cd "$(dirname "$0")" && pwd)"
mkdir -p "$work"
if [ ! -d "$work/node/node_modules/osc" ]; then
  npm install --silent --no-audit --no-fund --prefix "$work/node" osc@2.4 >/dev/null
fi
source "$here/../server_process.sh"
start_server "$work" "$server_bin" --address=127.0.0.1:0 --models_dir="$models_dir"

NODE_PATH="$work/node/node_modules" node "$here/vmc_check.js" 90 >"$work/check.out" 2>&1 &
check_pid=$!
for _ in $(seq 1 100); do
  receiver="$(sed -n 's/^listening on \([0-9]*\)$/\1/p' "$work/check.out")"
  [ -n "$receiver" ] && break
  sleep 0.1
done
[ -n "$receiver" ] || { echo "FAIL: the receiver did not start"; cat "$work/check.out"; exit 1; }
"$cli" vmc --server="127.0.0.1:$port" --to="127.0.0.1:$receiver" --style march=1 \
  --at 1s+1s sadwalk=1 --duration=3s --seed=3 --vmc_world_check --status=false \
  >"$work/cli.out" 2>&1 || { echo "FAIL: stylemotion vmc failed"; cat "$work/cli.out"; exit 1; }
code=0
wait "$check_pid" || code=$?
cat "$work/check.out"
grep -q "sent 90 frames as VMC to 127.0.0.1:$receiver" "$work/cli.out" ||
  { echo "FAIL: the CLI did not report 90 frames sent"; cat "$work/cli.out"; code=1; }
bad=0
"$cli" vmc --server="127.0.0.1:$port" --to=nowhere --style march=1 --duration=1s \
  >"$work/bad.out" 2>&1 || bad=$?
if [ "$bad" != 2 ] || ! grep -q "is not host:port" "$work/bad.out"; then
  echo "FAIL: --to=nowhere: exit $bad"; cat "$work/bad.out"; code=1
fi
[ "$code" = 0 ] && echo "vmc: passed"
exit "$code"
