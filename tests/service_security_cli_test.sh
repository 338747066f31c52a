#!/usr/bin/env bash
# TLS and bearer tokens through the executables: geodesic-server --tls-cert/--tls-key
# --auth-token-file on 127.0.0.1 and the CLI's --tls-ca/--auth-token-file. The certificate is
# self-signed for localhost and 127.0.0.1, made with openssl here and removed afterwards.
#   tests/service_security_cli_test.sh PATH/TO/geodesic PATH/TO/geodesic-server MESH
set -uo pipefail

G=${1:?usage: service_security_cli_test.sh GEODESIC GEODESIC_SERVER MESH}
S=${2:?usage: service_security_cli_test.sh GEODESIC GEODESIC_SERVER MESH}
MESH=${3:?usage: service_security_cli_test.sh GEODESIC GEODESIC_SERVER MESH}
source "$(dirname "${BASH_SOURCE[0]}")/cli_test_lib.sh"
make_cert() {  # make_cert NAME
  openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 2 \
    -subj /CN=localhost -addext subjectAltName=DNS:localhost,IP:127.0.0.1 \
    -keyout "$T/$1.key" -out "$T/$1.crt" 2>/dev/null || { echo "FAIL: openssl"; exit 1; }
}
make_cert server
make_cert other
TOKEN=tok-5d1e0c93b7a24f68
printf '%s\n' "$TOKEN" >"$T/token"
printf 'not-the-token\n' >"$T/wrong"

start_server "$T/server.log" --tls-cert "$T/server.crt" --tls-key "$T/server.key" \
  --auth-token-file "$T/token"
check "the listening line says tls=true auth=true" grep -q "tls=true auth=true" "$T/server.log"

SECURE=(--server "$ADDR" --tls-ca "$T/server.crt" --auth-token-file "$T/token")
check "upload over TLS with the token exits 0" bash -c '"$@" upload "'"$MESH"'" >"'"$T"'/up"' _ "$G" "${SECURE[@]}"
ID=$(tail -1 "$T/up")
check "compute over TLS with the token exits 0" \
  bash -c '"$@" >/dev/null' _ "$G" "${SECURE[@]}" compute --mesh-id "$ID" --source 0 --method fmm --output "$T/d.txt"
check "health needs no token" bash -c '[ "$("$0" --server "$1" --tls-ca "$2" health)" = SERVING ]' \
  "$G" "$ADDR" "$T/server.crt"
check "list without a token exits 1 with UNAUTHENTICATED" \
  bash -c '"$0" --server "$1" --tls-ca "$2" list 2>"$3/err"; [ $? -eq 1 ] && grep -q "requires a bearer token" "$3/err"' \
  "$G" "$ADDR" "$T/server.crt" "$T"
check "a wrong token exits 1 and is not echoed" \
  bash -c '"$0" --server "$1" --tls-ca "$2" --auth-token-file "$3/wrong" list 2>"$3/err"; [ $? -eq 1 ] &&
           grep -q "not valid" "$3/err" && ! grep -q not-the-token "$3/err"' "$G" "$ADDR" "$T/server.crt" "$T"
check "a plaintext client fails (exit 1)" \
  bash -c '"$0" --server "$1" --auth-token-file "$2/token" list --timeout 3 2>/dev/null; [ $? -eq 1 ]' "$G" "$ADDR" "$T"
check "a client trusting another CA fails (exit 1)" \
  bash -c '"$0" --server "$1" --tls-ca "$2/other.crt" --auth-token-file "$2/token" list --timeout 3 2>/dev/null; [ $? -eq 1 ]' \
  "$G" "$ADDR" "$T"
check "an unreadable --tls-ca is a usage error naming the file" \
  bash -c '"$0" --server "$1" --tls-ca "$2/nope.crt" list 2>"$2/err"; [ $? -eq 2 ] && grep -q "nope.crt" "$2/err"' \
  "$G" "$ADDR" "$T"
check "--auth-token-file without --server is a usage error" \
  bash -c '"$0" --auth-token-file "$1/token" info x.obj 2>/dev/null; [ $? -eq 2 ]' "$G" "$T"
kill -TERM "$SERVER_PID"
wait "$SERVER_PID"
SERVER_PID=
check "the token appears nowhere in the server's log" bash -c '! grep -q "$0" "$1"' "$TOKEN" "$T/server.log"
check "the log has the refused calls" grep -q "status=UNAUTHENTICATED" "$T/server.log"

: >"$T/empty"
check "an empty token file stops the start (exit 1) with the reason" \
  bash -c '"$0" --listen 127.0.0.1:0 --auth-token-file "$1/empty" 2>"$1/err"; [ $? -eq 1 ] && grep -q "is empty" "$1/err"' "$S" "$T"
check "a key that does not match the certificate stops the start (exit 1)" \
  bash -c '"$0" --listen 127.0.0.1:0 --tls-cert "$1/server.crt" --tls-key "$1/other.key" 2>"$1/err"; [ $? -eq 1 ] && grep -q "does not belong" "$1/err"' "$S" "$T"
check "--tls-cert without --tls-key stops the start (exit 1)" \
  bash -c '"$0" --listen 127.0.0.1:0 --tls-cert "$1/server.crt" 2>/dev/null; [ $? -eq 1 ]' "$S" "$T"

finish service_security_cli_test
