#!/usr/bin/env bash
# Three geodesic-server replicas behind Debian's nginx, running docker/nginx-grpc.conf with its
# replica lines replaced by loopback servers, and a client (tests/replica_driver.cpp, the C++
# client library under its retry policy) that uploads 20 meshes through nginx and queries each
# of them over and over, checking every answer bit for bit against a local computation:
#   1. routing: each mesh's queries all land on one replica (its request log), the replica that
#      holds it (ListMeshes of every replica);
#   2. one replica is killed with SIGKILL mid-run: its meshes' queries move to the others, the
#      client uploads them again by itself, no query fails;
#   3. a rolling restart: SIGTERM to each replica in turn (it drains and exits 0), restarted on
#      its port and waited for through gRPC health before the next; no query fails;
#   4. another rolling restart onto one --store-shared directory, then a replica killed: the
#      others read its meshes from the store, so the client uploads nothing again.
# Run by ctest (replicas_test) with the binaries' paths; alone it takes them from build/:
#   scripts/test-replicas.sh [GEODESIC_SERVER GEODESIC REPLICA_DRIVER]
# Needs nginx (nginx-light, scripts/install-deps.sh). Everything nginx writes (pid, logs,
# temporary files) goes to a scratch directory; it runs in the foreground, never as a daemon.
set -uo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
S=${1:-$ROOT/build/server/geodesic-server}
G=${2:-$ROOT/build/client/cli/geodesic}
D=${3:-$ROOT/build/tests/replica_driver}
NGINX=${NGINX:-$(command -v nginx || echo /usr/sbin/nginx)}
for binary in "$S" "$G" "$D"; do
  [ -x "$binary" ] || { echo "FAIL: $binary is not built (cmake --build build)"; exit 1; }
done
[ -x "$NGINX" ] || { echo "FAIL: no nginx; run scripts/install-deps.sh (it installs nginx-light)"; exit 1; }

source "$ROOT/tests/cli_test_lib.sh"  # $T, check, finish
REPLICAS=3
declare -a PID ADDR LOG STARTS
NGINX_PID=
DRIVER_PID=
stop_all() {
  local pid
  for pid in "${PID[@]}" "$DRIVER_PID"; do
    [ -n "$pid" ] && kill -KILL "$pid" 2>/dev/null
  done
  # SIGTERM, not SIGKILL: nginx's master stops its workers only when it goes down itself.
  if [ -n "$NGINX_PID" ]; then
    kill -TERM "$NGINX_PID" 2>/dev/null
    wait "$NGINX_PID" 2>/dev/null
  fi
  [ -n "${KEEP_SCRATCH:-}" ] && { echo "scratch directory kept: $T"; return; }
  rm -rf "$T"
}
trap stop_all EXIT
START_SECONDS=$SECONDS

# Bounded waits: each polls a condition; the bound only turns a hang into a failure.
wait_for() {  # wait_for SECONDS what command...
  local bound=$1 what=$2
  shift 2
  local deadline=$((SECONDS + bound))
  until "$@"; do
    if [ "$SECONDS" -ge "$deadline" ]; then
      echo "FAIL: $what (not within ${bound} s)"
      exit 1
    fi
    sleep 0.1
  done
}

listening_address() { grep -o 'event=listening address=[^ ]*' "$1" | cut -d= -f3; }
serving() { [ "$("$G" --server "$1" health 2>/dev/null)" = SERVING ]; }

# start_replica I [PORT [FLAGS...]]: replica I on PORT (0: a free one), waited for until SERVING.
start_replica() {
  local i=$1 port=${2:-0}
  shift 2 2>/dev/null || shift
  STARTS[$i]=$((${STARTS[$i]:-0} + 1))
  LOG[$i]=$T/replica$i.${STARTS[$i]}.log
  "$S" --listen "127.0.0.1:$port" --workers 1 --drain-seconds 20 --cache-bytes 1G "$@" \
    2>"${LOG[$i]}" &
  PID[$i]=$!
  wait_for 60 "replica $i reports its address" grep -qs 'event=listening' "${LOG[$i]}"
  ADDR[$i]=$(listening_address "${LOG[$i]}")
  wait_for 60 "replica $i is SERVING" serving "${ADDR[$i]}"
}

# A restarted replica is back in the balancer's ring once it answers queries through it again
# (nginx skips a replica that failed for fail_timeout; its meshes then come back to it).
answering() { grep -q "rpc=ComputeDistance .*status=OK" "${LOG[$1]}"; }

free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

# The balancer's config: docker/nginx-grpc.conf with the replica lines between its markers
# replaced, the listen port replaced, and nginx's own files moved into the scratch directory.
render_nginx_config() {  # render_nginx_config PORT OUT
  local conf=$ROOT/docker/nginx-grpc.conf servers="" i
  # The parameters of the config's own server lines (max_fails, fail_timeout).
  local parameters
  parameters=$(sed -n '/# replicas: begin/,/# replicas: end/s/^ *server [^ ]* \(.*\);$/\1/p' "$conf" | head -1)
  for i in $(seq 0 $((REPLICAS - 1))); do
    servers+="    server ${ADDR[$i]} $parameters;\\n"
  done
  local files="  client_body_temp_path $NX/temp/body;\\n  proxy_temp_path $NX/temp/proxy;\\n"
  files+="  fastcgi_temp_path $NX/temp/fastcgi;\\n  uwsgi_temp_path $NX/temp/uwsgi;\\n"
  files+="  scgi_temp_path $NX/temp/scgi;"
  sed -e "/# replicas: begin/,/# replicas: end/c\\
$servers" \
    -e "s|^\( *listen \)50061 |\\1127.0.0.1:$1 |" \
    -e "s|^http {|http {\\n$files|" \
    -e "s|access_log /dev/stdout;|access_log $NX/access.log;|" \
    "$conf" >"$2"
}

# --- three replicas and the balancer -----------------------------------------------------
for i in $(seq 0 $((REPLICAS - 1))); do start_replica "$i"; done
NX=$T/nginx
mkdir -p "$NX/temp"
BALANCER=
for attempt in 1 2 3; do  # the free port may be taken before nginx binds it
  port=$(free_port)
  render_nginx_config "$port" "$NX/nginx.conf"
  check "the rendered config names every replica and the port" \
    bash -c '[ "$(grep -c "^ *server 127.0.0.1:" "$0")" -eq "$1" ] && grep -q "listen 127.0.0.1:$2 " "$0" &&
             grep -q "hash \$http_x_mesh_id consistent" "$0" && grep -q "keepalive " "$0" && grep -q "127.0.0.1:[0-9]* max_fails=" "$0"' \
    "$NX/nginx.conf" "$REPLICAS" "$port"
  "$NGINX" -p "$NX" -c "$NX/nginx.conf" -e "$NX/error.log" \
    -g "daemon off; pid $NX/nginx.pid; user $(id -un) $(id -gn);" 2>>"$NX/error.log" &
  NGINX_PID=$!
  deadline=$((SECONDS + 30))
  while kill -0 "$NGINX_PID" 2>/dev/null && [ "$SECONDS" -lt "$deadline" ]; do
    if serving "127.0.0.1:$port"; then BALANCER=127.0.0.1:$port; break; fi
    sleep 0.1
  done
  [ -n "$BALANCER" ] && break
  kill -TERM "$NGINX_PID" 2>/dev/null
  wait "$NGINX_PID" 2>/dev/null
  NGINX_PID=
done
[ -n "$BALANCER" ] || { echo "FAIL: nginx did not serve"; cat "$NX/error.log"; exit 1; }

W=$T/driver
mkdir -p "$W"
"$D" --balancer "$BALANCER" --work-dir "$W" --meshes 20 --threads 4 --min-rounds 3 \
  >"$W/out" 2>"$W/err" &
DRIVER_PID=$!
progress() { sed -n "s/.*\<$1=\([0-9]*\).*/\1/p" "$W/progress" 2>/dev/null; }
rounds_at_least() {
  kill -0 "$DRIVER_PID" 2>/dev/null || { echo "FAIL: the driver ended early"; cat "$W/err"; exit 1; }
  [ "$(progress rounds)" -ge "$1" ] 2>/dev/null
}
wait_for 120 "the driver uploads and queries" rounds_at_least 3
mapfile -t IDS < <(cut -d' ' -f2 "$W/ids")
check "20 meshes were uploaded" [ "${#IDS[@]}" -eq 20 ]

# --- 1. routing --------------------------------------------------------------------------
# Which replica each mesh is on: the one whose log answered its queries.
declare -A OWNER
for i in $(seq 0 $((REPLICAS - 1))); do "$G" --server "${ADDR[$i]}" list >"$T/list$i" 2>&1; done
routed=0
for id in "${IDS[@]}"; do
  answered=() listed=()
  for i in $(seq 0 $((REPLICAS - 1))); do
    grep -q "rpc=ComputeDistance .*mesh=$id .*status=OK" "${LOG[$i]}" && answered+=("$i")
    grep -q "^$id " "$T/list$i" && listed+=("$i")
  done
  if [ "${#answered[@]}" -eq 1 ] && [ "${listed[*]}" = "${answered[*]}" ]; then
    routed=$((routed + 1))
    OWNER[$id]=${answered[0]}
  else
    echo "  mesh $id: queries answered by replicas [${answered[*]}], listed by [${listed[*]}]"
  fi
done
check "every mesh's queries land on one replica, the one that lists it" [ "$routed" -eq 20 ]
for i in $(seq 0 $((REPLICAS - 1))); do
  COUNT[$i]=0
  for id in "${IDS[@]}"; do [ "${OWNER[$id]:-}" = "$i" ] && COUNT[$i]=$((COUNT[$i] + 1)); done
done
echo "meshes per replica: ${COUNT[*]}"
check "the meshes are spread over more than one replica" \
  bash -c '[ "$(printf "%s\n" "$@" | grep -cv "^0$")" -ge 2 ]' _ "${COUNT[@]}"

# --- 2. a replica killed mid-run ---------------------------------------------------------
VICTIM=0
for i in $(seq 0 $((REPLICAS - 1))); do
  [ "${COUNT[$i]}" -gt "${COUNT[$VICTIM]}" ] && VICTIM=$i
done
for i in $(seq 0 $((REPLICAS - 1))); do MARK[$i]=$(wc -l <"${LOG[$i]}"); done
killed_at=$(progress rounds)
kill -KILL "${PID[$VICTIM]}"
wait "${PID[$VICTIM]}" 2>/dev/null
PID[$VICTIM]=
wait_for 120 "the driver goes on after the kill" rounds_at_least $((killed_at + 3))
moved=0
for id in "${IDS[@]}"; do
  [ "${OWNER[$id]:-}" = "$VICTIM" ] || continue
  for i in $(seq 0 $((REPLICAS - 1))); do
    [ "$i" = "$VICTIM" ] && continue
    if grep -q "rpc=ComputeDistance .*mesh=$id .*status=OK" < <(tail -n +"$((MARK[$i] + 1))" "${LOG[$i]}"); then
      moved=$((moved + 1))
      break
    fi
  done
done
check "all ${COUNT[$VICTIM]} meshes of the killed replica $VICTIM are answered by the others" \
  [ "$moved" -eq "${COUNT[$VICTIM]}" ]
check "the client uploaded them again by itself (reuploads=$(progress reuploads))" \
  [ "$(progress reuploads)" -ge "${COUNT[$VICTIM]}" ]
check "no query failed or differed through the kill" \
  [ "$(progress failed)" -eq 0 -a "$(progress mismatched)" -eq 0 ]
start_replica "$VICTIM" "${ADDR[$VICTIM]##*:}"
wait_for 60 "the restarted replica $VICTIM takes queries again" answering "$VICTIM"

# --- 3. a rolling restart ----------------------------------------------------------------
# rolling_restart [FLAGS...]: each replica in turn, restarted with FLAGS.
rolling_restart() {
  local i before status
  for i in $(seq 0 $((REPLICAS - 1))); do
    before=$(progress rounds)
    kill -TERM "${PID[$i]}"
    wait "${PID[$i]}"
    status=$?
    PID[$i]=
    check "replica $i drains and exits 0 on SIGTERM (status $status)" \
      bash -c '[ "$0" -eq 0 ] && grep -q "event=shutdown signal=SIGTERM" "$1" && grep -q "event=stopped" "$1"' \
      "$status" "${LOG[$i]}"
    start_replica "$i" "${ADDR[$i]##*:}" "$@"
    wait_for 60 "the restarted replica $i takes queries again" answering "$i"
    wait_for 120 "the driver goes on after restarting replica $i" rounds_at_least $((before + 2))
  done
}
rolling_restart
check "no query failed or differed through the rolling restart" \
  [ "$(progress failed)" -eq 0 -a "$(progress mismatched)" -eq 0 ]

# --- 4. a shared store -------------------------------------------------------------------
# Rolled over to one --store-shared directory: each mesh is stored there once it is uploaded
# again to its restarted replica. Then a replica killed mid-run costs no re-upload: the others
# read its meshes from the store.
SHARED=$T/shared-store
rolling_restart --store "$SHARED" --store-shared
stored_meshes() { [ "$(find "$SHARED" -maxdepth 1 -name '*.mesh' | wc -l)" -eq 20 ]; }
wait_for 60 "all 20 meshes are in the shared store" stored_meshes
reuploads_before=$(progress reuploads)
VICTIM=$(( (VICTIM + 1) % REPLICAS ))
killed_at=$(progress rounds)
kill -KILL "${PID[$VICTIM]}"
wait "${PID[$VICTIM]}" 2>/dev/null
PID[$VICTIM]=
wait_for 120 "the driver goes on after the kill" rounds_at_least $((killed_at + 3))
start_replica "$VICTIM" "${ADDR[$VICTIM]##*:}" --store "$SHARED" --store-shared
wait_for 60 "the restarted replica $VICTIM takes queries again" answering "$VICTIM"
check "the restarted replica loaded all 20 meshes from the shared store" \
  grep -q "event=store_loaded .*shared=true meshes=20 " "${LOG[$VICTIM]}"
wait_for 120 "the driver goes on after the restart" rounds_at_least $(($(progress rounds) + 2))
check "with a shared store a killed replica's meshes need no re-upload (reuploads stayed $reuploads_before)" \
  [ "$(progress reuploads)" -eq "$reuploads_before" ]

touch "$W/STOP"
wait "$DRIVER_PID"
driver_status=$?
DRIVER_PID=
echo "driver: $(cat "$W/out")"
check "the driver's every query returned the local answer (exit $driver_status)" [ "$driver_status" -eq 0 ]
check "zero failed and zero differing queries over the whole run" \
  [ "$(progress failed)" -eq 0 -a "$(progress mismatched)" -eq 0 -a "$(progress queries)" -ge 400 ]
# (gRPC's own log lines about nginx's HTML error pages are left out.)
grep -q "^replica_driver:" "$W/err" && { echo "driver errors:"; grep "^replica_driver:" "$W/err" | head -20; }
echo "replicas test: $((SECONDS - START_SECONDS)) s"
finish replicas_test
