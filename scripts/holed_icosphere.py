#!/usr/bin/env python3
"""Unit icospheres with holes at fixed places, for the resolution study (Fig. 12).

    holed_icosphere.py SUBDIVISIONS OUT_PREFIX

writes OUT_PREFIX_closed.obj (the icosahedron split into four SUBDIVISIONS times, vertices on
the unit sphere), OUT_PREFIX_holed.obj (the same without the faces that touch one of three
spherical caps) and OUT_PREFIX_holed.map (per holed vertex, its index in the closed mesh).

Vertex numbering is nested: the vertices of level k keep their indices at level k + 1 (new
midpoint vertices are appended), so one source index and one set of caps mean the same
configuration at every resolution, and fields can be compared vertex by vertex on the vertices
all levels share. The caps are defined by direction and angle, not by mesh elements, so the holes
sit at the same place at every resolution (their rims are as jagged as the mesh is coarse).
"""
import math
import sys

# Hole caps: (direction, angular radius in radians). They lie between the source (vertex 0,
# direction (-1, phi, 0)) and its antipode, so the paths of a large region pass them.
CAPS = [
    ((0.35, 0.55, 0.75), 0.30),
    ((0.80, 0.20, 0.45), 0.24),
    ((-0.15, -0.05, 1.00), 0.26),
]


def normalize(v):
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return (v[0] / n, v[1] / n, v[2] / n)


def icosphere(subdivisions):
    phi = (1 + math.sqrt(5)) / 2
    vertices = [normalize(v) for v in [
        (-1, phi, 0), (1, phi, 0), (-1, -phi, 0), (1, -phi, 0),
        (0, -1, phi), (0, 1, phi), (0, -1, -phi), (0, 1, -phi),
        (phi, 0, -1), (phi, 0, 1), (-phi, 0, -1), (-phi, 0, 1)]]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11),
             (1, 5, 9), (5, 11, 4), (11, 10, 2), (10, 7, 6), (7, 1, 8),
             (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9),
             (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(subdivisions):
        midpoint = {}

        def middle(a, b):
            key = (min(a, b), max(a, b))
            if key not in midpoint:
                pa, pb = vertices[a], vertices[b]
                vertices.append(normalize(((pa[0] + pb[0]) / 2, (pa[1] + pb[1]) / 2,
                                           (pa[2] + pb[2]) / 2)))
                midpoint[key] = len(vertices) - 1
            return midpoint[key]

        split = []
        for a, b, c in faces:
            ab, bc, ca = middle(a, b), middle(b, c), middle(c, a)
            split += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = split
    return vertices, faces


def in_a_cap(p):
    for direction, radius in CAPS:
        d = normalize(direction)
        if p[0] * d[0] + p[1] * d[1] + p[2] * d[2] > math.cos(radius):
            return True
    return False


def write_obj(path, vertices, faces):
    with open(path, "w") as out:
        out.write("".join(f"v {x:.17g} {y:.17g} {z:.17g}\n" for x, y, z in vertices))
        out.write("".join(f"f {a + 1} {b + 1} {c + 1}\n" for a, b, c in faces))


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: holed_icosphere.py SUBDIVISIONS OUT_PREFIX")
    subdivisions, prefix = int(sys.argv[1]), sys.argv[2]
    vertices, faces = icosphere(subdivisions)
    write_obj(f"{prefix}_closed.obj", vertices, faces)

    inside = [in_a_cap(p) for p in vertices]
    kept = [f for f in faces if not any(inside[v] for v in f)]
    used = sorted({v for f in kept for v in f})
    new_index = {v: i for i, v in enumerate(used)}
    write_obj(f"{prefix}_holed.obj", [vertices[v] for v in used],
              [tuple(new_index[v] for v in f) for f in kept])
    with open(f"{prefix}_holed.map", "w") as out:
        out.write("".join(f"{v}\n" for v in used))
    print(f"level {subdivisions}: {len(vertices)} vertices, {len(faces)} faces; "
          f"holed: {len(used)} vertices, {len(kept)} faces")


if __name__ == "__main__":
    main()
