"""Content-derived mesh ids, computed exactly as the server computes them (common/mesh_id.h)."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def canonical_arrays(
    vertices: npt.ArrayLike, faces: npt.ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """The (n, 3) little-endian float64 positions and (m, 3) little-endian uint32 faces.

    Raises ValueError for arrays of the wrong shape, non-integer faces or negative or too large
    indices (whether an index names a vertex is the server's check).
    """
    positions = np.ascontiguousarray(vertices, dtype="<f8")
    if positions.ndim != 2 or positions.shape[1] != 3:
        raise ValueError(f"vertices must be an (n, 3) array, got shape {positions.shape}")
    face_array = np.asarray(faces)
    if face_array.ndim != 2 or face_array.shape[1] != 3:
        raise ValueError(f"faces must be an (m, 3) array, got shape {face_array.shape}")
    if face_array.size and not np.issubdtype(face_array.dtype, np.integer):
        raise ValueError(f"faces must hold integers, got {face_array.dtype}")
    if face_array.size and (face_array.min() < 0 or face_array.max() >= 2**32 - 1):
        raise ValueError("face indices must lie in [0, 2^32 - 1)")
    return positions, np.ascontiguousarray(face_array, dtype="<u4")


def mesh_id(vertices: npt.ArrayLike, faces: npt.ArrayLike) -> str:
    """The id the server gives this mesh: XXH3-128 of its canonical arrays, as 32 hex digits.

    The canonical form is the vertex and face counts as little-endian uint64, then the positions
    as float64 and the faces as uint32, in order. Needs the ``xxhash`` module (Debian:
    python3-xxhash).
    """
    import xxhash  # only mesh ids need it

    positions, triangles = canonical_arrays(vertices, faces)
    state = xxhash.xxh3_128()
    state.update(np.array([positions.shape[0], triangles.shape[0]], dtype="<u8").tobytes())
    state.update(memoryview(positions).cast("B"))
    state.update(memoryview(triangles).cast("B"))
    return state.hexdigest()
