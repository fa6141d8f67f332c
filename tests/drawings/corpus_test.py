#!/usr/bin/python3
# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""corpus_test: the drawing corpus, checked independently of our readers.

For each drawing (written at test time by ezdxf, or by hand from known
shapes for SVG, plus a few files written by other programs), runs

  pocket generate --input F --tool-radius R --stepover S --output OUT.jsonl

(embedded), reads every level's contours (and any machining passes) back from
the JSON lines and checks them with shapely (GEOS) against the region built
from the drawing without our readers: ezdxf itself explodes block references
(INSERT, MINSERT, nested blocks; ezdxf.disassemble.recursive_decompose) and
flattens every curve (ezdxf.path); SVG regions are built from the shapes the
generator wrote. The expected semantics (client/drawing.h, core/region.h):
DXF loops fill by even-odd, a loop drawn twice counts once, open or
degenerate pieces are skipped with a warning naming them (--strict refuses,
naming them), SVG subpaths of one element fill by the element's fill-rule and
an element nested in another is an island (examples/plate.svg).

Checked per case, each a property a wrong toolpath fails:
  - the exit status, and the warnings / messages on stderr naming the piece;
  - every toolpath polyline (level contours, passes) lies in the region and
    keeps at least R - TOL from its boundary (the tool disc stays inside) and
    from every island;
  - the first level (offset R) bounds the region eroded by R (up to COVER
    per unit of perimeter): nothing of the pocket is missing;
  - one job per expected pocket, and no two pockets' toolpaths come closer
    than 2R - 2 TOL (discs of two pockets never overlap).

Usage: corpus_test.py --pocket PATH [--source-dir DIR] [--only NAME] [--keep]
Prints one PASS/FAIL line per case and 'N passed, N failed'; exit 1 on any
failure. Runs with Debian's /usr/bin/python3 (python3-ezdxf, python3-shapely).
"""

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

try:
    import ezdxf
    from ezdxf import disassemble
    from ezdxf import path as ezpath
    from ezdxf import recover
    from shapely import affinity
    from shapely.geometry import LineString, MultiLineString, Point, Polygon
    from shapely.geometry import box as shapely_box
    from shapely.ops import polygonize, unary_union
except ImportError as error:  # pragma: no cover
    sys.stderr.write(
        "corpus_test: %s: run with Debian's /usr/bin/python3 and install "
        "python3-ezdxf python3-shapely (scripts/install-deps.sh)\n" % error)
    sys.exit(1)

# TOL: slack of every distance check (mm): the exact scheme's points are
# within the tolerance 1e-3 of the true offset; the expected region's curves
# are flattened to FLAT.
TOL = 0.005
FLAT = 1e-4
# COVER: allowed area between the first level and the eroded region, per mm
# of the eroded region's perimeter (shapely's buffer is a polygon).
COVER = 0.02
# RUN_TIMEOUT bounds one pocket run (s).
RUN_TIMEOUT = 60


# ---------------------------------------------------------------- geometry


def xor_all(polys):
    """Even-odd union of polygons (the symmetric difference, folded)."""
    region = Polygon()
    for p in polys:
        region = region.symmetric_difference(p)
    return region


def components(geom):
    if geom.is_empty:
        return []
    return list(geom.geoms) if hasattr(geom, "geoms") else [geom]


def entity_ring(entity):
    """The closed ring of a closed DXF entity in WCS, flattened by ezdxf."""
    pts = [(v.x, v.y) for v in ezpath.make_path(entity).flattening(FLAT)]
    poly = Polygon(pts)
    if not poly.is_valid:
        poly = poly.buffer(0)
    return poly


def exploded(entities):
    """The primitives of `entities`, block references exploded by ezdxf."""
    return list(disassemble.recursive_decompose(entities))


def rect(x0, y0, x1, y1):
    return shapely_box(min(x0, x1), min(y0, y1), max(x0, x1), max(y0, y1))


def disc(x, y, r):
    return Point(x, y).buffer(r, resolution=256)


# ----------------------------------------------------------- the pocket run


class Job:
    def __init__(self):
        self.levels = []   # (index, offset, [(points, is_hole)])
        self.passes = []   # [points]
        self.summary = None

    def polylines(self):
        for _, _, contours in self.levels:
            for pts, _ in contours:
                yield pts, True
        for pts in self.passes:
            yield pts, False


def read_jobs(path):
    jobs = []
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            if not line.strip():
                continue
            event = json.loads(line)
            if "accepted" in event:
                jobs.append(Job())
                continue
            if not jobs:
                raise AssertionError("JSON line %d comes before any 'accepted' event" % n)
            job = jobs[-1]

            def pts(seq):
                return [(p.get("x", 0.0), p.get("y", 0.0)) for p in seq]
            if "level" in event:
                lv = event["level"]
                job.levels.append((lv.get("index", 0), lv.get("offset", 0.0),
                                   [(pts(c.get("points", [])), c.get("isHole", False))
                                    for c in lv.get("contours", [])]))
            elif "passes" in event:
                for p in event["passes"].get("passes", []):
                    job.passes.append(pts(p.get("points", [])))
            elif "summary" in event:
                job.summary = event["summary"]
    return jobs


def run_pocket(pocket, drawing, out_dir, radius, stepover, extra):
    jsonl = os.path.join(out_dir, os.path.basename(drawing) + ".%d.jsonl" % len(os.listdir(out_dir)))
    cmd = [pocket, "generate", "--input", drawing, "--tool-radius", repr(radius),
           "--stepover", repr(stepover), "--output", jsonl] + list(extra)
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=RUN_TIMEOUT)
    except subprocess.TimeoutExpired:
        raise AssertionError("%s did not finish within %d s" % (" ".join(cmd), RUN_TIMEOUT))
    jobs = read_jobs(jsonl) if os.path.exists(jsonl) else None
    return proc.returncode, proc.stderr, jobs


# ------------------------------------------------------------ expectations


class Case:
    """One drawing run and what must come out of it.

    exit: the exit status, "nonzero", or a tuple of the statuses allowed (the
      toolpath is then checked only when the status is 0).
    region: the region the pockets must fill (None: no toolpath check).
    islands: [(name, geometry)] the toolpath must keep R from.
    jobs: the number of jobs the JSON lines must hold (None: not checked).
    stderr: [(description, predicate(stderr))] that must hold.
    then: a function(stderr) -> Case for a second run (the gap case).
    cover: check that the first level bounds region eroded by R.
    """

    def __init__(self, name, path, radius, stepover, extra=(), exit=0, region=None,
                 islands=(), jobs=None, stderr=(), then=None, cover=True, max_jobs=None):
        self.name, self.path, self.radius, self.stepover = name, path, radius, stepover
        self.extra, self.exit, self.region, self.islands = list(extra), exit, region, list(islands)
        self.jobs, self.stderr, self.then, self.cover = jobs, list(stderr), then, cover
        self.max_jobs = max_jobs


def names_line(kind, words, warning):
    """A predicate: some stderr line (a warning when `warning`) contains
    every alternative group of `words` (each a list of alternatives)."""
    def check(text):
        for line in text.splitlines():
            low = line.lower()
            if warning and "warning" not in low:
                continue
            if all(any(w.lower() in low for w in alts) for alts in words):
                return True
        return False
    desc = "%s naming %s" % (kind, " and ".join("/".join(a) for a in words))
    return (desc, check)


def dxf_entity_place(path, handle):
    """(type, [line numbers]) of the entity with `handle` in a DXF file: the
    lines from its '0' group code to the next one, so that a message naming
    any of them (or the handle) names the entity."""
    with open(path, encoding="utf-8", errors="replace") as f:
        lines = [l.strip() for l in f.read().splitlines()]
    for i in range(0, len(lines) - 1, 2):
        if lines[i] == "5" and lines[i + 1].upper() == handle.upper():
            start = i
            while start >= 2 and lines[start] != "0":
                start -= 2
            end = i
            while end + 2 < len(lines) and lines[end] != "0":
                end += 2
            if lines[end] == "0" and end > i:
                end -= 1
            return lines[start + 1], list(range(start + 1, end + 2))
    raise AssertionError("handle %s not in %s" % (handle, path))


def names_dxf_entity(path, entity, warning=True):
    kind, numbers = dxf_entity_place(path, entity.dxf.handle)
    where = [str(n) for n in numbers] + [entity.dxf.handle]
    pred_desc = "%s naming %s (handle %s or a line in %d..%d)" % (
        "a warning" if warning else "a message", kind, entity.dxf.handle, numbers[0], numbers[-1])

    def check(text):
        for line in text.splitlines():
            if warning and "warning" not in line.lower():
                continue
            if kind.lower() not in line.lower():
                continue
            if any(re.search(r"(?<![0-9A-Fa-f])%s(?![0-9A-Fa-f])" % re.escape(w), line)
                   for w in where):
                return True
        return False
    return (pred_desc, check)


def no_warning():
    return ("no warning on stderr", lambda text: "warning" not in text.lower())


# -------------------------------------------------------------- the checks


def check_case(case, pocket, out_dir, failures):
    code, err, jobs = run_pocket(pocket, case.path, out_dir, case.radius, case.stepover,
                                 case.extra)
    r = case.radius

    def fail(msg):
        failures.append(msg)

    if case.exit == "nonzero":
        if code == 0:
            fail("exit status 0, expected non-zero")
    elif isinstance(case.exit, tuple):
        if code not in case.exit:
            fail("exit status %d, expected one of %s" % (code, case.exit))
    elif code != case.exit:
        fail("exit status %d, expected %d" % (code, case.exit))
    if code < 0:
        fail("pocket died of signal %d" % -code)
    for desc, pred in case.stderr:
        if not pred(err):
            fail("stderr lacks %s" % desc)
    if failures:
        failures.append("stderr was: " + (err.strip()[-1500:] or "(empty)"))

    if case.region is not None and (code == 0 or not isinstance(case.exit, tuple)):
        if jobs is None:
            fail("no JSON lines written")
            jobs = []
        if case.jobs is not None and len(jobs) != case.jobs:
            fail("%d jobs in the JSON lines, expected %d (one per pocket)" % (len(jobs),
                                                                            case.jobs))
        if case.max_jobs is not None and len(jobs) > case.max_jobs:
            fail("%d jobs in the JSON lines, expected at most %d" % (len(jobs), case.max_jobs))
        region = case.region
        boundary = region.boundary
        grown = region.buffer(TOL, resolution=64)
        worst_in, worst_island = None, None
        lines_per_job = []
        outside = 0
        for k, job in enumerate(jobs):
            lines = []
            for pts, closed in job.polylines():
                if len(pts) < 2:
                    continue
                line = LineString(pts + [pts[0]] if closed else pts)
                lines.append(line)
                if not grown.covers(line):
                    outside += 1
                    if outside <= 3:
                        fail("job %d: a toolpath near (%.3f, %.3f) leaves the region" %
                             (k + 1, pts[0][0], pts[0][1]))
                    continue
                d = boundary.distance(line)
                if d < r - TOL and (worst_in is None or d < worst_in[0]):
                    worst_in = (d, k, pts[0])
                for name, island in case.islands:
                    di = island.distance(line)
                    if di < r - TOL and (worst_island is None or di < worst_island[0]):
                        worst_island = (di, k, name)
            lines_per_job.append(lines)
        if outside > 3:
            fail("... %d toolpaths in all leave the region" % outside)
        if worst_in:
            fail("job %d: the tool (R %g) comes within %.4f of the region's boundary "
                 "(toolpath at (%.3f, %.3f))" % (worst_in[1] + 1, r, worst_in[0],
                                                  worst_in[2][0], worst_in[2][1]))
        if worst_island:
            fail("job %d: the tool (R %g) comes within %.4f of island %s" %
                 (worst_island[1] + 1, r, worst_island[0], worst_island[2]))
        for i in range(len(lines_per_job)):
            for j in range(i + 1, len(lines_per_job)):
                if lines_per_job[i] and lines_per_job[j]:
                    d = MultiLineString(lines_per_job[i]).distance(
                        MultiLineString(lines_per_job[j]))
                    if d < 2 * r - 2 * TOL:
                        fail("jobs %d and %d overlap: their toolpaths are %.4f apart "
                             "(< 2R = %g)" % (i + 1, j + 1, d, 2 * r))
        if case.cover:
            eroded = region.buffer(-r, resolution=128)
            rings = []
            for job in jobs:
                for index, _, contours in job.levels:
                    if index == 0:
                        for pts, _ in contours:
                            if len(pts) >= 3:
                                rings.append(Polygon(pts).buffer(0))
            cut = xor_all(rings)
            missing = eroded.difference(cut).area
            extra = cut.difference(eroded).area
            allowed = COVER * max(eroded.length, 1.0)
            if missing > allowed:
                fail("the first level misses %.3f mm^2 of the region eroded by R "
                     "(allowed %.3f): part of the pocket is not cut" % (missing, allowed))
            if extra > allowed:
                fail("the first level encloses %.3f mm^2 outside the region eroded by R "
                     "(allowed %.3f)" % (extra, allowed))
    if case.then is not None and not failures:
        follow = case.then(err)
        if isinstance(follow, str):
            fail(follow)
        else:
            sub = []
            check_case(follow, pocket, out_dir, sub)
            failures.extend("then %s: %s" % (follow.name, m) for m in sub)


# ------------------------------------------------------------ DXF drawings


def new_doc():
    doc = ezdxf.new("R2010", setup=True)
    doc.units = ezdxf.units.MM
    return doc, doc.modelspace()


def rect_lwpolyline(msp, x0, y0, x1, y1, **attribs):
    return msp.add_lwpolyline([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], close=True,
                              dxfattribs=attribs)


def dxf_blocks_plate(d):
    doc, msp = new_doc()
    plate = rect_lwpolyline(msp, 0, 0, 200, 120)
    hole = doc.blocks.new("HOLE")
    hole.add_circle((0, 0), 4)
    key = doc.blocks.new("KEY")  # asymmetric: rotation and mirror show
    key.add_lwpolyline([(-4, -3, 0), (6, -3, 0), (6, 1, 0.6), (1, 4, 0), (-4, 4, 0)],
                       format="xyb", close=True)
    msp.add_blockref("HOLE", (20, 20), dxfattribs={"xscale": 1.5, "yscale": 1.5})
    msp.add_blockref("KEY", (60, 25), dxfattribs={"rotation": 30})
    msp.add_blockref("KEY", (100, 25), dxfattribs={"xscale": -1, "rotation": 15})
    msp.add_blockref("KEY", (140, 25), dxfattribs={"xscale": 1.25, "yscale": -1.25,
                                                   "rotation": -40})
    msp.add_blockref("HOLE", (175, 25), dxfattribs={"xscale": 2, "yscale": 1.25})
    grid = msp.add_blockref("HOLE", (40, 70), dxfattribs={"xscale": 0.8, "yscale": 0.8})
    grid.grid(size=(2, 4), spacing=(25, 30))  # MINSERT: 2 rows, 4 columns
    path = os.path.join(d, "blocks_plate.dxf")
    doc.saveas(path)
    doc = ezdxf.readfile(path)
    parts = [e for e in exploded(doc.modelspace()) if e.dxf.handle != plate.dxf.handle]
    holes = [("%s from a block" % e.dxftype(), entity_ring(e)) for e in parts]
    if len(holes) != 13:
        raise AssertionError("ezdxf exploded %d holes, expected 13" % len(holes))
    region = xor_all([rect(0, 0, 200, 120)] + [h for _, h in holes])
    return [Case("blocks_plate", path, 2.0, 3.0, region=region, islands=holes, jobs=1)]


def dxf_nested_blocks(d):
    doc, msp = new_doc()
    plate = rect_lwpolyline(msp, 0, 0, 140, 90)
    inner = doc.blocks.new("INNER")
    inner.add_circle((0, 0), 3)
    outer = doc.blocks.new("OUTER")
    outer.add_blockref("INNER", (0, 0))
    outer.add_blockref("INNER", (14, 0), dxfattribs={"xscale": 0.6, "yscale": 0.6})
    outer.add_lwpolyline([(-3, 8), (3, 8), (3, 12), (-3, 12)], close=True)
    msp.add_blockref("OUTER", (30, 30), dxfattribs={"rotation": 45})
    msp.add_blockref("OUTER", (95, 40), dxfattribs={"xscale": -1.5, "yscale": 1.5})
    path = os.path.join(d, "nested_blocks.dxf")
    doc.saveas(path)
    doc = ezdxf.readfile(path)
    parts = [e for e in exploded(doc.modelspace()) if e.dxf.handle != plate.dxf.handle]
    holes = [("%s from a nested block" % e.dxftype(), entity_ring(e)) for e in parts]
    if len(holes) != 6:
        raise AssertionError("ezdxf exploded %d holes, expected 6" % len(holes))
    region = xor_all([rect(0, 0, 140, 90)] + [h for _, h in holes])
    return [Case("nested_blocks", path, 1.5, 2.0, region=region, islands=holes, jobs=1)]


def dxf_polys_case(d, name, polys_fn, radius=2.0, stepover=3.0):
    doc, msp = new_doc()
    ents = polys_fn(msp)
    path = os.path.join(d, name + ".dxf")
    doc.saveas(path)
    doc = ezdxf.readfile(path)
    region = xor_all([entity_ring(e) for e in exploded(doc.modelspace())])
    n = len(components(region))
    return [Case(name, path, radius, stepover, region=region, jobs=n)]


def dxf_two_rectangles(d):
    return dxf_polys_case(d, "two_rectangles", lambda msp: [
        rect_lwpolyline(msp, 0, 0, 60, 40), rect_lwpolyline(msp, 30, 20, 90, 60)])


def dxf_card_three_times(d):
    return dxf_polys_case(d, "card_three_times", lambda msp: [
        rect_lwpolyline(msp, dx, dy, 85.6 + dx, 54 + dy)
        for dx, dy in ((0, 0), (0.4, 0.3), (0.8, 0.6))])


def dxf_shadow_outline(d):
    def outline(msp, dx, dy):
        # an 80 x 50 part with two rounded corners (bulges)
        b = math.tan(math.pi / 8)
        return msp.add_lwpolyline(
            [(dx, dy, 0), (70 + dx, dy, b), (80 + dx, 10 + dy, 0), (80 + dx, 50 + dy, 0),
             (10 + dx, 50 + dy, b), (dx, 40 + dy, 0)], format="xyb", close=True)
    # The drop shadow crosses the outline: even-odd leaves two L-shaped bands
    # 3 wide, which a tool of R 1 cuts.
    return dxf_polys_case(d, "shadow_outline", lambda msp: [outline(msp, 0, 0),
                                                            outline(msp, 3, -3)],
                          radius=1.0, stepover=1.5)


def dxf_stray_centre_line(d):
    doc, msp = new_doc()
    rect_lwpolyline(msp, 0, 0, 100, 60)
    msp.add_circle((50, 30), 10)
    line = msp.add_line((-10, 30), (110, 30), dxfattribs={"linetype": "CENTER"})
    path = os.path.join(d, "stray_centre_line.dxf")
    doc.saveas(path)
    island = disc(50, 30, 10)
    region = rect(0, 0, 100, 60).difference(island)
    named = names_dxf_entity(path, line)
    return [Case("stray_centre_line", path, 2.0, 3.0, region=region, jobs=1,
                 islands=[("CIRCLE", island)], stderr=[named]),
            Case("stray_centre_line_strict", path, 2.0, 3.0, extra=["--strict"], exit="nonzero",
                 stderr=[names_dxf_entity(path, line, warning=False)])]


def dxf_circle_twice(d):
    doc, msp = new_doc()
    rect_lwpolyline(msp, 0, 0, 100, 60)
    msp.add_circle((30, 30), 8)
    msp.add_circle((30, 30), 8)
    path = os.path.join(d, "circle_twice.dxf")
    doc.saveas(path)
    island = disc(30, 30, 8)
    region = rect(0, 0, 100, 60).difference(island)
    return [Case("circle_twice", path, 2.0, 3.0, region=region, jobs=1,
                 islands=[("CIRCLE", island)],
                 stderr=[names_line("a warning", [["circle"], ["twice", "duplicate", "same"]],
                                    True)]),
            # A circle drawn twice is one loop, not a stray: --strict keeps it
            # (the drawing is unambiguous) and still says so.
            Case("circle_twice_strict", path, 2.0, 3.0, extra=["--strict"], region=region,
                 jobs=1, islands=[("CIRCLE", island)],
                 stderr=[names_line("a warning", [["circle"], ["twice", "duplicate", "same"]],
                                    True)])]


def lines_rect(msp, x0, y0, x1, y1, gap=0.0):
    msp.add_line((x0, y0), (x1, y0))
    msp.add_line((x1, y0), (x1, y1))
    msp.add_line((x1, y1), (x0, y1))
    return msp.add_line((x0, y1), (x0, y0 + gap))


def dxf_t_junction(d):
    doc, msp = new_doc()
    lines_rect(msp, 0, 0, 80, 50)
    stem = msp.add_line((40, 0), (40, 25))  # meets the bottom edge mid-span
    path = os.path.join(d, "t_junction.dxf")
    doc.saveas(path)
    region = rect(0, 0, 80, 50)
    return [Case("t_junction", path, 2.0, 3.0, region=region, jobs=1,
                 stderr=[names_dxf_entity(path, stem)]),
            Case("t_junction_strict", path, 2.0, 3.0, extra=["--strict"], exit="nonzero",
                 stderr=[names_dxf_entity(path, stem, warning=False)])]


def dxf_gap(d):
    doc, msp = new_doc()
    gap = 0.003  # 3x the default tolerance 0.001
    lines_rect(msp, 0, 0, 60, 40, gap=gap)
    path = os.path.join(d, "gap_3x_tolerance.dxf")
    doc.saveas(path)

    def then(err):
        values = [float(m) for m in re.findall(r"--tolerance[= ]([0-9.]+(?:e-?[0-9]+)?)", err)]
        good = [v for v in values if gap <= v <= 10 * gap]
        if not good:
            return ("the refusal names no --tolerance in [%g, %g] that closes the gap "
                    "(found %s)" % (gap, 10 * gap, values))
        return Case("gap_with_named_tolerance", path, 2.0, 3.0,
                    extra=["--tolerance", repr(good[0])], region=rect(0, 0, 60, 40), jobs=1)
    return [Case("gap_3x_tolerance", path, 2.0, 3.0, exit="nonzero",
                 stderr=[("a message naming --tolerance",
                          lambda t: "--tolerance" in t)], then=then)]


def dxf_zero_radius_arc(d):
    doc, msp = new_doc()
    rect_lwpolyline(msp, 0, 0, 60, 40)
    arc = msp.add_arc((30, 20), 0.0, 0, 90)
    path = os.path.join(d, "zero_radius_arc.dxf")
    doc.saveas(path)
    return [Case("zero_radius_arc", path, 2.0, 3.0, region=rect(0, 0, 60, 40), jobs=1,
                 stderr=[names_dxf_entity(path, arc)]),
            Case("zero_radius_arc_strict", path, 2.0, 3.0, extra=["--strict"], exit="nonzero",
                 stderr=[names_dxf_entity(path, arc, warning=False)])]


def dxf_partial(d):
    doc, msp = new_doc()
    rect_lwpolyline(msp, 0, 0, 20, 20)
    rect_lwpolyline(msp, 100, 0, 500, 400)
    path = os.path.join(d, "partial.dxf")
    doc.saveas(path)
    # The grid h = 0.25 fits the small pocket (about 90^2 nodes) in 100000
    # nodes, not the large one (about 1600^2): its job is refused.
    region = rect(0, 0, 20, 20)
    return [Case("partial_results", path, 2.0, 3.0,
                 extra=["--grid", "0.25", "--max-grid-nodes", "100000"], exit=1,
                 region=region, jobs=1,
                 stderr=[names_line("a message", [["failed"], ["2 of 2", "#2"]], False),
                         ("no message that pocket 1 failed",
                          lambda t: not re.search(r"pocket 1 of 2[^\n]*failed", t))])]


# ------------------------------------------------------------ SVG drawings


def svg_doc(width, height, body):
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            '<svg xmlns="http://www.w3.org/2000/svg" '
            'xmlns:xlink="http://www.w3.org/1999/xlink" '
            'width="%gmm" height="%gmm" viewBox="0 0 %g %g">\n%s\n</svg>\n'
            % (width, height, width, height, body))


def to_mm(geom, height):
    """SVG user units (1 mm, y down) to the reader's mm with y up."""
    return affinity.translate(affinity.scale(geom, 1, -1, origin=(0, 0)), 0, height)


def svg_use_holes(d):
    w, h = 120, 80
    body = """
  <defs>
    <circle id="hole" cx="0" cy="0" r="4"/>
    <symbol id="slot">
      <path d="M 2 0 H 14 A 2 2 0 0 1 14 4 H 2 A 2 2 0 0 1 2 0 Z"/>
    </symbol>
  </defs>
  <path id="plate" d="M 0 0 H 120 V 80 H 0 Z" fill="#ddd"/>
  <use id="u1" href="#hole" x="20" y="20"/>
  <use id="u2" xlink:href="#hole" transform="translate(40 60) scale(1.5)"/>
  <use id="u3" href="#slot" x="62" y="38" transform="rotate(30 70 40)"/>
  <g transform="translate(100 20)"><use id="u4" href="#hole" x="0" y="5"/></g>"""
    path = os.path.join(d, "use_holes.svg")
    with open(path, "w", encoding="utf-8") as f:
        f.write(svg_doc(w, h, body))
    # the symbol's content stays inside its viewport (a <symbol> clips)
    slot = LineString([(2, 2), (14, 2)]).buffer(2, resolution=256)
    holes_user = [
        ("u1", disc(20, 20, 4)),
        ("u2", disc(40, 60, 6)),
        ("u3", affinity.rotate(affinity.translate(slot, 62, 38), 30, origin=(70, 40))),
        ("u4", disc(100, 25, 4)),
    ]
    holes = [(n, to_mm(g, h)) for n, g in holes_user]
    region = rect(0, 0, w, h)
    for _, g in holes:
        region = region.difference(g)
    return [Case("svg_use_holes", path, 1.5, 2.0, region=region, islands=holes, jobs=1)]


def svg_fill_rule(d, rule):
    w, h = 110, 80
    # A (10,10)-(60,50) and B (40,30)-(100,70) overlap, both clockwise on
    # screen; C (20,20)-(30,30) inside A only, the same direction; D
    # (85,55)-(95,65) inside B only, reversed.
    data = ("M 10 10 H 60 V 50 H 10 Z M 40 30 H 100 V 70 H 40 Z "
            "M 20 20 H 30 V 30 H 20 Z M 85 55 V 65 H 95 V 55 Z")
    body = '  <path id="shapes" fill-rule="%s" d="%s"/>' % (rule, data)
    path = os.path.join(d, "fill_%s.svg" % rule)
    with open(path, "w", encoding="utf-8") as f:
        f.write(svg_doc(w, h, body))
    a, b, c, dd = (rect(10, 10, 60, 50), rect(40, 30, 100, 70), rect(20, 20, 30, 30),
                   rect(85, 55, 95, 65))
    if rule == "nonzero":
        user = unary_union([a, b]).difference(dd)   # C: winding 2, filled
    else:
        user = xor_all([a, b, c, dd])
    region = to_mm(user, h)
    return [Case("svg_fill_%s" % rule, path, 1.5, 2.0, region=region,
                 jobs=len(components(region)))]


# --------------------------------------- files written by other programs


def parse_ml_path(d_attr):
    """Subpaths of an SVG path made only of absolute M, L and z (what
    matplotlib writes for polygons)."""
    rings, cur = [], []
    for cmd, args in re.findall(r"([MLz])([^MLz]*)", d_attr):
        nums = [float(v) for v in args.replace(",", " ").split()]
        if cmd == "M":
            if cur:
                rings.append(cur)
            cur = [(nums[0], nums[1])]
        elif cmd == "L":
            cur.extend(zip(nums[0::2], nums[1::2]))
        else:
            rings.append(cur)
            cur = []
    if cur:
        rings.append(cur)
    return rings


def fixture_matplotlib_gear(source_dir):
    """tests/drawings/fixtures/matplotlib_gear.svg, written by matplotlib
    3.3.3 (see fixtures/README.md): the figure's frame drawn twice (patch_1,
    patch_2: the same rectangle), a gear outline (patch_3) inside."""
    path = os.path.join(source_dir, "tests", "drawings", "fixtures", "matplotlib_gear.svg")
    with open(path, encoding="utf-8") as f:
        text = f.read()
    ds = re.findall(r'<path[^>]*?\sd="([^"]*)"', text, re.S)
    polys = [Polygon(r) for dd in ds for r in parse_ml_path(dd)]
    if len(polys) != 3:
        raise AssertionError("matplotlib_gear.svg: %d subpaths, expected 3" % len(polys))
    # 345.6pt square with viewBox 0 0 345.6 345.6: a user unit is 1 pt.
    mm_per_pt = 25.4 / 72.0
    frame, gear = polys[0], polys[2]
    user = frame.difference(gear)
    region = affinity.scale(to_mm(user, 345.6), mm_per_pt, mm_per_pt, origin=(0, 0))
    gear_mm = affinity.scale(to_mm(gear, 345.6), mm_per_pt, mm_per_pt, origin=(0, 0))
    return [Case("fixture_matplotlib_gear", path, 2.0, 3.0, region=region, jobs=1,
                 islands=[("gear (patch_3)", gear_mm)])]


LIBRECAD = "/usr/share/librecad/library"


def even_odd_faces(linework):
    """The even-odd region of arbitrary linework: shapely nodes it and
    polygonizes its faces (dangling pieces drop out); a face is inside when
    an even number of other faces' outer rings contain it."""
    faces = list(polygonize(unary_union(linework)))
    inside = []
    for f in faces:
        p = f.representative_point()
        depth = sum(1 for g in faces if g is not f and Polygon(g.exterior).contains(p))
        if depth % 2 == 0:
            inside.append(f)
    return unary_union(inside)


def dxf_linework(path):
    doc, _ = recover.readfile(path)
    lines = []
    for e in exploded(doc.modelspace()):
        try:
            p = ezpath.make_path(e)
        except (TypeError, ValueError):
            continue  # text, points, ...
        pts = [(v.x, v.y) for v in p.flattening(FLAT)]
        if len(pts) >= 2:
            lines.append(LineString(pts))
    return lines


def fixture_librecad(tmp):
    """Two files of librecad-data (GPL: referenced, not committed): a
    closed LWPOLYLINE written by LibreCAD, and t-part.dxf (dxflib, LINE and
    ARC chains, a header with variables after its ENDSEC)."""
    cases = []
    for rel, radius, stepover in (("block/block10.dxf", 1.0, 1.5),
                                  ("misc/t-part.dxf", 1.0, 1.5)):
        path = os.path.join(LIBRECAD, rel)
        region = even_odd_faces(dxf_linework(path))
        if region.is_empty:
            raise AssertionError("%s: shapely finds no closed face" % path)
        # Every face edge bounds the region or an island: the toolpath keeps
        # R from all of them (cover is not checked: the file may hold
        # construction lines the reader rightly skips).
        max_jobs = len(components(region))
        if rel.startswith("misc/"):
            # t-part.dxf's header has variables after its ENDSEC: our reader
            # may refuse it (exit 2) as dxf_input.h allows, naming the line.
            # Its outline meets itself at T-junctions, which shapely nodes and
            # our reader does not (it skips those chains as open, with
            # warnings): the pocket count is not checked.
            max_jobs = None
            exit = (0, 2)
            stderr = [("a refusal (any line that is not a warning) naming line 17",
                       lambda t: "line 17" in t or all(
                           "warning" in l.lower() for l in t.strip().splitlines()))]
        else:
            exit, stderr = 0, []
        cases.append(Case("librecad_" + os.path.splitext(os.path.basename(rel))[0], path,
                          radius, stepover, exit=exit, stderr=stderr, region=region,
                          cover=False, max_jobs=max_jobs))
    return cases


# ------------------------------------------------------------------ main


GENERATED = [dxf_blocks_plate, dxf_nested_blocks, dxf_two_rectangles, dxf_card_three_times,
             dxf_shadow_outline, dxf_stray_centre_line, dxf_circle_twice, dxf_t_junction,
             dxf_gap, dxf_zero_radius_arc, dxf_partial, svg_use_holes,
             lambda d: svg_fill_rule(d, "nonzero"), lambda d: svg_fill_rule(d, "evenodd")]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--pocket", required=True)
    parser.add_argument("--source-dir",
                        default=os.path.dirname(os.path.dirname(os.path.dirname(
                            os.path.abspath(__file__)))))
    parser.add_argument("--only", help="run only cases whose name contains this")
    parser.add_argument("--keep", action="store_true", help="keep the temporary directory")
    args = parser.parse_args()

    tmp = tempfile.mkdtemp(prefix="pocketing-corpus-")
    passed, failed = [], []
    start = time.monotonic()
    try:
        out_dir = os.path.join(tmp, "out")
        os.mkdir(out_dir)
        cases = []
        for make in GENERATED:
            cases.extend(make(tmp))
        cases.extend(fixture_matplotlib_gear(args.source_dir))
        if os.path.isdir(LIBRECAD):
            cases.extend(fixture_librecad(tmp))
        else:
            print("corpus_test: SKIPPED the LibreCAD fixtures: %s is absent "
                  "(apt-get install librecad-data)" % LIBRECAD, flush=True)
        for case in cases:
            if args.only and args.only not in case.name:
                continue
            failures = []
            t0 = time.monotonic()
            try:
                check_case(case, args.pocket, out_dir, failures)
            except AssertionError as error:
                failures.append(str(error))
            took = time.monotonic() - t0
            if failures:
                failed.append(case.name)
                print("FAIL %s (%.1f s)" % (case.name, took))
                for f in failures:
                    print("     " + f.replace("\n", "\n     "))
            else:
                passed.append(case.name)
                print("PASS %s (%.1f s)" % (case.name, took))
            sys.stdout.flush()
    finally:
        if args.keep:
            print("corpus_test: kept %s" % tmp)
        else:
            shutil.rmtree(tmp, ignore_errors=True)
    print("corpus_test: %.1f s" % (time.monotonic() - start))
    print("%d passed, %d failed" % (len(passed), len(failed)))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
