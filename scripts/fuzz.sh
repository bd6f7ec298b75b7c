#!/usr/bin/env bash
# Builds the fuzz targets of tests/fuzz with clang's libFuzzer (plus ASan and
# UBSan) into build-fuzz/ (or $BUILD_DIR) and fuzzes each for $FUZZ_SECONDS
# (default 60) from its committed corpus (the ASF parser also from CMU's
# 105.asf). New inputs go to build-fuzz/corpus/<target>/; a crash leaves
# build-fuzz/crash-* and stops the script. Commit a crashing input (after the
# fix) to tests/fuzz/corpus/<target>/ and CI replays it from then on.
#   bash scripts/fuzz.sh [target...]   targets: asf amc bvh style_schedule requests
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir="${BUILD_DIR:-build-fuzz}"
seconds="${FUZZ_SECONDS:-60}"
targets=("$@")
((${#targets[@]})) || targets=(asf amc bvh style_schedule requests)

# clang, and the runtimes of libFuzzer and the sanitizers (only a Recommends of
# clang's, so --no-install-recommends would leave them out).
missing=()
for p in clang libclang-rt-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  sudo_cmd=""; [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
SKIP_BUILD=1 bash scripts/setup.sh >/dev/null  # the Debian packages, if missing
CXX=clang++ cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DSTYLEMOTION_FUZZ=ON >/dev/null
cmake --build "$build_dir" -j"$(nproc)" --target "${targets[@]/%/_fuzzer}"

export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
export LSAN_OPTIONS="suppressions=$PWD/scripts/lsan_suppressions.txt"
root="$PWD"
data_dir="${STYLEMOTION_DATA_DIR:-$root/../shared/data/cmu-subject105}"
for t in "${targets[@]}"; do
  work="$build_dir/corpus/$t"
  mkdir -p "$work"
  if [ "$t" = asf ] && [ -f "$data_dir/105.asf" ]; then cp -f "$data_dir/105.asf" "$work/"; fi
  echo "fuzz: $t for ${seconds}s"
  (cd "$build_dir" && "./tests/fuzz/${t}_fuzzer" -max_total_time="$seconds" \
    -max_len=65536 -timeout=10 -rss_limit_mb=4096 -print_final_stats=1 \
    "corpus/$t" "$root/tests/fuzz/corpus/$t")
done
