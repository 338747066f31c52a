#!/usr/bin/env python3
"""Speed of the pipeline calls through the Python client (geodesic_client), as ratios measured
in one run against geodesic-server processes on 127.0.0.1:

  1. round trip: Python `distance` (whole field) against the C++ client's (bench/client_round_trip)
     on the same server and mesh, each query from a new source (target <= 1.3);
  2. targets: a query for 10 targets next to the source against a whole-field query (target
     <= 0.2), for fmm and open-boundary;
  3. matrix: a 100 x 100 `distance_matrix` on a server with 2 workers against one with 1 (target
     >= 1.8 faster).

  PYTHONPATH=build/python python3 bench/python_client_bench.py --build build \
      --mesh ../shared/meshes/lucy.obj [--markdown OUT]

The machine is shared: each comparison alternates its two sides in rounds, so both see the same
load, and the load average is reported.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from geodesic_client import Client


class Server:
    """A geodesic-server on a free loopback port."""

    def __init__(self, executable: Path, workers: int, log_dir: Path) -> None:
        self.log = log_dir / f"server-{workers}.log"
        self._stderr = open(self.log, "wb")
        self.process = subprocess.Popen(
            [str(executable), "--listen", "127.0.0.1:0", "--workers", str(workers)],
            stdout=subprocess.DEVNULL, stderr=self._stderr)
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            found = re.search(r"event=listening address=(\S+)", self.log.read_text())
            if found:
                self.address = found.group(1)
                return
            time.sleep(0.05)
        raise RuntimeError(f"server did not start: {self.log.read_text()}")

    def cpu_seconds(self) -> float:
        """CPU time (user + system) the server has used so far."""
        fields = Path(f"/proc/{self.process.pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")

    def stop(self) -> None:
        self.process.terminate()
        self.process.wait(timeout=30)
        self._stderr.close()


def timed(call) -> float:
    start = time.perf_counter()
    call()
    return 1e3 * (time.perf_counter() - start)


def neighbours(faces: np.ndarray, vertex: int, count: int) -> list[int]:
    """`count` vertices near `vertex`: its rings, breadth first."""
    found, frontier = [vertex], [vertex]
    while len(found) < count + 1 and frontier:
        ring = set(faces[np.isin(faces, frontier).any(axis=1)].ravel()) - set(found)
        frontier = sorted(ring)
        found += frontier
    return found[1:count + 1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--build", type=Path, required=True, help="the CMake build folder")
    parser.add_argument("--mesh", type=Path, required=True, help="a mesh file, about 50K vertices")
    parser.add_argument("--queries", type=int, default=5, help="queries per side and round")
    parser.add_argument("--rounds", type=int, default=12,
                        help="rounds of the round trip and target comparisons")
    parser.add_argument("--matrix-rounds", type=int, default=3, help="matrices per worker count")
    parser.add_argument("--markdown", type=Path, help="also write the tables here")
    args = parser.parse_args()
    server_exe = args.build / "server" / "geodesic-server"
    round_trip_exe = args.build / "bench" / "client_round_trip"
    rng = np.random.default_rng(1)
    lines: list[str] = []

    def out(text: str = "") -> None:
        print(text, flush=True)
        lines.append(text)

    with tempfile.TemporaryDirectory() as tmp:
        one, two = Server(server_exe, 1, Path(tmp)), Server(server_exe, 2, Path(tmp))
        try:
            with Client(one.address, timeout=600) as c1, Client(two.address, timeout=600) as c2:
                info = c1.upload_file(args.mesh)
                c2.upload_file(args.mesh)
                nv = info.num_vertices
                out(f"Mesh: {args.mesh.name}, {nv} vertices, {info.num_faces} faces, "
                    f"{len(info.boundary_loops)} boundary loops. Machine: {os.cpu_count()} "
                    f"hardware threads, load average {os.getloadavg()[0]:.2f} at the start "
                    "(shared with other builds). Every query is from a new source vertex, so "
                    "the server marches its reference each time.")
                out()
                # Fresh sources for every query of every side.
                pool = iter(rng.permutation(nv).tolist())

                # 1. Round trip, Python against C++, on the 1-worker server.
                python_ms, cpp_ms = [], []
                c1.distance(info.mesh_id, [next(pool)])  # warm-up: opens the channel
                for _ in range(args.rounds):
                    sources = [next(pool) for _ in range(args.queries + 1)]
                    run = subprocess.run(
                        [str(round_trip_exe), "--server", one.address, "--mesh-id",
                         info.mesh_id, "--sources", ",".join(map(str, sources))],
                        capture_output=True, text=True, check=True)
                    cpp_ms += [float(x) for x in re.findall(r"round_trip_ms (\S+)", run.stdout)]
                    for _ in range(args.queries):
                        source = next(pool)
                        python_ms.append(timed(lambda: c1.distance(info.mesh_id, [source])))
                # The same with nothing to march: fmm from one source whose reference field the
                # server has cached, so the round trip is the call and the 400 KB transfer.
                cached_source = next(pool)
                c1.distance(info.mesh_id, [cached_source], method="fmm")
                python_cached_ms, cpp_cached_ms = [], []
                for _ in range(args.rounds):
                    run = subprocess.run(
                        [str(round_trip_exe), "--server", one.address, "--mesh-id",
                         info.mesh_id, "--method", "fmm",
                         "--sources", ",".join([str(cached_source)] * (args.queries + 1))],
                        capture_output=True, text=True, check=True)
                    cpp_cached_ms += [
                        float(x) for x in re.findall(r"round_trip_ms (\S+)", run.stdout)]
                    for _ in range(args.queries):
                        python_cached_ms.append(timed(lambda: c1.distance(
                            info.mesh_id, [cached_source], method="fmm")))
                py, cpp = statistics.median(python_ms), statistics.median(cpp_ms)
                py_cached = statistics.median(python_cached_ms)
                cpp_cached = statistics.median(cpp_cached_ms)
                out(f"Round trip, whole field (open-boundary), 1 worker, {len(python_ms)} "
                    "queries per client in alternating rounds:")
                out()
                out("| client | p50 ms | vs C++ | p50 ms, reference cached (transfer only) "
                    "| vs C++ |")
                out("|---|---:|---:|---:|---:|")
                out(f"| C++ (GeodesicClient::ComputeDistance) | {cpp:.2f} | 1.00 "
                    f"| {cpp_cached:.2f} | 1.00 |")
                out(f"| Python (Client.distance, float64 packed) | {py:.2f} | {py / cpp:.2f} "
                    f"| {py_cached:.2f} | {py_cached / cpp_cached:.2f} |")
                out()

                # 2. Ten targets next to the source against the whole field.
                out("Ten targets next to the source (its nearest rings) against the whole "
                    "field, 1 worker:")
                out()
                out("| method | whole field p50 ms | 10 targets p50 ms | ratio |")
                out("|---|---:|---:|---:|")
                geometry = mesh_faces(args.mesh, c1, info.mesh_id)
                for method in ("fmm", "open-boundary"):
                    full_ms, near_ms = [], []
                    for _ in range(args.rounds):
                        for _ in range(args.queries):
                            source = next(pool)
                            full_ms.append(timed(lambda: c1.distance(
                                info.mesh_id, [source], method=method)))
                            source = next(pool)
                            targets = neighbours(geometry, source, 10)
                            near_ms.append(timed(lambda: c1.distance(
                                info.mesh_id, [source], method=method, targets=targets)))
                    full, near = statistics.median(full_ms), statistics.median(near_ms)
                    out(f"| {method} | {full:.2f} | {near:.2f} | {near / full:.3f} |")
                out()

                # 3. A 100 x 100 matrix, 2 workers against 1.
                ms = {1: [], 2: []}
                cores = {1: [], 2: []}
                for _ in range(args.matrix_rounds):
                    for workers, client, server in ((1, c1, one), (2, c2, two)):
                        sources = [next(pool) for _ in range(100)]
                        targets = rng.choice(nv, 100, replace=False).tolist()
                        cpu = server.cpu_seconds()
                        ms[workers].append(timed(lambda: client.distance_matrix(
                            info.mesh_id, sources, targets)))
                        cores[workers].append(
                            (server.cpu_seconds() - cpu) / (ms[workers][-1] / 1e3))
                m1, m2 = statistics.median(ms[1]), statistics.median(ms[2])
                out(f"100 x 100 matrix (open-boundary, random targets), median of "
                    f"{args.matrix_rounds}, load average {os.getloadavg()[0]:.2f} at the end:")
                out()
                out("| workers | ms | server CPU cores used | speed-up |")
                out("|---:|---:|---:|---:|")
                out(f"| 1 | {m1:.0f} | {statistics.median(cores[1]):.2f} | 1.00 |")
                out(f"| 2 | {m2:.0f} | {statistics.median(cores[2]):.2f} | {m1 / m2:.2f} |")
                out()
                out("(\"server CPU cores used\": the server's CPU time per second of the "
                    "call; below the worker count means other processes had the cores.)")
        finally:
            one.stop()
            two.stop()
    if args.markdown:
        args.markdown.write_text("\n".join(lines) + "\n")
    return 0


def mesh_faces(path: Path, client: Client, mesh_id: str) -> np.ndarray:
    """The mesh's faces, from the file (OBJ or OFF) as the server read it."""
    faces = []
    text = path.read_text().splitlines()
    if path.suffix.lower() == ".obj":
        for line in text:
            if line.startswith("f "):
                faces.append([int(p.split("/")[0]) - 1 for p in line.split()[1:4]])
    else:
        body = [l for l in text if l.strip() and not l.startswith("#")][1:]
        nv, nf = map(int, body[0].split()[:2])
        faces = [list(map(int, l.split()[1:4])) for l in body[1 + nv:1 + nv + nf]]
    faces = np.array(faces)
    if len(faces) != client.info(mesh_id).num_faces:
        raise RuntimeError(f"{path}: read {len(faces)} faces, the server has a different count")
    return faces


if __name__ == "__main__":
    sys.exit(main())
