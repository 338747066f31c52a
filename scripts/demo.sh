#!/usr/bin/env bash
# Demo: start a geodesic server on loopback, punch holes into the Stanford bunny, upload the
# closed and the holed mesh, query plain fast marching (fmm) and open-boundary distance on the
# holed mesh through the server, write PLY files to look at, compare both with fmm on the closed
# original (E_hole, docs/algorithm.md), and stop the server.
#
#   scripts/demo.sh                 builds into build/ if needed, writes into out/
#   BUILD_DIR=... MESH=... SOURCE=... HOLES=... RADIUS=... SEED=... scripts/demo.sh
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=${BUILD_DIR:-build}
MESH=${MESH:-data/bunny.obj}
SOURCE=${SOURCE:-0}
HOLES=${HOLES:-3}
RADIUS=${RADIUS:-0.06}
SEED=${SEED:-1}
OUT=out
G=$BUILD_DIR/client/cli/geodesic
SERVER=$BUILD_DIR/server/geodesic-server

scripts/install-deps.sh
echo "demo: building geodesic and geodesic-server (the first build takes a few minutes)"
scripts/build-targets.sh demo "$BUILD_DIR" geodesic geodesic-server

mkdir -p "$OUT"

# A server on a free loopback port; stopped (SIGTERM: drain, exit 0) whatever happens below.
"$SERVER" --listen 127.0.0.1:0 --workers 2 >"$OUT/server.log" 2>&1 &
server_pid=$!
stop_server() {
  if kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid"
    wait "$server_pid" || { echo "demo: the server did not exit cleanly (see $OUT/server.log)" >&2; return 1; }
  fi
}
trap 'stop_server || true' EXIT
address=""
for _ in $(seq 100); do
  address=$(sed -n 's/.*event=listening address=\([^ ]*\).*/\1/p' "$OUT/server.log")
  [ -n "$address" ] && break
  kill -0 "$server_pid" 2>/dev/null || { cat "$OUT/server.log" >&2; exit 1; }
  sleep 0.1
done
[ -n "$address" ] || { echo "demo: the server did not start" >&2; exit 1; }
"$G" --server "$address" health >/dev/null
echo "demo: server listening on $address"
R=("$G" --server "$address")
mkdir -p "$OUT"
name=$(basename "${MESH%.*}")
holed=$OUT/${name}_holes.obj

echo "demo: punching $HOLES holes of radius $RADIUS * sqrt(area) into $MESH (seed $SEED)"
punch_log=$("$G" punch "$MESH" --holes "$HOLES" --radius "$RADIUS" --seed "$SEED" \
  --keep "$SOURCE" --output "$holed" --map "$OUT/${name}_holes.map")
echo "$punch_log" | sed 's/^/  /'
new_source=$(echo "$punch_log" | grep . | tail -1 | grep -Eo '[0-9]+' | tail -1)

# Upload both meshes; the mesh id is the last line upload prints.
closed_id=$("${R[@]}" upload "$MESH" | tail -1)
holed_id=$("${R[@]}" upload "$holed" | tail -1)
echo "demo: uploaded $MESH as $closed_id and the holed mesh as $holed_id"

# Reference on the closed original, then both methods on the holed mesh (text for the summary,
# PLY with per-vertex distance and colours for viewing). The second query on the same sources
# reuses the server's cached fmm reference field.
"${R[@]}" compute --mesh-id "$closed_id" --source "$SOURCE" --method fmm \
  --output "$OUT/${name}_closed_fmm.txt" >/dev/null
for method in fmm open-boundary; do
  "${R[@]}" compute --mesh-id "$holed_id" --source "$new_source" --method "$method" \
    --output "$OUT/${name}_holes_$method.txt" --shadow-output "$OUT/${name}_holes_$method.shadow" \
    >"$OUT/${name}_holes_$method.log"
  "${R[@]}" compute --mesh-id "$holed_id" --source "$new_source" --method "$method" \
    --output "$OUT/${name}_holes_$method.ply" >/dev/null
done
stop_server
trap - EXIT
echo "demo: server stopped"

python3 - "$OUT" "$name" <<'PY'
import math, sys
out, name = sys.argv[1], sys.argv[2]
def read(path):
    return [float(x) for x in open(path)]
closed = read(f"{out}/{name}_closed_fmm.txt")
fmm = read(f"{out}/{name}_holes_fmm.txt")
ob = read(f"{out}/{name}_holes_open-boundary.txt")
shadow = [int(x) for x in open(f"{out}/{name}_holes_open-boundary.shadow")]
original = [int(x) for x in open(f"{out}/{name}_holes.map")]

def e_hole(field):
    # Mean relative error against fmm on the closed mesh, over finite, non-source vertices.
    errs = [abs(d - closed[o]) / closed[o] for d, o in zip(field, original)
            if math.isfinite(d) and math.isfinite(closed[o]) and closed[o] > 0]
    return sum(errs) / len(errs), max(errs)

both = [(a, b) for a, b in zip(fmm, ob) if math.isfinite(a) and math.isfinite(b)]
diff = [a - b for a, b in both]
in_shadow = [d for d, s in zip(diff, shadow) if s]
ef, ef_max = e_hole(fmm)
eo, eo_max = e_hole(ob)
corrected = next(line.split("corrected:")[1].strip()
                 for line in open(f"{out}/{name}_holes_open-boundary.log") if "corrected:" in line)
print(f"\nholed mesh: {len(fmm)} vertices; shadow region: {sum(shadow)} vertices "
      f"({100 * sum(shadow) / len(fmm):.1f} %), {corrected} lowered by open-boundary")
print(f"fmm - open-boundary: mean {sum(diff) / len(diff):.4g}, max {max(diff):.4g}"
      f" (mean in the shadow {sum(in_shadow) / max(1, len(in_shadow)):.4g})")
print("E_hole (mean relative error against fmm on the closed mesh):")
print(f"  fmm            {100 * ef:.3f} %  (max {100 * ef_max:.2f} %)")
print(f"  open-boundary  {100 * eo:.3f} %  (max {100 * eo_max:.2f} %)")
print(f"  ratio open-boundary / fmm: {eo / ef:.2f}" if ef > 0 else "  fmm has no hole error")
PY
echo
echo "demo: PLY files with per-vertex distance and colours:"
ls "$OUT"/"${name}"_holes_*.ply | sed 's/^/  /'
