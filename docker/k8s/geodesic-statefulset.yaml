# The geodesic servers: a StatefulSet, so each replica keeps its name (geodesic-0, -1, -2), its
# DNS name under the headless Service, and its own mesh store volume across restarts. Envoy
# (envoy.yaml) lists the replicas by those names and hashes on them.
apiVersion: v1
kind: Service
metadata:
  name: geodesic-headless
  namespace: geodesic
  labels: {app.kubernetes.io/name: geodesic}
spec:
  # Headless: one DNS record per ready replica (geodesic-N.geodesic-headless...), no virtual
  # IP; the balancing is Envoy's, by mesh id.
  clusterIP: None
  selector: {app.kubernetes.io/name: geodesic}
  ports:
    - {name: grpc, port: 50051, targetPort: grpc}
    - {name: metrics, port: 9090, targetPort: metrics}
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: geodesic
  namespace: geodesic
  labels: {app.kubernetes.io/name: geodesic}
spec:
  serviceName: geodesic-headless
  replicas: 3
  # Replicas start and stop independently: a replica's meshes are its own.
  podManagementPolicy: Parallel
  updateStrategy:
    type: RollingUpdate
  selector:
    matchLabels: {app.kubernetes.io/name: geodesic}
  template:
    metadata:
      labels: {app.kubernetes.io/name: geodesic}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
    spec:
      # Longer than --drain-seconds: on SIGTERM the server turns NOT_SERVING (Envoy's health
      # check and the readiness probe take the replica out), running calls get --drain-seconds,
      # and the process exits 0 before the kubelet would kill it.
      terminationGracePeriodSeconds: 30
      securityContext:
        # The image's user (docker/Dockerfile: useradd --uid 10001); fsGroup makes the volume
        # writable for it.
        runAsUser: 10001
        runAsGroup: 10001
        runAsNonRoot: true
        fsGroup: 10001
      containers:
        - name: geodesic-server
          image: geodesic:latest
          # The image's ENTRYPOINT listens on 0.0.0.0:50051; these replace its CMD.
          args:
            - --workers
            - "2"
            - --cache-bytes
            - 4G
            - --reference-cache-bytes
            - 1G
            - --drain-seconds
            - "20"
            - --store
            - /var/lib/geodesic
            - --metrics-listen
            - 0.0.0.0:9090
          ports:
            - {name: grpc, containerPort: 50051}
            - {name: metrics, containerPort: 9090}
          # Both through grpc.health.v1 (the server's health service): readiness on the
          # service's own name, which turns NOT_SERVING first thing on SIGTERM; liveness on the
          # overall status. A start loads the whole store before serving: the startup probe
          # gives it up to ten minutes.
          startupProbe:
            grpc: {port: 50051}
            periodSeconds: 5
            failureThreshold: 120
          readinessProbe:
            grpc: {port: 50051, service: geodesic.v1.GeodesicService}
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          livenessProbe:
            grpc: {port: 50051}
            periodSeconds: 10
            timeoutSeconds: 5
            failureThreshold: 6
          resources:
            # Above the cache budgets (4G meshes + 1G reference fields = 5 GiB): the queries'
            # own fields and scratch, uploads being prepared (--max-concurrent-uploads) and
            # gRPC's buffers come on top.
            requests: {cpu: "2", memory: 6Gi}
            limits: {memory: 8Gi}
          volumeMounts:
            - {name: meshes, mountPath: /var/lib/geodesic}
  volumeClaimTemplates:
    - metadata:
        name: meshes
      spec:
        accessModes: [ReadWriteOnce]
        resources:
          requests: {storage: 20Gi}
---
# At most one replica down by choice at a time (node drains): the others keep their caches.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: geodesic
  namespace: geodesic
spec:
  maxUnavailable: 1
  selector:
    matchLabels: {app.kubernetes.io/name: geodesic}
