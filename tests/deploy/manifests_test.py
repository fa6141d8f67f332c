#!/usr/bin/python3
# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""manifests_test: docker/Dockerfile, docker/compose.yaml and docker/k8s/ agree
with each other and with pocketd.

Everything pocketd-specific comes from the binaries under test, not from a
second copy here: the flags and their defaults from `pocketd --help`, the
validity of the manifests' arguments from pocketd's own parser (`pocketd ARGS
--help` exits 2 on a bad flag), the health service names from a pocketd started
with the Deployment's arguments and asked with `pocket health --service`.
Talks to loopback only.

Usage: manifests_test.py --pocketd PATH --pocket PATH --source-dir REPO
"""

import argparse
import json
import os
import re
import shlex
import signal
import subprocess
import sys
import tempfile
import time
import unittest

import yaml

ARGS = None

# Measured by docker/measure-memory.sh (Release build, peak RSS of pocketd
# running one job, least-squares over 65 k .. 16 M nodes, two pockets): the
# process without a job, and the bytes per grid node of the most demanding
# scheme (SCHEME_EXACT; axis and multi_stencil take about 10). Two concurrent
# jobs were measured to add up (577 MB for two 16 M-node exact jobs).
MEASURED_PROCESS_MIB = 20
MEASURED_EXACT_BYTES_PER_NODE = 18
# Requests waiting for a validation thread (ServerOptions::validation_queue,
# not a flag): each may hold up to --max-request-bytes.
VALIDATION_QUEUE = 64


def read(path):
    with open(path) as f:
        return f.read()


def run(cmd, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=60, **kw)


def pocketd_help():
    """Flag name -> default (a string; None when --help states none)."""
    out = run([ARGS.pocketd, "--help"])
    assert out.returncode == 0, out.stderr
    flags = {}
    for m in re.finditer(r"^  --([a-z-]+)(?:=\S+)?\n      (.*)$", out.stdout, re.M):
        d = re.search(r"Default:? ([^\s;:]+)", m.group(2))
        flags[m.group(1)] = d.group(1) if d else None
    return flags


def flag_values(args):
    """--name=value / --name value arguments -> {name: value} (the last wins,
    as in pocketd)."""
    values = {}
    i = 0
    while i < len(args):
        a = args[i]
        assert a.startswith("--"), f"not a flag: {a}"
        if "=" in a:
            name, value = a[2:].split("=", 1)
        else:
            name, value = a[2:], args[i + 1]
            i += 1
        values[name] = value
        i += 1
    return values


def parse_seconds(text):
    """A compose duration ("40s", "1m30s") or a number, in seconds."""
    if isinstance(text, (int, float)):
        return float(text)
    total = 0.0
    for number, unit in re.findall(r"([\d.]+)(ms|h|m|s)", text):
        total += float(number) * {"h": 3600, "m": 60, "s": 1, "ms": 0.001}[unit]
    return total


def quantity_bytes(q):
    """A Kubernetes memory quantity ("1Gi", "512Mi", "1G") in bytes."""
    m = re.fullmatch(r"(\d+)(Ki|Mi|Gi|Ti|k|M|G|T)?", str(q))
    assert m, f"unsupported quantity {q}"
    unit = {None: 1, "Ki": 1 << 10, "Mi": 1 << 20, "Gi": 1 << 30, "Ti": 1 << 40,
            "k": 10**3, "M": 10**6, "G": 10**9, "T": 10**12}[m.group(2)]
    return int(m.group(1)) * unit


def quantity_cpus(q):
    s = str(q)
    return float(s[:-1]) / 1000 if s.endswith("m") else float(s)


class Dockerfile:
    """The instructions of docker/Dockerfile that the deployment relies on."""

    def __init__(self, path):
        text = read(path).replace("\\\n", " ")
        lines = [l.strip() for l in text.splitlines() if l.strip() and not l.lstrip().startswith("#")]
        self.froms = [l.split()[1] for l in lines if l.upper().startswith("FROM ")]
        self.global_args = {}
        for l in lines:
            if l.upper().startswith("FROM "):
                break
            if l.upper().startswith("ARG "):
                k, _, v = l[4:].strip().partition("=")
                self.global_args[k] = v
        # The runtime stage is the last one.
        last = max(i for i, l in enumerate(lines) if l.upper().startswith("FROM "))
        runtime = lines[last:]
        self.expose = [p for l in runtime if l.upper().startswith("EXPOSE ") for p in l.split()[1:]]
        self.user = [l.split()[1] for l in runtime if l.upper().startswith("USER ")][-1]
        self.entrypoint = json.loads([l[len("ENTRYPOINT"):] for l in runtime
                                      if l.upper().startswith("ENTRYPOINT ")][-1])
        hc = [l for l in runtime if l.upper().startswith("HEALTHCHECK ")][-1]
        self.healthcheck = json.loads(hc[hc.index("CMD") + 3:])


class PocketdProcess:
    """pocketd with the given arguments on a free loopback port."""

    def __init__(self, args):
        self.dir = tempfile.TemporaryDirectory()
        port_file = os.path.join(self.dir.name, "port")
        self.log = open(os.path.join(self.dir.name, "log"), "w+")
        self.proc = subprocess.Popen(
            [ARGS.pocketd] + args + ["--listen=127.0.0.1:0", f"--port-file={port_file}"],
            stdout=self.log, stderr=self.log)
        for _ in range(200):  # 20 s at most
            if os.path.exists(port_file):
                self.address = "127.0.0.1:" + read(port_file).strip()
                return
            if self.proc.poll() is not None:
                break
            time.sleep(0.1)
        self.proc.kill()
        self.log.seek(0)
        raise AssertionError("pocketd did not start: " + self.log.read())

    def stop(self):
        """SIGTERM; returns the exit status."""
        self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout=60)
        finally:
            if self.proc.poll() is None:
                self.proc.kill()
            self.log.close()
            self.dir.cleanup()


class ManifestsTest(unittest.TestCase):

    @classmethod
    def setUpClass(cls):
        src = ARGS.source_dir
        cls.flags = pocketd_help()
        cls.dockerfile = Dockerfile(os.path.join(src, "docker", "Dockerfile"))
        cls.compose = yaml.safe_load(read(os.path.join(src, "docker", "compose.yaml")))
        cls.k8s_dir = os.path.join(src, "docker", "k8s")
        cls.docs = {}
        for name in sorted(os.listdir(cls.k8s_dir)):
            if name.endswith((".yaml", ".yml")):
                for doc in yaml.safe_load_all(read(os.path.join(cls.k8s_dir, name))):
                    if doc is not None:
                        cls.docs[(doc["kind"], doc.get("metadata", {}).get("name"))] = (name, doc)
        cls.deployment = cls.only("Deployment")
        cls.service = cls.only("Service")
        cls.hpa = cls.only("HorizontalPodAutoscaler")
        cls.pod = cls.deployment["spec"]["template"]["spec"]
        cls.container = cls.pod["containers"][0]
        cls.port = int(cls.dockerfile.entrypoint[cls.dockerfile.entrypoint.index("--listen") + 1]
                       .rsplit(":", 1)[1])

    @classmethod
    def only(cls, kind):
        found = [doc for (k, _), (_, doc) in cls.docs.items() if k == kind]
        assert len(found) == 1, f"expected one {kind} in docker/k8s, found {len(found)}"
        return found[0]

    def effective(self, args, flag):
        """The value pocketd uses for `flag` given `args`: theirs, or --help's default."""
        return flag_values(args).get(flag, self.flags[flag])

    def assert_pocketd_accepts(self, args):
        out = run([ARGS.pocketd] + args + ["--help"])
        self.assertEqual(out.returncode, 0, f"pocketd refuses {args}: {out.stderr}")

    # -- the image

    def test_help_lists_the_flags_the_manifests_use(self):
        for flag in ("listen", "workers", "queue", "max-grid-nodes", "max-request-bytes", "grace"):
            self.assertIn(flag, self.flags)
        self.assertIsNotNone(self.flags["grace"])
        # And the parser does refuse what it does not know (so the acceptance
        # checks below can fail).
        self.assertEqual(run([ARGS.pocketd, "--no-such-flag=1", "--help"]).returncode, 2)

    def test_dockerfile_ports_user_healthcheck(self):
        d = self.dockerfile
        self.assertEqual(d.global_args.get("BASE"), "debian:bookworm-slim")
        self.assertGreaterEqual(len(d.froms), 2)
        for base in d.froms:
            self.assertEqual(base, "${BASE}")
        self.assertEqual(d.entrypoint[0], "pocketd")
        self.assert_pocketd_accepts(d.entrypoint[1:])
        self.assertEqual(d.entrypoint[1:], ["--listen", f"0.0.0.0:{self.port}"])
        self.assertIn(str(self.port), [p.split("/")[0] for p in d.expose])
        uid = d.user.split(":")[0]
        self.assertTrue(uid.isdigit() and int(uid) != 0, f"USER {d.user}")
        self.assertEqual(d.healthcheck[:2], ["pocket", "health"])
        self.assertEqual(flag_values(d.healthcheck[2:])["server"], f"127.0.0.1:{self.port}")

    # -- Kubernetes

    def test_k8s_documents_parse_and_are_complete(self):
        kinds = sorted(k for k, _ in self.docs)
        self.assertEqual(kinds, ["Deployment", "HorizontalPodAutoscaler", "Kustomization",
                                 "Service"])
        for (kind, name), (file, doc) in self.docs.items():
            self.assertIn("apiVersion", doc, file)
            if kind != "Kustomization":
                self.assertTrue(name, f"{file}: {kind} without a name")
        kustomization = self.only("Kustomization")
        listed = sorted(kustomization["resources"])
        files = sorted({file for (k, _), (file, _) in self.docs.items() if k != "Kustomization"})
        self.assertEqual(listed, files)

    def test_deployment_runs_the_image_as_its_user(self):
        self.assert_pocketd_accepts(self.container["args"])
        uid = int(self.dockerfile.user.split(":")[0])
        sc = self.pod["securityContext"]
        self.assertTrue(sc["runAsNonRoot"])
        self.assertEqual(sc["runAsUser"], uid)
        # The probes use the image's ENTRYPOINT address; the args must not move it.
        self.assertNotIn("listen", flag_values(self.container["args"]))

    def test_ports_and_probes_agree(self):
        ports = self.container["ports"]
        self.assertEqual([p["containerPort"] for p in ports], [self.port])
        port_name = ports[0]["name"]
        for probe in ("readinessProbe", "livenessProbe"):
            grpc_probe = self.container[probe]["grpc"]
            self.assertEqual(grpc_probe["port"], self.port, probe)
        svc = self.service["spec"]
        self.assertEqual(svc["clusterIP"], "None")  # headless
        self.assertEqual(svc["selector"], self.deployment["spec"]["selector"]["matchLabels"])
        labels = self.deployment["spec"]["template"]["metadata"]["labels"]
        for k, v in svc["selector"].items():
            self.assertEqual(labels.get(k), v)
        self.assertEqual([p["port"] for p in svc["ports"]], [self.port])
        self.assertIn(svc["ports"][0]["targetPort"], (port_name, self.port))

    def test_probes_ask_services_pocketd_serves(self):
        server = PocketdProcess(self.container["args"])
        try:
            for probe in ("readinessProbe", "livenessProbe"):
                service = self.container[probe]["grpc"].get("service", "")
                out = run([ARGS.pocket, "health", "--server", server.address, "--service", service,
                           "--timeout", "10"])
                self.assertEqual(out.returncode, 0, f"{probe} service '{service}': {out.stderr}")
            unknown = run([ARGS.pocket, "health", "--server", server.address, "--service",
                           "no.such.Service", "--timeout", "10"])
            self.assertNotEqual(unknown.returncode, 0)
        finally:
            self.assertEqual(server.stop(), 0)

    def test_termination_grace_covers_prestop_and_drain(self):
        grace = float(self.effective(self.container["args"], "grace"))
        pre_stop = self.container["lifecycle"]["preStop"]["exec"]["command"]
        self.assertEqual(pre_stop[0], "sleep")
        pre_stop_seconds = float(pre_stop[1])
        self.assertGreater(pre_stop_seconds, 0)
        # After --grace, cancelled jobs stop within a poll and streams get at
        # least ServerOptions::flush_timeout (2 s): 5 s of margin.
        self.assertGreaterEqual(self.pod["terminationGracePeriodSeconds"],
                                pre_stop_seconds + grace + 5)

    def test_one_replica_fits_its_memory_limit(self):
        args = self.container["args"]
        limits = self.container["resources"]["limits"]
        requests = self.container["resources"]["requests"]
        workers = int(self.effective(args, "workers"))
        # --workers=0 would follow the node's hardware threads, not the pod's CPUs.
        self.assertGreater(workers, 0)
        self.assertLessEqual(workers, quantity_cpus(requests["cpu"]))
        self.assertGreaterEqual(workers, quantity_cpus(requests["cpu"]))
        queue = int(self.effective(args, "queue"))
        nodes = int(self.effective(args, "max-grid-nodes"))
        request_bytes = int(self.effective(args, "max-request-bytes"))
        need = (MEASURED_PROCESS_MIB << 20) + workers * MEASURED_EXACT_BYTES_PER_NODE * nodes + \
            (workers + queue + VALIDATION_QUEUE) * request_bytes
        self.assertLessEqual(need, quantity_bytes(limits["memory"]),
                             f"{need / 2**20:.0f} MiB needed")
        self.assertEqual(quantity_bytes(requests["memory"]), quantity_bytes(limits["memory"]))

    def test_hpa_scales_the_deployment_on_cpu(self):
        spec = self.hpa["spec"]
        target = spec["scaleTargetRef"]
        self.assertEqual((target["apiVersion"], target["kind"], target["name"]),
                         ("apps/v1", "Deployment", self.deployment["metadata"]["name"]))
        self.assertEqual([m["resource"]["name"] for m in spec["metrics"]], ["cpu"])
        self.assertEqual(spec["metrics"][0]["resource"]["target"]["type"], "Utilization")
        self.assertIn("cpu", self.container["resources"]["requests"])
        self.assertLessEqual(spec["minReplicas"], spec["maxReplicas"])

    # -- compose

    def test_compose_server_and_healthcheck(self):
        server = self.compose["services"]["pocketd"]
        self.assert_pocketd_accepts(server["command"])
        self.assertEqual(server["build"]["dockerfile"], "docker/Dockerfile")
        health = server["healthcheck"]["test"]
        self.assertEqual(health[0], "CMD")
        self.assertEqual(health[1:3], ["pocket", "health"])
        self.assertEqual(flag_values(health[3:])["server"], f"127.0.0.1:{self.port}")
        grace = float(self.effective(server["command"], "grace"))
        self.assertGreater(parse_seconds(server["stop_grace_period"]), grace + 5)
        self.assertIn(f":{self.port}", " ".join(server["ports"]))

    def test_compose_example_job_writes_its_outputs(self):
        """The example service's command, run by the host's pocket against a
        pocketd started with the compose server's arguments, with its volumes
        mapped to folders here."""
        server_service = self.compose["services"]["pocketd"]
        example = self.compose["services"]["example"]
        self.assertEqual(example["entrypoint"], ["pocket"])
        self.assertEqual(example["depends_on"]["pocketd"]["condition"], "service_healthy")
        self.assertEqual(example["image"], server_service["image"])
        compose_dir = os.path.join(ARGS.source_dir, "docker")
        with tempfile.TemporaryDirectory() as tmp:
            mapping = {}
            for volume in example["volumes"]:
                source, target = volume.split(":")[:2]
                source = os.path.normpath(os.path.join(compose_dir, source))
                if source.endswith("/out") or source == os.path.join(compose_dir, "out"):
                    source = os.path.join(tmp, "out")  # never write into the tree
                    os.mkdir(source)
                mapping[target] = source
            command = list(example["command"])
            server = PocketdProcess(server_service["command"])
            try:
                for i, arg in enumerate(command):
                    if arg.startswith("--server="):
                        self.assertEqual(arg, f"--server=pocketd:{self.port}")
                        command[i] = f"--server={server.address}"
                    for target, source in mapping.items():
                        command[i] = command[i].replace("=" + target + "/", "=" + source + "/")
                out = run([ARGS.pocket] + command)
                self.assertEqual(out.returncode, 0, f"{shlex.join(command)}: {out.stderr}")
            finally:
                self.assertEqual(server.stop(), 0)
            outputs = sorted(os.listdir(os.path.join(tmp, "out")))
            self.assertEqual(outputs, ["bracket.jsonl", "bracket.nc", "bracket.svg"])
            lines = read(os.path.join(tmp, "out", "bracket.jsonl")).splitlines()
            self.assertGreater(sum(1 for l in lines if '"level"' in l), 0)
            self.assertIn('"summary"', lines[-1])


if __name__ == "__main__":
    parser = argparse.ArgumentParser()
    parser.add_argument("--pocketd", required=True)
    parser.add_argument("--pocket", required=True)
    parser.add_argument("--source-dir", required=True)
    ARGS, rest = parser.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
