#!/usr/bin/env bash
# End-to-end checks of the `geodesic` CLI contract: exit statuses, output formats, help, punch.
#   tests/cli_test.sh PATH/TO/geodesic MESH     (MESH: a closed mesh)
set -uo pipefail

G=${1:?usage: cli_test.sh PATH/TO/geodesic MESH}
MESH=${2:?usage: cli_test.sh PATH/TO/geodesic MESH}
source "$(dirname "${BASH_SOURCE[0]}")/cli_test_lib.sh"
lines() { grep -c '' "$1"; }

# --- help and usage errors ---
check "top-level --help exits 0 and lists the commands" \
  bash -c '"$0" --help | grep -q compute && "$0" --help | grep -q punch' "$G"
for cmd in info compute punch; do
  check "$cmd --help exits 0 with a usage line" \
    bash -c '"$0" "$1" --help | grep -q "^usage: geodesic $1"' "$G" "$cmd"
done
check "no command: usage error" expect_status 2
check "unknown command: usage error" expect_status 2 frobnicate
check "unknown global option: usage error" expect_status 2 --frob info "$MESH"
check "unknown flag: usage error" expect_status 2 compute "$MESH" --bogus-flag
check "unknown flag named on stderr" grep -q -- "--bogus-flag" "$T/err"
check "missing --output: usage error" expect_status 2 compute "$MESH" --source 0 --method fmm
check "missing required flag named" grep -q -- "--output" "$T/err"
check "no source: usage error" expect_status 2 compute "$MESH" --method fmm --output "$T/x.txt"
check "bad number: usage error" \
  expect_status 2 compute "$MESH" --source 0 --method fmm --lambda abc --output "$T/x.txt"
check "negative vertex: usage error" \
  expect_status 2 compute "$MESH" --source -3 --method fmm --output "$T/x.txt"
check "bad method: usage error" \
  expect_status 2 compute "$MESH" --source 0 --method dijkstra --output "$T/x.txt"
check "lambda outside [0, 1]: usage error" \
  expect_status 2 compute "$MESH" --source 0 --method open-boundary --lambda 2 --output "$T/x.txt"
check "bad output extension: usage error" \
  expect_status 2 compute "$MESH" --source 0 --method fmm --output "$T/x.bin"
check "bad source point: usage error" \
  expect_status 2 compute "$MESH" --source-point 3:0.5,0.5 --method fmm --output "$T/x.txt"
check "punch without --keep: usage error" \
  expect_status 2 punch "$MESH" --holes 2 --radius 0.05 --output "$T/h.off" --map "$T/h.map"
check "punch --holes 0: usage error" \
  expect_status 2 punch "$MESH" --holes 0 --radius 0.05 --keep 0 --output "$T/h.off" --map "$T/h.map"
# A mesh file where `--server ... info` wants a mesh id: a build with remote commands rejects the
# argument before connecting, a build without them rejects --server; both are usage errors.
check "--server info MESHFILE: usage error (not a mesh id, or no remote commands)" \
  expect_status 2 --server localhost:1 info "$MESH"
check "--server info MESHFILE: stderr says why" \
  grep -qE "is not a mesh id|has no remote commands" "$T/err"

# --- failures (exit 1) ---
check "missing mesh file: failure" expect_status 1 info "$T/does-not-exist.obj"
head -c 3000 /dev/urandom >"$T/garbage.off"
check "garbage mesh: failure" expect_status 1 info "$T/garbage.off"
check "out-of-range source: failure" \
  expect_status 1 compute "$MESH" --source 99999999 --method fmm --output "$T/x.txt"
check "out-of-range source named on stderr" grep -q 99999999 "$T/err"
check "source face out of range: failure" \
  expect_status 1 compute "$MESH" --source-point 99999999:0.2,0.3,0.5 --method fmm --output "$T/x.txt"
check "punch keep vertex out of range: failure" \
  expect_status 1 punch "$MESH" --holes 2 --radius 0.05 --keep 99999999 --output "$T/h.off" --map "$T/h.map"
check "unwritable output: failure" \
  expect_status 1 compute "$MESH" --source 0 --method fmm --output "$T/no/such/dir/x.txt"

# --- info ---
check "info exits 0" expect_status 0 info "$MESH"
check "info reports vertices and watertightness" \
  bash -c 'grep -q "^vertices: " "$0" && grep -q "^watertight: yes" "$0"' "$T/out"
check "info reports a closed mesh as orientable" grep -q "^orientable: yes" "$T/out"
# A Moebius strip (8 quads, a half twist): one boundary loop, not orientable.
python3 - "$T/moebius.obj" <<'PY'
import math, sys
n = 8
with open(sys.argv[1], "w") as out:
    for i in range(n):
        u = 2 * math.pi * i / n
        for w in (-0.3, 0.3):
            r = 1 + w * math.cos(u / 2)
            out.write(f"v {r * math.cos(u)} {r * math.sin(u)} {w * math.sin(u / 2)}\n")
    for i in range(n):
        a, b = 2 * i + 1, 2 * i + 2
        c, d = (2 * i + 3, 2 * i + 4) if i + 1 < n else (2, 1)
        out.write(f"f {a} {c} {d}\nf {a} {d} {b}\n")
PY
check "info reports a Moebius strip as not orientable with one cross-cap" \
  bash -c '"$0" info "$1" >"$2/moebius_info" && grep -q "^orientable: no (non-orientable genus 1)" "$2/moebius_info" &&
           grep -q "^watertight: no" "$2/moebius_info"' "$G" "$T/moebius.obj" "$T"
check "info --json exits 0" expect_status 0 info "$MESH" --json
cp "$T/out" "$T/info.json"
check "info --json is one JSON object with the analysis" python3 - "$T/info.json" <<'PY'
import json, sys
info = json.load(open(sys.argv[1]))
for key in ("num_vertices", "num_faces", "num_edges", "num_components", "euler_characteristic",
            "genus", "orientable", "nonorientable_genus", "watertight", "num_boundary_loops",
            "boundary_loops", "bounding_box",
            "mean_edge_length", "total_area"):
    assert key in info, key
assert info["watertight"] is True and info["num_boundary_loops"] == 0
assert info["orientable"] is True and info["nonorientable_genus"] == 0
assert info["num_vertices"] - info["num_edges"] + info["num_faces"] == info["euler_characteristic"]
PY
NV=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["num_vertices"])' "$T/info.json")

# --- punch ---
check "punch exits 0" expect_status 0 punch "$MESH" --holes 3 --radius 0.07 --seed 5 --keep 0 \
  --output "$T/holed.off" --map "$T/holed.map"
KEPT=$(grep . "$T/out" | tail -1 | grep -Eo '[0-9]+' | tail -1)
check "punch wrote the mesh and the map" test -s "$T/holed.off" -a -s "$T/holed.map"
"$G" info "$T/holed.off" --json >"$T/holed.json" 2>/dev/null
HNV=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["num_vertices"])' "$T/holed.json")
check "punch map has one line per vertex of the holed mesh" test "$(lines "$T/holed.map")" = "$HNV"
check "the holed mesh has three boundary loops" python3 -c '
import json, sys
assert json.load(open(sys.argv[1]))["num_boundary_loops"] == 3' "$T/holed.json"
check "the keep vertex maps back to vertex 0" test "$(sed -n "$((KEPT + 1))p" "$T/holed.map")" = 0
check "punch is deterministic for a seed" bash -c '
"$0" punch "$1" --holes 3 --radius 0.07 --seed 5 --keep 0 --output "$2/again.off" --map "$2/again.map" >/dev/null 2>&1 &&
cmp -s "$2/holed.map" "$2/again.map"' "$G" "$MESH" "$T"

# --- compute: every output format ---
check "compute .txt exits 0" \
  expect_status 0 compute "$MESH" --source 0 --method fmm --output "$T/d.txt" --shadow-output "$T/s.txt"
check "summary names the method" grep -q "^method: fmm" "$T/out"
check ".txt has one line per vertex" test "$(lines "$T/d.txt")" = "$NV"
check ".txt source distance is 0 and no value is negative" python3 -c '
import sys
d = [float(x) for x in open(sys.argv[1])]
assert d[0] == 0 and all(x >= 0 for x in d) and max(d) > 0' "$T/d.txt"
check "fmm shadow on a closed mesh: one 0 per vertex" \
  bash -c 'test "$(grep -c "^0$" "$0")" = "$1" -a "$(grep -c "" "$0")" = "$1"' "$T/s.txt" "$NV"
check "compute .csv exits 0" expect_status 0 compute "$MESH" --source 0 --method fmm --output "$T/d.csv"
check ".csv has a header and one row per vertex" \
  bash -c 'test "$(head -1 "$0")" = "vertex,distance" -a "$(grep -c "" "$0")" = "$(($1 + 1))"' "$T/d.csv" "$NV"
check "compute .npy exits 0" expect_status 0 compute "$MESH" --source 0 --method fmm --output "$T/d.npy"
check ".npy is float64 with the vertex count as shape" python3 - "$T/d.npy" "$T/d.txt" "$NV" <<'PY'
import ast, struct, sys
data = open(sys.argv[1], "rb").read()
assert data[:6] == b"\x93NUMPY", data[:6]
header_len = struct.unpack("<H", data[8:10])[0]
header = ast.literal_eval(data[10:10 + header_len].decode("latin1"))
n = int(sys.argv[3])
assert header["descr"] == "<f8" and header["shape"] == (n,), header
values = struct.unpack("<%dd" % n, data[10 + header_len:])
text = [float(x) for x in open(sys.argv[2])]
assert all(abs(a - b) <= 1e-12 * max(1, abs(b)) for a, b in zip(values, text))
PY
check "compute .ply exits 0" expect_status 0 compute "$MESH" --source 0 --method fmm --output "$T/d.ply"
check ".ply header declares the vertices, a distance and colours" python3 - "$T/d.ply" "$NV" <<'PY'
import sys
data = open(sys.argv[1], "rb").read()
header = data[:data.index(b"end_header")].decode("ascii")
assert header.startswith("ply"), header
assert ("element vertex %s" % sys.argv[2]) in header, header
assert "distance" in header and "red" in header, header
PY
check "a face-point source works" \
  expect_status 0 compute "$MESH" --source-point 0:0.2,0.3,0.5 --method fmm --output "$T/fp.txt"
check "--max-distance leaves far vertices at inf" bash -c '
"$0" compute "$1" --source 0 --method fmm --max-distance 1e-9 --output "$2/near.txt" >/dev/null 2>&1 &&
grep -q "^inf$" "$2/near.txt"' "$G" "$MESH" "$T"

# --- compute on the holed mesh: open-boundary never above fmm ---
SRC=${KEPT:-0}
check "fmm on the holed mesh exits 0" expect_status 0 compute "$T/holed.off" --source "$SRC" \
  --method fmm --output "$T/hf.txt" --shadow-output "$T/hfs.txt"
check "open-boundary on the holed mesh exits 0" expect_status 0 compute "$T/holed.off" \
  --source "$SRC" --method open-boundary --lambda 0.5 --output "$T/ho.txt" --shadow-output "$T/hos.txt"
check "open-boundary summary reports shadow and corrected counts" \
  grep -q "^shadow: [0-9]* vertices, corrected: [0-9]*" "$T/out"
check "holed outputs have one line per vertex" bash -c '
for f in hf ho hfs hos; do test "$(grep -c "" "$0/$f.txt")" = "$1" || exit 1; done' "$T" "$HNV"
check "0 <= open-boundary <= fmm, and the holes cast a shadow" python3 - "$T" <<'PY'
import math, sys
t = sys.argv[1]
f = [float(x) for x in open(t + "/hf.txt")]
o = [float(x) for x in open(t + "/ho.txt")]
shadow = [int(x) for x in open(t + "/hos.txt")]
assert len(f) == len(o)
for a, b in zip(f, o):
    assert not math.isnan(b) and b >= 0 and b <= a * (1 + 1e-9) + 1e-12, (a, b)
assert set(shadow) <= {0, 1} and sum(shadow) > 0
PY

# --- fill ---
check "fill without --output: usage error" expect_status 2 fill "$T/holed.off"
check "fill --continuity 3: usage error" \
  expect_status 2 fill "$T/holed.off" --continuity 3 --output "$T/filled.off"
check "fill exits 0" expect_status 0 fill "$T/holed.off" --output "$T/filled.off"
check "fill reports every loop filled" grep -q "^filled 3 of 3 boundary loops" "$T/out"
check "the filled mesh keeps the holed mesh's vertices first, in order, and has no boundary" \
  python3 - "$T/holed.off" "$T/filled.off" "$G" <<'PY'
import subprocess, sys
def vertices(path):
    lines = [l for l in open(path) if l.strip() and not l.startswith("#")]
    nv = int(lines[1].split()[0]) if lines[0].strip() == "OFF" else int(lines[0].split()[1])
    start = 2 if lines[0].strip() == "OFF" else 1
    return [tuple(float(x) for x in l.split()[:3]) for l in lines[start:start + nv]]
holed, filled = vertices(sys.argv[1]), vertices(sys.argv[2])
assert len(filled) > len(holed), (len(filled), len(holed))
for a, b in zip(holed, filled):
    assert max(abs(x - y) for x, y in zip(a, b)) <= 1e-9 * max(1.0, max(map(abs, a))), (a, b)
info = subprocess.run([sys.argv[3], "info", sys.argv[2]], capture_output=True, text=True).stdout
assert "watertight: yes" in info and "boundary loops: 0" in info, info
PY

# --- compute --target and matrix: the full field's values at the targets ---
check "compute --target exits 0" expect_status 0 compute "$MESH" --source 0 --method fmm \
  --target 5 --target 1 --target 5 --output "$T/t.txt"
check "compute --target writes the full field's lines, in target order" \
  bash -c 'test "$(cat "$0")" = "$(sed -n "6p;2p" "$1" | tac; sed -n 6p "$1")"' "$T/t.txt" "$T/d.txt"
check "compute --target .csv has a target header" bash -c '
"$0" compute "$1" --source 0 --method fmm --target 3 --output "$2/t.csv" >/dev/null 2>&1 &&
test "$(head -1 "$2/t.csv")" = "target,distance" && test "$(sed -n 2p "$2/t.csv")" = "0,$(sed -n 4p "$2/d.txt")"' \
  "$G" "$MESH" "$T"
check "compute --target with .ply: usage error" \
  expect_status 2 compute "$MESH" --source 0 --method fmm --target 3 --output "$T/t.ply"
check "compute --target out of range: failure naming the target" bash -c '
"$0" compute "$1" --source 0 --method fmm --target 3 --target 99999999 --output "$2/t.txt" 2>"$2/terr";
test $? = 1 && grep -q "target 1" "$2/terr"' "$G" "$MESH" "$T"
check "matrix --help exits 0" bash -c '"$0" matrix --help | grep -q "^usage: geodesic matrix"' "$G"
check "matrix without targets: usage error" \
  expect_status 2 matrix "$MESH" --source 0 --method fmm --output "$T/m.npy"
check "matrix .txt: usage error" \
  expect_status 2 matrix "$MESH" --source 0 --target 1 --method fmm --output "$T/m.txt"
check "matrix .csv exits 0" expect_status 0 matrix "$MESH" --source 0 --source 9 \
  --target 5 --target 1 --method open-boundary --output "$T/m.csv"
"$G" compute "$MESH" --source 9 --method open-boundary --output "$T/d9.txt" >/dev/null 2>&1
"$G" compute "$MESH" --source 0 --method open-boundary --output "$T/d0.txt" >/dev/null 2>&1
check "matrix rows are the full fields at the targets" bash -c '
test "$(sed -n 1p "$0")" = "$(sed -n 6p "$1"),$(sed -n 2p "$1")" &&
test "$(sed -n 2p "$0")" = "$(sed -n 6p "$2"),$(sed -n 2p "$2")"' "$T/m.csv" "$T/d0.txt" "$T/d9.txt"
check "matrix .npy exits 0" expect_status 0 matrix "$MESH" --source 0 --source 9 \
  --target 5 --target 1 --target 7 --method fmm --output "$T/m.npy"
check "matrix .npy is float64 of shape (sources, targets)" python3 - "$T/m.npy" <<'PY'
import ast, struct, sys
data = open(sys.argv[1], "rb").read()
header_len = struct.unpack("<H", data[8:10])[0]
header = ast.literal_eval(data[10:10 + header_len].decode("latin1"))
assert header["descr"] == "<f8" and header["shape"] == (2, 3), header
values = struct.unpack("<6d", data[10 + header_len:])
assert values[0] > 0 and values[3] > 0, values
PY

# --- path: the geodesic path from each target back to its source ---
check "path --help exits 0" bash -c '"$0" path --help | grep -q "^usage: geodesic path"' "$G"
check "path without targets: usage error" \
  expect_status 2 path "$MESH" --source 0 --method fmm --output "$T/p.obj"
check "path .txt: usage error" \
  expect_status 2 path "$MESH" --source 0 --target 1 --method fmm --output "$T/p.txt"
check "path target out of range: failure naming the target" bash -c '
"$0" path "$1" --source 0 --method fmm --target 3 --target 99999999 --output "$2/p.obj" 2>"$2/perr";
test $? = 1 && grep -q "target 1" "$2/perr"' "$G" "$MESH" "$T"
for ext in obj csv json; do
  check "path .$ext exits 0" expect_status 0 path "$MESH" --source 0 --target 500 \
    --target-point 10:0.2,0.3,0.5 --target 0 --method open-boundary --output "$T/p.$ext"
  cp "$T/out" "$T/path-$ext.out"
done
check "path summary: one line per path with its length and hole share" bash -c '
grep -qE "^path 0: length [0-9.]+ to source 0, across holes 0 \(0.0 %\)" "$0" &&
grep -qE "^path 2: length 0 to source 0" "$0"' "$T/path-obj.out"
check "path .obj: v lines, then one l line per path of two points or more" python3 - "$T/p.obj" <<'PY'
import sys
lines = [l.split() for l in open(sys.argv[1]) if l.strip() and not l.startswith("#")]
v = [l for l in lines if l[0] == "v"]
l = [l for l in lines if l[0] == "l"]
assert lines.index(l[0]) == len(v), "l lines come after the v lines"
assert len(l) == 2, l  # the third target is the source: one point, no line
for line in l:
    idx = [int(i) for i in line[1:]]
    assert all(1 <= i <= len(v) for i in idx) and idx == list(range(idx[0], idx[0] + len(idx)))
PY
check "path .csv and .json hold the same points; json lengths match the summary" \
  python3 - "$T/p.csv" "$T/p.json" "$T/path-obj.out" <<'PY'
import csv, json, math, re, sys
rows = list(csv.DictReader(open(sys.argv[1])))
assert list(rows[0].keys()) == "target,index,x,y,z,face,b0,b1,b2,across_hole".split(","), rows[0]
paths = json.load(open(sys.argv[2]))["paths"]
assert len(paths) == 3
assert len(rows) == sum(len(p["points"]) for p in paths)
summary = open(sys.argv[3]).read()
for t, p in enumerate(paths):
    pts = [r for r in rows if int(r["target"]) == t]
    assert [int(r["index"]) for r in pts] == list(range(len(pts)))
    for r, q in zip(pts, p["points"]):
        assert math.isclose(float(r["x"]), q["x"]) and int(r["face"]) == q["face"]
        assert abs(sum(float(r[k]) for k in ("b0", "b1", "b2")) - 1) < 1e-9
    # The polyline's length is the path's (a closed mesh: no fill stretches it).
    length = sum(math.dist((a["x"], a["y"], a["z"]), (b["x"], b["y"], b["z"]))
                 for a, b in zip(p["points"], p["points"][1:]))
    assert math.isclose(length, p["length"], rel_tol=1e-12, abs_tol=1e-12), (length, p["length"])
    m = re.search(r"^path %d: length ([0-9.e+-]+)" % t, summary, re.M)
    assert m and math.isclose(float(m.group(1)), p["length"], rel_tol=1e-8), (m, p["length"])
assert paths[2]["length"] == 0 and len(paths[2]["points"]) == 1
PY
"$G" punch "$MESH" --holes 3 --radius 0.08 --seed 3 --keep 0 --output "$T/ph.obj" \
  --map "$T/ph.map" >/dev/null 2>&1
check "path across holes: open-boundary's path crosses a fill, fmm's walks around it" bash -c '
"$0" path "$1" --source 0 --target 4000 --method fmm --output "$2/pf.json" >"$2/pf.out" 2>&1 &&
"$0" path "$1" --source 0 --target 4000 --method open-boundary --output "$2/po.json" >"$2/po.out" 2>&1 &&
grep -qE "^path 0: .* across holes 0 \(0.0 %\)" "$2/pf.out" &&
grep -qE "^path 0: .* across holes [0-9.]+ \([1-9][0-9.]* %\)" "$2/po.out"' "$G" "$T/ph.obj" "$T"
check "path across holes: shorter than the detour, fill points flagged" python3 - "$T/pf.json" "$T/po.json" <<'PY'
import json, sys
fmm = json.load(open(sys.argv[1]))["paths"][0]
ob = json.load(open(sys.argv[2]))["paths"][0]
assert ob["length"] < fmm["length"], (ob["length"], fmm["length"])
assert any(p["across_hole"] for p in ob["points"]) and not any(p["across_hole"] for p in fmm["points"])
assert ob["across_hole_length"] > 0
PY

"$G" compute "$T/ph.obj" --source 0 --method open-boundary --output "$T/po.txt" >/dev/null 2>&1
"$G" path "$T/ph.obj" --source 0 --target 4000 --method open-boundary --output "$T/po.obj" >/dev/null 2>&1
check "render --path draws the path over the field" bash -c '
"$0" render "$1" --field "$2/po.txt" --width 64 --height 64 --output "$2/plain.png" >/dev/null 2>&1 &&
"$0" render "$1" --field "$2/po.txt" --path "$2/po.obj" --width 64 --height 64 --output "$2/path.png" >/dev/null 2>&1 &&
! cmp -s "$2/plain.png" "$2/path.png"' "$G" "$T/ph.obj" "$T"
check "render --path with a malformed .obj: failure naming the line" bash -c '
printf "v 0 0 0\nl 1 7\n" > "$2/bad.obj";
"$0" render "$1" --field "$2/po.txt" --path "$2/bad.obj" --output "$2/x.png" 2>"$2/rerr"; test $? = 1 &&
grep -q "line 2" "$2/rerr"' "$G" "$T/ph.obj" "$T"

finish cli_test
