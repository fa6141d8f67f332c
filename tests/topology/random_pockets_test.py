#!/usr/bin/python3
# Copyright 2026 The pocketing Authors. Licensed under the Apache License 2.0.
"""random_pockets_test: issue 22, checked independently with shapely (GEOS).

"Every level's loops right at any grid; a coverage report that cannot miss
material." Drives the built `pocket generate` (embedded mode, a JSON
GenerateToolpathRequest) and reads the JSON lines it writes.

Pockets (seeded, deterministic): random star-shaped polygons about 200
across with 1-4 islands (polygons, some circles), star pockets with acute
outward spikes and inward notches, two blobs joined by a narrow neck just
wider than 2L for one of the levels L, a slot (lines and half circles) with
a round island, and the closed-form circle of radius 100 with three
circular islands (docs/design/certified_topology.md) and the fixture's
variant. Each is run at several grids h (0 = the server's choice, 1, 1.5,
2), R, S = 4, 6 and 3, 4, scheme exact, tolerance 0.001.

Checks per level L (all levels of the run, and the next one R + nS past
the last, which must be empty):

  loops  the number of contours equals the number of boundary loops
         (exteriors + interiors of every component) of the GEOS reference
         P.buffer(-L) (round joins, resolution BUFFER_RES quarter-circle
         segments; arcs flattened with sagitta <= FLAT_SAGITTA). Compared
         only where the reference is stable: the same count at L - STABLE_TOL
         and L + STABLE_TOL (STABLE_TOL = 0.01; the reference's own geometric
         error is < 1e-3 there, see below).
  flag   topology_unresolved is false. A flag is excused (reported, not a
         failure) only where the reference count changes within
         +-FLAG_EXCUSE_TOL = 0.002 (2x the request's tolerance) of L: a level
         through a critical point of the distance (e.g. a tool that exactly
         fits a gap of 2R), which the design leaves flagged on purpose.
  points every output point (contour points, the ends of every line and arc
         segment, the midpoint of every arc) has exact distance L from the
         pocket's boundary within 1e-9 * max(1, L) (exact point-segment and
         point-arc distances in numpy, not GEOS), and lies inside the pocket.

Named issue cases:
  lattice_gap8      square 204 x 204 (= 9 pitches of 20 + 2 radii 4 + 2 gaps
                    of 8) with a 10 x 10 lattice of round islands of radius
                    4, R 3 S 4: the level at 7 has 117 loops (81 cells + 36
                    small loops between two outer islands and the wall,
                    0.42 thick) and ours has the same, 36 of them within 8
                    of the wall.
  lattice_gap6_cov  the same lattice in a 200 x 200 square (gap 6 = 2R), R 3
                    S 4, --plan --clear-residuals: coverage, below.
  island_sq100_cov  100 x 100 square, round island radius 6 at (60, 45), R 5
                    S 9.5, --clear-residuals (issue: a 0.10 mm^2 sliver
                    near (89.8, 40.3) reported as zero).
  three_islands     circle 100, islands radius 11.6714 at 45 (pinch 27.3),
                    R 3 S 4 at h 2 and 1: loops and points (as above).
Further coverage cases: island_sq100_plan (--plan alone: every thick GEOS
piece must be near a reported region), star1_cov, star3_cov (R 4 S 7.5) and
fig10_cov (the 500 x 500 Fig. 10 pocket, R 5 S 9.5, h 1), --clear-residuals.

Coverage (the *_cov cases): the material the tool removes is the union of
discs of radius R + tol (tol: the request's tolerance; the proto's residual
is "farther than tool_radius + tolerance from every tool-centre position")
swept along every pass (its line and arc segments, arcs flattened with
sagitta <= COV_SAGITTA), every stay-down link (a G1 at depth) and every helix
entry (a disc of helix radius + R + tol). GEOS discs are chords, so every
buffer is grown by the chord error bound eps (computed, ~1e-5); the reachable
region is the opening (region.buffer(-(R + eps)).buffer(R)), also taken from
the inside. Uncut = reachable - swept. A piece is "thicker than t" when
piece.buffer(-t/2) is not empty, t = min(max(tol, h / 1024), h * sqrt(2))
with h the coverage grid's spacing from the summary (the proto's Coverage
guarantee). Every such piece must lie within 4 coverage cells of a reported
region's box; with a summary residual area of 0 there must be none.

Usage: random_pockets_test.py --pocket PATH [--quick] [--case NAME]
       [--keep] [--verbose]
Prints a table per case (pocket, h, level, offset, ours, GEOS, result) and
'N checks, N failed'; exit 1 on any failure. Runs with Debian's
/usr/bin/python3 (python3-shapely, python3-numpy).
"""

import argparse
import json
import math
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time

try:
    import numpy as np
    from shapely.geometry import LineString, MultiPolygon, Point, Polygon
    from shapely.ops import polylabel, unary_union
    from shapely.prepared import prep
except ImportError as error:  # pragma: no cover
    sys.stderr.write(
        "random_pockets_test: %s: run with Debian's /usr/bin/python3 and "
        "install python3-shapely python3-numpy\n" % error)
    sys.exit(1)

TOLERANCE = 0.001          # the requests' tolerance
STABLE_TOL = 0.01          # reference count must be the same at L +- this
FLAG_EXCUSE_TOL = 0.002    # a flag is excused if the count changes within this
POINT_TOL = 1e-9           # |phi(point) - L| <= POINT_TOL * max(1, L)
FLAT_SAGITTA = 2e-5        # arcs of the reference region: chord sagitta
BUFFER_RES = 256           # GEOS quarter-circle segments for the offsets
COV_SAGITTA = 1e-5         # pass arcs: chord sagitta
COV_RES = 256              # GEOS quarter-circle segments for the tool discs
TWO_PI = 2.0 * math.pi

# ---------------------------------------------------------------- geometry
# A loop is a list of segments: ('line', (x0, y0), (x1, y1)) or
# ('arc', (cx, cy), r, start_angle, sweep).


def polygon_loop(vertices):
    n = len(vertices)
    return [('line', tuple(map(float, vertices[i])),
             tuple(map(float, vertices[(i + 1) % n]))) for i in range(n)]


def circle_loop(center, radius):
    return [('arc', (float(center[0]), float(center[1])), float(radius), 0.0, TWO_PI)]


def rectangle(x0, y0, x1, y1):
    return polygon_loop([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])


def arc_steps(radius, sweep, sagitta):
    if sagitta >= radius:
        return max(4, int(math.ceil(abs(sweep) / (math.pi / 2))))
    step = 2.0 * math.acos(1.0 - sagitta / radius)
    return max(4, int(math.ceil(abs(sweep) / step)))


def arc_point(seg, t):
    _, c, r, a0, sw = seg
    a = a0 + sw * t
    return (c[0] + r * math.cos(a), c[1] + r * math.sin(a))


def flatten_loop(loop, sagitta):
    """Points of the loop (closed, last != first)."""
    pts = []
    for seg in loop:
        if seg[0] == 'line':
            pts.append(seg[1])
        else:
            n = arc_steps(seg[2], seg[4], sagitta)
            pts.extend(arc_point(seg, k / n) for k in range(n))
    return pts


def flatten_path(segments, sagitta):
    """Points of an open path of segments (every end included)."""
    pts = []
    for seg in segments:
        if seg[0] == 'line':
            if not pts:
                pts.append(seg[1])
            pts.append(seg[2])
        else:
            n = arc_steps(seg[2], seg[4], sagitta)
            start = 0 if not pts else 1
            pts.extend(arc_point(seg, k / n) for k in range(start, n + 1))
    return pts


def region_of(boundary, islands, sagitta=FLAT_SAGITTA):
    outer = Polygon(flatten_loop(boundary, sagitta)).buffer(0)
    holes = [Polygon(flatten_loop(i, sagitta)).buffer(0) for i in islands]
    if holes:
        outer = outer.difference(unary_union(holes))
    return outer


class ExactDistance:
    """Exact unsigned distance to the pocket's boundary curves (numpy)."""

    def __init__(self, loops):
        a, b, arcs = [], [], []
        for loop in loops:
            for seg in loop:
                if seg[0] == 'line':
                    a.append(seg[1])
                    b.append(seg[2])
                else:
                    arcs.append(seg)
        self.a = np.array(a, dtype=float).reshape(-1, 2)
        self.b = np.array(b, dtype=float).reshape(-1, 2)
        self.arcs = arcs
        self.circle_c = np.array([s[1] for s in arcs], dtype=float).reshape(-1, 2)
        self.circle_r = np.array([s[2] for s in arcs], dtype=float)
        full = [abs(s[4]) >= TWO_PI - 1e-12 for s in arcs]
        self.full = np.array(full, dtype=bool)
        self.arc_ends = np.array(
            [arc_point(s, 0.0) for s in arcs] + [arc_point(s, 1.0) for s in arcs],
            dtype=float).reshape(-1, 2)

    def __call__(self, points):
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        out = np.full(len(p), np.inf)
        chunk = max(1, 2000000 // max(1, len(self.a) + len(self.arcs)))
        for s in range(0, len(p), chunk):
            q = p[s:s + chunk]
            best = np.full(len(q), np.inf)
            if len(self.a):
                d = self.b - self.a                                   # (M, 2)
                dd = np.einsum('ij,ij->i', d, d)
                w = q[:, None, :] - self.a[None, :, :]                # (N, M, 2)
                t = np.clip(np.einsum('nmj,mj->nm', w, d) / dd, 0.0, 1.0)
                e = w - t[:, :, None] * d[None, :, :]
                best = np.minimum(best, np.sqrt(np.einsum('nmj,nmj->nm', e, e)).min(axis=1))
            if self.arcs:
                v = q[:, None, :] - self.circle_c[None, :, :]
                rho = np.sqrt(np.einsum('nmj,nmj->nm', v, v))
                radial = np.abs(rho - self.circle_r[None, :])
                ang = np.arctan2(v[:, :, 1], v[:, :, 0])
                inside = np.zeros_like(radial, dtype=bool)
                for k, seg in enumerate(self.arcs):
                    if self.full[k]:
                        inside[:, k] = True
                        continue
                    a0, sw = seg[3], seg[4]
                    lo = a0 if sw > 0 else a0 + sw
                    rel = np.mod(ang[:, k] - lo, TWO_PI)
                    inside[:, k] = rel <= abs(sw)
                radial = np.where(inside, radial, np.inf)
                best = np.minimum(best, radial.min(axis=1))
                if len(self.arc_ends):
                    w = q[:, None, :] - self.arc_ends[None, :, :]
                    best = np.minimum(best, np.sqrt(np.einsum('nmj,nmj->nm', w, w)).min(axis=1))
            out[s:s + chunk] = best
        return out


def count_loops(geom):
    if geom.is_empty:
        return 0
    polys = [geom] if isinstance(geom, Polygon) else [
        g for g in getattr(geom, 'geoms', []) if isinstance(g, Polygon)]
    return sum(1 + len(p.interiors) for p in polys if not p.is_empty)


class Reference:
    def __init__(self, boundary, islands):
        self.region = region_of(boundary, islands)
        self.prepared = prep(self.region.buffer(1e-6))
        self.distance = ExactDistance([boundary] + list(islands))
        self.cache = {}

    def offset(self, L):
        key = round(L, 9)
        if key not in self.cache:
            self.cache[key] = self.region.buffer(-L, resolution=BUFFER_RES, join_style=1)
        return self.cache[key]

    def count(self, L):
        return count_loops(self.offset(L))


# ---------------------------------------------------------------- requests

def seg_json(seg):
    if seg[0] == 'line':
        return {'line': {'start': {'x': seg[1][0], 'y': seg[1][1]},
                         'end': {'x': seg[2][0], 'y': seg[2][1]}}}
    return {'arc': {'center': {'x': seg[1][0], 'y': seg[1][1]}, 'radius': seg[2],
                    'startAngle': seg[3], 'sweepAngle': seg[4]}}


def bulge_segment(a, b, bulge):
    """The piece from a to b with DXF bulge tan(sweep / 4) as a segment."""
    if bulge == 0.0:
        return ('line', a, b)
    sweep = 4.0 * math.atan(bulge)
    dx, dy = b[0] - a[0], b[1] - a[1]
    chord = math.hypot(dx, dy)
    radius = chord / (2.0 * abs(math.sin(sweep / 2.0)))
    # centre: from the chord's midpoint along its left normal (ccw bulge > 0)
    off = (chord / 2.0) / math.tan(sweep / 2.0)
    mx, my = (a[0] + b[0]) / 2.0, (a[1] + b[1]) / 2.0
    cx, cy = mx - dy / chord * off, my + dx / chord * off
    return ('arc', (cx, cy), radius, math.atan2(a[1] - cy, a[0] - cx), sweep)


def segs_from_json(s):
    """One proto Segment as a list of segments (a polyline gives several)."""
    if 'polyline' in s:
        pl = s['polyline']
        pts = [(p.get('x', 0.0), p.get('y', 0.0)) for p in pl.get('points', [])]
        bulges = list(pl.get('bulges', []))
        bulges += [0.0] * (len(pts) - len(bulges))
        return [bulge_segment(pts[i], pts[i + 1], bulges[i]) for i in range(len(pts) - 1)]
    return [seg_from_json(s)]


def seg_from_json(s):
    if 'line' in s:
        st, en = s['line'].get('start', {}), s['line'].get('end', {})
        return ('line', (st.get('x', 0.0), st.get('y', 0.0)), (en.get('x', 0.0), en.get('y', 0.0)))
    if 'arc' in s:
        a = s['arc']
        c = a.get('center', {})
        return ('arc', (c.get('x', 0.0), c.get('y', 0.0)), a.get('radius', 0.0),
                a.get('startAngle', 0.0), a.get('sweepAngle', 0.0))
    raise ValueError('unexpected segment %s' % list(s))


def request(label, boundary, islands, R, S, h, plan=None):
    req = {'label': label, 'toolRadius': R, 'stepover': S, 'gridResolution': h,
           'scheme': 'SCHEME_EXACT', 'tolerance': TOLERANCE,
           'pocket': {'boundary': {'segments': [seg_json(s) for s in boundary]},
                      'islands': [{'segments': [seg_json(s) for s in i]} for i in islands]}}
    if plan is not None:
        req['machining'] = plan
    return req


def run_pocket(args, tmp, req, extra=()):
    path = os.path.join(tmp, 'request.json')
    out = os.path.join(tmp, 'out.jsonl')
    with open(path, 'w') as f:
        json.dump(req, f)
    if os.path.exists(out):
        os.remove(out)
    cmd = [args.pocket, 'generate', '--input', path, '--output', out] + list(extra)
    proc = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          universal_newlines=True, timeout=120)
    events = []
    if os.path.exists(out):
        with open(out) as f:
            events = [json.loads(line) for line in f if line.strip()]
    if args.keep:
        keep = os.path.join(args.keep, req['label'] + '.json')
        shutil.copy(path, keep)
        if os.path.exists(out):
            shutil.copy(out, keep[:-5] + '.jsonl')
    return proc, events


# ---------------------------------------------------------------- pockets

def star_polygon(rng, n, rmin, rmax, center=(0.0, 0.0), phase=None):
    phase = rng.uniform(0, TWO_PI) if phase is None else phase
    gaps = [rng.uniform(0.5, 1.5) for _ in range(n)]
    total = sum(gaps)
    angles, acc = [], 0.0
    for g in gaps:
        angles.append(phase + TWO_PI * acc / total)
        acc += g
    return [(center[0] + r * math.cos(a), center[1] + r * math.sin(a))
            for a, r in ((a, rng.uniform(rmin, rmax)) for a in angles)]


def place_islands(rng, outer_poly, count, min_gap, circles_ok):
    islands, shapes = [], []
    minx, miny, maxx, maxy = outer_poly.bounds
    tries = 0
    while len(islands) < count and tries < 400:
        tries += 1
        c = (rng.uniform(minx, maxx), rng.uniform(miny, maxy))
        size = rng.uniform(5.0, 18.0)
        if circles_ok and rng.random() < 0.3:
            loop = circle_loop(c, size)
            shape = Point(c).buffer(size, resolution=64)
        else:
            n = rng.randint(3, 7)
            verts = star_polygon(rng, n, 0.45 * size, size, center=c)
            loop = polygon_loop(verts)
            shape = Polygon(verts)
        if not shape.is_valid:
            continue
        if not outer_poly.buffer(-min_gap).contains(shape):
            continue
        if any(shape.distance(o) < min_gap for o in shapes):
            continue
        islands.append(loop)
        shapes.append(shape)
    return islands


def star_pocket(seed):
    rng = random.Random(1000 + seed)
    verts = star_polygon(rng, rng.randint(7, 16), 55.0, 100.0)
    outer = Polygon(verts)
    islands = place_islands(rng, outer, rng.randint(1, 4), rng.uniform(1.0, 8.0),
                            circles_ok=True)
    return polygon_loop(verts), islands


def spike_pocket(seed):
    """A star with acute outward spikes and acute inward notches."""
    rng = random.Random(2000 + seed)
    n = rng.randint(10, 16)
    base = star_polygon(rng, n, 70.0, 90.0)
    verts = []
    for k, (x, y) in enumerate(base):
        verts.append((x, y))
        a0 = math.atan2(y, x)
        nx, ny = base[(k + 1) % n]
        a1 = math.atan2(ny, nx)
        da = math.remainder(a1 - a0, TWO_PI)
        am = a0 + da / 2
        kind = rng.random()
        if kind < 0.3:      # outward spike, tip at 100, half-width ~2-5 deg
            w = math.radians(rng.uniform(2.0, 5.0))
            rb = 60.0
            verts += [(rb * math.cos(am - w), rb * math.sin(am - w)),
                      (100.0 * math.cos(am), 100.0 * math.sin(am)),
                      (rb * math.cos(am + w), rb * math.sin(am + w))]
        elif kind < 0.55:   # inward notch, tip at 10-35
            w = math.radians(rng.uniform(1.0, 4.0))
            rb = 75.0
            rt = rng.uniform(10.0, 35.0)
            verts += [(rb * math.cos(am - w), rb * math.sin(am - w)),
                      (rt * math.cos(am), rt * math.sin(am)),
                      (rb * math.cos(am + w), rb * math.sin(am + w))]
    outer = Polygon(verts)
    if not outer.is_valid:
        outer = outer.buffer(0)
        verts = list(outer.exterior.coords)[:-1]
    islands = place_islands(rng, outer, rng.randint(0, 2), 2.0, circles_ok=False)
    return polygon_loop(verts), islands


def neck_pocket(seed, width):
    """Two blobs joined by a straight neck of the given width (rotated)."""
    rng = random.Random(3000 + seed)
    b1 = Polygon(star_polygon(rng, 9, 35.0, 50.0, center=(-55.0, 0.0)))
    b2 = Polygon(star_polygon(rng, 9, 35.0, 50.0, center=(55.0, 0.0)))
    neck = Polygon([(-40, -width / 2), (40, -width / 2), (40, width / 2), (-40, width / 2)])
    shape = unary_union([b1.convex_hull, b2.convex_hull, neck])
    ang = rng.uniform(0, TWO_PI)
    ca, sa = math.cos(ang), math.sin(ang)
    shape = shape.simplify(0)
    verts = [(ca * x - sa * y, sa * x + ca * y) for x, y in list(shape.exterior.coords)[:-1]]
    return polygon_loop(verts), []


def lattice(gap, radius=4.0, pitch=20.0, n=10):
    side = 2 * gap + 2 * radius + (n - 1) * pitch
    first = gap + radius
    islands = [circle_loop((first + i * pitch, first + j * pitch), radius)
               for i in range(n) for j in range(n)]
    return rectangle(0.0, 0.0, side, side), islands, side


def three_islands(rho=11.6714, dist=45.0, phase=math.pi / 2):
    islands = [circle_loop((dist * math.cos(phase + k * TWO_PI / 3),
                            dist * math.sin(phase + k * TWO_PI / 3)), rho) for k in range(3)]
    return circle_loop((0.0, 0.0), 100.0), islands


def slot_pocket():
    """A 200 x 80 slot (lines and half circles) with a round island."""
    boundary = [('line', (-60.0, -40.0), (60.0, -40.0)),
                ('arc', (60.0, 0.0), 40.0, -math.pi / 2, math.pi),
                ('line', (60.0, 40.0), (-60.0, 40.0)),
                ('arc', (-60.0, 0.0), 40.0, math.pi / 2, math.pi)]
    # Gaps chosen off the levels' critical values (no level through a peak
    # or a saddle): left 29.3, below 31.7, above 28.4 around the rectangle.
    return boundary, [circle_loop((25.3, 3.1), 12.37), rectangle(-70.7, -8.3, -40.2, 11.6)]


# ---------------------------------------------------------------- checks

class Results:
    def __init__(self):
        self.checks = 0
        self.failures = []
        self.rows = []

    def check(self, ok, what):
        self.checks += 1
        if not ok:
            self.failures.append(what)
        return ok


def level_points(level):
    """Every output point of a level, per contour."""
    per = []
    for c in level.get('contours', []):
        pts = [(p.get('x', 0.0), p.get('y', 0.0)) for p in c.get('points', [])]
        for seg in (g for s in c.get('segments', []) for g in segs_from_json(s)):
            if seg[0] == 'line':
                pts += [seg[1], seg[2]]
            else:
                pts += [arc_point(seg, 0.0), arc_point(seg, 0.5), arc_point(seg, 1.0)]
        per.append(pts)
    return per


def check_levels(res, name, hlabel, ref, levels, R, S, verbose):
    """Compares every level (and the next) with the reference."""
    ok_all = True
    levels = sorted(levels, key=lambda lv: lv.get('index', 0))
    n = len(levels)
    entries = [(lv.get('offset', 0.0), lv) for lv in levels]
    entries.append((R + n * S, None))
    for k, (L, lv) in enumerate(entries):
        expected_L = R + k * S
        if lv is not None and abs(L - expected_L) > 1e-9 * max(1, L):
            res.check(False, '%s h=%s level %d offset %.6g, expected %.6g' % (name, hlabel, k, L, expected_L))
        ours = len(lv.get('contours', [])) if lv is not None else 0
        # The contours lie on contourOffset: L, or at most half the
        # tolerance below it where L is within the tolerance of a pinch or
        # peak (their loops are then those of that offset, compared with
        # GEOS there).
        Lc = lv.get('contourOffset', L) if lv is not None else L
        if lv is not None and not res.check(0.0 <= L - Lc <= 0.5 * TOLERANCE + 1e-15,
                                            '%s h=%s level %d (L %.6g): contour offset %.9g'
                                            % (name, hlabel, k, L, Lc)):
            ok_all = False
        geos = ref.count(Lc)
        lo, hi = ref.count(L - STABLE_TOL), ref.count(L + STABLE_TOL)
        stable = lo == geos == hi or Lc != L
        flagged = bool(lv.get('topologyUnresolved', False)) if lv is not None else False
        note = lv.get('topologyNote', '') if lv is not None else ''
        status = []
        # loops
        if stable:
            if res.check(ours == geos, '%s h=%s level %d (L %.6g): %d loops, GEOS %d'
                         % (name, hlabel, k, L, ours, geos)):
                status.append('ok')
            else:
                status.append('FAIL loops')
        else:
            status.append('unstable %d/%d/%d' % (lo, geos, hi))
        # flag
        if flagged:
            near = ref.count(L - FLAG_EXCUSE_TOL) != geos or ref.count(L + FLAG_EXCUSE_TOL) != geos
            if near:
                status.append('flag excused (critical level)')
            else:
                res.check(False, '%s h=%s level %d (L %.6g) flagged: %s' % (name, hlabel, k, L, note))
                status.append('FAIL flagged')
        # points
        if lv is not None and lv.get('contours'):
            per = level_points(lv)
            allp = np.array([p for pts in per for p in pts], dtype=float).reshape(-1, 2)
            d = ref.distance(allp)
            err = float(np.max(np.abs(d - Lc))) if len(d) else 0.0
            outside = sum(1 for p in allp if not ref.prepared.contains(Point(p)))
            if not res.check(err <= POINT_TOL * max(1.0, L) and outside == 0,
                             '%s h=%s level %d (L %.6g): point error %.3g, %d outside'
                             % (name, hlabel, k, L, err, outside)):
                status.append('FAIL points %.2g%s' % (err, ', %d outside' % outside if outside else ''))
            else:
                status.append('pts %.1e' % err)
        failed = any(s.startswith('FAIL') for s in status)
        ok_all &= not failed
        res.rows.append((name, hlabel, k, L, ours, geos, '; '.join(status), failed))
    return ok_all


# ---------------------------------------------------------------- coverage

def pass_segments(p):
    segs = [g for s in p.get('segments', []) for g in segs_from_json(s)]
    if p.get('closed') and segs:
        first = segs[0][1] if segs[0][0] == 'line' else arc_point(segs[0], 0.0)
        last = segs[-1][2] if segs[-1][0] == 'line' else arc_point(segs[-1], 1.0)
        if math.hypot(first[0] - last[0], first[1] - last[1]) > 1e-12:
            segs.append(('line', last, first))
    return segs


def coverage_check(res, name, boundary, islands, R, events, table):
    """GEOS coverage of the streamed passes against the summary's report."""
    summary = next((e['summary'] for e in events if 'summary' in e), None)
    cov = (summary or {}).get('machining', {}).get('coverage')
    if not res.check(cov is not None, '%s: no coverage in the summary' % name):
        table.append((name, 'no coverage'))
        return
    h = cov.get('gridResolution', 0.0)
    t = min(max(TOLERANCE, h / 1024.0), h * math.sqrt(2.0))
    passes = [p for e in events if 'passes' in e for p in e['passes'].get('passes', [])]
    eps_disc = (R + TOLERANCE + R) * (1.0 - math.cos(math.pi / (4 * COV_RES)))
    eps = COV_SAGITTA + eps_disc + 1e-9
    width = R + TOLERANCE + eps
    pieces = []
    helix = stay = 0
    for p in passes:
        pts = flatten_path(pass_segments(p), COV_SAGITTA)
        if len(pts) >= 2:
            pieces.append(LineString(pts).buffer(width, resolution=COV_RES))
        elif pts:
            pieces.append(Point(pts[0]).buffer(width, resolution=COV_RES))
        link = p.get('link', {})
        if link.get('kind') == 'LINK_KIND_STAY_DOWN':
            a, b = link.get('from', {}), link.get('to', {})
            a, b = (a.get('x', 0.0), a.get('y', 0.0)), (b.get('x', 0.0), b.get('y', 0.0))
            if math.hypot(a[0] - b[0], a[1] - b[1]) > 0:
                pieces.append(LineString([a, b]).buffer(width, resolution=COV_RES))
                stay += 1
        entry = p.get('entry', {})
        if entry.get('kind') == 'ENTRY_KIND_HELIX':
            c = entry.get('center', {})
            pieces.append(Point(c.get('x', 0.0), c.get('y', 0.0)).buffer(
                entry.get('radius', 0.0) + width, resolution=COV_RES))
            helix += 1
    swept = unary_union(pieces)
    region = region_of(boundary, islands, sagitta=COV_SAGITTA)
    reachable = region.buffer(-(R + eps), resolution=COV_RES).buffer(R, resolution=COV_RES)
    uncut = reachable.difference(swept)
    geoms = [uncut] if isinstance(uncut, Polygon) else list(getattr(uncut, 'geoms', []))
    geoms = [g for g in geoms if isinstance(g, Polygon) and not g.is_empty]
    thick = [g for g in geoms if not g.buffer(-t / 2.0, resolution=16).is_empty]
    reported = cov.get('residualArea', 0.0)
    regions = cov.get('regions', [])
    boxes = []
    for r in regions:
        lo, hi = r.get('boundsMin', {}), r.get('boundsMax', {})
        boxes.append((lo.get('x', 0.0) - 4 * h, lo.get('y', 0.0) - 4 * h,
                      hi.get('x', 0.0) + 4 * h, hi.get('y', 0.0) + 4 * h))
    missed = []
    for g in thick:
        x0, y0, x1, y1 = g.bounds
        if not any(x0 <= b[2] and x1 >= b[0] and y0 <= b[3] and y1 >= b[1] for b in boxes):
            missed.append(g)
    ok = res.check(not missed, '%s: %d uncut piece(s) thicker than t = %.3g not reported '
                   '(summary residual %.4g in %d regions): %s' % (
                       name, len(missed), t, reported, len(regions),
                       ', '.join('area %.4g at (%.2f, %.2f)' % (g.area, g.representative_point().x,
                                                                 g.representative_point().y)
                                 for g in sorted(missed, key=lambda g: -g.area)[:5])))
    biggest = max(thick, key=lambda g: g.area) if thick else None
    if biggest is not None:
        centre = polylabel(biggest, 1e-4)
        big = '%.4g at (%.2f, %.2f), inscribed radius %.3g' % (
            biggest.area, centre.x, centre.y, biggest.exterior.distance(centre))
    else:
        big = '-'
    table.append((name, len(passes), stay, helix, h, t, reported, len(regions),
                  sum(g.area for g in geoms), len(thick), len(missed), big,
                  'ok' if ok else 'FAIL'))


# ---------------------------------------------------------------- cases

def build_cases(quick):
    cases = []
    hs_full = [0.0, 2.0, 1.5, 1.0]
    hs = [0.0, 1.5] if quick else hs_full
    rs = [(4.0, 6.0), (3.0, 4.0)]
    nstar = 3 if quick else 8
    for seed in range(nstar):
        b, i = star_pocket(seed)
        cases.append(dict(name='star%d' % seed, group='star', boundary=b, islands=i,
                          runs=[(R, S, h) for R, S in rs for h in hs]))
    for seed in range(2 if quick else 4):
        b, i = spike_pocket(seed)
        cases.append(dict(name='spike%d' % seed, group='spike', boundary=b, islands=i,
                          runs=[(R, S, h) for R, S in rs for h in hs]))
    # Necks just wider than 2L for a level L: R 3 S 4 -> L 3, 7, 11; R 4 S 6 -> 4, 10.
    necks = [(6.1, 3.0, 4.0), (14.2, 3.0, 4.0), (22.05, 3.0, 4.0), (8.3, 4.0, 6.0), (20.5, 4.0, 6.0),
             (13.7, 3.0, 4.0)]
    for k, (w, R, S) in enumerate(necks[:3] if quick else necks):
        b, i = neck_pocket(k, w)
        cases.append(dict(name='neck%d_w%g' % (k, w), group='neck', boundary=b, islands=i,
                          runs=[(R, S, h) for h in hs]))
    b, i = slot_pocket()
    cases.append(dict(name='slot', group='arcs', boundary=b, islands=i,
                      runs=[(R, S, h) for R, S in rs for h in hs]))
    b, i = three_islands()
    cases.append(dict(name='three_islands', group='issue', boundary=b, islands=i,
                      runs=[(3.0, 4.0, 2.0), (3.0, 4.0, 1.0)] +
                      ([] if quick else [(3.0, 4.0, 0.0), (4.0, 6.0, 1.5)])))
    b, i = three_islands(rho=10.0, dist=50.0, phase=math.pi)
    cases.append(dict(name='three_islands_r10', group='arcs', boundary=b, islands=i,
                      runs=[(3.0, 4.0, 2.0), (3.0, 4.0, 1.0), (4.0, 7.0, 0.0)]))
    b, i, side = lattice(8.0)
    cases.append(dict(name='lattice_gap8', group='issue', boundary=b, islands=i, side=side,
                      runs=[(3.0, 4.0, h) for h in ([0.0, 2.0] if quick else [0.0, 2.0, 1.5, 1.0])],
                      wall_loops=(7.0, 36)))
    b, i, side = lattice(6.0)
    cases.append(dict(name='lattice_gap6_cov', group='issue', boundary=b, islands=i, side=side,
                      runs=[(3.0, 4.0, 0.0)], plan={'clearResiduals': True}))
    cases.append(dict(name='island_sq100_cov', group='issue', boundary=rectangle(0.0, 0.0, 100.0, 100.0),
                      islands=[circle_loop((60.0, 45.0), 6.0)],
                      runs=[(5.0, 9.5, 0.0)] + ([] if quick else [(5.0, 9.5, 1.0)]),
                      plan={'clearResiduals': True}))
    # The same without clearing: what is left must be reported.
    cases.append(dict(name='island_sq100_plan', group='coverage',
                      boundary=rectangle(0.0, 0.0, 100.0, 100.0),
                      islands=[circle_loop((60.0, 45.0), 6.0)], runs=[(5.0, 9.5, 0.0)], plan={}))
    if not quick:
        for seed in (1, 3):
            b, i = star_pocket(seed)
            cases.append(dict(name='star%d_cov' % seed, group='coverage', boundary=b, islands=i,
                              runs=[(4.0, 7.5, 0.0)], plan={'clearResiduals': True}))
        cases.append(dict(name='fig10_cov', group='coverage', boundary=rectangle(0.0, 0.0, 500.0, 500.0),
                          islands=[rectangle(100.0, 300.0, 200.0, 400.0),
                                   rectangle(300.0, 100.0, 400.0, 200.0)],
                          runs=[(5.0, 9.5, 1.0)], plan={'clearResiduals': True}))
    return cases


def main():
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--pocket', required=True, help='the built pocket CLI')
    parser.add_argument('--quick', action='store_true', help='fewer pockets and grids')
    parser.add_argument('--case', action='append', default=[],
                        help='run only cases whose name contains this (repeatable)')
    parser.add_argument('--keep', help='copy requests and outputs into this directory')
    parser.add_argument('--verbose', action='store_true', help='print every level row')
    args = parser.parse_args()
    if args.keep:
        os.makedirs(args.keep, exist_ok=True)
    start = time.time()
    res = Results()
    cov_table = []
    tmp = tempfile.mkdtemp(prefix='topology_geos_')
    try:
        cases = build_cases(args.quick)
        if args.case:
            cases = [c for c in cases if any(s in c['name'] for s in args.case)]
        if not cases:
            print('no case matches %s' % args.case)
            return 2
        for case in cases:
            name = case['name']
            t0 = time.time()
            ref = Reference(case['boundary'], case['islands'])
            case_fail = 0
            print('== %s (%s): %d island(s), area %.1f' % (
                name, case['group'], len(case['islands']), ref.region.area))
            print('   %-6s %-8s %5s %9s %5s %5s  %s' % ('R,S', 'h', 'level', 'offset', 'ours', 'GEOS', 'result'))
            for R, S, h in case['runs']:
                label = '%s_R%g_S%g_h%g' % (name, R, S, h)
                plan = case.get('plan')
                req = request(label, case['boundary'], case['islands'], R, S, h, plan)
                proc, events = run_pocket(args, tmp, req)
                accepted = next((e['accepted'] for e in events if 'accepted' in e), {})
                hlabel = '%g' % h if h else '0=%g' % accepted.get('gridResolution', 0.0)
                if not res.check(proc.returncode == 0 and any('summary' in e for e in events),
                                 '%s: pocket exited %d: %s' % (label, proc.returncode, proc.stderr.strip()[-300:])):
                    print('   %-6s %-8s FAIL: pocket exited %d (%s)' % (
                        '%g,%g' % (R, S), hlabel, proc.returncode, proc.stderr.strip()[-200:]))
                    case_fail += 1
                    continue
                levels = [e['level'] for e in events if 'level' in e]
                first_row = len(res.rows)
                check_levels(res, name, hlabel, ref, levels, R, S, args.verbose)
                for row in res.rows[first_row:]:
                    _, _, k, L, ours, geos, status, failed = row
                    case_fail += failed
                    if args.verbose or failed or 'unstable' in status or 'flag' in status or \
                            row is res.rows[first_row]:
                        print('   %-6s %-8s %5d %9.4f %5d %5d  %s' % (
                            '%g,%g' % (R, S), hlabel, k, L, ours, geos, status))
                nrow = len(res.rows) - first_row
                nfail = sum(r[7] for r in res.rows[first_row:])
                print('   %-6s %-8s  -> %d level(s) (+ next), %d failed' % ('%g,%g' % (R, S), hlabel, nrow, nfail))
                if 'wall_loops' in case:
                    L7, want = case['wall_loops']
                    side = case['side']
                    lv = next((lv for lv in levels if abs(lv.get('offset', 0) - L7) < 1e-9), None)
                    geos_small = 0
                    g = ref.offset(L7)
                    for poly in ([g] if isinstance(g, Polygon) else list(g.geoms)):
                        x0, y0, x1, y1 = poly.bounds
                        if min(y1, side - y0, x1, side - x0) < 8.0:
                            geos_small += 1
                    ours_small = 0
                    for pts in (level_points(lv) if lv else []):
                        a = np.array(pts)
                        wall = np.minimum.reduce([a[:, 0], a[:, 1], side - a[:, 0], side - a[:, 1]])
                        if wall.max() < 8.0:
                            ours_small += 1
                    ok = res.check(geos_small == want and ours_small == want,
                                   '%s h=%s: wall loops at %g: ours %d, GEOS %d, want %d'
                                   % (name, hlabel, L7, ours_small, geos_small, want))
                    case_fail += not ok
                    print('   %-6s %-8s  wall loops at %g: ours %d, GEOS %d (want %d)  %s' % (
                        '%g,%g' % (R, S), hlabel, L7, ours_small, geos_small, want, 'ok' if ok else 'FAIL'))
                if plan is not None:
                    before = len(res.failures)
                    coverage_check(res, label, case['boundary'], case['islands'], R, events, cov_table)
                    case_fail += len(res.failures) - before
                    row = cov_table[-1]
                    if len(row) > 2:
                        print('   %-6s %-8s  coverage: %d passes (%d stay-down links, %d helices), h_cov %g, '
                              't %g; summary residual %.4g in %d region(s); GEOS uncut %.4g, %d piece(s) '
                              'thicker than t, %d not reported; largest %s  %s' % (
                                  ('%g,%g' % (R, S), hlabel) + row[1:]))
                    else:
                        print('   coverage: %s' % row[1])
            print('   %s: %s in %.1f s' % (name, 'FAIL (%d)' % case_fail if case_fail else 'pass',
                                           time.time() - t0))
            sys.stdout.flush()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    print()
    for f in res.failures:
        print('FAIL: ' + f)
    print('%d checks, %d failed, %.1f s' % (res.checks, len(res.failures), time.time() - start))
    return 1 if res.failures else 0


if __name__ == '__main__':
    sys.exit(main())
