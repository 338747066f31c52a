#!/usr/bin/env bash
# --store through the executables: every upload the CLI saw acknowledged is there after the
# server is killed with SIGKILL right after the last acknowledgement and restarted on the same
# directory; crash leftovers are removed; the limit flags reach the service; --help lists them.
#   tests/service_store_cli_test.sh PATH/TO/geodesic PATH/TO/geodesic-server MESH
set -uo pipefail

G=${1:?usage: service_store_cli_test.sh GEODESIC GEODESIC_SERVER MESH}
S=${2:?usage: service_store_cli_test.sh GEODESIC GEODESIC_SERVER MESH}
MESH=${3:?usage: service_store_cli_test.sh GEODESIC GEODESIC_SERVER MESH}
source "$(dirname "${BASH_SOURCE[0]}")/cli_test_lib.sh"

N=5
for i in $(seq $N); do
  "$G" punch "$MESH" --holes 2 --radius 0.06 --seed "$i" --keep 0 --output "$T/m$i.obj" --map "$T/m$i.map" \
    >/dev/null || { echo "FAIL: punch $i"; exit 1; }
done

STORE=$T/store
start_server "$T/server1.log" --store "$STORE" --max-sources 2
: >"$T/ids"
for i in $(seq $N); do
  "$G" --server "$ADDR" upload "$T/m$i.obj" >"$T/up$i" 2>&1 || { echo "FAIL: upload $i"; cat "$T/up$i"; }
  tail -1 "$T/up$i" >>"$T/ids"
done
# No grace period: the acknowledgements above are all the durability promise there is.
kill -KILL "$SERVER_PID"
wait "$SERVER_PID" 2>/dev/null
SERVER_PID=
check "$N distinct ids were acknowledged" bash -c '[ "$(sort -u "$0" | grep -cE "^[0-9a-f]{32}$")" -eq "$1" ]' "$T/ids" "$N"

# What a crash in the middle of a write leaves behind.
echo "half a mesh" >"$STORE/.tmp-0123456789abcdef0123456789abcdef-1-0"

start_server "$T/server2.log" --store "$STORE" --max-sources 2
check "the restarted server loaded all $N meshes" grep -q "event=store_loaded .*meshes=$N skipped=0 temp_files_removed=1" "$T/server2.log"
check "the crash leftover is gone" bash -c '! ls -A "$0" | grep -q "^\.tmp-"' "$STORE"
"$G" --server "$ADDR" list >"$T/list" 2>&1
check "list shows every acknowledged id" \
  bash -c 'while read -r id; do grep -q "^$id " "$1" || exit 1; done <"$0"' "$T/ids" "$T/list"
FIRST=$(head -1 "$T/ids")
check "a restored mesh answers exactly as a local compute" \
  bash -c '"$0" --server "$1" compute --mesh-id "$2" --source 0 --source 9 --method open-boundary --output "$3/remote.txt" >/dev/null &&
           "$0" compute "$3/m1.obj" --source 0 --source 9 --method open-boundary --output "$3/local.txt" >/dev/null &&
           cmp -s "$3/remote.txt" "$3/local.txt"' "$G" "$ADDR" "$FIRST" "$T"
check "delete removes the mesh's file" \
  bash -c '"$0" --server "$1" delete "$2" >/dev/null && [ ! -e "$3/$2.mesh" ]' "$G" "$ADDR" "$FIRST" "$STORE"

check "--max-sources 2: three sources exit 1 naming the limit" \
  bash -c '"$0" --server "$1" compute --mesh-id "$2" --source 0 --source 1 --source 2 --method fmm --output "$3/x.txt" 2>"$3/err";
           [ $? -eq 1 ] && grep -q "accepts at most 2" "$3/err"' \
  "$G" "$ADDR" "$(sed -n 2p "$T/ids")" "$T"
check "health is SERVING after the refusal" bash -c '[ "$("$0" --server "$1" health)" = SERVING ]' "$G" "$ADDR"
kill -TERM "$SERVER_PID"
wait "$SERVER_PID"
SERVER_PID=

"$S" --help >"$T/help"
for flag in --store --tls-cert --tls-key --auth-token-file --max-vertices --max-faces \
  --max-sources --max-targets --max-concurrent-uploads --max-message-bytes --max-upload-bytes \
  --max-result-bytes --max-list-response-bytes --idle-timeout; do
  check "--help lists $flag" grep -q -- "$flag" "$T/help"
done
check "--max-message-bytes below 2M is a usage error (exit 2)" \
  bash -c '"$0" --max-message-bytes 1K 2>"$1/err"; [ $? -eq 2 ] && grep -q "max-message-bytes" "$1/err"' "$S" "$T"
check "--max-upload-bytes over 4G is a usage error (exit 2)" \
  bash -c '"$0" --max-upload-bytes 5G 2>"$1/err"; [ $? -eq 2 ] && grep -q "max-upload-bytes" "$1/err"' "$S" "$T"
check "a negative --idle-timeout is a usage error (exit 2)" \
  bash -c '"$0" --idle-timeout -1 2>"$1/err"; [ $? -eq 2 ] && grep -q "idle-timeout" "$1/err"' "$S" "$T"
check "--max-concurrent-uploads 0 is a usage error (exit 2)" \
  bash -c '"$0" --max-concurrent-uploads 0 2>/dev/null; [ $? -eq 2 ]' "$S"
check "--max-targets 0 is a usage error (exit 2)" \
  bash -c '"$0" --max-targets 0 2>"$1/err"; [ $? -eq 2 ] && grep -q "max-targets" "$1/err"' "$S" "$T"
check "--max-result-bytes below 1M is a usage error (exit 2)" \
  bash -c '"$0" --max-result-bytes 64K 2>"$1/err"; [ $? -eq 2 ] && grep -q "max-result-bytes" "$1/err"' "$S" "$T"
check "--max-list-response-bytes below 4K is a usage error (exit 2)" \
  bash -c '"$0" --max-list-response-bytes 1K 2>"$1/err"; [ $? -eq 2 ] && grep -q "max-list-response-bytes" "$1/err"' "$S" "$T"
check "a store path that is a file stops the start with exit 1 naming it" \
  bash -c 'touch "$1/file"; "$0" --listen 127.0.0.1:0 --store "$1/file" 2>"$1/err"; [ $? -eq 1 ] && grep -q "$1/file" "$1/err"' "$S" "$T"

finish service_store_cli_test
