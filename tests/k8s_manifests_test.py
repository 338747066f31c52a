"""Offline checks of the Kubernetes manifests (docker/k8s/): every file parses, and the names,
ports and flags they share agree with each other, with the image (docker/Dockerfile), with the
client library's routing header and with geodesic-server's own flags.

    python3 tests/k8s_manifests_test.py GEODESIC_SERVER
"""

import json
import pathlib
import re
import subprocess
import sys
import unittest

import yaml

ROOT = pathlib.Path(__file__).resolve().parent.parent
K8S = ROOT / "docker" / "k8s"
SERVER = None  # the geodesic-server binary, from the command line

KUBERNETES_UNITS = {"Ki": 2**10, "Mi": 2**20, "Gi": 2**30, "Ti": 2**40,
                    "K": 10**3, "M": 10**6, "G": 10**9, "T": 10**12, "": 1}
SERVER_UNITS = {"K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40, "": 1}  # main.cpp ParseByteSize


def kubernetes_bytes(quantity):
    match = re.fullmatch(r"(\d+)(Ki|Mi|Gi|Ti|K|M|G|T|)", str(quantity))
    assert match, f"not a memory quantity: {quantity}"
    return int(match.group(1)) * KUBERNETES_UNITS[match.group(2)]


def server_bytes(text):
    match = re.fullmatch(r"(\d+)([KMGT]?)(i?B)?", text.upper())
    assert match, f"not a geodesic-server byte size: {text}"
    return int(match.group(1)) * SERVER_UNITS[match.group(2)]


def load_manifests():
    """Every document of every file, by (kind, name)."""
    objects = {}
    for path in sorted(K8S.glob("*.yaml")):
        for document in yaml.safe_load_all(path.read_text()):
            if document is None:
                continue
            key = (document["kind"], document.get("metadata", {}).get("name", ""))
            assert key not in objects, f"{key} defined twice"
            objects[key] = (path.name, document)
    return objects


def flag_values(args):
    """{--flag: value} of an argument list in which every flag takes one value."""
    values = {}
    it = iter(args)
    for arg in it:
        assert arg.startswith("--"), f"{arg} is not a flag"
        if "=" in arg:
            name, value = arg.split("=", 1)
        else:
            name, value = arg, next(it)
        values[name] = value
    return values


def port_of(address):
    return int(address.rsplit(":", 1)[1])


def dockerfile_instruction(name):
    """The JSON array of a Dockerfile instruction (ENTRYPOINT, CMD), continuation lines joined."""
    text = (ROOT / "docker" / "Dockerfile").read_text().replace("\\\n", " ")
    match = re.search(rf"^{name}\s+(\[.*\])\s*$", text, re.MULTILINE)
    assert match, f"no {name} [...] in docker/Dockerfile"
    return json.loads(match.group(1))


class ManifestTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.objects = load_manifests()
        cls.statefulset = cls.get("StatefulSet", "geodesic")
        cls.pod = cls.statefulset["spec"]["template"]["spec"]
        cls.server = next(c for c in cls.pod["containers"] if c["name"] == "geodesic-server")
        cls.ports = {p["name"]: p["containerPort"] for p in cls.server["ports"]}
        cls.flags = flag_values(cls.server["args"])
        envoy_config = cls.get("ConfigMap", "envoy-config")["data"]["envoy.yaml"]
        cls.envoy = yaml.safe_load(envoy_config)

    @classmethod
    def get(cls, kind, name):
        assert (kind, name) in cls.objects, f"no {kind} {name} in docker/k8s"
        return cls.objects[(kind, name)][1]

    def test_every_object_is_named_in_one_namespace(self):
        for (kind, name), (path, document) in self.objects.items():
            self.assertIn("apiVersion", document, f"{path}: {kind}")
            if kind in ("Kustomization", "Namespace"):
                continue
            self.assertTrue(name, f"{path}: a {kind} without a name")
            self.assertEqual(document["metadata"].get("namespace"), "geodesic", f"{path}: {kind}")

    def test_kustomization_lists_every_file(self):
        listed = set(self.get("Kustomization", "")["resources"])
        files = {p.name for p in K8S.glob("*.yaml")} - {"kustomization.yaml"}
        self.assertEqual(listed, files)

    def test_headless_service_selects_the_statefulset(self):
        service = self.get("Service", self.statefulset["spec"]["serviceName"])
        self.assertEqual(service["spec"]["clusterIP"], "None")
        labels = self.statefulset["spec"]["template"]["metadata"]["labels"]
        self.assertEqual(self.statefulset["spec"]["selector"]["matchLabels"], labels)
        for key, value in service["spec"]["selector"].items():
            self.assertEqual(labels.get(key), value)
        for port in service["spec"]["ports"]:
            self.assertIn(port["targetPort"], self.ports, port)
            self.assertEqual(port["port"], self.ports[port["targetPort"]], port)
        budget = self.get("PodDisruptionBudget", "geodesic")
        self.assertEqual(budget["spec"]["selector"]["matchLabels"], labels)

    def test_the_server_accepts_its_arguments(self):
        # Every flag is one geodesic-server documents, and the whole argument list parses: with
        # --help last the server checks every argument before printing the help (exit 0).
        help_text = subprocess.run([SERVER, "--help"], check=True, capture_output=True,
                                   text=True).stdout
        documented = set(re.findall(r"--[a-z][a-z-]*", help_text))
        for flag in self.flags:
            self.assertIn(flag, documented, f"geodesic-server has no {flag}")
        parsed = subprocess.run([SERVER, *self.server["args"], "--help"], capture_output=True,
                                text=True)
        self.assertEqual(parsed.returncode, 0, parsed.stderr)

    def test_ports_agree_with_the_image_and_the_flags(self):
        entrypoint = dockerfile_instruction("ENTRYPOINT")
        self.assertEqual(entrypoint[0], "geodesic-server")
        self.assertNotIn("--listen", self.flags, "the image's ENTRYPOINT sets --listen")
        listen = flag_values(entrypoint[1:])["--listen"]
        self.assertEqual(port_of(listen), self.ports["grpc"])
        self.assertEqual(port_of(self.flags["--metrics-listen"]), self.ports["metrics"])
        annotations = self.statefulset["spec"]["template"]["metadata"]["annotations"]
        self.assertEqual(int(annotations["prometheus.io/port"]), self.ports["metrics"])

    def test_probes_use_grpc_health_on_the_grpc_port(self):
        for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
            self.assertIn(probe, self.server)
            self.assertEqual(self.server[probe]["grpc"]["port"], self.ports["grpc"], probe)
        # Readiness asks for the service the server reports (server/geodesic_server.cpp), which
        # turns NOT_SERVING when a drain starts.
        self.assertEqual(self.server["readinessProbe"]["grpc"]["service"],
                         "geodesic.v1.GeodesicService")

    def test_grace_period_outlasts_the_drain(self):
        drain = float(self.flags["--drain-seconds"])
        self.assertGreater(self.pod["terminationGracePeriodSeconds"], drain)

    def test_memory_limit_is_above_the_cache_budgets(self):
        budgets = (server_bytes(self.flags["--cache-bytes"]) +
                   server_bytes(self.flags["--reference-cache-bytes"]))
        resources = self.server["resources"]
        self.assertGreater(kubernetes_bytes(resources["limits"]["memory"]), budgets)
        self.assertGreater(kubernetes_bytes(resources["requests"]["memory"]), budgets)

    def test_store_is_the_volume_and_the_user_is_the_images(self):
        mounts = {m["name"]: m["mountPath"] for m in self.server["volumeMounts"]}
        claims = [c["metadata"]["name"] for c in self.statefulset["spec"]["volumeClaimTemplates"]]
        self.assertEqual(len(claims), 1)
        self.assertEqual(mounts[claims[0]], self.flags["--store"])
        dockerfile = (ROOT / "docker" / "Dockerfile").read_text()
        uid = int(re.search(r"useradd [^\n]*--uid (\d+)", dockerfile).group(1))
        self.assertEqual(self.pod["securityContext"]["runAsUser"], uid)
        self.assertIn(self.flags["--store"], dockerfile, "the image's store directory")

    def test_envoy_hashes_on_the_clients_mesh_id_header(self):
        header = re.search(r'kMeshIdMetadataKey\[\] = "([^"]+)"',
                           (ROOT / "client" / "geodesic_client.h").read_text()).group(1)
        [listener] = self.envoy["static_resources"]["listeners"]
        manager = listener["filter_chains"][0]["filters"][0]["typed_config"]
        [host] = manager["route_config"]["virtual_hosts"]
        [route] = host["routes"]
        self.assertEqual(route["route"]["timeout"], "0s")
        self.assertEqual(route["route"]["hash_policy"], [{"header": {"header_name": header}}])
        [cluster] = self.envoy["static_resources"]["clusters"]
        self.assertEqual(route["route"]["cluster"], cluster["name"])
        self.assertEqual(cluster["lb_policy"], "RING_HASH")
        self.assertTrue(
            cluster["common_lb_config"]["consistent_hashing_lb_config"]["use_hostname_for_hashing"])
        self.assertIn("http2_protocol_options", json.dumps(cluster))
        [check] = cluster["health_checks"]
        self.assertEqual(check["grpc_health_check"]["service_name"],
                         "geodesic.v1.GeodesicService")

    def test_envoy_lists_every_replica_by_its_stable_name(self):
        [cluster] = self.envoy["static_resources"]["clusters"]
        endpoints = [e["endpoint"] for group in cluster["load_assignment"]["endpoints"]
                     for e in group["lb_endpoints"]]
        name = self.statefulset["metadata"]["name"]
        service = self.statefulset["spec"]["serviceName"]
        namespace = self.statefulset["metadata"]["namespace"]
        replicas = self.statefulset["spec"]["replicas"]
        self.assertEqual(len(endpoints), replicas)
        for i, endpoint in enumerate(endpoints):
            self.assertEqual(endpoint["hostname"], f"{name}-{i}")
            address = endpoint["address"]["socket_address"]
            self.assertEqual(address["address"], f"{name}-{i}.{service}.{namespace}.svc.cluster.local")
            self.assertEqual(address["port_value"], self.ports["grpc"])

    def test_envoy_deployment_and_service_agree(self):
        deployment = self.get("Deployment", "envoy")
        pod = deployment["spec"]["template"]["spec"]
        [container] = pod["containers"]
        ports = {p["name"]: p["containerPort"] for p in container["ports"]}
        [listener] = self.envoy["static_resources"]["listeners"]
        self.assertEqual(listener["address"]["socket_address"]["port_value"], ports["grpc"])
        self.assertEqual(self.envoy["admin"]["address"]["socket_address"]["port_value"],
                         ports["admin"])
        for probe in ("readinessProbe", "livenessProbe"):
            self.assertEqual(container[probe]["httpGet"]["port"], ports["admin"])
        config_path = container["args"][container["args"].index("--config-path") + 1]
        mounts = {m["name"]: m["mountPath"] for m in container["volumeMounts"]}
        volumes = {v["name"]: v for v in pod["volumes"]}
        [(volume, mount_path)] = mounts.items()
        self.assertEqual(volumes[volume]["configMap"]["name"], "envoy-config")
        self.assertEqual(config_path, f"{mount_path}/envoy.yaml")
        service = self.get("Service", "geodesic")
        labels = deployment["spec"]["template"]["metadata"]["labels"]
        for key, value in service["spec"]["selector"].items():
            self.assertEqual(labels.get(key), value)
        [port] = service["spec"]["ports"]
        self.assertEqual(ports[port["targetPort"]], port["port"])


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit("usage: k8s_manifests_test.py GEODESIC_SERVER")
    SERVER = sys.argv.pop(1)
    unittest.main(verbosity=1)
