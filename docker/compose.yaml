# docker compose -f docker/compose.yaml up --build           one server on 127.0.0.1:50051
# docker compose -f docker/compose.yaml --profile replicas up --build
#     three servers behind nginx (127.0.0.1:50061), which hashes on the x-mesh-id metadata the
#     client library sends, so every mesh's queries reach the replica that caches it
#     (docs/service.md, "Several replicas").
name: geodesic

x-geodesic-server: &server
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: geodesic:latest
  command: ["--workers", "2", "--cache-bytes", "4G", "--reference-cache-bytes", "1G",
            "--drain-seconds", "20", "--store", "/var/lib/geodesic"]
  # For TLS and tokens add "--tls-cert", "/run/secrets/tls.crt", "--tls-key",
  # "/run/secrets/tls.key", "--auth-token-file", "/run/secrets/geodesic-token" to the command
  # and list those files under a top-level `secrets:` (docs/service.md, "Security").
  # Longer than --drain-seconds, so a stop drains instead of being killed.
  stop_grace_period: 30s
  restart: unless-stopped

services:
  geodesic:
    <<: *server
    ports:
      - "127.0.0.1:50051:50051"
    # The durable mesh store: uploads survive restarts and new containers.
    volumes:
      - meshes:/var/lib/geodesic

  replica-a:
    <<: *server
    profiles: [replicas]
  replica-b:
    <<: *server
    profiles: [replicas]
  replica-c:
    <<: *server
    profiles: [replicas]

  balancer:
    profiles: [replicas]
    build:
      context: .
      dockerfile: balancer.Dockerfile
    ports:
      - "127.0.0.1:50061:50061"
    depends_on:
      replica-a: {condition: service_healthy}
      replica-b: {condition: service_healthy}
      replica-c: {condition: service_healthy}

volumes:
  meshes:
