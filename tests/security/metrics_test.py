#!/usr/bin/env python3
# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""pocketd --metrics-listen scraped over HTTP and parsed with the Prometheus
client's own parser (Debian's python3-prometheus-client): the counters agree
with the jobs this test ran (with tokens: two jobs of one client through
`pocket`, one call without a token, one invalid request, and one job sent by
python3-grpcio with raw bytes, whose streamed messages' sizes the bytes
counter must equal). pocketd logs with --log-format json: every line is
parsed with Python's json module, the job start and end lines are checked
field by field against the jobs, and the token appears nowhere.

Usage: metrics_test.py POCKETD POCKET SOURCE_DIR. Every wait is bounded; the
temporary directory and pocketd are removed and stopped at the end. Exit 77
(skipped) without prometheus_client, grpcio or protoc."""

import json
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
try:
    import grpc
except ImportError:
    print("SKIPPED: python3-grpcio is not installed (scripts/install-deps.sh)")
    sys.exit(77)
PROTOC = shutil.which("protoc")
if PROTOC is None:
    print("SKIPPED: protoc is not installed (scripts/install-deps.sh)")
    sys.exit(77)

POCKETD, POCKET, SOURCE = sys.argv[1:4]
TOKEN = "metrics-frontend-0123456789"
# A label that JSON must escape: a quote, a backslash, a newline, a tab, a
# control character and non-ASCII text.
RAW_LABEL = 'raw "job" \\ line\nnext\tcol \x01 \u00e9\u2713'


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


def load_pb2(tmp):
    """pocketing_pb2 generated from the proto by protoc, in `tmp`."""
    out = os.path.join(tmp, "pb2")
    os.makedirs(out)
    subprocess.run([PROTOC, f"-I{SOURCE}/proto", f"--python_out={out}", "pocketing/v1/pocketing.proto"],
                   check=True, timeout=60)
    sys.path.insert(0, out)
    from pocketing.v1 import pocketing_pb2  # noqa: E402 (generated just now)
    return pocketing_pb2


def raw_job(address, request_bytes):
    """One GenerateToolpath call with bytes in and bytes out: the serialized
    response messages exactly as pocketd streamed them."""
    with grpc.insecure_channel(address, options=[("grpc.enable_http_proxy", 0)]) as channel:
        call = channel.unary_stream("/pocketing.v1.PocketingService/GenerateToolpath",
                                    request_serializer=None, response_deserializer=None)
        return list(call(request_bytes, metadata=[("authorization", "Bearer " + TOKEN)], timeout=120))


def check_json_log(text, expected_jobs):
    """Every line of `text` is one JSON object; the job start and end events,
    paired by job id, are checked against `expected_jobs`, a list of (label,
    scheme, levels), one per job."""
    starts, ends, rejected = {}, {}, []
    for number, line in enumerate(text.splitlines(), 1):
        record = json.loads(line)  # raises on a line that is not JSON
        assert isinstance(record, dict), (number, line)
        assert re.fullmatch(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z", record["time"]), line
        assert record["level"] in ("info", "warning", "error", "critical", "debug", "trace"), line
        assert record["logger"] == "pocketd", line
        assert ("msg" in record) != ("event" in record), line
        event = record.get("event")
        if event == "job_start":
            starts[record["job"]] = record
        elif event == "job_end":
            ends[record["job"]] = record
        elif event == "job_rejected":
            rejected.append(record)
    assert starts.keys() == ends.keys(), (starts.keys(), ends.keys())
    seen = []
    for job, start in starts.items():
        end = ends[job]
        seen.append((start["label"], start["scheme"], end["levels"]))
        for record in (start, end):
            assert record["client"] == "cam-frontend", record
            assert record["label"] == start["label"] and record["scheme"] == start["scheme"], record
            assert record["grid_width"] == 505 and record["grid_height"] == 505, record
        assert start["grid_nodes"] == 505 * 505 and start["grid_resolution"] == 1, start
        assert start["peer"].startswith("ipv4:127.0.0.1:"), start
        assert end["status"] == "OK" and end["outcome"] == "completed", end
        for key in ("queue_seconds", "init_seconds", "march_seconds", "contour_seconds", "run_seconds"):
            assert isinstance(end[key], (int, float)) and end[key] >= 0, (key, end)
        assert end["run_seconds"] >= end["march_seconds"], end
        assert "message" not in end, end
    assert sorted(seen) == sorted(expected_jobs), (seen, expected_jobs)
    outcomes = sorted(r["outcome"] for r in rejected)
    assert outcomes == ["invalid_argument", "unauthenticated"], rejected
    for r in rejected:
        assert r["status"] in ("INVALID_ARGUMENT", "UNAUTHENTICATED") and r["message"], r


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
                 "--metrics-listen=127.0.0.1:0", f"--auth-tokens={tmp}/tokens", "--log-format=json"],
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

        # The levels pocket received, for the log's check.
        with open(f"{tmp}/out0.jsonl") as f:
            pocket_levels = sum(1 for line in f if "level" in json.loads(line))
        assert pocket_levels == 7, pocket_levels  # Fig. 10: offsets 11, 33, ..., 143

        # One job by raw bytes (scheme axis): the bytes counter must grow by
        # exactly the sizes of the messages received.
        pb2 = load_pb2(tmp)
        from google.protobuf import json_format
        request = json_format.Parse(open(fig10).read(), pb2.GenerateToolpathRequest())
        request.scheme = pb2.SCHEME_AXIS
        request.label = RAW_LABEL
        before_raw = scrape(metrics_port)[("pocketing_streamed_bytes_total", ())]
        messages = raw_job(address, request.SerializeToString())
        events = [pb2.GenerateToolpathResponse.FromString(b) for b in messages]
        assert events[0].HasField("accepted") and events[-1].HasField("summary"), events[-1]
        raw_levels = sum(1 for e in events if e.HasField("level"))
        assert raw_levels == events[-1].summary.level_count > 0, raw_levels
        after_raw = scrape(metrics_port)[("pocketing_streamed_bytes_total", ())]
        assert after_raw - before_raw == sum(len(b) for b in messages), (after_raw, before_raw, len(messages))
        assert before_raw > 0, before_raw  # the two pocket jobs streamed too

        m = scrape(metrics_port)
        expect = {
            ("pocketing_jobs_accepted_total", ()): 3,
            ("pocketing_jobs_total", (("outcome", "completed"),)): 3,
            ("pocketing_jobs_by_scheme_total", (("scheme", "exact"),)): 2,
            ("pocketing_jobs_by_scheme_total", (("scheme", "axis"),)): 1,
            ("pocketing_jobs_by_scheme_total", (("scheme", "multi_stencil"),)): 0,
            ("pocketing_jobs_total", (("outcome", "failed"),)): 0,
            ("pocketing_refusals_total", (("reason", "unauthenticated"),)): 1,
            ("pocketing_refusals_total", (("reason", "invalid_argument"),)): 1,
            ("pocketing_refusals_total", (("reason", "client_limit"),)): 0,
            ("pocketing_client_jobs_total", (("client", "cam-frontend"), ("outcome", "accepted"))): 3,
            ("pocketing_client_jobs_total", (("client", "cam-frontend"), ("outcome", "completed"))): 3,
            ("pocketing_jobs_running", ()): 0,
            ("pocketing_jobs_queued", ()): 0,
            ("pocketing_workers", ()): 2,
        }
        for key, value in expect.items():
            assert m.get(key) == value, f"{key}: {m.get(key)} != {value}"
        for name in ("pocketing_queue_wait_seconds", "pocketing_first_level_seconds", "pocketing_job_seconds",
                     "pocketing_grid_nodes"):
            assert m[(name + "_count", ())] == 3, (name, m.get((name + "_count", ())))
            assert m[(name + "_bucket", (("le", "+Inf"),))] == 3, name
        # Fig. 10 at h = 1: 505 x 505 = 255025 nodes, in the (1e5, 1e6] bucket.
        assert m[("pocketing_grid_nodes_bucket", (("le", "100000"),))] == 0, m
        assert m[("pocketing_grid_nodes_bucket", (("le", "1e+06"),))] == 3, m
        assert m[("pocketing_grid_nodes_sum", ())] == 3 * 255025, m[("pocketing_grid_nodes_sum", ())]
        assert m[("process_resident_memory_bytes", ())] > 1 << 20, m
        assert m[("process_threads", ())] >= 3, m
        text = open(log_path).read()
        assert TOKEN not in text, "the log holds the token"
        check_json_log(text, [("fig10-two-islands", "exact", pocket_levels)] * 2
                       + [(RAW_LABEL, "axis", raw_levels)])

        # Another path is 404; the metrics endpoint is plain HTTP.
        try:
            urllib.request.urlopen(f"http://127.0.0.1:{metrics_port}/other", timeout=10)
            raise AssertionError("/other answered")
        except urllib.error.HTTPError as e:
            assert e.code == 404, e.code

        server.send_signal(signal.SIGTERM)
        code = server.wait(timeout=30)
        assert code == 0, f"pocketd exited {code}"
        for line in open(log_path).read().splitlines():  # the drain's lines too
            json.loads(line)
        print("metrics_test: OK")
        return 0
    finally:
        if server is not None and server.poll() is None:
            server.kill()
            server.wait(timeout=10)
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
