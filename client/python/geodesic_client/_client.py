"""The Client class: every geodesic.v1 call, with numpy arrays in and out."""

from __future__ import annotations

import dataclasses
import os
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable, Iterator, Optional, Sequence, TypeVar, Union

import grpc
import numpy as np
import numpy.typing as npt

from geodesic_client._mesh_id import canonical_arrays, mesh_id as compute_mesh_id
from geodesic_client._proto.geodesic.v1 import geodesic_pb2 as pb
from geodesic_client._proto.geodesic.v1 import geodesic_pb2_grpc as pb_grpc

# The routing metadata every call that names a mesh carries (docs/service.md, "Several
# replicas"), as the C++ client sends it.
MESH_ID_METADATA_KEY = "x-mesh-id"
# Payload bytes per upload message, as the C++ client (well under gRPC's 4 MiB limit).
_UPLOAD_CHUNK_BYTES = 1 << 20
_MAX_RECEIVE_MESSAGE_BYTES = 64 << 20
_LIST_PAGE_SIZE = 100

# A source or target: a vertex id, or (face, (b0, b1, b2)) with barycentric coordinates.
SurfacePoint = Union[int, np.integer, tuple[int, Sequence[float]]]

_METHODS = {
    "open-boundary": pb.METHOD_OPEN_BOUNDARY,
    "fmm": pb.METHOD_FMM,
}
_ENCODINGS = {
    np.dtype(np.float64): (pb.VALUE_ENCODING_FLOAT64_LE, "<f8"),
    np.dtype(np.float32): (pb.VALUE_ENCODING_FLOAT32_LE, "<f4"),
}


_T = TypeVar("_T")


@dataclass
class RetryPolicy:
    """Opt-in: what the client does by itself when a call fails in a way another attempt can
    mend, for clients of several replicas behind a balancer (docs/service.md, "Several
    replicas"); the C++ client's RetryPolicy, field for field.

    Attributes:
        max_attempts: attempts of one call, the first included; 1 turns the policy off (4 by
            default here: passing a policy is the opt-in).
        initial_backoff, max_backoff: seconds. UNAVAILABLE (the server, or the replica behind a
            balancer, went away or is draining) and CANCELLED (this client never cancels, so it
            is a proxy resetting the stream of a replica that went away) are tried again after
            a pause that doubles from initial_backoff up to max_backoff. Each attempt has the
            client's whole timeout.
        reupload_on_not_found: NOT_FOUND for the mesh a call names: upload the mesh again and
            repeat the call. The arrays come from mesh_provider(mesh_id) when it is set and
            returns (vertices, faces), otherwise from the meshes this client uploaded under the
            policy, of which it keeps copies up to keep_uploaded_bytes (24 bytes per vertex and
            12 per face; the least recently used are dropped first; 0 keeps none). delete()
            through this client forgets its copy.
    """

    max_attempts: int = 4
    initial_backoff: float = 0.05
    max_backoff: float = 2.0
    reupload_on_not_found: bool = True
    keep_uploaded_bytes: int = 256 << 20
    mesh_provider: Optional[Callable[[str], Optional[tuple[npt.ArrayLike, npt.ArrayLike]]]] = None


@dataclass
class RetryStats:
    """What the retry policy has done so far (:attr:`Client.retry_stats`)."""

    retries: int = 0  # attempts after an UNAVAILABLE or CANCELLED
    reuploads: int = 0  # meshes uploaded again after a NOT_FOUND


class _KeptMeshes:
    """The meshes uploaded under the retry policy, for uploading again after NOT_FOUND."""

    def __init__(self, budget_bytes: int) -> None:
        self._budget = budget_bytes
        self._meshes: "OrderedDict[str, tuple[str, np.ndarray, np.ndarray]]" = OrderedDict()
        self._bytes = 0
        self._lock = threading.Lock()

    def keep(self, mesh_id: str, name: str, positions: np.ndarray, triangles: np.ndarray) -> None:
        size = positions.nbytes + triangles.nbytes
        if self._budget <= 0 or size > self._budget:
            return
        with self._lock:
            self._forget_locked(mesh_id)
            self._meshes[mesh_id] = (name, positions.copy(), triangles.copy())
            self._bytes += size
            while self._bytes > self._budget:
                self._forget_locked(next(iter(self._meshes)))

    def find(self, mesh_id: str) -> Optional[tuple[str, np.ndarray, np.ndarray]]:
        with self._lock:
            kept = self._meshes.get(mesh_id)
            if kept is not None:
                self._meshes.move_to_end(mesh_id)
            return kept

    def forget(self, mesh_id: str) -> None:
        with self._lock:
            self._forget_locked(mesh_id)

    def _forget_locked(self, mesh_id: str) -> None:
        kept = self._meshes.pop(mesh_id, None)
        if kept is not None:
            self._bytes -= kept[1].nbytes + kept[2].nbytes


class GeodesicError(Exception):
    """A failed call: the gRPC status code and the server's message, unchanged.

    Mistakes caught before anything is sent (an array of the wrong shape, an unknown method)
    carry grpc.StatusCode.INVALID_ARGUMENT, as the server would answer them.
    """

    def __init__(self, code: grpc.StatusCode, message: str) -> None:
        super().__init__(f"{code.name}: {message}")
        self.code = code
        self.message = message


@dataclass(frozen=True)
class BoundaryLoop:
    num_vertices: int
    perimeter: float


@dataclass(frozen=True)
class MeshInfo:
    """A stored mesh's summary (geodesic.v1.MeshInfo)."""

    mesh_id: str
    name: str
    num_vertices: int
    num_faces: int
    num_edges: int
    num_isolated_vertices: int
    num_components: int
    euler_characteristic: int
    genus: int
    watertight: bool
    orientable: bool
    nonorientable_genus: int
    # Every boundary loop; boundary_loops lists the 1024 longest of them.
    num_boundary_loops: int
    boundary_loops: tuple[BoundaryLoop, ...]
    bounding_box_min: tuple[float, float, float]
    bounding_box_max: tuple[float, float, float]
    mean_edge_length: float
    total_area: float
    memory_bytes: int
    # UploadMesh only: the server had the mesh already and stored nothing new.
    already_stored: bool

    @staticmethod
    def from_proto(info: pb.MeshInfo) -> "MeshInfo":
        def vec(v: pb.Vec3) -> tuple[float, float, float]:
            return (v.x, v.y, v.z)

        return MeshInfo(
            mesh_id=info.mesh_id,
            name=info.name,
            num_vertices=info.num_vertices,
            num_faces=info.num_faces,
            num_edges=info.num_edges,
            num_isolated_vertices=info.num_isolated_vertices,
            num_components=info.num_components,
            euler_characteristic=info.euler_characteristic,
            genus=info.genus,
            watertight=info.watertight,
            orientable=not info.nonorientable,
            nonorientable_genus=info.nonorientable_genus,
            # A server without the field lists every loop.
            num_boundary_loops=max(info.num_boundary_loops, len(info.boundary_loops)),
            boundary_loops=tuple(
                BoundaryLoop(loop.num_vertices, loop.perimeter) for loop in info.boundary_loops
            ),
            bounding_box_min=vec(info.bounding_box_min),
            bounding_box_max=vec(info.bounding_box_max),
            mean_edge_length=info.mean_edge_length,
            total_area=info.total_area,
            memory_bytes=info.memory_bytes,
            already_stored=info.already_stored,
        )


@dataclass
class DistanceRequest:
    """One query of :meth:`Client.batch`; the fields are :meth:`Client.distance`'s arguments."""

    mesh_id: str
    sources: Sequence[SurfacePoint]
    method: str = "open-boundary"
    lam: float = 0.5
    max_distance: Optional[float] = None
    targets: Optional[Sequence[SurfacePoint]] = None
    shadow: bool = False
    dtype: Any = field(default=np.float64)


@dataclass
class Path:
    """A geodesic path from a target back to its nearest source (:meth:`Client.path`).

    ``points`` (n, 3) float64 positions from the target to the source; ``faces`` (n,) and
    ``barycentric`` (n, 3) locate each point on a face (across a hole, a face of the hole's fill,
    numbered after the mesh's faces); ``across_hole`` (n,) bool: the segment ending at the point
    lies on a fill. ``length`` is in the field's metric (fills count with their calibration
    stretch). An unreached target has no points and ``unreached`` says why.
    """

    points: np.ndarray
    faces: np.ndarray
    barycentric: np.ndarray
    across_hole: np.ndarray
    length: float
    across_hole_length: float
    field_value: float
    source: int
    unreached: str

    @staticmethod
    def from_proto(path: pb.GeodesicPath) -> "Path":
        n = len(path.points)
        return Path(
            points=np.array(
                [(p.position.x, p.position.y, p.position.z) for p in path.points], dtype=np.float64
            ).reshape(n, 3),
            faces=np.array([p.face for p in path.points], dtype=np.uint32),
            barycentric=np.array(
                [(p.b0, p.b1, p.b2) for p in path.points], dtype=np.float64
            ).reshape(n, 3),
            across_hole=np.array([p.across_hole for p in path.points], dtype=bool),
            length=path.length,
            across_hole_length=path.across_hole_length,
            field_value=path.field_value,
            source=path.source,
            unreached=path.unreached,
        )


# A distance result: the values, or (values, shadow mask) when the shadow was asked for.
DistanceResult = Union[np.ndarray, tuple[np.ndarray, np.ndarray]]


def _invalid(message: str) -> GeodesicError:
    return GeodesicError(grpc.StatusCode.INVALID_ARGUMENT, message)


def _surface_point(point: SurfacePoint, role: str, index: int) -> pb.SurfacePoint:
    if isinstance(point, (int, np.integer)) and not isinstance(point, bool):
        if point < 0 or point >= 2**32:
            raise _invalid(f"{role} {index}: vertex {point} is out of range")
        return pb.SurfacePoint(vertex=int(point))
    try:
        face, barycentric = point  # type: ignore[misc]
        weights = [float(b) for b in barycentric]
    except (TypeError, ValueError):
        raise _invalid(
            f"{role} {index}: {point!r} is neither a vertex id nor (face, (b0, b1, b2))"
        ) from None
    if len(weights) != 3 or not isinstance(face, (int, np.integer)) or not 0 <= face < 2**32:
        raise _invalid(f"{role} {index}: {point!r} is not (face, (b0, b1, b2))")
    return pb.SurfacePoint(face_point=pb.FacePoint(face=int(face), barycentric=weights))


def _surface_points(points: Iterable[SurfacePoint], role: str) -> list[pb.SurfacePoint]:
    if isinstance(points, np.ndarray):
        points = points.tolist()
    return [_surface_point(p, role, i) for i, p in enumerate(points)]


def _distance_request(request: DistanceRequest) -> tuple[pb.DistanceRequest, str]:
    """The proto request and the numpy dtype string of its packed values."""
    if request.method not in _METHODS:
        raise _invalid(f"method must be 'open-boundary' or 'fmm', got {request.method!r}")
    dtype = np.dtype(request.dtype)
    if dtype not in _ENCODINGS:
        raise _invalid(f"dtype must be float64 or float32, got {dtype}")
    encoding, wire_dtype = _ENCODINGS[dtype]
    fields = {
        "mesh_id": request.mesh_id,
        "sources": _surface_points(request.sources, "source"),
        "method": _METHODS[request.method],
        "lambda": float(request.lam),  # a Python keyword, hence the dict
        "return_shadow": request.shadow,
        "value_encoding": encoding,
    }
    message = pb.DistanceRequest(**fields)
    if request.max_distance is not None:
        message.max_distance = float(request.max_distance)
    if request.targets is not None:
        message.targets.extend(_surface_points(request.targets, "target"))
    return message, wire_dtype


class _Result:
    """A distance result being received, chunk by chunk."""

    def __init__(self, wire_dtype: str) -> None:
        self.wire_dtype = wire_dtype
        self.packed = True
        self.values: Optional[np.ndarray] = None
        self.shadow: Optional[np.ndarray] = None
        self.received = 0

    def absorb(self, chunk: pb.DistanceChunk) -> None:
        if chunk.HasField("summary"):
            summary = chunk.summary
            n = summary.num_values or summary.num_vertices
            # A server older than packed values ignores the request's encoding and says so.
            self.packed = summary.value_encoding != pb.VALUE_ENCODING_REPEATED_DOUBLE
            if not self.packed:
                self.wire_dtype = "<f8"
            self.values = np.full(n, np.inf, dtype=self.wire_dtype)
            if summary.has_shadow:
                self.shadow = np.zeros(n, dtype=np.uint8)
        if self.values is None:
            raise GeodesicError(grpc.StatusCode.DATA_LOSS, "first result chunk has no summary")
        if self.packed:
            values = np.frombuffer(chunk.packed_values, dtype=self.wire_dtype)
        else:
            values = np.array(chunk.values, dtype=np.float64)
        end = chunk.offset + values.size
        if end > self.values.size:
            raise GeodesicError(
                grpc.StatusCode.DATA_LOSS,
                f"result chunk [{chunk.offset}, {end}) lies outside the {self.values.size} values",
            )
        self.values[chunk.offset : end] = values
        if self.shadow is not None:
            self.shadow[chunk.offset : end] = np.frombuffer(chunk.shadow, dtype=np.uint8)
        self.received += values.size

    def finish(self, dtype: np.dtype) -> DistanceResult:
        if self.values is None or self.received != self.values.size:
            raise GeodesicError(grpc.StatusCode.DATA_LOSS, "the result stream ended early")
        values = self.values.astype(dtype, copy=False)
        return (values, self.shadow) if self.shadow is not None else values


class Client:
    """A connection to a geodesic server; use it as a context manager (or call close()).

    Args:
        address: "host:port" of the server.
        token: bearer token, for servers started with --auth-token-file.
        tls_ca: a PEM file (path) or PEM bytes of the CA that signed the server's certificate;
            the channel is TLS when given, plaintext otherwise.
        timeout: deadline of every call in seconds; None for none.
        retry: a :class:`RetryPolicy` (None, the default: every failure is raised as it came).
            Under it, uploads, info, list and the distance calls are tried again after
            UNAVAILABLE, and the calls that name a mesh upload it again after NOT_FOUND; delete
            and health are never retried.

    A client may be shared by threads: every call is independent.
    """

    def __init__(
        self,
        address: str,
        token: Optional[str] = None,
        tls_ca: Union[str, bytes, os.PathLike, None] = None,
        timeout: Optional[float] = None,
        retry: Optional[RetryPolicy] = None,
    ) -> None:
        options = [("grpc.max_receive_message_length", _MAX_RECEIVE_MESSAGE_BYTES)]
        if tls_ca is None:
            self._channel = grpc.insecure_channel(address, options=options)
        else:
            pem = tls_ca if isinstance(tls_ca, bytes) else open(tls_ca, "rb").read()
            credentials = grpc.ssl_channel_credentials(root_certificates=pem)
            self._channel = grpc.secure_channel(address, credentials, options=options)
        self._stub = pb_grpc.GeodesicServiceStub(self._channel)
        # grpc.health.v1.Health/Check by hand: an empty HealthCheckRequest (the server as a
        # whole) and the response's one enum field, so that the package registers no
        # grpc.health.v1 types that could clash with grpcio-health-checking's.
        self._health_check = self._channel.unary_unary(
            "/grpc.health.v1.Health/Check",
            request_serializer=lambda _: b"",
            response_deserializer=_serving_status,
        )
        self._token = token
        self._timeout = timeout
        self._retry = retry or RetryPolicy(max_attempts=1)
        self._kept = _KeptMeshes(
            self._retry.keep_uploaded_bytes
            if self._retry.max_attempts > 1 and self._retry.reupload_on_not_found
            else 0
        )
        self._stats = RetryStats()
        self._stats_lock = threading.Lock()

    @property
    def retry_stats(self) -> RetryStats:
        """A copy of the retry policy's counts so far."""
        with self._stats_lock:
            return dataclasses.replace(self._stats)

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Closes the channel; calls in flight are cancelled."""
        self._channel.close()

    # -- meshes -------------------------------------------------------------------------------

    def upload(
        self, vertices: npt.ArrayLike, faces: npt.ArrayLike, name: Optional[str] = None
    ) -> MeshInfo:
        """Uploads an (n, 3) float vertex array and an (m, 3) int face array.

        Returns the stored mesh's info; its mesh_id is content-derived (equal to
        :meth:`mesh_id`), and already_stored tells whether the server had the mesh.
        """
        try:
            positions, triangles = canonical_arrays(vertices, faces)
        except ValueError as e:
            raise _invalid(str(e)) from None
        info = self._upload_arrays(positions, triangles, name or "")
        self._kept.keep(info.mesh_id, name or "", positions, triangles)
        return info

    def _upload_arrays(self, positions: np.ndarray, triangles: np.ndarray, name: str) -> MeshInfo:
        header = pb.MeshUploadHeader(
            name=name,
            raw=pb.RawMeshLayout(
                num_vertices=positions.shape[0], num_faces=triangles.shape[0]
            ),
        )
        try:
            routing = compute_mesh_id(positions, triangles)
        except ImportError:
            routing = ""  # no xxhash module: the upload still works, without routing metadata

        def chunks() -> Iterator[pb.MeshChunk]:
            yield pb.MeshChunk(header=header)
            flat_positions = positions.reshape(-1)
            per_message = _UPLOAD_CHUNK_BYTES // 8
            for start in range(0, flat_positions.size, per_message):
                yield pb.MeshChunk(positions=flat_positions[start : start + per_message].tolist())
            flat_triangles = triangles.reshape(-1)
            per_message = _UPLOAD_CHUNK_BYTES // 4
            for start in range(0, flat_triangles.size, per_message):
                yield pb.MeshChunk(triangles=flat_triangles[start : start + per_message].tolist())

        # Uploads are idempotent (the id is the content's), so an UNAVAILABLE one is sent again.
        return self._with_retry(
            "", lambda: MeshInfo.from_proto(self._call(self._stub.UploadMesh, chunks(), routing))
        )

    def upload_file(self, path: Union[str, os.PathLike], name: Optional[str] = None) -> MeshInfo:
        """Uploads a mesh file (.obj, .off, .ply or .stl) for the server to parse.

        The id is not known before the server parses the file, so this call carries no routing
        metadata (behind a hashing load balancer, load the file and use :meth:`upload`).
        """
        extension = os.path.splitext(os.fspath(path))[1].lower().lstrip(".")
        if extension not in ("obj", "off", "ply", "stl"):
            raise _invalid(f"{os.fspath(path)!r}: the extension must be .obj, .off, .ply or .stl")
        try:
            data = open(path, "rb").read()
        except OSError as e:
            raise GeodesicError(grpc.StatusCode.NOT_FOUND, f"{os.fspath(path)}: {e.strerror}")
        header = pb.MeshUploadHeader(
            name=name if name is not None else os.path.basename(os.fspath(path)),
            file=pb.MeshFileLayout(format=extension, size_bytes=len(data)),
        )

        def chunks() -> Iterator[pb.MeshChunk]:
            yield pb.MeshChunk(header=header)
            for start in range(0, len(data), _UPLOAD_CHUNK_BYTES):
                yield pb.MeshChunk(file_bytes=data[start : start + _UPLOAD_CHUNK_BYTES])

        return self._with_retry(
            "", lambda: MeshInfo.from_proto(self._call(self._stub.UploadMesh, chunks()))
        )

    @staticmethod
    def mesh_id(vertices: npt.ArrayLike, faces: npt.ArrayLike) -> str:
        """The id the server gives these arrays (no call is made)."""
        try:
            return compute_mesh_id(vertices, faces)
        except ValueError as e:
            raise _invalid(str(e)) from None

    def ensure(
        self, vertices: npt.ArrayLike, faces: npt.ArrayLike, name: Optional[str] = None
    ) -> MeshInfo:
        """The mesh's info, uploading the arrays only when the server does not hold them."""
        try:
            return self.info(self.mesh_id(vertices, faces))
        except GeodesicError as e:
            if e.code != grpc.StatusCode.NOT_FOUND:
                raise
        return self.upload(vertices, faces, name)

    def info(self, mesh_id: str) -> MeshInfo:
        """The stored mesh's info; NOT_FOUND for an unknown id."""
        request = pb.GetMeshInfoRequest(mesh_id=mesh_id)
        return self._with_retry(
            mesh_id,
            lambda: MeshInfo.from_proto(self._call(self._stub.GetMeshInfo, request, mesh_id)),
        )

    def list(self) -> list[MeshInfo]:
        """Every stored mesh, in id order (fetched in pages)."""
        meshes: list[MeshInfo] = []
        token = ""
        while True:
            request = pb.ListMeshesRequest(page_size=_LIST_PAGE_SIZE, page_token=token)
            response = self._with_retry("", lambda: self._call(self._stub.ListMeshes, request))
            meshes.extend(MeshInfo.from_proto(info) for info in response.meshes)
            token = response.next_page_token
            if not token:
                return meshes

    def delete(self, mesh_id: str) -> int:
        """Removes the mesh; returns the bytes the server freed. NOT_FOUND for an unknown id."""
        request = pb.DeleteMeshRequest(mesh_id=mesh_id)
        # Never retried: a second attempt after a delete that did happen would be NOT_FOUND.
        self._kept.forget(mesh_id)
        return self._call(self._stub.DeleteMesh, request, mesh_id).freed_bytes

    def health(self) -> str:
        """The server's grpc.health.v1 status: "SERVING", "NOT_SERVING", ..."""
        return self._call(self._health_check, None)

    # -- distances ----------------------------------------------------------------------------

    def distance(
        self,
        mesh_id: str,
        sources: Sequence[SurfacePoint],
        method: str = "open-boundary",
        lam: float = 0.5,
        max_distance: Optional[float] = None,
        targets: Optional[Sequence[SurfacePoint]] = None,
        shadow: bool = False,
        dtype: Any = np.float64,
    ) -> DistanceResult:
        """Geodesic distance from the sources to every vertex, or to the targets only.

        Args:
            mesh_id: a stored mesh.
            sources: vertex ids, or (face, (b0, b1, b2)) points inside faces.
            method: "open-boundary" (distance propagates across holes) or "fmm".
            lam: open-boundary's weight of the reference field, in [0, 1].
            max_distance: farther points are +inf; None for no limit.
            targets: when given, the values at these points only, in order (the march stops
                once they are final, so near targets are cheap).
            shadow: also return the shadow mask (uint8, one per value).
            dtype: np.float64 (the exact values) or np.float32 (half the bytes on the wire).

        Returns:
            The values as a numpy array (+inf where unreached), or (values, shadow).
        """
        request = DistanceRequest(
            mesh_id, sources, method, lam, max_distance, targets, shadow, dtype
        )
        message, wire_dtype = _distance_request(request)

        def attempt() -> DistanceResult:
            result = _Result(wire_dtype)
            for chunk in self._stream(self._stub.ComputeDistance, message, mesh_id):
                result.absorb(chunk)
            return result.finish(np.dtype(dtype))

        return self._with_retry(mesh_id, attempt)

    def distance_matrix(
        self,
        mesh_id: str,
        sources: Sequence[SurfacePoint],
        targets: Sequence[SurfacePoint],
        method: str = "open-boundary",
        lam: float = 0.5,
        max_distance: Optional[float] = None,
        dtype: Any = np.float64,
    ) -> np.ndarray:
        """A (len(sources), len(targets)) array: row i is :meth:`distance` from source i alone
        at the targets. The rows are marched in parallel on the server's workers."""
        request = DistanceRequest(mesh_id, sources, method, lam, max_distance, targets, False, dtype)
        message, wire_dtype = _distance_request(request)
        return self._with_retry(
            mesh_id, lambda: self._distance_matrix_once(mesh_id, message, wire_dtype, dtype)
        )

    def _distance_matrix_once(
        self, mesh_id: str, message: pb.DistanceRequest, wire_dtype: str, dtype: Any
    ) -> np.ndarray:
        rows = [_Result(wire_dtype) for _ in range(len(message.sources))]
        done = [False] * len(rows)
        for chunk in self._stream(
            self._stub.ComputeDistanceMatrix, pb.DistanceMatrixRequest(request=message), mesh_id
        ):
            if chunk.row >= len(rows) or done[chunk.row]:
                raise GeodesicError(
                    grpc.StatusCode.DATA_LOSS, f"unexpected matrix chunk for row {chunk.row}"
                )
            rows[chunk.row].absorb(chunk.chunk)
            done[chunk.row] = chunk.done
        matrix = np.empty((len(rows), len(message.targets)), dtype=np.dtype(dtype))
        for i, row in enumerate(rows):
            values = row.finish(np.dtype(dtype))
            if not done[i] or values.size != matrix.shape[1]:
                raise GeodesicError(grpc.StatusCode.DATA_LOSS, f"matrix row {i} is incomplete")
            matrix[i] = values
        return matrix

    def path(
        self,
        mesh_id: str,
        sources: Sequence[SurfacePoint],
        targets: Sequence[SurfacePoint],
        method: str = "open-boundary",
        lam: float = 0.5,
        max_distance: Optional[float] = None,
    ) -> list[Path]:
        """The geodesic path from each target back to its nearest source, in target order,
        along the method's field and straightened (with "open-boundary" on a mesh with holes, a
        path may cross a hole on its fill). The arguments are :meth:`distance`'s; targets are
        required."""
        request = DistanceRequest(mesh_id, sources, method, lam, max_distance, targets)
        message, _ = _distance_request(request)
        return self._with_retry(mesh_id, lambda: self._path_once(mesh_id, message))

    def _path_once(self, mesh_id: str, message: pb.DistanceRequest) -> list[Path]:
        paths: list[Path] = []
        for chunk in self._stream(self._stub.ComputePath, pb.PathRequest(request=message), mesh_id):
            if chunk.target != len(paths):
                raise GeodesicError(
                    grpc.StatusCode.DATA_LOSS, f"unexpected path for target {chunk.target}"
                )
            paths.append(Path.from_proto(chunk.path))
        if len(paths) != len(message.targets):
            raise GeodesicError(
                grpc.StatusCode.DATA_LOSS,
                f"received {len(paths)} paths for {len(message.targets)} targets",
            )
        return paths

    def batch(
        self, requests: Sequence[Union[DistanceRequest, dict]]
    ) -> list[Union[DistanceResult, GeodesicError]]:
        """Many distance queries in one call, computed in parallel on the server.

        Each request is a DistanceRequest (or a dict of its fields). Returns, in request order,
        each result as :meth:`distance` returns it, or the GeodesicError of that request (not
        raised: the others still count). The call itself raises only for its own failure
        (empty or oversized batch, deadline, transport).
        """
        parsed = [r if isinstance(r, DistanceRequest) else DistanceRequest(**r) for r in requests]
        messages = [_distance_request(r) for r in parsed]
        mesh_ids = {r.mesh_id for r in parsed}
        routing = next(iter(mesh_ids)) if len(mesh_ids) == 1 else ""
        for attempt in range(1, max(1, self._retry.max_attempts) + 1):
            outcomes = self._with_retry(routing, lambda: self._batch_once(parsed, messages, routing))
            if attempt >= self._retry.max_attempts or not self._retry.reupload_on_not_found:
                return outcomes
            # A missing mesh fails its requests, not the call: upload those again and repeat.
            missing = {
                parsed[i].mesh_id
                for i, outcome in enumerate(outcomes)
                if isinstance(outcome, GeodesicError) and outcome.code == grpc.StatusCode.NOT_FOUND
            }
            if not any([self._reupload(mesh_id) for mesh_id in sorted(missing)]):
                return outcomes
        return outcomes

    def _batch_once(
        self, parsed: list[DistanceRequest], messages: list, routing: str
    ) -> list[Union[DistanceResult, GeodesicError]]:
        results = [_Result(wire_dtype) for _, wire_dtype in messages]
        outcomes: list[Optional[Union[DistanceResult, GeodesicError]]] = [None] * len(parsed)
        batch = pb.BatchComputeRequest(requests=[m for m, _ in messages])
        for chunk in self._stream(self._stub.BatchCompute, batch, routing):
            i = chunk.request_index
            if i >= len(results) or outcomes[i] is not None:
                raise GeodesicError(
                    grpc.StatusCode.DATA_LOSS, f"unexpected batch chunk for request {i}"
                )
            if chunk.HasField("chunk"):
                results[i].absorb(chunk.chunk)
            if chunk.done:
                code = _STATUS_CODES.get(chunk.status_code, grpc.StatusCode.UNKNOWN)
                if code == grpc.StatusCode.OK:
                    outcomes[i] = results[i].finish(np.dtype(parsed[i].dtype))
                else:
                    outcomes[i] = GeodesicError(code, chunk.status_message)
        for i, outcome in enumerate(outcomes):
            if outcome is None:
                raise GeodesicError(grpc.StatusCode.DATA_LOSS, f"no result for request {i}")
        return outcomes  # type: ignore[return-value]

    # -- plumbing -----------------------------------------------------------------------------

    def _with_retry(self, mesh_id: str, attempt: Callable[[], _T]) -> _T:
        """Runs attempt() under the retry policy (see RetryPolicy)."""
        backoff = self._retry.initial_backoff
        number = 1
        while True:
            try:
                return attempt()
            except GeodesicError as e:
                if number >= self._retry.max_attempts:
                    raise
                if e.code in (grpc.StatusCode.UNAVAILABLE, grpc.StatusCode.CANCELLED):
                    time.sleep(backoff)
                    backoff = min(2 * backoff, self._retry.max_backoff)
                    with self._stats_lock:
                        self._stats.retries += 1
                elif not (
                    e.code == grpc.StatusCode.NOT_FOUND
                    and mesh_id
                    and self._retry.reupload_on_not_found
                    and self._reupload(mesh_id)
                ):
                    raise
            number += 1

    def _reupload(self, mesh_id: str) -> bool:
        """Uploads the mesh again from the provider or the kept copy; False when neither has it
        (or the provider's arrays are another mesh)."""
        provided = self._retry.mesh_provider(mesh_id) if self._retry.mesh_provider else None
        if provided is not None:
            try:
                positions, triangles = canonical_arrays(*provided)
            except ValueError:
                return False
            name = ""
        else:
            kept = self._kept.find(mesh_id)
            if kept is None:
                return False
            name, positions, triangles = kept
        if compute_mesh_id(positions, triangles) != mesh_id:
            return False
        try:
            self._upload_arrays(positions, triangles, name)
        except GeodesicError:
            return False
        with self._stats_lock:
            self._stats.reuploads += 1
        return True

    def _metadata(self, mesh_id: str) -> list[tuple[str, str]]:
        metadata = []
        if self._token:
            metadata.append(("authorization", f"Bearer {self._token}"))
        if mesh_id:
            metadata.append((MESH_ID_METADATA_KEY, mesh_id))
        return metadata

    def _call(self, method: Any, request: Any, mesh_id: str = "") -> Any:
        try:
            return method(request, timeout=self._timeout, metadata=self._metadata(mesh_id))
        except grpc.RpcError as e:
            raise GeodesicError(e.code(), e.details() or "") from None

    def _stream(self, method: Any, request: Any, mesh_id: str) -> Iterator[Any]:
        try:
            yield from method(request, timeout=self._timeout, metadata=self._metadata(mesh_id))
        except grpc.RpcError as e:
            raise GeodesicError(e.code(), e.details() or "") from None


_SERVING_STATUS_NAMES = {0: "UNKNOWN", 1: "SERVING", 2: "NOT_SERVING", 3: "SERVICE_UNKNOWN"}


def _serving_status(data: bytes) -> str:
    """The status name in a serialized grpc.health.v1.HealthCheckResponse (field 1, an enum)."""
    value = 0  # absent: the enum's default, UNKNOWN
    if len(data) >= 2 and data[0] == 0x08:  # field 1, varint; every status fits in one byte
        value = data[1]
    return _SERVING_STATUS_NAMES.get(value, "UNKNOWN")


# grpc.StatusCode by number (the batch reports each request's status as an int).
_STATUS_CODES = {code.value[0]: code for code in grpc.StatusCode}
