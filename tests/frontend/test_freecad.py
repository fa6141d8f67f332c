# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""pocketing.freecad in headless FreeCAD (freecadcmd), against a real pocketd
and the embedded `pocket` (run by frontend_harness.py --runner freecadcmd,
which skips loudly when freecadcmd is missing).

freecadcmd's exit status does not follow the script's, so the result is
written to $POCKETING_TEST_RESULT (JSON: tests run, failures, errors, skipped,
the unittest output) and the harness decides from it.
"""

import io
import json
import math
import os
import traceback
import unittest

RESULT = os.environ["POCKETING_TEST_RESULT"]
NOTES = []  # measurements, appended to the report


def main():
    stream = io.StringIO()
    try:
        result = unittest.TextTestRunner(stream=stream, verbosity=2).run(
            unittest.defaultTestLoader.loadTestsFromTestCase(FreeCADPathTest))
        report = {"run": result.testsRun, "failures": len(result.failures), "errors": len(result.errors),
                  "skipped": len(result.skipped),
                  "output": stream.getvalue() + "".join(f"  {n}\n" for n in NOTES)}
    except BaseException:  # noqa: BLE001 - everything goes into the report
        report = {"run": 0, "failures": 0, "errors": 1, "skipped": 0,
                  "output": stream.getvalue() + traceback.format_exc()}
    with open(RESULT, "w") as f:
        json.dump(report, f)


import Part  # noqa: E402
import Path  # noqa: E402
import PathScripts.PathGeom as PathGeom  # noqa: E402
from FreeCAD import Vector as V  # noqa: E402

import pocketing  # noqa: E402
from pocketing.freecad import path_from_face, pocket_from_face  # noqa: E402

ADDRESS = os.environ["POCKETING_TEST_ADDRESS"]
POCKET = os.environ["POCKETING_TEST_POCKET"]
R, S, Z = 3.0, 4.0, -2.5  # tool radius, stepover, the face's height


def make_face(z=Z):
    """A face of lines, a circular arc and a B-spline (one line drawn backwards)
    with a circular hole: what a sketch of a pocket gives."""
    e1 = Part.LineSegment(V(0, 0, z), V(80, 0, z)).toShape()
    e2 = Part.ArcOfCircle(Part.Circle(V(80, 20, z), V(0, 0, 1), 20), -math.pi / 2, 0.0).toShape()
    e3 = Part.LineSegment(V(100, 20, z), V(100, 60, z)).toShape()
    bs = Part.BSplineCurve()
    bs.interpolate([V(100, 60, z), V(70, 70, z), V(30, 55, z), V(0, 60, z)])
    e4 = bs.toShape()
    e5 = Part.LineSegment(V(0, 0, z), V(0, 60, z)).toShape()
    outer = Part.Wire(Part.__sortEdges__([e1, e2, e3, e4, e5]))
    hole = Part.Wire([Part.Circle(V(40, 30, z), V(0, 0, 1), 8).toShape()])
    face = Part.Face([outer, hole])
    face.validate()  # orients the hole's wire against the outer one, as FreeCAD's tools do
    assert face.isValid()
    return face


def walk(path, start):
    """The moves of a Path.Path: (name, from, to, params, command) with positions (x, y, z)."""
    pos = start
    for c in path.Commands:
        if not c.Name.startswith("G"):
            continue
        p = c.Parameters
        to = (p.get("X", pos[0]), p.get("Y", pos[1]), p.get("Z", pos[2]))
        yield c.Name, pos, to, p, c
        pos = to


def samples(name, a, b, p, n=8):
    """Points along a move read by RS274 (G2 clockwise, G3 counter-clockwise,
    I/J relative to the start), independently of pocketing.freecad."""
    if name in ("G0", "G1"):
        return [tuple(a[k] + (b[k] - a[k]) * i / n for k in range(3)) for i in range(n + 1)]
    cx, cy = a[0] + p["I"], a[1] + p["J"]
    r = math.hypot(a[0] - cx, a[1] - cy)
    t0 = math.atan2(a[1] - cy, a[0] - cx)
    t1 = math.atan2(b[1] - cy, b[0] - cx)
    sweep = (t1 - t0) % (2 * math.pi) if name == "G3" else -((t0 - t1) % (2 * math.pi))
    return [(cx + r * math.cos(t0 + sweep * i / n), cy + r * math.sin(t0 + sweep * i / n), a[2])
            for i in range(n + 1)]


def freecad_midpoint(command, a):
    """The midpoint of a move as FreeCAD's own path tools read it (PathGeom.edgeForCmd)."""
    edge = PathGeom.edgeForCmd(command, V(*a))
    m = edge.valueAt((edge.FirstParameter + edge.LastParameter) / 2)
    return (m.x, m.y, m.z), type(edge.Curve).__name__


class FreeCADPathTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.face = make_face()
        cls.server = path_from_face(cls.face, R, S, server=ADDRESS, label="freecad", machining={"finishPass": True})

    def test_face_to_pocket(self):
        pocket = pocket_from_face(self.face)
        kinds = [s.WhichOneof("curve") for s in pocket.boundary.segments]
        self.assertEqual(sorted(kinds), ["arc", "line", "line", "line", "nurbs"])
        self.assertEqual([s.WhichOneof("curve") for s in pocket.islands[0].segments], ["arc"])
        # The loop is chained: each segment starts where the previous ended.
        pts = pocketing.convert.flatten_loop(pocket.boundary, 1e-3)
        self.assertGreater(len(pts), 10)
        # Its area is the face's (hole excluded).
        area = pocketing.convert._area(pts) - math.pi * 8 ** 2
        self.assertAlmostEqual(area, self.face.Area, delta=0.05)

    def test_path_is_g0_g1_g2_g3(self):
        path = self.server.path
        self.assertIsInstance(path, Path.Path)
        names = {c.Name for c in path.Commands if not c.Name.startswith("(")}
        self.assertTrue(names <= {"G0", "G1", "G2", "G3"}, names)
        self.assertIn("G1", names)
        self.assertTrue(names & {"G2", "G3"}, "the exact scheme's arcs must come out as G2/G3")
        self.assertEqual(len(self.server.passes), self.server.summary.machining.roughing_passes
                         + self.server.summary.machining.finish_passes
                         + self.server.summary.machining.residual_passes)
        # The job's warnings come back: Fig.-like pinch levels (contours on a
        # contour_offset below the offset) are named in the summary's warnings.
        pinched = [l for l in self.server.levels if l.contour_offset != l.offset]
        self.assertEqual(bool(pinched), bool(self.server.warnings), self.server.warnings)
        NOTES.append(f"{len(self.server.passes)} passes, {len(self.server.path.Commands)} commands, "
                     f"warnings: {self.server.warnings}")

    def test_arcs_are_arcs(self):
        arcs = 0
        hole_rings = set()
        for name, a, b, p, _ in walk(self.server.path, (0.0, 0.0, Z + 5)):
            if name not in ("G2", "G3"):
                continue
            arcs += 1
            cx, cy = a[0] + p["I"], a[1] + p["J"]
            ra, rb = math.hypot(a[0] - cx, a[1] - cy), math.hypot(b[0] - cx, b[1] - cy)
            self.assertAlmostEqual(ra, rb, delta=1e-6, msg=f"{name} from {a} to {b} about ({cx}, {cy})")
            self.assertAlmostEqual(a[2], Z, delta=1e-12)
            self.assertAlmostEqual(b[2], Z, delta=1e-12)
            if math.hypot(cx - 40, cy - 30) < 1e-6:
                hole_rings.add(round(ra - 8, 6))
        self.assertGreater(arcs, 0)
        # Around the hole: circles at R + k S from it (the finish pass at R), or
        # at most half the tolerance (0.001) below where a level's contours lie
        # on its contour_offset (a pinch of the distance at that offset).
        self.assertIn(R, hole_rings)
        for d in hole_rings:
            k = round((d - R) / S)
            self.assertTrue(0 <= (R + k * S) - d <= 0.0005 + 1e-9, hole_rings)

    def test_moves_stay_inside_the_face(self):
        wires = self.face.Wires
        checked = 0
        for name, a, b, p, command in walk(self.server.path, (0.0, 0.0, Z + 5)):
            if name == "G0":
                self.assertAlmostEqual(max(a[2], b[2]), Z + 5, delta=1e-9, msg="rapids only at the safe height")
                self.assertAlmostEqual(b[2], Z + 5, delta=1e-9)
                continue
            mine = samples(name, a, b, p)
            if name in ("G2", "G3"):  # FreeCAD reads the arc as the same arc
                mid, kind = freecad_midpoint(command, a)
                self.assertEqual(kind, "Circle")
                self.assertLess(math.dist(mid, mine[len(mine) // 2]), 1e-6, f"{name} from {a} to {b}")
            for x, y, z in mine:
                if z > Z + 1e-9:
                    continue  # the plunge above the face
                v = Part.Vertex(V(x, y, z))
                self.assertTrue(self.face.isInside(V(x, y, z), 1e-6, True), f"{name} at ({x}, {y}) outside the face")
                wall = min(w.distToShape(v)[0] for w in wires)
                self.assertGreater(wall, R - 1e-3, f"{name} at ({x}, {y}): the tool cuts {R - wall} into a wall")
                checked += 1
        self.assertGreater(checked, 100)
        NOTES.append(f"{checked} points of the path's cutting moves inside the face, at least R from its walls")

    def test_embedded_pocket_gives_the_same_path(self):
        embedded = path_from_face(self.face, R, S, pocket_binary=POCKET, label="freecad",
                                  machining={"finishPass": True})
        self.assertEqual(embedded.path.toGCode(), self.server.path.toGCode())

    def test_vertical_face_is_refused(self):
        wall = Part.Face(Part.Wire(Part.makePolygon([V(0, 0, 0), V(10, 0, 0), V(10, 0, 10), V(0, 0, 10), V(0, 0, 0)])))
        with self.assertRaises(ValueError):
            pocket_from_face(wall)


# freecadcmd runs this file under a __name__ of its choosing: always run.
main()
