"""Python client of the geodesic distance service (geodesic.v1).

    import numpy as np
    from geodesic_client import Client

    with Client("127.0.0.1:50051") as client:
        info = client.upload(vertices, faces, name="part")
        d = client.distance(info.mesh_id, sources=[0], targets=[10, 20])

Every call raises :class:`GeodesicError` (the gRPC status code and the server's message) on
failure. Results are numpy arrays holding exactly the values the C++ client and the CLI get.
"""

from geodesic_client._client import (
    BoundaryLoop,
    Client,
    DistanceRequest,
    GeodesicError,
    MeshInfo,
    Path,
    RetryPolicy,
    RetryStats,
)
from geodesic_client._mesh_id import mesh_id

__all__ = [
    "BoundaryLoop",
    "Client",
    "DistanceRequest",
    "GeodesicError",
    "MeshInfo",
    "Path",
    "RetryPolicy",
    "RetryStats",
    "mesh_id",
]
