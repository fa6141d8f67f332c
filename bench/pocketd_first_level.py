#!/usr/bin/python3
# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""pocketd_first_level: time to the first streamed level through pocketd
(issue 7's target: at most 20% of the job on Fig. 10 at h = 0.25).

Starts one pocketd on 127.0.0.1:0 (the port read from its --port-file), then
runs `pocket generate --server` --repeats times on the same input, one job at
a time, timestamping each JSON line (one per streamed event; the CLI flushes
every line) as it arrives on the pipe. Per job it reports, in seconds:

  first_level   from the `accepted` event to the first `level` event
  job           from the `accepted` event to the `summary` event
  share         first_level / job
  server_total  the summary's own total_seconds (pocketd's clock)
  server_initialize  the summary's initialize_seconds (the grid arrays'
                set-up and the seeding)

`accepted` is the server's first event, so the CLI's start-up and the
connection are left out of both. The first job of a fresh pocketd is
reported separately (`cold`) from the median of the others (`warm`).
Prints one JSON object. Loopback only; bounded waits.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def run_job(pocket, port, args):
    cmd = [pocket, "generate", "--input", args.input, "--server", f"127.0.0.1:{port}",
           "--grid", repr(args.h), "--scheme", args.scheme, "--output", "/dev/stdout"]
    t = {}
    with subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) as p:
        for line in p.stdout:
            now = time.monotonic()
            if not line.startswith("{"):
                continue
            event = json.loads(line)
            for kind in ("accepted", "level", "summary"):
                if kind in event and kind not in t:
                    t[kind] = now
                    if kind == "summary":
                        t["server_total"] = event["summary"].get("totalSeconds", 0.0)
                        t["server_initialize"] = event["summary"].get("initializeSeconds", 0.0)
        err = p.stderr.read()
        if p.wait(timeout=args.timeout) != 0 or not {"accepted", "level", "summary"} <= t.keys():
            sys.exit(f"pocketd_first_level: job failed: {err.strip()}")
    first = t["level"] - t["accepted"]
    job = t["summary"] - t["accepted"]
    return {"first_level": first, "job": job, "share": first / job,
            "server_total": t["server_total"], "server_initialize": t["server_initialize"]}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--pocketd", required=True)
    p.add_argument("--pocket", required=True)
    p.add_argument("--input", default=os.path.join(HERE, "..", "examples",
                                                   "fig10_two_islands.json"))
    p.add_argument("--h", type=float, default=0.25)
    p.add_argument("--scheme", default="exact")
    p.add_argument("--repeats", type=int, default=6)
    p.add_argument("--timeout", type=float, default=120.0)
    p.add_argument("--pocketd-arg", action="append", default=[],
                   help="one more pocketd flag (repeatable), e.g. --pocketd-arg=--retain-march-memory=0")
    args = p.parse_args()

    with tempfile.TemporaryDirectory() as scratch:
        port_file = os.path.join(scratch, "port")
        server = subprocess.Popen([args.pocketd, "--listen=127.0.0.1:0", f"--port-file={port_file}",
                                   "--workers=1", "--max-grid-nodes=16777216",
                                   *args.pocketd_arg],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            port = None
            for _ in range(200):  # at most 20 s for pocketd to listen
                if os.path.exists(port_file):
                    text = open(port_file).read().strip()
                    if text:
                        port = int(text)
                        break
                if server.poll() is not None:
                    sys.exit("pocketd_first_level: pocketd exited before listening")
                time.sleep(0.1)
            if port is None:
                sys.exit("pocketd_first_level: pocketd did not write its port file")
            jobs = [run_job(args.pocket, port, args) for _ in range(args.repeats)]
        finally:
            server.terminate()
            server.wait(timeout=30)
    warm = jobs[1:] or jobs
    out = {"program": "pocketd_first_level", "h": args.h, "scheme": args.scheme,
           "pocketd_args": args.pocketd_arg,
           "repeats": len(jobs), "load_average": os.getloadavg(), "cold": jobs[0],
           "warm": {k: statistics.median(j[k] for j in warm) for k in jobs[0]},
           "runs": jobs}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
