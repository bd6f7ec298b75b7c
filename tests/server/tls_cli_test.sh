#!/usr/bin/env bash
# The TLS flags of the binaries, end to end: stylemotion-server with mutual TLS
# (--tls_cert_file, --tls_key_file, --tls_client_ca_file), and the stylemotion
# CLI (models, stream), stylemotion-loadtest and the Python agent example
# connecting with --tls_ca_file, --tls_cert_file and --tls_key_file. Plaintext
# is refused, and TLS flags that do not fit are a usage error (exit 2) naming
# the flag. Then the server's certificate is renewed in place and SIGHUP makes
# new connections get it; a broken renewal is refused and logged.
#   tls_cli_test.sh SERVER_BINARY CLI_BINARY LOADTEST_BINARY MODELS_DIR WORK_DIR
set -euo pipefail
server_bin="$1" cli_bin="$2" loadtest_bin="$3" models_dir="${STYLEMOTION_MODELS_DIR:-$4}" work="$5"
rm -rf "$work" && mkdir -p "$work"
certs="$work/certs"
bash "$(dirname "$0")/../make_test_certs.sh" "$certs"

# The operator's copies, renewed in place at the end.
live="$work/live"
mkdir -p "$live"
cp "$certs/server.pem" "$certs/server.key" "$live/"

source "$(dirname "$0")/../server_process.sh"
start_server "$work" "$server_bin" --address=127.0.0.1:0 --models_dir="$models_dir" \
  --tls_cert_file="$live/server.pem" --tls_key_file="$live/server.key" \
  --tls_client_ca_file="$certs/ca.pem"
grep -q "mutual TLS (CN=server, valid until" "$work/server.log" ||
  { echo "the start line does not say mutual TLS and the certificate"; cat "$work/server.log"; exit 1; }

server="--server=127.0.0.1:$port"
tls=(--tls_ca_file="$certs/ca.pem" --tls_cert_file="$certs/client.pem"
     --tls_key_file="$certs/client.key")

"$cli_bin" models "$server" "${tls[@]}" >"$work/models.out" 2>"$work/models.err" ||
  { echo "models over mutual TLS failed:"; cat "$work/models.err"; exit 1; }
grep -q default_hfcrbm "$work/models.out" || { echo "no model listed"; cat "$work/models.out"; exit 1; }

"$cli_bin" stream "$server" "${tls[@]}" --model=default_hfcrbm --style march=1 \
  --duration=1s --gibbs=10 >"$work/stream.out" 2>"$work/stream.err" ||
  { echo "stream over mutual TLS failed:"; cat "$work/stream.err"; exit 1; }

"$loadtest_bin" "$server" "${tls[@]}" --sessions=2 --duration_seconds=2 --ramp_seconds=0 \
  --gibbs=10 >"$work/loadtest.out" 2>"$work/loadtest.err" ||
  { echo "the load test over mutual TLS failed:"; cat "$work/loadtest.err"; exit 1; }

# The Python agent example with the same flags (the package installed as its
# own test installs it).
source_dir="$(cd "$(dirname "$0")/../.." && pwd)"
source "$source_dir/tests/client/python_venv.sh"
install_stylemotion_python "$work" "$source_dir"
"$venv_python" "$source_dir/client/python/examples/agent.py" \
  "$server" "${tls[@]}" --fast --seconds=1 --mood 0:march=1 >"$work/agent.out" 2>&1 ||
  { echo "the Python agent over mutual TLS failed:"; cat "$work/agent.out"; exit 1; }

# Plaintext, or TLS without the client certificate: the server does not answer.
for attempt in plaintext no_client_cert; do
  flags=()
  [ "$attempt" = no_client_cert ] && flags=(--tls_ca_file="$certs/ca.pem")
  code=0
  "$cli_bin" models "$server" "${flags[@]}" --timeout=3s >/dev/null 2>"$work/$attempt.err" || code=$?
  [ "$code" = 1 ] || { echo "$attempt: exit $code, not 1"; cat "$work/$attempt.err"; exit 1; }
  grep -q UNAVAILABLE "$work/$attempt.err" || { echo "$attempt: no UNAVAILABLE"; cat "$work/$attempt.err"; exit 1; }
done

# TLS flags that do not fit: a usage error before any connection.
code=0
"$cli_bin" models "$server" --tls_cert_file="$certs/client.pem" 2>"$work/usage.err" || code=$?
[ "$code" = 2 ] || { echo "a certificate without its key: exit $code, not 2"; exit 1; }
grep -q -- "--tls_cert_file and --tls_key_file go together" "$work/usage.err" ||
  { echo "no message naming the flags:"; cat "$work/usage.err"; exit 1; }
code=0
"$loadtest_bin" "$server" --tls_ca_file="$certs/not_pem.txt" 2>"$work/loadtest_usage.err" || code=$?
[ "$code" = 2 ] || { echo "the load tester with a CA file that is not PEM: exit $code, not 2"; exit 1; }
grep -q -- "--tls_ca_file" "$work/loadtest_usage.err" ||
  { echo "no message naming the flag:"; cat "$work/loadtest_usage.err"; exit 1; }
code=0
"$cli_bin" models "$server" --tls_ca_file="$certs/ca.pem" --tls_cert_file="$certs/server.pem" \
  --tls_key_file="$certs/server_encrypted.key" 2>"$work/encrypted.err" || code=$?
[ "$code" = 2 ] && grep -q "is encrypted" "$work/encrypted.err" ||
  { echo "an encrypted key: exit $code, not 2, or no message:"; cat "$work/encrypted.err"; exit 1; }
for bad in "--tls_ca_file=$certs/not_pem.txt" "--tls_key_file=$certs/server_encrypted.key"; do
  code=0
  "$venv_python" "$source_dir/client/python/examples/agent.py" \
    "$server" "${tls[@]}" "$bad" --fast --seconds=1 \
    --mood 0:march=1 >"$work/agent_usage.out" 2>&1 || code=$?
  flag="${bad%%=*}"
  [ "$code" = 2 ] && grep -q -- "$flag" "$work/agent_usage.out" ||
    { echo "the Python agent with $bad: exit $code, not 2, or no $flag:"; cat "$work/agent_usage.out"; exit 1; }
done
# A renewal: the certificate and key replaced, then SIGHUP. The renewal is
# signed by another CA, so the CLI can tell which certificate it gets.
wait_for_log() {  # PATTERN
  for _ in $(seq 1 100); do
    grep -q -- "$1" "$work/server.log" && return 0
    sleep 0.1
  done
  echo "the server never logged '$1':"; cat "$work/server.log"; exit 1
}
renewed_tls=(--tls_ca_file="$certs/other_ca.pem" --tls_cert_file="$certs/client.pem"
             --tls_key_file="$certs/client.key")
cp "$certs/not_pem.txt" "$live/server.pem"
kill -HUP "$server_pid"
wait_for_log "SIGHUP: TLS reload failed, still serving the certificate loaded before: .*holds no PEM certificate"
"$cli_bin" models "$server" "${tls[@]}" >/dev/null 2>"$work/after_bad.err" ||
  { echo "a refused renewal changed what the server serves:"; cat "$work/after_bad.err"; exit 1; }
cp "$certs/renewed.pem" "$live/server.pem"
cp "$certs/renewed.key" "$live/server.key"
kill -HUP "$server_pid"
wait_for_log "SIGHUP: TLS files read again; new connections get CN=renewed, valid until"
renewed=0
for _ in $(seq 1 50); do  # the server's watcher looks every second
  if "$cli_bin" models "$server" "${renewed_tls[@]}" --timeout=3s >/dev/null 2>"$work/renewed.err"; then
    renewed=1; break
  fi
  sleep 0.1
done
[ "$renewed" = 1 ] || { echo "no connection got the renewed certificate:"; cat "$work/renewed.err"; exit 1; }
code=0
"$cli_bin" models "$server" "${tls[@]}" --timeout=3s >/dev/null 2>"$work/old_ca.err" || code=$?
[ "$code" = 1 ] || { echo "a client trusting only the old CA still connects: exit $code"; exit 1; }
echo "TLS flags: all checks passed"
