"""geodesic_client against a real server: every call, bit-identical to the CLI (whose remote
commands are the C++ client), the server's mesh ids, error mapping, a 1M-vertex upload, targets
and matrices against full fields."""

from __future__ import annotations

import dataclasses
import subprocess
from concurrent import futures
from pathlib import Path

import grpc
import numpy as np
import pytest

import geodesic_client
from geodesic_client import Client, DistanceRequest, GeodesicError
from conftest import RunningServer, holed_grid


def run_cli(cli: str, *args: str) -> str:
    done = subprocess.run([cli, *args], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.ascontiguousarray(a, dtype="<f8"), np.ascontiguousarray(b, dtype="<f8")
    return a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.fixture()
def stored(client: Client, holed_mesh) -> str:
    vertices, faces = holed_mesh
    return client.ensure(vertices, faces, name="holed grid").mesh_id


def test_health(client: Client) -> None:
    assert client.health() == "SERVING"


def test_upload_gives_the_server_id_and_the_analysis(client: Client, holed_mesh) -> None:
    vertices, faces = holed_mesh
    info = client.upload(vertices, faces, name="holed grid")
    assert info.mesh_id == geodesic_client.mesh_id(vertices, faces) == Client.mesh_id(vertices, faces)
    assert info.num_vertices == len(vertices) and info.num_faces == len(faces)
    assert len(info.boundary_loops) == 2 and not info.watertight and info.orientable
    assert info.num_boundary_loops == 2
    again = client.upload(vertices, faces)
    assert again.already_stored and again.mesh_id == info.mesh_id
    assert client.info(info.mesh_id) == dataclasses.replace(info, already_stored=False)


def test_mesh_id_follows_the_content(holed_mesh) -> None:
    vertices, faces = holed_mesh
    moved = vertices.copy()
    moved[0, 2] = 1e-12
    assert geodesic_client.mesh_id(moved, faces) != geodesic_client.mesh_id(vertices, faces)
    # dtype and layout do not matter, the values do.
    assert geodesic_client.mesh_id(vertices.tolist(), faces.astype(np.uint32)) == \
        geodesic_client.mesh_id(np.asfortranarray(vertices), faces)


def test_upload_file_equals_the_cli_upload(client: Client, server: RunningServer, cli: str,
                                           data_dir: Path) -> None:
    path = data_dir / "bunny.obj"
    info = client.upload_file(path)
    cli_id = run_cli(cli, "--server", server.address, "upload", str(path)).strip().splitlines()[-1]
    assert info.mesh_id == cli_id
    assert info.name == "bunny.obj"


def test_ensure_uploads_only_once(client: Client) -> None:
    vertices, faces = holed_grid(12)
    first = client.ensure(vertices, faces)
    assert not first.already_stored
    count = len(client.list())
    second = client.ensure(vertices, faces)
    assert second.mesh_id == first.mesh_id and len(client.list()) == count


def test_list_and_delete(client: Client) -> None:
    vertices, faces = holed_grid(9)
    info = client.upload(vertices, faces)
    listed = [m.mesh_id for m in client.list()]
    assert info.mesh_id in listed and listed == sorted(listed)
    assert client.delete(info.mesh_id) > 0
    assert info.mesh_id not in [m.mesh_id for m in client.list()]
    with pytest.raises(GeodesicError) as e:
        client.info(info.mesh_id)
    assert e.value.code == grpc.StatusCode.NOT_FOUND and info.mesh_id in e.value.message


@pytest.mark.parametrize("method", ["fmm", "open-boundary"])
def test_distance_is_bit_identical_to_the_cli(client: Client, server: RunningServer, cli: str,
                                              stored: str, tmp_path: Path, method: str) -> None:
    values, shadow = client.distance(stored, [0, (5, (0.2, 0.3, 0.5))], method=method, lam=0.3,
                                     shadow=True)
    run_cli(cli, "--server", server.address, "compute", "--mesh-id", stored, "--source", "0",
            "--source-point", "5:0.2,0.3,0.5", "--method", method, "--lambda", "0.3",
            "--output", str(tmp_path / "d.npy"), "--shadow-output", str(tmp_path / "s.txt"))
    assert values.dtype == np.float64
    assert same_bits(values, np.load(tmp_path / "d.npy"))
    assert shadow.tolist() == [int(x) for x in (tmp_path / "s.txt").read_text().split()]
    assert shadow.any()  # the hole casts a shadow


def test_targets_equal_the_full_field(client: Client, stored: str, holed_mesh) -> None:
    vertices, faces = holed_mesh
    targets = [1, len(vertices) - 1, (7, (0.25, 0.25, 0.5)), 1, (9, (0.0, 0.5, 0.5))]
    for method in ("fmm", "open-boundary"):
        full = client.distance(stored, [3], method=method)
        at_targets = client.distance(stored, [3], method=method, targets=targets)
        expected = []
        for t in targets:
            if isinstance(t, int):
                expected.append(full[t])
            else:
                face, weights = t
                expected.append(sum(w * full[faces[face][k]] for k, w in enumerate(weights) if w))
        assert same_bits(at_targets, np.array(expected)), method
        # float32 on the wire: the doubles rounded to nearest.
        packed32 = client.distance(stored, [3], method=method, targets=targets, dtype=np.float32)
        assert packed32.dtype == np.float32
        assert np.array_equal(packed32, at_targets.astype(np.float32))


def test_max_distance_leaves_far_points_at_infinity(client: Client, stored: str) -> None:
    values = client.distance(stored, [0], method="fmm", max_distance=0.3)
    assert np.isinf(values).any() and values[0] == 0
    assert (values[np.isfinite(values)] <= 0.3).all()


def test_matrix_rows_equal_single_queries_and_the_cli(client: Client, server: RunningServer,
                                                      cli: str, stored: str,
                                                      tmp_path: Path) -> None:
    sources = [0, 10, 200, (4, (0.5, 0.5, 0.0))]
    targets = [5, 77, 300, (11, (0.2, 0.3, 0.5))]
    matrix = client.distance_matrix(stored, sources, targets, method="open-boundary")
    assert matrix.shape == (4, 4)
    for i, source in enumerate(sources):
        assert same_bits(matrix[i], client.distance(stored, [source], targets=targets))
    run_cli(cli, "--server", server.address, "matrix", "--mesh-id", stored, "--source", "0",
            "--source", "10", "--source", "200", "--source-point", "4:0.5,0.5,0", "--target", "5",
            "--target", "77", "--target", "300", "--target-point", "11:0.2,0.3,0.5", "--method",
            "open-boundary", "--output", str(tmp_path / "m.npy"))
    assert same_bits(matrix, np.load(tmp_path / "m.npy"))


def test_batch_matches_single_queries_and_carries_each_error(client: Client, stored: str) -> None:
    requests = [
        DistanceRequest(stored, [0], method="fmm"),
        {"mesh_id": stored, "sources": [4], "targets": [1, 2], "shadow": True},
        DistanceRequest(stored, [1 << 30]),
        DistanceRequest("0" * 32, [0]),
    ]
    results = client.batch(requests)
    assert same_bits(results[0], client.distance(stored, [0], method="fmm"))
    values, shadow = results[1]
    assert same_bits(values, client.distance(stored, [4], targets=[1, 2]))
    assert shadow.shape == (2,)
    assert isinstance(results[2], GeodesicError)
    assert results[2].code == grpc.StatusCode.INVALID_ARGUMENT
    assert "out of range" in results[2].message
    assert isinstance(results[3], GeodesicError) and results[3].code == grpc.StatusCode.NOT_FOUND


def test_errors_carry_the_grpc_code_and_the_server_message(client: Client, stored: str) -> None:
    cases = [
        (lambda: client.distance(stored, [0], lam=2), grpc.StatusCode.INVALID_ARGUMENT, "lambda"),
        (lambda: client.distance(stored, [10**7]), grpc.StatusCode.INVALID_ARGUMENT, "out of range"),
        (lambda: client.distance(stored, [0], targets=[0, 10**7]),
         grpc.StatusCode.INVALID_ARGUMENT, "target 1"),
        (lambda: client.distance("0" * 32, [0]), grpc.StatusCode.NOT_FOUND, "no mesh"),
        (lambda: client.info("not-an-id"), grpc.StatusCode.INVALID_ARGUMENT, "mesh_id"),
        (lambda: client.distance_matrix(stored, [0], []), grpc.StatusCode.INVALID_ARGUMENT,
         "targets"),
        (lambda: client.distance(stored, [0], method="dijkstra"),
         grpc.StatusCode.INVALID_ARGUMENT, "method"),
        (lambda: client.upload(np.zeros((3, 2)), [[0, 1, 2]]), grpc.StatusCode.INVALID_ARGUMENT,
         "(n, 3)"),
        (lambda: client.upload([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 5]]),
         grpc.StatusCode.INVALID_ARGUMENT, "5"),
    ]
    for call, code, fragment in cases:
        with pytest.raises(GeodesicError) as e:
            call()
        assert e.value.code == code, e.value
        assert fragment in e.value.message, e.value


def test_an_unreachable_server_is_unavailable() -> None:
    with Client("127.0.0.1:1", timeout=5) as c:
        with pytest.raises(GeodesicError) as e:
            c.health()
    assert e.value.code == grpc.StatusCode.UNAVAILABLE


def test_the_bearer_token_is_sent(server_executable: str, tmp_path: Path) -> None:
    token_file = tmp_path / "token"
    token_file.write_text("s3cret-token-for-the-test\n")
    guarded = RunningServer(server_executable, tmp_path / "log", "--auth-token-file",
                            str(token_file))
    try:
        with Client(guarded.address, timeout=30) as anonymous:
            with pytest.raises(GeodesicError) as e:
                anonymous.list()
            assert e.value.code == grpc.StatusCode.UNAUTHENTICATED
        with Client(guarded.address, token="s3cret-token-for-the-test", timeout=30) as c:
            assert c.list() == []
    finally:
        guarded.stop()


def test_calls_naming_a_mesh_carry_the_routing_metadata() -> None:
    # A stand-in server that records each call's metadata and answers UNIMPLEMENTED.
    seen: list[dict[str, str]] = []

    class Recorder(grpc.GenericRpcHandler):
        def service(self, details):
            seen.append(dict(details.invocation_metadata))
            return None

    recorder = grpc.server(futures.ThreadPoolExecutor(max_workers=1), handlers=[Recorder()])
    port = recorder.add_insecure_port("127.0.0.1:0")
    recorder.start()
    try:
        vertices, faces = holed_grid(4)
        expected = geodesic_client.mesh_id(vertices, faces)
        with Client(f"127.0.0.1:{port}", timeout=10) as c:
            for call in (lambda: c.info(expected), lambda: c.distance(expected, [0]),
                         lambda: c.distance_matrix(expected, [0], [1]),
                         lambda: c.upload(vertices, faces), lambda: c.delete(expected)):
                with pytest.raises(GeodesicError) as e:
                    call()
                assert e.value.code == grpc.StatusCode.UNIMPLEMENTED
    finally:
        recorder.stop(None)
    assert len(seen) == 5
    assert all(m.get("x-mesh-id") == expected for m in seen), seen


def test_a_million_vertex_upload_from_numpy(client: Client) -> None:
    n = 999  # (n + 1)^2 = 1,000,000 vertices
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="xy")
    vertices = np.stack([i.ravel() / n, j.ravel() / n, np.zeros(i.size)], axis=1)
    corner = (np.arange(n)[None, :] + (n + 1) * np.arange(n)[:, None]).ravel()
    faces = np.concatenate([
        np.stack([corner, corner + 1, corner + n + 2], axis=1),
        np.stack([corner, corner + n + 2, corner + n + 1], axis=1),
    ])
    assert len(vertices) == 1_000_000
    info = client.upload(vertices, faces, name="a million vertices")
    assert info.mesh_id == geodesic_client.mesh_id(vertices, faces)
    assert info.num_vertices == 1_000_000 and info.num_faces == len(faces)
    # A target next to the source: the march stops there.
    near = client.distance(info.mesh_id, [0], method="fmm", targets=[1, n + 1])
    assert np.allclose(near, [1 / n, 1 / n])
    client.delete(info.mesh_id)


def test_tls_with_the_server_certificate_as_ca(server_executable: str, tmp_path: Path) -> None:
    # A self-signed certificate for 127.0.0.1, made here with openssl.
    subprocess.run(
        ["openssl", "req", "-x509", "-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1",
         "-nodes", "-days", "2", "-subj", "/CN=localhost",
         "-addext", "subjectAltName=DNS:localhost,IP:127.0.0.1",
         "-keyout", str(tmp_path / "server.key"), "-out", str(tmp_path / "server.crt")],
        check=True, capture_output=True)
    secure = RunningServer(server_executable, tmp_path / "log", "--tls-cert",
                           str(tmp_path / "server.crt"), "--tls-key", str(tmp_path / "server.key"))
    try:
        with Client(secure.address, tls_ca=tmp_path / "server.crt", timeout=30) as c:
            assert c.health() == "SERVING"
        with Client(secure.address, tls_ca=(tmp_path / "server.crt").read_bytes(), timeout=30) as c:
            assert c.list() == []
        with Client(secure.address, timeout=10) as plaintext:
            with pytest.raises(GeodesicError) as e:
                plaintext.list()
            assert e.value.code == grpc.StatusCode.UNAVAILABLE
    finally:
        secure.stop()


def test_path_crosses_the_hole_and_equals_the_cli(client: Client, stored: str, holed_mesh,
                                                  server: RunningServer, cli: str,
                                                  tmp_path: Path) -> None:
    import json

    vertices, _ = holed_mesh

    def at(x: float, y: float) -> int:
        return int(np.argmin(np.hypot(vertices[:, 0] - x, vertices[:, 1] - y)))

    s, t = at(0.1, 0.5), at(0.9, 0.5)
    (detour,) = client.path(stored, [s], [t], method="fmm")
    (across,) = client.path(stored, [s], [t])
    assert isinstance(across, geodesic_client.Path)
    assert detour.across_hole_length == 0 and not detour.across_hole.any()
    assert across.across_hole.any() and across.across_hole_length > 0.2
    assert across.length < detour.length
    assert across.length >= np.linalg.norm(vertices[t] - vertices[s]) * (1 - 1e-9)
    assert np.array_equal(across.points[0], vertices[t])
    assert np.array_equal(across.points[-1], vertices[s])
    assert across.points.shape == across.barycentric.shape == (len(across.faces), 3)
    assert np.allclose(across.barycentric.sum(axis=1), 1)
    # The CLI's remote path (the C++ client) gets the same path.
    out = tmp_path / "p.json"
    run_cli(cli, "--server", server.address, "path", "--mesh-id", stored, "--source", str(s),
            "--target", str(t), "--method", "open-boundary", "--output", str(out))
    remote = json.loads(out.read_text())["paths"][0]
    assert remote["length"] == across.length
    assert [p["face"] for p in remote["points"]] == across.faces.tolist()
    # A target at the source: one point, zero length.
    (zero,) = client.path(stored, [s], [s])
    assert zero.length == 0 and len(zero.points) == 1


def test_path_bad_input(client: Client, stored: str) -> None:
    with pytest.raises(GeodesicError) as error:
        client.path(stored, [0], [10**6])
    assert error.value.code == grpc.StatusCode.INVALID_ARGUMENT and "target 0" in error.value.message
    with pytest.raises(GeodesicError) as error:
        client.path(stored, [0], [])
    assert error.value.code == grpc.StatusCode.INVALID_ARGUMENT and "targets" in error.value.message


def test_the_retry_policy_uploads_a_lost_mesh_again_and_repeats_the_call(
    server: RunningServer, client: Client, holed_mesh
) -> None:
    vertices, faces = holed_mesh
    with Client(server.address, timeout=120, retry=geodesic_client.RetryPolicy()) as retrying:
        mesh_id = retrying.upload(vertices, faces, name="kept").mesh_id
        expected = retrying.distance(mesh_id, sources=[3])
        for call in (
            lambda: retrying.distance(mesh_id, sources=[3]),
            lambda: retrying.distance_matrix(mesh_id, sources=[3], targets=[0, 7])[0],
            lambda: retrying.batch([DistanceRequest(mesh_id, [3])])[0],
            lambda: retrying.path(mesh_id, sources=[3], targets=[7]),
            lambda: retrying.info(mesh_id),
        ):
            client.delete(mesh_id)  # behind the retrying client's back, as a lost replica
            result = call()
            if isinstance(result, np.ndarray) and result.size == expected.size:
                assert same_bits(result, expected)
            if isinstance(result, list):
                assert len(result) == 1 and result[0].field_value == expected[7]
        assert retrying.retry_stats.reuploads == 5
        assert client.info(mesh_id).name == "kept"
        # A delete through the retrying client forgets its copy.
        retrying.delete(mesh_id)
        with pytest.raises(GeodesicError) as e:
            retrying.distance(mesh_id, sources=[3])
        assert e.value.code == grpc.StatusCode.NOT_FOUND
        assert retrying.retry_stats.reuploads == 5


def test_without_a_policy_not_found_is_raised(client: Client, holed_mesh) -> None:
    vertices, faces = holed_mesh
    mesh_id = client.upload(vertices, faces).mesh_id
    client.delete(mesh_id)
    with pytest.raises(GeodesicError) as e:
        client.distance(mesh_id, sources=[3])
    assert e.value.code == grpc.StatusCode.NOT_FOUND
    assert client.retry_stats.reuploads == 0


def test_a_mesh_provider_supplies_meshes_and_a_wrong_one_is_refused(
    server: RunningServer, holed_mesh
) -> None:
    vertices, faces = holed_mesh
    mesh_id = Client.mesh_id(vertices, faces)
    other = holed_grid(8)
    policy = geodesic_client.RetryPolicy(mesh_provider=lambda wanted: other)
    with Client(server.address, timeout=120, retry=policy) as retrying:
        with pytest.raises(GeodesicError) as e:
            retrying.distance(mesh_id, sources=[0])
        assert e.value.code == grpc.StatusCode.NOT_FOUND
        policy.mesh_provider = lambda wanted: (vertices, faces) if wanted == mesh_id else None
        assert retrying.distance(mesh_id, sources=[0]).size == len(vertices)
        assert retrying.retry_stats.reuploads == 1


def test_unavailable_is_tried_again_up_to_max_attempts() -> None:
    policy = geodesic_client.RetryPolicy(max_attempts=3, initial_backoff=0.01)
    with Client("127.0.0.1:1", timeout=5, retry=policy) as retrying:
        with pytest.raises(GeodesicError) as e:
            retrying.distance("a" * 32, sources=[0])
    assert e.value.code == grpc.StatusCode.UNAVAILABLE
    assert retrying.retry_stats.retries == 2
