#!/usr/bin/env bash
# `stylemotion bake --gltf` against the real server, the .glb checked by the
# Khronos validator and played by three.js in headless Chromium beside the same
# bake's BVH (gltf_check.mjs, on the viewer's npm packages). Also: --gltf with unity
# coordinates is a usage error naming the coordinates. With
# STYLEMOTION_UPDATE_DOCS=1 the screenshot replaces docs/img/gltf_walk.png.
#   gltf_test.sh SERVER_BINARY CLI_BINARY MODELS_DIR SOURCE_DIR WORK_DIR
set -euo pipefail
server_bin="$1" cli="$2" models_dir="${STYLEMOTION_MODELS_DIR:-$3}" source_dir="$4" work="$5"
rm -rf "$work" && mkdir -p "$work"
viewer_dir="$source_dir/viewer"
[ -x /usr/bin/chromium ] || { echo "FAIL: no /usr/bin/chromium (scripts/setup.sh installs it)"; exit 1; }
if [ ! -d "$viewer_dir/node_modules/gltf-validator" ]; then
  npm ci --prefix "$viewer_dir" --no-audit --no-fund >"$work/npm.log" 2>&1 ||
    { echo "FAIL: npm ci in $viewer_dir"; cat "$work/npm.log"; exit 1; }
fi
source "$(dirname "$0")/../server_process.sh"
start_server "$work" "$server_bin" --address=127.0.0.1:0 --models_dir="$models_dir"

"$cli" bake --server="127.0.0.1:$port" --style march=1 --at 2s+1s sadwalk=1 \
  --duration=4s --seed=3 --gltf="$work/walk.glb" --out="$work/walk.bvh" >"$work/bake.out" 2>&1 ||
  { echo "FAIL: bake"; cat "$work/bake.out"; exit 1; }
grep -q "baked 120 frames" "$work/bake.out" || { echo "FAIL: bake output"; cat "$work/bake.out"; exit 1; }
code=0
timeout 60 node "$(dirname "$0")/gltf_check.mjs" "$work/walk.glb" "$work/walk.bvh" "$viewer_dir" 31 120 30 \
  "$work/gltf_walk.png" || code=$?
if [ "$code" = 0 ] && [ "${STYLEMOTION_UPDATE_DOCS:-0}" = 1 ]; then
  cp "$work/gltf_walk.png" "$source_dir/docs/img/gltf_walk.png"
fi
bad=0
"$cli" bake --server="127.0.0.1:$port" --style march=1 --duration=1s \
  --coordinates=unity --gltf="$work/bad.glb" >"$work/bad.out" 2>&1 || bad=$?
if [ "$bad" = 0 ] || ! grep -q "native" "$work/bad.out"; then
  echo "FAIL: --gltf with unity coordinates: exit $bad"; cat "$work/bad.out"; code=1
fi
exit "$code"
