# Envoy in front of the geodesic replicas: gRPC calls with the same x-mesh-id metadata (which
# the client library sends on every call that names a mesh) go to the same replica, so its mesh
# and reference-field caches stay warm. The ring hashes each replica by its StatefulSet name
# (use_hostname_for_hashing), not by its pod IP, so a restarted replica takes back the same
# meshes. Calls without the header (ListMeshes, health, file-bytes uploads) go to a random one.
apiVersion: v1
kind: ConfigMap
metadata:
  name: envoy-config
  namespace: geodesic
data:
  envoy.yaml: |
    admin:
      address:
        socket_address: {address: 0.0.0.0, port_value: 9901}
    static_resources:
      listeners:
        - name: grpc
          address:
            socket_address: {address: 0.0.0.0, port_value: 50061}
          filter_chains:
            - filters:
                - name: envoy.filters.network.http_connection_manager
                  typed_config:
                    "@type": type.googleapis.com/envoy.extensions.filters.network.http_connection_manager.v3.HttpConnectionManager
                    stat_prefix: geodesic
                    codec_type: HTTP2
                    # A result stream may be silent while a long march runs; the server's own
                    # --idle-timeout ends streams a client stopped reading.
                    stream_idle_timeout: 600s
                    route_config:
                      name: geodesic
                      virtual_hosts:
                        - name: geodesic
                          domains: ["*"]
                          routes:
                            - match: {prefix: /}
                              route:
                                cluster: geodesic
                                # No route timeout: uploads and result streams last as long as
                                # they need; the call's own gRPC deadline bounds it.
                                timeout: 0s
                                hash_policy:
                                  - header: {header_name: x-mesh-id}
                    http_filters:
                      - name: envoy.filters.http.router
                        typed_config:
                          "@type": type.googleapis.com/envoy.extensions.filters.http.router.v3.Router
      clusters:
        - name: geodesic
          type: STRICT_DNS
          dns_lookup_family: V4_ONLY
          connect_timeout: 2s
          lb_policy: RING_HASH
          ring_hash_lb_config: {minimum_ring_size: 1024}
          common_lb_config:
            consistent_hashing_lb_config: {use_hostname_for_hashing: true}
          typed_extension_protocol_options:
            envoy.extensions.upstreams.http.v3.HttpProtocolOptions:
              "@type": type.googleapis.com/envoy.extensions.upstreams.http.v3.HttpProtocolOptions
              explicit_http_config:
                http2_protocol_options: {}
          # grpc.health.v1 on the service's name: NOT_SERVING from the start of a drain, so a
          # stopping replica leaves the ring before it stops.
          health_checks:
            - timeout: 3s
              interval: 5s
              unhealthy_threshold: 2
              healthy_threshold: 1
              grpc_health_check: {service_name: geodesic.v1.GeodesicService}
          load_assignment:
            cluster_name: geodesic
            endpoints:
              - lb_endpoints:
                  - endpoint:
                      hostname: geodesic-0
                      address:
                        socket_address: {address: geodesic-0.geodesic-headless.geodesic.svc.cluster.local, port_value: 50051}
                  - endpoint:
                      hostname: geodesic-1
                      address:
                        socket_address: {address: geodesic-1.geodesic-headless.geodesic.svc.cluster.local, port_value: 50051}
                  - endpoint:
                      hostname: geodesic-2
                      address:
                        socket_address: {address: geodesic-2.geodesic-headless.geodesic.svc.cluster.local, port_value: 50051}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: envoy
  namespace: geodesic
  labels: {app.kubernetes.io/name: envoy}
spec:
  replicas: 2
  selector:
    matchLabels: {app.kubernetes.io/name: envoy}
  template:
    metadata:
      labels: {app.kubernetes.io/name: envoy}
    spec:
      containers:
        - name: envoy
          image: envoyproxy/envoy:v1.28-latest
          args: [--config-path, /etc/envoy/envoy.yaml]
          ports:
            - {name: grpc, containerPort: 50061}
            - {name: admin, containerPort: 9901}
          readinessProbe:
            httpGet: {path: /ready, port: 9901}
            periodSeconds: 5
          livenessProbe:
            httpGet: {path: /ready, port: 9901}
            periodSeconds: 10
            failureThreshold: 6
          resources:
            requests: {cpu: 250m, memory: 128Mi}
            limits: {memory: 512Mi}
          volumeMounts:
            - {name: config, mountPath: /etc/envoy, readOnly: true}
      volumes:
        - name: config
          configMap: {name: envoy-config}
---
# What clients connect to: geodesic.geodesic.svc.cluster.local:50061 inside the cluster (make
# it a LoadBalancer, with TLS and --auth-token-file on the servers, to serve outside it).
apiVersion: v1
kind: Service
metadata:
  name: geodesic
  namespace: geodesic
  labels: {app.kubernetes.io/name: envoy}
spec:
  type: ClusterIP
  selector: {app.kubernetes.io/name: envoy}
  ports:
    - {name: grpc, port: 50061, targetPort: grpc}
