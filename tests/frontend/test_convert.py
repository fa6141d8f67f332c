# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""The shapely and ezdxf converters and the shapely / numpy results, against a
real pocketd (run by frontend_harness.py, which skips this suite loudly when
python3-shapely, python3-ezdxf or python3-numpy is missing).

The references are independent of the package: shapely's (GEOS's) distances
and negative buffers, and ezdxf's own flattening of the entities.
"""

import math
import os
import unittest
import warnings

import ezdxf
import numpy as np
from shapely.geometry import LineString, MultiPolygon, Point, Polygon, box
from shapely.ops import polygonize, unary_union

import pocketing

ADDRESS = os.environ["POCKETING_TEST_ADDRESS"]


def check_level_against(test, level, region, distance_tolerance, area_tolerance):
    """Every contour point at contour_offset from region's edges; the level's
    region (Level.to_shapely) is region.buffer(-offset) up to area_tolerance
    (relative); returns the worst distance error."""
    worst = 0.0
    edges = region.boundary
    for c in level.contours:
        for p in c.points:
            worst = max(worst, abs(edges.distance(Point(p)) - level.contour_offset))
    test.assertLess(worst, distance_tolerance, f"level {level.index}")
    mine = level.to_shapely()
    test.assertIsInstance(mine, MultiPolygon)
    test.assertTrue(mine.is_valid)
    test.assertEqual(len(mine.geoms), sum(not c.is_hole for c in level.contours))
    test.assertEqual(sum(len(g.interiors) for g in mine.geoms), sum(c.is_hole for c in level.contours))
    reference = region.buffer(-level.offset, resolution=256)
    test.assertLess(mine.symmetric_difference(reference).area / reference.area, area_tolerance,
                    f"level {level.index} at {level.offset}")
    return worst


class ShapelyTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.client = pocketing.Client(ADDRESS, timeout=120)

    @classmethod
    def tearDownClass(cls):
        cls.client.close()

    def test_polygon_with_holes(self):
        region = Polygon([(0, 0), (100, 0), (100, 70), (0, 70)],
                         [[(20, 20), (45, 20), (45, 50), (20, 50)], [(60, 15), (85, 30), (65, 55)]])
        pocket = pocketing.pocket_from_shapely(region)
        self.assertEqual(len(pocket.islands), 2)
        self.assertEqual([s.WhichOneof("curve") for s in pocket.boundary.segments], ["polyline"])
        self.assertAlmostEqual(pocketing.pocket_to_shapely(pocket).area, region.area, places=9)
        # The Polygon goes straight into generate().
        stream = self.client.generate(region, tool_radius=2, stepover=3.5, label="shapely")
        levels = list(stream.levels())
        self.assertGreater(len(levels), 3)
        worst = max(check_level_against(self, l, region, 1e-6, 2e-4) for l in levels)
        # The islands merge with the walls at some level: loop counts go down.
        counts = [len(l.contours) for l in levels]
        self.assertEqual(counts[0], 3)
        self.assertLess(counts[-1], counts[0])
        print(f"\n  shapely polygon: {len(levels)} levels {counts}, worst |distance - offset| = {worst:.2e}")

    def test_multipolygon_and_bad_input(self):
        two = MultiPolygon([box(0, 0, 10, 10), box(20, 0, 30, 10)])
        pockets = pocketing.pockets_from_shapely(two)
        self.assertEqual(len(pockets), 2)
        with self.assertRaises(TypeError):
            pocketing.pocket_from_shapely(two)
        with self.assertRaises(TypeError):
            pocketing.pocket_from_shapely(LineString([(0, 0), (1, 1)]))
        with self.assertRaises(ValueError):
            pocketing.pocket_from_shapely(Polygon())

    def test_numpy_and_shapely_results(self):
        region = Polygon([(0, 0), (60, 0), (60, 40), (0, 40)], [[(25, 15), (35, 15), (35, 25), (25, 25)]])
        stream = self.client.generate(region, tool_radius=2, stepover=3, machining={})
        events = list(stream)
        level = next(e for e in events if isinstance(e, pocketing.Level))
        arrays = level.to_numpy()
        self.assertEqual(len(arrays), len(level.contours))
        for a, c in zip(arrays, level.contours):
            self.assertEqual(a.dtype, np.float64)
            self.assertEqual(a.shape, (len(c.points), 2))
            np.testing.assert_array_equal(a, np.array(c.points))
            closed = c.to_numpy(closed=True)
            np.testing.assert_array_equal(closed[0], closed[-1])
            ring = c.to_shapely()
            self.assertTrue(ring.is_ring)
            self.assertEqual(ring.is_ccw, not c.is_hole)
        passes = [p for e in events if isinstance(e, pocketing.Passes) for p in e.passes]
        self.assertTrue(passes)
        for p in passes:
            a = p.to_numpy()
            self.assertEqual(a.shape[1], 2)
            g = p.to_shapely()
            if p.closed:
                np.testing.assert_array_equal(a[0], a[-1])
                self.assertTrue(g.is_ring)
            # Every pass keeps the tool inside the pocket: its centre path at
            # least tool_radius from the walls (within the tolerance).
            self.assertTrue(region.buffer(-2 + 1e-3).covers(g), f"pass {p.index}")


def build_drawing():
    """A DXF drawing as a CAD program writes one (ezdxf): an outer boundary of
    LINEs (one drawn backwards) and an ARC, a slot island as a closed
    LWPOLYLINE with bulges, a SPLINE island, a TEXT and a stray LINE."""
    doc = ezdxf.new()
    msp = doc.modelspace()
    msp.add_line((0, 0), (100, 0))
    msp.add_arc((100, 30), 30, 270, 90)  # (100, 0) counter-clockwise to (100, 60)
    msp.add_line((100, 60), (0, 60))
    msp.add_line((0, 0), (0, 60))  # backwards: (0, 60) -> (0, 0) in the chain
    msp.add_lwpolyline([(20, 25, 0), (40, 25, 1), (40, 35, 0), (20, 35, 1)], format="xyb", close=True)
    spline = msp.add_open_spline([(75, 20), (88, 20), (88, 40), (62, 40), (62, 20), (75, 20)], degree=3)
    msp.add_text("POCKET", dxfattribs={"insert": (5, 5)})
    msp.add_line((10, 50), (15, 52))  # stray: closes nothing
    return doc, msp, spline


def _flatten_entity(e, sagitta):
    """Points along one entity by ezdxf's own geometry: exact circle points for
    arcs (LWPOLYLINE bulges via its virtual LINE and ARC entities), ezdxf's
    B-spline evaluation for splines."""
    t = e.dxftype()
    if t == "LINE":
        return [[(e.dxf.start.x, e.dxf.start.y), (e.dxf.end.x, e.dxf.end.y)]]
    if t == "ARC":
        return [[(v.x, v.y) for v in e.flattening(sagitta)]]
    if t == "SPLINE":
        return [[(v.x, v.y) for v in e.flattening(sagitta)]]
    if t == "LWPOLYLINE":
        return [pts for sub in e.virtual_entities() for pts in _flatten_entity(sub, sagitta)]
    return []


def reference_region(msp, sagitta=1e-6):
    """The drawing's pocket from ezdxf's own geometry, shapely's polygonize and
    even-odd of the loops: independent of pocketing.convert. Points are
    rounded to 1e-9 so that pieces meet exactly."""
    lines = []
    for e in msp:
        for pts in _flatten_entity(e, sagitta):
            lines.append(LineString([(round(x, 9), round(y, 9)) for x, y in pts]))
    polys = sorted(polygonize(unary_union(lines)), key=lambda p: -p.area)
    outer = Polygon(polys[0].exterior)
    islands = [Polygon(p.exterior) for p in polys[1:] if outer.contains(p.representative_point())
               and not any(Polygon(q.exterior).contains(p) for q in polys[1:] if q is not p)]
    return outer.difference(unary_union(islands)), polys


class EzdxfTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.client = pocketing.Client(ADDRESS, timeout=120)

    @classmethod
    def tearDownClass(cls):
        cls.client.close()

    def test_entities_to_pocket(self):
        doc, msp, spline = build_drawing()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            pockets = pocketing.pockets_from_ezdxf(msp)
        messages = [str(w.message) for w in caught]
        self.assertTrue(any("TEXT" in m and "unsupported" in m for m in messages), messages)
        self.assertTrue(any("open chain" in m and "LINE" in m for m in messages), messages)
        self.assertEqual(len(pockets), 1)
        pocket = pockets[0]
        self.assertEqual(sorted({s.WhichOneof("curve") for s in pocket.boundary.segments}), ["arc", "line"])
        self.assertEqual(len(pocket.boundary.segments), 4)
        kinds = sorted(tuple(s.WhichOneof("curve") for s in i.segments) for i in pocket.islands)
        self.assertEqual(kinds, [("nurbs",), ("polyline",)])
        slot = next(i for i in pocket.islands if i.segments[0].WhichOneof("curve") == "polyline")
        self.assertEqual(list(slot.segments[0].polyline.bulges), [0, 1, 0, 1])
        nurbs = next(i for i in pocket.islands if i.segments[0].WhichOneof("curve") == "nurbs").segments[0].nurbs
        self.assertEqual(nurbs.degree, 3)
        self.assertEqual(len(nurbs.control_points), 6)
        self.assertEqual(len(nurbs.knots), 10)
        # Same area as ezdxf's own flattening (bulge directions, arc sweep, spline).
        region, _ = reference_region(msp)
        mine = pocketing.pocket_to_shapely(pocket, chord=1e-5)
        self.assertLess(abs(mine.area - region.area) / region.area, 1e-5)
        self.assertLess(mine.symmetric_difference(region).area / region.area, 1e-5)

    def test_drawing_through_pocketd(self):
        doc, msp, _ = build_drawing()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            (pocket,) = pocketing.pockets_from_ezdxf(msp)
        region, _ = reference_region(msp)
        stream = self.client.generate(pocket, tool_radius=2.5, stepover=4, label="ezdxf")
        levels = list(stream.levels())
        self.assertGreater(len(levels), 3)
        # Distances to ezdxf's flattening (sagitta 1e-6) of the exact curves the
        # server offsets: equal to the offset within that.
        worst = max(check_level_against(self, l, region, 1e-5, 5e-4) for l in levels)
        self.assertEqual(len(levels[0].contours), 3)
        self.assertFalse(any(l.topology_unresolved for l in levels))
        print(f"\n  ezdxf drawing: {len(levels)} levels, worst |distance - offset| = {worst:.2e}")

    def test_mirrored_arc_and_no_loop(self):
        doc = ezdxf.new()
        msp = doc.modelspace()
        # A circle in a mirrored OCS (extrusion -z) is the circle about (-cx, cy).
        msp.add_circle((10, 5), 3, dxfattribs={"extrusion": (0, 0, -1)})
        (pocket,) = pocketing.pockets_from_ezdxf(msp)
        arc = pocket.boundary.segments[0].arc
        self.assertEqual((arc.center.x, arc.center.y, arc.radius), (-10, 5, 3))
        self.assertAlmostEqual(abs(arc.sweep_angle), 2 * math.pi)
        only_line = ezdxf.new().modelspace()
        only_line.add_line((0, 0), (1, 0))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            with self.assertRaises(ValueError):
                pocketing.pockets_from_ezdxf(only_line)


if __name__ == "__main__":
    unittest.main()
