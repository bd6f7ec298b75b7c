# Sourced by the shell tests: runs stylemotion-server in the background on ports
# the OS picks and waits until it says where it listens.
#   start_server WORK_DIR COMMAND...   (COMMAND: the server binary and its flags,
#                                       or `env VAR=... SERVER ...`)
# Sets server_pid, port and (with --metrics_address) metrics_port; the server
# gets SIGTERM when the script exits. Exits the script if the server never
# starts, with its log.
start_server() {
  local work="$1"
  shift
  # A short drain when the script's SIGTERM ends it (a flag given earlier in
  # "$@" yields to this one only if the test does not set it itself).
  case " $* " in
    *" --drain_seconds="*) "$@" >"$work/server.out" 2>"$work/server.log" & ;;
    *) "$@" --drain_seconds=0.5 >"$work/server.out" 2>"$work/server.log" & ;;
  esac
  server_pid=$!
  trap 'kill -TERM "$server_pid" 2>/dev/null || true; wait "$server_pid" 2>/dev/null || true' EXIT
  local wants_metrics=0
  case " $* " in *" --metrics_address="*) wants_metrics=1 ;; esac
  port="" metrics_port=""
  for _ in $(seq 1 200); do  # up to 20 s to load the models
    port="$(sed -n 's/^listening on port \([0-9]*\)$/\1/p' "$work/server.out")"
    metrics_port="$(sed -n 's|.*metrics on http://[^:]*:\([0-9]*\)/metrics.*|\1|p' "$work/server.log")"
    if [ -n "$port" ] && { [ "$wants_metrics" = 0 ] || [ -n "$metrics_port" ]; }; then
      return 0
    fi
    kill -0 "$server_pid" 2>/dev/null || { echo "the server exited"; cat "$work/server.log"; exit 1; }
    sleep 0.1
  done
  echo "the server never said its port"
  cat "$work/server.log"
  exit 1
}
