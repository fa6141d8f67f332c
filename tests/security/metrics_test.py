#!/usr/bin/env python3
# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""pocketd --metrics-listen scraped over HTTP and parsed with the Prometheus
client's own parser (Debian's python3-prometheus-client): the counters agree
with the jobs this test ran through `pocket` (with tokens: two jobs of one
client, one call without a token, one invalid request).

Usage: metrics_test.py POCKETD POCKET SOURCE_DIR. Every wait is bounded; the
temporary directory and pocketd are removed and stopped at the end. Exit 77
(skipped) without prometheus_client."""

import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import urllib.request

try:
    from prometheus_client.parser import text_string_to_metric_families
except ImportError:
    print("SKIPPED: python3-prometheus-client is not installed (scripts/install-deps.sh)")
    sys.exit(77)

POCKETD, POCKET, SOURCE = sys.argv[1:4]
TOKEN = "metrics-frontend-0123456789"


def wait_for(predicate, seconds, what):
    give_up = time.monotonic() + seconds
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > give_up:
            raise AssertionError(f"no {what} after {seconds} s")
        time.sleep(0.05)


def scrape(port):
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/metrics", timeout=10) as r:
        assert r.status == 200, r.status
        assert r.headers["Content-Type"].startswith("text/plain; version=0.0.4"), r.headers["Content-Type"]
        text = r.read().decode()
    samples = {}
    for family in text_string_to_metric_families(text):
        for s in family.samples:
            samples[(s.name, tuple(sorted(s.labels.items())))] = s.value
    return samples


def main():
    tmp = tempfile.mkdtemp(prefix="pocketd-metrics-")
    server = None
    try:
        with open(os.path.join(tmp, "tokens"), "w") as f:
            f.write(f"{TOKEN} cam-frontend max_running=2\n")
        with open(os.path.join(tmp, "token"), "w") as f:
            f.write(TOKEN + "\n")
        log_path = os.path.join(tmp, "pocketd.log")
        port_file = os.path.join(tmp, "port")
        with open(log_path, "w") as log:
            server = subprocess.Popen(
                [POCKETD, "--listen=127.0.0.1:0", f"--port-file={port_file}", "--workers=2",
                 "--metrics-listen=127.0.0.1:0", f"--auth-tokens={tmp}/tokens"],
                stdin=subprocess.DEVNULL, stdout=log, stderr=log)
        wait_for(lambda: os.path.exists(port_file) or server.poll() is not None, 20, "port file")
        assert server.poll() is None, open(log_path).read()
        address = "127.0.0.1:" + open(port_file).read().strip()
        metrics_port = wait_for(
            lambda: (re.search(r"metrics on http://127\.0\.0\.1:(\d+)/metrics", open(log_path).read()) or [None, None])[1],
            20, "metrics line in the log")

        before = scrape(metrics_port)
        assert before[("pocketing_jobs_accepted_total", ())] == 0, before

        fig10 = os.path.join(SOURCE, "examples", "fig10_two_islands.json")
        for i in range(2):
            r = subprocess.run([POCKET, "generate", "--input", fig10, "--server", address, "--token-file",
                                f"{tmp}/token", "--output", f"{tmp}/out{i}.jsonl"],
                               capture_output=True, text=True, timeout=120)
            assert r.returncode == 0, r.stderr
        r = subprocess.run([POCKET, "generate", "--input", fig10, "--server", address, "--retries", "0",
                            "--output", f"{tmp}/none.jsonl"], capture_output=True, text=True, timeout=60)
        assert r.returncode == 1 and "token refused" in r.stderr, r.stderr
        r = subprocess.run([POCKET, "generate", "--input", fig10, "--server", address, "--token-file",
                            f"{tmp}/token", "--tool-radius", "-1", "--output", f"{tmp}/bad.jsonl"],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode != 0, r.stderr

        m = scrape(metrics_port)
        expect = {
            ("pocketing_jobs_accepted_total", ()): 2,
            ("pocketing_jobs_total", (("outcome", "completed"),)): 2,
            ("pocketing_jobs_total", (("outcome", "failed"),)): 0,
            ("pocketing_refusals_total", (("reason", "unauthenticated"),)): 1,
            ("pocketing_refusals_total", (("reason", "invalid_argument"),)): 1,
            ("pocketing_refusals_total", (("reason", "client_limit"),)): 0,
            ("pocketing_client_jobs_total", (("client", "cam-frontend"), ("outcome", "accepted"))): 2,
            ("pocketing_client_jobs_total", (("client", "cam-frontend"), ("outcome", "completed"))): 2,
            ("pocketing_jobs_running", ()): 0,
            ("pocketing_jobs_queued", ()): 0,
            ("pocketing_workers", ()): 2,
        }
        for key, value in expect.items():
            assert m.get(key) == value, f"{key}: {m.get(key)} != {value}"
        for name in ("pocketing_queue_wait_seconds", "pocketing_first_level_seconds", "pocketing_job_seconds",
                     "pocketing_grid_nodes"):
            assert m[(name + "_count", ())] == 2, (name, m.get((name + "_count", ())))
            assert m[(name + "_bucket", (("le", "+Inf"),))] == 2, name
        # Fig. 10 at h = 1: 505 x 505 = 255025 nodes, in the (1e5, 1e6] bucket.
        assert m[("pocketing_grid_nodes_bucket", (("le", "100000"),))] == 0, m
        assert m[("pocketing_grid_nodes_bucket", (("le", "1e+06"),))] == 2, m
        assert m[("pocketing_grid_nodes_sum", ())] == 2 * 255025, m[("pocketing_grid_nodes_sum", ())]
        assert m[("process_resident_memory_bytes", ())] > 1 << 20, m
        assert m[("process_threads", ())] >= 3, m
        text = open(log_path).read()
        assert TOKEN not in text, "the log holds the token"

        # Another path is 404; the metrics endpoint is plain HTTP.
        try:
            urllib.request.urlopen(f"http://127.0.0.1:{metrics_port}/other", timeout=10)
            raise AssertionError("/other answered")
        except urllib.error.HTTPError as e:
            assert e.code == 404, e.code

        server.send_signal(signal.SIGTERM)
        code = server.wait(timeout=30)
        assert code == 0, f"pocketd exited {code}"
        print("metrics_test: OK")
        return 0
    finally:
        if server is not None and server.poll() is None:
            server.kill()
            server.wait(timeout=10)
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
