# Sourced by tests: installs the stylemotion Python package from the checkout
# into a fresh venv that sees Debian's python3-grpcio (--system-site-packages),
# as a user installs it, and sets $venv_python. The package's build generates
# the gRPC stubs; no protoc step here.
#   install_stylemotion_python WORK_DIR SOURCE_DIR
install_stylemotion_python() {
  local work="$1" source_dir="$2"
  rm -rf "$work/venv"
  /usr/bin/python3 -m venv --system-site-packages "$work/venv"
  # Built in a copy, so the checkout stays clean (no build/ or egg-info).
  rm -rf "$work/pkg" && cp -r "$source_dir/client/python" "$work/pkg"
  STYLEMOTION_PROTO_DIR="$source_dir/proto" "$work/venv/bin/pip" install \
    --quiet --no-build-isolation --no-index --no-deps "$work/pkg" \
    >"$work/pip.log" 2>&1 || { echo "pip install failed:"; cat "$work/pip.log"; return 1; }
  venv_python="$work/venv/bin/python"
}
