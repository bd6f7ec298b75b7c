#!/usr/bin/env bash
# Builds the tree with AddressSanitizer and UndefinedBehaviorSanitizer into
# build-asan/ (or $BUILD_DIR) and runs the tests there: a leak, an out-of-bounds
# access, a use after free or undefined behaviour fails the test that hit it.
# Extra arguments go to ctest, e.g. `bash scripts/sanitize.sh -L server`.
set -euo pipefail
cd "$(dirname "$0")/.."
export BUILD_DIR="${BUILD_DIR:-build-asan}"
STYLEMOTION_BUILD_TYPE=RelWithDebInfo STYLEMOTION_SANITIZE=ON bash scripts/setup.sh
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan_suppressions.txt"
ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$(nproc)" "$@"
