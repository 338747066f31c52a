# Shared by the end-to-end shell tests (sourced, not run): a scratch directory, the check
# counter, the CLI's exit-status check, and a geodesic-server on an ephemeral loopback port.
#
#   G=PATH/TO/geodesic; S=PATH/TO/geodesic-server (only for start_server)
#   source "$(dirname "$0")/cli_test_lib.sh"
#   check "what" command...     counts a pass or prints FAIL: what
#   finish NAME                 prints the counts; exits 1 when a check failed

T=$(mktemp -d)
SERVER_PID=
cleanup() {
  [ -n "$SERVER_PID" ] && kill -KILL "$SERVER_PID" 2>/dev/null
  rm -rf "$T"
}
trap cleanup EXIT
passed=0
failed=0

check() {  # check "description" command...
  local what=$1
  shift
  if "$@"; then
    passed=$((passed + 1))
  else
    failed=$((failed + 1))
    echo "FAIL: $what"
  fi
}

# Runs the CLI and checks its exit status; output in $T/out, errors in $T/err.
expect_status() {  # expect_status STATUS args...
  local want=$1
  shift
  "$G" "$@" >"$T/out" 2>"$T/err"
  local got=$?
  if [ "$got" -ne "$want" ]; then
    echo "  geodesic $* exited $got, expected $want; stderr: $(tail -1 "$T/err")"
    return 1
  fi
}

# Starts geodesic-server on 127.0.0.1:0 with 2 workers and the given flags, its stderr in LOG,
# and waits (up to 10 s) for its "listening" line: sets SERVER_PID and ADDR (host:port).
start_server() {  # start_server LOG ARGS...
  local log=$1
  shift
  "$S" --listen 127.0.0.1:0 --workers 2 "$@" 2>"$log" &
  SERVER_PID=$!
  ADDR=
  for _ in $(seq 200); do
    ADDR=$(grep -o 'event=listening address=[^ ]*' "$log" | cut -d= -f3)
    [ -n "$ADDR" ] && return 0
    sleep 0.05
  done
  echo "FAIL: server did not start"
  cat "$log"
  exit 1
}

finish() {  # finish NAME
  echo "$1: $passed passed, $failed failed"
  [ "$failed" -eq 0 ] || exit 1
  exit 0
}
