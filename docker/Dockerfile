# syntax=docker/dockerfile:1
# The geodesic server image, in two stages on Debian bookworm:
#   build    the full toolchain (scripts/install-deps.sh, the installer the README uses), then
#            CMake builds geodesic-server and the geodesic CLI; with --build-arg RUN_TESTS=1 it
#            runs scripts/test.sh instead (the README's build-and-test command: every test,
#            including the service tests and tests/service_cli_test.sh, which runs the health
#            command of the HEALTHCHECK below against a real server).
#   runtime  only the shared libraries (scripts/install-deps.sh --runtime; ctest checks that list
#            against the binaries with docker/check-runtime-deps.sh), the two binaries and a
#            non-root user.
#
#   docker build -f docker/Dockerfile -t geodesic .          # from the repository root
#   docker run --rm -p 127.0.0.1:50051:50051 geodesic
#   docker run --rm -p 127.0.0.1:50051:50051 geodesic --workers 4 --cache-bytes 8G
#   docker run --rm -p 127.0.0.1:50051:50051 -v geodesic-meshes:/var/lib/geodesic geodesic
#
# The server listens on 0.0.0.0:50051 inside the container; arguments after the image name
# replace CMD (worker count, cache budgets, drain time, limits; see `geodesic-server --help`).
# Metrics: add --metrics-listen 0.0.0.0:9090 and publish 9090 (Prometheus text at /metrics).
#
# Persistence: CMD keeps the uploaded meshes in /var/lib/geodesic (--store), a volume; mount a
# named volume or a host directory there so meshes survive a new container. A CMD given on
# the command line replaces the default one: repeat --store /var/lib/geodesic in it.
#
# TLS and tokens: mount the PEM files and a token file read-only (e.g. as compose secrets under
# /run/secrets) and add --tls-cert /run/secrets/tls.crt --tls-key /run/secrets/tls.key
# --auth-token-file /run/secrets/geodesic-token to the arguments. Outside loopback, run with
# both. The HEALTHCHECK needs neither (health stays open) but must then speak TLS:
# `geodesic --server 127.0.0.1:50051 --tls-ca /run/secrets/tls.crt health` (the certificate
# must name 127.0.0.1).

FROM debian:bookworm-slim AS build
WORKDIR /src
# The installer alone first, so the package layer is reused while the sources change.
COPY scripts/install-deps.sh scripts/install-deps.sh
RUN scripts/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
ARG RUN_TESTS=0
RUN if [ "$RUN_TESTS" = 1 ]; then \
      BUILD_DIR=build scripts/test.sh; \
    else \
      cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release \
            -DGEODESIC_BUILD_TESTS=OFF -DGEODESIC_BUILD_BENCHMARKS=OFF && \
      cmake --build build --target geodesic-server geodesic -j "$(nproc)"; \
    fi

FROM debian:bookworm-slim AS runtime
COPY scripts/install-deps.sh /tmp/install-deps.sh
RUN /tmp/install-deps.sh --runtime && rm -rf /var/lib/apt/lists/* /tmp/install-deps.sh
COPY --from=build /src/build/server/geodesic-server /src/build/client/cli/geodesic /usr/local/bin/
RUN useradd --system --uid 10001 --no-create-home --shell /usr/sbin/nologin geodesic && \
    mkdir -p /var/lib/geodesic && chown geodesic /var/lib/geodesic
VOLUME /var/lib/geodesic
USER geodesic
EXPOSE 50051
# `geodesic health` exits 0 only while the server reports SERVING; during a graceful shutdown
# it turns NOT_SERVING first, so the container is marked unhealthy before it stops.
HEALTHCHECK --interval=10s --timeout=5s --start-period=5s --retries=3 \
  CMD ["geodesic", "--server", "127.0.0.1:50051", "health", "--timeout", "3"]
# SIGTERM: health NOT_SERVING, running calls get --drain-seconds, exit 0. Give the container
# at least that long to stop (docker stop --time, compose stop_grace_period).
STOPSIGNAL SIGTERM
ENTRYPOINT ["geodesic-server", "--listen", "0.0.0.0:50051"]
CMD ["--workers", "2", "--cache-bytes", "4G", "--reference-cache-bytes", "1G", "--drain-seconds", "20", \
     "--store", "/var/lib/geodesic"]
