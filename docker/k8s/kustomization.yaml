# The geodesic service on Kubernetes: `kubectl apply -k docker/k8s` (docs/service.md,
# "Kubernetes"). Three server replicas (a StatefulSet: stable names, one volume each) behind
# Envoy, which hashes on the x-mesh-id metadata so that every mesh's queries reach the replica
# that caches it. tests/k8s_manifests_test.py checks these files against each other and against
# geodesic-server's flags.
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - namespace.yaml
  - geodesic-statefulset.yaml
  - envoy.yaml
