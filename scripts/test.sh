#!/usr/bin/env bash
# Builds everything (installing what is missing) and runs every test with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
build_dir="${BUILD_DIR:-build}"
# --timeout: a hung test without a TIMEOUT of its own fails after 5 minutes.
ctest --test-dir "$build_dir" --output-on-failure --timeout 300 -j"$(nproc)"
