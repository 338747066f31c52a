#!/usr/bin/env bash
# The upload of a 1M-vertex OFF file as a user runs it, between real processes: a
# geodesic-server on loopback and `geodesic --server ADDR upload FILE`, timed end to end (the
# CLI's start to its exit: read, parse, validate, hash, send, the server's validation and
# preparation, the acknowledgement). Each round uploads with malloc's huge pages (the default of
# both binaries, core/huge_pages.h) and without (GEODESIC_HUGE_PAGES=0 for both processes), one
# after the other, so both see the same load; the mesh is deleted between uploads, so every
# upload stores it anew. Prints the per-upload times, their medians and the server's steps.
#
#   scripts/upload-speed.sh [BUILD_DIR] [ROUNDS]     (defaults: build, 5)
#   MODES=1 scripts/upload-speed.sh                  huge pages only (MODES=0: without only)
set -euo pipefail
cd "$(dirname "$0")/.."

build=${1:-build}
rounds=${2:-5}
cli=$build/client/cli/geodesic
server=$build/server/geodesic-server
for binary in "$cli" "$server"; do
  [ -x "$binary" ] || { echo "upload-speed: $binary not built" >&2; exit 1; }
done

work=$(mktemp -d)
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

# A wavy 1001 x 1001 grid (1002001 vertices, 2M faces), written as ASCII OFF.
/usr/bin/python3 - "$work/grid.off" <<'EOF'
import sys
import numpy as np
n = 1001
x, y = np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float))
z = 0.1 * np.sin(0.05 * x) * np.cos(0.05 * y)
vertices = np.stack([x.ravel(), y.ravel(), z.ravel()], 1)
corner = (np.arange(n - 1)[:, None] * n + np.arange(n - 1)[None, :]).ravel()
faces = np.concatenate([np.stack([corner, corner + 1, corner + n], 1),
                        np.stack([corner + 1, corner + n + 1, corner + n], 1)])
with open(sys.argv[1], "w") as out:
    out.write(f"OFF\n{len(vertices)} {len(faces)} 0\n")
    np.savetxt(out, vertices, fmt="%.10g")
    np.savetxt(out, faces, fmt="3 %d %d %d")
EOF

start_server() {  # $1: huge pages 1 or 0; sets $address
  local log=$work/server-$1.log
  GEODESIC_HUGE_PAGES=$1 "$server" --listen 127.0.0.1:0 --workers 1 >/dev/null 2>"$log" &
  pids+=($!)
  for _ in $(seq 200); do
    if address=$(grep -o 'event=listening address=[^ ]*' "$log" | cut -d= -f3); then return; fi
    sleep 0.05
  done
  echo "upload-speed: the server did not start: $(cat "$log")" >&2
  exit 1
}
start_server 1
address_on=$address
start_server 0
address_off=$address

declare -A times
for round in $(seq "$rounds"); do
  for huge in ${MODES:-1 0}; do
    address=$address_on
    [ "$huge" = 1 ] || address=$address_off
    begin=$(date +%s%N)
    id=$(GEODESIC_HUGE_PAGES=$huge "$cli" --server "$address" upload "$work/grid.off" 2>/dev/null |
      tail -1)
    end=$(date +%s%N)
    ms=$(((end - begin) / 1000000))
    times[$huge]+="$ms "
    echo "round $round, huge pages $huge: $ms ms"
    "$cli" --server "$address" delete "$id" >/dev/null
  done
done

median() { tr ' ' '\n' | grep . | sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
echo
echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg) at the end"
echo "file: $(stat -c %s "$work/grid.off") bytes, 1002001 vertices, 2000000 faces"
for huge in 1 0; do
  echo "huge pages $huge: median $(echo "${times[$huge]}" | median) ms of ${times[$huge]}"
  echo "  server steps (receive, validate, prepare ms), per upload:"
  grep 'rpc=UploadMesh' "$work/server-$huge.log" | grep -o 'receive_ms=[0-9.]* validate_ms=[0-9.]* prepare_ms=[0-9.]*' |
    sed 's/^/    /'
done
