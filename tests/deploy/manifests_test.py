#!/usr/bin/python3
# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""manifests_test: docker/Dockerfile, docker/compose.yaml and docker/k8s/ agree
with each other and with pocketd.

Security and observability (issue 25): every file a pocketd flag or a probe
names (--tls-cert, --tls-key, --tls-client-ca, --auth-tokens, --tls-ca) lies
in a mounted volume (k8s: a Secret volume listing that key), every port
pocketd listens on (gRPC, --metrics-listen) is declared (containerPort,
EXPOSE, compose ports, the scrape annotations, the NetworkPolicy, which
admits exactly those). Then it is run: docker/make-dev-certs.sh makes the
files, pocketd runs with the manifests' arguments mapped onto them, the
probes and the compose example job run against it over TLS with the token,
a call without the token is refused, and /metrics is scraped.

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
import shutil
import urllib.request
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


# The flags that name a file pocketd reads.
PATH_FLAGS = ("tls-cert", "tls-key", "tls-client-ca", "auth-tokens")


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
        # Stage name -> its instructions.
        self.stages = {}
        name = None
        for l in lines:
            if l.upper().startswith("FROM "):
                words = l.split()
                name = words[3] if len(words) >= 4 and words[2].upper() == "AS" else None
                if name:
                    self.stages[name] = []
            elif name:
                self.stages[name].append(l)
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


def remap(args, mapping):
    """`args` with every path under a mapping key (a mount target) moved to
    its value (a directory here): "/certs/x", "--f=/certs/x"."""
    out = []
    for a in args:
        for target, source in mapping.items():
            if a.startswith(target + "/"):
                a = source + a[len(target):]
            a = a.replace("=" + target + "/", "=" + source + "/")
        out.append(a)
    return out


def under(path, mounts):
    """The mount target (of `mounts`) that holds `path`, or None."""
    for target in mounts:
        if path.startswith(target.rstrip("/") + "/"):
            return target
    return None


def make_dev_certs(directory):
    """docker/make-dev-certs.sh DIR (what compose's certs service runs)."""
    out = run(["/bin/sh", os.path.join(ARGS.source_dir, "docker", "make-dev-certs.sh"), directory])
    assert out.returncode == 0, out.stderr
    for name in ("ca.pem", "server.pem", "server.key", "tokens", "client.token"):
        assert os.path.getsize(os.path.join(directory, name)) > 0, name


def scrape(port):
    """GET /metrics -> {sample name with labels: value} (the text format's lines)."""
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/metrics", timeout=10) as r:
        assert r.status == 200, r.status
        text = r.read().decode()
    samples = {}
    for line in text.splitlines():
        if line and not line.startswith("#"):
            name, value = line.rsplit(" ", 1)
            samples[name] = float(value)
    return samples


class PocketdProcess:
    """pocketd with the given arguments on a free loopback port (and, when
    they have --metrics-listen, its metrics on another)."""

    def __init__(self, args):
        self.dir = tempfile.TemporaryDirectory()
        port_file = os.path.join(self.dir.name, "port")
        self.log = open(os.path.join(self.dir.name, "log"), "w+")
        self.metrics_port = None
        metrics = any(a.startswith("--metrics-listen") for a in args)
        args = [("--metrics-listen=127.0.0.1:0" if a.startswith("--metrics-listen") else a) for a in args]
        self.proc = subprocess.Popen(
            [ARGS.pocketd] + args + ["--listen=127.0.0.1:0", f"--port-file={port_file}"],
            stdout=self.log, stderr=self.log)
        for _ in range(200):  # 20 s at most
            if os.path.exists(port_file):
                self.address = "127.0.0.1:" + read(port_file).strip()
                self.port = int(self.address.rsplit(":", 1)[1])
                if metrics:
                    m = re.search(r"metrics on http://127\.0\.0\.1:(\d+)/metrics", read(self.log.name))
                    assert m, read(self.log.name)
                    self.metrics_port = int(m.group(1))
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
        cls.policy = cls.only("NetworkPolicy")
        cls.args = flag_values(cls.container["args"])
        cls.metrics_port = int(cls.args["metrics-listen"].rsplit(":", 1)[1])
        cls.mounts = {m["mountPath"]: m for m in cls.container.get("volumeMounts", [])}
        cls.volumes = {v["name"]: v for v in cls.pod.get("volumes", [])}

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
        self.assertIn(str(self.metrics_port), [p.split("/")[0] for p in d.expose])
        # The certs stage compose builds runs the certificate script.
        self.assertIn("certs", d.stages)
        self.assertIn("make-dev-certs.sh", " ".join(d.stages["certs"]))
        uid = d.user.split(":")[0]
        self.assertTrue(uid.isdigit() and int(uid) != 0, f"USER {d.user}")
        self.assertEqual(d.healthcheck[:2], ["pocket", "health"])
        self.assertEqual(flag_values(d.healthcheck[2:])["server"], f"127.0.0.1:{self.port}")

    # -- Kubernetes

    def test_k8s_documents_parse_and_are_complete(self):
        kinds = sorted(k for k, _ in self.docs)
        self.assertEqual(kinds, ["Deployment", "HorizontalPodAutoscaler", "Kustomization",
                                 "NetworkPolicy", "Service"])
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

    def probe_command(self, probe):
        """The exec probe's command: `pocket health` over TLS to the pod's own port."""
        command = self.container[probe]["exec"]["command"]
        self.assertEqual(command[:2], ["pocket", "health"], probe)
        values = flag_values(command[2:])
        self.assertEqual(values["server"], f"127.0.0.1:{self.port}", probe)
        self.assertIn("tls-ca", values, f"{probe}: pocketd serves TLS")
        self.assertLess(float(values["timeout"]), self.container[probe]["timeoutSeconds"], probe)
        return command

    def secret_file(self, path):
        """The (secret name, key) a mounted path comes from; fails when no
        Secret volume mount lists it."""
        target = under(path, self.mounts)
        self.assertIsNotNone(target, f"{path} is in no volumeMount")
        mount = self.mounts[target]
        self.assertTrue(mount.get("readOnly"), target)
        volume = self.volumes[mount["name"]]
        secret = volume["secret"]
        relative = path[len(target.rstrip("/")) + 1:]
        keys = {item["path"]: item["key"] for item in secret["items"]}
        self.assertIn(relative, keys, f"{path}: the Secret volume {mount['name']} lists no {relative}")
        # Readable by the pod's group only (fsGroup), not by others.
        self.assertEqual(secret["defaultMode"] & 0o007, 0, oct(secret["defaultMode"]))
        self.assertEqual(self.pod["securityContext"]["fsGroup"], self.pod["securityContext"]["runAsGroup"])
        return secret["secretName"], keys[relative]

    def test_ports_and_probes_agree(self):
        ports = self.container["ports"]
        self.assertEqual(sorted(p["containerPort"] for p in ports), sorted([self.port, self.metrics_port]))
        by_name = {p["name"]: p["containerPort"] for p in ports}
        self.assertEqual(by_name["grpc"], self.port)
        self.assertEqual(by_name["metrics"], self.metrics_port)
        for probe in ("readinessProbe", "livenessProbe"):
            self.probe_command(probe)
        svc = self.service["spec"]
        self.assertEqual(svc["clusterIP"], "None")  # headless
        self.assertEqual(svc["selector"], self.deployment["spec"]["selector"]["matchLabels"])
        labels = self.deployment["spec"]["template"]["metadata"]["labels"]
        for k, v in svc["selector"].items():
            self.assertEqual(labels.get(k), v)
        self.assertEqual(sorted(p["port"] for p in svc["ports"]), sorted([self.port, self.metrics_port]))
        for p in svc["ports"]:
            target = p["targetPort"]
            self.assertEqual(by_name.get(target, target), p["port"], p)

    def test_metrics_port_and_scrape_annotations(self):
        self.assertEqual(self.args["metrics-listen"], f"0.0.0.0:{self.metrics_port}")
        annotations = self.deployment["spec"]["template"]["metadata"]["annotations"]
        self.assertEqual(annotations["prometheus.io/scrape"], "true")
        self.assertEqual(int(annotations["prometheus.io/port"]), self.metrics_port)
        self.assertEqual(annotations["prometheus.io/path"], "/metrics")

    def test_tls_and_tokens_come_from_secrets(self):
        secrets = {}
        for flag in ("tls-cert", "tls-key", "auth-tokens"):
            self.assertIn(flag, self.args, f"the Deployment runs pocketd without --{flag}")
        for flag in PATH_FLAGS:
            if flag in self.args:
                secrets[flag] = self.secret_file(self.args[flag])
        for probe in ("readinessProbe", "livenessProbe"):
            secrets[probe] = self.secret_file(flag_values(self.probe_command(probe)[2:])["tls-ca"])
        # The certificate, its key and the CA the probes trust from one Secret,
        # the tokens from another.
        self.assertEqual(secrets["tls-cert"][0], secrets["tls-key"][0])
        self.assertEqual(secrets["readinessProbe"][0], secrets["tls-cert"][0])
        self.assertNotEqual(secrets["auth-tokens"][0], secrets["tls-cert"][0])
        self.assertEqual(secrets["tls-cert"][1], "tls.crt")
        self.assertEqual(secrets["tls-key"][1], "tls.key")
        # Health stays open to the probes.
        self.assertNotIn("auth-health", self.args)

    def test_network_policy_admits_only_grpc_and_metrics(self):
        spec = self.policy["spec"]
        self.assertEqual(spec["podSelector"]["matchLabels"],
                         self.deployment["spec"]["selector"]["matchLabels"])
        self.assertEqual(spec["policyTypes"], ["Ingress"])
        by_name = {p["name"]: p["containerPort"] for p in self.container["ports"]}
        admitted = []
        for rule in spec["ingress"]:
            self.assertIn("ports", rule, "a rule without ports admits every port")
            for p in rule["ports"]:
                self.assertEqual(p.get("protocol", "TCP"), "TCP")
                self.assertNotIn("endPort", p)
                admitted.append(by_name.get(p["port"], p["port"]))
        self.assertEqual(sorted(admitted), sorted([self.port, self.metrics_port]))

    def k8s_files(self, tmp):
        """The Secrets' files made here (make-dev-certs.sh: its server
        certificate names localhost, as the probes need), by mount target."""
        made = os.path.join(tmp, "made")
        make_dev_certs(made)
        source = {"tls.crt": "server.pem", "tls.key": "server.key", "ca.crt": "ca.pem", "tokens": "tokens"}
        mapping = {}
        for target, mount in self.mounts.items():
            directory = os.path.join(tmp, mount["name"])
            os.makedirs(directory)
            for item in self.volumes[mount["name"]]["secret"]["items"]:
                shutil.copy(os.path.join(made, source[item["key"]]), os.path.join(directory, item["path"]))
            mapping[target] = directory
        return made, mapping

    def test_probes_ask_services_pocketd_serves(self):
        with tempfile.TemporaryDirectory() as tmp:
            made, mapping = self.k8s_files(tmp)
            server = PocketdProcess(remap(self.container["args"], mapping))
            try:
                for probe in ("readinessProbe", "livenessProbe"):
                    command = remap(self.probe_command(probe), mapping)
                    command[command.index("--server") + 1] = server.address
                    out = run([ARGS.pocket] + command[1:])
                    self.assertEqual(out.returncode, 0, f"{probe} {command}: {out.stderr}")
                    unknown = command + ["--service", "no.such.Service"]
                    self.assertNotEqual(run([ARGS.pocket] + unknown[1:]).returncode, 0)
                tls = ["--server", server.address, "--tls-ca", os.path.join(made, "ca.pem"),
                       "--tls-server-name", "localhost", "--retries", "0"]
                refused = run([ARGS.pocket, "info"] + tls)
                self.assertEqual(refused.returncode, 1, refused.stderr)
                self.assertIn("UNAUTHENTICATED", refused.stderr)
                info = run([ARGS.pocket, "info", "--token-file", os.path.join(made, "client.token")] + tls)
                self.assertEqual(info.returncode, 0, info.stderr)
                plain = run([ARGS.pocket, "info", "--server", server.address, "--retries", "0",
                             "--token-file", os.path.join(made, "client.token")])
                self.assertNotEqual(plain.returncode, 0, "pocketd answered plaintext")
                m = scrape(server.metrics_port)
                self.assertEqual(m['pocketing_refusals_total{reason="unauthenticated"}'], 1)
                self.assertIn("pocketing_streamed_bytes_total", m)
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

    def compose_mounts(self, service):
        """A compose service's volume targets -> (source, read-only)."""
        mounts = {}
        for volume in self.compose["services"][service].get("volumes", []):
            parts = volume.split(":")
            mounts[parts[1]] = (parts[0], parts[2:] == ["ro"])
        return mounts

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

    def test_compose_files_are_mounted_and_ports_published(self):
        services = self.compose["services"]
        server = services["pocketd"]
        values = flag_values(server["command"])
        mounts = self.compose_mounts("pocketd")
        for flag in ("tls-cert", "tls-key", "auth-tokens"):
            self.assertIn(flag, values, f"compose runs pocketd without --{flag}")
        paths = [values[f] for f in PATH_FLAGS if f in values]
        paths.append(flag_values(server["healthcheck"]["test"][3:])["tls-ca"])
        example = flag_values(services["example"]["command"][1:])
        for flag in ("tls-ca", "token-file"):
            self.assertIn(flag, example, f"the example job has no --{flag}")
        for path in paths:
            target = under(path, mounts)
            self.assertIsNotNone(target, f"{path} is in no volume of pocketd")
            self.assertTrue(mounts[target][1], f"{target} is not read-only")
        example_mounts = self.compose_mounts("example")
        for flag in ("tls-ca", "token-file"):
            target = under(example[flag], example_mounts)
            self.assertIsNotNone(target, f"{example[flag]} is in no volume of example")
            self.assertEqual(example_mounts[target][0], mounts[under(paths[0], mounts)][0])
        # The certs service writes that volume (a named one: nothing in the tree).
        certs = services["certs"]
        volume = mounts[under(paths[0], mounts)][0]
        self.assertIn(volume, self.compose["volumes"])
        certs_mounts = self.compose_mounts("certs")
        self.assertEqual([t for t, (src, ro) in certs_mounts.items() if src == volume and not ro],
                         [certs["command"][0]])
        self.assertEqual(certs["build"]["target"], "certs")
        self.assertEqual(server["depends_on"]["certs"]["condition"], "service_completed_successfully")
        # Every listening port published, on loopback.
        published = {}
        for p in server["ports"]:
            host_ip, host_port, container_port = p.split(":")
            self.assertEqual(host_ip, "127.0.0.1")
            published[int(container_port)] = int(host_port)
        metrics = int(values["metrics-listen"].rsplit(":", 1)[1])
        self.assertEqual(values["metrics-listen"], f"0.0.0.0:{metrics}")
        self.assertEqual(sorted(published), sorted([self.port, metrics]))
        self.assertIn(str(metrics), [p.split("/")[0] for p in self.dockerfile.expose])

    def test_compose_example_job_writes_its_outputs(self):
        """The certs service's script, then the example service's command, run
        by the host's pocket against a pocketd started with the compose
        server's arguments, with their volumes mapped to folders here."""
        server_service = self.compose["services"]["pocketd"]
        example = self.compose["services"]["example"]
        self.assertEqual(example["entrypoint"], ["pocket"])
        self.assertEqual(example["depends_on"]["pocketd"]["condition"], "service_healthy")
        self.assertEqual(example["image"], server_service["image"])
        compose_dir = os.path.join(ARGS.source_dir, "docker")
        with tempfile.TemporaryDirectory() as tmp:
            named = {}
            for name in self.compose.get("volumes", {}):
                named[name] = os.path.join(tmp, "volume-" + name)
            certs_target = self.compose["services"]["certs"]["command"][0]
            make_dev_certs(named[self.compose_mounts("certs")[certs_target][0]])
            mapping = {}
            for volume in example["volumes"]:
                source, target = volume.split(":")[:2]
                if source in named:
                    source = named[source]
                else:
                    source = os.path.normpath(os.path.join(compose_dir, source))
                if source.endswith("/out") or source == os.path.join(compose_dir, "out"):
                    source = os.path.join(tmp, "out")  # never write into the tree
                    os.mkdir(source)
                mapping[target] = source
            server_mapping = {t: named[src] for t, (src, _) in self.compose_mounts("pocketd").items()}
            command = remap(list(example["command"]), mapping)
            server = PocketdProcess(remap(server_service["command"], server_mapping))
            try:
                health = remap(server_service["healthcheck"]["test"][1:], server_mapping)
                health[health.index("--server") + 1] = server.address
                out = run([ARGS.pocket] + health[1:])
                self.assertEqual(out.returncode, 0, f"healthcheck {health}: {out.stderr}")
                for i, arg in enumerate(command):
                    if arg.startswith("--server="):
                        self.assertEqual(arg, f"--server=pocketd:{self.port}")
                        # The certificate must name the service: dial it by that name.
                        command[i] = f"--server={server.address}"
                        command.insert(i + 1, "--tls-server-name=pocketd")
                        break
                out = run([ARGS.pocket] + command)
                self.assertEqual(out.returncode, 0, f"{shlex.join(command)}: {out.stderr}")
                refused_out = os.path.join(tmp, "refused")
                os.mkdir(refused_out)
                no_token = [a.replace(mapping["/out"], refused_out) for a in command
                            if not a.startswith("--token-file")] + ["--retries=0"]
                refused = run([ARGS.pocket] + no_token)
                self.assertEqual(refused.returncode, 1, refused.stderr)
                self.assertIn("UNAUTHENTICATED", refused.stderr)
                m = scrape(server.metrics_port)
                self.assertEqual(m['pocketing_jobs_total{outcome="completed"}'], 1)
                self.assertEqual(m['pocketing_client_jobs_total{client="example",outcome="completed"}'], 1)
                self.assertEqual(m['pocketing_refusals_total{reason="unauthenticated"}'], 1)
                self.assertGreater(m["pocketing_streamed_bytes_total"], 0)
                log_lines = read(server.log.name).splitlines()
                self.assertTrue(log_lines and all(json.loads(l) for l in log_lines), "not JSON lines")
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
