"""Fixtures of the geodesic_client tests: a real geodesic-server on a free loopback port.

ctest passes the executables and the data folder in the environment (client/python/CMakeLists
.txt): GEODESIC_SERVER, GEODESIC_CLI, GEODESIC_DATA_DIR.
"""

from __future__ import annotations

import os
import re
import subprocess
import time
from pathlib import Path
from typing import Iterator

import numpy as np
import pytest

from geodesic_client import Client


def _required_env(name: str) -> str:
    value = os.environ.get(name)
    if not value:
        pytest.fail(f"{name} is not set (run these tests through ctest)")
    return value


class RunningServer:
    """A geodesic-server process with its address, stopped with SIGTERM at the end."""

    def __init__(self, executable: str, log: Path, *flags: str) -> None:
        self.log = log
        self._stderr = open(log, "wb")
        self.process = subprocess.Popen(
            [executable, "--listen", "127.0.0.1:0", "--workers", "2", *flags],
            stdout=subprocess.DEVNULL,
            stderr=self._stderr,
        )
        self.address = ""
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and self.process.poll() is None:
            found = re.search(r"event=listening address=(\S+)", log.read_text(errors="replace"))
            if found:
                self.address = found.group(1)
                return
            time.sleep(0.05)
        self.stop()
        pytest.fail(f"geodesic-server did not start:\n{log.read_text(errors='replace')}")

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
            self.process.wait(timeout=20)
        self._stderr.close()


@pytest.fixture(scope="session")
def server_executable() -> str:
    return _required_env("GEODESIC_SERVER")


@pytest.fixture(scope="session")
def cli() -> str:
    return _required_env("GEODESIC_CLI")


@pytest.fixture(scope="session")
def data_dir() -> Path:
    return Path(_required_env("GEODESIC_DATA_DIR"))


@pytest.fixture(scope="session")
def server(server_executable: str, tmp_path_factory: pytest.TempPathFactory) -> Iterator[RunningServer]:
    running = RunningServer(server_executable, tmp_path_factory.mktemp("server") / "server.log")
    yield running
    running.stop()


@pytest.fixture()
def client(server: RunningServer) -> Iterator[Client]:
    with Client(server.address, timeout=120) as c:
        yield c


def holed_grid(n: int) -> tuple[np.ndarray, np.ndarray]:
    """An n x n grid of the unit square with a square hole in the middle: vertices, faces."""
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="xy")
    vertices = np.stack([i.ravel() / n, j.ravel() / n, np.zeros(i.size)], axis=1)
    faces = []
    for cj in range(n):
        for ci in range(n):
            cx, cy = (ci + 0.5) / n, (cj + 0.5) / n
            if abs(cx - 0.5) < 0.15 and abs(cy - 0.5) < 0.15:
                continue
            a, b = cj * (n + 1) + ci, cj * (n + 1) + ci + 1
            c, d = a + n + 1, b + n + 1
            faces += [(a, b, d), (a, d, c)]
    faces = np.array(faces, dtype=np.int64)
    # Drop the vertices inside the hole (no face uses them), keeping the others' order.
    used = np.zeros(len(vertices), dtype=bool)
    used[faces.ravel()] = True
    renumber = np.cumsum(used) - 1
    return vertices[used], renumber[faces]


@pytest.fixture(scope="session")
def holed_mesh() -> tuple[np.ndarray, np.ndarray]:
    return holed_grid(30)
