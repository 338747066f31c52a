#!/usr/bin/env bash
# End to end through the executables: geodesic-server on 127.0.0.1 (ephemeral port) and the
# remote CLI commands against it. Remote compute must write byte-identical files to a local
# compute; SIGTERM must drain and exit 0. The container HEALTHCHECK runs the same health command.
#   tests/service_cli_test.sh PATH/TO/geodesic PATH/TO/geodesic-server MESH
set -uo pipefail

G=${1:?usage: service_cli_test.sh GEODESIC GEODESIC_SERVER MESH}
S=${2:?usage: service_cli_test.sh GEODESIC GEODESIC_SERVER MESH}
MESH=${3:?usage: service_cli_test.sh GEODESIC GEODESIC_SERVER MESH}
source "$(dirname "${BASH_SOURCE[0]}")/cli_test_lib.sh"

# A holed copy of the mesh, so open-boundary has work to do.
"$G" punch "$MESH" --holes 2 --radius 0.08 --seed 3 --keep 0 --output "$T/holed.obj" \
  --map "$T/holed.map" >"$T/punch.out" || { echo "FAIL: punch"; exit 1; }
HOLED=$T/holed.obj

# A small ListMeshes response limit, so that list has to fetch pages below.
start_server "$T/server.log" --max-list-response-bytes 4K --metrics-listen 127.0.0.1:0

check "health is SERVING with exit 0" \
  bash -c 'out=$("$0" --server "$1" health) && [ "$out" = SERVING ]' "$G" "$ADDR"
check "health of the geodesic service is SERVING" \
  expect_status 0 --server "$ADDR" health --service geodesic.v1.GeodesicService

check "upload exits 0" expect_status 0 --server "$ADDR" upload "$HOLED"
ID=$(tail -1 "$T/out")
check "upload prints a 32-hex-digit id as its last line" bash -c '[[ "$0" =~ ^[0-9a-f]{32}$ ]]' "$ID"
check "a second upload gives the same id and stores nothing" \
  bash -c '"$0" --server "$1" upload "$2" >"$3/again" && [ "$(tail -1 "$3/again")" = "$4" ] &&
           grep -q "already on the server" "$3/again"' "$G" "$ADDR" "$HOLED" "$T" "$ID"

check "remote info exits 0" expect_status 0 --server "$ADDR" info "$ID"
"$G" info "$HOLED" >"$T/local_info"
check "remote info has the local info's lines (after the first)" \
  bash -c 'diff <(tail -n +2 "$0" | head -n -2) <(tail -n +2 "$1")' "$T/out" "$T/local_info"
check "remote info --json is JSON with the boundary loops" \
  bash -c '"$0" --server "$1" info "$2" --json | python3 -c "import json,sys; d=json.load(sys.stdin); assert d[\"num_boundary_loops\"] == 2, d"' \
  "$G" "$ADDR" "$ID"
check "list shows the mesh" \
  bash -c '"$0" --server "$1" list | grep -q "^$2 "' "$G" "$ADDR" "$ID"
# 30 more meshes with 150-byte names: about 6 KB of infos, over the 4 KiB of one response.
for i in $(seq 30); do
  printf 'v 0 0 0\nv 1 0 0\nv 0 %d 0\nf 1 2 3\n' "$i" >"$T/triangle$i.obj"
  "$G" --server "$ADDR" upload "$T/triangle$i.obj" --name "$(printf '%0150d' "$i")" >/dev/null
done
check "list fetches pages: every one of 31 meshes, more than one response carries" \
  bash -c '"$0" --server "$1" list >"$2/list" && [ "$(grep -c "^[0-9a-f]\{32\} " "$2/list")" = 31 ] &&
           grep -q "^31 meshes" "$2/list"' "$G" "$ADDR" "$T"

# --metrics-listen: the listening line names the endpoint, and a plain HTTP GET of /metrics
# (bash's /dev/tcp, no client needed) counts the upload above.
METRICS=$(grep -o 'event=listening .* metrics=[^ ]*' "$T/server.log" | sed 's/.* metrics=//')
check "the listening line names the metrics endpoint" bash -c '[[ "$0" =~ ^127\.0\.0\.1:[0-9]+$ ]]' "$METRICS"
check "GET /metrics counts the upload" bash -c '
  exec 3<>"/dev/tcp/${0%:*}/${0##*:}" && printf "GET /metrics HTTP/1.0\r\n\r\n" >&3 &&
  grep -q "^geodesic_rpc_calls_total{code=\"OK\",rpc=\"UploadMesh\",service=\"geodesic.v1.GeodesicService\"} [1-9]" <&3' "$METRICS"

for method in fmm open-boundary; do
  for ext in txt npy ply; do
    check "remote compute ($method, .$ext) exits 0" \
      expect_status 0 --server "$ADDR" compute --mesh-id "$ID" --source 0 --source 17 \
      --source-point 5:0.2,0.3,0.5 --method "$method" --lambda 0.3 \
      --output "$T/remote_$method.$ext" --shadow-output "$T/remote_$method.$ext.shadow"
    "$G" compute "$HOLED" --source 0 --source 17 --source-point 5:0.2,0.3,0.5 --method "$method" \
      --lambda 0.3 --output "$T/local_$method.$ext" --shadow-output "$T/local_$method.$ext.shadow" \
      >/dev/null
    check "remote and local compute ($method, .$ext) write identical files" \
      cmp -s "$T/remote_$method.$ext" "$T/local_$method.$ext"
    check "remote and local shadow masks ($method) are identical" \
      cmp -s "$T/remote_$method.$ext.shadow" "$T/local_$method.$ext.shadow"
  done
done
check "a repeated source set reuses the cached reference field" \
  bash -c '"$0" --server "$1" compute --mesh-id "$2" --source 0 --source 17 --source-point 5:0.2,0.3,0.5 --method open-boundary --lambda 0.9 --output "$3/l9.txt" | grep -q "from the server.s cache"' \
  "$G" "$ADDR" "$ID" "$T"

check "remote fill exits 0" \
  expect_status 0 --server "$ADDR" fill --mesh-id "$ID" --output "$T/remote_filled.obj"
"$G" fill "$HOLED" --output "$T/local_filled.obj" >/dev/null
check "remote and local fill write identical meshes" \
  cmp -s "$T/remote_filled.obj" "$T/local_filled.obj"
check "remote fill with a bad output extension is a usage error (exit 2)" \
  expect_status 2 --server "$ADDR" fill --mesh-id "$ID" --output "$T/filled.xyz"
for method in fmm open-boundary; do
  check "remote compute --target ($method) writes the local file" bash -c '
"$0" --server "$1" compute --mesh-id "$2" --source 0 --source 17 --method "$4" \
  --target 3 --target-point 5:0.2,0.3,0.5 --target 0 --output "$3/rt_$4.csv" >/dev/null &&
"$0" compute "$5" --source 0 --source 17 --method "$4" \
  --target 3 --target-point 5:0.2,0.3,0.5 --target 0 --output "$3/lt_$4.csv" >/dev/null 2>&1 &&
cmp -s "$3/rt_$4.csv" "$3/lt_$4.csv" && test "$(grep -c "" "$3/rt_$4.csv")" = 4' \
    "$G" "$ADDR" "$ID" "$T" "$method" "$HOLED"
  for ext in npy csv; do
    check "remote and local matrix ($method, .$ext) write identical files" bash -c '
"$0" --server "$1" matrix --mesh-id "$2" --source 0 --source 17 --source-point 5:0.2,0.3,0.5 \
  --target 3 --target 40 --method "$4" --output "$3/rm_$4.$6" >/dev/null &&
"$0" matrix "$5" --source 0 --source 17 --source-point 5:0.2,0.3,0.5 \
  --target 3 --target 40 --method "$4" --output "$3/lm_$4.$6" >/dev/null 2>&1 &&
cmp -s "$3/rm_$4.$6" "$3/lm_$4.$6"' "$G" "$ADDR" "$ID" "$T" "$method" "$HOLED" "$ext"
  done
done
for method in fmm open-boundary; do
  for ext in obj csv json; do
    check "remote and local path ($method, .$ext) write identical files" bash -c '
"$0" --server "$1" path --mesh-id "$2" --source 0 --target 40 --target 900 \
  --target-point 5:0.2,0.3,0.5 --method "$4" --output "$3/rp_$4.$6" >/dev/null &&
"$0" path "$5" --source 0 --target 40 --target 900 \
  --target-point 5:0.2,0.3,0.5 --method "$4" --output "$3/lp_$4.$6" >/dev/null 2>&1 &&
cmp -s "$3/rp_$4.$6" "$3/lp_$4.$6"' "$G" "$ADDR" "$ID" "$T" "$method" "$HOLED" "$ext"
  done
done
check "a remote path without targets is a usage error (exit 2)" \
  expect_status 2 --server "$ADDR" path --mesh-id "$ID" --source 0 --method fmm --output "$T/x.obj"
check "a remote path target out of range exits 1 naming it" bash -c '
"$0" --server "$1" path --mesh-id "$2" --source 0 --target 0 --target 99999999 --method fmm \
  --output "$3/x.obj" 2>"$3/perr"; test $? = 1 && grep -q "target 1" "$3/perr"' "$G" "$ADDR" "$ID" "$T"
check "remote matrix rows equal remote compute --target of each source" bash -c '
for s in 0 17; do
  "$0" --server "$1" compute --mesh-id "$2" --source $s --method open-boundary --target 3 \
    --target 40 --output "$3/row_$s.txt" >/dev/null || exit 1
done
test "$(paste -sd, "$3/row_0.txt"; paste -sd, "$3/row_17.txt")" = "$(head -2 "$3/rm_open-boundary.csv")"' \
  "$G" "$ADDR" "$ID" "$T"
check "a remote matrix target out of range exits 1" \
  expect_status 1 --server "$ADDR" matrix --mesh-id "$ID" --source 0 --target 0 \
  --target 99999999 --method fmm --output "$T/x.npy"
check "a remote matrix target out of range is named on stderr" grep -q "target 1" "$T/err"

check "a source out of range exits 1 with the reason" \
  expect_status 1 --server "$ADDR" compute --mesh-id "$ID" --source 99999999 --method fmm \
  --output "$T/x.txt"
check "a bad lambda is a usage error (exit 2)" \
  expect_status 2 --server "$ADDR" compute --mesh-id "$ID" --source 0 --method fmm --lambda 2 \
  --output "$T/x.txt"
check "an unknown flag is a usage error (exit 2)" expect_status 2 --server "$ADDR" list --bogus
check "a malformed mesh id is a usage error (exit 2)" \
  expect_status 2 --server "$ADDR" info not-a-mesh-id
check "every remote command has --help" \
  bash -c 'for c in upload info list delete health compute fill matrix path; do "$0" --server "$1" $c --help | grep -q usage || exit 1; done' \
  "$G" "$ADDR"

# Bad input through the CLI (docs/reliability.md, "Bad input"): exit 1 with the reason for what
# the server or the file rejects, exit 2 for usage errors, and the server is still serving.
expect_reason() {  # expect_reason STATUS "stderr substring" args...
  local want=$1 reason=$2
  shift 2
  expect_status "$want" "$@" || return 1
  grep -qF -- "$reason" "$T/err" || { echo "  stderr lacks '$reason': $(tail -1 "$T/err")"; return 1; }
}
: >"$T/empty.obj"
check "uploading an empty file exits 1" \
  expect_reason 1 "the file is empty" --server "$ADDR" upload "$T/empty.obj"
printf 'this is not an off file\n' >"$T/garbage.off"
check "uploading a garbage file exits 1" \
  expect_reason 1 "line 1: expected 'OFF'" --server "$ADDR" upload "$T/garbage.off"
printf 'ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n\0\0' \
  >"$T/truncated.ply"
check "uploading a truncated binary PLY exits 1" \
  expect_reason 1 "the data ends inside element 'vertex'" --server "$ADDR" upload "$T/truncated.ply"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 3 2 1\n' >"$T/duplicate.obj"
check "uploading a mesh with a duplicate face exits 1" \
  expect_reason 1 "duplicates face 0" --server "$ADDR" upload "$T/duplicate.obj"
printf 'v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n' >"$T/nan.obj"
check "uploading a mesh with a NaN coordinate exits 1" \
  expect_reason 1 "vertex 1 has a non-finite coordinate" --server "$ADDR" upload "$T/nan.obj"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n' >"$T/range.obj"
check "uploading a face index out of range exits 1" \
  expect_reason 1 "references vertex" --server "$ADDR" upload "$T/range.obj"
check "a negative source is a usage error (exit 2)" \
  expect_reason 2 "'-1' is not a non-negative integer" --server "$ADDR" compute --mesh-id "$ID" \
  --source -1 --method fmm --output "$T/x.txt"
check "lambda below 0 is a usage error (exit 2)" \
  expect_reason 2 "-0.5 is not in [0, 1]" --server "$ADDR" compute --mesh-id "$ID" --source 0 \
  --method open-boundary --lambda -0.5 --output "$T/x.txt"
check "duplicate sources are fine (exit 0)" \
  expect_status 0 --server "$ADDR" compute --mesh-id "$ID" --source 0 --source 0 --method fmm \
  --output "$T/x.txt"
check "zero sources is a usage error (exit 2)" \
  expect_reason 2 "no source given" --server "$ADDR" compute --mesh-id "$ID" --method fmm \
  --output "$T/x.txt"
check "lambda NaN is a usage error (exit 2)" \
  expect_reason 2 "'nan' is not a number" --server "$ADDR" compute --mesh-id "$ID" --source 0 \
  --method open-boundary --lambda nan --output "$T/x.txt"
check "barycentric coordinates not summing to 1 exit 1" \
  expect_reason 1 "not 1" --server "$ADDR" compute --mesh-id "$ID" --source-point 0:0.5,0.6,0.1 \
  --method fmm --output "$T/x.txt"
check "an unknown mesh id exits 1" \
  expect_reason 1 "no mesh with id $(printf 'a%.0s' $(seq 32))" --server "$ADDR" compute \
  --mesh-id "$(printf 'a%.0s' $(seq 32))" --source 0 --method fmm --output "$T/x.txt"
check "the server is still serving after the bad input" \
  bash -c '[ "$("$0" --server "$1" health)" = SERVING ]' "$G" "$ADDR"

check "delete exits 0" expect_status 0 --server "$ADDR" delete "$ID"
check "info of a deleted mesh exits 1 naming the id" \
  bash -c '! "$0" --server "$1" info "$2" 2>"$3/err" && grep -q "$2" "$3/err"' "$G" "$ADDR" "$ID" "$T"

kill -TERM "$SERVER_PID"
wait "$SERVER_PID"
status=$?
SERVER_PID=
check "SIGTERM stops the server with exit 0" [ "$status" -eq 0 ]
check "the server logged its shutdown" grep -q "event=stopped" "$T/server.log"
check "the server logged one structured line per request" \
  grep -q "rpc=ComputeDistance .*sources=3 method=open_boundary .*status=OK" "$T/server.log"
check "health fails (exit 1) once the server is gone" \
  expect_status 1 --server "$ADDR" health --timeout 2
check "an unreachable server is reported on stderr" grep -q "server $ADDR" "$T/err"

finish service_cli_test
