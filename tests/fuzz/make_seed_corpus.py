#!/usr/bin/env python3
"""Writes the hand-written seeds of the fuzz corpus (tests/fuzz/corpus/<target>/seed_*).

Valid meshes and edge cases in each format, raw arrays for validation, and upload streams
(length-prefixed serialized geodesic.v1.MeshChunk messages, encoded here by hand so no
protobuf module is needed). Inputs found by fuzzing sit beside them under other names.

    tests/fuzz/make_seed_corpus.py
"""
import os
import struct

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "corpus")

# A tetrahedron (closed), a square of two triangles (open), and a cube of quads.
TETRA_V = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
TETRA_F = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
SQUARE_V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
SQUARE_F = [(0, 1, 2), (0, 2, 3)]


def write(target, name, data):
    os.makedirs(os.path.join(ROOT, target), exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(ROOT, target, "seed_" + name), "wb") as f:
        f.write(data)


def obj(vs, fs, base=1):
    return "".join(f"v {x} {y} {z}\n" for x, y, z in vs) + "".join(
        "f " + " ".join(str(i + base) for i in f) + "\n" for f in fs)


def off(vs, fs):
    return f"OFF\n{len(vs)} {len(fs)} 0\n" + "".join(f"{x} {y} {z}\n" for x, y, z in vs) + "".join(
        f"{len(f)} " + " ".join(map(str, f)) + "\n" for f in fs)


def ply_header(fmt, nv, nf, vtype="float", itype="int", extra=""):
    return (f"ply\nformat {fmt} 1.0\ncomment seed\nelement vertex {nv}\n"
            f"property {vtype} x\nproperty {vtype} y\nproperty {vtype} z\n{extra}"
            f"element face {nf}\nproperty list uchar {itype} vertex_indices\nend_header\n")


def ply_binary(vs, fs, endian, vtype="d", itype="I"):
    names = {"d": "double", "f": "float"}
    inames = {"I": "uint", "i": "int", "H": "ushort"}
    fmt = "binary_little_endian" if endian == "<" else "binary_big_endian"
    out = ply_header(fmt, len(vs), len(fs), names[vtype], inames[itype]).encode()
    for v in vs:
        out += struct.pack(endian + 3 * vtype, *v)
    for f in fs:
        out += struct.pack(endian + "B" + len(f) * itype, len(f), *f)
    return out


def stl_binary(vs, fs, header=b"binary"):
    out = header.ljust(80, b" ")[:80] + struct.pack("<I", len(fs))
    for f in fs:
        out += struct.pack("<3f", 0, 0, 0)
        for i in f:
            out += struct.pack("<3f", *vs[i])
        out += b"\0\0"
    return out


def stl_ascii(vs, fs):
    out = "solid seed\n"
    for f in fs:
        out += " facet normal 0 0 0\n  outer loop\n"
        out += "".join(f"   vertex {vs[i][0]} {vs[i][1]} {vs[i][2]}\n" for i in f)
        out += "  endloop\n endfacet\n"
    return out + "endsolid seed\n"


# --- OBJ ---
write("mesh_obj", "tetra.obj", obj(TETRA_V, TETRA_F))
write("mesh_obj", "quad_slashes.obj",
      "# a quad with texture and normal indices\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
      "vt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3//1 4/1\n")
write("mesh_obj", "negative_indices.obj",
      "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf -3 -2 -1\r\nv 0 0 1\r\nf -4 -3 -1\r\n")
write("mesh_obj", "extras.obj",
      "mtllib a.mtl\no square\ng g1\nv 0 0 0 1\nv 1 0 0 1 0 0\nv 1 1 0\nv 0 1 0\n"
      "usemtl m\ns off\nf 1 2 3\nf 1 3 4\nl 1 2\n")
write("mesh_obj", "bad_index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")
write("mesh_obj", "nonmanifold.obj",
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 2 5\n")
write("mesh_obj", "exponents.obj", "v 1e-3 -0 +2.5E+2\nv 1e300 0 0\nv 0 1e-300 0\nf 1 2 3\n")

# --- OFF ---
write("mesh_off", "tetra.off", off(TETRA_V, TETRA_F))
write("mesh_off", "quad_comments.off",
      "# comment\nOFF\n# counts\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3 255 0 0\n")
write("mesh_off", "counts_on_keyword_line.off", "COFF 3 1 0\n0 0 0 1 1 1 1\n1 0 0 1 1 1 1\n"
      "0 1 0 1 1 1 1\n3 0 1 2\n")
write("mesh_off", "no_keyword.off", "3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
write("mesh_off", "truncated.off", "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n")
write("mesh_off", "huge_counts.off", "OFF\n4000000000 4000000000 0\n0 0 0\n")

# --- PLY ---
write("mesh_ply", "tetra_ascii.ply",
      ply_header("ascii", 4, 4) + "".join(f"{x} {y} {z}\n" for x, y, z in TETRA_V) +
      "".join("3 " + " ".join(map(str, f)) + "\n" for f in TETRA_F))
write("mesh_ply", "tetra_le_double.ply", ply_binary(TETRA_V, TETRA_F, "<"))
write("mesh_ply", "square_be_float.ply", ply_binary(SQUARE_V, SQUARE_F, ">", "f", "i"))
write("mesh_ply", "square_le_ushort.ply", ply_binary(SQUARE_V, SQUARE_F, "<", "f", "H"))
write("mesh_ply", "extra_elements.ply",
      "ply\nformat ascii 1.0\nobj_info x\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nproperty uchar red\nelement face 1\nproperty list uchar int vertex_index\n"
      "property float quality\nelement edge 1\nproperty int vertex1\nproperty int vertex2\n"
      "end_header\n0 0 0 1\n1 0 0 2\n1 1 0 3\n0 1 0 4\n4 0 1 2 3 0.5\n0 1\n")
write("mesh_ply", "truncated_binary.ply", ply_binary(TETRA_V, TETRA_F, "<")[:-7])
write("mesh_ply", "lying_counts.ply", ply_header("binary_little_endian", 2**31, 2**31))

# --- STL ---
write("mesh_stl", "tetra_binary.stl", stl_binary(TETRA_V, TETRA_F))
write("mesh_stl", "tetra_binary_solid_header.stl", stl_binary(TETRA_V, TETRA_F, b"solid binary"))
write("mesh_stl", "square_ascii.stl", stl_ascii(SQUARE_V, SQUARE_F))
write("mesh_stl", "tetra_ascii_crlf.stl", stl_ascii(TETRA_V, TETRA_F).replace("\n", "\r\n"))
write("mesh_stl", "short.stl", b"\0" * 40)
write("mesh_stl", "wrong_count.stl", stl_binary(TETRA_V, TETRA_F)[:84] + b"\0" * 10)


# --- raw arrays (see mesh_validation_fuzzer.cpp for the layout) ---
def validation_bytes(vs, fs, raw_doubles=False, raw_indices=False):
    out = bytes([int(raw_doubles) | int(raw_indices) << 1, len(vs)])
    for v in vs:
        out += struct.pack("<3d", *v) if raw_doubles else struct.pack("<3b", *v)
    for f in fs:
        out += struct.pack("<3I", *f) if raw_indices else bytes(f)
    return out


write("mesh_validation", "tetra", validation_bytes(TETRA_V, TETRA_F))
write("mesh_validation", "square_doubles", validation_bytes(SQUARE_V, SQUARE_F, True, True))
write("mesh_validation", "nan", validation_bytes([(0, 0, 0), (1, 0, 0), (float("nan"), 1, 0)],
                                                 [(0, 1, 2)], True))
write("mesh_validation", "out_of_range", validation_bytes(SQUARE_V, [(0, 1, 7)], False, True))
write("mesh_validation", "duplicate_face", validation_bytes(SQUARE_V, [(0, 1, 2), (1, 2, 0)]))
write("mesh_validation", "bowtie",  # two fans at vertex 0: a non-manifold vertex
      validation_bytes([(0, 0, 0), (1, 0, 0), (1, 1, 0), (-1, 0, 0), (-1, -1, 0)],
                       [(0, 1, 2), (0, 3, 4)]))


# --- upload streams: protobuf wire format of geodesic.v1.MeshChunk ---
def varint(n):
    out = b""
    while True:
        b = n & 0x7F
        n >>= 7
        if n:
            out += bytes([b | 0x80])
        else:
            return out + bytes([b])


def field(number, payload):  # length-delimited field
    return varint(number << 3 | 2) + varint(len(payload)) + payload


def header(name="", raw=None, file=None):
    out = field(1, name.encode()) if name else b""
    if raw is not None:
        nv, nf = raw
        out += field(2, varint(1 << 3) + varint(nv) + varint(2 << 3) + varint(nf))
    if file is not None:
        fmt, size = file
        out += field(3, field(1, fmt.encode()) + (varint(2 << 3) + varint(size) if size else b""))
    return field(1, out)


def positions(coords):
    return field(2, struct.pack(f"<{len(coords)}d", *coords))


def triangles(indices):
    return field(3, b"".join(varint(i) for i in indices))


def file_bytes(data):
    return field(4, data)


def stream(*chunks):
    return b"".join(struct.pack("<H", len(c)) + c for c in chunks)


flat_v = [c for v in TETRA_V for c in v]
flat_f = [i for f in TETRA_F for i in f]
tetra_obj = obj(TETRA_V, TETRA_F).encode()
write("mesh_upload", "raw_one_chunk",
      stream(header("tetra", raw=(4, 4)) + positions(flat_v) + triangles(flat_f)))
write("mesh_upload", "raw_split",
      stream(header(raw=(4, 4)), positions(flat_v[:5]), positions(flat_v[5:]) + triangles(flat_f[:4]),
             triangles(flat_f[4:])))
write("mesh_upload", "raw_short", stream(header(raw=(4, 4)), positions(flat_v)))
write("mesh_upload", "raw_huge_declared", stream(header(raw=(100_000_000, 200_000_000))))
write("mesh_upload", "file_obj_sized",
      stream(header(file=("obj", len(tetra_obj))), file_bytes(tetra_obj[:20]),
             file_bytes(tetra_obj[20:])))
write("mesh_upload", "file_ply_unsized",
      stream(header("p", file=("ply", 0)) + file_bytes(ply_binary(TETRA_V, TETRA_F, "<"))))
write("mesh_upload", "file_stl", stream(header(file=("STL", 0)), file_bytes(stl_binary(TETRA_V, TETRA_F))))
write("mesh_upload", "file_off", stream(header(file=("off", 0)), file_bytes(off(SQUARE_V, SQUARE_F).encode())))
write("mesh_upload", "file_huge_declared", stream(header(file=("obj", 4 << 30))))
write("mesh_upload", "no_header", stream(positions(flat_v)))
write("mesh_upload", "mixed", stream(header(raw=(4, 4)), file_bytes(tetra_obj)))
