#!/usr/bin/python3
"""engagement_sim_test: bench/engagement_sim.py reproduces analytic engagements and areas within
its stated error bound (bound_deg), and refuses bad input naming the field.

Run: /usr/bin/python3 tests/engagement/engagement_sim_test.py [--source-dir DIR]
"""

import argparse
import io
import json
import math
import os
import sys
import tempfile
import unittest
from contextlib import redirect_stderr, redirect_stdout

import numpy as np

SOURCE_DIR = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def _load():
    sys.path.insert(0, os.path.join(SOURCE_DIR, "bench"))
    import engagement_sim  # noqa: E402

    return engagement_sim


E = None


def rect(x0, y0, x1, y1):
    """rect returns the ring of a rectangle."""
    return np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], float)


def line(kind, a, b, pass_index=0):
    return E.Move(kind, pass_index, points=[a, b])


def samples(sim, pass_index, xmin=-math.inf, xmax=math.inf):
    """samples returns (weight, engagement in degrees) of a pass's samples whose centre x is in
    [xmin, xmax]."""
    return [(w, math.degrees(e)) for (k, pi, w, e), p in zip(sim.samples, sim.sample_xy)
            if pi == pass_index and xmin <= p[0] <= xmax]


class StraightCuts(unittest.TestCase):
    """A slot, a side cut at radial depth ae next to it, and a cut in air."""

    R = 10.0

    def run_cuts(self, ae, reverse=False):
        sim = E.Simulator(rect(0, -60, 200, 60), [], self.R)
        y = ae  # the slot at y = 0 clears |y| <= R; the cut at y = ae removes a strip ae wide
        a, b = ((180.0, y), (20.0, y)) if reverse else ((20.0, y), (180.0, y))
        sim.run([
            line("cut", (20.0, 0.0), (180.0, 0.0), 0),
            line("rapid", (180.0, 0.0), a, 1),
            line("cut", a, b, 1),
            line("rapid", b, (20.0, 0.0), 2),
            line("cut", (20.0, 0.0), (180.0, 0.0), 2),
        ])
        return sim

    def test_side_cut_is_arccos(self):
        for ae in (0.5, 2.0, 5.0, 10.0, 15.0, 19.0):
            for reverse in (False, True):
                sim = self.run_cuts(ae, reverse)
                theta = math.acos(1.0 - ae / self.R)
                tol = E.bound_deg(self.R, sim.c, sim.N, theta)
                # the analytic case holds while the leading half stays beside the slot's
                # straight part x in [20, 180] (beyond, the slot's round ends leave material)
                lo, hi = (20 + self.R, 180) if reverse else (20, 180 - self.R)
                got = samples(sim, 1, lo, hi)
                self.assertGreater(len(got), 150 / (self.R / 20))
                worst = max(abs(e - math.degrees(theta)) for _, e in got)
                self.assertLessEqual(worst, tol, "ae %g reverse %s: worst error %.4f deg > "
                                     "bound %.4f" % (ae, reverse, worst, tol))

    def test_slot_is_180_and_air_is_0(self):
        sim = self.run_cuts(5.0)
        tol = E.bound_deg(self.R, sim.c, sim.N, math.pi / 2)
        slot = samples(sim, 0)
        self.assertTrue(all(abs(e - 180.0) <= tol for _, e in slot), min(e for _, e in slot))
        # pass 2 runs where the slot went: air (up to R before the slot's round end)
        # (its start is exactly the slot's start: that circle is the removed disc's edge)
        air = samples(sim, 2, 20 + 1e-9, 180 - self.R)
        self.assertTrue(all(e <= tol for _, e in air), max(e for _, e in air))
        rep = sim.report()
        self.assertAlmostEqual(rep["job"]["length"], 3 * 160.0, places=9)
        self.assertEqual(rep["retracts"], 2)
        self.assertEqual(rep["max_gouge"], 0.0)
        # slot fraction: the slot is a third of the cutting length
        self.assertAlmostEqual(rep["job"]["slot_fraction"], 1.0 / 3.0, places=2)

    def test_plain_raster_misses_the_slot_side(self):
        # the model the bound needs: a cell-centre test without the exact window loses the arc
        # where consecutive samples' circles cross (at about d/R): 12 degrees of a slot at R/40
        sim = E.Simulator(rect(0, -60, 200, 60), [], self.R, raster_only=True)
        sim.run([line("cut", (20.0, 0.0), (180.0, 0.0), 0)])
        got = sorted(e for _, e in samples(sim, 0, 20 + 1e-9, 170))
        self.assertLess(got[len(got) // 2], 180.0 - 10.0)
        self.assertGreater(got[0], 180.0 - 15.0)

    def test_open_side_wall(self):
        # the material's edge is the pocket's wall y = 0: the tool runs outside the pocket
        ae = 4.0
        sim = E.Simulator(rect(0, 0, 200, 100), [], self.R)
        sim.run([line("cut", (20.0, ae - self.R), (180.0, ae - self.R))])
        theta = math.acos(1.0 - ae / self.R)
        tol = E.bound_deg(self.R, sim.c, sim.N, theta)
        got = samples(sim, 0)
        worst = max(abs(e - math.degrees(theta)) for _, e in got)
        self.assertLessEqual(worst, tol)
        # the centre is R - ae from the wall: it cuts ae into it
        self.assertAlmostEqual(sim.max_gouge(), ae, places=9)


class CircleAroundDisc(unittest.TestCase):
    """The tool centre on a circle of radius rho about a cleared disc of radius a: the leading
    half point at angle beta from the outward normal, p + R (cos b, sin b), lies outside the
    disc iff rho^2 + R^2 + 2 rho R cos(b) > a^2, i.e. cos(b) > k = (a^2 - rho^2 - R^2)/(2 rho
    R): engagement arccos(k). For rho >= R the tool's own sweep over the first half turn never
    reaches its leading half (distance^2 to an earlier centre psi behind is R^2 + 2 rho (rho - R)
    (1 - cos psi) + ... >= R^2)."""

    R = 10.0

    def test_disc(self):
        for a, rho in ((20.0, 25.0), (25.0, 20.0), (15.0, 20.0), (12.0, 10.0)):
            sim = E.Simulator(rect(-100, -100, 100, 100), [], self.R)
            sim.clear_disc((0.0, 0.0), a)
            sim.run([E.Move("cut", 0, arc=((0.0, 0.0), rho, 0.0, math.pi))])
            k = (a * a - rho * rho - self.R * self.R) / (2 * rho * self.R)
            theta = math.acos(k)
            # the crossing angle: between the radii to the crossing point q from p and from 0
            q = np.array([rho + self.R * math.cos(theta), self.R * math.sin(theta)])
            cos_alpha = float((q - (rho, 0.0)) @ q) / (self.R * a)
            alpha = math.acos(min(1.0, abs(cos_alpha)))
            tol = E.bound_deg(self.R, sim.c, sim.N, alpha, rho=a)
            got = samples(sim, 0)
            self.assertGreater(len(got), math.pi * rho / (self.R / 20))
            worst = max(abs(e - math.degrees(theta)) for _, e in got)
            self.assertLessEqual(worst, tol, "a %g rho %g: %.4f > %.4f" % (a, rho, worst, tol))


class Areas(unittest.TestCase):
    """A square pocket [0, 60]^2, R = 10, cut by the one loop at R from the walls."""

    R = 10.0

    def test_square_loop(self):
        sim = E.Simulator(rect(0, 0, 60, 60), [], self.R)
        loop = [(10.0, 10.0), (50.0, 10.0), (50.0, 50.0), (10.0, 50.0), (10.0, 10.0)]
        sim.run([E.Move("cut", 0, points=loop)])
        res, unreach, area = sim.areas()
        c = sim.c
        # every wall and the loop's inner edge ([20, 40]^2) lie halfway between cell centres
        # (centres at (i + 1/2) c): their counts are exact
        self.assertAlmostEqual(area, 3600.0, places=6)
        self.assertAlmostEqual(res, 400.0, places=6)
        # four corners of (1 - pi/4) R^2 the tool cannot reach; their arcs (length pi R / 2)
        # cross at most sqrt(2) l / c + 2 cells each (count error c^2 each), and the reach
        # field places the arc within sqrt(2) c (the bound of a corner)
        want = 4 * (1 - math.pi / 4) * self.R ** 2
        arc = math.pi * self.R / 2
        bound = 4 * ((math.sqrt(2) * arc / c + 2) * c * c + arc * math.sqrt(2) * c)
        self.assertLessEqual(abs(unreach - want), bound)
        # a corner missed, or the reach test off by a cell along the arcs, fails this:
        # 4 * (pi R / 2) * c = 15.7 at c = R/40
        self.assertLess(abs(unreach - want), 4 * arc * c, unreach)
        fine = E.Simulator(rect(0, 0, 60, 60), [], self.R, cell=c / 2)
        fine.run([E.Move("cut", 0, points=loop)])
        self.assertLess(abs(fine.areas()[1] - want), 4 * arc * c / 2)
        self.assertAlmostEqual(fine.areas()[0], 400.0, places=6)

    def test_full_clearing_leaves_only_corners(self):
        sim = E.Simulator(rect(0, 0, 40, 40), [], self.R)
        loop = [(10.0, 10.0), (30.0, 10.0), (30.0, 30.0), (10.0, 30.0), (10.0, 10.0)]
        sim.run([E.Move("cut", 0, points=loop)])
        res, unreach, _ = sim.areas()
        self.assertEqual(res, 0.0)
        self.assertGreater(unreach, 0.0)


class Inputs(unittest.TestCase):
    """The readers: our JSON lines' passes, G-code, and their errors."""

    def test_passes_kinds(self):
        passes = [
            {"index": 0, "segments": [
                {"line": {"start": {"x": 20, "y": 20}, "end": {"x": 40, "y": 20}}},
                {"arc": {"center": {"x": 40, "y": 30}, "radius": 10, "startAngle": -math.pi / 2,
                         "sweepAngle": math.pi / 2}}],
             "link": {"kind": "LINK_KIND_RETRACT"},
             "entry": {"kind": "ENTRY_KIND_HELIX", "center": {"x": 25, "y": 20}, "radius": 5,
                       "counterClockwise": True}},
            {"index": 1, "segments": [
                {"line": {"start": {"x": 50, "y": 30}, "end": {"x": 50, "y": 60}}}],
             "link": {"kind": "LINK_KIND_STAY_DOWN", "from": {"x": 50, "y": 30},
                      "to": {"x": 50, "y": 30}},
             "entry": {"kind": "ENTRY_KIND_NONE"}},
        ]
        moves = E.moves_from_passes(passes)
        self.assertEqual([m.kind for m in moves], ["rapid", "entry", "cut", "cut", "link", "cut"])
        self.assertTrue(np.allclose(moves[3].end(), (50.0, 30.0)))
        request = {"toolRadius": 5, "pocket": {"boundary": {"segments": [
            {"line": {"start": {"x": 0, "y": 0}, "end": {"x": 100, "y": 0}}},
            {"line": {"start": {"x": 100, "y": 0}, "end": {"x": 100, "y": 100}}},
            {"line": {"start": {"x": 100, "y": 100}, "end": {"x": 0, "y": 100}}},
            {"line": {"start": {"x": 0, "y": 100}, "end": {"x": 0, "y": 0}}}]}}}
        sim, _ = E.simulate(request, moves)
        rep = sim.report(per_pass=True)
        self.assertAlmostEqual(rep["entries"]["length"], 2 * math.pi * 5, places=6)
        self.assertAlmostEqual(rep["passes_only"]["length"], 20 + 30 + math.pi * 5, places=6)
        self.assertEqual(rep["retracts"], 0)  # the approach is not a retract
        self.assertEqual([p["pass_index"] for p in rep["per_pass"]], [0, 1])

    def test_gcode(self):
        prog = "\n".join([
            "G21 G90", "G0 Z5", "G0 X20 Y20", "G1 Z0 F100 (top)",
            "G2 X20 Y20 I5 J0 Z-1", "G1 X60 Y20", "G0 X60 Y30", "G3 X50 Y40 I-10 J0",
            "G0 Z5", "G0 X20 Y60", "G1 Z-1", "G1 X40 Y60", "G0 Z5"])
        moves = E.moves_from_gcode(prog)
        kinds = [m.kind for m in moves]
        self.assertEqual(kinds, ["rapid", "rapid", "entry", "entry", "cut", "link", "cut",
                                 "rapid", "rapid", "entry", "cut", "rapid"])
        arc = moves[6].arc
        self.assertAlmostEqual(arc[1], 10.0)
        self.assertAlmostEqual(arc[3], math.pi / 2)
        self.assertEqual(moves[10].pass_index, 1)
        request = {"toolRadius": 2, "pocket": {"boundary": {"segments": [
            {"line": {"start": {"x": 0, "y": 0}, "end": {"x": 100, "y": 0}}},
            {"line": {"start": {"x": 100, "y": 0}, "end": {"x": 100, "y": 100}}},
            {"line": {"start": {"x": 100, "y": 100}, "end": {"x": 0, "y": 100}}},
            {"line": {"start": {"x": 0, "y": 100}, "end": {"x": 0, "y": 0}}}]}}}
        sim, _ = E.simulate(request, moves)
        rep = sim.report()
        self.assertEqual(rep["retracts"], 1)  # neither the approach nor the final retract
        self.assertAlmostEqual(rep["passes_only"]["length"], 40 + math.pi * 5 + 20, places=9)
        self.assertAlmostEqual(rep["links"]["length"], 10.0, places=9)
        self.assertAlmostEqual(rep["entries"]["length"], 2 * math.pi * 5, places=6)

    def test_errors_name_the_field(self):
        with self.assertRaisesRegex(ValueError, "pocket.boundary"):
            E.request_rings({"toolRadius": 1}, 0.01)
        bad = {"pocket": {"boundary": {"segments": [{"nurbs": {}}]}}}
        with self.assertRaisesRegex(ValueError, r"pocket.boundary.segments\[0\]"):
            E.request_rings(bad, 0.01)
        with self.assertRaisesRegex(ValueError, "move kind"):
            E.Move("fly", 0, points=[(0, 0), (1, 1)])
        with self.assertRaisesRegex(ValueError, "tool radius"):
            E.Simulator(rect(0, 0, 10, 10), [], 0.0)
        with self.assertRaisesRegex(ValueError, "step must be <= R/20"):
            E.Simulator(rect(0, 0, 10, 10), [], 1.0, step=0.5)
        with self.assertRaisesRegex(ValueError, "fits nowhere"):
            E.Simulator(rect(0, 0, 10, 10), [], 6.0)
        with self.assertRaisesRegex(ValueError, r"passes\[0\].link.kind"):
            E.moves_from_passes([{"segments": [{"line": {"start": {}, "end": {"x": 1}}}],
                                  "link": {"kind": "LINK_KIND_TELEPORT"}}])
        with self.assertRaisesRegex(ValueError, r"passes\[0\].segments\[0\]"):
            E.moves_from_passes([{"segments": [{"cubic": {}}]}])
        with self.assertRaisesRegex(ValueError, "no move with a Z"):
            E.moves_from_gcode("G0 X1 Y1\nG1 X2 Y2")
        with self.assertRaisesRegex(ValueError, r"moves\[0\].points"):
            E.moves_from_json({"moves": [{"kind": "cut", "points": []}]})

    def test_cli_errors(self):
        with tempfile.TemporaryDirectory() as d:
            jl = os.path.join(d, "x.jsonl")
            req = os.path.join(d, "r.json")
            with open(jl, "w") as f:
                f.write('{"accepted": {}}\n{"summary": {}}\n')
            with open(req, "w") as f:
                json.dump({"toolRadius": 1, "pocket": {"boundary": {"segments": [
                    {"line": {"start": {"x": 0, "y": 0}, "end": {"x": 10, "y": 0}}},
                    {"line": {"start": {"x": 10, "y": 0}, "end": {"x": 0, "y": 10}}}]}}}, f)
            err = io.StringIO()
            with redirect_stderr(err), redirect_stdout(io.StringIO()):
                rc = E.main(["--request", req, "--jsonl", jl])
            self.assertEqual(rc, 2)
            self.assertIn("no 'passes' event", err.getvalue())
            with open(jl, "w") as f:
                f.write("{not json\n")
            err = io.StringIO()
            with redirect_stderr(err):
                rc = E.main(["--request", req, "--jsonl", jl])
            self.assertEqual(rc, 2)
            self.assertIn("x.jsonl:1: not JSON", err.getvalue())


class AdaptiveBench(unittest.TestCase):
    """bench/adaptive_bench.py's mapping of Adaptive2d's output, and its usage errors."""

    def test_freecad_moves(self):
        import adaptive_bench as A

        out = {"regions": [
            {"helix": [10, 10], "start": [13, 10], "paths": [
                [0, [[20, 10], [20, 20]]],   # Cutting
                [1, [[30, 20]]],             # LinkClear: at depth
                [0, [[30, 30]]],
                [2, [[50, 50]]]]},           # LinkNotClear: up and over
            {"helix": [60, 60], "start": [60, 60], "paths": [[0, [[70, 60]]]]}]}
        moves = A.freecad_moves(out)
        self.assertEqual([m.kind for m in moves],
                         ["entry", "cut", "link", "cut", "rapid", "rapid", "entry", "cut"])
        self.assertAlmostEqual(moves[0].arc[1], 3.0)  # the helix through StartPoint
        self.assertTrue(np.allclose(moves[1].points[0], (13, 10)))  # cuts start where it was
        self.assertEqual([m.pass_index for m in moves if m.kind == "cut"], [1, 2, 3])
        with self.assertRaisesRegex(ValueError, "unknown motion type 7"):
            A.freecad_moves({"regions": [{"helix": [0, 0], "start": [0, 0],
                                          "paths": [[7, [[1, 1]]]]}]})
        ring = A.ring_orient([(0, 0), (0, 1), (1, 1), (1, 0)], True)
        self.assertEqual(ring[0], [1.0, 0.0])  # reversed to counter-clockwise

    def test_usage_errors(self):
        import adaptive_bench as A

        err = io.StringIO()
        with redirect_stderr(err):
            self.assertEqual(A.main(["--pocket", "/nonexistent/pocket"]), 2)
        self.assertIn("--pocket /nonexistent/pocket is not an executable", err.getvalue())
        err = io.StringIO()
        with redirect_stderr(err):
            self.assertEqual(A.main(["--pocket", "/bin/true", "--cases", "fig11"]), 2)
        self.assertIn("--cases: unknown 'fig11'", err.getvalue())
        self.assertIn("no --max-engagement", err.getvalue())
        self.assertEqual(len(A.many_islands_request(2)["pocket"]["islands"]), 4)


def main():
    global E, SOURCE_DIR
    ap = argparse.ArgumentParser()
    ap.add_argument("--source-dir", default=SOURCE_DIR)
    a, rest = ap.parse_known_args()
    SOURCE_DIR = a.source_dir
    E = _load()
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)


if __name__ == "__main__":
    main()
