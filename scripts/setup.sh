#!/usr/bin/env bash
# Installs the Debian 12 packages StyleMotion builds with (only those missing), then
# configures and builds the tree into build/ (or $BUILD_DIR). Used by the README commands,
# CI and the Dockerfile alike.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  cmake g++ make pkg-config
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler libssl-dev
  libabsl-dev libeigen3-dev zlib1g-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcairo2-dev nlohmann-json3-dev libcpp-httplib-dev
  python3 python3-protobuf python3-grpcio python3-prometheus-client python3-h2 python3-yaml
  libfaketime
  openssl
  python3-venv python3-pip python3-setuptools
  chromium
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Node and npm run the proto-loader test and the viewer; whatever node the machine has,
# else Debian's.
command -v npm >/dev/null 2>&1 || missing+=(nodejs npm)
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=""
  [ "$(id -u)" -eq 0 ] || sudo_cmd="sudo"
  $sudo_cmd apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo_cmd apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The browser viewer's npm packages (viewer/package-lock.json), for it and its test.
[ -d viewer/node_modules ] || npm ci --prefix viewer --no-audit --no-fund

# SKIP_BUILD=1: packages only (scripts/fuzz.sh configures its own tree).
[ "${SKIP_BUILD:-0}" = 1 ] && exit 0

build_dir="${BUILD_DIR:-build}"
native="${STYLEMOTION_NATIVE:-ON}"
build_type="${STYLEMOTION_BUILD_TYPE:-Release}"
sanitize="${STYLEMOTION_SANITIZE:-OFF}"
cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE="$build_type" -DSTYLEMOTION_NATIVE="$native" \
  -DSTYLEMOTION_SANITIZE="$sanitize" >/dev/null
cmake --build "$build_dir" -j"$(nproc)"
