# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""The pocketing Python package against a real pocketd (run by frontend_harness.py).

Needs only the package and Debian's python3-grpcio / python3-protobuf: every
reference value is computed here in closed form (point-to-segment and
point-to-circle distances), independently of the server.
"""

import asyncio
import math
import os
import re
import time
import unittest
import warnings

import grpc

import pocketing
from pocketing import pocketing_pb2 as pb

ADDRESS = os.environ["POCKETING_TEST_ADDRESS"]
SERVER_LOG = os.environ["POCKETING_TEST_SERVER_LOG"]
SOURCE_DIR = os.environ["POCKETING_TEST_SOURCE_DIR"]
VERSION = os.environ["POCKETING_TEST_VERSION"]
FIG10 = os.path.join(SOURCE_DIR, "examples", "fig10_two_islands.json")


def seg_distance(p, a, b):
    ax, ay = a
    bx, by = b
    dx, dy = bx - ax, by - ay
    t = max(0.0, min(1.0, ((p[0] - ax) * dx + (p[1] - ay) * dy) / (dx * dx + dy * dy)))
    return math.hypot(p[0] - ax - t * dx, p[1] - ay - t * dy)


def loop_edges(loop):
    return [((s.line.start.x, s.line.start.y), (s.line.end.x, s.line.end.y)) for s in loop.segments]


def circle_pocket(outer, inner):
    """An annulus about the origin: a full-circle arc boundary and a full-circle arc island."""
    pocket = pb.Pocket()
    pocket.boundary.segments.add().arc.CopyFrom(pb.Arc(radius=outer, start_angle=0, sweep_angle=2 * math.pi))
    pocket.islands.add().segments.add().arc.CopyFrom(
        pb.Arc(radius=inner, start_angle=1.0, sweep_angle=-2 * math.pi))
    return pocket


def wait_for_log(pattern, seconds=20):
    """The first line of pocketd's log matching pattern, waiting at most `seconds`."""
    give_up = time.monotonic() + seconds
    while True:
        with open(SERVER_LOG, errors="replace") as f:
            for line in f:
                if re.search(pattern, line):
                    return line
        if time.monotonic() > give_up:
            return None
        time.sleep(0.05)


# The largest grid the server's default limit (16777216 nodes) allows on
# Fig. 10's 500 x 500 box: a job of about a second or more, long enough to be
# cancelled or to pass a deadline while it runs.
BIG_GRID = 0.125


class ClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.client = pocketing.Client(ADDRESS, timeout=120)
        give_up = time.monotonic() + 20
        while True:
            try:
                if cls.client.health(timeout=2) == "SERVING":
                    break
            except pocketing.PocketingError:
                pass
            if time.monotonic() > give_up:
                raise RuntimeError(f"pocketd at {ADDRESS} not SERVING after 20 s")
            time.sleep(0.1)
        cls.fig10 = pocketing.read_request(FIG10)

    @classmethod
    def tearDownClass(cls):
        cls.client.close()

    def assertServing(self):
        """The server still answers a small job completely after whatever the test did."""
        # (Not stepover 1: its level at offset 4 would lie on the annulus' whole
        # ridge circle, which the exact scheme's certificate takes seconds over.)
        events = list(self.client.generate(circle_pocket(10, 2), tool_radius=1, stepover=1.25, timeout=60))
        self.assertIsInstance(events[-1], pocketing.Summary)
        self.assertEqual(events[-1].level_count, sum(isinstance(e, pocketing.Level) for e in events))

    # --- info, health, version -------------------------------------------------------

    def test_version_follows_server(self):
        self.assertEqual(pocketing.__version__, VERSION)
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # no ServerVersionWarning against our own server
            info = self.client.info()
        self.assertEqual(info.version, VERSION)
        self.assertIn("SCHEME_EXACT", info.schemes)
        self.assertIn("machining", info.features)
        self.assertEqual(info.workers, 2)
        self.assertEqual(info.queue_capacity, 8)
        with self.assertWarns(pocketing.ServerVersionWarning):
            self.assertFalse(pocketing.check_server_version("0.0.1"))
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            self.assertTrue(pocketing.check_server_version(VERSION))
            self.assertTrue(pocketing.check_server_version("99.0.0"))

    def test_health(self):
        self.assertEqual(self.client.health(), "SERVING")
        self.assertEqual(self.client.health("pocketing.v1.PocketingService"), "SERVING")

    def test_unavailable_server_is_an_error(self):
        # A loopback port nothing listens on (bound and closed: the kernel will
        # not hand it out again at once).
        import socket

        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        s.close()
        with pocketing.Client(f"127.0.0.1:{port}", timeout=5) as dead:
            with self.assertRaises(pocketing.PocketingError) as cm:
                dead.health()
        self.assertEqual(cm.exception.code, grpc.StatusCode.UNAVAILABLE)

    # --- streaming order and values -------------------------------------------------------

    def test_fig10_streams_levels_in_order_at_exact_offsets(self):
        req = self.fig10
        R, S = req.tool_radius, req.stepover
        stream = self.client.generate(req)
        events = list(stream)
        # Accepted first, Summary last, the levels in between in index order.
        self.assertIsInstance(events[0], pocketing.Accepted)
        self.assertIsInstance(events[-1], pocketing.Summary)
        self.assertIs(stream.accepted, events[0])
        self.assertIs(stream.summary, events[-1])
        levels = events[1:-1]
        self.assertTrue(all(isinstance(e, pocketing.Level) for e in levels))
        self.assertEqual([l.index for l in levels], list(range(len(levels))))
        for l in levels:
            self.assertAlmostEqual(l.offset, R + l.index * S, places=12)
        summary = events[-1]
        self.assertEqual(summary.level_count, len(levels))
        self.assertEqual(summary.label, "fig10-two-islands")
        self.assertEqual(summary.job_id, events[0].job_id)
        # Every level the pocket holds, no more: the last offset is below the
        # largest distance in the pocket, the next would not be.
        self.assertLessEqual(levels[-1].offset, summary.max_distance)
        self.assertGreater(levels[-1].offset + S, summary.max_distance)
        # Loop counts of Fig. 10 (README): 3 loops while the islands' rings are
        # apart from the outer ring, then 2.
        self.assertEqual([len(l.contours) for l in levels], [3, 3, 3, 2, 2, 2, 2])
        # Every point at exactly the offset from the pocket's edges (closed form).
        edges = loop_edges(req.pocket.boundary) + [e for i in req.pocket.islands for e in loop_edges(i)]
        worst = 0.0
        for l in levels:
            self.assertFalse(l.topology_unresolved, l.topology_note)
            for c in l.contours:
                self.assertGreaterEqual(len(c.points), 4)
                for p in c.points:
                    worst = max(worst, abs(min(seg_distance(p, a, b) for a, b in edges) - l.contour_offset))
        self.assertLess(worst, 1e-6)
        print(f"\n  fig10: {len(levels)} levels, worst |distance - offset| = {worst:.2e}")

    def test_circle_levels_are_the_closed_form_circles(self):
        outer, inner, R, S = 50.0, 10.0, 2.0, 3.5
        levels = list(self.client.generate(circle_pocket(outer, inner), tool_radius=R, stepover=S,
                                           scheme="exact").levels())
        # Offsets 2, 5.5, ..., 19.5: the annulus is 40 wide, its ridge at 20.
        self.assertEqual([l.offset for l in levels], [R + k * S for k in range(6)])
        for l in levels:
            d = l.offset
            self.assertEqual(len(l.contours), 2)
            outer_c = [c for c in l.contours if not c.is_hole]
            hole_c = [c for c in l.contours if c.is_hole]
            self.assertEqual((len(outer_c), len(hole_c)), (1, 1))
            for c, radius, ccw in ((outer_c[0], outer - d, True), (hole_c[0], inner + d, False)):
                for x, y in c.points:
                    self.assertAlmostEqual(math.hypot(x, y), radius, delta=1e-9)
                area = sum(x0 * y1 - x1 * y0 for (x0, y0), (x1, y1)
                           in zip(c.points, c.points[1:] + c.points[:1])) / 2
                self.assertEqual(area > 0, ccw, "outer contours counter-clockwise, holes clockwise")
                # The exact scheme's segments: arcs of that radius about the centre.
                kinds = {s.WhichOneof("curve") for s in c.segments}
                self.assertEqual(kinds, {"arc"})
                for s in c.segments:
                    self.assertAlmostEqual(s.arc.radius, radius, delta=1e-9)
                    self.assertAlmostEqual(math.hypot(s.arc.center.x, s.arc.center.y), 0, delta=1e-9)

    def test_machining_streams_passes_in_cut_order(self):
        stream = self.client.generate(circle_pocket(30, 5), tool_radius=2, stepover=3,
                                      machining={"finishPass": True})
        events = list(stream)
        passes = [p for e in events if isinstance(e, pocketing.Passes) for p in e.passes]
        self.assertTrue(passes)
        self.assertEqual([p.index for p in passes], list(range(len(passes))))
        self.assertEqual(passes[-1].kind, "PASS_KIND_FINISH")
        self.assertEqual(passes[0].link_kind, "LINK_KIND_RETRACT")  # the approach
        m = stream.summary.machining
        self.assertIsNotNone(m)
        self.assertEqual(m.roughing_passes + m.finish_passes + m.residual_passes, len(passes))
        for p in passes:
            if p.kind == "PASS_KIND_ROUGHING":
                r = (30 - p.offset) if not p.is_hole else (5 + p.offset)
                for x, y in p.points:
                    self.assertAlmostEqual(math.hypot(x, y), r, delta=1e-6)
        # passes() yields the same passes.
        again = list(self.client.generate(circle_pocket(30, 5), tool_radius=2, stepover=3,
                                          machining={"finishPass": True}).passes())
        self.assertEqual([(p.index, p.kind, p.points) for p in again],
                         [(p.index, p.kind, p.points) for p in passes])

    def test_readme_snippet_streams_fig10(self):
        """The README's five-line snippet, run as written (the address aside)."""
        import subprocess
        import sys

        with open(os.path.join(SOURCE_DIR, "README.md"), encoding="utf-8") as f:
            readme = f.read()
        blocks = [b for b in re.findall(r"```python\n(.*?)```", readme, re.S) if "pocketing.Client(" in b]
        self.assertEqual(len(blocks), 1)
        code = blocks[0]
        self.assertLessEqual(len(code.strip().splitlines()), 5)
        self.assertIn('"127.0.0.1:50051"', code)
        run = subprocess.run([sys.executable, "-c", code.replace("127.0.0.1:50051", ADDRESS)],
                             cwd=SOURCE_DIR, capture_output=True, text=True, timeout=120)
        self.assertEqual(run.returncode, 0, run.stderr)
        self.assertEqual(run.stdout.split("\n"), ["11.0 3", "33.0 3", "55.0 3", "77.0 2", "99.0 2",
                                                  "121.0 2", "143.0 2", ""])

    # --- errors ------------------------------------------------------------------------

    def test_invalid_argument_carries_every_field_violation(self):
        req = pocketing.build_request(request=self.fig10, tool_radius=-1)
        req.pocket.islands[0].segments[2].line.end.x = float("nan")
        with self.assertRaises(pocketing.PocketingError) as cm:
            list(self.client.generate(req))
        e = cm.exception
        self.assertEqual(e.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertEqual(e.code_name, "INVALID_ARGUMENT")
        self.assertIn("tool_radius", e.fields)
        self.assertTrue(any(f.startswith("pocket.islands[0].segments[2]") for f in e.fields), e.fields)
        self.assertGreaterEqual(len(e.field_violations), 2)
        for v in e.field_violations:
            self.assertIn(v.field, str(e))
            self.assertTrue(v.description)
        print(f"\n  {e}")

    def test_arc_radius_violation_names_the_path(self):
        bad = circle_pocket(20, 5)
        bad.islands[0].segments[0].arc.radius = -5
        with self.assertRaises(pocketing.PocketingError) as cm:
            list(self.client.generate(bad, tool_radius=1, stepover=1))
        self.assertEqual(cm.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("pocket.islands[0].segments[0].arc.radius", cm.exception.fields)

    def test_grid_too_large_carries_error_info(self):
        with self.assertRaises(pocketing.PocketingError) as cm:
            list(self.client.generate(self.fig10, grid_resolution=0.01))
        e = cm.exception
        self.assertEqual(e.code, grpc.StatusCode.RESOURCE_EXHAUSTED)
        self.assertEqual(e.reason, "GRID_TOO_LARGE")
        self.assertEqual(e.metadata.get("max_grid_nodes"), "16777216")

    # --- cancellation and deadlines ---------------------------------------------------------

    def test_closing_the_iterator_cancels_the_job(self):
        for how in ("close", "levels_generator", "with_block"):
            with self.subTest(how=how):
                stream = self.client.generate(self.fig10, grid_resolution=BIG_GRID, label=f"cancel-{how}")
                if how == "close":
                    accepted = next(stream)
                    stream.close()
                elif how == "levels_generator":
                    levels = stream.levels()
                    first = next(levels)
                    self.assertEqual(first.index, 0)
                    accepted = stream.accepted
                    levels.close()
                else:
                    with stream:
                        accepted = next(stream)
                self.assertIsInstance(accepted, pocketing.Accepted)
                self.assertEqual(list(stream), [])  # closed: nothing more, no error
                self.assertIsNone(stream.summary)
                # The server saw the cancel and stopped the job (its log's end line).
                line = wait_for_log(rf"job {re.escape(accepted.job_id)} end status=")
                self.assertIsNotNone(line, f"no end line for job {accepted.job_id} within 20 s")
                self.assertIn("status=CANCELLED", line)
                self.assertServing()

    def test_deadline_exceeded(self):
        t0 = time.monotonic()
        with self.assertRaises(pocketing.PocketingError) as cm:
            list(self.client.generate(self.fig10, grid_resolution=BIG_GRID, timeout=0.3))
        self.assertEqual(cm.exception.code, grpc.StatusCode.DEADLINE_EXCEEDED)
        self.assertLess(time.monotonic() - t0, 10)
        # A client-wide timeout applies the same way.
        with pocketing.Client(ADDRESS, timeout=0.001) as hurried:
            with self.assertRaises(pocketing.PocketingError) as cm:
                list(hurried.generate(self.fig10, grid_resolution=BIG_GRID))
            self.assertEqual(cm.exception.code, grpc.StatusCode.DEADLINE_EXCEEDED)
        self.assertServing()

    # --- asyncio ------------------------------------------------------------------------

    def test_async_client(self):
        async def run():
            async with pocketing.AsyncClient(ADDRESS, timeout=60) as client:
                self.assertEqual(await client.health(), "SERVING")
                info = await client.info()
                self.assertEqual(info.version, VERSION)
                events = [e async for e in client.generate(circle_pocket(50, 10), tool_radius=2, stepover=3.5)]
                with self.assertRaises(pocketing.PocketingError) as cm:
                    async for _ in client.generate(circle_pocket(50, 10), tool_radius=-2, stepover=3.5):
                        pass
                self.assertEqual(cm.exception.code, grpc.StatusCode.INVALID_ARGUMENT)
                self.assertIn("tool_radius", cm.exception.fields)
                gen = client.generate(self.fig10, grid_resolution=BIG_GRID)
                accepted = await gen.__anext__()
                await gen.aclose()
                return events, accepted

        events, accepted = asyncio.run(run())
        sync = list(self.client.generate(circle_pocket(50, 10), tool_radius=2, stepover=3.5))
        self.assertEqual([type(e).__name__ for e in events], [type(e).__name__ for e in sync])
        self.assertEqual([(l.offset, [c.points for c in l.contours]) for l in events if isinstance(l, pocketing.Level)],
                         [(l.offset, [c.points for c in l.contours]) for l in sync if isinstance(l, pocketing.Level)])
        line = wait_for_log(rf"job {re.escape(accepted.job_id)} end status=")
        self.assertIsNotNone(line)
        self.assertIn("status=CANCELLED", line)

    # --- TLS and tokens -------------------------------------------------------------------

    def test_token_is_sent_and_ignored_by_a_plaintext_pocketd(self):
        # A pocketd without --auth-tokens checks no token: a call with one must still work.
        with pocketing.Client(ADDRESS, timeout=60, token="not-checked-yet") as c:
            self.assertEqual(c._metadata, (("authorization", "Bearer not-checked-yet"),))
            self.assertEqual(c.health(), "SERVING")

    def test_tls_channel_is_really_tls(self):
        # tls=True makes a TLS channel: against the plaintext pocketd the
        # handshake fails (UNAVAILABLE) instead of the call going out in clear.
        with pocketing.Client(ADDRESS, timeout=10, tls=True) as c:
            with self.assertRaises(pocketing.PocketingError) as cm:
                c.health()
        self.assertEqual(cm.exception.code, grpc.StatusCode.UNAVAILABLE)
        with self.assertRaises(TypeError):
            pocketing.Client(ADDRESS, tls=42)

    def test_tls_and_token_enforcement(self):
        # A second pocketd with TLS and tokens (issue 25), certificates made by
        # tests/security/make_test_certs.sh (openssl) in a temp dir removed after.
        import shutil
        import signal
        import subprocess
        import tempfile
        if shutil.which("openssl") is None:
            self.skipTest("no openssl command to make certificates")
        tmp = tempfile.mkdtemp(prefix="pocketing-tls-")
        server = None
        try:
            subprocess.run(["sh", os.path.join(SOURCE_DIR, "tests", "security", "make_test_certs.sh"), tmp],
                           check=True, capture_output=True, timeout=30)
            token = "python-frontend-0123456789"
            with open(os.path.join(tmp, "tokens"), "w") as f:
                f.write(f"# the test's client\n{token} python-test\n")
            port_file = os.path.join(tmp, "port")
            log = open(os.path.join(tmp, "pocketd.log"), "w")
            server = subprocess.Popen(
                [os.environ["POCKETING_TEST_POCKETD"], "--listen=127.0.0.1:0", f"--port-file={port_file}",
                 f"--tls-cert={tmp}/server.pem", f"--tls-key={tmp}/server.key",
                 f"--auth-tokens={tmp}/tokens", "--workers=1"],
                stdin=subprocess.DEVNULL, stdout=log, stderr=log)
            log.close()
            give_up = time.monotonic() + 20
            while not os.path.exists(port_file):
                self.assertIsNone(server.poll(), "pocketd exited before listening")
                self.assertLess(time.monotonic(), give_up, "no port file after 20 s")
                time.sleep(0.05)
            with open(port_file) as f:
                address = f"localhost:{f.read().strip()}"
            with open(os.path.join(tmp, "ca.pem"), "rb") as f:
                ca = f.read()
            with open(os.path.join(tmp, "other-ca.pem"), "rb") as f:
                other_ca = f.read()

            # TLS and the right token: health and a whole job.
            with pocketing.Client(address, timeout=60, tls=ca, token=token) as c:
                self.assertEqual(c.health(), "SERVING")
                events = list(c.generate(circle_pocket(10, 2), tool_radius=1, stepover=1.25))
                self.assertIsInstance(events[-1], pocketing.Summary)
            # No token, a wrong token: UNAUTHENTICATED; health stays open.
            for bad in (None, token[:-1] + "X"):
                with pocketing.Client(address, timeout=20, tls=ca, token=bad) as c:
                    self.assertEqual(c.health(), "SERVING")
                    with self.assertRaises(pocketing.PocketingError) as cm:
                        list(c.generate(circle_pocket(10, 2), tool_radius=1, stepover=1.25))
                    self.assertEqual(cm.exception.code, grpc.StatusCode.UNAUTHENTICATED)
            # A server certificate from a CA the client does not trust, plaintext
            # against TLS: UNAVAILABLE (the handshake fails).
            for tls in (other_ca, None):
                with pocketing.Client(address, timeout=10, tls=tls, token=token) as c:
                    with self.assertRaises(pocketing.PocketingError) as cm:
                        c.health()
                    self.assertEqual(cm.exception.code, grpc.StatusCode.UNAVAILABLE)
            # And the server serves on.
            with pocketing.Client(address, timeout=60, tls=ca, token=token) as c:
                self.assertEqual(c.health(), "SERVING")
            server.send_signal(signal.SIGTERM)
            self.assertEqual(server.wait(timeout=30), 0)
            with open(os.path.join(tmp, "pocketd.log")) as f:
                text = f.read()
            self.assertIn("client=python-test", text)
            self.assertNotIn(token, text)
        finally:
            if server is not None and server.poll() is None:
                server.kill()
                server.wait(timeout=10)
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    unittest.main()
